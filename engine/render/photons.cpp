#include "engine/render/photons.h"

#include <algorithm>

#include "engine/render/decisions.h"

namespace apm {

PhotonTraceResult trace_photons(PhotonTracer& tracer, const RenderPlan& plan,
                                uint32_t seed,
                                const std::function<void(double, const char*)>& progress,
                                ReusedDecisions* reused) {
    static const char* const kLevels[] = {"photons", "photons 1", "photons 2",
                                          "photons 3", "photons 4+"};
    auto by_level = [&](double f, int level) {
        if (progress) progress(f, kLevels[std::min(level, 4)]);
    };
    if (reused && reused->recorded) return tracer.trace(reused->emission, seed, by_level);
    return tracer.trace(plan.emission, seed, by_level,
                        reused ? &reused->emission : nullptr);
}

}  // namespace apm
