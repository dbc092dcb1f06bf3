// Mesh files -> the triangles of one mesh shape, grouped per material
// (docs/SCENE_FORMAT.md, `mesh`), read by Assimp: Wavefront OBJ (with its MTL), PLY,
// glTF 2.0 (.gltf, .glb) and STL.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/scene/obj_check.h"
#include "engine/scene/scene.h"

namespace apm {

// The triangles of one material of the file, in the file's own coordinates (glTF node
// transforms applied), zero-area ones included, each of object 0.
struct MeshPart {
    std::string material;  // its name in the file
    // Kd of an MTL material, baseColorFactor of a glTF one; none where the file gives
    // these faces no material (an OBJ face before any usemtl, a PLY, an STL).
    std::optional<Vec3> diffuse;
    std::vector<Triangle> triangles;
};

struct MeshFile {
    const char* format = "";  // "OBJ", "PLY", "glTF", "STL"
    std::vector<MeshPart> parts;
    std::vector<ObjVertex> obj_vertices;  // an OBJ file's `v` lines, for messages

    // The line of the OBJ vertex nearest to `local` (a vertex of `parts`), or 0 when the
    // format has no lines.
    size_t line_of(Vec3 local) const;
};

// `bytes` is the file at `path`; the format is read from its first bytes (PLY's "ply",
// binary glTF's "glTF"), else from the extension. Files it refers to (an OBJ's MTL
// libraries, a glTF's buffers) are read from its folder with the limits of
// read_input_file(). With `materials`, the file's materials are wanted: a material
// library that cannot be read, or a usemtl it does not define, is an error.
// Throws SceneError "ORIGIN:LINE: message" (OBJ text, engine/scene/obj_check.h) or
// "ORIGIN: message".
MeshFile import_mesh(const std::string& bytes, const std::filesystem::path& path,
                     const std::string& origin, bool materials);

}  // namespace apm
