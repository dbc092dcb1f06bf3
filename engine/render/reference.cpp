#include "engine/render/reference.h"

#include <algorithm>

namespace apm {

ReferenceIntegrator::ReferenceIntegrator(const RenderContext& c)
    : ctx_(c), trace_(c.cl.build("path_trace.cl", c.plan.kernel_options), "Path_Trace") {}

RenderResult ReferenceIntegrator::render_pass(const PassSpec& pass,
                                              const Progress& progress) {
    const StageTimer timer(ctx_.cl.profile(), "path_trace");
    const RenderPlan& plan = ctx_.plan;
    const PathSettings& ps = plan.path;
    const DeviceScene& dev = ctx_.device;
    ClContext& cl = ctx_.cl;
    RenderResult result;
    Frame& fr = result.frame;
    fr.resize(plan.width, plan.height);
    const int total = plan.width * plan.height;
    // About 2^18 paths per launch: progress often enough, and a launch's ray counts
    // (tens of rays per path at most) far from int overflow.
    const int tile = std::max<int>(kLocalSize, (1 << 18) / ps.spp);
    cl::Buffer mean(cl.context(), CL_MEM_WRITE_ONLY, sizeof(float) * 3 * tile);
    cl::Buffer variance(cl.context(), CL_MEM_WRITE_ONLY, sizeof(float) * 3 * tile);
    long long rays[3] = {0, 0, 0};  // eye, shadow, bounce
    for (int first = 0; first < total; first += tile) {
        const int count = std::min(tile, total - first);
        int zero[3] = {0, 0, 0};
        cl::Buffer counters(cl.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                            sizeof(zero), zero);
        set_args(trace_, dev.nodes, dev.prims, dev.materials, dev.lights, dev.camera,
                 dev.num_lights, first, count, ps.spp, ps.max_depth, ps.rr_depth,
                 pass.seed, mean, variance, counters);
        auto& q = cl.queue();
        cl.launch(trace_, global_range(count));
        const size_t at = 3 * static_cast<size_t>(first),
                     n = 3 * static_cast<size_t>(count);
        q.enqueueReadBuffer(mean, CL_FALSE, 0, n * sizeof(float), fr.beauty.data() + at);
        q.enqueueReadBuffer(variance, CL_FALSE, 0, n * sizeof(float),
                            fr.variance.data() + at);
        int traced[3];
        q.enqueueReadBuffer(counters, CL_TRUE, 0, sizeof(traced), traced);
        for (int k = 0; k < 3; ++k) rays[k] += traced[k];
        if (progress) progress(static_cast<double>(first + count) / total, "paths");
    }
    const double seconds = timer.stop();

    nlohmann::json& st = result.stats;
    // No photons in this mode; the counts are there for readers of every mode's stats.
    for (const char* map : {"caustic", "global"})
        st["photons"][map] = {{"emitted", 0}, {"stored", 0}};
    st["pixels"] = {{"total", total}};
    st["spp"] = ps.spp;
    st["rays"] = {{"eye", rays[0]}, {"shadow", rays[1]}, {"bounce", rays[2]}};
    st["rays_per_s"] = seconds > 0 ? (rays[0] + rays[1] + rays[2]) / seconds : 0.0;
    st["time_s"] = {{"path_trace", seconds}};
    return result;
}

}  // namespace apm
