#include "engine/render/render_plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

namespace apm {

const char* to_string(IntegratorKind k) {
    switch (k) {
        case IntegratorKind::PhotonMapping:
            return "photon_mapping";
        case IntegratorKind::Reference:
            return "reference";
    }
    return "?";
}

namespace {
// The side of a stratified grid of n samples (n a perfect square: the scene checks it).
int square_side(int n) { return static_cast<int>(std::lround(std::sqrt(n))); }
}  // namespace

RenderPlan make_plan(const Scene& scene, int threads) {
    RenderPlan p;
    p.mode = scene.mode;
    const bool reference = scene.mode == Mode::Reference;
    p.integrator = reference ? IntegratorKind::Reference : IntegratorKind::PhotonMapping;
    // Auto: the irradiance cache in adaptive mode, where it beats the direct estimate at
    // equal time (docs/PERFORMANCE.md, "Error against time"); conventional mode keeps
    // the paper's direct estimate. A progressive render takes the direct estimate too:
    // the cache's interpolation is an error that passes do not remove, and its passes
    // are the cheapest of the consistent estimators' (docs/PERFORMANCE.md, "Progressive
    // convergence").
    const bool auto_cache = scene.indirect == IndirectEstimator::Auto &&
                            scene.mode == Mode::Adaptive && !scene.progressive.enabled();
    p.indirect = scene.indirect != IndirectEstimator::Auto ? scene.indirect
                 : auto_cache ? IndirectEstimator::FinalGather
                              : IndirectEstimator::Direct;
    p.width = scene.width;
    p.height = scene.height;
    p.seed = scene.seed;
    p.threads = threads > 0
                    ? threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    p.dual_order = scene.adaptive.order;
    p.kernel_options = fmt::format("-DPARAM_DUAL_ORDER={}", p.dual_order);

    // The two modes are the same stages with different settings: adaptive mode turns on
    // the stages its adaptive.* switches name, conventional mode none of them.
    const bool adaptive = scene.mode == Mode::Adaptive;

    EmissionSettings& es = p.emission;
    es.refine = adaptive && scene.adaptive.photons;
    es.caustic = es.refine ? scene.adaptive.caustic : scene.photons.caustic;
    es.global = es.refine ? scene.adaptive.global : scene.photons.global;
    es.max_bounces = scene.photons.max_bounces;
    es.split = scene.adaptive.split;
    es.max_depth = scene.adaptive.max_depth;
    es.max_cells = scene.adaptive.max_cells;
    es.caustic_spread_limit = scene.adaptive.caustic_spread * scene.photons.max_radius;
    // The refinement budgets are multiples of the conventional emission (photons.*), or
    // of the coarse one where a scene gives adaptive mode the larger budget.
    auto budget = [](float multiple, int conventional, int coarse) {
        return std::llround(double(multiple) * std::max(conventional, coarse));
    };
    es.caustic_budget = budget(scene.adaptive.caustic_budget, scene.photons.caustic,
                               scene.adaptive.caustic);
    es.global_budget =
        budget(scene.adaptive.global_budget, scene.photons.global, scene.adaptive.global);
    es.stop_levels = scene.adaptive.stop_levels;
    es.caustic_min_radius = scene.photons.max_radius;

    EyeSettings& eye = p.eye;
    eye.adaptive_aa = adaptive && scene.adaptive.aa && scene.sampling.aa > 1;
    eye.adaptive_light = adaptive && scene.adaptive.light;
    eye.aa_midpoints = scene.adaptive.aa_midpoints;
    eye.aa_n = scene.sampling.aa;
    const int side = square_side(scene.sampling.light_samples);
    eye.light_samples_x = side;
    eye.light_samples_y = scene.sampling.light_samples / side;
    eye.max_specular_depth = scene.sampling.max_specular_depth;
    eye.min_throughput = scene.sampling.min_throughput;
    eye.highlight_threshold = scene.adaptive.highlight_threshold;
    eye.seed = scene.seed;
    p.path = {scene.sampling.spp, scene.sampling.max_depth, scene.sampling.rr_depth};

    // Budgets set by --set that the chosen mode ignores: a silent no-op is a trap.
    const char* mode = to_string(scene.mode);
    if (reference) {
        es.caustic = es.global = 0;  // the path tracer emits no photons
        for (const char* key :
             {"photons.caustic", "photons.global", "adaptive.caustic", "adaptive.global"})
            if (scene.overridden_keys.count(key))
                p.warnings.push_back(fmt::format(
                    "{} is ignored in reference mode; the path tracer emits no photons "
                    "(it traces sampling.spp = {} paths per pixel)",
                    key, p.path.spp));
    } else if (scene.overridden_keys.count("sampling.spp")) {
        p.warnings.push_back(fmt::format(
            "sampling.spp is ignored in {} mode; only reference mode traces paths",
            mode));
    }
    for (const char* map : {"caustic", "global"}) {
        const std::string uniform = fmt::format("photons.{}", map);
        const std::string coarse = fmt::format("adaptive.{}", map);
        const int used = std::string(map) == "caustic" ? es.caustic : es.global;
        if (es.refine && scene.overridden_keys.count(uniform))
            p.warnings.push_back(fmt::format(
                "{} is ignored in {} mode with adaptive.photons on; it emits {} = {} "
                "coarse cells (plus refinements)",
                uniform, mode, coarse, used));
        if (!es.refine && !reference && scene.overridden_keys.count(coarse))
            p.warnings.push_back(fmt::format(
                "{} is ignored in {} mode{}; it emits {} = {} photons", coarse, mode,
                adaptive ? " with adaptive.photons off" : "", uniform, used));
    }

    p.estimate = {scene.photons.k, scene.photons.max_radius, scene.photons.filter,
                  scene.photons.cone_k};
    p.progressive = scene.progressive;
    const int rays = scene.final_gather.rays;
    const GatherSettings& fg = scene.final_gather;
    p.final_gather = {square_side(rays), rays / square_side(rays),
                      fg.record_stride,  fg.cache || auto_cache,
                      fg.cache_spacing,  fg.cache_threshold};
    if (fg.cache && p.indirect == IndirectEstimator::FinalGather &&
        scene.progressive.enabled())
        p.warnings.push_back(
            "final_gather.cache with progressive passes: the passes average, but the "
            "cache's interpolation between its records stays; the render converges to "
            "it, not to the exact image (indirect: final_gather without the cache, or "
            "direct, converge)");
    return p;
}

// The sub-settings as JSON objects, field by field under their C++ names.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(EmissionSettings, caustic, global, max_bounces, refine,
                                   split, max_depth, max_cells, caustic_spread_limit,
                                   caustic_budget, global_budget, stop_levels,
                                   caustic_min_radius)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PathSettings, spp, max_depth, rr_depth)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(EyeSettings, adaptive_aa, adaptive_light, aa_midpoints,
                                   aa_n, light_samples_x, light_samples_y,
                                   max_specular_depth, min_throughput,
                                   highlight_threshold, seed)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(FinalGatherSettings, rays_x, rays_y, record_stride,
                                   cache, cache_spacing, cache_threshold)
void to_json(nlohmann::json& j, const EstimateSettings& e) {
    j = {{"k", e.k},
         {"max_radius", e.max_radius},
         {"filter", to_string(e.filter)},
         {"cone_k", e.cone_k},
         {"fixed_radius", e.fixed_radius}};
}
void to_json(nlohmann::json& j, const ProgressiveSettings& p) {
    j = {{"passes", p.passes},
         {"time", p.time},
         {"alpha", p.alpha},
         {"radius", p.radius},
         {"decisions", to_string(p.decisions)}};
}

nlohmann::json RenderPlan::to_json() const {
    return {{"mode", to_string(mode)},
            {"integrator", to_string(integrator)},
            {"indirect", to_string(indirect)},
            {"image", {{"width", width}, {"height", height}}},
            {"seed", seed},
            {"threads", threads},
            {"dual_order", dual_order},
            {"kernel_options", kernel_options},
            {"emission", emission},
            {"eye", eye},
            {"estimate", estimate},
            {"path", path},
            {"progressive", progressive},
            {"final_gather", final_gather}};
}

}  // namespace apm
