// The viewer's data side, no X server: loading a render's files, the camera that
// projects photons, the pixel inspector, the stats rows, the option parsers and the
// re-render overrides.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>

#include "engine/output/writers.h"
#include "engine/render/camera.h"
#include "engine/render/compile.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"
#include "viewer/core/composite.h"
#include "viewer/core/inspector.h"
#include "viewer/core/render_data.h"
#include "viewer/core/rerender.h"
#include "viewer/core/stats_table.h"
#include "viewer/core/view_options.h"
#include "viewer/testing/synthetic.h"

namespace fs = std::filesystem;
using namespace apm::viewer;
namespace syn = apm::viewer::fixtures;
using apm::test::TempDir;

namespace {

constexpr int W = 24, H = 16;

std::string cornell() { return std::string(APM_SOURCE_DIR) + "/scenes/cornell.yaml"; }

}  // namespace

TEST(ViewerData, LoadsEveryLayerStatsAndPhotonsOfARender) {
    TempDir dir;
    auto s = syn::make_synthetic(W, H);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    RenderData d = load_render(exr);
    EXPECT_TRUE(d.warnings.empty()) << d.warnings.front();
    ASSERT_EQ(d.frame.width, W);
    ASSERT_EQ(d.frame.height, H);
    for (const auto& l : layers()) EXPECT_EQ(d.frame.*l.data, s.frame.*l.data) << l.name;
    EXPECT_EQ(d.stats, s.stats);
    EXPECT_EQ(d.caustic.size(), s.caustic.size());
    EXPECT_EQ(d.global.size(), s.global.size());
    ASSERT_TRUE(d.camera);
    EXPECT_EQ(d.projected.size(), syn::synthetic_photons().size());
    EXPECT_EQ(d.max_photon_depth, 3);
    EXPECT_EQ(d.max_density, 6.0f);
    EXPECT_EQ(d.label, "r.exr");
}

TEST(ViewerData, AMixedSetIsAWarning) {
    TempDir dir;
    RenderData a =
        load_render(syn::write_synthetic(syn::make_synthetic(W, H), dir.str(), "src"));
    // save_render writes a set with its SHA-256 manifest, as the engine does.
    save_render(a, dir.file("a/r.exr"));
    EXPECT_TRUE(load_render(dir.file("a/r.exr")).warnings.empty());
    a.frame.beauty[0] += 1.0f;  // another render's EXR in the set
    save_render(a, dir.file("b/r.exr"));
    fs::copy_file(dir.file("b/r.exr"), dir.file("a/r.exr"),
                  fs::copy_options::overwrite_existing);
    const RenderData mixed = load_render(dir.file("a/r.exr"));
    ASSERT_EQ(mixed.warnings.size(), 1u);
    EXPECT_EQ(mixed.warnings[0], "mixed set: " + dir.file("a/r.exr") +
                                     " is not the file " + dir.file("a/r.stats.json") +
                                     " describes (its SHA-256 differs)");
}

TEST(ViewerData, MissingSideFilesAreWarningsNotErrors) {
    TempDir dir;
    auto s = syn::make_synthetic(W, H);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    apm::OutputPaths p = apm::OutputPaths::from_exr(exr);
    fs::remove(p.stats);
    fs::remove(p.photons);
    RenderData d = load_render(exr);
    EXPECT_EQ(d.warnings.size(), 1u);  // the stats; the photon dump is opt-in
    EXPECT_FALSE(d.has_stats());
    EXPECT_FALSE(d.has_photons);
    EXPECT_FALSE(d.camera);
    PixelInspection pi = inspect_pixel(d, 1, 1);
    EXPECT_FALSE(pi.sub_samples);  // unknown without settings
    EXPECT_THROW(load_render(dir.str() + "/nothing.exr"), LoadError);
}

TEST(ViewerData, OnlyAnEXRIsARender) {
    TempDir dir;
    std::string exr = syn::write_synthetic(syn::make_synthetic(W, H), dir.str(), "r");
    const std::string png = apm::OutputPaths::from_exr(exr).png;  // exists
    ASSERT_TRUE(fs::exists(png));
    for (const std::string& path : {png, dir.str() + "/r", dir.str() + "/r.exr.txt"}) {
        try {
            load_render(path);
            ADD_FAILURE() << path << " loaded";
        } catch (const LoadError& e) {
            EXPECT_EQ(
                std::string(e.what()),
                path + " is not an EXR render (apm-viewer opens the .exr of a render)");
        }
    }
    fs::copy_file(exr, dir.str() + "/u.EXR");  // the case of the extension is free
    EXPECT_TRUE(load_render(dir.str() + "/u.EXR").valid());
}

TEST(ViewerData, EdgePhotonsNeedTheDumpOrAnInProcessRender) {
    TempDir dir;
    auto s = syn::make_synthetic(W, H);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    OverlayAvailability with_dump = overlay_availability(nullptr, Overlay::Photons);
    EXPECT_FALSE(with_dump.available);  // no render at all
    RenderData loaded = load_render(exr);
    with_dump = overlay_availability(&loaded, Overlay::Photons);
    EXPECT_TRUE(with_dump.available) << with_dump.reason;
    EXPECT_EQ(with_dump.hint, "");

    fs::remove(apm::OutputPaths::from_exr(exr).photons);
    RenderData no_dump = load_render(exr);
    EXPECT_TRUE(no_dump.warnings.empty()) << no_dump.warnings.front();
    ASSERT_TRUE(no_dump.camera);  // only the photons are missing
    OverlayAvailability without = overlay_availability(&no_dump, Overlay::Photons);
    EXPECT_FALSE(without.available);
    EXPECT_EQ(without.reason, "no photon dump");
    EXPECT_NE(without.hint.find("--dump-photons"), std::string::npos) << without.hint;
    EXPECT_TRUE(overlay_availability(&no_dump, Overlay::AA).available);
    // No photon is drawn even with the overlay asked for: the image is the one without.
    CompositeSettings on;
    on.style(Overlay::Photons).enabled = true;
    on.style(Overlay::Photons).opacity = 1;
    EXPECT_EQ(composite(no_dump, nullptr, on).rgba,
              composite(no_dump, nullptr, CompositeSettings()).rgba);
    EXPECT_NE(composite(loaded, nullptr, on).rgba,
              composite(loaded, nullptr, CompositeSettings()).rgba);

    // An in-process render hands its photons over in memory, with no file at all.
    apm::RenderResult result;
    result.frame = s.frame;
    result.stats = s.stats;
    result.caustic_photons = s.caustic;
    result.global_photons = s.global;
    RenderData in_process = render_data_from_result(std::move(result), "re-render 1", "");
    EXPECT_TRUE(in_process.exr_path.empty());
    EXPECT_TRUE(overlay_availability(&in_process, Overlay::Photons).available);
    EXPECT_EQ(in_process.projected.size(), syn::synthetic_photons().size());
}

TEST(ViewerData, CameraIsTheEnginesCompiledCamera) {
    apm::Scene scene =
        apm::load_scene(cornell(), {{"image.width", "150"}, {"image.height", "225"}});
    apm::CompiledScene cs = apm::compile_scene(scene);
    auto cam = camera_from_settings(scene.settings);
    ASSERT_TRUE(cam);
    EXPECT_EQ(cam->width, cs.camera.width);
    EXPECT_EQ(cam->height, cs.camera.height);
    // Bit for bit: the settings JSON round-trips the floats, and both sides call
    // make_camera.
    auto eq = [](apm::abi::Float3 a, apm::abi::Float3 b) {
        EXPECT_EQ(a.x, b.x);
        EXPECT_EQ(a.y, b.y);
        EXPECT_EQ(a.z, b.z);
    };
    eq(cam->origin, cs.camera.origin);
    eq(cam->forward, cs.camera.forward);
    eq(cam->right, cs.camera.right);
    eq(cam->up, cs.camera.up);
}

TEST(ViewerData, ProjectionInvertsThePixelDirection) {
    apm::abi::Camera cam = syn::synthetic_camera(W, H);
    const apm::Vec3 eye = apm::to_vec3(cam.origin);
    for (float x : {0.25f, 3.5f, 12.0f, 23.75f})
        for (float y : {0.5f, 7.25f, 15.5f}) {
            apm::Vec3 p = eye + apm::camera_direction(cam, x, y) * 2.5f;
            auto q = apm::project(cam, p);
            ASSERT_TRUE(q);
            EXPECT_NEAR(q->x, x, 1e-3);
            EXPECT_NEAR(q->y, y, 1e-3);
            EXPECT_EQ(apm::pixel_of(cam, p),
                      static_cast<int>(y) * W + static_cast<int>(x));
        }
    EXPECT_FALSE(apm::project(cam, eye - apm::to_vec3(cam.forward)));  // behind
    EXPECT_EQ(apm::pixel_of(cam, eye - apm::to_vec3(cam.forward)), -1);
    EXPECT_EQ(apm::pixel_of(cam, eye + apm::camera_direction(cam, -0.5f, 3.5f)), -1);
    EXPECT_EQ(apm::pixel_of(cam, eye + apm::camera_direction(cam, 3.5f, H + 0.5f)), -1);
    EXPECT_FALSE(camera_from_settings(nlohmann::json::object()));
}

// The viewer's camera, rebuilt from a real render's stats, sends the centre ray of
// every pixel back to that pixel.
TEST(ViewerData, PixelCentreRaysOfTheRenderCameraProjectOntoTheirPixel) {
    apm::Scene scene =
        apm::load_scene(cornell(), {{"image.width", "30"}, {"image.height", "45"}});
    auto cam = camera_from_settings(scene.settings);
    ASSERT_TRUE(cam);
    const apm::Vec3 eye = apm::to_vec3(cam->origin);
    for (int y = 0; y < cam->height; ++y)
        for (int x = 0; x < cam->width; ++x) {
            apm::Vec3 d = apm::camera_direction(*cam, x + 0.5f, y + 0.5f);
            ASSERT_EQ(apm::pixel_of(*cam, eye + d * 3.0f), y * cam->width + x)
                << x << "," << y;
        }
}

TEST(ViewerData, InspectorReportsValuesAndRefinementOfAPixel) {
    auto s = syn::make_synthetic(W, H);
    RenderData d;
    d.label = "syn";
    d.frame = s.frame;
    d.stats = s.stats;
    d.caustic = s.caustic;
    d.global = s.global;
    d.has_photons = true;
    prepare(d);

    PixelInspection p = inspect_pixel(d, 1, 1);  // AA, shadow and highlight (0.5)
    ASSERT_TRUE(p.inside);
    ASSERT_EQ(p.channels.size(), 21u);
    EXPECT_EQ(p.value("R"), syn::layer_value(0, 0, 1, 1));
    EXPECT_EQ(p.value("direct.G"), syn::layer_value(1, 1, 1, 1));
    EXPECT_EQ(p.value("caustic.B"), syn::layer_value(2, 2, 1, 1));
    EXPECT_EQ(p.value("indirect.R"), syn::layer_value(3, 0, 1, 1));
    EXPECT_EQ(p.value("refine.highlight"), 0.5f);
    EXPECT_EQ(p.value("photons.density"), 1.0f);
    EXPECT_TRUE(std::isnan(p.value("nope")));
    EXPECT_TRUE(p.aa_refined);
    EXPECT_TRUE(p.light_refined);
    EXPECT_EQ(p.sub_samples, 9);     // sampling.aa = 3, squared
    EXPECT_EQ(p.light_samples, 16);  // sampling.light_samples
    EXPECT_EQ(p.reason(), "AA supersampled; light oversampled: shadow, highlight");
    EXPECT_FALSE(p.neighbours.available);
    EXPECT_EQ(p.neighbours.message, "unknown scene file (pass --scene)");  // synthetic

    PixelInspection q = inspect_pixel(d, 10, 1);  // nothing refined
    EXPECT_FALSE(q.aa_refined);
    EXPECT_FALSE(q.light_refined);
    EXPECT_EQ(q.sub_samples, 1);
    EXPECT_EQ(q.light_samples, 1);
    EXPECT_EQ(q.reason(), "not refined");

    PixelInspection ph = inspect_pixel(d, 9, 6);
    EXPECT_EQ(ph.photons_caustic, 2);
    EXPECT_EQ(ph.photons_max_depth, 3);

    nlohmann::json j = to_json(p);
    EXPECT_EQ(j["layers"]["direct.G"].get<float>(), syn::layer_value(1, 1, 1, 1));
    EXPECT_EQ(j["samples"]["sub_samples"], 9);
    EXPECT_EQ(j["refined"]["light_causes"], nlohmann::json({"shadow", "highlight"}));
    EXPECT_EQ(j["neighbours"]["available"], false);
    EXPECT_FALSE(inspect_pixel(d, W, 0).inside);
}

TEST(ViewerData, StatsRowsFormatTable1) {
    auto s = syn::make_synthetic(W, H);
    auto row = [&](const std::string& path) {
        for (const auto& r : stats_rows())
            if (r.path == path) return format_row(r, s.stats);
        return std::string("no row ") + path;
    };
    EXPECT_EQ(row("mode"), "adaptive");
    EXPECT_EQ(row("photons.caustic.emitted"), "5,000");
    EXPECT_EQ(row("photons.global.emitted"), "100,000");
    EXPECT_EQ(row("rays.eye"), "1,234,567");
    EXPECT_EQ(row("pixels.light_oversampled"), "10 (2.6 %)");
    EXPECT_EQ(row("time_s.total"), "1.500");
    EXPECT_EQ(row("time_s.bvh"), "-");
}

namespace {

// The viewer's options from a command line (without the program name), or CLI11's
// one-line message of what is wrong with it.
struct Parsed {
    ViewerOptions options;
    std::string error;
};
Parsed parse(const std::string& command_line) {
    Parsed p;
    CLI::App app;
    add_viewer_options(app, p.options);
    try {
        app.parse(command_line);
    } catch (const CLI::ParseError& e) {
        p.error = e.what();
    }
    return p;
}

}  // namespace

TEST(ViewerData, OptionParsers) {
    Parsed p = parse(
        "r.exr --overlay aa,shadow --overlay photons --select 12,7 "
        "--window 640x480 --inspect 0,3");
    ASSERT_EQ(p.error, "");
    EXPECT_EQ(p.options.exr, "r.exr");  // --overlay takes one value, split at ','
    auto o = overlays_from_names(p.options.overlays);
    ASSERT_EQ(o.size(), 3u);
    EXPECT_EQ(o[0], Overlay::AA);
    EXPECT_EQ(o[1], Overlay::Shadow);
    EXPECT_EQ(o[2], Overlay::Photons);
    ASSERT_TRUE(p.options.select);
    EXPECT_EQ(p.options.select->x, 12);
    EXPECT_EQ(p.options.select->y, 7);
    EXPECT_EQ(p.options.window.x, 640);
    EXPECT_EQ(p.options.window.y, 480);
    ASSERT_TRUE(p.options.inspect);
    EXPECT_EQ(p.options.inspect->y, 3);
    EXPECT_FALSE(parse("r.exr").options.select);
    EXPECT_EQ(parse("r.exr").options.window.x, 1280);
    EXPECT_EQ(overlays_from_names({"all"}).size(), static_cast<size_t>(kOverlayCount));
    EXPECT_TRUE(overlays_from_names({"none"}).empty());

    EXPECT_EQ(parse("--select 12").error, "--select: 2 required X,Y missing");
    EXPECT_EQ(parse("--select 1,x").error, "--select: 'x' is not a whole number >= 0");
    EXPECT_EQ(parse("--select 1,2,3").error,
              "--select: At Most 2 required but received 3");
    EXPECT_EQ(parse("--window 0x5").error, "--window: '0' is not a whole number >= 1");
    EXPECT_NE(parse("--overlay aa,edges").error.find("edges"), std::string::npos);
    EXPECT_NE(parse("--layer nope").error.find("nope"), std::string::npos);
    EXPECT_NE(parse("--zoom 0").error, "");
    EXPECT_NE(parse("--opacity 2").error, "");
    EXPECT_EQ(parse("-v").options.effective_log_level(), "debug");
    EXPECT_EQ(parse("--quiet").options.effective_log_level(), "warning");
    EXPECT_EQ(parse("--log-level error --quiet").options.effective_log_level(), "error");

    ViewerOptions vo;
    vo.overlays = {"aa"};
    vo.opacity = 1;
    vo.exposure = -2;
    vo.layer = "refine.shadow";
    CompositeSettings cs = composite_settings(vo);
    EXPECT_TRUE(cs.style(Overlay::AA).enabled);
    EXPECT_FALSE(cs.style(Overlay::Shade).enabled);
    EXPECT_EQ(cs.style(Overlay::AA).opacity, 1.0f);
    EXPECT_EQ(cs.exposure, -2.0f);
    EXPECT_EQ(cs.layer, Layer::RefineShadow);
    vo.layer = "nope";
    EXPECT_THROW(composite_settings(vo), UsageError);
    vo.layer = "beauty";
    vo.overlays = {"edges"};
    EXPECT_THROW(composite_settings(vo), UsageError);
}

TEST(ViewerData, RerenderRepeatsTheRendersSettingsWithTheKnobsChanged) {
    // A render made with some --set, as its stats record it...
    apm::Scene first = apm::load_scene(
        cornell(),
        {{"image.width", "40"}, {"photons.max_radius", "0.05"}, {"seed", "7"}});
    const nlohmann::json& settings = first.settings;
    std::vector<int> values = knob_values(&settings);
    const auto& knobs = rerender_knobs();
    ASSERT_EQ(values.size(), knobs.size());
    nlohmann::json want = settings;
    for (size_t i = 0; i < knobs.size(); ++i) {
        if (knobs[i].key == "photons.global") values[i] = 1234;
        if (knobs[i].key == "mode") values[i] = 1;  // conventional
    }
    want["photons"]["global"] = 1234;
    want["mode"] = "conventional";
    // Stage toggles and the prediction order, set as --set would.
    ASSERT_TRUE(set_knob(values, "adaptive.aa", "false"));
    ASSERT_TRUE(set_knob(values, "adaptive.order", "2"));
    EXPECT_FALSE(set_knob(values, "photons.max_radius", "0.1"));  // not a knob
    EXPECT_THROW(set_knob(values, "adaptive.order", "3"), std::invalid_argument);
    EXPECT_THROW(set_knob(values, "sampling.aa", "4x"), std::invalid_argument);
    want["adaptive"]["aa"] = false;
    want["adaptive"]["order"] = 2;
    // ...is loaded again with every setting repeated and two knobs changed.
    apm::Scene again = apm::load_scene(cornell(), rerender_overrides(&settings, values));
    EXPECT_EQ(again.settings, want);

    // Without the base only the knobs apply: seed back to the file's.
    apm::Scene bare = apm::load_scene(cornell(), rerender_overrides(nullptr, values));
    EXPECT_EQ(bare.settings["seed"], 1);
    EXPECT_EQ(bare.settings["photons"]["global"], 1234);
    EXPECT_EQ(knob_yaml(knobs[0], 1), "conventional");
}

// Without settings the knobs take the engine's defaults: the values a scene file that
// sets none of them loads with.
TEST(ViewerData, KnobFallbacksAreTheEnginesSceneDefaults) {
    apm::Scene minimal = apm::load_scene_from_string(
        "materials:\n  m: {type: diffuse}\n"
        "shapes:\n  - {type: sphere, center: [0, 0, 0], radius: 1, material: m}\n"
        "lights:\n  - {type: point, position: [0, 3, 0], intensity: 1}\n",
        "minimal");
    EXPECT_EQ(apm::default_settings(), minimal.settings);
    EXPECT_EQ(knob_values(nullptr), knob_values(&minimal.settings));
    // A settings object that lacks a knob's key falls back to the default for it alone.
    nlohmann::json partial = minimal.settings;
    partial["photons"].erase("k");
    partial["image"]["width"] = 77;
    const std::vector<int> values = knob_values(&partial);
    auto value = [&](const std::string& key) {
        const auto& knobs = rerender_knobs();
        for (size_t i = 0; i < knobs.size(); ++i)
            if (knobs[i].key == key) return knob_yaml(knobs[i], values[i]);
        ADD_FAILURE() << "no knob " << key;
        return std::string();
    };
    EXPECT_EQ(value("photons.k"), std::to_string(apm::PhotonSettings{}.k));
    EXPECT_EQ(value("image.width"), "77");
    EXPECT_EQ(value("image.height"), std::to_string(apm::Scene{}.height));
    EXPECT_EQ(value("mode"), "adaptive");
}
