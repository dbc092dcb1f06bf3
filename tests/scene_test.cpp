// engine/scene: parsing, defaults, --set overrides, validation messages (with their
// line:column), and the shipped scenes/*.yaml.
#include "engine/scene/scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/files.h"
#include "tests/support/vectors.h"

namespace fs = std::filesystem;
using apm::Override;
using apm::SceneError;
using apm::Vec3;
using apm::test::TempDir;

namespace {

const std::string kSource = APM_SOURCE_DIR;

// The smallest valid scene; most error cases below are this with one line changed.
const char* kMinimal = R"(materials:
  white: {type: diffuse}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: white}
lights:
  - {type: point, position: [0, 5, 0]}
)";

apm::Scene load(const std::string& yaml, const std::vector<Override>& ov = {}) {
    return apm::load_scene_from_string(yaml, "t.yaml", ov);
}

// what() of the SceneError that loading throws, or a marker when it loads.
std::string error_of(const std::string& yaml, const std::vector<Override>& ov = {}) {
    try {
        load(yaml, ov);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

std::string error_of_file(const std::string& path, const std::vector<Override>& ov = {}) {
    try {
        apm::load_scene(path, ov);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

using apm::test::expect_vec;

Vec3 quad_normal(const apm::Quad& q) {
    return apm::normalize(apm::cross(q.edge1, q.edge2));
}
Vec3 quad_center(const apm::Quad& q) { return q.corner + (q.edge1 + q.edge2) * 0.5f; }

}  // namespace

// ---------------------------------------------------------------------------
// Defaults and parsing

TEST(SceneDefaults, MinimalSceneGetsEveryDefault) {
    apm::Scene s = load(kMinimal);
    EXPECT_EQ(s.path, "t.yaml");
    EXPECT_EQ(s.width, 300);
    EXPECT_EQ(s.height, 450);
    expect_vec(s.camera.position, {0, 0, 5});
    expect_vec(s.camera.look_at, {0, 0, 0});
    expect_vec(s.camera.up, {0, 1, 0});
    EXPECT_FLOAT_EQ(s.camera.fov_deg, 40);
    EXPECT_EQ(s.photons.caustic, 25000);
    EXPECT_EQ(s.photons.global, 500000);
    EXPECT_EQ(s.photons.k, 100);
    EXPECT_FLOAT_EQ(s.photons.max_radius, 0.1f);
    EXPECT_EQ(s.photons.filter, apm::PhotonFilter::Cone);
    EXPECT_FLOAT_EQ(s.photons.cone_k, 1.1f);
    EXPECT_EQ(s.photons.max_bounces, 16);
    EXPECT_EQ(s.sampling.light_samples, 64);
    EXPECT_EQ(s.sampling.aa, 4);
    EXPECT_EQ(s.sampling.max_specular_depth, 32);
    EXPECT_FLOAT_EQ(s.sampling.min_throughput, 0.01f);
    EXPECT_FLOAT_EQ(s.output.exposure, 0);
    EXPECT_EQ(s.mode, apm::Mode::Adaptive);
    EXPECT_EQ(s.seed, 1u);

    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].name, "white");
    EXPECT_EQ(s.materials[0].type, apm::MaterialType::Diffuse);
    expect_vec(s.materials[0].albedo, Vec3(0.8f));
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.objects[0].kind, "sphere");
    EXPECT_EQ(s.objects[0].name, "sphere#0");
    ASSERT_EQ(s.point_lights.size(), 1u);
    expect_vec(s.point_lights[0].intensity, Vec3(1));
}

TEST(SceneDefaults, SettingsJsonHoldsEveryEffectiveSetting) {
    apm::Scene s = load(kMinimal);
    const auto want = nlohmann::json::parse(R"({
        "image": {"width": 300, "height": 450},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov": 40},
        "photons": {"caustic": 25000, "global": 500000, "k": 100, "max_radius": 0.1,
                    "filter": "cone", "cone_k": 1.1, "max_bounces": 16},
        "sampling": {"light_samples": 64, "aa": 4, "max_specular_depth": 32,
                     "min_throughput": 0.01, "spp": 16, "max_depth": 64, "rr_depth": 3},
        "adaptive": {"photons": true, "light": true, "aa": true, "order": 1,
                     "caustic": 5000, "global": 100000, "split": 2, "max_depth": 3,
                     "max_cells": 1000000, "caustic_spread": 0, "caustic_budget": 4,
                     "global_budget": 0.15, "stop_levels": 0, "aa_midpoints": false,
                     "highlight_threshold": 0.1},
        "final_gather": {"rays": 64, "record_stride": 4, "cache": false,
                         "cache_spacing": 8, "cache_threshold": 0.1},
        "progressive": {"passes": 1, "time": 0, "alpha": 0.6666667, "radius": 0,
                        "decisions": "repredict"},
        "output": {"exposure": 0},
        "mode": "adaptive",
        "indirect": "auto",
        "seed": 1})");
    EXPECT_EQ(s.settings, want) << s.settings.dump(2);
}

TEST(SceneAdaptive, StagesAndOrderFromOverrides) {
    apm::Scene s = load(kMinimal, {{"adaptive.light", "false"}, {"adaptive.order", "2"}});
    EXPECT_FALSE(s.adaptive.light);
    EXPECT_TRUE(s.adaptive.photons);
    EXPECT_EQ(s.adaptive.order, 2);
    EXPECT_THROW(load(kMinimal, {{"adaptive.order", "3"}}), apm::SceneError);
    EXPECT_THROW(load(kMinimal, {{"adaptive.split", "1"}}), apm::SceneError);
    EXPECT_THROW(load(kMinimal, {{"adaptive.aa", "7"}}), apm::SceneError);
}

TEST(SceneParse, EverySettingIsRead) {
    apm::Scene s = load(std::string(kMinimal) + R"(image: {width: 64, height: 32}
camera: {position: [1, 2, 3], look_at: [0, 1, 0], up: [0, 0, 1], fov: 55.5}
photons: {caustic: 0, global: 1234, k: 7, max_radius: 0.25, filter: none, cone_k: 2, max_bounces: 3}
sampling: {light_samples: 9, aa: 1, max_specular_depth: 0, min_throughput: 0.5}
output: {exposure: -1.5}
mode: conventional
seed: 4294967295
)");
    EXPECT_EQ(s.width, 64);
    EXPECT_EQ(s.height, 32);
    expect_vec(s.camera.position, {1, 2, 3});
    expect_vec(s.camera.look_at, {0, 1, 0});
    expect_vec(s.camera.up, {0, 0, 1});
    EXPECT_FLOAT_EQ(s.camera.fov_deg, 55.5f);
    EXPECT_EQ(s.photons.caustic, 0);
    EXPECT_EQ(s.photons.global, 1234);
    EXPECT_EQ(s.photons.k, 7);
    EXPECT_FLOAT_EQ(s.photons.max_radius, 0.25f);
    EXPECT_EQ(s.photons.filter, apm::PhotonFilter::None);
    EXPECT_FLOAT_EQ(s.photons.cone_k, 2);
    EXPECT_EQ(s.photons.max_bounces, 3);
    EXPECT_EQ(s.sampling.light_samples, 9);
    EXPECT_EQ(s.sampling.aa, 1);
    EXPECT_EQ(s.sampling.max_specular_depth, 0);
    EXPECT_FLOAT_EQ(s.sampling.min_throughput, 0.5f);
    EXPECT_FLOAT_EQ(s.output.exposure, -1.5f);
    EXPECT_EQ(s.mode, apm::Mode::Conventional);
    EXPECT_EQ(s.seed, 4294967295u);
    EXPECT_EQ(s.settings["photons"]["filter"], "none");
    EXPECT_EQ(s.settings["mode"], "conventional");
    EXPECT_EQ(s.settings["camera"]["fov"], 55.5);
    EXPECT_EQ(s.settings["output"]["exposure"], -1.5);
}

TEST(SceneParse, MaterialsInFileOrderWithScalarOrVectorColours) {
    apm::Scene s = load(R"(materials:
  zeta: {type: diffuse, albedo: [0.1, 0.2, 0.3]}
  alpha: {type: mirror, reflectance: 0.9}
  glass: {type: dielectric, ior: 1.33, tint: [1, 0.9, 0.8]}
  gloss: {type: phong, kd: [0.4, 0.4, 0.6], ks: 0.3, exponent: 60}
  plain: {}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: gloss}
  - {type: sphere, center: [3, 0, 0], radius: 1, material: zeta, name: left ball}
lights:
  - {type: point, position: [0, 5, 0], intensity: [1, 2, 3]}
)");
    ASSERT_EQ(s.materials.size(), 5u);
    EXPECT_EQ(s.materials[0].name, "zeta");
    expect_vec(s.materials[0].albedo, {0.1f, 0.2f, 0.3f});
    EXPECT_EQ(s.materials[1].name, "alpha");
    EXPECT_EQ(s.materials[1].type, apm::MaterialType::Mirror);
    expect_vec(s.materials[1].reflectance, Vec3(0.9f));
    EXPECT_EQ(s.materials[2].type, apm::MaterialType::Dielectric);
    EXPECT_FLOAT_EQ(s.materials[2].ior, 1.33f);
    expect_vec(s.materials[2].tint, {1, 0.9f, 0.8f});
    EXPECT_TRUE(s.materials[2].is_specular());
    EXPECT_EQ(s.materials[3].type, apm::MaterialType::Phong);
    expect_vec(s.materials[3].kd, {0.4f, 0.4f, 0.6f});
    expect_vec(s.materials[3].ks, Vec3(0.3f));
    EXPECT_FLOAT_EQ(s.materials[3].exponent, 60);
    EXPECT_EQ(s.materials[4].type, apm::MaterialType::Diffuse);  // no type: diffuse
    ASSERT_EQ(s.objects.size(), 2u);
    EXPECT_EQ(s.objects[0].material, 3);
    EXPECT_EQ(s.objects[0].name, "sphere#0");
    EXPECT_EQ(s.objects[1].material, 0);
    EXPECT_EQ(s.objects[1].name, "left ball");
    ASSERT_EQ(s.spheres.size(), 2u);
    EXPECT_EQ(s.spheres[1].object, 1);
    expect_vec(s.spheres[1].center, {3, 0, 0});
    expect_vec(s.point_lights[0].intensity, {1, 2, 3});
}

TEST(SceneParse, QuadsBoxesAndObjectIds) {
    apm::Scene s = load(R"(materials:
  white: {type: diffuse}
shapes:
  - {type: quad, corner: [0, 0, 0], edge1: [1, 0, 0], edge2: [0, 1, 0], material: white}
  - {type: box, min: [-1, -2, -3], max: [1, 2, 3], material: white, name: crate}
  - {type: sphere, center: [5, 0, 0], radius: 0.5, material: white}
lights:
  - {type: point, position: [0, 9, 0]}
)");
    ASSERT_EQ(s.objects.size(), 3u);
    EXPECT_EQ(s.objects[0].name, "quad#0");
    EXPECT_EQ(s.objects[1].kind, "box");
    EXPECT_EQ(s.objects[1].name, "crate");
    EXPECT_EQ(s.objects[2].name, "sphere#2");
    EXPECT_EQ(s.spheres[0].object, 2);
    ASSERT_EQ(s.quads.size(), 7u);
    EXPECT_EQ(s.quads[0].object, 0);
    expect_vec(quad_normal(s.quads[0]), {0, 0, 1});  // cross(edge1, edge2)

    // The box: six faces of one object, each facing out, together covering the box.
    std::set<std::string> seen;
    float area = 0;
    for (int i = 1; i < 7; ++i) {
        const apm::Quad& q = s.quads[i];
        EXPECT_EQ(q.object, 1);
        Vec3 n = quad_normal(q), c = quad_center(q);
        EXPECT_GT(apm::dot(n, c), 0) << "face " << i << " faces into the box";
        // The face's centre lies on the box's surface, in the middle of a side.
        int axis = std::fabs(n.x) > 0.5f ? 0 : std::fabs(n.y) > 0.5f ? 1 : 2;
        const float half[3] = {1, 2, 3};
        EXPECT_NEAR(std::fabs(c[axis]), half[axis], 1e-6) << "face " << i;
        seen.insert(std::string(n[axis] > 0 ? "+" : "-") + "xyz"[axis]);
        area += apm::length(apm::cross(q.edge1, q.edge2));
    }
    EXPECT_EQ(seen.size(), 6u);
    EXPECT_FLOAT_EQ(area, 2 * (2 * 4 + 2 * 6 + 4 * 6));
}

TEST(SceneParse, AreaLightCenterBecomesCorner) {
    apm::Scene s = load(R"(materials:
  white: {type: diffuse}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: white}
lights:
  - {type: area, center: [1, 3, 2], edge1: [0.5, 0, 0], edge2: [0, 0, 0.25], radiance: [4, 5, 6]}
  - {type: area, corner: [1, 3, 2], edge1: [0, 0, 1], edge2: [1, 0, 0]}
)");
    ASSERT_EQ(s.area_lights.size(), 2u);
    expect_vec(s.area_lights[0].corner, {0.75f, 3, 1.875f});
    expect_vec(s.area_lights[0].edge1, {0.5f, 0, 0});
    expect_vec(s.area_lights[0].edge2, {0, 0, 0.25f});
    expect_vec(s.area_lights[0].radiance, {4, 5, 6});
    expect_vec(s.area_lights[1].corner, {1, 3, 2});
    expect_vec(s.area_lights[1].radiance, Vec3(1));  // default
}

TEST(SceneParse, BlockStyleAndEmptySectionsWork) {
    apm::Scene s = load(R"(# comment
photons:
materials:
  white:
    type: diffuse
    albedo: 0.5
shapes:
  - type: sphere
    center: [0, 0, 0]
    radius: 2
    material: white
lights:
  - type: point
    position: [0, 5, 0]
)");
    EXPECT_EQ(s.photons.k, 100);
    EXPECT_FLOAT_EQ(s.spheres[0].radius, 2);
    expect_vec(s.materials[0].albedo, Vec3(0.5f));
}

TEST(SceneParse, SectionsInAnyOrder) {
    // Shapes may come before the materials they name.
    apm::Scene s = load(R"(lights:
  - {type: point, position: [0, 5, 0]}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: b}
materials:
  a: {type: mirror}
  b: {type: diffuse}
seed: 3
)");
    EXPECT_EQ(s.objects[0].material, 1);
    EXPECT_EQ(s.seed, 3u);
}

TEST(SceneParse, MeshIsTriangulatedTransformedAndRelativeToTheSceneFile) {
    TempDir dir;
    // One quad face (split in two), one triangle, one zero-area triangle (dropped); a
    // missing .mtl must not matter.
    dir.write("sub/meshes/m.obj", R"(mtllib missing.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
f 1 2 3 4
f 1 2 5
f 1 2 2
)");
    std::string scene = dir.write("sub/s.yaml", R"(materials:
  white: {type: diffuse}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: white}
  - {type: mesh, file: meshes/m.obj, translate: [10, 0, 0], scale: [2, 3, 4], material: white}
lights:
  - {type: point, position: [0, 5, 0]}
)");
    apm::Scene s = apm::load_scene(scene);
    EXPECT_EQ(s.path, scene);
    ASSERT_EQ(s.triangles.size(), 3u);
    EXPECT_EQ(s.objects[1].kind, "mesh");
    EXPECT_EQ(s.objects[1].name, "mesh#1");
    for (const auto& t : s.triangles) EXPECT_EQ(t.object, 1);
    // The quad's two triangles (whichever diagonal splits it) cover its 2 x 3 image.
    float area = 0;
    for (int i = 0; i < 2; ++i) {
        const apm::Triangle& t = s.triangles[i];
        area += 0.5f * apm::length(apm::cross(t.v1 - t.v0, t.v2 - t.v0));
        for (Vec3 v : {t.v0, t.v1, t.v2}) {
            EXPECT_TRUE(v.x == 10 || v.x == 12) << v.x;
            EXPECT_TRUE(v.y == 0 || v.y == 3) << v.y;
            EXPECT_EQ(v.z, 0);
        }
    }
    EXPECT_FLOAT_EQ(area, 6);
    expect_vec(s.triangles[2].v0, {10, 0, 0});
    expect_vec(s.triangles[2].v1, {12, 0, 0});
    expect_vec(s.triangles[2].v2, {10, 0, 4});
    // A uniform scalar scale works too.
    apm::Scene u = apm::load_scene(scene, {{"shapes.1.scale", "0.5"}});
    expect_vec(u.triangles[2].v2, {10, 0, 0.5f});
}

TEST(SceneParse, ToString) {
    EXPECT_STREQ(apm::to_string(apm::Mode::Adaptive), "adaptive");
    EXPECT_STREQ(apm::to_string(apm::Mode::Conventional), "conventional");
    EXPECT_STREQ(apm::to_string(apm::Mode::Reference), "reference");
    EXPECT_STREQ(apm::to_string(apm::MaterialType::Diffuse), "diffuse");
    EXPECT_STREQ(apm::to_string(apm::MaterialType::Mirror), "mirror");
    EXPECT_STREQ(apm::to_string(apm::MaterialType::Dielectric), "dielectric");
    EXPECT_STREQ(apm::to_string(apm::MaterialType::Phong), "phong");
}

// ---------------------------------------------------------------------------
// Validation: one case per class of error, with the exact message and line:column.

struct ErrorCase {
    const char* name;
    std::string yaml;
    std::string want;
};

std::ostream& operator<<(std::ostream& os, const ErrorCase& c) { return os << c.name; }

class SceneErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(SceneErrors, MessageAndPosition) {
    EXPECT_EQ(error_of(GetParam().yaml), GetParam().want) << GetParam().yaml;
}

// kMinimal with its line `line` (1-based) replaced.
std::string minimal_with(int line, const std::string& text) {
    std::istringstream in(kMinimal);
    std::string out, l;
    for (int i = 1; std::getline(in, l); ++i) out += (i == line ? text : l) + "\n";
    return out;
}

std::string minimal_plus(const std::string& extra) {
    return std::string(kMinimal) + extra;
}

const std::string kSphere =
    "  - {type: sphere, center: [0, 0, 0], radius: 1, material: white}";

INSTANTIATE_TEST_SUITE_P(
    Validation, SceneErrors,
    ::testing::Values(
        // Unknown keys, at every level.
        ErrorCase{"UnknownTopLevelKey", minimal_plus("photon: {k: 5}\n"),
                  "t.yaml:7:1: unknown key 'photon' at top level"},
        ErrorCase{"UnknownSectionKey", minimal_plus("photons: {k: 5, kk: 6}\n"),
                  "t.yaml:7:17: unknown key 'kk' in photons"},
        ErrorCase{"UnknownShapeKey",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radus: 1, "
                               "material: white}"),
                  "t.yaml:4:39: unknown key 'radus' in sphere"},
        ErrorCase{"UnknownMaterialKeyForItsType",
                  minimal_with(2, "  white: {type: mirror, albedo: 0.5}"),
                  "t.yaml:2:25: unknown key 'albedo' in material 'white' (mirror)"},
        ErrorCase{"UnknownLightKey",
                  minimal_with(6, "  - {type: point, position: [0, 5, 0], radiance: 1}"),
                  "t.yaml:6:40: unknown key 'radiance' in point light"},
        ErrorCase{"DuplicateKey", minimal_plus("image: {width: 10, width: 20}\n"),
                  "t.yaml:7:20: duplicate key 'width' in image"},
        ErrorCase{
            "MissingRequiredKey",
            minimal_with(4, "  - {type: sphere, center: [0, 0, 0], material: white}"),
            "t.yaml:4:5: missing key 'radius' in sphere"},
        // Wrong types.
        ErrorCase{"StringForNumber",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: big, "
                               "material: white}"),
                  "t.yaml:4:47: radius of sphere must be a number, got 'big'"},
        ErrorCase{"QuotedNumberIsAString",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: \"1\", "
                               "material: white}"),
                  "t.yaml:4:47: radius of sphere must be a number, got the string \"1\""},
        ErrorCase{
            "ScalarForVector",
            minimal_with(4, "  - {type: sphere, center: 0, radius: 1, material: white}"),
            "t.yaml:4:28: center of sphere must be a list [x, y, z], got '0'"},
        ErrorCase{"VectorOfWrongLength",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0], radius: 1, "
                               "material: white}"),
                  "t.yaml:4:28: center of sphere must have 3 components, got 2"},
        ErrorCase{"VectorComponentNotANumber",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, y, 0], radius: 1, "
                               "material: white}"),
                  "t.yaml:4:32: center of sphere must be a number, got 'y'"},
        ErrorCase{"MapForNumber", minimal_plus("image:\n  width: {a: 1}\n"),
                  "t.yaml:8:10: image.width must be an integer, got a map"},
        ErrorCase{"NonIntegerForInteger", minimal_plus("photons: {k: 1.5}\n"),
                  "t.yaml:7:14: photons.k must be an integer, got '1.5'"},
        ErrorCase{
            "ColourOfWrongLength",
            minimal_with(2, "  white: {type: diffuse, albedo: [0.5, 0.5]}"),
            "t.yaml:2:34: albedo of material 'white' (diffuse) must have 3 components, "
            "got 2"},
        ErrorCase{"NotFinite",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: nan, "
                               "material: white}"),
                  "t.yaml:4:47: radius of sphere must be a finite number, got 'nan'"},
        ErrorCase{"UnknownEnumValue", minimal_plus("photons: {filter: gauss}\n"),
                  "t.yaml:7:19: photons.filter must be cone or none, got 'gauss'"},
        ErrorCase{
            "UnknownMode", minimal_plus("mode: fast\n"),
            "t.yaml:7:7: mode must be adaptive, conventional or reference, got 'fast'"},
        ErrorCase{"NegativeSeed", minimal_plus("seed: -1\n"),
                  "t.yaml:7:7: seed must be an integer in [0, 4294967295], got -1"},
        ErrorCase{"SectionNotAMap", minimal_plus("camera: [0, 0, 5]\n"),
                  "t.yaml:7:9: camera must be a map of keys, got a list of 3 items"},
        ErrorCase{
            "ShapesNotAList", minimal_with(4, "  sphere: 1"),
            "t.yaml:4:3: shapes must be a list of entries like - {type: sphere, ...}, "
            "got a map"},
        ErrorCase{
            "ShapeEntryNotAMap", minimal_with(4, "  - sphere"),
            "t.yaml:4:5: a shape must be a map like {type: sphere, ...}, got 'sphere'"},
        ErrorCase{
            "MaterialNotAMap", minimal_with(2, "  white: diffuse"),
            "t.yaml:2:10: material 'white' must be a map like {type: diffuse, albedo: "
            "0.8}, got 'diffuse'"},
        ErrorCase{"SceneNotAMap", "- a\n- b\n",
                  "t.yaml:1:1: a scene file must be a map of sections (image:, camera:, "
                  "shapes:, ...), got a list of 2 items"},
        // References and type names.
        ErrorCase{"UnknownMaterialReference",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: 1, "
                               "material: whte}"),
                  "t.yaml:4:60: unknown material 'whte' (defined: white)"},
        ErrorCase{
            "UnknownShapeType",
            minimal_with(4, "  - {type: cylinder, center: [0, 0, 0], material: white}"),
            "t.yaml:4:12: unknown shape type 'cylinder' (expected sphere, quad, box or "
            "mesh)"},
        ErrorCase{
            "MissingShapeType",
            minimal_with(4, "  - {center: [0, 0, 0], radius: 1, material: white}"),
            "t.yaml:4:5: missing key 'type' in shape (expected sphere, quad, box or "
            "mesh)"},
        ErrorCase{"UnknownLightType",
                  minimal_with(6, "  - {type: spot, position: [0, 5, 0]}"),
                  "t.yaml:6:12: unknown light type 'spot' (expected area or point)"},
        ErrorCase{"UnknownMaterialType", minimal_with(2, "  white: {type: metal}"),
                  "t.yaml:2:17: unknown material type 'metal' (expected diffuse, mirror, "
                  "dielectric or phong)"},
        // Ranges.
        ErrorCase{"NegativeRadius",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: -1, "
                               "material: white}"),
                  "t.yaml:4:47: radius of sphere must be in (0, 1e7] (the scene extent), "
                  "got -1"},
        ErrorCase{"ZeroRadius",
                  minimal_with(4,
                               "  - {type: sphere, center: [0, 0, 0], radius: 0, "
                               "material: white}"),
                  "t.yaml:4:47: radius of sphere must be in (0, 1e7] (the scene extent), "
                  "got 0"},
        ErrorCase{"ZeroMaxRadius", minimal_plus("photons:\n  max_radius: 0\n"),
                  "t.yaml:8:15: photons.max_radius must be in (0, 1e7] (the scene "
                  "extent), got 0"},
        ErrorCase{"FovTooLarge", minimal_plus("camera: {fov: 180}\n"),
                  "t.yaml:7:15: camera.fov must be in (0, 180) degrees, got 180"},
        ErrorCase{"FovZero", minimal_plus("camera: {fov: 0}\n"),
                  "t.yaml:7:15: camera.fov must be in (0, 180) degrees, got 0"},
        ErrorCase{"ZeroImageWidth", minimal_plus("image: {width: 0}\n"),
                  "t.yaml:7:16: image.width must be in [1, 16384], got 0"},
        ErrorCase{"NegativeImageHeight", minimal_plus("image: {height: -450}\n"),
                  "t.yaml:7:17: image.height must be in [1, 16384], got -450"},
        ErrorCase{"NegativePhotonCount", minimal_plus("photons: {global: -1}\n"),
                  "t.yaml:7:19: photons.global must be >= 0, got -1"},
        ErrorCase{"ZeroK", minimal_plus("photons: {k: 0}\n"),
                  "t.yaml:7:14: photons.k must be >= 1, got 0"},
        ErrorCase{"ConeKBelowOne", minimal_plus("photons: {cone_k: 0.5}\n"),
                  "t.yaml:7:19: photons.cone_k must be >= 1, got 0.5"},
        ErrorCase{
            "LightSamplesNotASquare", minimal_plus("sampling: {light_samples: 10}\n"),
            "t.yaml:7:27: sampling.light_samples must be a positive perfect square (1, "
            "4, 9, 16, ...), got 10"},
        ErrorCase{
            "LightSamplesZero", minimal_plus("sampling: {light_samples: 0}\n"),
            "t.yaml:7:27: sampling.light_samples must be a positive perfect square (1, "
            "4, 9, 16, ...), got 0"},
        ErrorCase{"AaZero", minimal_plus("sampling: {aa: 0}\n"),
                  "t.yaml:7:16: sampling.aa must be >= 1, got 0"},
        ErrorCase{"AlbedoAboveOne",
                  minimal_with(2, "  white: {type: diffuse, albedo: 1.5}"),
                  "t.yaml:2:34: albedo of material 'white' (diffuse) must be in [0, 1], "
                  "got 1.5"},
        ErrorCase{
            "PhongNotEnergyConserving",
            minimal_with(2, "  white: {type: phong, kd: 0.7, ks: 0.5}"),
            "t.yaml:2:10: kd + ks of material 'white' must not exceed 1 in any channel "
            "(energy conservation), got [1.2, 1.2, 1.2]"},
        // Geometry.
        ErrorCase{"ParallelQuadEdges",
                  minimal_with(4,
                               "  - {type: quad, corner: [0, 0, 0], edge1: [1, 0, 0], "
                               "edge2: [2, 0, 0], material: white}"),
                  "t.yaml:4:5: degenerate quad: edge1 and edge2 are zero or parallel"},
        ErrorCase{"ZeroQuadEdge",
                  minimal_with(4,
                               "  - {type: quad, corner: [0, 0, 0], edge1: [0, 0, 0], "
                               "edge2: [0, 1, 0], material: white}"),
                  "t.yaml:4:5: degenerate quad: edge1 and edge2 are zero or parallel"},
        ErrorCase{
            "BoxMinNotBelowMax",
            minimal_with(4,
                         "  - {type: box, min: [0, 1, 0], max: [1, 1, 1], "
                         "material: white}"),
            "t.yaml:4:38: box max must be greater than min on every axis, but on y max "
            "1 <= min 1"},
        ErrorCase{
            "DegenerateAreaLight",
            minimal_with(6,
                         "  - {type: area, corner: [0, 5, 0], edge1: [1, 0, 0], "
                         "edge2: [-1, 0, 0]}"),
            "t.yaml:6:5: degenerate area light: edge1 and edge2 are zero or parallel"},
        ErrorCase{"AreaLightCornerAndCenter",
                  minimal_with(6,
                               "  - {type: area, corner: [0, 5, 0], center: [0, 5, 0], "
                               "edge1: [1, 0, 0], edge2: [0, 0, 1]}"),
                  "t.yaml:6:45: area light takes corner or center, not both"},
        ErrorCase{"AreaLightWithoutPosition",
                  minimal_with(6, "  - {type: area, edge1: [1, 0, 0], edge2: [0, 0, 1]}"),
                  "t.yaml:6:5: missing key 'corner' (or 'center') in area light"},
        ErrorCase{"CameraLooksAtItself",
                  minimal_plus("camera: {position: [1, 2, 3], look_at: [1, 2, 3]}\n"),
                  "t.yaml:7:40: camera.look_at must differ from camera.position"},
        ErrorCase{"CameraUpAlongView",
                  minimal_plus("camera: {position: [0, 5, 0], look_at: [0, 0, 0]}\n"),
                  "t.yaml:7:9: camera.up must not be parallel to the view direction"},
        ErrorCase{"CameraUpAlongViewExplicit",
                  minimal_plus("camera: {position: [0, 0, 5], up: [0, 0, -2]}\n"),
                  "t.yaml:7:35: camera.up must not be parallel to the view direction"},
        // Lights that emit nothing, scenes without lights or shapes.
        ErrorCase{"ZeroRadiance",
                  minimal_with(6,
                               "  - {type: area, corner: [0, 5, 0], edge1: [1, 0, 0], "
                               "edge2: [0, 0, 1], radiance: [0, 0, 0]}"),
                  "t.yaml:6:83: area light emits nothing: radiance is zero"},
        ErrorCase{"NegativeRadiance",
                  minimal_with(6,
                               "  - {type: area, corner: [0, 5, 0], edge1: [1, 0, 0], "
                               "edge2: [0, 0, 1], radiance: [1, -1, 1]}"),
                  "t.yaml:6:87: radiance of area light must be >= 0, got -1"},
        ErrorCase{"ZeroIntensity",
                  minimal_with(6, "  - {type: point, position: [0, 5, 0], intensity: 0}"),
                  "t.yaml:6:51: point light emits nothing: intensity is zero"},
        ErrorCase{"NoLightsEmptyList", minimal_with(6, "  []"),
                  "t.yaml:6:3: scene has no lights"},
        ErrorCase{"NoLightsAtAll",
                  "materials:\n  white: {type: diffuse}\nshapes:\n" + kSphere + "\n",
                  "t.yaml:1:1: scene has no lights"},
        ErrorCase{"NoShapes", minimal_with(4, "  []"), "t.yaml:4:3: scene has no shapes"},
        ErrorCase{"EmptyFile", "", "t.yaml: scene has no shapes"},
        ErrorCase{"MissingMeshFile",
                  minimal_with(4, "  - {type: mesh, file: no/such.obj, material: white}"),
                  "t.yaml:4:24: mesh file 'no/such.obj' not found (looked for "
                  "'no/such.obj')"},
        // The parser's own errors keep its position.
        ErrorCase{"UnparsableYaml", minimal_plus("photons: {k: 5\n"),
                  "t.yaml:8:1: end of map flow not found"},
        ErrorCase{"BadIndentation", "materials:\n  white: {type: diffuse}\n bad: 1\n",
                  "t.yaml:3:2: end of map not found"}),
    [](const ::testing::TestParamInfo<ErrorCase>& info) { return info.param.name; });

TEST(SceneErrorsMore, PhotonCountsMayBeZero) {
    apm::Scene s = load(minimal_plus("photons: {caustic: 0, global: 0}\n"));
    EXPECT_EQ(s.photons.caustic, 0);
    EXPECT_EQ(s.photons.global, 0);
}

TEST(SceneErrorsMore, MissingSceneFileNamesTheFile) {
    EXPECT_EQ(error_of_file("no/such/scene.yaml"),
              "no/such/scene.yaml: scene file not found");
}

TEST(SceneErrorsMore, DirectoryIsNotASceneFile) {
    TempDir dir;
    EXPECT_EQ(error_of_file(dir.str()), dir.str() + ": scene file is a folder");
}

TEST(SceneErrorsMore, FileErrorsNameTheFileAsGiven) {
    TempDir dir;
    std::string path = dir.write("bad.yaml", minimal_plus("photons: {k: -3}\n"));
    EXPECT_EQ(error_of_file(path), path + ":7:14: photons.k must be >= 1, got -3");
}

TEST(SceneErrorsMore, BadMeshFiles) {
    TempDir dir;
    dir.write("empty.obj", "# no faces\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
    dir.write("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
    dir.write("degenerate.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    dir.write("badindex.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    dir.write("binary.obj", std::string("\x7f\x45\x4c\x46\x00\x01\xff\xfe", 8));
    auto scene_for = [&](const std::string& obj) {
        return dir.write("s.yaml", minimal_with(4, "  - {type: mesh, file: " + obj +
                                                       ", material: white}"));
    };
    for (const char* obj : {"empty.obj", "lines.obj", "degenerate.obj"})
        EXPECT_EQ(error_of_file(scene_for(obj)),
                  scene_for(obj) + ":4:24: mesh " + dir.file(obj) + " has no triangles");
    // Assimp's own message.
    EXPECT_EQ(error_of_file(scene_for("binary.obj")),
              scene_for("binary.obj") + ":4:24: mesh " + dir.file("binary.obj") +
                  ": OBJ-file is too small.");
    EXPECT_EQ(error_of_file(scene_for("badindex.obj")),
              scene_for("badindex.obj") + ":4:24: mesh " + dir.file("badindex.obj") +
                  ":4: '9' refers to no vertex (the file has 3 before this line and 3 in "
                  "all)");
    // A directory named like a mesh.
    fs::create_directories(dir.path() / "dir.obj");
    EXPECT_EQ(error_of_file(scene_for("dir.obj")),
              scene_for("dir.obj") +
                  ":4:24: mesh file 'dir.obj' is a folder (looked for '" +
                  dir.file("dir.obj") + "')");
}

// Nothing that is not a SceneError escapes, whatever the input.
TEST(SceneErrorsMore, GarbageNeverCrashes) {
    const std::vector<std::string> inputs = {
        "{",
        "[",
        "}",
        ": :",
        "- - -",
        "&a [*a]",
        "!!binary x",
        "? [a, b]\n: 1\n",
        "shapes: [{type: sphere, center: [0,0,0], radius: 1, material: [x]}]\n",
        "materials: {[a]: {type: diffuse}}\n",
        "shapes: [[1, 2]]\n",
        "lights: 5\n",
        "image: {width: 99999999999999999999}\n",
        "image: {width: 1e400}\n",
        "camera: {position: [.inf, 0, 0]}\n",
        "materials: {a: {type: [diffuse]}}\n",
        "\t\tmaterials:\n",
        std::string("a: \0b", 5),
        "*unknown_alias\n"};
    for (const auto& text : inputs) {
        try {
            load(text);
            ADD_FAILURE() << "loaded: " << text;
        } catch (const SceneError& e) {
            EXPECT_EQ(std::string(e.what()).rfind("t.yaml", 0), 0u) << e.what();
        } catch (...) {
            ADD_FAILURE() << "non-SceneError exception for: " << text;
        }
    }
}

TEST(SceneErrorsMore, IntegerOutOfRange) {
    EXPECT_EQ(
        error_of(minimal_plus("photons: {global: 99999999999}\n")),
        "t.yaml:7:19: photons.global must be an integer in [-2147483648, 2147483647], "
        "got 99999999999");
}

// ---------------------------------------------------------------------------
// --set overrides

TEST(SceneOverrides, ParseOverride) {
    Override o = apm::parse_override("shapes.2.radius=0.3");
    EXPECT_EQ(o.path, "shapes.2.radius");
    EXPECT_EQ(o.value, "0.3");
    o = apm::parse_override("materials.white.albedo=[0.5, 0.5, 0.5]");
    EXPECT_EQ(o.path, "materials.white.albedo");
    EXPECT_EQ(o.value, "[0.5, 0.5, 0.5]");
    o = apm::parse_override("shapes.0.name=a=b");  // the first '=' splits
    EXPECT_EQ(o.path, "shapes.0.name");
    EXPECT_EQ(o.value, "a=b");

    auto message = [](const std::string& text) {
        try {
            apm::parse_override(text);
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string("(parsed)");
    };
    EXPECT_EQ(message("image.width"),
              "--set image.width: expected KEY.PATH=VALUE, e.g. image.width=150");
    EXPECT_EQ(message("=5"), "--set =5: the key path before '=' is empty");
    EXPECT_EQ(message("image..width=5"),
              "--set image..width=5: empty key in the path "
              "'image..width'");
}

TEST(SceneOverrides, ValuesAfterSet) {
    const std::string yaml = R"(image: {width: 300, height: 450}
materials:
  white: {type: diffuse, albedo: 0.75}
shapes:
  - {type: sphere, center: [0, 0, 0], radius: 1, material: white}
  - {type: sphere, center: [3, 0, 0], radius: 1, material: white}
  - {type: sphere, center: [6, 0, 0], radius: 1, material: white}
lights:
  - {type: point, position: [0, 5, 0]}
)";
    apm::Scene s = load(yaml, {{"image.width", "150"},
                               {"photons.global", "20000"},
                               {"shapes.2.radius", "0.3"},
                               {"materials.white.albedo", "[0.5, 0.25, 0.125]"},
                               {"mode", "conventional"},
                               {"camera.position", "[1, 2, 3]"},
                               {"seed", "7"}});
    EXPECT_EQ(s.width, 150);
    EXPECT_EQ(s.height, 450);
    EXPECT_EQ(s.photons.global, 20000);
    EXPECT_EQ(s.photons.caustic, 25000);  // the rest of the created section: defaults
    EXPECT_FLOAT_EQ(s.spheres[2].radius, 0.3f);
    EXPECT_FLOAT_EQ(s.spheres[1].radius, 1);
    expect_vec(s.materials[0].albedo, {0.5f, 0.25f, 0.125f});
    EXPECT_EQ(s.mode, apm::Mode::Conventional);
    expect_vec(s.camera.position, {1, 2, 3});
    EXPECT_EQ(s.seed, 7u);
    // Settings report the effective values.
    EXPECT_EQ(s.settings["image"]["width"], 150);
    EXPECT_EQ(s.settings["photons"]["global"], 20000);
    EXPECT_EQ(s.settings["photons"]["k"], 100);
    EXPECT_EQ(s.settings["mode"], "conventional");
    EXPECT_EQ(s.settings["camera"]["position"], nlohmann::json::parse("[1, 2, 3]"));
    EXPECT_EQ(s.settings["seed"], 7);
}

TEST(SceneOverrides, CreatesMissingSectionAndLaterOverridesWin) {
    apm::Scene s = load(kMinimal, {{"photons.k", "5"}, {"photons.k", "9"}});
    EXPECT_EQ(s.photons.k, 9);
    EXPECT_EQ(s.photons.global, 500000);
}

TEST(SceneOverrides, AppliedBeforeValidation) {
    // The file alone is invalid; the override repairs it.
    std::string bad = minimal_with(4,
                                   "  - {type: sphere, center: [0, 0, 0], radius: -1, "
                                   "material: white}");
    EXPECT_NE(error_of(bad), "(loaded without error)");
    apm::Scene s = load(bad, {{"shapes.0.radius", "0.5"}});
    EXPECT_FLOAT_EQ(s.spheres[0].radius, 0.5f);
}

TEST(SceneOverrides, ReplacingAWholeEntryOrSection) {
    apm::Scene s = load(kMinimal, {{"shapes.0",
                                    "{type: box, min: [0, 0, 0], max: [1, 1, 1], "
                                    "material: white}"},
                                   {"sampling", "{aa: 2}"}});
    EXPECT_EQ(s.objects[0].kind, "box");
    EXPECT_EQ(s.quads.size(), 6u);
    EXPECT_EQ(s.sampling.aa, 2);
    EXPECT_EQ(s.sampling.light_samples, 64);
}

TEST(SceneOverrides, ErrorsNameTheOverride) {
    const std::string yaml = minimal_plus("image: {width: 300}\n");
    auto err = [&](const std::string& path, const std::string& value) {
        return error_of(yaml, {{path, value}});
    };
    EXPECT_EQ(err("shapes.0.radius", "-1"),
              "--set shapes.0.radius=-1: radius of sphere must be in (0, 1e7] (the scene "
              "extent), got -1");
    EXPECT_EQ(err("image.width", "wide"),
              "--set image.width=wide: image.width must be an integer, got 'wide'");
    EXPECT_EQ(
        err("materials.white.albedo", "[0.5, 0.5]"),
        "--set materials.white.albedo=[0.5, 0.5]: albedo of material 'white' (diffuse) "
        "must have 3 components, got 2");
    EXPECT_EQ(err("materials.white.albedo", "[0.5, x, 0.5]"),
              "--set materials.white.albedo=[0.5, x, 0.5]: albedo of material 'white' "
              "(diffuse) must be a number, got 'x'");
    EXPECT_EQ(err("shapes.0.material", "nope"),
              "--set shapes.0.material=nope: unknown material 'nope' (defined: white)");
    EXPECT_EQ(err("shapes.3.radius", "1"),
              "--set shapes.3.radius=1: index 3 is past the end of 'shapes' (1 entry)");
    EXPECT_EQ(
        err("shapes.1", "{type: sphere}"),
        "--set shapes.1={type: sphere}: index 1 is past the end of 'shapes' (1 entry)");
    EXPECT_EQ(err("shapes.first.radius", "1"),
              "--set shapes.first.radius=1: 'shapes' is a list: 'first' is not an index");
    EXPECT_EQ(err("photons.kk", "3"), "--set photons.kk=3: unknown key 'kk' in photons");
    EXPECT_EQ(err("photonz.k", "3"),
              "--set photonz.k=3: unknown key 'photonz' at top level");
    EXPECT_EQ(err("image.width.x", "1"),
              "--set image.width.x=1: 'image.width' is '300', not a map");
    EXPECT_EQ(
        err("image.width", "[1, 2"),
        "--set image.width=[1, 2: value is not valid YAML: end of sequence flow not "
        "found");
    EXPECT_EQ(err("shapes.0", "{type: sphere, radus: 1}"),
              "--set shapes.0={type: sphere, radus: 1}: unknown key 'radus' in sphere");
    EXPECT_EQ(err("image.height", ""),
              "--set image.height=: image.height must be an integer, got nothing");
    // An error that the override did not cause still points into the file.
    EXPECT_EQ(error_of(minimal_plus("photons: {k: 0}\n"), {{"image.width", "10"}}),
              "t.yaml:7:14: photons.k must be >= 1, got 0");
}

TEST(SceneOverrides, OnAFileThatIsEmpty) {
    EXPECT_EQ(error_of("", {{"image.width", "10"}}), "t.yaml: scene has no shapes");
}

// ---------------------------------------------------------------------------
// The shipped scenes

TEST(ShippedScenes, AllLoad) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(kSource + "/scenes"))
        if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
    for (const char* want :
         {"cornell", "caustics", "penumbra", "glossy", "mesh", "furnace", "many_spheres"})
        EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
    for (const auto& name : names) {
        SCOPED_TRACE(name);
        std::string path = kSource + "/scenes/" + name + ".yaml";
        try {
            apm::Scene s = apm::load_scene(path);
            EXPECT_FALSE(s.objects.empty());
            EXPECT_FALSE(s.area_lights.empty() && s.point_lights.empty());
            // The feature scenes render fast; cornell and the weak case are the table's.
            if (name != "cornell" && name != "many_spheres") {
                EXPECT_LE(s.width * s.height, 200 * 150);
            }
        } catch (const SceneError& e) {
            ADD_FAILURE() << e.what();
        }
    }
}

// The six walls of a closed, axis-aligned room: each a full face of the bounding box,
// facing inwards, one per side. Returns the box.
void expect_closed_room(const std::vector<apm::Quad>& walls, Vec3& lo, Vec3& hi) {
    ASSERT_EQ(walls.size(), 6u);
    lo = Vec3(1e30f);
    hi = Vec3(-1e30f);
    for (const auto& q : walls)
        for (Vec3 p : {q.corner, q.corner + q.edge1, q.corner + q.edge2})
            lo = apm::vmin(lo, p), hi = apm::vmax(hi, p);
    const Vec3 mid = (lo + hi) * 0.5f, size = hi - lo;
    std::set<std::string> sides;
    for (const auto& q : walls) {
        Vec3 n = quad_normal(q), c = quad_center(q);
        EXPECT_GT(apm::dot(n, mid - c), 0) << "a wall faces outwards";
        int axis = std::fabs(n.x) > 0.999f ? 0 : std::fabs(n.y) > 0.999f ? 1 : 2;
        ASSERT_GT(std::fabs(n[axis]), 0.999f) << "walls are axis-aligned";
        // A full side: its area is the box's cross-section across that axis.
        float want = size.x * size.y * size.z / size[axis];
        EXPECT_NEAR(apm::length(apm::cross(q.edge1, q.edge2)), want, 1e-4f);
        EXPECT_NEAR(std::fabs(c[axis] - mid[axis]), size[axis] / 2, 1e-4f);
        sides.insert(std::string(n[axis] > 0 ? "+" : "-") + "xyz"[axis]);
    }
    EXPECT_EQ(sides.size(), 6u);
}

TEST(ShippedScenes, CornellIsThePapersScene) {
    apm::Scene s = apm::load_scene(kSource + "/scenes/cornell.yaml");
    EXPECT_EQ(s.width, 300);
    EXPECT_EQ(s.height, 450);
    EXPECT_EQ(s.photons.caustic, 25000);
    EXPECT_EQ(s.photons.global, 500000);
    EXPECT_EQ(s.sampling.light_samples, 64);
    EXPECT_EQ(s.sampling.aa, 4);
    EXPECT_EQ(s.mode, apm::Mode::Adaptive);
    ASSERT_TRUE(s.point_lights.empty());
    ASSERT_EQ(s.area_lights.size(), 1u);
    ASSERT_TRUE(s.triangles.empty());

    Vec3 lo, hi;
    expect_closed_room(s.quads, lo, hi);
    const Vec3 size = hi - lo;
    EXPECT_GT(size.y, size.x) << "taller than wide, like the portrait image";

    // Wall colours: white floor/ceiling/back/front, red left (-x), green right (+x).
    for (const auto& q : s.quads) {
        Vec3 n = quad_normal(q);
        const apm::MaterialSpec& m = s.materials[s.objects[q.object].material];
        ASSERT_EQ(m.type, apm::MaterialType::Diffuse);
        if (n.x > 0.5f) {  // the left wall, facing +x
            EXPECT_GT(m.albedo.x, 2 * m.albedo.y);
        } else if (n.x < -0.5f) {
            EXPECT_GT(m.albedo.y, 2 * m.albedo.x);
        } else {
            EXPECT_FLOAT_EQ(m.albedo.x, m.albedo.y);
            EXPECT_FLOAT_EQ(m.albedo.y, m.albedo.z);
        }
    }

    // Three spheres, diffuse + mirror + glass, resting on the floor inside the room.
    ASSERT_EQ(s.spheres.size(), 3u);
    std::multiset<apm::MaterialType> types;
    for (const auto& sp : s.spheres) {
        const apm::MaterialSpec& m = s.materials[s.objects[sp.object].material];
        types.insert(m.type);
        if (m.type == apm::MaterialType::Dielectric) EXPECT_FLOAT_EQ(m.ior, 1.5f);
        EXPECT_NEAR(sp.center.y - sp.radius, lo.y, 1e-4f) << "rests on the floor";
        for (int a : {0, 2}) {
            EXPECT_GT(sp.center[a] - sp.radius, lo[a]);
            EXPECT_LT(sp.center[a] + sp.radius, hi[a]);
        }
    }
    EXPECT_EQ(types, (std::multiset<apm::MaterialType>{apm::MaterialType::Diffuse,
                                                       apm::MaterialType::Mirror,
                                                       apm::MaterialType::Dielectric}));

    // The light: facing down, just under the ceiling, 1/4 to 1/3 of the room's width.
    const apm::AreaLight& L = s.area_lights[0];
    Vec3 ln = apm::normalize(apm::cross(L.edge1, L.edge2));
    EXPECT_LT(ln.y, -0.999f);
    for (Vec3 p : {L.corner, L.corner + L.edge1 + L.edge2}) {
        EXPECT_GT(hi.y - p.y, 1e-4f);
        EXPECT_LT(hi.y - p.y, 1e-2f);
        EXPECT_GT(p.x, lo.x);
        EXPECT_LT(p.x, hi.x);
        EXPECT_GT(p.z, lo.z);
        EXPECT_LT(p.z, hi.z);
    }
    float across = std::max(apm::length(L.edge1), apm::length(L.edge2)) / size.x;
    EXPECT_GE(across, 0.25f);
    EXPECT_LE(across, 1.0f / 3);

    // Floor radiance right under the light, direct light only: albedo * E / pi with
    // E = integral of L cos cos / r^2 over the light (midpoint rule).
    const Vec3 c = L.corner + (L.edge1 + L.edge2) * 0.5f;
    const Vec3 x{c.x, lo.y, c.z};
    const int n = 64;
    const float dA = apm::length(apm::cross(L.edge1, L.edge2)) / (n * n);
    double E = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            Vec3 p = L.corner + L.edge1 * ((i + 0.5f) / n) + L.edge2 * ((j + 0.5f) / n);
            Vec3 d = p - x;
            float r2 = apm::dot(d, d);
            Vec3 w = d / std::sqrt(r2);
            E += L.radiance.y * w.y * apm::dot(w, ln * -1.0f) / r2 * dA;
        }
    const apm::MaterialSpec* floor = nullptr;
    for (const auto& q : s.quads)
        if (quad_normal(q).y > 0.5f) floor = &s.materials[s.objects[q.object].material];
    ASSERT_NE(floor, nullptr);
    double radiance = floor->albedo.y * E / M_PI;
    EXPECT_GE(radiance, 0.3);
    EXPECT_LE(radiance, 0.8);

    // The camera: inside the room, in its front half, looking at the back wall (-z).
    const apm::CameraSpec& cam = s.camera;
    for (int a = 0; a < 3; ++a) {
        EXPECT_GT(cam.position[a], lo[a]);
        EXPECT_LT(cam.position[a], hi[a]);
    }
    EXPECT_GT(cam.position.z, (lo.z + hi.z) / 2);
    Vec3 view = apm::normalize(cam.look_at - cam.position);
    EXPECT_LT(view.z, -0.9f);
}

TEST(ShippedScenes, FurnaceIsAClosedHalfAlbedoBoxWithALightInside) {
    apm::Scene s = apm::load_scene(kSource + "/scenes/furnace.yaml");
    Vec3 lo, hi;
    expect_closed_room(s.quads, lo, hi);
    EXPECT_TRUE(s.spheres.empty());
    EXPECT_TRUE(s.triangles.empty());
    for (const auto& o : s.objects) {
        const apm::MaterialSpec& m = s.materials[o.material];
        EXPECT_EQ(m.type, apm::MaterialType::Diffuse);
        expect_vec(m.albedo, Vec3(0.5f));
    }
    EXPECT_TRUE(s.area_lights.empty());
    ASSERT_EQ(s.point_lights.size(), 1u);
    for (int a = 0; a < 3; ++a) {
        EXPECT_GT(s.point_lights[0].position[a], lo[a]);
        EXPECT_LT(s.point_lights[0].position[a], hi[a]);
    }
}

TEST(ShippedScenes, FeatureScenesHoldTheirFeature) {
    auto material_of = [](const apm::Scene& s, int object) -> const apm::MaterialSpec& {
        return s.materials[s.objects[object].material];
    };
    apm::Scene caustics = apm::load_scene(kSource + "/scenes/caustics.yaml");
    ASSERT_EQ(caustics.spheres.size(), 1u);
    EXPECT_EQ(material_of(caustics, caustics.spheres[0].object).type,
              apm::MaterialType::Dielectric);
    EXPECT_GT(caustics.spheres[0].center.y, caustics.spheres[0].radius) << "floats";
    EXPECT_GT(caustics.photons.caustic, 0);

    apm::Scene penumbra = apm::load_scene(kSource + "/scenes/penumbra.yaml");
    ASSERT_EQ(penumbra.area_lights.size(), 1u);
    ASSERT_EQ(penumbra.quads.size(), 2u);
    const apm::AreaLight& L = penumbra.area_lights[0];
    EXPECT_LT(apm::cross(L.edge1, L.edge2).y, 0) << "the light faces down";
    const apm::Quad& occ = penumbra.quads[1];
    EXPECT_FLOAT_EQ(apm::length(occ.edge1), apm::length(occ.edge2)) << "square occluder";
    EXPECT_LT(apm::length(occ.edge1), apm::length(L.edge1)) << "smaller than the light";

    apm::Scene glossy = apm::load_scene(kSource + "/scenes/glossy.yaml");
    std::set<float> exponents;
    for (const auto& sp : glossy.spheres) {
        const apm::MaterialSpec& m = material_of(glossy, sp.object);
        EXPECT_EQ(m.type, apm::MaterialType::Phong);
        exponents.insert(m.exponent);
    }
    EXPECT_GE(exponents.size(), 3u);

    apm::Scene mesh = apm::load_scene(kSource + "/scenes/mesh.yaml");
    EXPECT_EQ(mesh.triangles.size(), 20u);  // the icosahedron
    float min_y = 1e30f;
    for (const auto& t : mesh.triangles)
        min_y = std::min({min_y, t.v0.y, t.v1.y, t.v2.y});
    EXPECT_NEAR(min_y, 0, 1e-3f) << "rests on the floor";
}

// ---------------------------------------------------------------------------
// docs/SCENE_FORMAT.md documents every key.

TEST(SceneDocs, FormatDocumentsEverySetting) {
    std::ifstream in(kSource + "/docs/SCENE_FORMAT.md");
    ASSERT_TRUE(in) << "docs/SCENE_FORMAT.md is missing";
    std::stringstream doc;
    doc << in.rdbuf();
    const std::string text = doc.str();
    apm::Scene s = load(kMinimal);
    std::vector<std::string> keys;
    for (const auto& [section, value] : s.settings.items()) {
        keys.push_back(section);
        if (value.is_object())
            for (const auto& [key, v] : value.items()) keys.push_back(key);
    }
    // The keys of materials, shapes and lights (not part of settings).
    for (const char* k :
         {"materials", "shapes",  "lights",   "albedo",     "reflectance", "ior",
          "tint",      "kd",      "ks",       "exponent",   "center",      "radius",
          "corner",    "edge1",   "edge2",    "min",        "max",         "file",
          "translate", "scale",   "material", "name",       "radiance",    "position",
          "intensity", "diffuse", "mirror",   "dielectric", "phong",       "sphere",
          "quad",      "box",     "mesh",     "area",       "point"})
        keys.push_back(k);
    for (const auto& k : keys)
        EXPECT_NE(text.find("`" + k + "`"), std::string::npos)
            << "`" << k << "` undocumented";
}
