// A whole render as a short sequence of named stages:
//   plan (render_plan.h) -> compile (compile.h) -> kernels (integrator.h)
//   -> photons (photons.h) -> maps (maps.h) -> eye pass (eye_pass.h)
//   -> decisions (decisions.h) -> stats (render_stats.h).
// The stages between kernels and stats belong to the plan's integrator; a progressive
// plan repeats them once per pass (progressive.h).
#pragma once

#include "engine/cl/cl_context.h"
#include "engine/render/integrator.h"
#include "engine/render/progressive.h"
#include "engine/render/render_plan.h"
#include "engine/scene/scene.h"

namespace apm {

struct RenderOptions {
    int threads = 0;  // host threads for the gathers; 0 = all cores
    Progress progress;
    PassCallback on_pass;  // after each pass of a progressive render
};

// Throws ClError (device problems) or std::runtime_error.
RenderResult render(const Scene& scene, const RenderPlan& plan, ClContext& cl,
                    const Progress& progress = {}, const PassCallback& on_pass = {},
                    const PassStatusCallback& on_status = {});
// The same with the plan resolved from the scene and the options.
RenderResult render(const Scene& scene, ClContext& cl, const RenderOptions& options = {});

}  // namespace apm
