// The stats stage: what the stats JSON says about the scene, the device and the plan
// (the integrator adds its photons, pixels, rays and stage times).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "engine/cl/cl_context.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"
#include "engine/scene/scene.h"

namespace apm {

void add_render_stats(nlohmann::json& stats, const Scene& scene, const CompiledScene& cs,
                      const RenderPlan& plan, const DeviceInfo& device);

}  // namespace apm
