// libFuzzer harness: arbitrary bytes as a mesh file (import_mesh). The format is picked
// as the loader picks it, from the bytes (PLY's "ply", binary glTF's "glTF"), else from a
// name that the harness chooses by the bytes' look: "{" a glTF file, "solid" or a NUL
// byte an STL file, anything else OBJ text. The file sits in a folder that does not
// exist, so that the files it refers to (an MTL, a glTF buffer) are not found unless
// they are absolute paths, which read_input_file bounds like any other.
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/scene/mesh_import.h"
#include "tests/fuzz/checks.h"

namespace {

const char* name_for(std::string_view bytes) {
    const size_t first = bytes.find_first_not_of(" \t\r\n");
    if (first != std::string_view::npos && bytes[first] == '{')
        return "/nonexistent-apm-fuzz/mesh.gltf";
    if (bytes.substr(0, 5) == "solid" ||
        bytes.substr(0, 84).find('\0') != std::string_view::npos)
        return "/nonexistent-apm-fuzz/mesh.stl";
    return "/nonexistent-apm-fuzz/mesh.obj";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string bytes(reinterpret_cast<const char*>(data), size);
    try {
        // With the file's materials wanted: the MTL and material checks run too.
        const apm::MeshFile mesh = apm::import_mesh(bytes, name_for(bytes), "fuzz", true);
        for (const apm::MeshPart& part : mesh.parts)
            if (part.triangles.empty())
                apm::fuzz::violated("a part has no triangles", "");
        if (!mesh.parts.empty()) mesh.line_of(mesh.parts[0].triangles[0].v0);
    } catch (const apm::SceneError& e) {
        apm::fuzz::check_message(e.what());
    }
    return 0;
}
