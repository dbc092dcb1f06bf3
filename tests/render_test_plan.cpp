// The render plan: the switches each mode resolves to, and that the stages obey the
// plan rather than the scene (a plan edited after make_plan changes what is rendered).
#include <gtest/gtest.h>

#include "engine/render/render_plan.h"
#include "engine/render/renderer.h"

namespace apm {
namespace {

Scene cornell(std::vector<Override> ov = {}) {
    ov.push_back({"image.width", "24"});
    ov.push_back({"image.height", "36"});
    return load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", ov);
}

TEST(RenderPlan, AdaptiveModeTurnsOnTheStagesItsSwitchesName) {
    RenderPlan p = make_plan(cornell(), 3);
    EXPECT_EQ(p.mode, Mode::Adaptive);
    EXPECT_TRUE(p.emission.refine);
    EXPECT_TRUE(p.eye.adaptive_aa);
    EXPECT_TRUE(p.eye.adaptive_light);
    EXPECT_EQ(p.emission.caustic, 5000);  // the coarse budgets of adaptive.*
    EXPECT_EQ(p.emission.global, 100000);
    EXPECT_EQ(p.threads, 3);
    EXPECT_EQ(p.kernel_options, "-DPARAM_DUAL_ORDER=1");

    p = make_plan(cornell({{"adaptive.light", "false"}, {"adaptive.order", "2"}}));
    EXPECT_FALSE(p.eye.adaptive_light);
    EXPECT_TRUE(p.eye.adaptive_aa);
    EXPECT_EQ(p.kernel_options, "-DPARAM_DUAL_ORDER=2");
    EXPECT_GE(p.threads, 1);
    // One sub-sample per pixel leaves nothing for adaptive AA to decide.
    EXPECT_FALSE(make_plan(cornell({{"sampling.aa", "1"}})).eye.adaptive_aa);
}

TEST(RenderPlan, ConventionalModeUsesTheUniformBudgetsAndNoPrediction) {
    RenderPlan p = make_plan(cornell({{"mode", "conventional"}}));
    EXPECT_FALSE(p.emission.refine);
    EXPECT_FALSE(p.eye.adaptive_aa);
    EXPECT_FALSE(p.eye.adaptive_light);
    EXPECT_EQ(p.emission.caustic, 25000);
    EXPECT_EQ(p.emission.global, 500000);
    EXPECT_EQ(p.eye.light_samples_x * p.eye.light_samples_y, 64);
    EXPECT_EQ(p.to_json()["eye"]["light_samples_x"], 8);
    EXPECT_EQ(p.to_json()["indirect"], "direct");
}

// indirect: auto is the irradiance cache in a single-pass adaptive render, and the
// direct estimate in conventional mode and in any progressive render, where the cache
// would not converge; a cache asked for with passes is kept, with a warning that says so.
TEST(RenderPlan, AutoIndirectIsTheCacheOnlyInASinglePassAdaptiveRender) {
    auto plan = [](std::vector<Override> ov) {
        return make_plan(cornell(std::move(ov)));
    };
    RenderPlan p = plan({});
    EXPECT_EQ(p.indirect, IndirectEstimator::FinalGather);
    EXPECT_TRUE(p.final_gather.cache);
    EXPECT_TRUE(p.warnings.empty());
    for (const Override& progressive :
         {Override{"progressive.passes", "4"}, Override{"progressive.time", "10"}}) {
        p = plan({progressive});
        EXPECT_EQ(p.indirect, IndirectEstimator::Direct) << progressive.path;
        EXPECT_FALSE(p.final_gather.cache) << progressive.path;
    }
    EXPECT_EQ(plan({{"mode", "conventional"}}).indirect, IndirectEstimator::Direct);
    p = plan({{"progressive.passes", "4"},
              {"indirect", "final_gather"},
              {"final_gather.cache", "true"}});
    EXPECT_TRUE(p.final_gather.cache);
    ASSERT_EQ(p.warnings.size(), 1u);
    EXPECT_NE(p.warnings[0].find("final_gather.cache with progressive passes"),
              std::string::npos);
    EXPECT_TRUE(plan({{"progressive.passes", "4"}, {"indirect", "final_gather"}})
                    .warnings.empty());
}

TEST(RenderPlan, StagesReadThePlanNotTheScene) {
    Scene scene = cornell({{"photons.global", "2000"},
                           {"photons.caustic", "200"},
                           {"adaptive.global", "1000"},
                           {"adaptive.caustic", "100"},
                           {"sampling.light_samples", "4"},
                           {"sampling.aa", "2"}});
    ClContext cl;
    RenderPlan plan = make_plan(scene, 2);
    RenderResult adaptive = render(scene, plan, cl);
    const int total = 24 * 36;
    EXPECT_LT(adaptive.stats["pixels"]["aa_supersampled"].get<int>(), total);
    EXPECT_EQ(adaptive.stats["plan"], plan.to_json());

    // The same scene with the plan's AA and emission switched to conventional.
    plan.eye.adaptive_aa = false;
    plan.emission.refine = false;
    plan.emission.global = 3000;
    RenderResult edited = render(scene, plan, cl);
    EXPECT_EQ(edited.stats["pixels"]["aa_supersampled"].get<int>(), total);
    EXPECT_EQ(edited.stats["photons"]["global"]["emitted"].get<long long>(), 3000);
    EXPECT_EQ(edited.stats["photons"]["global"]["refined_cells"].get<long long>(), 0);
    EXPECT_EQ(edited.stats["plan"]["eye"]["adaptive_aa"], false);
}

}  // namespace
}  // namespace apm
