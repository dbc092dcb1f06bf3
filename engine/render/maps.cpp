#include "engine/render/maps.h"

namespace apm {

PhotonMaps build_maps(const PhotonTraceResult& photons, const EstimateSettings& caustic,
                      const EstimateSettings& global, uint32_t seed,
                      IndirectEstimate& indirect, HostPool& pool, Profile* profile) {
    const StageTimer t(profile, "kdtree");
    PhotonMaps maps;
    maps.caustic = PhotonMap(photons.caustic);
    maps.caustic_estimate = maps.caustic.resolve(caustic);
    indirect.prepare(photons, global, seed, pool);
    maps.seconds = t.stop();
    return maps;
}

}  // namespace apm
