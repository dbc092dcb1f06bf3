#include "engine/render/progressive.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <string>

#include "engine/photon/photon_map.h"
#include "engine/render/cancel.h"

namespace apm {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// The most passes of a time-budgeted render: its budget stops it long before.
constexpr int kUnboundedPasses = 1000000;

// Adds every number of `add` into `sum` (same shape), recursively; `max_keys` take the
// larger value instead (sizes held at once, not totals).
void add_numbers(nlohmann::json& sum, const nlohmann::json& add) {
    for (auto it = add.begin(); it != add.end(); ++it) {
        nlohmann::json& s = sum[it.key()];
        if (s.is_null() && !it->is_object())
            s = *it;
        else if (it->is_object())
            add_numbers(s, *it);
        else if (it.key() == "map_bytes")
            s = std::max(s.get<double>(), it->get<double>());
        else if (it->is_number_integer())
            s = s.get<long long>() + it->get<long long>();
        else if (it->is_number())
            s = s.get<double>() + it->get<double>();
    }
}

long long stored_photons(const nlohmann::json& st) {
    return st["photons"]["caustic"]["stored"].get<long long>() +
           st["photons"]["global"]["stored"].get<long long>();
}

}  // namespace

uint32_t pass_seed(uint32_t seed, int index) {
    if (index <= 1) return seed;
    // SplitMix64 (Steele, Lea and Flood 2014) of the seed and the pass index.
    uint64_t z = (uint64_t(seed) << 32 | uint32_t(index)) + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return static_cast<uint32_t>((z ^ (z >> 31)) >> 32);
}

float pass_radius(float r1, int index, float alpha) {
    double r2 = double(r1) * r1;
    for (int i = 2; i <= index; ++i) r2 *= (i - 1 + double(alpha)) / i;
    return static_cast<float>(std::sqrt(r2));
}

PassSpec progressive_pass(const RenderPlan& plan, int index, float r1_caustic,
                          float r1_global) {
    const ProgressiveSettings& pg = plan.progressive;
    PassSpec pass{index, pass_seed(plan.seed, index)};
    const float r1 = pg.radius > 0 ? pg.radius : kAutoRadius;
    pass.caustic_radius = index == 1 ? r1 : pass_radius(r1_caustic, index, pg.alpha);
    pass.global_radius = index == 1 ? r1 : pass_radius(r1_global, index, pg.alpha);
    return pass;
}

PassMean::PassMean(float alpha, nlohmann::json render_stats, const abi::Camera& camera)
    : alpha_(alpha), render_stats_(std::move(render_stats)), camera_(camera) {}

void PassMean::add(RenderResult&& r, int index, double seconds) {
    (void)index;  // the mean weighs passes by their count, whatever their index
    ++done_;
    pass_s_.push_back(seconds);
    pass_photons_.push_back(stored_photons(r.stats));
    radii_c_.push_back(r.caustic_radius);
    radii_g_.push_back(r.global_radius);
    add_numbers(pixel_sums_, r.stats["pixels"]);
    if (done_ == 1) {
        mean_ = std::move(r);
    } else {
        mean_.frame.accumulate_mean(r.frame, done_);
        for (const char* key : {"photons", "rays", "time_s"})
            add_numbers(mean_.stats[key], r.stats[key]);
        // The photon dump holds the last pass's photons.
        mean_.caustic_photons = std::move(r.caustic_photons);
        mean_.global_photons = std::move(r.global_photons);
    }
    // Pixel counts, like the refine.* layers, are the per-pass mean.
    for (auto it = pixel_sums_.begin(); it != pixel_sums_.end(); ++it)
        mean_.stats["pixels"][it.key()] =
            it.key() == "total" ? mean_.stats["pixels"]["total"].get<long long>()
                                : std::llround(it->get<double>() / done_);
    mean_.stats["progressive"] = {
        {"passes", done_},
        {"alpha", alpha_},
        {"radius", {{"caustic", radii_c_}, {"global", radii_g_}}},
        {"pass_seconds", pass_s_},
        {"pass_photons_stored", pass_photons_},
        {"stopped_by", "passes"}};
    mean_.stats.merge_patch(render_stats_);
    mean_.camera = camera_;
}

void PassMean::merge_stats(const nlohmann::json& patch) {
    render_stats_.merge_patch(patch);
    if (done_ > 0) mean_.stats.merge_patch(patch);
}

RenderResult PassMean::finish(const std::string& stopped_by) {
    mean_.stats["progressive"]["stopped_by"] = stopped_by;
    // Each pass's variance layer is the variance of its own mean; that of the mean of
    // n independent passes is their average over n.
    for (float& v : mean_.frame.variance) v /= static_cast<float>(done_);
    return std::move(mean_);
}

RenderResult render_passes(Integrator& integrator, const RenderPlan& plan,
                           const Progress& progress, const PassCallback& on_pass,
                           const nlohmann::json& render_stats, const abi::Camera& camera,
                           const PassStatusCallback& on_status) {
    if (!plan.is_progressive()) return integrator.render_pass({1, plan.seed}, progress);

    const ProgressiveSettings& pg = plan.progressive;
    const int max_passes = pg.time > 0 && pg.passes == 1 ? kUnboundedPasses : pg.passes;
    const auto start = Clock::now();
    PassMean mean(pg.alpha, render_stats, camera);
    float r1_caustic = 0, r1_global = 0;
    std::string stopped_by = "passes";
    bool interrupted = false;
    double done_s = 0;  // when the passes so far were complete
    for (int i = 1; i <= max_passes; ++i) {
        const PassSpec pass = progressive_pass(plan, i, r1_caustic, r1_global);
        std::string stage;
        Progress pass_progress;
        if (on_status)  // the status shows the pass: the stage and its own fraction
            pass_progress = [&](double f, const char* what) {
                on_status({i, max_passes == kUnboundedPasses ? 0 : max_passes, pg.time,
                           since(start), done_s});
                if (progress) progress(f, what);
            };
        else if (progress)  // the pass in the stage's name, the fraction of all passes
            pass_progress = [&](double f, const char* what) {
                stage = max_passes == kUnboundedPasses
                            ? fmt::format("pass {} {}", i, what)
                            : fmt::format("pass {}/{} {}", i, max_passes, what);
                const double total = max_passes == kUnboundedPasses || f < 0
                                         ? -1
                                         : (i - 1 + f) / max_passes;
                progress(total, stage.c_str());
            };
        const auto t_pass = Clock::now();
        RenderResult r;
        try {
            r = integrator.render_pass(pass, pass_progress);
        } catch (const Interrupted&) {
            if (mean.passes() == 0) throw;  // nothing to show: no output at all
            interrupted = true;
            stopped_by = "interrupted";
            break;  // the pass in flight is dropped
        }
        if (i == 1) {  // the radii every later pass shrinks from
            r1_caustic = r.caustic_radius;
            r1_global = r.global_radius;
        }
        mean.add(std::move(r), i, since(t_pass));
        if (on_pass && on_pass(mean.mean(), mean.passes())) {
            stopped_by = "callback";
            break;
        }
        done_s = since(start);
        if (pg.time > 0 && since(start) >= pg.time) {
            stopped_by = "time";
            break;
        }
    }
    RenderResult result = mean.finish(stopped_by);
    result.interrupted = interrupted;
    return result;
}

}  // namespace apm
