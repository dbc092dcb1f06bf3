// Step 1 on the host side: splits the photon budgets into emission batches (per light,
// and per specular target for caustics), runs kernels_cl/photon_trace.cl and returns
// the stored photons of each map in a deterministic order.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "apm/abi.h"
#include "engine/cl/device_scene.h"
#include "engine/scene/scene.h"

namespace apm {

struct MapStats {
    long long emitted = 0;             // photon paths started
    long long stored = 0;              // photons stored in the map
    long long refined_cells = 0;       // adaptive subdivisions (0 in conventional mode)
    long long refined_for_spread = 0;  // of those, for the caustic spread limit alone
    long long refined_paths = 0;       // children traced (at most max_cells)
    bool cap_reached = false;          // refinement stopped at max_cells
    bool budget_reached = false;       // some cells left unsplit by the refinement budget
    long long stopped_cells = 0;       // refined cells traced unsplit by the stop rule
    Vec3 emitted_power;  // sum of emitted photon powers, W (global map: exact)
    long long rays = 0;  // rays traced for this map
};

// A cell that was refined: which light and map it belonged to, and the cell.
struct RefinedCell {
    int light, map;
    abi::PhotonCell cell;
};

// One emission batch as its refinement left it: the cells it traced unsplit (the
// leaves of its refinement tree).
struct LayoutBatch {
    abi::EmitBatch batch;                     // its seed and refine are the tracer's
    std::vector<abi::CausticTarget> targets;  // caustic: the balance; global: none
    std::vector<abi::PhotonCell> leaves;
};

// A whole emission as refined. Traced again with another seed, it makes the same
// refinement decisions without predicting them (progressive.decisions: reuse).
struct EmissionLayout {
    std::vector<LayoutBatch> batches;
    MapStats caustic_stats, global_stats;  // the decisions' counts and emitted power
    std::vector<RefinedCell> refined;
};

struct PhotonTraceResult {
    std::vector<abi::Photon> caustic, global;
    MapStats caustic_stats, global_stats;
    std::vector<RefinedCell> refined;  // every refined cell, coarse ones first
    double seconds = 0;
};

// The grid of `cells` strata: a x b with a the largest divisor of cells <= sqrt(cells),
// so the count is exactly the budget.
void stratify(int cells, int& grid_x, int& grid_y);

// Splits `total` into integer shares proportional to `weights` (largest remainder).
std::vector<int> split_budget(int total, const std::vector<double>& weights);

// How photons are emitted: the budgets, and whether (and how far) cells whose
// predicted classification disagrees at their corners are refined (docs/METHOD.md).
// The render plan (engine/render/render_plan.h) decides it from the scene.
struct EmissionSettings {
    int caustic = 0, global = 0;  // coarse cells per map
    int max_bounces = 16;
    bool refine = false;
    int split = 2;      // a refined cell becomes split x split children
    int max_depth = 0;  // deepest subdivision level
    // Children refinement may add to each map; at the cap the remaining disagreeing
    // cells are traced unsplit (MapStats::cap_reached).
    int max_cells = 1000000;
    // Caustic cells whose photons are predicted to land further apart than this on the
    // receiver are refined too (scene units; 0: only disagreeing cells).
    float caustic_spread_limit = 0;
    // ---- The weak case (docs/METHOD.md §8) ----
    // Children refinement may add to each map, shared among its batches by their coarse
    // cells and spent level by level on the cells of most predicted error reduction;
    // the cells left over are traced unsplit. Unlike max_cells, reaching it is expected.
    long long caustic_budget = 1LL << 40, global_budget = 1LL << 40;
    // A refined cell whose split x split children all disagree again, stop_levels
    // levels in a row, is traced unsplit instead of its children (0: never).
    int stop_levels = 0;
    // Caustic targets smaller than this (the gather radius) get no refinement budget:
    // the gather blurs their caustics whatever refinement does.
    float caustic_min_radius = 0;
};

class PhotonTracer {
  public:
    PhotonTracer(ClContext& cl, const DeviceScene& scene, std::vector<abi::Light> lights,
                 std::vector<abi::CausticTarget> targets,
                 const std::string& build_options = "");
    // progress(f, level): the fraction of coarse cells done and the refinement level
    // being traced (optional).
    // `layout` (optional) receives the emission as refined.
    PhotonTraceResult trace(const EmissionSettings& settings, uint32_t seed,
                            const std::function<void(double, int)>& progress = {},
                            EmissionLayout* layout = nullptr);
    // The leaves of `layout`, unrefined, with `seed`: each leaf draws its own point on
    // the light, so the photons are an unbiased sample of the cells they stand for.
    PhotonTraceResult trace(const EmissionLayout& layout, uint32_t seed,
                            const std::function<void(double, int)>& progress = {});

  private:
    // Traces the coarse grid_x * grid_y cells of one batch and, level by level, the
    // children of the cells the kernel queued for refinement.
    // `record` (optional) receives the batch and the cells it traced unsplit.
    // `budget`: the children its refinement may add.
    void run_batch(abi::EmitBatch batch, int grid_x, int grid_y,
                   const EmissionSettings& es, long long budget,
                   const cl::Buffer& targets, std::vector<abi::Photon>& out,
                   MapStats& stats, std::vector<RefinedCell>& refined,
                   LayoutBatch* record);
    // One kernel launch over `cells`; appends the stored photons (in path order) and
    // returns the queued cells (in path order).
    std::vector<abi::PhotonCell> launch(abi::EmitBatch b,
                                        const std::vector<abi::PhotonCell>& cells,
                                        const cl::Buffer& targets,
                                        std::vector<abi::Photon>& out, MapStats& stats);
    uint32_t next_path_ = 0;
    long long coarse_done_ = 0, coarse_total_ = 1;
    std::function<void(double, int)> progress_;

    ClContext& cl_;
    const DeviceScene& scene_;
    std::vector<abi::Light> lights_;
    std::vector<abi::CausticTarget> targets_;
    cl::Kernel kernel_;
};

}  // namespace apm
