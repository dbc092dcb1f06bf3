// A photon map: the stored photons of one kind in a nanoflann kd-tree, and Jensen's
// radiance estimate over the k nearest of them within a maximum radius.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "apm/abi.h"
#include "engine/scene/scene.h"

namespace apm {

struct EstimateSettings {
    int k = 100;
    float max_radius = 0.1f;
    PhotonFilter filter = PhotonFilter::Cone;
    float cone_k = 1.1f;
    // > 0: every agreeing photon within this radius, no k cap, over its disc: the
    // fixed-radius estimate of a progressive pass (k and max_radius then unused).
    // kAutoRadius: the same at the map's own mean k-nearest radius (PhotonMap::resolve).
    float fixed_radius = 0;
};
inline constexpr float kAutoRadius = -1.0f;

// One photon an estimate uses: its index in the photons given to the PhotonMap and its
// squared distance from the query point.
struct PhotonNeighbor {
    uint32_t index;
    float dist2;
};

inline constexpr uint32_t kNoPhoton = 0xffffffffu;

class PhotonMap {
  public:
    PhotonMap();  // empty: every estimate is zero
    explicit PhotonMap(std::vector<abi::Photon> photons);
    ~PhotonMap();
    PhotonMap(PhotonMap&&) noexcept;
    PhotonMap& operator=(PhotonMap&&) noexcept;

    // Irradiance (W/m^2, RGB) at x on a surface with unit normal n: the flux of the
    // k nearest photons within settings.max_radius whose stored normal agrees with n
    // (dot > 0.5, so that photons on another surface are not counted), divided by the
    // filter-normalised disc area pi r^2, r = distance to the farthest one used (the
    // max radius when fewer than k are found). Multiply by albedo / pi for radiance.
    // `exclude`: a photon left out (an estimate at a photon's own position, which would
    // otherwise count it: a bias of 1 / (photons in the disc), which grows as a
    // progressive radius shrinks). Thread-safe.
    Vec3 irradiance(Vec3 x, Vec3 n, const EstimateSettings& settings,
                    uint32_t exclude = kNoPhoton) const;
    // The photons irradiance() sums at (x, n), in no particular order.
    std::vector<PhotonNeighbor> gather(Vec3 x, Vec3 n,
                                       const EstimateSettings& settings) const;
    // The same into `found`, whose storage is reused (searches many times a pass).
    void gather(Vec3 x, Vec3 n, const EstimateSettings& settings,
                std::vector<PhotonNeighbor>& found) const;

    // The mean distance to the k-th nearest agreeing photon (capped at max_radius), over
    // up to `samples` photons taken evenly through the order given: a progressive
    // render's first radius. 0 for an empty map.
    float mean_knn_radius(const EstimateSettings& settings, size_t samples = 4096) const;
    // `settings` with a kAutoRadius fixed radius replaced by mean_knn_radius (the cap
    // when the map is empty).
    EstimateSettings resolve(EstimateSettings settings) const;

    size_t size() const;
    // The photons given at indices 0, step, 2 step, ..., in that order (they are
    // stored in the kd-tree's leaf order, so that a search reads each leaf from one run
    // of memory). `order`: their positions in the result, in the stored order (queries
    // at them in that order walk the tree coherently).
    std::vector<abi::Photon> every(size_t step,
                                   std::vector<uint32_t>* order = nullptr) const;
    // Bytes held: photon records, the stored-to-given index map, and the kd-tree's index
    // and nodes.
    size_t memory_bytes() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Octahedral encoding of a unit vector into 2 x 16 bits (Photon::normal_oct); the
// kernels use the same mapping (kernels_cl/include/apm/shared_math.h).
uint32_t encode_oct(Vec3 n);
Vec3 decode_oct(uint32_t code);

// Whether a photon's stored normal agrees with the unit normal n: dot(normalize(v), n)
// > 0.5 without the square root (dot > 0 and dot^2 > |v|^2 / 4), v the decoded,
// unnormalised normal and vv = dot(v, v) (searches that decode once pass them). Every
// search over photons or records uses this one test.
inline bool photon_normal_agrees(Vec3 v, float vv, Vec3 n) {
    const float d = dot(v, n);
    return (d > 0.0f) & (d * d > 0.25f * vv);  // no branch: searches test many
}
inline bool photon_normal_agrees(uint32_t code, Vec3 n) {
    const abi::Float3 c = abi::Oct_DecodeUnnormalized(code);
    const Vec3 v(c.x, c.y, c.z);
    return photon_normal_agrees(v, dot(v, v), n);
}

}  // namespace apm
