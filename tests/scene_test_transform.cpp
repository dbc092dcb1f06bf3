// engine/scene: the `transform:` key of every shape (docs/SCENE_FORMAT.md, "Transforms"),
// checked against the same geometry placed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "engine/scene/scene.h"
#include "engine/scene/transform.h"
#include "tests/support/vectors.h"

using apm::SceneError;
using apm::Vec3;

namespace {

const std::string kSource = APM_SOURCE_DIR;

std::string scene_with(const std::string& shape) {
    return "materials:\n  white: {type: diffuse}\nshapes:\n" + shape +
           "\nlights:\n  - {type: point, position: [0, 5, 0]}\n";
}

apm::Scene load(const std::string& yaml) {
    return apm::load_scene_from_string(yaml, "t.yaml");
}

std::string error_of(const std::string& yaml) {
    try {
        load(yaml);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

using apm::test::expect_vec;

// A rotation about +y by `deg` degrees, written out by hand (not Rodrigues' formula):
// +z turns towards +x.
Vec3 rotate_y(Vec3 v, double deg) {
    const double a = deg * std::numbers::pi / 180, c = std::cos(a), s = std::sin(a);
    return {float(c * v.x + s * v.z), v.y, float(-s * v.x + c * v.z)};
}

}  // namespace

TEST(SceneTransform, RotatedQuadMatchesTheQuadRotatedByHand) {
    const apm::Scene s = load(scene_with(
        "  - {type: quad, corner: [1, 2, 3], edge1: [2, 0, 0], edge2: [0, 0, -1], "
        "material: white, transform: {rotate: {axis: [0, 2, 0], degrees: 30}}}"));
    ASSERT_EQ(s.quads.size(), 1u);
    expect_vec(s.quads[0].corner, rotate_y({1, 2, 3}, 30));
    expect_vec(s.quads[0].edge1, rotate_y({2, 0, 0}, 30));
    expect_vec(s.quads[0].edge2, rotate_y({0, 0, -1}, 30));
}

TEST(SceneTransform, RotatedMeshMatchesTheMeshRotatedByHand) {
    const std::string mesh =
        "  - {type: mesh, file: " + kSource +
        "/scenes/meshes/icosahedron.obj, scale: 2, translate: [0, 1, "
        "0], material: white";
    const apm::Scene plain = load(scene_with(mesh + "}"));
    const apm::Scene turned =
        load(scene_with(mesh + ", transform: [{rotate: {axis: [0, 1, 0], degrees: -75}}, "
                               "{translate: [0.5, 0, -2]}]}"));
    ASSERT_EQ(plain.triangles.size(), 20u);
    ASSERT_EQ(turned.triangles.size(), plain.triangles.size());
    const auto by_hand = [](Vec3 v) { return rotate_y(v, -75) + Vec3{0.5f, 0, -2}; };
    for (size_t i = 0; i < plain.triangles.size(); ++i) {
        expect_vec(turned.triangles[i].v0, by_hand(plain.triangles[i].v0), 2e-6f);
        expect_vec(turned.triangles[i].v1, by_hand(plain.triangles[i].v1), 2e-6f);
        expect_vec(turned.triangles[i].v2, by_hand(plain.triangles[i].v2), 2e-6f);
    }
}

TEST(SceneTransform, StepsApplyInListOrder) {
    // scale, then translate: 2 p + t; the other order would give 2 (p + t).
    const apm::Scene s = load(
        scene_with("  - {type: sphere, center: [1, 0, 0], radius: 0.5, material: white, "
                   "transform: [{scale: 2}, {translate: [0, 3, 0]}]}"));
    expect_vec(s.spheres[0].center, {2, 3, 0});
    EXPECT_FLOAT_EQ(s.spheres[0].radius, 1);
    const apm::Scene r = load(
        scene_with("  - {type: sphere, center: [1, 0, 0], radius: 0.5, material: white, "
                   "transform: [{translate: [0, 3, 0]}, {scale: 2}]}"));
    expect_vec(r.spheres[0].center, {2, 6, 0});
}

TEST(SceneTransform, MatrixIsRowByRowWithTheTranslationInTheLastColumn) {
    // A rotation by 90 degrees about +z, then the translation (10, 20, 30).
    const apm::Scene s = load(scene_with(
        "  - {type: quad, corner: [1, 0, 0], edge1: [1, 0, 0], edge2: [0, 1, 0], "
        "material: white, transform: {matrix: [0, -1, 0, 10,  1, 0, 0, 20,  0, 0, 1, 30, "
        " "
        "0, 0, 0, 1]}}"));
    expect_vec(s.quads[0].corner, {10, 21, 30});
    expect_vec(s.quads[0].edge1, {0, 1, 0});
    expect_vec(s.quads[0].edge2, {-1, 0, 0});
}

TEST(SceneTransform, BoxFacesStayOutwardUnderRotationAndMirroring) {
    for (const char* t :
         {"{rotate: {axis: [1, 1, 0], degrees: 40}}", "{scale: [-1, 2, 1]}"}) {
        const apm::Scene s = load(scene_with(
            std::string("  - {type: box, min: [-1, -1, -1], max: [1, 1, 1], material: "
                        "white, transform: ") +
            t + "}"));
        ASSERT_EQ(s.quads.size(), 6u) << t;
        for (const apm::Quad& q : s.quads) {
            // The box stays centred on the origin: each face's normal points away from
            // it.
            const Vec3 c = q.corner + (q.edge1 + q.edge2) * 0.5f;
            EXPECT_GT(apm::dot(apm::cross(q.edge1, q.edge2), c), 0) << t;
        }
    }
}

TEST(SceneTransform, MirroredQuadKeepsItsFrontSide) {
    // Mirroring x maps the plane z = 0 onto itself: the front (+z) must stay +z.
    const apm::Scene s = load(scene_with(
        "  - {type: quad, corner: [0, 0, 0], edge1: [1, 0, 0], edge2: [0, 1, 0], "
        "material: white, transform: {scale: [-1, 1, 1]}}"));
    const Vec3 n = apm::normalize(apm::cross(s.quads[0].edge1, s.quads[0].edge2));
    expect_vec(n, {0, 0, 1});
}

TEST(SceneTransform, UniformScaleAndRotationMoveASphere) {
    const apm::Scene s = load(scene_with(
        "  - {type: sphere, center: [0, 0, 1], radius: 1, material: white, transform: "
        "[{rotate: {axis: [0, 1, 0], degrees: 90}}, {scale: 3}]}"));
    expect_vec(s.spheres[0].center, {3, 0, 0}, 2e-6f);
    EXPECT_FLOAT_EQ(s.spheres[0].radius, 3);
}

TEST(SceneTransform, Errors) {
    const std::string sphere =
        "  - {type: sphere, center: [0, 0, 0], radius: 1, material: white, transform: ";
    EXPECT_EQ(error_of(scene_with(sphere + "{scale: [1, 2, 1]}}")),
              "t.yaml:4:78: transform of sphere must scale uniformly (a rotation, "
              "translation, mirror and one scale factor): a sphere cannot be stretched "
              "or sheared");
    EXPECT_EQ(error_of(scene_with(sphere + "[{translate: [1, 0, 0]}, {skew: 1}]}")),
              "t.yaml:4:104: unknown step 'skew' in transform of sphere (expected "
              "translate, rotate, scale or matrix)");
    EXPECT_EQ(error_of(scene_with(sphere + "{scale: 0}}")),
              "t.yaml:4:78: transform of sphere is singular (the determinant of its "
              "linear part is 0): it flattens the shape");
    EXPECT_EQ(error_of(scene_with(sphere + "{rotate: {axis: [0, 0, 0], degrees: 5}}}")),
              "t.yaml:4:87: axis of rotate of transform of sphere must not be zero");
    EXPECT_EQ(error_of(scene_with(sphere + "{rotate: {axis: [0, 0, 1]}}}")),
              "t.yaml:4:87: missing key 'degrees' in rotate of transform of sphere");
    EXPECT_EQ(
        error_of(scene_with(sphere + "{matrix: [1, 0, 0]}}")),
        "t.yaml:4:87: matrix of transform of sphere must be a list of 16 numbers (a "
        "4x4 matrix, row by row), got a list of 3 items");
    EXPECT_EQ(
        error_of(scene_with(
            sphere + "{matrix: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]}}")),
        "t.yaml:4:87: matrix of transform of sphere must be affine: its last row must be "
        "[0, 0, 0, 1]");
    EXPECT_EQ(error_of(scene_with(sphere + "{translate: [1, 0, 0], scale: 2}}")),
              "t.yaml:4:78: a step of transform of sphere must be a map of one key "
              "(translate, rotate, scale or matrix), got a map of 2 keys");
    EXPECT_EQ(
        error_of(
            scene_with("  - {type: quad, corner: [0, 0, 0], edge1: [1, 0, 0], edge2: "
                       "[0, 1, 0], material: white, transform: {translate: [9e6, 0, "
                       "0]}}\n  - {type: quad, corner: [9e6, 0, 0], edge1: [1, 0, 0], "
                       "edge2: [0, 1, 0], material: white, transform: {translate: "
                       "[9e6, 0, 0]}}")),
        "t.yaml:5:103: quad corner after the transform is outside the scene extent (|x| "
        "<= 1e7): [18000000, 0, 0]");
}
