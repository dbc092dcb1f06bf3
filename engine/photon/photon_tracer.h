// Step 1 on the host side: splits the photon budgets into emission batches (per light,
// and per specular target for caustics), runs kernels_cl/photon_trace.cl and returns
// the stored photons of each map in a deterministic order.
#pragma once

#include <cstdint>
#include <vector>

#include "apm/abi.h"
#include "engine/cl/device_scene.h"
#include "engine/scene/scene.h"

namespace apm {

struct MapStats {
    long long emitted = 0;        // photon paths started
    long long stored = 0;         // photons stored in the map
    long long refined_cells = 0;  // adaptive subdivisions (0 in conventional mode)
    Vec3 emitted_power;           // sum of emitted photon powers, W (global map: exact)
    long long rays = 0;           // rays traced for this map
};

struct PhotonTraceResult {
    std::vector<abi::Photon> caustic, global;
    MapStats caustic_stats, global_stats;
    double seconds = 0;
};

// The grid of `cells` strata: a x b with a the largest divisor of cells <= sqrt(cells),
// so the count is exactly the budget.
void stratify(int cells, int& grid_x, int& grid_y);

// Splits `total` into integer shares proportional to `weights` (largest remainder).
std::vector<int> split_budget(int total, const std::vector<double>& weights);

class PhotonTracer {
public:
    PhotonTracer(ClContext& cl, const DeviceScene& scene, std::vector<abi::Light> lights,
                 std::vector<abi::CausticTarget> targets, float ray_epsilon);
    PhotonTraceResult trace(const PhotonSettings& settings, uint32_t seed);

private:
    void run_batch(abi::EmitBatch batch, const cl::Buffer& targets,
                   std::vector<abi::Photon>& out, MapStats& stats);

    ClContext& cl_;
    const DeviceScene& scene_;
    std::vector<abi::Light> lights_;
    std::vector<abi::CausticTarget> targets_;
    float ray_epsilon_;
    cl::Kernel kernel_;
};

}  // namespace apm
