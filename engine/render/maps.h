// The maps stage: the caustic map's kd-tree, and whatever the indirect estimate
// builds from the global photons (IndirectEstimate::prepare).
#pragma once

#include <memory>

#include "engine/photon/photon_map.h"
#include "engine/render/indirect.h"

namespace apm {

struct PhotonMaps {
    PhotonMap caustic;
    double seconds = 0;
};

PhotonMaps build_maps(const PhotonTraceResult& photons, uint32_t seed,
                      IndirectEstimate& indirect, HostPool& pool);

}  // namespace apm
