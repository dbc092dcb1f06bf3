// The final gather's device and lookup work (docs/METHOD.md §9): gather rays from
// shading points to precomputed irradiance, and the irradiance cache's records, the
// gather at an image point with its derivatives by the dual numbers.
#pragma once

#include <vector>

#include "engine/photon/irradiance_records.h"
#include "engine/render/integrator.h"
#include "engine/render/parallel.h"

namespace apm {

// The final gather at one image point: E and its derivatives per pixel of the image
// plane. valid: the camera ray's first hit is diffuse or glossy.
struct GatherRecord {
    bool valid = false;
    int material = -1;
    Vec3 position, normal;
    Vec3 e, de_dpx, de_dpy;  // W/m^2 (RGB), per pixel
    // The harmonic mean distance to the surfaces its gather rays hit (Ward's R_i):
    // how far E can be reused from this record in the scene.
    float harmonic_distance = 0;
};

class FinalGather {
  public:
    explicit FinalGather(const RenderContext& context);
    // This pass's records, from every global photon (the gather is the only estimate
    // of the paths with a bounce after the shading point, so E must hold all light).
    // `settings`: the density estimates of the precomputed irradiance (a kAutoRadius
    // fixed radius resolved from all global photons).
    void prepare(const PhotonTraceResult& photons, const EstimateSettings& settings,
                 uint32_t seed, HostPool& pool);
    const EstimateSettings& estimate() const { return estimate_; }

    // A gather's stratified rays per point: x * y.
    struct Rays {
        int x = 0, y = 0;
        int count() const { return x * y; }
    };
    // The whole budget: final_gather.rays, a pixel's gather when it has one sample.
    Rays rays() const { return {params_.rays_x, params_.rays_y}; }
    // The share of one of a pixel's `samples` sub-samples: each axis divided by
    // floor(sqrt(samples)), rounded, at least one ray, so that a supersampled pixel
    // gathers about as many rays as a pixel with one sample (the sub-samples average
    // their noise).
    Rays rays_per_sample(int samples) const;

    // E at each point (nearest records at the gather hits) from `rays` per point; with
    // `harmonic_distance`, also each point's harmonic mean distance to its gather hits
    // (GatherRecord's).
    std::vector<Vec3> gather(const std::vector<abi::HitRecord>& points, HostPool& pool,
                             Rays rays,
                             std::vector<float>* harmonic_distance = nullptr) const;
    // Records at image points xy (x0, y0, x1, y1, ..., pixels; the smooth record field
    // at the gather hits, so that E is differentiable).
    std::vector<GatherRecord> records(const std::vector<float>& xy, HostPool& pool) const;

    long long rays_traced() const { return rays_; }
    long long record_misses() const { return record_misses_; }
    size_t irradiance_records() const { return records_.size(); }
    size_t global_photons() const { return map_.size(); }
    size_t memory_bytes() const { return map_.memory_bytes() + records_.memory_bytes(); }

  private:
    // Whether gather rays read the nearest precomputed record. A progressive pass (a
    // fixed radius) reads the fixed-radius estimate at the gather hit itself instead:
    // the records are every record_stride-th photon of the pass, so the nearest one
    // lies as far in every pass and its displacement is a bias that shrinking the
    // radius does not remove (docs/METHOD.md, "Progressive passes").
    bool lookup_records() const { return !(estimate_.fixed_radius > 0); }

    abi::GatherParams launch_params(size_t points, Rays rays) const;
    template <class Hit, class Kernel>
    std::vector<Hit> launch(Kernel& kernel, size_t points, Rays rays,
                            const cl::Buffer& in) const;

    ClContext& cl_;
    const DeviceScene& device_;
    std::vector<abi::Material> materials_;
    EstimateSettings estimate_;
    mutable cl::Kernel trace_, frames_, dual_;
    abi::GatherParams params_{};
    int record_stride_ = 4;
    bool cache_ = false;  // final_gather.cache: records() reads the smooth field
    PhotonMap map_;
    IrradianceRecords records_;
    // This pass's counts (the rendering thread calls gather() and records()).
    mutable long long rays_ = 0, record_misses_ = 0;
};

}  // namespace apm
