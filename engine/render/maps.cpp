#include "engine/render/maps.h"

#include <chrono>

namespace apm {

PhotonMaps build_maps(const RenderPlan& plan, const PhotonTraceResult& photons,
                      const EstimateSettings& caustic, const EstimateSettings& global) {
    auto t = std::chrono::steady_clock::now();
    PhotonMaps maps;
    maps.caustic = PhotonMap(photons.caustic);
    maps.caustic_estimate = maps.caustic.resolve(caustic);
    maps.indirect = make_indirect_estimate(plan);
    maps.indirect->prepare(photons, global);
    maps.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    return maps;
}

}  // namespace apm
