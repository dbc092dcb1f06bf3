// The maps stage: the caustic map's kd-tree, and whatever the indirect estimate
// builds from the global photons (IndirectEstimate::prepare).
#pragma once

#include <memory>

#include "engine/photon/photon_map.h"
#include "engine/render/indirect.h"

namespace apm {

struct PhotonMaps {
    PhotonMap caustic;
    EstimateSettings caustic_estimate;  // resolved (PhotonMap::resolve)
    double seconds = 0;
};

// `caustic` and `global`: each map's density-estimate settings for this pass.
PhotonMaps build_maps(const PhotonTraceResult& photons, const EstimateSettings& caustic,
                      const EstimateSettings& global, uint32_t seed,
                      IndirectEstimate& indirect, HostPool& pool);

}  // namespace apm
