// engine/scene: mesh files through Assimp (docs/SCENE_FORMAT.md, `mesh`): OBJ with its
// MTL colours, PLY, glTF 2.0 and STL copies of one mesh, and bad mesh files as one-line
// errors. The meshes are in tests/data/meshes/ (tetra.* are one tetrahedron in every
// format; two_colour_cube.obj has two MTL materials).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/scene/mesh_import.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"

namespace fs = std::filesystem;
using apm::SceneError;
using apm::test::TempDir;

namespace {

const std::string kMeshes = std::string(APM_SOURCE_DIR) + "/tests/data/meshes/";

// A scene of one mesh entry `mesh` (a YAML flow map) and a point light.
std::string scene_with(const std::string& mesh) {
    return "materials:\n  white: {type: diffuse}\nshapes:\n  - " + mesh +
           "\nlights:\n  - {type: point, position: [0, 5, 0]}\n";
}

apm::Scene load_mesh(const std::string& file, const std::string& extra = "") {
    return apm::load_scene_from_string(
        scene_with("{type: mesh, file: " + kMeshes + file + extra + "}"),
        kMeshes + "t.yaml");
}

std::string error_of(const std::string& yaml_path) {
    try {
        apm::load_scene(yaml_path);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
    for (size_t at = s.find(what); at != std::string::npos;
         at = s.find(what, at + with.size()))
        s.replace(at, what.size(), with);
    return s;
}

bool same(apm::Vec3 a, apm::Vec3 b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

// The tetrahedron every tetra.* file holds, as written by hand.
const apm::Vec3 kTetra[4] = {
    {-0.5f, 0, 0.25f}, {1.5f, 0, 0.25f}, {-0.5f, 1.25f, 0.25f}, {-0.5f, 0, 1}};
const int kTetraFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

// The importer's error for `bytes` read as the file `name`, or "(loaded)".
std::string import_error(const std::string& bytes, const std::string& name) {
    try {
        apm::import_mesh(bytes, name, name, false);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded)";
}

}  // namespace

TEST(SceneMesh, EveryFormatGivesTheSameTriangles) {
    const apm::Scene obj = load_mesh("tetra.obj", ", material: white");
    ASSERT_EQ(obj.triangles.size(), 4u);
    // Against the hand-written truth: same vertices, same order, same winding.
    for (int f = 0; f < 4; ++f) {
        const apm::Triangle& t = obj.triangles[f];
        EXPECT_TRUE(same(t.v0, kTetra[kTetraFaces[f][0]])) << f;
        EXPECT_TRUE(same(t.v1, kTetra[kTetraFaces[f][1]])) << f;
        EXPECT_TRUE(same(t.v2, kTetra[kTetraFaces[f][2]])) << f;
    }
    for (const char* file : {"tetra.ply", "tetra_binary.ply", "tetra.gltf", "tetra.glb",
                             "tetra.stl", "tetra_binary.stl"}) {
        SCOPED_TRACE(file);
        const apm::Scene s = load_mesh(file, ", material: white");
        ASSERT_EQ(s.triangles.size(), obj.triangles.size());
        for (size_t i = 0; i < s.triangles.size(); ++i) {
            EXPECT_TRUE(same(s.triangles[i].v0, obj.triangles[i].v0)) << i;
            EXPECT_TRUE(same(s.triangles[i].v1, obj.triangles[i].v1)) << i;
            EXPECT_TRUE(same(s.triangles[i].v2, obj.triangles[i].v2)) << i;
            EXPECT_EQ(s.triangles[i].object, 0);
        }
        ASSERT_EQ(s.objects.size(), 1u);
        EXPECT_EQ(s.objects[0].material, 0);
    }
}

TEST(SceneMesh, FormatIsReadFromTheBytesBeforeTheName) {
    // A PLY named .obj was misread as OBJ text ("has no triangles").
    TempDir dir;
    dir.write("ply_named.obj", apm::test::read_file(kMeshes + "tetra.ply"));
    const std::string yaml = dir.write(
        "s.yaml", scene_with("{type: mesh, file: ply_named.obj, material: white}"));
    EXPECT_EQ(apm::load_scene(yaml).triangles.size(), 4u);
}

TEST(SceneMesh, ObjMtlColoursAreOneMaterialAndObjectEach) {
    const apm::Scene s = load_mesh("two_colour_cube.obj", ", name: cube");
    ASSERT_EQ(s.triangles.size(), 12u);
    ASSERT_EQ(s.objects.size(), 2u);
    ASSERT_EQ(s.materials.size(), 3u);  // white, then the file's two
    EXPECT_EQ(s.objects[0].name, "cube/red");
    EXPECT_EQ(s.objects[1].name, "cube/blue");
    EXPECT_EQ(s.objects[0].kind, "mesh");
    const apm::MaterialSpec& red = s.materials[size_t(s.objects[0].material)];
    const apm::MaterialSpec& blue = s.materials[size_t(s.objects[1].material)];
    EXPECT_EQ(red.type, apm::MaterialType::Diffuse);
    EXPECT_TRUE(same(red.albedo, {0.8f, 0.1f, 0.1f}));
    EXPECT_TRUE(same(blue.albedo, {0.1f, 0.1f, 0.8f}));
    // Object ids follow the materials, so the edges between the colours are object
    // edges for the classification: the red faces are those along z and y.
    int red_count = 0;
    for (const apm::Triangle& t : s.triangles) {
        const apm::Vec3 n = cross(t.v1 - t.v0, t.v2 - t.v0);
        const bool along_x = std::fabs(n.x) > 0 && n.y == 0 && n.z == 0;
        EXPECT_EQ(t.object, along_x ? 1 : 0);
        red_count += t.object == 0;
    }
    EXPECT_EQ(red_count, 8);
}

TEST(SceneMesh, AMaterialKeyOverridesTheFileAndKeepsOneObject) {
    const apm::Scene s = load_mesh("two_colour_cube.obj", ", material: white");
    ASSERT_EQ(s.objects.size(), 1u);
    EXPECT_EQ(s.materials.size(), 1u);
    for (const apm::Triangle& t : s.triangles) EXPECT_EQ(t.object, 0);
}

TEST(SceneMesh, ObjectsAfterAMultiMaterialMeshKeepTheirIds) {
    const apm::Scene s = apm::load_scene_from_string(
        "materials:\n  white: {type: diffuse}\nshapes:\n"
        "  - {type: mesh, file: " +
            kMeshes +
            "two_colour_cube.obj}\n"
            "  - {type: sphere, center: [3, 0, 0], radius: 1, material: white}\n"
            "lights:\n  - {type: point, position: [0, 5, 0]}\n",
        kMeshes + "t.yaml");
    ASSERT_EQ(s.objects.size(), 3u);
    EXPECT_EQ(s.objects[1].kind, "sphere");
    EXPECT_EQ(s.spheres.at(0).object, 1);  // the entry's index; the cube's blue part is 2
    EXPECT_EQ(s.objects[2].name, "mesh#0/blue");
}

// ---------------------------------------------------------------------------
// Bad mesh files: one error line naming the scene entry and the file.

TEST(SceneMesh, BadFilesAreOneLineNamingTheFile) {
    TempDir dir("mesh");  // short: messages cut quoted paths to 80 bytes
    const std::string ply = apm::test::read_file(kMeshes + "tetra_binary.ply");
    const std::string glb = apm::test::read_file(kMeshes + "tetra.glb");
    const std::string stl = apm::test::read_file(kMeshes + "tetra_binary.stl");
    dir.write("truncated.ply", ply.substr(0, ply.size() - 20));
    const std::string ascii_ply = apm::test::read_file(kMeshes + "tetra.ply");
    dir.write("truncated_ascii.ply", ascii_ply.substr(0, ascii_ply.size() - 10));
    dir.write("truncated.glb", glb.substr(0, glb.size() / 2));
    dir.write("truncated.stl", stl.substr(0, stl.size() - 7));
    dir.write("malformed.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
    dir.write("missing_buffer.gltf",
              replace_all(apm::test::read_file(kMeshes + "tetra.gltf"), "tetra.bin",
                          "absent.bin"));
    dir.write("header_only.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
    dir.write("mesh.fbx", "Kaydara FBX Binary");
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    dir.write("no_mtl.obj", "mtllib absent.mtl\nusemtl red\n" + obj + "f 1 2 3\n");
    dir.write("undefined.mtl", "newmtl blue\nKd 0 0 1\n");
    dir.write("undefined.obj", "mtllib undefined.mtl\nusemtl red\n" + obj + "f 1 2 3\n");
    dir.write("bright.mtl", "newmtl sun\nKd 2 2 2\n");
    dir.write("bright.obj", "mtllib bright.mtl\nusemtl sun\n" + obj + "f 1 2 3\n");
    dir.write("plain.obj", obj + "f 1 2 3\n");

    struct Case {
        const char* file;
        const char* material;  // "" for none
        std::string message;   // after "FILE:4:24: mesh PATH"
    };
    const std::vector<Case> cases = {
        {"truncated.ply", "white",
         ":7: the header declares 4 'face' elements, more than the 80 bytes after it "
         "hold"},
        {"truncated_ascii.ply", "white", ""},
        {"truncated.glb", "white", ""},
        {"truncated.stl", "white", ""},
        {"malformed.gltf", "white", ""},
        {"missing_buffer.gltf", "white", ""},
        {"header_only.ply", "white", ": the header has no end_header line"},
        {"mesh.fbx", "white",
         ": unknown mesh format '.fbx' (expected .obj, .ply, .gltf, .glb or .stl)"},
        {"no_mtl.obj", "",
         ": cannot read its material library '" + dir.file("absent.mtl") + "' not found"},
        {"undefined.obj", "",
         ": usemtl 'red' names no material of its material libraries"},
        {"bright.obj", "",
         ": material 'sun' has the diffuse colour [2, 2, 2], outside [0, 1]"},
        {"plain.obj", "",
         ": has triangles without a material (an OBJ face before any usemtl, a PLY or "
         "STL file): give the mesh entry a material"},
        {"tetra_copy.stl", "", ""},
    };
    dir.write("tetra_copy.stl", stl);
    for (const Case& c : cases) {
        SCOPED_TRACE(c.file);
        const std::string entry =
            std::string("{type: mesh, file: ") + c.file +
            (*c.material ? std::string(", material: ") + c.material : "") + "}";
        const std::string yaml = dir.write("s.yaml", scene_with(entry));
        testing::internal::CaptureStdout();
        testing::internal::CaptureStderr();
        const std::string e = error_of(yaml);
        // Assimp's logger prints nothing.
        EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
        EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
        const std::string prefix = yaml + ":4:24: mesh " + dir.file(c.file);
        ASSERT_EQ(e.substr(0, prefix.size()), prefix) << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
        EXPECT_LE(e.size(), 400u) << e;
        if (!c.message.empty()) EXPECT_EQ(e.substr(prefix.size()), c.message);
    }
}

TEST(SceneMesh, ImporterMessagesAreOneLine) {
    // Straight through import_mesh, as the fuzz harness calls it.
    for (const std::string& bytes :
         {std::string("glTF\x02\0\0\0\xff\xff\xff\x7f", 12), std::string("solid x\n"),
          std::string(84, '\0'), std::string("ply\nformat ascii 1.0\nend_header\n")}) {
        try {
            // Or no triangles, which the loader reports ("has no triangles").
            EXPECT_TRUE(apm::import_mesh(bytes, "fuzz.stl", "fuzz", false).parts.empty());
        } catch (const SceneError& e) {
            const std::string m = e.what();
            EXPECT_EQ(m.substr(0, 6), "fuzz: ") << m;
            EXPECT_EQ(m.find('\n'), std::string::npos) << m;
        }
    }
}

TEST(SceneMesh, GlbLengthsMustFitTheFile) {
    // Assimp allocated a chunk's declared length first: 4 GB for a 525-byte file.
    auto error = [](const std::string& bytes) { return import_error(bytes, "m.glb"); };
    const std::string glb = apm::test::read_file(kMeshes + "tetra.glb");
    ASSERT_EQ(glb.substr(0, 4), "glTF");
    EXPECT_EQ(error(glb), "(loaded)");
    std::string huge = glb;
    huge.replace(12, 4, std::string("\xfe\xff\xff\xfb", 4));  // the JSON chunk's length
    EXPECT_EQ(error(huge),
              "m.glb: a GLB chunk at byte 12 declares 4227858430 bytes, more "
              "than the " +
                  std::to_string(glb.size() - 20) + " after it");
    EXPECT_EQ(error(glb.substr(0, 100)), "m.glb: the GLB header declares " +
                                             std::to_string(glb.size()) +
                                             " bytes, the file has 100");
    EXPECT_EQ(error("glTF\x02"), "m.glb: a GLB file of 5 bytes, shorter than its header");
}

TEST(SceneMesh, PlyElementCountsMustFitTheFile) {
    // Assimp allocated every declared vertex first: 11 GB for this header.
    auto error = [](const std::string& bytes) { return import_error(bytes, "m.ply"); };
    EXPECT_EQ(
        error("ply\nformat binary_big_endian 1.0\nelement vertex 1000000000\n"
              "property float x\nend_header\n"),
        "m.ply:3: the header declares 1000000000 'vertex' elements, more than the 0 "
        "bytes after it hold");
    // Binary: 4 vertices of 3 floats and 4 faces of a uchar count need 52 bytes at least;
    // the file has 100 (each face holds 3 ints too). One byte less than 52 fails.
    const std::string ply = apm::test::read_file(kMeshes + "tetra_binary.ply");
    const size_t header = ply.find("end_header\n") + 11;
    EXPECT_EQ(error(ply), "(loaded)");
    EXPECT_EQ(error(ply.substr(0, header + 51)),
              "m.ply:7: the header declares 4 'face' elements, more than the 51 bytes "
              "after it hold");
    EXPECT_EQ(error("ply\nformat ascii 1.0\nelement vertex x\n"),
              "m.ply:3: element count 'x' is not a whole number");
}
