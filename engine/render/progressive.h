// Progressive rendering (docs/METHOD.md, "Progressive passes"): probabilistic progressive
// photon mapping (Knaus & Zwicker 2011). Each pass traces fresh photons with its own
// seed and estimates with a fixed radius that shrinks from pass to pass; the image is the
// running mean of the passes, which converges as the passes grow.
#pragma once

#include <cstdint>
#include <functional>

#include "engine/render/integrator.h"
#include "engine/render/render_plan.h"

namespace apm {

// The seed of pass `index` (from 1): the scene's seed for pass 1, so that a one-pass
// render is the plain render; for later passes a SplitMix64 hash of (seed, index), one
// stream per pass index, so that passes never share random numbers.
uint32_t pass_seed(uint32_t seed, int index);

// r_index from r_1: r_i^2 = r_{i-1}^2 (i - 1 + alpha) / i for i >= 2.
float pass_radius(float r1, int index, float alpha);

// Called after every completed pass with the running mean (its stats so far) and the
// number of passes in it; returning true stops the render there (a target error
// reached, say). Checkpoints are written from here.
using PassCallback = std::function<bool(const RenderResult& mean, int passes)>;

// Where a progressive render stands, for a progress display (engine/cli/progress.h).
struct PassStatus {
    int pass = 1;          // the pass in flight, from 1
    int max_passes = 0;    // the plan's passes; 0: as many as the time budget allows
    double budget_s = 0;   // the time budget (progressive.time); 0: none
    double elapsed_s = 0;  // since pass 1 began
    double done_s = 0;     // of that, until the passes before this one were complete
};
// Called with the status at every stage of every pass, before `progress`; with it,
// `progress` gets each stage's own name and fraction, without it "pass i/N stage"
// and the fraction of all the passes.
using PassStatusCallback = std::function<void(const PassStatus&)>;

// Renders the plan's passes with `integrator` (a one-pass plan: exactly render_pass of
// pass 1) and returns their mean, with the stats of all of them: photons, rays and stage
// times summed, and a "progressive" section (passes, radii, per-pass time and photons,
// what stopped it). `render_stats` and `camera` (the render's own: scene, device, plan,
// settings) go into the mean before every on_pass, so that a checkpoint is as complete
// as the final result.
RenderResult render_passes(Integrator& integrator, const RenderPlan& plan,
                           const Progress& progress, const PassCallback& on_pass = {},
                           const nlohmann::json& render_stats = {},
                           const abi::Camera& camera = {},
                           const PassStatusCallback& on_status = {});

}  // namespace apm
