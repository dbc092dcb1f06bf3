#include "engine/photon/photon_tracer.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace apm {

namespace {
// The caustic map's photons draw from another stream than the global map's.
constexpr uint32_t kCausticSeedSalt = 0xc0ffee11u;
}  // namespace

void stratify(int cells, int& grid_x, int& grid_y) {
    int a = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(cells))));
    while (a > 1 && cells % a != 0) --a;
    grid_x = a;
    grid_y = cells / a;
}

std::vector<int> split_budget(int total, const std::vector<double>& weights) {
    std::vector<int> out(weights.size(), 0);
    double sum = std::accumulate(weights.begin(), weights.end(), 0.0);
    if (weights.empty() || sum <= 0) return out;
    std::vector<std::pair<double, size_t>> rest;
    int used = 0;
    for (size_t i = 0; i < weights.size(); ++i) {
        double share = total * weights[i] / sum;
        out[i] = static_cast<int>(std::floor(share));
        used += out[i];
        rest.push_back({share - out[i], i});
    }
    std::stable_sort(rest.begin(), rest.end(),
                     [](auto& a, auto& b) { return a.first > b.first; });
    for (int i = 0; i < total - used; ++i) ++out[rest[i % rest.size()].second];
    return out;
}

PhotonTracer::PhotonTracer(ClContext& cl, const DeviceScene& scene,
                           std::vector<abi::Light> lights,
                           std::vector<abi::CausticTarget> targets,
                           const std::string& build_options)
    : cl_(cl),
      scene_(scene),
      lights_(std::move(lights)),
      targets_(std::move(targets)),
      kernel_(cl.build("photon_trace.cl", build_options), "Photon_Trace") {}

std::vector<abi::PhotonCell> PhotonTracer::launch(
    abi::EmitBatch b, const std::vector<abi::PhotonCell>& cells,
    const cl::Buffer& targets, std::vector<abi::Photon>& out, MapStats& stats) {
    const size_t n = cells.size();
    b.num_cells = static_cast<int>(n);
    stats.emitted += static_cast<long long>(n);
    cl::Buffer cell_buf = upload(cl_, cells);
    // Capacity guesses; the kernel counts past them and we rerun once with exact sizes.
    size_t capacity = b.map == APM_MAP_GLOBAL ? 3 * n + 1024 : n + 1024;
    size_t queue_capacity = b.refine ? n / 4 + 1024 : 1;
    for (int attempt = 0; attempt < 2; ++attempt) {
        cl::Buffer photons(cl_.context(), CL_MEM_WRITE_ONLY,
                           capacity * sizeof(abi::Photon));
        cl::Buffer keys(cl_.context(), CL_MEM_WRITE_ONLY, capacity * sizeof(uint64_t));
        cl::Buffer queue(cl_.context(), CL_MEM_WRITE_ONLY,
                         queue_capacity * sizeof(abi::PhotonCell));
        int zero[3] = {0, 0, 0};
        cl::Buffer counter(cl_.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                           sizeof(zero), zero);
        b.capacity = static_cast<int>(capacity);
        b.queue_capacity = static_cast<int>(queue_capacity);
        set_args(kernel_, scene_.nodes, scene_.prims, scene_.materials, scene_.lights,
                 targets, b, cell_buf, photons, keys, queue, counter);
        cl_.launch(kernel_, global_range(n));
        int counts[3] = {0, 0, 0};
        cl_.queue().enqueueReadBuffer(counter, CL_TRUE, 0, sizeof(counts), counts);
        if (static_cast<size_t>(counts[0]) > capacity ||
            static_cast<size_t>(counts[2]) > queue_capacity) {
            capacity = std::max<size_t>(capacity, counts[0]);
            queue_capacity = std::max<size_t>(queue_capacity, counts[2]);
            continue;
        }
        const int count = counts[0];
        std::vector<abi::Photon> got;
        std::vector<uint64_t> key;
        read_back(cl_, photons, got, count);
        read_back(cl_, keys, key, count);
        // Atomic slots come in thread order; the path/bounce key restores one order.
        std::vector<uint32_t> idx(count);
        std::iota(idx.begin(), idx.end(), 0u);
        std::sort(idx.begin(), idx.end(),
                  [&](uint32_t a, uint32_t c) { return key[a] < key[c]; });
        out.reserve(out.size() + count);
        for (uint32_t i : idx) out.push_back(got[i]);
        stats.stored += count;
        stats.rays += counts[1];
        std::vector<abi::PhotonCell> queued;
        read_back(cl_, queue, queued, counts[2]);
        std::sort(queued.begin(), queued.end(),
                  [](const abi::PhotonCell& a, const abi::PhotonCell& c) {
                      return a.path < c.path;
                  });
        return queued;
    }
    throw std::runtime_error("photon buffers did not grow to the kernel's counts");
}

namespace {

// A disagreeing cell that refinement may split, with what ranks it against the others.
struct Candidate {
    abi::PhotonCell cell;
    int streak;     // levels in a row at which its whole group of siblings disagreed
    float benefit;  // predicted error reduction of splitting it
    int corners() const {
        return int((cell.flags & APM_CELL_CORNERS_MASK) >> APM_CELL_CORNERS_SHIFT);
    }
};

}  // namespace

void PhotonTracer::run_batch(abi::EmitBatch b, int grid_x, int grid_y,
                             const EmissionSettings& es, long long budget,
                             const cl::Buffer& targets, std::vector<abi::Photon>& out,
                             MapStats& stats, std::vector<RefinedCell>& refined,
                             LayoutBatch* record) {
    b.coarse_cells = grid_x * grid_y;
    b.max_depth = es.refine ? es.max_depth : 0;
    if (record) record->batch = b;
    std::vector<abi::PhotonCell>* leaves = record ? &record->leaves : nullptr;
    std::vector<abi::PhotonCell> cells;
    cells.reserve(static_cast<size_t>(grid_x) * grid_y);
    for (int y = 0; y < grid_y; ++y)
        for (int x = 0; x < grid_x; ++x)
            cells.push_back({float(x) / float(grid_x), float(y) / float(grid_y),
                             1.0f / float(grid_x), 1.0f / float(grid_y), -1.0f, -1.0f,
                             next_path_++, 0, 0u, 0, 0, 0});
    const int s = es.split;
    const size_t group = static_cast<size_t>(s) * s;
    const long long children = static_cast<long long>(group);
    long long spent = 0;             // children this batch's refinement added
    std::vector<Candidate> parents;  // the cells split at the previous level
    size_t parents_refined_at = 0;   // where their entries start in `refined`
    for (int depth = 0; !cells.empty(); ++depth) {
        if (progress_) progress_(double(coarse_done_) / double(coarse_total_), depth);
        // Predictions only where a split can follow: once the budget or max_cells is
        // spent, the cells are traced as they are (the same photons, without the cost).
        const bool room =
            budget - spent >= children && es.max_cells - stats.refined_paths >= children;
        b.refine = es.refine && depth < es.max_depth && room ? 1 : 0;
        if (es.refine && depth < es.max_depth && !room)
            (budget - spent >= children ? stats.cap_reached : stats.budget_reached) =
                true;
        std::vector<abi::PhotonCell> queued = launch(b, cells, targets, out, stats);
        // Both in path order: a cell not queued was traced (its photon is stored).
        std::vector<int> queued_at(cells.size(), -1);
        for (size_t i = 0, q = 0; i < cells.size(); ++i) {
            while (q < queued.size() && queued[q].path < cells[i].path) ++q;
            if (q < queued.size() && queued[q].path == cells[i].path)
                queued_at[i] = int(q);
            else if (leaves)
                leaves->push_back(cells[i]);
        }
        std::vector<abi::PhotonCell>
            unsplit;  // traced as they are, with their whole power
        // ---- The stop rule: groups whose children all disagree again ----
        std::vector<Candidate> candidates;
        std::vector<uint32_t> stopped;  // paths of parents traced unsplit instead
        if (depth == 0) {
            for (const auto& c : queued) candidates.push_back({c, 0, 0});
        } else {
            for (size_t g = 0; g < parents.size(); ++g) {
                size_t n = 0;
                int corners = 0;
                for (size_t k = g * group; k < (g + 1) * group; ++k)
                    if (queued_at[k] >= 0) {
                        ++n;
                        corners += Candidate{queued[queued_at[k]], 0, 0}.corners();
                    }
                const int streak = n == group ? parents[g].streak + 1 : 0;
                if (n == group && es.stop_levels > 0 && streak >= es.stop_levels) {
                    // None of its children was stored: the parent's photon replaces them.
                    abi::PhotonCell p = parents[g].cell;
                    p.flags &= APM_CELL_EDGE;
                    unsplit.push_back(p);
                    stopped.push_back(p.path);
                    continue;
                }
                // The lineage's progress: the disagreeing corners left after the split,
                // against the parent's (as many children as corners would be none).
                const double left =
                    double(corners) / (double(group) * std::max(1, parents[g].corners()));
                const float lineage = float(std::max(0.0, 1.0 - left));
                for (size_t k = g * group; k < (g + 1) * group; ++k)
                    if (queued_at[k] >= 0)
                        candidates.push_back({queued[queued_at[k]], streak, lineage});
            }
        }
        for (auto& c : candidates)
            c.benefit = (depth == 0 ? 1.0f : c.benefit) * c.corners();
        if (!stopped.empty()) {  // they end unsplit: no longer refined cells
            stats.stopped_cells += static_cast<long long>(stopped.size());
            stats.refined_cells -= static_cast<long long>(stopped.size());
            auto first = refined.begin() + static_cast<long>(parents_refined_at);
            refined.erase(std::remove_if(first, refined.end(),
                                         [&](const RefinedCell& r) {
                                             return std::binary_search(stopped.begin(),
                                                                       stopped.end(),
                                                                       r.cell.path);
                                         }),
                          refined.end());
        }
        // ---- Within the budget and adaptive.max_cells: the cells of most predicted
        // benefit are split, the others traced as they are ----
        const long long fit_budget = std::max(0LL, budget - spent) / children;
        const long long fit_cap =
            std::max(0LL, es.max_cells - stats.refined_paths) / children;
        const long long fit = std::min(fit_budget, fit_cap);
        if (static_cast<long long>(candidates.size()) > fit) {
            (fit_cap <= fit_budget ? stats.cap_reached : stats.budget_reached) = true;
            std::vector<size_t> order(candidates.size());
            std::iota(order.begin(), order.end(), size_t(0));
            std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) {
                return candidates[x].benefit > candidates[y].benefit;
            });
            std::vector<char> keep(candidates.size(), 0);
            for (long long i = 0; i < fit; ++i) keep[order[i]] = 1;
            std::vector<Candidate> kept;
            for (size_t i = 0; i < candidates.size(); ++i) {
                if (keep[i])
                    kept.push_back(candidates[i]);
                else
                    unsplit.push_back(candidates[i].cell);
            }
            candidates.swap(kept);  // still in path order
        }
        if (!unsplit.empty()) {
            abi::EmitBatch leaf = b;
            leaf.refine = 0;
            launch(leaf, unsplit, targets, out, stats);
            stats.emitted -= static_cast<long long>(unsplit.size());  // counted above
            if (leaves) leaves->insert(leaves->end(), unsplit.begin(), unsplit.end());
        }
        spent += static_cast<long long>(candidates.size()) * children;
        stats.refined_paths += static_cast<long long>(candidates.size()) * children;
        stats.refined_cells += static_cast<long long>(candidates.size());
        parents_refined_at = refined.size();
        for (const auto& c : candidates) {
            refined.push_back({b.light, b.map, c.cell});
            stats.refined_for_spread += (c.cell.flags & APM_CELL_SPREAD) != 0;
        }
        // ---- Split each candidate into split x split children ----
        cells.clear();
        for (const auto& parent : candidates) {
            for (int j = 0; j < s; ++j) {
                for (int i = 0; i < s; ++i) {
                    abi::PhotonCell c = parent.cell;
                    c.du = parent.cell.du / float(s);
                    c.dv = parent.cell.dv / float(s);
                    c.u0 = parent.cell.u0 + float(i) * c.du;
                    c.v0 = parent.cell.v0 + float(j) * c.dv;
                    c.path = next_path_++;
                    c.depth = parent.cell.depth + 1;
                    c.flags =
                        parent.cell.flags & APM_CELL_EDGE;  // the edge bit is inherited
                    cells.push_back(c);
                }
            }
        }
        parents.swap(candidates);
    }
    coarse_done_ += static_cast<long long>(grid_x) * grid_y;
}

PhotonTraceResult PhotonTracer::trace(const EmissionSettings& settings, uint32_t seed,
                                      const std::function<void(double, int)>& progress,
                                      EmissionLayout* layout) {
    const StageTimer timer(cl_.profile(), "photon_trace");
    PhotonTraceResult result;
    next_path_ = 0;
    progress_ = progress;
    coarse_done_ = 0;
    coarse_total_ =
        std::max(1, settings.global + (targets_.empty() ? 0 : settings.caustic));
    std::vector<double> power;
    for (const auto& l : lights_) power.push_back(l.power_lum);
    // A batch's share of its map's refinement budget: what the batches before it left,
    // in proportion to its coarse cells among those still to come.
    auto share = [](long long map_budget, const MapStats& st, long long cells,
                    long long& coarse_left) {
        const long long left = std::max(0LL, map_budget - st.refined_paths);
        const long long b = coarse_left > 0
                                ? static_cast<long long>(double(left) * double(cells) /
                                                         double(coarse_left))
                                : 0;
        coarse_left -= cells;
        return b;
    };

    // ---- Global map: every light's whole emission domain ----
    std::vector<int> global = split_budget(settings.global, power);
    long long global_left = settings.global;
    cl::Buffer no_targets = upload(cl_, std::vector<abi::CausticTarget>{});
    for (size_t li = 0; li < lights_.size(); ++li) {
        if (global[li] == 0) continue;
        const abi::Light& l = lights_[li];
        abi::EmitBatch b{};
        b.light = static_cast<int>(li);
        b.map = APM_MAP_GLOBAL;
        b.target = -1;
        int gx, gy;
        stratify(global[li], gx, gy);
        b.seed = seed;
        b.max_bounces = settings.max_bounces;
        const float extent = abi::Light_PowerScale(l.type, l.area);
        b.power_scale = extent;
        const long long budget =
            share(settings.global_budget, result.global_stats, global[li], global_left);
        run_batch(b, gx, gy, settings, budget, no_targets, result.global,
                  result.global_stats, result.refined,
                  layout ? &layout->batches.emplace_back() : nullptr);
        Vec3 le(l.radiance.x, l.radiance.y, l.radiance.z);
        result.global_stats.emitted_power =
            result.global_stats.emitted_power + le * extent;
    }

    // ---- Caustic map: towards the specular objects' bounding spheres ----
    if (!targets_.empty() && settings.caustic > 0) {
        std::vector<int> caustic = split_budget(settings.caustic, power);
        // Sub-gather-radius objects are left to the gather radius (docs/METHOD.md §8).
        auto refinable = [&](const abi::CausticTarget& t) {
            return t.radius >= settings.caustic_min_radius;
        };
        std::vector<std::vector<int>> cells_of(lights_.size());
        long long caustic_left = 0;
        for (size_t li = 0; li < lights_.size(); ++li) {
            if (caustic[li] == 0) continue;
            const abi::Light& l = lights_[li];
            Vec3 c = Vec3(l.p0.x, l.p0.y, l.p0.z);
            if (l.type == APM_LIGHT_AREA)
                c = c + Vec3(l.e1.x + l.e2.x, l.e1.y + l.e2.y, l.e1.z + l.e2.z) * 0.5f;
            // Share of this light's caustic photons per target: the solid angle each
            // target subtends from the light's centre.
            std::vector<double> omega;
            for (const auto& t : targets_) {
                Vec3 d = Vec3(t.center.x, t.center.y, t.center.z) - c;
                double d2 = dot(d, d), r2 = double(t.radius) * t.radius;
                omega.push_back(d2 > r2 ? 1.0 - std::sqrt(1.0 - r2 / d2) : 0.0);
            }
            cells_of[li] = split_budget(caustic[li], omega);
            for (size_t k = 0; k < targets_.size(); ++k)
                caustic_left += refinable(targets_[k]) ? cells_of[li][k] : 0;
        }
        for (size_t li = 0; li < lights_.size(); ++li) {
            if (caustic[li] == 0) continue;
            const std::vector<int>& cells = cells_of[li];
            std::vector<abi::CausticTarget> targets = targets_;
            for (size_t k = 0; k < targets.size(); ++k) targets[k].cells = cells[k];
            cl::Buffer tbuf = upload(cl_, targets);
            for (size_t k = 0; k < targets.size(); ++k) {
                if (cells[k] == 0) continue;
                abi::EmitBatch b{};
                b.light = static_cast<int>(li);
                b.map = APM_MAP_CAUSTIC;
                b.target = static_cast<int>(k);
                int gx, gy;
                stratify(cells[k], gx, gy);
                b.seed = seed ^ kCausticSeedSalt;
                b.max_bounces = settings.max_bounces;
                b.num_targets = static_cast<int>(targets.size());
                b.spread_limit = settings.caustic_spread_limit;
                LayoutBatch* record = nullptr;
                if (layout) (record = &layout->batches.emplace_back())->targets = targets;
                const long long budget =
                    refinable(targets_[k])
                        ? share(settings.caustic_budget, result.caustic_stats, cells[k],
                                caustic_left)
                        : 0;
                run_batch(b, gx, gy, settings, budget, tbuf, result.caustic,
                          result.caustic_stats, result.refined, record);
            }
        }
    }
    if (layout) {
        layout->caustic_stats = result.caustic_stats;
        layout->global_stats = result.global_stats;
        layout->refined = result.refined;
    }
    result.seconds = timer.stop();
    return result;
}

PhotonTraceResult PhotonTracer::trace(const EmissionLayout& layout, uint32_t seed,
                                      const std::function<void(double, int)>& progress) {
    const StageTimer timer(cl_.profile(), "photon_trace");
    PhotonTraceResult result;
    // The decisions are the layout's; emitted, stored and rays are this trace's own.
    for (auto [in, out] : {std::pair{&layout.caustic_stats, &result.caustic_stats},
                           std::pair{&layout.global_stats, &result.global_stats}}) {
        out->refined_cells = in->refined_cells;
        out->refined_for_spread = in->refined_for_spread;
        out->refined_paths = in->refined_paths;
        out->cap_reached = in->cap_reached;
        out->budget_reached = in->budget_reached;
        out->stopped_cells = in->stopped_cells;
        out->emitted_power = in->emitted_power;
    }
    result.refined = layout.refined;
    for (size_t i = 0; i < layout.batches.size(); ++i) {
        if (progress) progress(double(i) / double(layout.batches.size()), 0);
        const LayoutBatch& lb = layout.batches[i];
        if (lb.leaves.empty()) continue;
        abi::EmitBatch b = lb.batch;
        b.seed = b.map == APM_MAP_CAUSTIC ? seed ^ kCausticSeedSalt : seed;
        b.refine = 0;
        std::vector<abi::PhotonCell> cells = lb.leaves;
        for (auto& c : cells) c.pos_u = c.pos_v = -1.0f;  // a fresh point on the light
        const bool caustic = b.map == APM_MAP_CAUSTIC;
        launch(b, cells, upload(cl_, lb.targets),
               caustic ? result.caustic : result.global,
               caustic ? result.caustic_stats : result.global_stats);
    }
    result.seconds = timer.stop();
    return result;
}

}  // namespace apm
