// Line-numbered checks of Wavefront OBJ text before Assimp reads it
// (engine/scene/mesh_import.h).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/scene/vec3.h"

namespace apm {

// A `v` statement: its position (divided by its weight, as Assimp does) and its line.
struct ObjVertex {
    Vec3 position;
    size_t line = 0;
};

// Throws SceneError "ORIGIN:LINE: message" for a line that Assimp's OBJ reader would take
// silently or misread: a vertex coordinate that is no finite number, a vertex of a number
// of coordinates it drops (not 3, 4 or 6), a face, line or point index that is malformed
// (atoi() wraps 10^20 around, reads "01" as 1 twice) or refers to no vertex, texture
// coordinate or normal. Returns the file's vertices, for messages that name a vertex's
// line.
std::vector<ObjVertex> check_obj_text(std::string_view text, const std::string& origin);

}  // namespace apm
