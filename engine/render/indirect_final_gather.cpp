// indirect: final_gather — the gather at every shading point (final_gather.h), or with
// final_gather.cache the irradiance cache placed by the dual numbers (docs/METHOD.md
// §9): records on a coarse pixel grid, cells split where the first-order predictions
// of their corner records disagree or the corners see different surfaces, and the
// other pixels interpolated from their cell's corners with the gradient terms.
#include <algorithm>

#include "engine/render/final_gather.h"
#include "engine/render/indirect.h"

namespace apm {

namespace {

// Corner records of a cell agree on the surface when they share a material and their
// normals are this close.
constexpr float kCacheNormalAgree = 0.95f;

struct Cell {
    int x0, y0, x1, y1;  // corner pixels, inclusive
};

class FinalGatherIndirect final : public IndirectEstimate {
  public:
    explicit FinalGatherIndirect(const RenderContext& c)
        : gather_(c),
          settings_(c.plan.final_gather),
          width_(c.plan.width),
          height_(c.plan.height) {}

    void prepare(const PhotonTraceResult& photons, const EstimateSettings& settings,
                 uint32_t seed, HostPool& pool) override {
        gather_.prepare(photons, settings, seed, pool);
        gathered_pixels_ = 0;
        cache_.clear();
        record_pixels_.clear();
        if (settings_.cache) build_cache(pool);
    }

    const EstimateSettings& settings() const override { return gather_.estimate(); }

    void irradiance(const TileResult& tr, std::vector<Vec3>& out,
                    HostPool& pool) const override {
        out.resize(tr.hits.size());
        std::vector<abi::HitRecord> points;
        std::vector<size_t> slots;
        for (int i = 0; i < tr.num_pixels; ++i) {
            const Cached* c = cache_.empty() ? nullptr : &cache_[tr.first_pixel + i];
            bool any = false;
            for_slots(tr, tr.sample_offset[i], tr.sample_offset[i + 1], [&](size_t slot) {
                if (c && c->covers(tr.hits[slot])) {
                    out[slot] = c->e;
                    return;
                }
                slots.push_back(slot);
                points.push_back(tr.hits[slot]);
                any = true;
            });
            gathered_pixels_ += any;
        }
        const std::vector<Vec3> e = gather_.gather(points, pool);
        for (size_t j = 0; j < slots.size(); ++j) out[slots[j]] = e[j];
    }

    nlohmann::json stats() const override {
        return {{"indirect_used", gather_.global_photons()},
                {"irradiance_records", gather_.irradiance_records()}};
    }
    nlohmann::json pass_stats() const override {
        nlohmann::json ind = {{"final_gather_rays", gather_.rays()},
                              {"irradiance_records", gather_.irradiance_records()},
                              {"record_misses", gather_.record_misses()}};
        if (settings_.cache) ind["records"] = record_pixels_.size();
        return {{"indirect", ind}, {"pixels", {{"final_gathered", gathered_pixels_}}}};
    }
    void write_layers(Frame& frame) const override {
        frame.refine_indirect.assign(static_cast<size_t>(width_) * height_, 0.0f);
        for (int p : record_pixels_) frame.refine_indirect[p] = 1.0f;
    }
    size_t memory_bytes() const override { return gather_.memory_bytes(); }

  private:
    // What the cache holds for a pixel: E at its centre, and the surface it is valid on
    // (a sub-sample or a reflection that lands on something else is gathered).
    struct Cached {
        bool valid = false;
        int material = -1;
        Vec3 normal, e;
        bool covers(const abi::HitRecord& r) const {
            return valid && r.material == material &&
                   dot(Vec3(r.normal.x, r.normal.y, r.normal.z), normal) >
                       kCacheNormalAgree;
        }
    };

    template <class F>
    static void for_slots(const TileResult& tr, int b, int e, F f) {
        for (int s = b; s < e; ++s) {
            const size_t sample = static_cast<size_t>(s);
            for (int h = 0; h < tr.hit_counts[sample]; ++h) f(sample * tr.max_hits + h);
        }
    }

    bool cell_agrees(const Cell& c, const std::vector<const GatherRecord*>& r) const {
        for (const GatherRecord* g : r)
            if (!g->valid || g->material != r[0]->material ||
                !(dot(g->normal, r[0]->normal) > kCacheNormalAgree))
                return false;  // a discontinuity
        // Each corner's first-order prediction of E at the cell's centre.
        const float cx = 0.5f * (c.x0 + c.x1), cy = 0.5f * (c.y0 + c.y1);
        const int xs[4] = {c.x0, c.x1, c.x0, c.x1}, ys[4] = {c.y0, c.y0, c.y1, c.y1};
        float lo = 1e30f, hi = -1e30f, mean = 0;
        for (int k = 0; k < 4; ++k) {
            const GatherRecord& g = *r[k];
            const float pred =
                luminance(g.e + g.de_dpx * (cx - xs[k]) + g.de_dpy * (cy - ys[k]));
            lo = std::min(lo, pred);
            hi = std::max(hi, pred);
            mean += 0.25f * luminance(g.e);
        }
        return hi - lo <= settings_.cache_threshold * std::max(mean, 1e-6f);
    }

    void build_cache(HostPool& pool) {
        const int w = width_, h = height_, s = std::max(1, settings_.cache_spacing);
        std::vector<int> index(static_cast<size_t>(w) * h, -1);
        std::vector<GatherRecord> recs;
        std::vector<Cell> cells, leaves;
        for (int y0 = 0; y0 < h - 1 || y0 == 0; y0 += s)
            for (int x0 = 0; x0 < w - 1 || x0 == 0; x0 += s)
                cells.push_back(
                    {x0, y0, std::min(x0 + s, w - 1), std::min(y0 + s, h - 1)});
        while (!cells.empty()) {
            // The records this level needs: every corner not traced yet.
            std::vector<float> xy;
            std::vector<int> pixels;
            for (const Cell& c : cells)
                for (int p :
                     {c.y0 * w + c.x0, c.y0 * w + c.x1, c.y1 * w + c.x0, c.y1 * w + c.x1})
                    if (index[p] == -1) {
                        index[p] = -2;
                        pixels.push_back(p);
                        xy.push_back(static_cast<float>(p % w) + 0.5f);
                        xy.push_back(static_cast<float>(p / w) + 0.5f);
                    }
            std::vector<GatherRecord> level = gather_.records(xy, pool);
            for (size_t i = 0; i < pixels.size(); ++i) {
                index[pixels[i]] = static_cast<int>(recs.size());
                recs.push_back(level[i]);
                record_pixels_.push_back(pixels[i]);
            }
            std::vector<Cell> next;
            for (const Cell& c : cells) {
                std::vector<const GatherRecord*> r = {
                    &recs[index[c.y0 * w + c.x0]], &recs[index[c.y0 * w + c.x1]],
                    &recs[index[c.y1 * w + c.x0]], &recs[index[c.y1 * w + c.x1]]};
                if (cell_agrees(c, r) || (c.x1 - c.x0 <= 1 && c.y1 - c.y0 <= 1)) {
                    leaves.push_back(c);
                    continue;
                }
                // Halve each side longer than one pixel.
                const int xm = (c.x0 + c.x1) / 2, ym = (c.y0 + c.y1) / 2;
                const bool sx = c.x1 - c.x0 > 1, sy = c.y1 - c.y0 > 1;
                for (int j = 0; j < (sy ? 2 : 1); ++j)
                    for (int i = 0; i < (sx ? 2 : 1); ++i)
                        next.push_back(
                            {sx ? (i ? xm : c.x0) : c.x0, sy ? (j ? ym : c.y0) : c.y0,
                             sx ? (i ? c.x1 : xm) : c.x1, sy ? (j ? c.y1 : ym) : c.y1});
            }
            cells = std::move(next);
        }
        interpolate(leaves, index, recs);
    }

    // Every pixel of an agreeing leaf, from its four corners: bilinear weights on the
    // corners' first-order predictions. Records keep their own value; pixels of a
    // disagreeing leaf that are not records are gathered.
    void interpolate(const std::vector<Cell>& leaves, const std::vector<int>& index,
                     const std::vector<GatherRecord>& recs) {
        const int w = width_;
        cache_.assign(static_cast<size_t>(w) * height_, Cached{});
        for (size_t p = 0; p < index.size(); ++p)
            if (index[p] >= 0 && recs[index[p]].valid) {
                const GatherRecord& g = recs[index[p]];
                cache_[p] = {true, g.material, g.normal, g.e};
            }
        for (const Cell& c : leaves) {
            const GatherRecord* r[4] = {
                &recs[index[c.y0 * w + c.x0]], &recs[index[c.y0 * w + c.x1]],
                &recs[index[c.y1 * w + c.x0]], &recs[index[c.y1 * w + c.x1]]};
            std::vector<const GatherRecord*> rv(r, r + 4);
            if (!cell_agrees(c, rv)) continue;
            const int xs[4] = {c.x0, c.x1, c.x0, c.x1}, ys[4] = {c.y0, c.y0, c.y1, c.y1};
            const float sx = std::max(1, c.x1 - c.x0), sy = std::max(1, c.y1 - c.y0);
            for (int y = c.y0; y <= c.y1; ++y)
                for (int x = c.x0; x <= c.x1; ++x) {
                    Cached& out = cache_[static_cast<size_t>(y) * w + x];
                    if (index[static_cast<size_t>(y) * w + x] >= 0) continue;
                    const float fx = (x - c.x0) / sx, fy = (y - c.y0) / sy;
                    const float wk[4] = {(1 - fx) * (1 - fy), fx * (1 - fy),
                                         (1 - fx) * fy, fx * fy};
                    Vec3 e(0.0f);
                    for (int k = 0; k < 4; ++k)
                        e = e + (r[k]->e + r[k]->de_dpx * float(x - xs[k]) +
                                 r[k]->de_dpy * float(y - ys[k])) *
                                    wk[k];
                    out = {true, r[0]->material, r[0]->normal, e};
                }
        }
    }

    FinalGather gather_;
    FinalGatherSettings settings_;
    int width_, height_;
    std::vector<Cached> cache_;       // per pixel, with final_gather.cache
    std::vector<int> record_pixels_;  // the pixels that hold a record (refine.indirect)
    mutable long long gathered_pixels_ = 0;
};

}  // namespace

std::unique_ptr<IndirectEstimate> make_final_gather(const RenderContext& context) {
    return std::make_unique<FinalGatherIndirect>(context);
}

}  // namespace apm
