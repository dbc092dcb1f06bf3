// engine/scene: Mitsuba 3 XML scenes (docs/SCENE_FORMAT.md, "Mitsuba 3 XML scenes"):
// tests/bench/cornell.xml against scenes/cornell.yaml, every supported element in a small
// scene of its own, and every refused one with its line.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "engine/scene/mitsuba_xml.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"
#include "tests/support/vectors.h"

using apm::SceneError;
using apm::Vec3;

namespace {

const std::string kSource = APM_SOURCE_DIR;

// A scene around `body`: a 200 x 100 camera (unless `sensor` replaces it) and one point
// light (unless the body brings lights).
std::string scene_xml(const std::string& body, const std::string& sensor = "") {
    return "<scene version=\"3.0.0\">\n" +
           (sensor.empty() ? std::string("<sensor type=\"perspective\">\n"
                                         "  <float name=\"fov\" value=\"40\"/>\n"
                                         "  <film type=\"hdrfilm\">\n"
                                         "    <integer name=\"width\" value=\"200\"/>\n"
                                         "    <integer name=\"height\" value=\"100\"/>\n"
                                         "  </film>\n"
                                         "</sensor>\n")
                           : sensor) +
           "<emitter type=\"point\"><point name=\"position\" x=\"0\" y=\"5\" "
           "z=\"0\"/></emitter>\n" +
           body + "\n</scene>\n";
}

const std::string kSphere =
    "<shape type=\"sphere\"><float name=\"radius\" value=\"0.5\"/></shape>";

apm::Scene load(const std::string& xml) {
    return apm::load_mitsuba_scene_from_string(xml, "t.xml");
}

std::string error_of(const std::string& xml) {
    try {
        load(xml);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

// The 1-based line of the first occurrence of `needle` in `text`.
int line_of(const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    EXPECT_NE(at, std::string::npos) << needle;
    return 1 + int(std::count(text.begin(), text.begin() + long(at), '\n'));
}

using apm::test::expect_vec;

Vec3 unit(Vec3 v) { return apm::normalize(v); }

}  // namespace

TEST(MitsubaXml, CornellIsTheSameSceneAsTheYaml) {
    const apm::Scene x = apm::load_scene(kSource + "/tests/bench/cornell.xml");
    const apm::Scene y = apm::load_scene(kSource + "/scenes/cornell.yaml");
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    expect_vec(x.camera.position, y.camera.position);
    expect_vec(unit(x.camera.look_at - x.camera.position),
               unit(y.camera.look_at - y.camera.position));
    expect_vec(x.camera.up, y.camera.up);
    EXPECT_NEAR(x.camera.fov_deg, y.camera.fov_deg, 1e-6);
    ASSERT_EQ(x.materials.size(), y.materials.size());
    for (size_t i = 0; i < x.materials.size(); ++i) {
        const apm::MaterialSpec &a = x.materials[i], &b = y.materials[i];
        EXPECT_EQ(a.name, b.name);
        EXPECT_EQ(a.type, b.type) << a.name;
        expect_vec(a.albedo, b.albedo);
        expect_vec(a.reflectance, b.reflectance);
        expect_vec(a.tint, b.tint);
        EXPECT_NEAR(a.ior, b.ior, 1e-6);
    }
    ASSERT_EQ(x.objects.size(), y.objects.size());
    for (size_t i = 0; i < x.objects.size(); ++i) {
        EXPECT_EQ(x.objects[i].kind, y.objects[i].kind);
        EXPECT_EQ(x.objects[i].material, y.objects[i].material);
    }
    ASSERT_EQ(x.quads.size(), y.quads.size());
    for (size_t i = 0; i < x.quads.size(); ++i) {
        expect_vec(x.quads[i].corner, y.quads[i].corner);
        expect_vec(x.quads[i].edge1, y.quads[i].edge1);
        expect_vec(x.quads[i].edge2, y.quads[i].edge2);
        EXPECT_EQ(x.quads[i].object, y.quads[i].object);
    }
    ASSERT_EQ(x.spheres.size(), y.spheres.size());
    for (size_t i = 0; i < x.spheres.size(); ++i) {
        expect_vec(x.spheres[i].center, y.spheres[i].center);
        EXPECT_NEAR(x.spheres[i].radius, y.spheres[i].radius, 1e-6);
    }
    ASSERT_EQ(x.area_lights.size(), 1u);
    ASSERT_EQ(y.area_lights.size(), 1u);
    expect_vec(x.area_lights[0].corner, y.area_lights[0].corner);
    expect_vec(x.area_lights[0].edge1, y.area_lights[0].edge1);
    expect_vec(x.area_lights[0].edge2, y.area_lights[0].edge2);
    expect_vec(x.area_lights[0].radiance, y.area_lights[0].radiance);
    EXPECT_TRUE(x.point_lights.empty());
}

TEST(MitsubaXml, IgnoredElementsAreWarningsWithTheirLine) {
    const std::string xml = scene_xml(
        "<integrator type=\"path\"/>\n<sampler type=\"independent\"/>\n" + kSphere);
    const apm::MitsubaYaml y = apm::mitsuba_to_yaml(xml, "t.xml");
    ASSERT_EQ(y.warnings.size(), 2u);
    EXPECT_EQ(
        y.warnings[0].rfind(fmt::format("t.xml:{}: <integrator type=\"path\"> is ignored",
                                        line_of(xml, "<integrator")),
                            0),
        0u)
        << y.warnings[0];
    EXPECT_NE(y.warnings[1].find("<sampler type=\"independent\"> is ignored"),
              std::string::npos);
}

TEST(MitsubaXml, FieldOfViewAxes) {
    // 200 x 100: tan(v / 2) = tan(f / 2) * 100 / 200 on x, * 100 / sqrt(200^2 + 100^2) on
    // the diagonal; "smaller" is y here, "larger" x.
    const auto vfov = [](const std::string& axis) {
        const std::string sensor =
            "<sensor type=\"perspective\"><float name=\"fov\" value=\"60\"/>"
            "<string name=\"fov_axis\" value=\"" +
            axis +
            "\"/><film type=\"hdrfilm\"><integer name=\"width\" value=\"200\"/>"
            "<integer name=\"height\" value=\"100\"/></film></sensor>\n";
        return double(load(scene_xml(kSphere, sensor)).camera.fov_deg);
    };
    const double t = std::tan(30 * std::numbers::pi / 180);
    const double deg = 360 / std::numbers::pi;
    EXPECT_NEAR(vfov("y"), 60, 1e-5);
    EXPECT_NEAR(vfov("smaller"), 60, 1e-5);
    EXPECT_NEAR(vfov("x"), deg * std::atan(t * 0.5), 1e-5);
    EXPECT_NEAR(vfov("larger"), deg * std::atan(t * 0.5), 1e-5);
    EXPECT_NEAR(vfov("diagonal"), deg * std::atan(t * 100 / std::sqrt(50000.0)), 1e-5);
}

TEST(MitsubaXml, SensorToWorld) {
    const auto camera = [](const std::string& steps) {
        return load(scene_xml(kSphere,
                              "<sensor type=\"perspective\"><float name=\"fov\" "
                              "value=\"40\"/><transform name=\"to_world\">" +
                                  steps + "</transform></sensor>\n"))
            .camera;
    };
    // Mitsuba's camera looks along its local +z with +y up.
    const apm::CameraSpec look =
        camera("<lookat origin=\"1, 2, 3\" target=\"1, 2, 0\" up=\"0, 1, 0\"/>");
    expect_vec(look.position, {1, 2, 3});
    expect_vec(look.look_at, {1, 2, 0});
    const apm::CameraSpec turned =
        camera("<rotate y=\"1\" angle=\"90\"/><translate x=\"5\"/><scale value=\"2\"/>");
    expect_vec(turned.position, {10, 0, 0});
    expect_vec(unit(turned.look_at - turned.position), {1, 0, 0});
    expect_vec(unit(turned.up), {0, 1, 0});
    const apm::CameraSpec matrix =
        camera("<matrix value=\"1 0 0 4  0 0 -1 0  0 1 0 0  0 0 0 1\"/>");
    expect_vec(matrix.position, {4, 0, 0});
    expect_vec(unit(matrix.look_at - matrix.position), {0, -1, 0});
    expect_vec(unit(matrix.up), {0, 0, 1});
}

TEST(MitsubaXml, ShapesAndTheirTransforms) {
    apm::test::TempDir dir;
    const std::string obj = kSource + "/scenes/meshes/icosahedron.obj";
    const apm::Scene s = load(scene_xml(
        "<shape type=\"sphere\" id=\"ball\"><point name=\"center\" value=\"1, 0, 0\"/>"
        "<float name=\"radius\" value=\"0.5\"/><transform name=\"to_world\"><scale "
        "value=\"2\"/><translate y=\"1\"/></transform></shape>\n"
        "<shape type=\"rectangle\"><transform name=\"to_world\"><translate "
        "z=\"-3\"/></transform></shape>\n"
        "<shape type=\"rectangle\"><boolean name=\"flip_normals\" "
        "value=\"true\"/></shape>\n"
        "<shape type=\"cube\"/>\n"
        "<shape type=\"obj\"><string name=\"filename\" value=\"" +
        obj +
        "\"/><boolean name=\"face_normals\" value=\"true\"/><transform "
        "name=\"to_world\"><rotate x=\"1\" angle=\"90\"/></transform></shape>"));
    ASSERT_EQ(s.objects.size(), 5u);
    EXPECT_EQ(s.objects[0].name, "ball");
    expect_vec(s.spheres[0].center, {2, 1, 0});
    EXPECT_FLOAT_EQ(s.spheres[0].radius, 1);
    // The rectangle: [-1, 1]^2 at z = 0 facing +z, here moved to z = -3.
    expect_vec(s.quads[0].corner, {-1, -1, -3});
    expect_vec(unit(apm::cross(s.quads[0].edge1, s.quads[0].edge2)), {0, 0, 1});
    EXPECT_FLOAT_EQ(apm::length(apm::cross(s.quads[0].edge1, s.quads[0].edge2)), 4);
    expect_vec(unit(apm::cross(s.quads[1].edge1, s.quads[1].edge2)), {0, 0, -1});
    EXPECT_EQ(s.quads.size(), 2u + 6u);  // the cube's 6 faces
    EXPECT_EQ(s.objects[3].kind, "box");
    // The mesh, rotated about x by 90 degrees: (x, y, z) -> (x, -z, y).
    const apm::Scene plain = apm::load_scene_from_string(
        "materials: {w: {}}\nshapes:\n  - {type: mesh, file: " + obj +
            ", material: w}\nlights:\n  - {type: point, position: [0, 5, 0]}\n",
        "t.yaml");
    ASSERT_EQ(s.triangles.size(), plain.triangles.size());
    for (size_t i = 0; i < s.triangles.size(); ++i) {
        const Vec3 v = plain.triangles[i].v0;
        expect_vec(s.triangles[i].v0, {v.x, -v.z, v.y});
    }
    // The default BSDF is Mitsuba's: diffuse, reflectance 0.5.
    ASSERT_EQ(s.materials.size(), 1u);
    expect_vec(s.materials[0].albedo, Vec3(0.5f));
}

TEST(MitsubaXml, PlyShapeBecomesAMeshEntry) {
    const apm::MitsubaYaml y = apm::mitsuba_to_yaml(
        scene_xml("<shape type=\"ply\"><string name=\"filename\" value=\"m.ply\"/>"
                  "<boolean name=\"face_normals\" value=\"true\"/></shape>"),
        "t.xml");
    EXPECT_NE(y.yaml.find("- type: mesh\n    file: \"m.ply\""), std::string::npos)
        << y.yaml;
}

TEST(MitsubaXml, BsdfsAndEmitters) {
    const std::string xml = scene_xml(
        "<default name=\"r\" value=\"0.25\"/>\n"
        "<bsdf type=\"diffuse\" id=\"d\"><rgb name=\"reflectance\" value=\"$r, 0.5, "
        "0.75\"/></bsdf>\n"
        "<bsdf type=\"twosided\" id=\"two\"><bsdf type=\"conductor\"><rgb "
        "name=\"specular_reflectance\" value=\"0.9\"/></bsdf></bsdf>\n"
        "<bsdf type=\"dielectric\" id=\"water\"><string name=\"int_ior\" "
        "value=\"water\"/>"
        "<float name=\"ext_ior\" value=\"1\"/><rgb name=\"specular_transmittance\" "
        "value=\"0.5, 1, 1\"/></bsdf>\n"
        "<bsdf type=\"plastic\" id=\"p\"><rgb name=\"diffuse_reflectance\" "
        "value=\"0.8\"/>"
        "<float name=\"int_ior\" value=\"1.5\"/><float name=\"ext_ior\" "
        "value=\"1\"/></bsdf>\n"
        "<bsdf type=\"roughplastic\" id=\"rp\"><float name=\"alpha\" value=\"0.2\"/>"
        "<float name=\"int_ior\" value=\"1.5\"/><float name=\"ext_ior\" value=\"1\"/>"
        "<rgb name=\"specular_reflectance\" value=\"0.5\"/></bsdf>\n" +
        kSphere.substr(0, kSphere.size() - 8) + "<ref id=\"d\"/></shape>\n" +
        kSphere.substr(0, kSphere.size() - 8) +
        "<ref name=\"bsdf\" id=\"two\"/></shape>\n" +
        kSphere.substr(0, kSphere.size() - 8) + "<ref id=\"water\"/></shape>\n" +
        kSphere.substr(0, kSphere.size() - 8) + "<ref id=\"p\"/></shape>\n" +
        kSphere.substr(0, kSphere.size() - 8) + "<ref id=\"rp\"/></shape>\n" +
        "<shape type=\"rectangle\"><transform name=\"to_world\"><rotate x=\"1\" "
        "angle=\"90\"/><translate y=\"2\"/></transform><emitter type=\"area\"><rgb "
        "name=\"radiance\" value=\"3, 4, 5\"/></emitter><bsdf type=\"diffuse\"><rgb "
        "name=\"reflectance\" value=\"0\"/></bsdf></shape>\n"
        "<emitter type=\"point\"><spectrum name=\"intensity\" value=\"7\"/><transform "
        "name=\"to_world\"><translate value=\"1 2 3\"/></transform></emitter>");
    const apm::Scene s = load(xml);
    ASSERT_EQ(s.materials.size(), 5u);
    EXPECT_EQ(s.materials[0].name, "d");
    expect_vec(s.materials[0].albedo, {0.25f, 0.5f, 0.75f});
    EXPECT_EQ(s.materials[1].name, "two");
    EXPECT_EQ(s.materials[1].type, apm::MaterialType::Mirror);
    expect_vec(s.materials[1].reflectance, Vec3(0.9f));
    EXPECT_EQ(s.materials[2].type, apm::MaterialType::Dielectric);
    EXPECT_FLOAT_EQ(s.materials[2].ior, 1.333f);
    expect_vec(s.materials[2].tint, {0.5f, 1, 1});
    // plastic -> phong: F0 = ((1.5 - 1) / (1.5 + 1))^2 = 0.04; kd = rho_d (1 - F0),
    // ks = rho_s F0, exponent 2 / alpha^2 - 2 (alpha = 0.01 for smooth plastic).
    EXPECT_EQ(s.materials[3].type, apm::MaterialType::Phong);
    expect_vec(s.materials[3].kd, Vec3(0.8f * 0.96f));
    expect_vec(s.materials[3].ks, Vec3(0.04f));
    EXPECT_FLOAT_EQ(s.materials[3].exponent, 19998);
    expect_vec(s.materials[4].kd, Vec3(0.5f * 0.96f));
    expect_vec(s.materials[4].ks, Vec3(0.5f * 0.04f));
    EXPECT_FLOAT_EQ(s.materials[4].exponent, 48);
    // The rectangle turned to face -y... rotate x by 90: +z -> -y; at y = 2.
    ASSERT_EQ(s.area_lights.size(), 1u);
    const apm::AreaLight& l = s.area_lights[0];
    expect_vec(l.corner + (l.edge1 + l.edge2) * 0.5f, {0, 2, 0});
    expect_vec(unit(apm::cross(l.edge1, l.edge2)), {0, -1, 0});
    expect_vec(l.radiance, {3, 4, 5});
    ASSERT_EQ(s.point_lights.size(), 2u);
    expect_vec(s.point_lights[1].position, {1, 2, 3});
    expect_vec(s.point_lights[1].intensity, Vec3(7));
}

TEST(MitsubaXml, ConvertWritesYamlThatLoadsToTheSameScene) {
    apm::test::TempDir dir;
    const std::string yaml = apm::convert_mitsuba_file(
        kSource + "/tests/bench/cornell.xml", dir.file("c.yaml"));
    const apm::Scene from_yaml = apm::load_scene(dir.write("c.yaml", yaml));
    const apm::Scene from_xml = apm::load_scene(kSource + "/tests/bench/cornell.xml");
    EXPECT_EQ(from_yaml.quads.size(), from_xml.quads.size());
    EXPECT_EQ(from_yaml.settings, from_xml.settings);
    for (size_t i = 0; i < from_xml.quads.size(); ++i)
        expect_vec(from_yaml.quads[i].corner, from_xml.quads[i].corner, 0);
}

TEST(MitsubaXml, MeshPathsOfAConversionAreRelativeToTheYaml) {
    apm::test::TempDir dir;
    dir.write("a/m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string xml =
        dir.write("a/s.xml", scene_xml("<shape type=\"obj\"><string name=\"filename\" "
                                       "value=\"m.obj\"/><boolean name=\"face_normals\" "
                                       "value=\"true\"/></shape>"));
    const std::string yaml = apm::convert_mitsuba_file(xml, dir.file("b/s.yaml"));
    EXPECT_NE(yaml.find("file: \"../a/m.obj\""), std::string::npos) << yaml;
    EXPECT_EQ(apm::load_scene(dir.write("b/s.yaml", yaml)).triangles.size(), 1u);
}

// Every refused element: the message names it and its line.
TEST(MitsubaXml, UnsupportedContentNamesTheElementAndLine) {
    struct Case {
        std::string body, needle, message;
    };
    const std::string sphere_open = kSphere.substr(0, kSphere.size() - 8);
    const Case cases[] = {
        {"<texture type=\"bitmap\" id=\"t\"/>", "<texture",
         "<texture type=\"bitmap\" id=\"t\">: textures are not supported"},
        {"<bsdf type=\"diffuse\" id=\"d\">\n<texture name=\"reflectance\" "
         "type=\"checkerboard\"/></bsdf>",
         "<texture",
         "<texture type=\"checkerboard\" name=\"reflectance\">: textures are"},
        {"<emitter type=\"envmap\"/>", "<emitter type=\"envmap\"",
         "unsupported emitter <emitter type=\"envmap\"> (supported: area, point; "
         "apm-engine "
         "has no environment light)"},
        {"<emitter type=\"constant\"/>", "<emitter type=\"constant\"",
         "unsupported emitter <emitter type=\"constant\">"},
        {"<bsdf type=\"roughconductor\" id=\"r\"/>", "<bsdf",
         "unsupported BSDF <bsdf type=\"roughconductor\" id=\"r\">"},
        {"<bsdf type=\"roughdielectric\" id=\"r\"/>", "<bsdf",
         "unsupported BSDF <bsdf type=\"roughdielectric\" id=\"r\">"},
        {"<bsdf type=\"conductor\" id=\"gold\"><string name=\"material\" "
         "value=\"Au\"/></bsdf>",
         "<bsdf", "<bsdf type=\"conductor\" id=\"gold\">: only the perfect mirror"},
        {"<medium type=\"homogeneous\"/>", "<medium",
         "unsupported element <medium type=\"homogeneous\">"},
        {"<include filename=\"x.xml\"/>", "<include", "unsupported element <include>"},
        {"<shape type=\"disk\"/>", "<shape type=\"disk\"",
         "unsupported shape <shape type=\"disk\">"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\"/>\n<float "
         "name=\"radus\" value=\"1\"/></shape>",
         "radus",
         "unsupported property <float name=\"radus\"> of <shape type=\"sphere\">"},
        {"<bsdf type=\"diffuse\" id=\"d\">\n<spectrum name=\"reflectance\" "
         "value=\"400:0.1, 700:0.5\"/></bsdf>",
         "<spectrum", "spectra given by wavelength are not supported"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"$rad\"/></shape>",
         "$rad", "undefined parameter '$rad'"},
        {sphere_open + "\n<ref id=\"nothing\"/></shape>", "<ref",
         "<ref id=\"nothing\"> refers to no object declared before it"},
        {"<shape type=\"sphere\"><emitter type=\"area\"/></shape>",
         "<emitter type=\"area\"", "only a rectangle may emit"},
        {"<emitter type=\"spot\"/>", "<emitter type=\"spot\"",
         "unsupported emitter <emitter type=\"spot\">"},
        // The YAML loader's checks, at the XML line the value came from.
        {"<shape type=\"sphere\">\n<transform name=\"to_world\"><scale "
         "x=\"2\"/></transform>"
         "</shape>",
         "<transform", "transform of sphere must scale uniformly"},
        {"<bsdf type=\"diffuse\" id=\"d\">\n<rgb name=\"reflectance\" "
         "value=\"2\"/></bsdf>" +
             sphere_open + "<ref id=\"d\"/></shape>",
         "<rgb", "albedo of material 'd' (diffuse) must be in [0, 1], got 2"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"-1\"/></shape>",
         "value=\"-1\"", "radius of sphere must be in (0, 1e7]"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\"></shape>",
         "</shape>", "XML syntax error"},
    };
    for (const Case& c : cases) {
        const std::string xml = scene_xml(c.body);
        const std::string want = fmt::format("t.xml:{}: ", line_of(xml, c.needle));
        const std::string got = error_of(xml);
        EXPECT_EQ(got.rfind(want, 0), 0u) << got << "\nwant prefix " << want;
        EXPECT_NE(got.find(c.message), std::string::npos)
            << got << "\nwant " << c.message;
    }
    EXPECT_EQ(error_of("<scene version=\"3.0.0\">\n" + kSphere + "\n</scene>"),
              "t.xml:1: the scene has no <sensor type=\"perspective\">");
}

// The committed xml_fuzz corpus (tests/fuzz/corpus/xml) through the normal build: each
// input loads or fails with one short line.
TEST(MitsubaXml, FuzzCorpusLoadsOrFailsWithOneLine) {
    int files = 0;
    for (const auto& f :
         std::filesystem::directory_iterator(kSource + "/tests/fuzz/corpus/xml")) {
        SCOPED_TRACE(f.path().string());
        ++files;
        // Mesh paths in the corpus are relative to the repository root, as under
        // scripts/ci_fuzz.sh; tests run there too.
        try {
            apm::load_mitsuba_scene_from_string(apm::test::read_file(f.path()),
                                                "fuzz.xml");
        } catch (const SceneError& e) {
            const std::string m = e.what();
            EXPECT_EQ(m.find('\n'), std::string::npos) << m;
            EXPECT_LE(m.size(), 1024u) << m;
        }
    }
    EXPECT_GE(files, 3);
    // The seed of every supported element must load.
    EXPECT_NO_THROW(apm::load_mitsuba_scene_from_string(
        apm::test::read_file(kSource + "/tests/fuzz/corpus/xml/every_element.xml"),
        "every_element.xml"));
}
