// libFuzzer harness: arbitrary bytes as a Mitsuba 3 XML scene
// (engine/scene/mitsuba_xml.h, then the YAML loader). Mesh files are looked up from the
// working folder, as in scene_fuzz.
#include <spdlog/spdlog.h>

#include <cstdint>
#include <string>

#include "engine/scene/mitsuba_xml.h"
#include "tests/fuzz/checks.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    spdlog::set_level(spdlog::level::off);  // the warnings of ignored elements
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string xml(reinterpret_cast<const char*>(data), size);
    try {
        apm::fuzz::check_scene(apm::load_mitsuba_scene_from_string(xml, "fuzz.xml"));
    } catch (const apm::SceneError& e) {
        apm::fuzz::check_message(e.what());
    }
    return 0;
}
