// A binary glTF (GLB) container's lengths against the bytes it has, before Assimp reads
// the file (engine/scene/mesh_import.h).
#pragma once

#include <string>
#include <string_view>

namespace apm {

// Throws SceneError "ORIGIN: message" when the GLB header's total length, or a chunk's
// length, runs past the end of the bytes (Khronos, "glTF 2.0 Specification", 2021,
// "Binary glTF Layout"; glTF 1's binary extension has one content length). Assimp
// allocates a chunk's declared length before reading it: a chunk of 0xfbfffffe bytes
// in a 525-byte file asked for 4 GB.
void check_glb_container(std::string_view bytes, const std::string& origin);

}  // namespace apm
