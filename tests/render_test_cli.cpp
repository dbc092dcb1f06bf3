// End-to-end: the apm-engine binary on small versions of the shipped scenes, and its
// handling of bad input (one "error:" line, non-zero exit, nothing written).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "engine/output/srgb.h"
#include "engine/output/writers.h"
#include "engine/render/camera.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"
#include "tests/support/images.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;

namespace {

using apm::test::read_exr;
using apm::test::read_file;
using apm::test::TempDir;
using CliRun = apm::test::CommandResult;

CliRun run(const std::string& args) {
    return apm::test::run(apm::test::engine_command(args));
}

const char* kSmall =
    "--set image.width=60 --set image.height=90 --set photons.global=20000 "
    "--set photons.caustic=4000 --set sampling.aa=2 --set sampling.light_samples=16 "
    "--quiet";

TEST(Cli, RendersCornellWithStatsAndSaneImage) {
    TempDir dir;
    const fs::path& d = dir.path();
    CliRun r = run(fmt::format("render scenes/cornell.yaml --mode conventional {} -o {}",
                               kSmall, (d / "c.exr").string()));
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"c.exr", "c.stats.json"})
        EXPECT_GT(fs::file_size(d / f), 0u) << f;
    auto st = nlohmann::json::parse(read_file(d / "c.stats.json"));
    EXPECT_EQ(st["mode"], "conventional");
    EXPECT_NE(st["device"].get<std::string>().find("/"), std::string::npos);
    EXPECT_EQ(st["image"]["width"], 60);
    EXPECT_EQ(st["photons"]["global"]["emitted"], 20000);
    EXPECT_EQ(st["photons"]["caustic"]["emitted"], 4000);
    // Closed room: each global photon stores at least its first hit, most more.
    EXPECT_GT(st["photons"]["global"]["stored"].get<long>(), 20000);
    EXPECT_GT(st["photons"]["caustic"]["stored"].get<long>(), 0);
    EXPECT_EQ(st["pixels"]["total"], 60 * 90);
    EXPECT_EQ(st["pixels"]["aa_supersampled"], 60 * 90);
    for (const char* k :
         {"total", "kernel_build", "bvh", "photon_trace", "kdtree", "eye_pass", "output"})
        EXPECT_TRUE(st["time_s"].contains(k)) << k;
    for (const char* k : {"eye", "shadow", "photon"})
        EXPECT_GT(st["rays"][k].get<long long>(), 0) << k;
    // 60 * 90 pixels * 4 sub-samples start at least one eye ray each.
    EXPECT_GE(st["rays"]["eye"].get<long long>(), 60 * 90 * 4);
    EXPECT_EQ(st["settings"]["sampling"]["light_samples"], 16);
    EXPECT_NEAR(st["photons"]["global"]["emitted_power"][1].get<double>(),
                st["photons"]["light_power"][1].get<double>(), 1e-3);

    const apm::test::FloatImage img = read_exr(d / "c.exr");
    const std::vector<std::string>& names = img.channels;
    const std::vector<float>& px = img.pixels;
    const int w = img.width, h = img.height;
    ASSERT_EQ(w, 60);
    ASSERT_EQ(h, 90);
    const size_t nc = names.size();
    auto channel = [&](const std::string& n) {
        auto it = std::find(names.begin(), names.end(), n);
        EXPECT_NE(it, names.end()) << n;
        return static_cast<size_t>(it - names.begin());
    };
    size_t R = channel("R"), dR = channel("direct.R"), cR = channel("caustic.R"),
           iR = channel("indirect.R");
    channel("refine.aa"), channel("refine.shadow"), channel("photons.density");
    double mean = 0;
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        for (size_t c = 0; c < nc; ++c) {
            float v = px[p * nc + c];
            ASSERT_TRUE(std::isfinite(v) && v >= 0) << names[c] << " at " << p;
        }
        float sum = px[p * nc + dR] + px[p * nc + cR] + px[p * nc + iR];
        ASSERT_NEAR(px[p * nc + R], sum, 1e-4f * (1 + sum));
        mean += px[p * nc + R];
    }
    mean /= double(w) * h;
    // Floor radiance under the light is ~0.4 (scene comment); the mean must be of that
    // order, not black and not blown out.
    EXPECT_GT(mean, 0.05);
    EXPECT_LT(mean, 5.0);
}

TEST(Cli, SameImageWhateverTheThreadCount) {
    TempDir dir;
    const fs::path& d = dir.path();
    for (int t : {1, 2}) {
        CliRun r =
            run(fmt::format("render scenes/cornell.yaml --mode conventional {} "
                            "--threads {} -o {}",
                            kSmall, t, (d / fmt::format("t{}.exr", t)).string()));
        ASSERT_EQ(r.code, 0) << r.err;
    }
    std::vector<float> a = read_exr(d / "t1.exr").pixels;
    std::vector<float> b = read_exr(d / "t2.exr").pixels;
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a == b) << "images differ between --threads 1 and --threads 2";
    // And a different seed gives a different image (the seed is really used).
    CliRun r =
        run(fmt::format("render scenes/cornell.yaml --mode conventional {} --seed 7 "
                        "-o {}",
                        kSmall, (d / "s7.exr").string()));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(read_exr(d / "s7.exr").pixels == a);
}

TEST(Cli, BadSceneIsOneErrorLineAndWritesNothing) {
    TempDir dir;
    const fs::path& d = dir.path();
    std::ofstream(d / "bad.yaml") << "image: {width: 10, height: 10}\n"
                                     "shapes:\n"
                                     "  - {type: sphere, center: [0,0,0], radius: -1, "
                                     "material: nope}\n";
    CliRun r = run(fmt::format("render {} -o {}", (d / "bad.yaml").string(),
                               (d / "out.exr").string()));
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("bad.yaml:3:"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
}

// OpenImageIO brings 260 shared libraries, 0.3-0.4 s to load (docs/PERFORMANCE.md,
// "Process start"): the engine loads them only to write or read an image.
TEST(Cli, OnlyACommandThatWritesAnImageLoadsTheImageLibrary) {
#ifdef APM_IMAGE_IO_AT_START
    GTEST_SKIP() << "built with APM_IMAGE_IO_AT_START: the library loads at start";
#endif
    TempDir dir;
    // The dynamic loader names every object it loads under LD_DEBUG=files.
    const auto loads_oiio = [](const std::string& args) {
        const CliRun r =
            apm::test::run("LD_DEBUG=files " + apm::test::engine_command(args));
        return r.err.find("libOpenImageIO.so") != std::string::npos;
    };
    EXPECT_FALSE(loads_oiio("--help"));
    EXPECT_FALSE(loads_oiio("info scenes/cornell.yaml"));
    EXPECT_FALSE(loads_oiio("render scenes/cornell.yaml --set image.widht=3 -o " +
                            dir.file("refused.exr")));
    EXPECT_TRUE(loads_oiio(fmt::format("render scenes/cornell.yaml {} -o {}", kSmall,
                                       dir.file("small.png"))));
    EXPECT_TRUE(fs::exists(dir.file("small.png")));
}

TEST(Cli, BadOverrideAndUnwritableOutput) {
    TempDir dir;
    const fs::path& d = dir.path();
    CliRun r = run("render scenes/cornell.yaml --set image.widht=3 -o " +
                   (d / "x.exr").string());
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    // A regular file where the output folder should be: the folder cannot exist.
    std::ofstream(d / "file") << "x";
    r = run("render scenes/cornell.yaml -o " + (d / "file/sub/x.exr").string());
    EXPECT_NE(r.code, 0);
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
    r = run("render scenes/no_such_scene.yaml");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("no_such_scene.yaml"), std::string::npos) << r.err;
}

TEST(Cli, InfoPrintsSceneAndDevice) {
    CliRun r = run("info scenes/cornell.yaml");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("3 spheres"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("1 area"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("Portable Computing Language"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\"light_samples\": 64"), std::string::npos) << r.out;
}

}  // namespace

TEST(Cli, InfoPrintsTheResolvedPlan) {
    CliRun c = run("info scenes/cornell.yaml --mode conventional");
    ASSERT_EQ(c.code, 0) << c.err;
    const size_t at = c.out.find("plan ");
    ASSERT_NE(at, std::string::npos) << c.out;
    const std::string plan = c.out.substr(at);
    EXPECT_NE(plan.find("\"adaptive_aa\": false"), std::string::npos) << plan;
    EXPECT_NE(plan.find("\"global\": 500000"), std::string::npos) << plan;
    EXPECT_NE(plan.find("\"integrator\": \"photon_mapping\""), std::string::npos) << plan;
}

TEST(Cli, VersionNamesTheEngineTheDeviceAndTheLibraries) {
    CliRun c = run("--version");
    ASSERT_EQ(c.code, 0) << c.err;
    for (const char* want : {"apm-engine 0.", "opencl     Portable Computing Language",
                             "embree     3.", "oiio       2.", "tbb", "spdlog"})
        EXPECT_NE(c.out.find(want), std::string::npos) << want << "\n" << c.out;
}

TEST(Cli, BareCallAndUnknownSubcommandAreUsageErrors) {
    CliRun bare = run("");
    EXPECT_EQ(bare.code, 2);
    EXPECT_EQ(bare.err.rfind("error: a subcommand is required", 0), 0u) << bare.err;
    EXPECT_NE(bare.err.find("usage: apm-engine render"), std::string::npos) << bare.err;
    CliRun unknown = run("rendr scenes/cornell.yaml");
    EXPECT_EQ(unknown.code, 2);
    EXPECT_EQ(unknown.err,
              "error: unknown subcommand 'rendr': expected render, info or convert "
              "(apm-engine --help)\n");
    CliRun threads = run("render scenes/cornell.yaml --threads 100000");
    EXPECT_EQ(threads.code, 2);
    EXPECT_EQ(threads.err.rfind("error: ", 0), 0u) << threads.err;
}

TEST(Cli, IgnoredBudgetKeyIsWarnedAndNoProgressWithoutATerminal) {
    TempDir d;
    // photons.global does nothing in adaptive mode: the warning names adaptive.global.
    CliRun c = run(fmt::format(
        "render scenes/cornell.yaml --set image.width=24 --set image.height=36 "
        "--set photons.global=20000 --set adaptive.global=1000 --set "
        "adaptive.caustic=100 "
        "--set sampling.light_samples=4 --set sampling.aa=2 --threads 0 -o {}",
        d.file("x.exr")));
    ASSERT_EQ(c.code, 0) << c.err;
    EXPECT_NE(c.err.find("warning: photons.global is ignored in adaptive mode with "
                         "adaptive.photons on; it emits adaptive.global = 1000"),
              std::string::npos)
        << c.err;
    EXPECT_EQ(c.err.find("photons.caustic is ignored"), std::string::npos) << c.err;
    // stderr is a file here: no progress line (it redraws with '\r').
    EXPECT_EQ(c.err.find('\r'), std::string::npos) << c.err;
    EXPECT_NE(c.err.find("adaptive ("), std::string::npos) << c.err;  // the summary
    // The file's photons.* budgets (for --mode conventional) are no --set: no warning.
    CliRun quiet = run(fmt::format(
        "render scenes/cornell.yaml --set image.width=24 --set image.height=36 "
        "--set adaptive.global=1000 --set adaptive.caustic=100 --quiet -o {}",
        d.file("y.exr")));
    ASSERT_EQ(quiet.code, 0) << quiet.err;
    EXPECT_EQ(quiet.err, "");
}

TEST(Cli, ProgressLineOnATerminalNamesTheStagesAndIsClearedBeforeTheSummary) {
    if (std::system("command -v script >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "util-linux 'script' (a pseudo-terminal) is not installed";
    TempDir d;
    // script(1) runs the command on a pseudo-terminal: stderr is a TTY there.
    CliRun c = apm::test::run(fmt::format(
        "script -qec \"{} render {}/scenes/cornell.yaml "
        "--set image.width=24 --set image.height=36 --set adaptive.global=1000 "
        "--set adaptive.caustic=100 -o {}\" /dev/null",
        APM_ENGINE_EXE, APM_SOURCE_DIR, d.file("x.exr")));
    ASSERT_EQ(c.code, 0) << c.err;
    const std::string& tty = c.out;  // script copies the terminal's output to stdout
    for (const char* stage : {"\r\033[Kkernels", "\r\033[Kphotons", "\r\033[Keye pass",
                              "\r\033[Koutput", "ETA "})
        EXPECT_NE(tty.find(stage), std::string::npos) << stage << "\n" << tty;
    // The summary follows a cleared line, not the bar.
    const size_t summary = tty.find("adaptive (");
    ASSERT_NE(summary, std::string::npos) << tty;
    EXPECT_EQ(tty.substr(summary - 4, 4), "\r\033[K") << tty;
}
// ---- What a render writes (docs/OUTPUTS.md) ----

namespace {

const char* kTiny =
    "--set image.width=24 --set image.height=36 --set adaptive.global=1000 "
    "--set adaptive.caustic=100 --set sampling.light_samples=4 --set sampling.aa=2 "
    "--quiet";

// One render into `dir` with `args` after the tiny settings; its files' names.
std::set<std::string> render_into(const TempDir& dir, const std::string& args) {
    CliRun r = run(fmt::format("render scenes/cornell.yaml {} {}", kTiny, args));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    return dir.entries();
}

std::unique_ptr<OIIO::ImageInput> open_or_fail(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path << ": " << OIIO::geterror();
    return in;
}

TEST(CliOutputs, TheExtensionChoosesTheFormatAndSideFilesAreOptIn) {
    using Names = std::set<std::string>;
    {
        TempDir d;
        EXPECT_EQ(render_into(d, "-o " + d.file("x.png")),
                  (Names{"x.png", "x.stats.json"}));
        auto in = open_or_fail(d.file("x.png"));
        ASSERT_TRUE(in);
        EXPECT_STREQ(in->format_name(), "png");
        EXPECT_EQ(in->spec().nchannels, 3);
        EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
        EXPECT_EQ(in->spec().width, 24);
    }
    {
        TempDir d;
        EXPECT_EQ(render_into(d, "-o " + d.file("x.jpg")),
                  (Names{"x.jpg", "x.stats.json"}));
        auto in = open_or_fail(d.file("x.jpg"));
        ASSERT_TRUE(in);
        EXPECT_STREQ(in->format_name(), "jpeg");
        EXPECT_EQ(in->spec().nchannels, 3);
    }
    {
        TempDir d;
        // -o before the scene takes one name: the scene stays the scene.
        CliRun r = run(fmt::format("render -o {} scenes/cornell.yaml --no-stats {}",
                                   d.file("x.png"), kTiny));
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(d.entries(), Names{"x.png"});
    }
    {
        // -o repeated: several formats from one render; the side files follow the first.
        TempDir d;
        EXPECT_EQ(
            render_into(d, fmt::format("-o {} -o {}", d.file("x.exr"), d.file("p.png"))),
            (Names{"x.exr", "p.png", "x.stats.json"}));
        // The PNG is the EXR's beauty, tone-mapped (docs/OUTPUTS.md).
        const apm::test::FloatImage exr = read_exr(d.file("x.exr"));
        const apm::test::RgbImage png = apm::test::read_png(d.file("p.png"));
        ASSERT_EQ(png.rgb.size(), size_t(24) * 36 * 3);
        const int R = exr.channel("R");
        ASSERT_GE(R, 0);
        int differ = 0;
        for (int y = 0; y < 36; ++y)
            for (int x = 0; x < 24; ++x)
                for (int c = 0; c < 3; ++c)
                    differ += png.at(x, y)[c] !=
                              apm::to_byte(apm::linear_to_srgb(exr.at(x, y, R + c)));
        EXPECT_EQ(differ, 0);
    }
}

TEST(CliOutputs, UnknownExtensionOrLayerIsOneErrorLineAndWritesNothing) {
    TempDir d;
    for (const std::string& args :
         {"-o " + d.file("sub/x.tif"), "-o " + d.file("x.exr") + " -o " + d.file("x.bmp"),
          "-o " + d.file("x")}) {
        CliRun r = run("render scenes/cornell.yaml " + args);
        EXPECT_EQ(r.code, 1) << args;
        EXPECT_EQ(r.err.rfind("error: cannot write ", 0), 0u) << r.err;
        EXPECT_NE(
            r.err.find("unknown image extension (expected .exr, .png, .jpg or .jpeg)"),
            std::string::npos)
            << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    CliRun r = run("render scenes/cornell.yaml --layers refine.aa,caustics -o " +
                   d.file("x.exr"));
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(
        r.err.rfind("error: --layers: unknown layer 'caustics' (expected all, refine "
                    "or a comma-separated list of: beauty, direct, caustic,",
                    0),
        0u)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(d.entries().empty());
}

TEST(CliOutputs, LayersChooseTheExrChannels) {
    TempDir d;
    using Names = std::vector<std::string>;
    render_into(d, "-o " + d.file("all.exr") + " --no-stats");
    render_into(d, "-o " + d.file("beauty.exr") + " --no-stats --layers beauty");
    render_into(d, "-o " + d.file("two.exr") + " --no-stats --layers refine.aa,caustic");
    const apm::test::FloatImage all = read_exr(d.file("all.exr"));
    const apm::test::FloatImage beauty = read_exr(d.file("beauty.exr"));
    const apm::test::FloatImage two = read_exr(d.file("two.exr"));
    EXPECT_EQ(all.channels.size(), 21u);
    EXPECT_EQ(beauty.channels, (Names{"R", "G", "B"}));
    EXPECT_EQ(two.channels, (Names{"caustic.R", "caustic.G", "caustic.B", "refine.aa"}));
    // The same render: the chosen channels hold the full file's values.
    int differ = 0;
    for (int y = 0; y < 36; ++y)
        for (int x = 0; x < 24; ++x) {
            for (int c = 0; c < 3; ++c)
                differ += beauty.at(x, y, c) != all.at(x, y, all.channel("R") + c);
            differ += two.at(x, y, 3) != all.at(x, y, all.channel("refine.aa"));
            differ += two.at(x, y, 0) != all.at(x, y, all.channel("caustic.R"));
        }
    EXPECT_EQ(differ, 0);
}

TEST(CliOutputs, ExrHeaderPhotonDumpAndStatsAgree) {
    TempDir d;
    EXPECT_EQ(render_into(d, "-o " + d.file("x.exr") + " --dump-photons"),
              (std::set<std::string>{"x.exr", "x.stats.json", "x.photons.ply"}));
    const auto stats = nlohmann::json::parse(read_file(d.file("x.stats.json")));
    // The scene path is absolute: the stats name the scene from any folder.
    EXPECT_EQ(stats["scene"]["path"].get<std::string>(),
              fs::canonical("scenes/cornell.yaml").string());

    auto in = open_or_fail(d.file("x.exr"));
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    CliRun version = run("--version");
    EXPECT_EQ(
        version.out.rfind(
            "apm-engine " + std::string(spec.get_string_attribute("apm:version")) + "\n",
            0),
        0u)
        << version.out;
    EXPECT_EQ(
        nlohmann::json::parse(std::string(spec.get_string_attribute("apm:settings"))),
        stats["settings"]);
    EXPECT_EQ(nlohmann::json::parse(std::string(spec.get_string_attribute("apm:plan"))),
              stats["plan"]);
    float w2c[16], w2n[16];
    ASSERT_TRUE(spec.getattribute("worldToCamera", OIIO::TypeDesc::TypeMatrix44, w2c));
    ASSERT_TRUE(spec.getattribute("worldToNDC", OIIO::TypeDesc::TypeMatrix44, w2n));

    // The dump holds the stored photons of both maps.
    std::vector<apm::abi::Photon> caustic, global;
    apm::read_photon_dump(d.file("x.photons.ply"), caustic, global);
    EXPECT_EQ(caustic.size(), stats["photons"]["caustic"]["stored"].get<size_t>());
    EXPECT_EQ(global.size(), stats["photons"]["global"]["stored"].get<size_t>());

    // The matrices send every photon where apm::project does (Imath: row vector times
    // the matrix, then / w; NDC times the image size is the pixel position).
    const apm::Scene scene = apm::load_scene(
        "scenes/cornell.yaml", {{"image.width", "24"}, {"image.height", "36"}});
    const apm::abi::Camera cam = apm::make_camera(scene.camera, 24, 36);
    auto apply = [](const float* m, apm::abi::Float3 p) {
        std::array<double, 4> r;
        for (int j = 0; j < 4; ++j)
            r[j] = p.x * m[j] + p.y * m[4 + j] + p.z * m[8 + j] + m[12 + j];
        return r;
    };
    int checked = 0, in_front = 0, in_image = 0;
    for (const auto* map : {&caustic, &global})
        for (const apm::abi::Photon& ph : *map) {
            const auto projected = apm::project(cam, apm::to_vec3(ph.position));
            const auto c = apply(w2c, ph.position);
            ASSERT_EQ(projected.has_value(), c[2] > 0);  // camera space: +z forward
            ++checked;
            if (!projected) continue;
            ++in_front;
            const auto n = apply(w2n, ph.position);
            const double x = n[0] / n[3] * 24, y = n[1] / n[3] * 36;
            // Near the eye's plane both blow up in float: compare around the image.
            if (std::abs(projected->x - 12) > 48 || std::abs(projected->y - 18) > 72)
                continue;
            ASSERT_NEAR(x, projected->x, 1e-3) << checked;
            ASSERT_NEAR(y, projected->y, 1e-3) << checked;
            ASSERT_NEAR(n[2] / n[3], 1 / c[2], 1e-5) << checked;
            // In the image, the same pixel as the photons.density layer's pixel_of,
            // but for points within rounding of a pixel's edge.
            const int pixel = apm::pixel_of(cam, apm::to_vec3(ph.position));
            const bool on_edge =
                std::abs(x - std::round(x)) < 1e-3 || std::abs(y - std::round(y)) < 1e-3;
            if (pixel >= 0 && !on_edge) {
                ++in_image;
                ASSERT_EQ(int(std::floor(y)) * 24 + int(std::floor(x)), pixel) << checked;
            }
        }
    EXPECT_GT(in_image, 100);
    EXPECT_GT(in_front, 100);
    EXPECT_LT(in_front, checked);  // photons behind the camera too: both sides tested
}

}  // namespace

// ---- Output sets, signals and refused destinations (docs/OUTPUTS.md) ----

namespace {

const char* kTinyRender =
    "--set image.width=24 --set image.height=36 --set adaptive.global=1000 "
    "--set adaptive.caustic=100 --set sampling.light_samples=4 --set sampling.aa=2 "
    "--quiet";
// About 1-3 s on two shared cores: long enough to be interrupted mid-way.
const char* kSlowRender =
    "--set image.width=160 --set image.height=240 --set adaptive.global=200000 "
    "--quiet";

// Every file of a folder and its bytes: "the previous set stays byte-identical".
std::map<std::string, std::string> snapshot(const TempDir& dir) {
    std::map<std::string, std::string> files;
    for (const std::string& name : dir.entries()) files[name] = read_file(dir.file(name));
    return files;
}

// A good set in `dir`: x.exr, x.png, x.stats.json.
void render_previous_set(const TempDir& dir) {
    CliRun r = run(fmt::format("render scenes/cornell.yaml {} -o {} -o {}", kTinyRender,
                               dir.file("x.exr"), dir.file("x.png")));
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_EQ(dir.entries(), (std::set<std::string>{"x.exr", "x.png", "x.stats.json"}));
}

TEST(CliOutputSets, EmptyNameDeviceAndFolderAreRefusedBeforeTheRender) {
    TempDir d;
    render_previous_set(d);
    const auto before = snapshot(d);
    fs::create_directories(d.file("y.png"));
    const std::string folder = d.file("y.png");
    for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
             {"-o ''", "error: cannot write an output with an empty name\n"},
             {"-o /dev/null",
              "error: cannot write /dev/null: not a regular file (a device, FIFO or "
              "socket)\n"},
             {fmt::format("-o {} -o {}", d.file("x.exr"), folder),
              "error: cannot write " + folder + ": is a folder\n"}}) {
        // No such scene: the outputs are refused before the scene is even read.
        CliRun r = run("render scenes/no_such_scene.yaml " + args);
        EXPECT_EQ(r.code, 1) << args;
        EXPECT_EQ(r.err, message) << args;
    }
    // One name twice: refused before the render too (the full-size scene would take
    // many seconds and write x.exr).
    const std::string again = d.str() + "/./x.exr";
    CliRun twice = run(
        fmt::format("render scenes/cornell.yaml -o {} -o {}", d.file("x.exr"), again));
    EXPECT_EQ(twice.code, 1);
    EXPECT_EQ(twice.err, "error: cannot write " + again + ": named twice\n");
    fs::remove(folder);
    EXPECT_EQ(snapshot(d), before);
}

TEST(CliOutputSets, StatsRecordTheSha256OfEveryOtherFile) {
    TempDir d;
    CliRun r = run(fmt::format("render scenes/cornell.yaml {} -o {} -o {} --dump-photons",
                               kTinyRender, d.file("x.exr"), d.file("x.png")));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto stats = nlohmann::json::parse(read_file(d.file("x.stats.json")));
    ASSERT_EQ(stats["outputs"].size(), 3u) << stats["outputs"].dump();
    for (const char* name : {"x.exr", "x.png", "x.photons.ply"}) {
        // sha256sum: an implementation other than the engine's.
        CliRun sum = apm::test::run("sha256sum '" + d.file(name) + "'");
        ASSERT_EQ(sum.code, 0) << sum.err;
        EXPECT_EQ(stats["outputs"][name]["sha256"].get<std::string>(),
                  sum.out.substr(0, 64))
            << name;
        EXPECT_EQ(stats["outputs"][name]["bytes"].get<uintmax_t>(),
                  fs::file_size(d.file(name)));
    }
}

TEST(CliOutputSets, StaleTemporariesAreRemovedByTheNextRender) {
    TempDir d;
    render_previous_set(d);
    // A render killed with SIGKILL leaves temporaries under its (now dead) PID.
    apm::test::Background killed(apm::test::engine_command("--version"));
    const long dead = killed.pid();
    ASSERT_EQ(killed.wait().code, 0);
    const std::string other = fmt::format(".other.exr.apm-tmp.{}.0", dead);
    for (const std::string& name :
         {fmt::format(".x.exr.apm-tmp.{}.0", dead),
          fmt::format(".x.stats.json.apm-tmp.{}.3", dead), other})
        d.write(name, "partial");
    CliRun r = run(fmt::format("render scenes/cornell.yaml {} -o {} -o {}", kTinyRender,
                               d.file("x.exr"), d.file("x.png")));
    ASSERT_EQ(r.code, 0) << r.err;
    // Another output's temporaries are not this render's to judge.
    EXPECT_EQ(d.entries(),
              (std::set<std::string>{"x.exr", "x.png", "x.stats.json", other}));
}

TEST(CliOutputSets, AFullDiskFailsNamedAndKeepsThePreviousSet) {
    apm::test::SmallFileSystem small(200 * 1024);
    if (!small.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
    const TempDir& d = small.dir();
    render_previous_set(d);
    const auto before = snapshot(d);
    CliRun r = run(fmt::format(
        "render scenes/cornell.yaml {} --set image.width=120 --set image.height=180 -o "
        "{} -o {}",
        kTinyRender, d.file("x.exr"), d.file("x.png")));
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(r.err,
              "error: cannot write " + d.file("x.exr") + ": no space left on device\n");
    EXPECT_EQ(snapshot(d), before);
}

// SIGINT or SIGTERM once the render runs: one line, 128 + the signal, the previous set
// byte for byte and no temporary.
void expect_interrupted(int sig, int code) {
    TempDir d;
    render_previous_set(d);
    const auto before = snapshot(d);
    apm::test::Background engine(apm::test::engine_command(
        fmt::format("render scenes/cornell.yaml {} --seed 9 -o {} -o {}", kSlowRender,
                    d.file("x.exr"), d.file("x.png"))));
    ASSERT_TRUE(engine.wait_until_blocked(sig, std::chrono::seconds(60)));
    std::this_thread::sleep_for(std::chrono::milliseconds(400));  // into the render
    engine.signal(sig);
    CliRun r = engine.wait();
    EXPECT_EQ(r.code, code) << r.err;
    EXPECT_EQ(r.err, "error: interrupted\n");
    EXPECT_EQ(snapshot(d), before);
}

TEST(CliOutputSets, SigintCancelsWithCode130) { expect_interrupted(SIGINT, 130); }
TEST(CliOutputSets, SigtermCancelsWithCode143) { expect_interrupted(SIGTERM, 143); }

}  // namespace
