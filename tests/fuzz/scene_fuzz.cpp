// libFuzzer harness: arbitrary bytes as a scene file; after a NUL byte, the rest are
// --set overrides, one a line. Mesh files are looked up from the working folder (the
// repository root under scripts/ci_fuzz.sh, so scenes/meshes/*.obj can be reached).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/scene/scene.h"
#include "tests/fuzz/checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view input(reinterpret_cast<const char*>(data), size);
    const size_t nul = input.find('\0');
    try {
        std::vector<apm::Override> overrides;
        if (nul != std::string_view::npos) {
            std::string_view rest = input.substr(nul + 1);
            while (!rest.empty()) {
                const size_t eol = rest.find('\n');
                overrides.push_back(
                    apm::parse_override(std::string(rest.substr(0, eol))));
                rest = eol == std::string_view::npos ? "" : rest.substr(eol + 1);
            }
        }
        apm::fuzz::check_scene(apm::load_scene_from_string(
            std::string(input.substr(0, nul)), "fuzz.yaml", overrides));
    } catch (const apm::SceneError& e) {
        apm::fuzz::check_message(e.what());
    }
    return 0;
}
