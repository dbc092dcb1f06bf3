#include "engine/photon/irradiance_records.h"

#include <algorithm>

namespace apm {

void IrradianceRecords::build(std::vector<abi::Photon> records,
                              const EstimateSettings& settings) {
    records_ = PhotonMap(std::move(records));
    search_ = settings;
    search_.k = kCandidates;
    search_.max_radius = 2.0f * settings.max_radius;
}

bool IrradianceRecords::lookup(Vec3 x, Vec3 n, Vec3& irradiance) const {
    thread_local std::vector<PhotonNeighbor> found;
    found = records_.gather(x, n, search_);
    std::sort(found.begin(), found.end(),
              [](const PhotonNeighbor& a, const PhotonNeighbor& b) {
                  return a.dist2 < b.dist2;
              });
    const std::vector<abi::Photon>& rec = records_.photons();
    for (const PhotonNeighbor& f : found) {
        const abi::Photon& r = rec[f.index];
        if (dot(decode_oct(r.normal_oct), n) > kNormalAgree) {
            irradiance = Vec3(r.power.x, r.power.y, r.power.z);
            return true;
        }
    }
    return false;
}

}  // namespace apm
