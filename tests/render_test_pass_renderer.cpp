// Passes rendered one at a time in any order (engine/render/pass_renderer.h, what
// apm.distributed's workers run) and reduced by PassMean in pass-index order are the
// engine's progressive render bit for bit: a pass depends on its index, seed and radii
// only, not on the passes its integrator rendered before, nor on the thread count. (The
// irradiance cache's case failed while its record search kept the largest record radius
// of the passes before.)
#include <gtest/gtest.h>

#include "engine/output/layers.h"
#include "engine/render/pass_renderer.h"
#include "engine/render/progressive.h"
#include "engine/render/renderer.h"

namespace apm {
namespace {

void expect_same_frames(const Frame& a, const Frame& b) {
    for (const FrameLayer& layer : kFrameLayers)
        EXPECT_TRUE(a.*layer.data == b.*layer.data) << layer.name;
}

void expect_out_of_order_passes_are_the_render(const char* indirect) {
    SCOPED_TRACE(indirect);
    const int n = 4;
    Scene scene = load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml",
                             {{"image.width", "40"},
                              {"image.height", "60"},
                              {"adaptive.global", "2000"},
                              {"adaptive.caustic", "500"},
                              {"indirect", indirect},
                              {"progressive.passes", std::to_string(n)}});
    ClContext cl;
    RenderResult engine = render(scene, make_plan(scene, 2), cl);

    PassRenderer passes(scene, 1, cl);
    RenderResult first = passes.render(1, 0, 0);
    const float rc = first.caustic_radius, rg = first.global_radius;
    std::vector<RenderResult> later(n + 1);
    for (int i = n; i >= 2; --i) later[i] = passes.render(i, rc, rg);  // backwards
    PassMean mean(scene.progressive.alpha, passes.render_stats(), first.camera);
    mean.add(std::move(first), 1, 0);
    for (int i = 2; i <= n; ++i) mean.add(std::move(later[i]), i, 0);
    RenderResult farmed = mean.finish("passes");

    expect_same_frames(farmed.frame, engine.frame);
    EXPECT_EQ(farmed.stats["progressive"]["radius"],
              engine.stats["progressive"]["radius"]);
    EXPECT_EQ(farmed.stats["progressive"]["passes"], n);
    EXPECT_EQ(farmed.stats["photons"]["global"]["stored"],
              engine.stats["photons"]["global"]["stored"]);
}

// The adaptive default: final gather with the irradiance cache.
TEST(PassRenderer, OutOfOrderPassesReduceToTheRenderWithTheIrradianceCache) {
    expect_out_of_order_passes_are_the_render("auto");
}

TEST(PassRenderer, OutOfOrderPassesReduceToTheRenderWithTheDirectEstimate) {
    expect_out_of_order_passes_are_the_render("direct");
}

}  // namespace
}  // namespace apm
