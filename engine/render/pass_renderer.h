// One pass at a time of a scene's progressive render, for a renderer that farms the
// passes out (apm.distributed, docs/SCALING.md): the scene compiled, its device buffers
// and kernels made once, then any pass index in any order. A pass is the pass of that
// index of `apm-engine render --passes N` (same seed and radii, progressive.h), and
// PassMean reduces them as render_passes does.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>

#include "engine/cl/cl_context.h"
#include "engine/cl/device_scene.h"
#include "engine/render/compile.h"
#include "engine/render/integrator.h"
#include "engine/render/render_plan.h"
#include "engine/scene/scene.h"

namespace apm {

class PassRenderer {
  public:
    // Compiles `scene` (BVH, device buffers, kernels) on `cl`, which outlives this.
    // `threads`: host threads for the gathers (0 = all cores).
    PassRenderer(const Scene& scene, int threads, ClContext& cl);
    ~PassRenderer();

    // Pass `index` (from 1) with the seed and radii of progressive_pass(); r1_*: pass
    // 1's resolved radii (its RenderResult's), ignored for pass 1. Its frame, stats,
    // radii and the render's camera. With progressive.decisions: reuse, a pass after
    // the first needs pass 1's decisions: the first such call renders pass 1 first.
    RenderResult render(int index, float r1_caustic, float r1_global,
                        const Progress& progress = {});

    const RenderPlan& plan() const { return plan_; }
    // The render's own stats (scene, device, plan, settings, BVH and kernel times).
    const nlohmann::json& render_stats() const { return render_stats_; }

  private:
    RenderPlan plan_;
    CompiledScene cs_;
    std::unique_ptr<DeviceScene> dev_;
    std::unique_ptr<Integrator> integrator_;
    nlohmann::json render_stats_;
    bool has_pass1_ = false;  // the integrator has rendered pass 1 (its decisions)
};

}  // namespace apm
