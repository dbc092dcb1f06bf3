// Meshes with their files' own materials, rendered: the two-colour OBJ+MTL cube of
// tests/data/meshes/ shows both colours. Also: PLY and glTF copies of one mesh compile to
// the same kernel primitives.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <string>

#include "engine/render/compile.h"
#include "engine/render/renderer.h"

namespace apm {
namespace {

const std::string kMeshes = std::string(APM_SOURCE_DIR) + "/tests/data/meshes/";

// The cube seen from (3, 0, 3): its +z face (red) fills the left of the image, its +x
// face (blue) the right. A point light beside the camera lights both alike.
std::string cube_scene() {
    return fmt::format(R"(
image: {{width: 32, height: 32}}
camera: {{position: [3, 0, 3], look_at: [0, 0, 0], up: [0, 1, 0], fov: 30}}
shapes:
  - {{type: mesh, file: {}two_colour_cube.obj, name: cube}}
lights:
  - {{type: point, position: [3, 0.5, 3], intensity: 20}}
mode: reference
sampling: {{spp: 4, max_depth: 1}}
)",
                       kMeshes);
}

std::array<double, 3> region_mean(const Frame& f, int x0, int y0, int x1, int y1) {
    std::array<double, 3> m{};
    const double n = double(x1 - x0) * (y1 - y0);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c)
                m[c] += f.beauty[(size_t(y) * f.width + x) * 3 + c] / n;
    return m;
}

}  // namespace

TEST(MeshRender, TwoMaterialObjCubeShowsBothColours) {
    Scene scene = load_scene_from_string(cube_scene(), "cube.yaml");
    ClContext cl;
    RenderResult r = render(scene, cl, {0, {}});
    // Direct light only: each face's radiance is its Kd / pi times its irradiance, the
    // same on both faces (the light sits on their bisecting plane, but 0.5 higher): the
    // red face's red over blue is 0.8 / 0.1, the blue face's the inverse.
    const auto red_face = region_mean(r.frame, 10, 14, 14, 18);
    const auto blue_face = region_mean(r.frame, 18, 14, 22, 18);
    ASSERT_GT(red_face[0], 0.0);
    ASSERT_GT(blue_face[2], 0.0);
    EXPECT_NEAR(red_face[0] / red_face[2], 8.0, 1e-3);
    EXPECT_NEAR(blue_face[2] / blue_face[0], 8.0, 1e-3);
    EXPECT_NEAR(red_face[1] / red_face[2], 1.0, 1e-3);
    // Mirror images across the bisecting plane: the same irradiance.
    EXPECT_NEAR(red_face[0], blue_face[2], 0.02 * red_face[0]);
}

TEST(MeshRender, PlyAndGltfCopiesCompileToTheSamePrimitives) {
    auto compiled = [](const std::string& file) {
        return compile_scene(load_scene_from_string(
            fmt::format("materials: {{white: {{type: diffuse}}}}\n"
                        "shapes: [{{type: mesh, file: {}{}, material: white}}]\n"
                        "lights: [{{type: point, position: [0, 5, 0]}}]\n",
                        kMeshes, file),
            "t.yaml"));
    };
    const CompiledScene ply = compiled("tetra.ply");
    ASSERT_EQ(ply.prims.size(), 4u);
    for (const char* file :
         {"tetra.gltf", "tetra.glb", "tetra_binary.ply", "tetra.obj"}) {
        SCOPED_TRACE(file);
        const CompiledScene other = compiled(file);
        ASSERT_EQ(other.prims.size(), ply.prims.size());
        EXPECT_EQ(std::memcmp(other.prims.data(), ply.prims.data(),
                              ply.prims.size() * sizeof(abi::Prim)),
                  0);
    }
}

}  // namespace apm
