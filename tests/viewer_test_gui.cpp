// apm-viewer end to end: screenshots under Xvfb with Mesa's software OpenGL, the
// scripted inspector (--inspect), and renders of the engine, from its CLI and
// in-process through the re-render job.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include "engine/output/writers.h"
#include "tests/support/files.h"
#include "tests/support/images.h"
#include "tests/support/run.h"
#include "viewer/core/composite.h"
#include "viewer/core/inspector.h"
#include "viewer/core/render_data.h"
#include "viewer/core/rerender.h"
#include "viewer/testing/synthetic.h"

namespace fs = std::filesystem;
using namespace apm::viewer;
namespace syn = apm::viewer::fixtures;
using apm::test::CommandResult;
using apm::test::read_png;
using apm::test::RgbImage;
using apm::test::run;
using apm::test::TempDir;

namespace {

std::string viewer() { return std::string("'") + APM_VIEWER_EXE + "'"; }

// The viewer under a private X server (software OpenGL), unless one is given.
std::string under_x(const std::string& args) {
    std::string xvfb = APM_XVFB_RUN;
    EXPECT_FALSE(xvfb.empty()) << "xvfb-run not found (Debian package xvfb)";
    return xvfb + " -a -s '-screen 0 1600x1200x24' " + viewer() + " " + args;
}

// Checks a --no-ui screenshot at `zoom`: the AA overlay colour (opacity 1) exactly
// on the pixels whose refine.aa is set, the engine's own PNG preview everywhere else.
void expect_aa_overlay(const RgbImage& shot, const apm::Frame& frame,
                       const RgbImage& preview, int zoom) {
    ASSERT_EQ(shot.width, frame.width * zoom);
    ASSERT_EQ(shot.height, frame.height * zoom);
    ASSERT_EQ(preview.width, frame.width);
    const std::array<int, 3> magenta{255, 0, 255};
    int marked = 0, wrong = 0;
    for (int y = 0; y < shot.height; ++y)
        for (int x = 0; x < shot.width; ++x) {
            const int ix = x / zoom, iy = y / zoom;
            const bool set =
                frame.refine_aa[static_cast<size_t>(iy) * frame.width + ix] > 0;
            const auto want = set ? magenta : preview.at(ix, iy);
            marked += set;
            if (shot.at(x, y) != want && ++wrong <= 10)
                ADD_FAILURE() << "screen pixel " << x << "," << y << " (image " << ix
                              << "," << iy << ", refine.aa " << (set ? "set" : "0")
                              << ")";
        }
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(marked, 0);
}

}  // namespace

// ---- Synthetic render with a known refine.aa pattern ----

TEST(ViewerGui, ScreenshotShowsTheAAOverlayExactlyWhereRefineAAIsSet) {
    TempDir dir;
    auto s = syn::make_synthetic(40, 28);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    RgbImage preview = read_png(apm::OutputPaths::from_exr(exr).png);
    for (int zoom : {1, 3}) {
        std::string shot = dir.file("shot" + std::to_string(zoom) + ".png");
        const bool quiet = zoom == 3;
        CommandResult r = run(under_x(exr + " --no-ui --overlay aa --opacity 1 --zoom " +
                                      std::to_string(zoom) + " --screenshot " + shot +
                                      (quiet ? " --quiet" : "")));
        ASSERT_EQ(r.code, 0) << r.err;
        expect_aa_overlay(read_png(shot), s.frame, preview, zoom);
        const std::string line =
            fmt::format("screenshot {} ({} x {})\n", shot, 40 * zoom,
                        28 * zoom);  // an info line, off with --quiet
        EXPECT_EQ(r.err.find(line) != std::string::npos, !quiet) << r.err;
    }
}

TEST(ViewerGui, ScreenshotWithPanelsDrawsTheWholeWindow) {
    TempDir dir;
    auto s = syn::make_synthetic(40, 28);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    std::string b = syn::write_synthetic(s, dir.str(), "b");
    std::string shot = dir.file("ui.png");
    CommandResult r =
        run(under_x(exr + " --compare " + b +
                    " --overlay all --select 5,5 --window 900x600 --screenshot " + shot));
    ASSERT_EQ(r.code, 0) << r.err;
    RgbImage img = read_png(shot);
    ASSERT_EQ(img.width, 900);
    ASSERT_EQ(img.height, 600);
    std::set<std::array<int, 3>> colours;
    for (int y = 0; y < img.height; y += 3)
        for (int x = 0; x < img.width; x += 3) colours.insert(img.at(x, y));
    EXPECT_GT(colours.size(), 20u);  // panels, text and the image: not a blank frame
}

TEST(ViewerGui, InspectPrintsThePixelsValuesAsJson) {
    TempDir dir;
    auto s = syn::make_synthetic(40, 28);
    std::string exr = syn::write_synthetic(s, dir.str(), "r");
    CommandResult r = run(viewer() + " " + exr + " --inspect 1,1");  // no X server needed
    ASSERT_EQ(r.code, 0) << r.err;
    nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["pixel"]["x"], 1);
    EXPECT_EQ(j["inside"], true);
    const char* rgb[3] = {"R", "G", "B"};
    const char* prefix[4] = {"", "direct.", "caustic.", "indirect."};
    for (int l = 0; l < 4; ++l)
        for (int c = 0; c < 3; ++c)
            EXPECT_EQ(j["layers"][std::string(prefix[l]) + rgb[c]].get<float>(),
                      syn::layer_value(l, c, 1, 1));
    EXPECT_EQ(j["layers"]["refine.aa"], 1.0);
    EXPECT_EQ(j["layers"]["refine.shade"], 0.0);
    EXPECT_EQ(j["layers"]["refine.shadow"], 1.0);
    EXPECT_EQ(j["layers"]["refine.highlight"], 0.5);
    EXPECT_EQ(j["refined"]["aa"], true);
    EXPECT_EQ(j["refined"]["light_causes"], nlohmann::json({"shadow", "highlight"}));
    EXPECT_EQ(j["samples"]["sub_samples"], 9);
    EXPECT_EQ(j["samples"]["light_samples"], 16);
    EXPECT_EQ(j["neighbours"]["message"], "unknown scene file (pass --scene)");

    r = run(viewer() + " " + exr + " --inspect 20,1");  // nothing refined
    nlohmann::json k = nlohmann::json::parse(r.out);
    EXPECT_EQ(k["refined"]["aa"], false);
    EXPECT_EQ(k["samples"]["sub_samples"], 1);
    EXPECT_EQ(k["samples"]["light_samples"], 1);

    r = run(viewer() + " " + exr + " --inspect 40,0");
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(nlohmann::json::parse(r.out)["inside"], false);
    EXPECT_EQ(run(viewer() + " " + exr + " --inspect 4 2>/dev/null").code, 2);
    EXPECT_EQ(
        run(viewer() + " " + exr + " --overlay edges --inspect 1,1 2>/dev/null").code, 2);
}

TEST(ViewerGui, CommandLineErrorsAreOneLine) {
    TempDir dir;
    std::string exr = syn::write_synthetic(syn::make_synthetic(8, 6), dir.str(), "r");
    const std::string png = apm::OutputPaths::from_exr(exr).png;
    CommandResult r = run(viewer() + " " + png + " --inspect 1,1");
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(r.err,
              "error: " + png +
                  " is not an EXR render (apm-viewer opens the .exr of a render)\n");
    r = run(viewer() + " " + exr + " --select 1");
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err, "error: --select: 2 required X,Y missing\n");
    r = run(viewer() + " " + exr + " --window 640x0");
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.err, "error: --window: '0' is not a whole number >= 1\n");
}

// ---- A real render of the engine ----

class ViewerEngine : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir("engine");
        exr_ = dir_->file("cornell.exr");
        std::string cmd = apm::test::engine_command(
            std::string("render '") + APM_SOURCE_DIR +
            "/scenes/cornell.yaml' --quiet -o " + exr_ + " -o " +
            apm::OutputPaths::from_exr(exr_).png + " --dump-photons" +
            " --set image.width=30 --set image.height=45"
            " --set photons.global=5000 --set photons.caustic=2000"
            " --set adaptive.global=5000 --set adaptive.caustic=2000"
            " --set sampling.aa=2 --set sampling.light_samples=4");
        code_ = run(cmd).code;
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }
    void SetUp() override { ASSERT_EQ(code_, 0) << "apm-engine render failed"; }

    static TempDir* dir_;
    static std::string exr_;
    static int code_;
};
TempDir* ViewerEngine::dir_ = nullptr;
std::string ViewerEngine::exr_;
int ViewerEngine::code_ = -1;

TEST_F(ViewerEngine, InspectReportsTheEXRsChannels) {
    const apm::test::FloatImage img = apm::test::read_exr(exr_);
    const int x = 17, y = 31;
    CommandResult r = run(viewer() + " " + exr_ + " --inspect " + std::to_string(x) +
                          "," + std::to_string(y));
    ASSERT_EQ(r.code, 0) << r.err;
    nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_EQ(img.channels.size(), 21u);
    for (int c = 0; c < 20; ++c) {
        const std::string& name = img.channels[c];
        float want = img.at(x, y, c);
        ASSERT_TRUE(j["layers"].contains(name)) << name;
        EXPECT_EQ(j["layers"][name].get<float>(), want) << name;
    }
    const float aa = j["layers"]["refine.aa"].get<float>();
    EXPECT_EQ(j["samples"]["sub_samples"], aa > 0 ? 4 : 1);
    EXPECT_EQ(j["samples"]["settings"]["aa"], 2);
    EXPECT_EQ(j["samples"]["settings"]["light_samples"], 4);
}

TEST_F(ViewerEngine, ProjectedPhotonsAreTheEnginesDensityLayer) {
    RenderData d = load_render(exr_);
    ASSERT_TRUE(d.warnings.empty()) << d.warnings.front();
    ASSERT_TRUE(d.camera);
    std::vector<float> count(static_cast<size_t>(d.frame.width) * d.frame.height, 0);
    for (const auto& p : d.projected) count[p.pixel] += 1;
    double sum = 0, want = 0;
    int differ = 0;
    for (size_t i = 0; i < count.size(); ++i) {
        sum += count[i];
        want += d.frame.photon_density[i];
        differ += count[i] != d.frame.photon_density[i];
    }
    EXPECT_GT(want, 0);
    EXPECT_EQ(sum, want);
    EXPECT_EQ(differ, 0);
}

TEST_F(ViewerEngine, ScreenshotOfARenderFollowsItsRefineAA) {
    std::string shot = dir_->file("engine_shot.png");
    CommandResult r = run(under_x(
        exr_ + " --no-ui --overlay aa --opacity 1 --zoom 2 --screenshot " + shot));
    ASSERT_EQ(r.code, 0) << r.err;
    RenderData d = load_render(exr_);
    expect_aa_overlay(read_png(shot), d.frame,
                      read_png(apm::OutputPaths::from_exr(exr_).png), 2);
}

namespace {

bool wait_for(const RenderJob& job, double seconds) {
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (job.running() && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return !job.running();
}

}  // namespace

TEST_F(ViewerEngine, RerenderJobRendersInProcessWithTheKnobsChanged) {
    RenderData base = load_render(exr_);
    const nlohmann::json* settings = json_at(base.stats, "settings");
    ASSERT_TRUE(settings);
    std::vector<int> values = knob_values(settings);
    const auto& knobs = rerender_knobs();
    for (size_t i = 0; i < knobs.size(); ++i) {
        if (knobs[i].key == "image.width") values[i] = 20;
        if (knobs[i].key == "image.height") values[i] = 30;
        if (knobs[i].key == "sampling.aa") values[i] = 1;  // no supersampling at all
    }
    RenderJob job;
    RenderRequest req;
    req.scene_path = std::string(APM_SOURCE_DIR) + "/scenes/cornell.yaml";
    req.overrides = rerender_overrides(settings, values);
    req.label = "re-render 1";
    ASSERT_TRUE(job.start(req));
    EXPECT_FALSE(job.start(req));  // one at a time
    ASSERT_TRUE(wait_for(job, 600));
    ASSERT_TRUE(job.finished());
    EXPECT_EQ(job.progress(), 1.0);
    std::optional<RenderData> d = job.take_result();
    ASSERT_TRUE(d) << job.error();
    EXPECT_EQ(d->label, "re-render 1");
    EXPECT_EQ(d->frame.width, 20);
    EXPECT_EQ(d->frame.height, 30);
    EXPECT_EQ(d->stats["settings"]["sampling"]["aa"], 1);
    EXPECT_EQ(d->stats["settings"]["photons"]["global"], 5000);  // repeated from A
    EXPECT_EQ(d->stats["pixels"]["aa_supersampled"], 0);
    for (float v : d->frame.refine_aa) ASSERT_EQ(v, 0.0f);
    EXPECT_TRUE(d->camera);
    // Its photons came in memory: the edge-photon overlay needs no dump file.
    EXPECT_TRUE(overlay_availability(&*d, Overlay::Photons).available);
    EXPECT_FALSE(d->projected.empty());
    PixelInspection p = inspect_pixel(*d, 3, 3);
    EXPECT_EQ(p.sub_samples, 1);

    // Saved with the engine's writers, it reads back as the same render.
    save_render(*d, dir_->file("saved/rerender.exr"));
    EXPECT_EQ(d->label, "rerender.exr");
    RenderData back = load_render(dir_->file("saved/rerender.exr"));
    EXPECT_TRUE(back.warnings.empty());
    EXPECT_EQ(back.frame.beauty, d->frame.beauty);
    EXPECT_EQ(back.frame.refine_shadow, d->frame.refine_shadow);
    EXPECT_EQ(back.stats, d->stats);
    EXPECT_EQ(back.global.size(), d->global.size());

    // Cancelled before its first progress report (after the kernel build): no result,
    // and the job takes the next render.
    ASSERT_TRUE(job.start(req));
    job.cancel();
    ASSERT_TRUE(wait_for(job, 600));
    EXPECT_FALSE(job.take_result());
    EXPECT_EQ(job.error(), "cancelled");

    req.overrides.push_back({"sampling.light_samples", "5"});  // not a perfect square
    ASSERT_TRUE(job.start(req));
    ASSERT_TRUE(wait_for(job, 600));
    EXPECT_FALSE(job.take_result());
    EXPECT_NE(job.error().find("scene:"), std::string::npos) << job.error();
}

TEST_F(ViewerEngine, RerenderFromTheViewerReplacesTheImage) {
    // A 30 x 45 render with AA refinement somewhere...
    std::string before = dir_->file("before.png"), after = dir_->file("after.png");
    const std::string common = exr_ + " --no-ui --overlay aa --opacity 1 --screenshot ";
    ASSERT_EQ(run(under_x(common + before)).code, 0);
    const std::array<int, 3> magenta{255, 0, 255};
    auto count = [&](const RgbImage& p) {
        int n = 0;
        for (int y = 0; y < p.height; ++y)
            for (int x = 0; x < p.width; ++x) n += p.at(x, y) == magenta;
        return n;
    };
    EXPECT_GT(count(read_png(before)), 0);

    // ...re-rendered in the viewer at 20 x 30 without supersampling: the window keeps
    // its size, the new image is centred in it, and no pixel is AA-refined any more.
    CommandResult r = run(under_x(common + after + " --scene '" + APM_SOURCE_DIR +
                                  "/scenes/cornell.yaml' --rerender --set image.width=20"
                                  " --set image.height=30 --set sampling.aa=1"));
    ASSERT_EQ(r.code, 0) << r.err;
    RgbImage img = read_png(after);
    ASSERT_EQ(img.width, 30);
    ASSERT_EQ(img.height, 45);
    EXPECT_EQ(count(img), 0);
    const std::array<int, 3> clear{31, 31, 33};  // glClearColor(0.12, 0.12, 0.13)
    int inside_clear = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            bool inside = x >= 5 && x < 25 && y >= 7 && y < 37;  // fit: zoom 1, centred
            if (!inside)
                EXPECT_EQ(img.at(x, y), clear) << x << "," << y;
            else
                inside_clear += img.at(x, y) == clear;
        }
    EXPECT_LT(inside_clear, 20 * 30 / 2);

    // A bad knob value is a usage error, before any window opens.
    EXPECT_EQ(
        run(viewer() + " " + exr_ + " --set sampling.aa=two --inspect 0,0 2>/dev/null")
            .code,
        2);
}
