#include "engine/render/pass_renderer.h"

#include <chrono>

#include "engine/render/progressive.h"
#include "engine/render/render_stats.h"

namespace apm {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

PassRenderer::PassRenderer(const Scene& scene, int threads, ClContext& cl)
    : plan_(make_plan(scene, threads)), cs_(compile_scene(scene)) {
    dev_ = std::make_unique<DeviceScene>(cl, cs_.bvh.nodes, cs_.prims, cs_.materials,
                                         cs_.lights, cs_.camera);
    const auto t = std::chrono::steady_clock::now();
    integrator_ = make_integrator({cl, cs_, *dev_, plan_});
    add_render_stats(render_stats_, scene, cs_, plan_, cl.info());
    render_stats_["time_s"]["bvh"] = cs_.bvh_seconds;
    render_stats_["time_s"]["kernel_build"] = seconds_since(t);
}

PassRenderer::~PassRenderer() = default;

RenderResult PassRenderer::render(int index, float r1_caustic, float r1_global,
                                  const Progress& progress) {
    if (index > 1 && !has_pass1_ && plan_.progressive.decisions == PassDecisions::Reuse)
        render(1, 0, 0, progress);  // records the decisions every later pass replays
    RenderResult r = integrator_->render_pass(
        progressive_pass(plan_, index, r1_caustic, r1_global), progress);
    has_pass1_ = has_pass1_ || index == 1;
    r.camera = cs_.camera;
    return r;
}

}  // namespace apm
