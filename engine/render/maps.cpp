#include "engine/render/maps.h"

#include <chrono>

namespace apm {

PhotonMaps build_maps(const PhotonTraceResult& photons, const EstimateSettings& caustic,
                      const EstimateSettings& global, uint32_t seed,
                      IndirectEstimate& indirect, HostPool& pool) {
    auto t = std::chrono::steady_clock::now();
    PhotonMaps maps;
    maps.caustic = PhotonMap(photons.caustic);
    maps.caustic_estimate = maps.caustic.resolve(caustic);
    indirect.prepare(photons, global, seed, pool);
    maps.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    return maps;
}

}  // namespace apm
