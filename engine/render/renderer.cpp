#include "engine/render/renderer.h"

#include "engine/cl/device_scene.h"
#include "engine/render/compile.h"
#include "engine/render/progressive.h"
#include "engine/render/render_stats.h"

namespace apm {

RenderResult render(const Scene& scene, const RenderPlan& plan, ClContext& cl,
                    const Progress& progress, const PassCallback& on_pass,
                    const PassStatusCallback& on_status) {
    const StageTimer total(cl.profile(), "total");
    CompiledScene cs = compile_scene(scene, cl.profile());
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);

    // PoCL compiles to bitcode here, to machine code at each kernel's first launch.
    const StageTimer kernels(cl.profile(), "kernel_build");
    if (progress) progress(-1, "kernels");
    std::unique_ptr<Integrator> integrator = make_integrator({cl, cs, dev, plan});
    const double kernel_build = kernels.stop();

    nlohmann::json render_stats;
    add_render_stats(render_stats, scene, cs, plan, cl.info());
    render_stats["time_s"]["bvh"] = cs.bvh_seconds;
    render_stats["time_s"]["kernel_build"] = kernel_build;
    RenderResult result = render_passes(*integrator, plan, progress, on_pass,
                                        render_stats, cs.camera, on_status);

    result.camera = cs.camera;
    result.stats.merge_patch(render_stats);
    result.stats["time_s"]["total"] = total.stop();
    return result;
}

RenderResult render(const Scene& scene, ClContext& cl, const RenderOptions& options) {
    return render(scene, make_plan(scene, options.threads), cl, options.progress,
                  options.on_pass);
}

}  // namespace apm
