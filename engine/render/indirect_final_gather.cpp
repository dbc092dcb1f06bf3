// indirect: final_gather — the gather at every shading point (final_gather.h), or with
// final_gather.cache the irradiance cache placed by the dual numbers (docs/METHOD.md
// §9): records on a coarse pixel grid, cells split where the first-order predictions
// of their corner records disagree or the corners see different surfaces, and the
// other pixels interpolated from their cell's corners with the gradient terms.
#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include "engine/profile/profile.h"
#include "engine/render/final_gather.h"
#include "engine/render/indirect.h"

namespace apm {

namespace {

// Corner records of a cell agree on the surface when they share a material and their
// normals are this close.
constexpr float kCacheNormalAgree = 0.95f;
// Ward's accuracy a: a record serves points within a * R_i of it (R_i: the harmonic mean
// distance of its gather hits), clamped to [kMinSpacing, kMaxSpacing] pixel footprints at
// the record, as pbrt's irradiance cache does (Pharr & Humphreys, "Physically Based
// Rendering", 2nd ed., 2010): corners keep a usable radius, open areas a bounded one.
constexpr float kWardAccuracy = 0.1f;
constexpr float kMinSpacing = 2.5f, kMaxSpacing = 15.0f;
// ... and only points whose normal is within 10 degrees of the record's.
constexpr float kCosMaxAngle = 0.98480775f;
// Records weighed at most by one world-space lookup, nearest first.
constexpr int kWardCandidates = 16;

// The cache's records in the scene (Ward, Rubinstein & Clear 1988), for the shading
// points the image-space interpolation does not cover: those seen through mirrors and
// glass, and sub-samples on another surface than their pixel's record. E is the records'
// average weighted by 1 - err, err = max(distance / radius, normal error), which is zero
// where a record stops serving, so that the result has no seams. Where no record serves,
// new ones are gathered (Ward's lazy placement, batched per tile).
class WorldRecords {
  public:
    explicit WorldRecords(const abi::Camera& camera)
        : origin_(camera.origin.x, camera.origin.y, camera.origin.z),
          pixel_(2.0f * length(Vec3(camera.up.x, camera.up.y, camera.up.z)) /
                 static_cast<float>(camera.height)) {}

    void clear() {
        photons_.clear();
        radius_.clear();
        material_.clear();
        farthest_ = 0;  // a pass must not depend on the passes before it
        map_ = PhotonMap();
    }
    // A pixel's footprint at x, seen from the camera (along a specular path it is
    // larger: records placed by it are denser than needed, never sparser).
    float footprint(Vec3 x) const { return pixel_ * length(x - origin_); }

    void add(const std::vector<GatherRecord>& recs) {
        for (const GatherRecord& g : recs) {
            if (!g.valid) continue;
            abi::Photon p{};
            p.position = {g.position.x, g.position.y, g.position.z};
            p.normal_oct = encode_oct(g.normal);
            p.power = {g.e.x, g.e.y, g.e.z};
            photons_.push_back(p);
            const float fp = footprint(g.position);
            const float r =
                std::clamp(kWardAccuracy * std::min(g.harmonic_distance, 1e30f),
                           kMinSpacing * fp, kMaxSpacing * fp);
            radius_.push_back(std::max(r, 1e-6f));
            material_.push_back(g.material);
            farthest_ = std::max(farthest_, radius_.back());
        }
        search_.k = kWardCandidates;
        search_.max_radius = farthest_;
        search_.filter = PhotonFilter::None;
        search_.fixed_radius = 0;
        map_ = PhotonMap(photons_);
    }
    size_t size() const { return photons_.size(); }
    bool lookup(const abi::HitRecord& h, Vec3& e) const {
        if (photons_.empty()) return false;
        const Vec3 x(h.position.x, h.position.y, h.position.z);
        const Vec3 n(h.normal.x, h.normal.y, h.normal.z);
        Vec3 sum(0.0f);
        float weights = 0;
        thread_local std::vector<PhotonNeighbor> found;
        map_.gather(x, n, search_, found);
        for (const PhotonNeighbor& nb : found) {
            if (material_[nb.index] != h.material) continue;
            const abi::Photon& p = photons_[nb.index];
            const float normal_error =
                std::sqrt(std::max(0.0f, 1.0f - dot(n, decode_oct(p.normal_oct))) /
                          (1.0f - kCosMaxAngle));
            const float err =
                std::max(std::sqrt(nb.dist2) / radius_[nb.index], normal_error);
            if (!(err < 1.0f)) continue;
            sum = sum + Vec3(p.power.x, p.power.y, p.power.z) * (1.0f - err);
            weights += 1.0f - err;
        }
        if (!(weights > 0)) return false;
        e = sum / weights;
        return true;
    }

  private:
    Vec3 origin_;
    float pixel_;                       // a pixel's footprint per unit of distance
    std::vector<abi::Photon> photons_;  // the records, in the kd-tree's point type
    std::vector<float> radius_;
    std::vector<int> material_;
    float farthest_ = 0;
    PhotonMap map_;
    EstimateSettings search_;
};

// One new record per cell of a grid whose cell is the minimum record spacing at the
// point, rounded to a power of two: a deterministic, cheap spacing of the points that
// no record serves.
std::vector<size_t> spaced_subset(const std::vector<abi::HitRecord>& points,
                                  const WorldRecords& world) {
    std::set<std::array<int64_t, 4>> taken;
    std::vector<size_t> chosen;
    for (size_t i = 0; i < points.size(); ++i) {
        const Vec3 x(points[i].position.x, points[i].position.y, points[i].position.z);
        const int level = static_cast<int>(
            std::ceil(std::log2(std::max(kMinSpacing * world.footprint(x), 1e-6f))));
        const float cell = std::ldexp(1.0f, level);
        const std::array<int64_t, 4> key = {level,
                                            static_cast<int64_t>(std::floor(x.x / cell)),
                                            static_cast<int64_t>(std::floor(x.y / cell)),
                                            static_cast<int64_t>(std::floor(x.z / cell))};
        if (taken.insert(key).second) chosen.push_back(i);
    }
    return chosen;
}

struct Cell {
    int x0, y0, x1, y1;  // corner pixels, inclusive
};

class FinalGatherIndirect final : public IndirectEstimate {
  public:
    explicit FinalGatherIndirect(const RenderContext& c)
        : gather_(c),
          profile_(c.cl.profile()),
          settings_(c.plan.final_gather),
          width_(c.plan.width),
          height_(c.plan.height),
          world_(c.scene.camera) {}

    void prepare(const PhotonTraceResult& photons, const EstimateSettings& settings,
                 uint32_t seed, HostPool& pool) override {
        const StageTimer records(profile_, "irradiance_records");
        gather_.prepare(photons, settings, seed, pool);
        records.stop();
        gathered_pixels_ = world_lookups_ = world_records_ = 0;
        cache_.clear();
        world_.clear();
        record_pixels_.clear();
        const StageTimer cache(profile_, "irradiance_cache");
        if (settings_.cache) build_cache(pool);
        cache.stop();
    }

    const EstimateSettings& settings() const override { return gather_.estimate(); }

    void irradiance(const TileResult& tr, std::vector<Vec3>& out,
                    HostPool& pool) const override {
        out.resize(tr.hits.size());
        std::vector<abi::HitRecord> points;
        std::vector<size_t> slots;
        std::vector<int> pixel_of;  // index into the tile's pixels, per point
        for (int i = 0; i < tr.num_pixels; ++i) {
            const Cached* c = cache_.empty() ? nullptr : &cache_[tr.first_pixel + i];
            for_slots(tr, tr.sample_offset[i], tr.sample_offset[i + 1], [&](size_t slot) {
                if (c && c->covers(tr.hits[slot])) {
                    out[slot] = c->e;
                    return;
                }
                slots.push_back(slot);
                points.push_back(tr.hits[slot]);
                pixel_of.push_back(i);
            });
        }
        // What the world records serve, once more after new ones were placed; the rest
        // is gathered.
        std::vector<Vec3> world_e;
        std::vector<char> served(points.size(), 0);
        if (settings_.cache && !points.empty()) {
            served = world_lookup(points, world_e, pool);
            if (place_world_records(points, served, pool))
                served = world_lookup(points, world_e, pool);
        }
        // The rest is gathered, each point with its sample's share of its pixel's rays:
        // one launch per share (a pixel with one sample, a supersampled pixel).
        struct Batch {
            FinalGather::Rays rays;
            std::vector<abi::HitRecord> points;
            std::vector<size_t> slots;
        };
        std::vector<Batch> batches;
        int last_pixel = -1;
        for (size_t j = 0; j < points.size(); ++j) {
            if (served[j]) {
                out[slots[j]] = world_e[j];
                ++world_lookups_;
                continue;
            }
            const int i = pixel_of[j];
            const FinalGather::Rays rays =
                gather_.rays_per_sample(tr.sample_offset[i + 1] - tr.sample_offset[i]);
            auto b = std::find_if(batches.begin(), batches.end(), [&](const Batch& c) {
                return c.rays.x == rays.x && c.rays.y == rays.y;
            });
            if (b == batches.end())
                b = batches.insert(batches.end(), Batch{rays, {}, {}});
            b->points.push_back(points[j]);
            b->slots.push_back(slots[j]);
            gathered_pixels_ += i != last_pixel;
            last_pixel = i;
        }
        for (const Batch& b : batches) {
            const std::vector<Vec3> e = gather_.gather(b.points, pool, b.rays);
            for (size_t j = 0; j < b.points.size(); ++j) out[b.slots[j]] = e[j];
        }
    }

    nlohmann::json stats() const override {
        return {{"indirect_used", gather_.global_photons()},
                {"irradiance_records", gather_.irradiance_records()}};
    }
    nlohmann::json pass_stats() const override {
        nlohmann::json ind = {{"final_gather_rays", gather_.rays_traced()},
                              {"irradiance_records", gather_.irradiance_records()},
                              {"record_misses", gather_.record_misses()}};
        if (settings_.cache) {
            ind["records"] = record_pixels_.size();
            ind["world_records"] = world_records_;
            ind["world_lookups"] = world_lookups_;
        }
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

    // The world records' E at each point (e[j]); served[j]: whether any record serves
    // point j. In parallel: the lookups only read the records.
    std::vector<char> world_lookup(const std::vector<abi::HitRecord>& points,
                                   std::vector<Vec3>& e, HostPool& pool) const {
        std::vector<char> served(points.size(), 0);
        e.assign(points.size(), Vec3(0.0f));
        pool.ranges(static_cast<int>(points.size()), [&](int b, int end) {
            for (int j = b; j < end; ++j)
                served[j] = world_.lookup(points[j], e[j]) ? 1 : 0;
        });
        return served;
    }

    // Ward's lazy placement, batched: new records at a spaced subset of the points no
    // record serves yet (served: world_lookup's), so that the following lookups find
    // them. Whether it placed any.
    bool place_world_records(const std::vector<abi::HitRecord>& points,
                             const std::vector<char>& served, HostPool& pool) const {
        std::vector<abi::HitRecord> unserved;
        for (size_t j = 0; j < points.size(); ++j)
            if (!served[j]) unserved.push_back(points[j]);
        if (unserved.empty()) return false;
        std::vector<abi::HitRecord> sites;
        for (size_t i : spaced_subset(unserved, world_)) sites.push_back(unserved[i]);
        std::vector<float> distance;
        // A record serves many points: the whole budget, whatever pixel placed it.
        const std::vector<Vec3> irr =
            gather_.gather(sites, pool, gather_.rays(), &distance);
        std::vector<GatherRecord> recs(sites.size());
        for (size_t i = 0; i < sites.size(); ++i) {
            const abi::HitRecord& h = sites[i];
            recs[i].valid = true;
            recs[i].material = h.material;
            recs[i].position = Vec3(h.position.x, h.position.y, h.position.z);
            recs[i].normal = Vec3(h.normal.x, h.normal.y, h.normal.z);
            recs[i].e = irr[i];
            recs[i].harmonic_distance = distance[i];
        }
        world_records_ += static_cast<long long>(recs.size());
        world_.add(recs);
        return true;
    }

    // A cell whose corners all see a mirror, glass, a light or nothing holds no surface
    // to interpolate: its pixels' shading points, further along, use the world records.
    static bool none_valid(const std::vector<const GatherRecord*>& r) {
        return std::none_of(r.begin(), r.end(),
                            [](const GatherRecord* g) { return g->valid; });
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
                if (none_valid(r) || cell_agrees(c, r) ||
                    (c.x1 - c.x0 <= 1 && c.y1 - c.y0 <= 1)) {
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
        world_.add(recs);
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
            if (none_valid(rv) || !cell_agrees(c, rv)) continue;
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
    Profile* profile_;  // the sub-stages' spans (null when not profiling)
    FinalGatherSettings settings_;
    int width_, height_;
    std::vector<Cached> cache_;       // per pixel, with final_gather.cache
    std::vector<int> record_pixels_;  // the pixels that hold a record (refine.indirect)
    // The same records in the scene, and those placed lazily (irradiance() adds them).
    mutable WorldRecords world_;
    mutable long long gathered_pixels_ = 0, world_lookups_ = 0, world_records_ = 0;
};

}  // namespace

std::unique_ptr<IndirectEstimate> make_final_gather(const RenderContext& context) {
    return std::make_unique<FinalGatherIndirect>(context);
}

}  // namespace apm
