// Step 2, the eye pass. EyePass runs one tile of pixels on the device:
// kernels_cl/eye_trace.cl (eye paths through the specular chain to their shading
// points) and kernels_cl/shade.cl (direct light at those points). run_eye_pass walks
// the image tile by tile and adds the photon-map estimates at every shading point.
#pragma once

#include <functional>
#include <vector>

#include "apm/abi.h"
#include "engine/cl/device_scene.h"
#include "engine/output/frame.h"
#include "engine/photon/photon_map.h"
#include "engine/render/render_plan.h"

namespace apm {

class IndirectEstimate;
class HostPool;
struct ReusedDecisions;

struct TileResult {
    int first_pixel = 0, num_pixels = 0, max_hits = 0;
    std::vector<int> sample_offset;    // pixel i's sub-samples: [offset[i], offset[i+1])
    std::vector<abi::HitRecord> hits;  // max_hits slots per sub-sample
    std::vector<int> hit_counts;       // valid slots per sub-sample
    std::vector<float> emission;       // RGB per sub-sample (weighted)
    std::vector<float> direct;         // RGB per slot (weighted)
    std::vector<int> decisions;        // APM_DECIDE_* bits per slot
    long long eye_rays = 0, shadow_rays = 0;
};

class EyePass {
  public:
    static constexpr int kMaxHits = 8;

    EyePass(ClContext& cl, const DeviceScene& scene, const RenderPlan& plan);
    // Adaptive AA: side[i] = n where the classification prediction of pixel
    // first_pixel + i disagrees, else 1.
    std::vector<int> classify(int first_pixel, int num_pixels);
    // side[i] = n (n x n sub-samples) or 1 (the centre only) for pixel first_pixel + i.
    void run(int first_pixel, const std::vector<int>& side, TileResult& out);
    // The pass's seed for the sub-sample jitter and the light samples.
    void set_seed(uint32_t seed) { params_.seed = seed; }
    // Where the eye pass's stage spans go (null when not profiling).
    Profile* profile() const { return cl_.profile(); }

  private:
    ClContext& cl_;
    const DeviceScene& scene_;
    abi::EyeParams params_{};
    cl::Kernel classify_, eye_, shade_;
};

// Per pixel: its shading points, and how many of them sampled the light m times,
// for each reason (the decision maps are made from these).
struct ShadingCounts {
    std::vector<int> points, oversampled, by_shade, by_shadow, by_highlight;
};

struct EyePassResult {
    ShadingCounts counts;
    long long eye_rays = 0, shadow_rays = 0, aa_supersampled = 0;
    double seconds = 0, kernel_seconds = 0;  // the rest is the photon-map estimates
};

// The whole image: the AA decision (refine.aa), the sub-samples' direct light, the
// caustic map's estimate and `indirect`'s at every shading point, into `frame`.
// `reused` (optional): the AA decisions to record, or once recorded to replay instead
// of predicting them (decisions.h).
EyePassResult run_eye_pass(EyePass& eye, const RenderPlan& plan,
                           const std::vector<abi::Material>& materials,
                           const PhotonMap& caustic_map,
                           const EstimateSettings& caustic_estimate,
                           const IndirectEstimate& indirect, HostPool& pool, Frame& frame,
                           const std::function<void(double, const char*)>& progress,
                           ReusedDecisions* reused = nullptr);

}  // namespace apm
