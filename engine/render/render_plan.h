// The render plan: every decision a render makes from the scene and the command line,
// resolved once. Each stage reads its part of the plan; no stage decides a switch of
// its own. `apm-engine info` prints it and the stats JSON records it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/photon/photon_map.h"
#include "engine/photon/photon_tracer.h"
#include "engine/scene/scene.h"

namespace apm {

// Which estimator renders the image (docs/METHOD.md): the photon mapper of the paper,
// in its conventional or adaptive settings, or the reference path tracer.
enum class IntegratorKind { PhotonMapping, Reference };

// The eye pass: anti-aliasing, area-light sampling and the specular chain.
struct EyeSettings {
    bool adaptive_aa = false;     // supersample only where the AA prediction disagrees
    bool adaptive_light = false;  // m samples only where a light test disagrees
    bool aa_midpoints = false;    // AA predicts at the pixel's edge midpoints too
    int aa_n = 1;                 // n x n sub-samples for a supersampled pixel
    int light_samples_x = 1, light_samples_y = 1;  // m = x * y stratified samples
    int max_specular_depth = 32;
    float min_throughput = 0.01f;
    float highlight_threshold = 0.1f;
    uint32_t seed = 1;
};

// The reference path tracer (reference mode): paths per pixel and their length.
struct PathSettings {
    int spp = 16;
    int max_depth = 64;  // scattering vertices per path at most
    int rr_depth = 3;    // vertices before Russian roulette starts
};

// indirect: final_gather (docs/METHOD.md §9): rays_x * rays_y stratified cosine rays per
// shading point, reading irradiance precomputed at every record_stride-th global photon.
// With cache: the irradiance cache of docs/METHOD.md §9 (records every cache_spacing
// pixels, split where predictions disagree by more than cache_threshold).
struct FinalGatherSettings {
    int rays_x = 8, rays_y = 8;
    int record_stride = 4;
    bool cache = false;
    int cache_spacing = 8;
    float cache_threshold = 0.1f;
};

struct RenderPlan {
    Mode mode = Mode::Adaptive;
    IntegratorKind integrator = IntegratorKind::PhotonMapping;
    IndirectEstimator indirect = IndirectEstimator::Direct;
    int width = 0, height = 0;
    uint32_t seed = 1;
    int threads = 1;                  // host threads for the gathers (resolved: >= 1)
    int dual_order = 1;               // Taylor order of every prediction
    std::string kernel_options;       // the -D knobs every kernel program is built with
    EmissionSettings emission;        // step 1: budgets and refinement
    EyeSettings eye;                  // step 2: AA and the area light
    EstimateSettings estimate;        // photon-map density estimates
    PathSettings path;                // reference mode's path tracer
    ProgressiveSettings progressive;  // the passes (one, unless progressive)
    FinalGatherSettings final_gather;
    // One line per --set budget this plan ignores, naming the key it uses.
    std::vector<std::string> warnings;

    // Every field, with the scene file's names for enumerations.
    nlohmann::json to_json() const;
    // More than one pass or a time budget: fixed-radius passes averaged (docs/METHOD.md).
    bool is_progressive() const { return progressive.enabled(); }
};

// Resolves the plan of `scene`; threads = 0 means all cores.
RenderPlan make_plan(const Scene& scene, int threads = 0);

const char* to_string(IntegratorKind k);

}  // namespace apm
