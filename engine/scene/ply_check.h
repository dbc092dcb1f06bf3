// A PLY header's element counts against the bytes that follow it, before Assimp reads
// the file (engine/scene/mesh_import.h).
#pragma once

#include <string>
#include <string_view>

namespace apm {

// Throws SceneError "ORIGIN: message" when an element count of the header cannot fit in
// the rest of the file (each element takes at least its properties' sizes in a binary
// file, two bytes a property in an ASCII one). Assimp allocates every declared element
// up front: a header of "element vertex 1000000000" took 11 GB before failing. Its
// readers loop forever on a header without `end_header` or a binary body that ends
// early; an ASCII body that ends early they take as it is.
void check_ply_header(std::string_view bytes, const std::string& origin);

}  // namespace apm
