// Mitsuba 3 XML scenes: tests/bench/cornell.xml (the hand-written Mitsuba twin of
// scenes/cornell.yaml) compiles to the same kernel scene and renders the same image.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/render/compile.h"
#include "tests/support/files.h"
#include "tests/support/render.h"
#include "tests/support/run.h"

using apm::compile_scene;
using apm::CompiledScene;
using apm::load_scene;
using apm::Override;
using apm::RenderResult;

namespace {

const std::string kXml = std::string(APM_SOURCE_DIR) + "/tests/bench/cornell.xml";
const std::string kYaml = std::string(APM_SOURCE_DIR) + "/scenes/cornell.yaml";

void expect_near(apm::abi::Float3 a, apm::abi::Float3 b, const char* what, size_t i) {
    EXPECT_NEAR(a.x, b.x, 1e-6) << what << " " << i;
    EXPECT_NEAR(a.y, b.y, 1e-6) << what << " " << i;
    EXPECT_NEAR(a.z, b.z, 1e-6) << what << " " << i;
}

}  // namespace

TEST(MitsubaXml, CornellCompilesToTheSameSceneAsTheYaml) {
    const CompiledScene x = compile_scene(load_scene(kXml));
    const CompiledScene y = compile_scene(load_scene(kYaml));
    ASSERT_EQ(x.prims.size(), y.prims.size());
    for (size_t i = 0; i < x.prims.size(); ++i) {
        EXPECT_EQ(x.prims[i].type, y.prims[i].type) << i;
        EXPECT_EQ(x.prims[i].material, y.prims[i].material) << i;
        EXPECT_EQ(x.prims[i].object, y.prims[i].object) << i;
        expect_near(x.prims[i].p0, y.prims[i].p0, "p0", i);
        expect_near(x.prims[i].e1, y.prims[i].e1, "e1", i);
        expect_near(x.prims[i].e2, y.prims[i].e2, "e2", i);
        expect_near(x.prims[i].n, y.prims[i].n, "n", i);
    }
    ASSERT_EQ(x.materials.size(), y.materials.size());
    for (size_t i = 0; i < x.materials.size(); ++i) {
        EXPECT_EQ(x.materials[i].type, y.materials[i].type) << i;
        expect_near(x.materials[i].color0, y.materials[i].color0, "color0", i);
        expect_near(x.materials[i].color1, y.materials[i].color1, "color1", i);
        EXPECT_NEAR(x.materials[i].ior, y.materials[i].ior, 1e-6) << i;
        EXPECT_NEAR(x.materials[i].exponent, y.materials[i].exponent, 1e-6) << i;
        EXPECT_EQ(x.materials[i].light, y.materials[i].light) << i;
    }
    ASSERT_EQ(x.lights.size(), y.lights.size());
    for (size_t i = 0; i < x.lights.size(); ++i) {
        EXPECT_EQ(x.lights[i].type, y.lights[i].type);
        expect_near(x.lights[i].p0, y.lights[i].p0, "light p0", i);
        expect_near(x.lights[i].e1, y.lights[i].e1, "light e1", i);
        expect_near(x.lights[i].e2, y.lights[i].e2, "light e2", i);
        expect_near(x.lights[i].radiance, y.lights[i].radiance, "radiance", i);
    }
    EXPECT_EQ(x.camera.width, y.camera.width);
    EXPECT_EQ(x.camera.height, y.camera.height);
    expect_near(x.camera.origin, y.camera.origin, "camera origin", 0);
    expect_near(x.camera.forward, y.camera.forward, "camera forward", 0);
    expect_near(x.camera.right, y.camera.right, "camera right", 0);
    expect_near(x.camera.up, y.camera.up, "camera up", 0);
}

TEST(MitsubaXml, CornellRendersTheSameImageAsTheYaml) {
    // The YAML's own photon settings (Mitsuba's format has none) and small budgets.
    const std::vector<Override> small = {{"image.width", "24"},
                                         {"image.height", "36"},
                                         {"photons.max_radius", "0.06"},
                                         {"photons.global", "5000"},
                                         {"photons.caustic", "1000"},
                                         {"adaptive.global", "2000"},
                                         {"adaptive.caustic", "500"},
                                         {"sampling.light_samples", "4"},
                                         {"sampling.aa", "2"}};
    const RenderResult x = apm::test::render_file(kXml, small);
    const RenderResult y = apm::test::render_file(kYaml, small);
    ASSERT_EQ(x.frame.beauty.size(), y.frame.beauty.size());
    size_t differing = 0;
    for (size_t i = 0; i < x.frame.beauty.size(); ++i)
        differing += x.frame.beauty[i] != y.frame.beauty[i];
    EXPECT_EQ(differing, 0u);
    double sum = 0;
    for (float v : x.frame.beauty) sum += v;
    EXPECT_GT(sum, 0);  // not two black images
}

TEST(MitsubaXml, ConvertSubcommand) {
    apm::test::TempDir dir;
    const auto ok = apm::test::run(apm::test::engine_command(
        "convert '" + kXml + "' -o '" + dir.file("c.yaml") + "' --log-level error"));
    EXPECT_EQ(ok.code, 0) << ok.err;
    const apm::Scene s = load_scene(dir.file("c.yaml"));
    EXPECT_EQ(s.quads.size(), 6u);
    EXPECT_EQ(s.spheres.size(), 3u);
    // A refused scene: exit 1, one error line naming the XML line.
    const std::string bad = dir.write(
        "bad.xml", "<scene version=\"3.0.0\">\n<emitter type=\"envmap\"/>\n</scene>\n");
    const auto refused = apm::test::run(apm::test::engine_command(
        "convert '" + bad + "' -o '" + dir.file("bad.yaml") + "'"));
    EXPECT_EQ(refused.code, 1);
    EXPECT_EQ(refused.err.rfind("error: " + bad + ":2: unsupported emitter", 0), 0u)
        << refused.err;
    EXPECT_FALSE(std::filesystem::exists(dir.file("bad.yaml")));
}
