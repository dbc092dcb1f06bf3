// indirect: final_gather — Jensen's final gathering over Christensen's precomputed
// irradiance (docs/METHOD.md §9). At every shading point of the tile, rays_x * rays_y
// stratified cosine rays (kernels_cl/final_gather.cl) reach diffuse or glossy points x';
// each brings back the radiance albedo(x') / pi * E(x') there, E read from the nearest
// precomputed record. With cosine-distributed rays, E at the shading point is
// pi / N * sum L_k = 1 / N * sum weight_k * albedo_k * E(x'_k).
#include <algorithm>

#include "engine/cl/cl_context.h"
#include "engine/photon/irradiance_records.h"
#include "engine/render/indirect.h"

namespace apm {

namespace {

// Gather rays per kernel launch: bounds the GatherHit buffer (48 bytes a ray).
constexpr size_t kRaysPerLaunch = size_t{1} << 18;

class FinalGatherIndirect final : public IndirectEstimate {
  public:
    explicit FinalGatherIndirect(const RenderContext& c)
        : cl_(c.cl),
          device_(c.device),
          materials_(c.scene.materials),
          estimate_(c.plan.estimate),
          settings_(c.plan.final_gather),
          kernel_(c.cl.build("final_gather.cl", c.plan.kernel_options), "Gather_Trace") {
        params_.rays_x = settings_.rays_x;
        params_.rays_y = settings_.rays_y;
        params_.max_specular_depth = c.plan.eye.max_specular_depth;
        params_.ray_epsilon = c.scene.ray_epsilon;
    }

    // Every global photon, first hits and caustic paths included: a gather hit must see
    // all the light arriving there, since the gather is the only estimate of the paths
    // with a bounce after the shading point.
    void prepare(const PhotonTraceResult& photons, uint32_t seed,
                 HostPool& pool) override {
        map_ = PhotonMap(photons.global);
        records_ = IrradianceRecords(map_, settings_.record_stride, estimate_,
                                     [&](int n, auto f) { pool.ranges(n, f); });
        params_.seed = seed;
        rays_ = record_misses_ = gathered_pixels_ = 0;
    }

    void irradiance(const TileResult& tr, std::vector<Vec3>& out,
                    HostPool& pool) const override {
        out.resize(tr.hits.size());
        std::vector<abi::HitRecord> points;
        std::vector<size_t> slots;
        for (int i = 0; i < tr.num_pixels; ++i) {
            bool any = false;
            for (int s = tr.sample_offset[i]; s < tr.sample_offset[i + 1]; ++s) {
                const size_t sample = static_cast<size_t>(s);
                for (int h = 0; h < tr.hit_counts[sample]; ++h) {
                    slots.push_back(sample * tr.max_hits + h);
                    points.push_back(tr.hits[slots.back()]);
                    any = true;
                }
            }
            gathered_pixels_ += any;
        }
        const size_t per_point = static_cast<size_t>(settings_.rays_x * settings_.rays_y);
        const size_t chunk = std::max<size_t>(1, kRaysPerLaunch / per_point);
        std::vector<abi::GatherHit> hits;
        for (size_t first = 0; first < points.size(); first += chunk) {
            const size_t count = std::min(chunk, points.size() - first);
            trace(std::vector<abi::HitRecord>(points.begin() + first,
                                              points.begin() + first + count),
                  hits);
            std::vector<int> misses(count, 0);
            pool.ranges(static_cast<int>(count), [&](int b, int e) {
                for (int i = b; i < e; ++i) {
                    Vec3 sum(0.0f);
                    for (size_t k = 0; k < per_point; ++k) {
                        const abi::GatherHit& g = hits[i * per_point + k];
                        if (g.material < 0) continue;
                        const abi::Float3& a = materials_[g.material].color0;
                        sum = sum + Vec3(g.weight.x, g.weight.y, g.weight.z) *
                                        Vec3(a.x, a.y, a.z) *
                                        record_irradiance(g, misses[i]);
                    }
                    out[slots[first + i]] = sum / static_cast<float>(per_point);
                }
            });
            for (int m : misses) record_misses_ += m;
        }
    }

    nlohmann::json stats() const override {
        return {{"indirect_used", map_.size()}, {"irradiance_records", records_.size()}};
    }
    nlohmann::json pass_stats() const override {
        return {{"indirect",
                 {{"final_gather_rays", rays_},
                  {"irradiance_records", records_.size()},
                  {"record_misses", record_misses_}}},
                {"pixels", {{"final_gathered", gathered_pixels_}}}};
    }
    size_t memory_bytes() const override {
        return map_.memory_bytes() + records_.memory_bytes();
    }

  private:
    // The gather rays of `points`, point i's rays at [i * N, (i + 1) * N) of `hits`.
    void trace(const std::vector<abi::HitRecord>& points,
               std::vector<abi::GatherHit>& hits) const {
        abi::GatherParams p = params_;
        p.num_points = static_cast<int>(points.size());
        const size_t n = points.size() * p.rays_x * p.rays_y;
        cl::Buffer in = upload(cl_, points);
        cl::Buffer out(cl_.context(), CL_MEM_WRITE_ONLY, n * sizeof(abi::GatherHit));
        int zero = 0;
        cl::Buffer rays(cl_.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                        sizeof(int), &zero);
        set_args(kernel_, device_.nodes, device_.prims, device_.materials, p, in, out,
                 rays);
        cl_.queue().enqueueNDRangeKernel(kernel_, cl::NullRange, global_range(n),
                                         cl::NDRange(kLocalSize));
        read_back(cl_, out, hits, n);
        int traced = 0;
        cl_.queue().enqueueReadBuffer(rays, CL_TRUE, 0, sizeof(int), &traced);
        rays_ += traced;
    }

    // E at a gather hit: its nearest agreeing record; where no record agrees (a corner,
    // a thin object), the global map's estimate there.
    Vec3 record_irradiance(const abi::GatherHit& g, int& misses) const {
        const Vec3 x(g.position.x, g.position.y, g.position.z);
        const Vec3 n(g.normal.x, g.normal.y, g.normal.z);
        Vec3 e;
        if (records_.lookup(x, n, e)) return e;
        ++misses;
        return map_.irradiance(x, n, estimate_);
    }

    ClContext& cl_;
    const DeviceScene& device_;
    std::vector<abi::Material> materials_;
    EstimateSettings estimate_;
    FinalGatherSettings settings_;
    mutable cl::Kernel kernel_;
    abi::GatherParams params_{};
    PhotonMap map_;
    IrradianceRecords records_;
    // This pass's counts (irradiance() runs on the rendering thread, tile by tile).
    mutable long long rays_ = 0, record_misses_ = 0, gathered_pixels_ = 0;
};

}  // namespace

std::unique_ptr<IndirectEstimate> make_final_gather(const RenderContext& context) {
    return std::make_unique<FinalGatherIndirect>(context);
}

}  // namespace apm
