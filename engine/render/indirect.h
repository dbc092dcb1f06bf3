// The indirect-light seam of the photon-mapping integrator: how the irradiance that
// reaches a shading point after at least one diffuse bounce is estimated. One
// implementation per `indirect:` setting of the scene; the eye pass multiplies it by
// the surface's albedo / pi. Caustics are not part of it: they always come from the
// caustic map.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "engine/photon/photon_tracer.h"
#include "engine/render/eye_pass.h"
#include "engine/render/integrator.h"
#include "engine/render/parallel.h"
#include "engine/render/render_plan.h"

namespace apm {

class IndirectEstimate {
  public:
    virtual ~IndirectEstimate() = default;
    // Builds what the estimate needs from this pass's photons (the maps stage), its
    // density estimates made with `settings` (a kAutoRadius fixed radius resolved from
    // its own photons); `seed` is the pass's random seed.
    virtual void prepare(const PhotonTraceResult& photons,
                         const EstimateSettings& settings, uint32_t seed,
                         HostPool& pool) = 0;
    // The settings it estimates with, resolved (the progressive radius schedule's r_1).
    virtual const EstimateSettings& settings() const = 0;
    // out[slot], for every valid hit slot of the tile: the indirect irradiance there
    // (W/m^2, RGB). Other slots are left unspecified.
    virtual void irradiance(const TileResult& tile, std::vector<Vec3>& out,
                            HostPool& pool) const = 0;
    // Its part of the stats JSON "photons" section (photons used, bytes held).
    virtual nlohmann::json stats() const = 0;
    // Its part of the other sections of the pass's stats JSON (merged in), if any.
    virtual nlohmann::json pass_stats() const { return nlohmann::json::object(); }
    // Its decision layers (refine.indirect), after the eye pass.
    virtual void write_layers(Frame&) const {}
    virtual size_t memory_bytes() const = 0;
};

// The plan's estimate (its kernels built, if it has any); one per integrator.
// indirect: direct — the global map's density estimate at the shading point itself.
// indirect: final_gather — indirect_final_gather.cpp.
std::unique_ptr<IndirectEstimate> make_indirect_estimate(const RenderContext& context);
std::unique_ptr<IndirectEstimate> make_final_gather(const RenderContext& context);

}  // namespace apm
