// The resource plan: what a render will need before it starts, from its render plan
// and its scene alone (no OpenCL, no photons). Memory is the expected peak resident
// size, item by item; work is the rays and photon-map gathers. `apm-engine info`
// prints it, `render` refuses a plan that does not fit (--max-memory or the memory
// available), the stats JSON records it ("resources") and the progress ETA weights
// its stages by it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/render/render_plan.h"
#include "engine/scene/scene.h"

namespace apm {

// One allocation of the peak: what it is and the scene key that sizes it.
struct MemoryItem {
    std::string name;     // "frame", "exr buffer", "global photons", ...
    double bytes = 0;     // expected
    double bound = 0;     // at most (adaptive refinement up to adaptive.max_cells)
    std::string setting;  // e.g. "image.width x image.height = 300 x 450"
    std::string lower;    // what to lower, e.g. "image.width/height"
};

// The work of the stages: rays traced and photon-map gathers.
struct WorkEstimate {
    double photon_paths = 0, photon_rays = 0, photons_stored = 0;
    double eye_rays = 0, shading_points = 0, shadow_rays = 0, gathers = 0;
    // Each stage's cost in seconds of this project's reference machine: only their
    // ratios matter (the progress ETA).
    double photons_cost() const;
    double kdtree_cost() const;
    double eye_cost() const;
};

struct ResourceEstimate {
    // The items alive at the peak (the largest of the trace, eye-pass and output
    // phases), largest first.
    std::vector<MemoryItem> items;
    std::string peak_phase;
    double bytes = 0;  // expected peak RSS
    // The worst case: every map refined up to adaptive.max_cells, every pixel of a
    // tile supersampled; its phase's items, largest bound first. Render refuses on it.
    std::vector<MemoryItem> bound_items;
    std::string bound_phase;
    double bound = 0;
    WorkEstimate work;
    nlohmann::json to_json() const;
};

ResourceEstimate estimate_resources(const RenderPlan& plan, const Scene& scene);

// Memory this process may still use: /proc/meminfo's MemAvailable, lowered to the
// cgroup's limit where one is set (physical memory if neither can be read).
double available_memory_bytes();

// The one "error:" line for a plan whose bound exceeds `limit` bytes (naming the
// largest item's setting), or nothing when it fits. `flag` says whether the limit is
// --max-memory (else the memory available).
std::optional<std::string> memory_refusal(const ResourceEstimate& e, double limit,
                                          bool flag);

// "18.2 GB", "230 MB", "12 kB" (powers of 1000).
std::string format_bytes(double bytes);

// The lines `apm-engine info` prints: the memory items and the work.
std::string describe(const ResourceEstimate& e);

// The progress stages with work, in render order, and their estimated costs: a stage
// name matches the progress stages that start with it ("photons" covers "photons 2").
struct StageCost {
    std::string stage;
    double cost = 0;
};
std::vector<StageCost> stage_costs(const WorkEstimate& work);

// The share of the whole render's work done when `stage` is at fraction f of itself:
// the earlier stages' costs plus f of its own, over the total. -1 for a stage not in
// `stages` (or none with any cost).
double work_done(const std::vector<StageCost>& stages, const std::string& stage,
                 double f);

// A warning for a render whose estimated work takes more than `seconds` on the
// reference machine, naming the largest part's rays and setting; nothing otherwise.
std::optional<std::string> work_warning(const ResourceEstimate& e, const RenderPlan& plan,
                                        double seconds = 600);

// One warning per photon map whose refinement stopped at adaptive.max_cells, from a
// render's stats.
std::vector<std::string> cap_warnings(const nlohmann::json& stats);

}  // namespace apm
