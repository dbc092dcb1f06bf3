// Progressive passes (engine/render/progressive.h): the running mean is the mean of
// independent single passes, the radii follow the schedule, and a time budget stops
// after the pass that crosses it.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "engine/cl/device_scene.h"
#include "engine/output/output_set.h"
#include "engine/render/compile.h"
#include "engine/render/progressive.h"
#include "engine/render/renderer.h"
#include "tests/support/files.h"
#include "tests/support/run.h"

namespace apm {
namespace {

Scene small_cornell(std::vector<Override> ov = {}) {
    std::vector<Override> base = {
        {"image.width", "24"},        {"image.height", "36"},
        {"adaptive.global", "20000"}, {"adaptive.caustic", "2000"},
        {"sampling.aa", "2"},         {"sampling.light_samples", "4"}};
    base.insert(base.end(), ov.begin(), ov.end());
    return load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", base);
}

TEST(Progressive, RadiusScheduleIsTheFormula) {
    const float r1 = 0.05f, alpha = 2.0f / 3.0f;
    EXPECT_FLOAT_EQ(pass_radius(r1, 1, alpha), r1);
    // r_i^2 = r_1^2 prod_{j=2..i} (j - 1 + alpha) / j, in closed steps.
    double r2 = double(r1) * r1;
    for (int i = 2; i <= 64; ++i) {
        r2 = r2 * (i - 1 + alpha) / i;
        EXPECT_NEAR(pass_radius(r1, i, alpha), std::sqrt(r2), 1e-7) << i;
    }
    // r_i ~ C i^((alpha - 1) / 2): from pass 100 to 1000 it shrinks by 10^(-1/6).
    EXPECT_NEAR(pass_radius(r1, 1000, alpha) / pass_radius(r1, 100, alpha),
                std::pow(10.0, (alpha - 1) / 2), 2e-3);
}

TEST(Progressive, PassSeedsAreDistinctAndTheFirstIsTheScenes) {
    EXPECT_EQ(pass_seed(7, 1), 7u);
    std::set<uint32_t> seen;
    for (int i = 1; i <= 1000; ++i) seen.insert(pass_seed(7, i));
    EXPECT_EQ(seen.size(), 1000u);
    EXPECT_NE(pass_seed(7, 2), pass_seed(8, 2));
}

TEST(Progressive, OnePassPlanIsThePlainRender) {
    Scene scene = small_cornell();
    ClContext cl;
    RenderResult plain = render(scene, make_plan(scene), cl);
    EXPECT_FALSE(plain.stats.contains("progressive"));
    EXPECT_EQ(plain.caustic_radius, 0.0f);  // k-nearest estimates
}

// The engine's running mean of N passes equals the mean of the N passes rendered one by
// one with the same seeds and radii (the passes are independent given those).
TEST(Progressive, RunningMeanIsTheMeanOfIndependentPasses) {
    const int n = 4;
    Scene scene = small_cornell({{"progressive.passes", std::to_string(n)}});
    const RenderPlan plan = make_plan(scene, 2);
    ClContext cl;
    RenderResult mean = render(scene, plan, cl);
    const auto& pg = mean.stats["progressive"];
    ASSERT_EQ(pg["passes"], n);
    ASSERT_EQ(pg["radius"]["global"].size(), size_t(n));
    const float rc1 = pg["radius"]["caustic"][0], rg1 = pg["radius"]["global"][0];
    EXPECT_GT(rc1, 0.0f);
    EXPECT_LE(rg1, scene.photons.max_radius + 1e-6f);  // k-nearest radii are capped
    for (int i = 2; i <= n; ++i) {
        EXPECT_FLOAT_EQ(pg["radius"]["caustic"][i - 1].get<float>(),
                        pass_radius(rc1, i, plan.progressive.alpha));
        EXPECT_FLOAT_EQ(pg["radius"]["global"][i - 1].get<float>(),
                        pass_radius(rg1, i, plan.progressive.alpha));
    }

    CompiledScene cs = compile_scene(scene);
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    auto integrator = make_integrator({cl, cs, dev, plan});
    std::vector<double> sum;
    for (int i = 1; i <= n; ++i) {
        PassSpec pass{i, pass_seed(plan.seed, i),
                      pass_radius(rc1, i, plan.progressive.alpha),
                      pass_radius(rg1, i, plan.progressive.alpha)};
        RenderResult r = integrator->render_pass(pass, {});
        sum.resize(r.frame.beauty.size());
        for (size_t k = 0; k < sum.size(); ++k) sum[k] += r.frame.beauty[k];
    }
    ASSERT_EQ(sum.size(), mean.frame.beauty.size());
    double worst = 0, total = 0;
    for (size_t k = 0; k < sum.size(); ++k) {
        const double m = sum[k] / n;
        worst =
            std::max(worst, std::abs(m - mean.frame.beauty[k]) / (std::abs(m) + 1e-3));
        total += m;
    }
    EXPECT_GT(total, 0.0);
    EXPECT_LT(worst, 1e-5);
}

TEST(Progressive, TimeBudgetStopsAfterThePassThatCrossesIt) {
    Scene scene = small_cornell({{"progressive.time", "0.001"}});
    ClContext cl;
    RenderResult r = render(scene, make_plan(scene), cl);
    EXPECT_EQ(r.stats["progressive"]["passes"], 1);
    EXPECT_EQ(r.stats["progressive"]["stopped_by"], "time");
}

TEST(Progressive, CallbackSeesEveryPassAndCanStop) {
    Scene scene = small_cornell({{"progressive.passes", "10"}});
    ClContext cl;
    std::vector<int> seen;
    RenderResult r =
        render(scene, make_plan(scene), cl, {}, [&](const RenderResult& m, int p) {
            seen.push_back(p);
            EXPECT_EQ(m.stats["progressive"]["passes"], p);
            return p == 3;
        });
    EXPECT_EQ(seen, (std::vector<int>{1, 2, 3}));
    EXPECT_EQ(r.stats["progressive"]["passes"], 3);
    EXPECT_EQ(r.stats["progressive"]["stopped_by"], "callback");
}

}  // namespace
}  // namespace apm

// SIGINT during pass 3 drops that pass and writes the mean of passes 1 and 2 as a whole
// output set, with exit code 130 (docs/OUTPUTS.md, "Progressive renders").
TEST(ProgressiveCli, SigintDuringPassThreeWritesTheMeanOfTwo) {
    apm::test::TempDir dir("progressive_sigint");
    const std::string exr = dir.file("x.exr"), stats = dir.file("x.stats.json");
    // Each pass takes far longer (0.3 s in Release, seconds under the sanitizers) than
    // the few milliseconds between seeing pass 2's checkpoint and the signal, so the
    // signal lands in pass 3.
    apm::test::Background render(apm::test::engine_command(
        "render scenes/cornell.yaml --set image.width=60 --set image.height=90 "
        "--set adaptive.global=50000 --passes 20 --checkpoint-every 1 --quiet -o '" +
        exr + "'"));
    int seen = 0;
    for (int i = 0; i < 300000 && seen < 2; ++i) {  // at most 5 min (sanitizer builds)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        const std::string text = apm::test::read_file(stats);
        if (text.empty()) continue;
        auto s = nlohmann::json::parse(text, nullptr, false);
        if (!s.is_discarded()) seen = s["progressive"]["passes"].get<int>();
    }
    ASSERT_EQ(seen, 2) << "the render never checkpointed its second pass";
    render.signal(SIGINT);
    auto r = render.wait();
    EXPECT_EQ(r.code, 130) << r.err;
    EXPECT_NE(r.err.find("interrupted: wrote the mean of the 2 complete passes"),
              std::string::npos)
        << r.err;
    auto s = nlohmann::json::parse(apm::test::read_file(stats));
    EXPECT_EQ(s["progressive"]["passes"], 2);
    EXPECT_EQ(s["progressive"]["stopped_by"], "interrupted");
    EXPECT_TRUE(
        apm::mismatched_outputs(s, stats).empty());  // the EXR is the one it describes
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
        EXPECT_EQ(e.path().filename().string().find(".apm-tmp."), std::string::npos)
            << e.path();
}
