// Step 2 on the device: for one tile of pixels, runs kernels_cl/eye_trace.cl (eye
// paths through the specular chain to their shading points) and kernels_cl/shade.cl
// (direct light at those points), and reads the results back.
#pragma once

#include <vector>

#include "apm/abi.h"
#include "engine/cl/device_scene.h"
#include "engine/scene/scene.h"

namespace apm {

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

    // build_options: the -D knobs (the dual order) for the kernels.
    EyePass(ClContext& cl, const DeviceScene& scene, const Scene& settings,
            float ray_epsilon, const std::string& build_options);
    // Adaptive AA: side[i] = n where the classification prediction of pixel
    // first_pixel + i disagrees, else 1.
    std::vector<int> classify(int first_pixel, int num_pixels);
    // side[i] = n (n x n sub-samples) or 1 (the centre only) for pixel first_pixel + i.
    void run(int first_pixel, const std::vector<int>& side, TileResult& out);

  private:
    ClContext& cl_;
    const DeviceScene& scene_;
    abi::EyeParams params_{};
    cl::Kernel classify_, eye_, shade_;
};

}  // namespace apm
