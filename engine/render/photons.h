// Step 1, photon tracing: the plan's emission on the device (engine/photon does the
// batches and the refinement levels).
#pragma once

#include <cstdint>
#include <functional>

#include "engine/photon/photon_tracer.h"
#include "engine/render/render_plan.h"

namespace apm {

struct ReusedDecisions;

// `reused` (optional): the emission layout to record, or once recorded to trace again
// instead of refining (decisions.h).
PhotonTraceResult trace_photons(PhotonTracer& tracer, const RenderPlan& plan,
                                uint32_t seed,
                                const std::function<void(double, const char*)>& progress,
                                ReusedDecisions* reused = nullptr);

}  // namespace apm
