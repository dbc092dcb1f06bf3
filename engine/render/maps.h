// The maps stage: the caustic map's kd-tree, and whatever the indirect estimate
// builds from the global photons (IndirectEstimate::prepare).
#pragma once

#include <memory>

#include "engine/photon/photon_map.h"
#include "engine/profile/profile.h"
#include "engine/render/indirect.h"

namespace apm {

struct PhotonMaps {
    PhotonMap caustic;
    EstimateSettings caustic_estimate;  // resolved (PhotonMap::resolve)
    double seconds = 0;                 // the kdtree stage
};

// `caustic` and `global`: each map's density-estimate settings for this pass;
// `profile`: where the stage's span goes when profiling.
PhotonMaps build_maps(const PhotonTraceResult& photons, const EstimateSettings& caustic,
                      const EstimateSettings& global, uint32_t seed,
                      IndirectEstimate& indirect, HostPool& pool, Profile* profile);

}  // namespace apm
