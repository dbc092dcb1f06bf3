// Progressive passes (engine/render/progressive.h): the running mean is the mean of
// independent single passes, the radii follow the schedule, a time budget stops after
// the pass that crosses it, reused decisions are pass 1's, and the error against the
// reference path tracer falls as the passes grow.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <thread>

#include "engine/cl/device_scene.h"
#include "engine/output/metrics.h"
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
// one with the same seeds and radii (the passes are independent given those; with
// reused decisions, given pass 1's too, which the integrator keeps from its pass 1).
void expect_mean_of_independent_passes(const char* decisions) {
    SCOPED_TRACE(decisions);
    const int n = 4;
    Scene scene = small_cornell({{"progressive.passes", std::to_string(n)},
                                 {"progressive.decisions", decisions}});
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

TEST(Progressive, RunningMeanIsTheMeanOfIndependentPasses) {
    expect_mean_of_independent_passes("repredict");
    expect_mean_of_independent_passes("reuse");
}

// The refinement decisions of each of `passes` passes: the photon cells refined (and
// why), the pixels supersampled and the refine.aa layer.
struct PassDecisionsSeen {
    std::vector<nlohmann::json> counts;
    std::vector<std::vector<float>> refine_aa;
    std::vector<long long> photon_rays;
};

PassDecisionsSeen decisions_of_passes(const char* decisions, int passes) {
    Scene scene = small_cornell({{"progressive.passes", std::to_string(passes)},
                                 {"progressive.decisions", decisions}});
    const RenderPlan plan = make_plan(scene, 2);
    ClContext cl;
    CompiledScene cs = compile_scene(scene);
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    auto integrator = make_integrator({cl, cs, dev, plan});
    PassDecisionsSeen seen;
    for (int i = 1; i <= passes; ++i) {
        RenderResult r = integrator->render_pass(
            {i, pass_seed(plan.seed, i), kAutoRadius, kAutoRadius}, {});
        const auto& ph = r.stats["photons"];
        nlohmann::json c;
        for (const char* map : {"caustic", "global"})
            for (const char* key : {"refined_cells", "refined_for_spread", "cap_reached"})
                c[map][key] = ph[map][key];
        c["aa_supersampled"] = r.stats["pixels"]["aa_supersampled"];
        seen.counts.push_back(c);
        seen.refine_aa.push_back(r.frame.refine_aa);
        seen.photon_rays.push_back(r.stats["rays"]["photon"].get<long long>());
    }
    return seen;
}

// progressive.decisions: reuse replays pass 1's refinement in every later pass (the
// same cells refined, the same pixels supersampled) without predicting them again, so
// its photon paths trace fewer rays; repredict decides anew from each pass's own
// photons (each coarse cell draws its own point on the area light), so its counts move.
TEST(Progressive, ReusedDecisionsArePassOnes) {
    const int n = 3;
    const PassDecisionsSeen reuse = decisions_of_passes("reuse", n);
    ASSERT_GT(reuse.counts[0]["global"]["refined_cells"].get<long long>(), 0);
    ASSERT_GT(reuse.counts[0]["caustic"]["refined_cells"].get<long long>(), 0);
    for (int i = 1; i < n; ++i) {
        EXPECT_EQ(reuse.counts[i], reuse.counts[0]) << "pass " << i + 1;
        EXPECT_EQ(reuse.refine_aa[i], reuse.refine_aa[0]) << "pass " << i + 1;
        EXPECT_LT(reuse.photon_rays[i], reuse.photon_rays[0]) << "pass " << i + 1;
    }
    const PassDecisionsSeen repredict = decisions_of_passes("repredict", n);
    EXPECT_EQ(repredict.counts[0], reuse.counts[0]);  // pass 1 is the same render
    for (int i = 1; i < n; ++i)
        EXPECT_NE(repredict.counts[i]["global"]["refined_cells"],
                  repredict.counts[0]["global"]["refined_cells"])
            << "pass " << i + 1;
}

// Conventional sampling makes no decision to reuse: its passes with `reuse` are those
// with `repredict` (the same coarse cells, each drawing its point on the light).
TEST(Progressive, ReusedDecisionsOfConventionalSamplingChangeNothing) {
    std::vector<std::vector<float>> beauty;
    for (const char* decisions : {"repredict", "reuse"}) {
        Scene scene = small_cornell({{"mode", "conventional"},
                                     {"photons.global", "20000"},
                                     {"photons.caustic", "2000"},
                                     {"progressive.passes", "2"},
                                     {"progressive.decisions", decisions}});
        ClContext cl;
        beauty.push_back(render(scene, make_plan(scene, 2), cl).frame.beauty);
    }
    ASSERT_EQ(beauty[0].size(), beauty[1].size());
    double worst = 0, total = 0;
    for (size_t k = 0; k < beauty[0].size(); ++k) {
        worst = std::max(worst, std::abs(double(beauty[0][k]) - beauty[1][k]) /
                                    (std::abs(beauty[0][k]) + 1e-3));
        total += beauty[0][k];
    }
    EXPECT_GT(total, 0.0);
    EXPECT_LT(worst, 1e-5);
}

// The reference path tracer's render of the small cornell image both estimators are
// measured against, and its noise's expected share of a relMSE against it:
// mean(var / (r^2 + 0.01)), from its variance layer.
struct Reference {
    RenderResult render;
    double noise = 0;
};
const std::vector<Override> kConvergenceSize = {{"image.width", "40"},
                                                {"image.height", "60"}};

Reference small_reference() {
    Scene scene =
        load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", {kConvergenceSize[0],
                                                           kConvergenceSize[1],
                                                           {"mode", "reference"},
                                                           {"sampling.spp", "8192"},
                                                           {"seed", "1000"}});
    ClContext cl;
    Reference r{render(scene, make_plan(scene), cl)};
    const auto& f = r.render.frame;
    for (size_t k = 0; k < f.beauty.size(); ++k)
        r.noise += f.variance[k] / (double(f.beauty[k]) * f.beauty[k] + 0.01);
    r.noise /= static_cast<double>(f.beauty.size());
    return r;
}

// The error against the reference path tracer falls as the passes grow: relMSE of the
// running mean after 1, 2, 4, 8 and 16 passes, less the reference's own noise, has a
// log-log slope below zero by more than three standard errors of the fit, and 16
// passes are at least 2x below 1. Fixed seeds make it deterministic.
void expect_error_falls_with_the_passes(const Reference& ref, const char* indirect) {
    SCOPED_TRACE(indirect);
    Scene scene =
        load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", {kConvergenceSize[0],
                                                           kConvergenceSize[1],
                                                           {"adaptive.global", "20000"},
                                                           {"adaptive.caustic", "2000"},
                                                           {"indirect", indirect},
                                                           {"progressive.passes", "16"}});
    ClContext cl;
    std::vector<double> log_n, log_e;
    double first = 0, last = 0;
    render(scene, make_plan(scene), cl, {}, [&](const RenderResult& mean, int passes) {
        if ((passes & (passes - 1)) == 0) {  // 1, 2, 4, 8, 16
            last = relative_mse(mean.frame.beauty, ref.render.frame.beauty) - ref.noise;
            if (passes == 1) first = last;
            log_n.push_back(std::log(passes));
            log_e.push_back(std::log(std::max(last, 1e-12)));
        }
        return false;
    });
    ASSERT_EQ(log_n.size(), 5u);
    // The reference is good enough to measure with: its noise's share is subtracted as
    // its expectation, and that share's own spread over the image's N values,
    // noise * sqrt(2 / N), is well below the error left.
    const double spread =
        ref.noise * std::sqrt(2.0 / static_cast<double>(ref.render.frame.beauty.size()));
    EXPECT_LT(spread, 0.1 * last) << "reference noise " << ref.noise;
    EXPECT_LT(last, 0.5 * first) << "relMSE at 1 pass " << first << ", at 16 " << last;
    const double mx = std::accumulate(log_n.begin(), log_n.end(), 0.0) / 5,
                 my = std::accumulate(log_e.begin(), log_e.end(), 0.0) / 5;
    double sxx = 0, sxy = 0;
    for (size_t i = 0; i < 5; ++i) {
        sxx += (log_n[i] - mx) * (log_n[i] - mx);
        sxy += (log_n[i] - mx) * (log_e[i] - my);
    }
    const double slope = sxy / sxx;
    double ss = 0;
    for (size_t i = 0; i < 5; ++i) {
        const double res = log_e[i] - (my + slope * (log_n[i] - mx));
        ss += res * res;
    }
    const double stderr_slope = std::sqrt(ss / 3 / sxx);
    EXPECT_LT(slope + 3 * stderr_slope, 0.0)
        << "slope " << slope << " +- " << stderr_slope << ", relMSE at 1 pass " << first
        << ", at 16 passes " << last;
    std::printf("%s: relMSE %.6f after 1 pass, %.6f after 16, slope %.3f +- %.3f\n",
                indirect, first, last, slope, stderr_slope);
}

// Both indirect estimators in one test, so that the reference (8192 paths a pixel, so
// that its noise stays below the error of 16 passes) is rendered once.
TEST(Progressive, ErrorAgainstTheReferenceFallsWithThePasses) {
    const Reference ref = small_reference();
    expect_error_falls_with_the_passes(ref, "direct");
    expect_error_falls_with_the_passes(ref, "final_gather");
}

// The stats of a progressive render: its passes, each pass's radius of both maps on
// the schedule's closed form r_i^2 = r_1^2 Gamma(i + alpha) / (Gamma(1 + alpha) i!),
// and each pass's time and stored photons, which add up to the photons' totals.
TEST(Progressive, StatsHoldThePassesRadiiTimesAndPhotons) {
    const int n = 6;
    Scene scene = small_cornell({{"progressive.passes", std::to_string(n)}});
    ClContext cl;
    const RenderResult r = render(scene, make_plan(scene), cl);
    const auto& pg = r.stats["progressive"];
    EXPECT_EQ(pg["passes"], n);
    EXPECT_EQ(pg["stopped_by"], "passes");
    const double alpha = pg["alpha"].get<double>();
    EXPECT_NEAR(alpha, 2.0 / 3.0, 1e-6);
    for (const char* map : {"caustic", "global"}) {
        SCOPED_TRACE(map);
        const auto& radii = pg["radius"][map];
        ASSERT_EQ(radii.size(), size_t(n));
        const double r1 = radii[0].get<double>();
        EXPECT_GT(r1, 0.0);
        for (int i = 2; i <= n; ++i) {
            const double closed = r1 * r1 *
                                  std::exp(std::lgamma(i + alpha) -
                                           std::lgamma(1 + alpha) - std::lgamma(i + 1.0));
            EXPECT_NEAR(std::pow(radii[i - 1].get<double>(), 2) / closed, 1.0, 1e-5)
                << "pass " << i;
        }
    }
    ASSERT_EQ(pg["pass_seconds"].size(), size_t(n));
    for (const auto& t : pg["pass_seconds"]) EXPECT_GT(t.get<double>(), 0.0);
    ASSERT_EQ(pg["pass_photons_stored"].size(), size_t(n));
    long long stored = 0;
    for (const auto& p : pg["pass_photons_stored"]) {
        EXPECT_GT(p.get<long long>(), 0);
        stored += p.get<long long>();
    }
    EXPECT_EQ(stored, r.stats["photons"]["caustic"]["stored"].get<long long>() +
                          r.stats["photons"]["global"]["stored"].get<long long>());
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
    ASSERT_TRUE(std::filesystem::exists(exr));
    EXPECT_TRUE(
        apm::mismatched_outputs(s, stats).empty());  // the EXR is the one it describes
    // The EXR holds exactly passes 1 and 2: the same mean rendered in-process.
    apm::Scene scene = apm::load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml",
                                       {{"image.width", "60"},
                                        {"image.height", "90"},
                                        {"adaptive.global", "50000"},
                                        {"progressive.passes", "2"}});
    apm::ClContext cl;
    const apm::RenderResult two = apm::render(scene, apm::make_plan(scene), cl);
    const apm::RgbImage written = apm::read_rgb(exr);
    ASSERT_EQ(written.rgb.size(), two.frame.beauty.size());
    double worst = 0;
    for (size_t k = 0; k < written.rgb.size(); ++k)
        worst = std::max(worst, std::abs(double(written.rgb[k]) - two.frame.beauty[k]) /
                                    (std::abs(two.frame.beauty[k]) + 1e-3));
    EXPECT_LT(worst, 1e-5);
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
        EXPECT_EQ(e.path().filename().string().find(".apm-tmp."), std::string::npos)
            << e.path();
}
