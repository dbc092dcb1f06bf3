// Progressive rendering (docs/METHOD.md, "Progressive passes"): probabilistic progressive
// photon mapping (Knaus & Zwicker 2011). Each pass traces fresh photons with its own
// seed and estimates with a fixed radius that shrinks from pass to pass; the image is the
// running mean of the passes, which converges as the passes grow.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "engine/render/integrator.h"
#include "engine/render/render_plan.h"

namespace apm {

// The seed of pass `index` (from 1): the scene's seed for pass 1, so that a one-pass
// render is the plain render; for later passes a SplitMix64 hash of (seed, index), one
// stream per pass index, so that passes never share random numbers.
uint32_t pass_seed(uint32_t seed, int index);

// r_index from r_1: r_i^2 = r_{i-1}^2 (i - 1 + alpha) / i for i >= 2.
float pass_radius(float r1, int index, float alpha);

// The seed and radii of pass `index` (from 1) of a progressive plan: pass_seed and
// pass_radius from pass 1's resolved radii `r1_caustic` and `r1_global`
// (RenderResult::caustic_radius, global_radius), which pass 1 itself ignores.
PassSpec progressive_pass(const RenderPlan& plan, int index, float r1_caustic,
                          float r1_global);

// The running mean of a progressive render's passes and their stats, added in pass-index
// order: the reduction of render_passes and of apm.distributed (docs/SCALING.md), so
// that both give the same bits.
class PassMean {
  public:
    // `render_stats` and `camera` (the render's own) go into the mean after every pass.
    PassMean(float alpha, nlohmann::json render_stats, const abi::Camera& camera);
    // Adds pass number `index`, which took `seconds`, as the passes() + 1-th pass.
    void add(RenderResult&& pass, int index, double seconds);
    int passes() const { return done_; }
    // The mean of the passes so far (at least one), as a checkpoint writes it.
    const RenderResult& mean() const { return mean_; }
    // Merged into the stats with render_stats (a section of the caller's own).
    void merge_stats(const nlohmann::json& patch);
    // Ends it: records what stopped it ("passes", "time", ...) and makes the variance
    // layer that of the mean.
    RenderResult finish(const std::string& stopped_by);

  private:
    float alpha_;
    nlohmann::json render_stats_;
    abi::Camera camera_;
    RenderResult mean_;
    nlohmann::json radii_c_ = nlohmann::json::array(), radii_g_ = nlohmann::json::array();
    nlohmann::json pass_s_ = nlohmann::json::array(),
                   pass_photons_ = nlohmann::json::array();
    nlohmann::json pixel_sums_;
    int done_ = 0;
};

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
