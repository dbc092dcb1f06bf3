#include "engine/photon/irradiance_records.h"

#include <algorithm>
#include <cmath>

namespace apm {

void IrradianceRecords::build(std::vector<abi::Photon> records,
                              const EstimateSettings& settings) {
    records_ = PhotonMap(std::move(records));
    search_ = settings;
    search_.k = kCandidates;
    search_.max_radius = 2.0f * settings.max_radius;
    smooth_ = settings;
    smooth_.k = kSmoothCandidates;
}

const std::vector<PhotonNeighbor>& IrradianceRecords::agreeing(
    Vec3 x, Vec3 n, const EstimateSettings& search) const {
    thread_local std::vector<PhotonNeighbor> found;
    found = records_.gather(x, n, search);
    const std::vector<abi::Photon>& rec = records_.photons();
    std::erase_if(found, [&](const PhotonNeighbor& f) {
        return !(dot(decode_oct(rec[f.index].normal_oct), n) > kNormalAgree);
    });
    std::sort(found.begin(), found.end(),
              [](const PhotonNeighbor& a, const PhotonNeighbor& b) {
                  return a.dist2 < b.dist2;
              });
    return found;
}

bool IrradianceRecords::lookup(Vec3 x, Vec3 n, Vec3& irradiance) const {
    const std::vector<PhotonNeighbor>& found = agreeing(x, n, search_);
    if (found.empty()) return false;
    const abi::Float3& e = records_.photons()[found.front().index].power;
    irradiance = Vec3(e.x, e.y, e.z);
    return true;
}

bool IrradianceRecords::smooth(Vec3 x, Vec3 n, Vec3& irradiance, Vec3 grad[3]) const {
    const std::vector<PhotonNeighbor>& found = agreeing(x, n, smooth_);
    // E = sum w_i E_i / sum w_i, w_i = (1 - d_i^2 / h^2)^2:
    // dE/dx = sum dw_i/dx (E_i - E) / sum w_i, dw_i/dx = -4 (1 - d_i^2/h^2) (x - x_i) /
    // h^2.
    const float inv_h2 = 1.0f / (smooth_.max_radius * smooth_.max_radius);
    const std::vector<abi::Photon>& rec = records_.photons();
    float wsum = 0;
    Vec3 esum(0.0f);
    for (const PhotonNeighbor& f : found) {
        const float u = std::max(0.0f, 1.0f - f.dist2 * inv_h2);
        const abi::Float3& e = rec[f.index].power;
        wsum += u * u;
        esum = esum + Vec3(e.x, e.y, e.z) * (u * u);
    }
    if (!(wsum > 0.0f)) return false;
    irradiance = esum / wsum;
    grad[0] = grad[1] = grad[2] = Vec3(0.0f);
    for (const PhotonNeighbor& f : found) {
        const abi::Photon& r = rec[f.index];
        const float u = std::max(0.0f, 1.0f - f.dist2 * inv_h2);
        const Vec3 d = x - Vec3(r.position.x, r.position.y, r.position.z);
        const Vec3 de = (Vec3(r.power.x, r.power.y, r.power.z) - irradiance) *
                        (-4.0f * u * inv_h2 / wsum);
        grad[0] = grad[0] + de * d.x;
        grad[1] = grad[1] + de * d.y;
        grad[2] = grad[2] + de * d.z;
    }
    return true;
}

}  // namespace apm
