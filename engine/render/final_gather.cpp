// Final gathering (Jensen) over precomputed irradiance (Christensen); docs/METHOD.md §9.
// With cosine-distributed rays, E at a point is 1/N * sum weight_k * albedo_k * E(x'_k).
#include "engine/render/final_gather.h"

#include <algorithm>

#include "engine/cl/cl_context.h"

namespace apm {

namespace {
// Gather rays per kernel launch: bounds the hit buffers (48-80 bytes a ray).
constexpr size_t kRaysPerLaunch = size_t{1} << 18;

Vec3 vec(const abi::Float3& v) { return Vec3(v.x, v.y, v.z); }

// A launch's count of rays traced (the kernels' last argument, added to atomically).
struct RayCounter {
    explicit RayCounter(ClContext& cl)
        : cl(cl),
          buffer(cl.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof(int),
                 &zero) {}
    int read() {
        int traced = 0;
        cl.queue().enqueueReadBuffer(buffer, CL_TRUE, 0, sizeof(int), &traced);
        return traced;
    }
    ClContext& cl;
    int zero = 0;
    cl::Buffer buffer;
};

// Ward's R_i from the sum of 1/distance over a point's gather rays; rays that escape
// count as infinitely far.
float harmonic_mean(size_t rays, float inverse_distances) {
    return inverse_distances > 0 ? static_cast<float>(rays) / inverse_distances : 1e30f;
}
}  // namespace

FinalGather::FinalGather(const RenderContext& c)
    : cl_(c.cl),
      device_(c.device),
      materials_(c.scene.materials),
      estimate_(c.plan.estimate) {
    cl::Program program = c.cl.build("final_gather.cl", c.plan.kernel_options);
    trace_ = cl::Kernel(program, "Gather_Trace");
    frames_ = cl::Kernel(program, "Gather_RecordFrames");
    dual_ = cl::Kernel(program, "Gather_Records");
    params_.rays_x = c.plan.final_gather.rays_x;
    params_.rays_y = c.plan.final_gather.rays_y;
    params_.max_specular_depth = c.plan.eye.max_specular_depth;
    record_stride_ = c.plan.final_gather.record_stride;
    cache_ = c.plan.final_gather.cache;
}

void FinalGather::prepare(const PhotonTraceResult& photons,
                          const EstimateSettings& settings, uint32_t seed,
                          HostPool& pool) {
    map_ = PhotonMap(photons.global);
    estimate_ = map_.resolve(settings);
    // The records serve the nearest-record lookup and the cache's smooth field; an
    // uncached progressive pass reads neither.
    records_ = lookup_records() || cache_
                   ? IrradianceRecords(map_, record_stride_, estimate_,
                                       [&](int n, auto f) { pool.ranges(n, f); })
                   : IrradianceRecords();
    params_.seed = seed;
    rays_ = record_misses_ = 0;
}

FinalGather::Rays FinalGather::rays_per_sample(int samples) const {
    int d = 1;
    while ((d + 1) * (d + 1) <= samples) ++d;
    // Rounded, not truncated: 3 x 3 sub-samples of 8 x 8 rays take 3 x 3 each (81 in the
    // pixel), not 2 x 2 (36).
    const auto share = [d](int side) { return std::max(1, (side + d / 2) / d); };
    return {share(params_.rays_x), share(params_.rays_y)};
}

abi::GatherParams FinalGather::launch_params(size_t points, Rays rays) const {
    abi::GatherParams p = params_;
    p.num_points = static_cast<int>(points);
    p.rays_x = rays.x;
    p.rays_y = rays.y;
    return p;
}

// Runs `kernel` over points * rays work-items, reading `in` (the points, or the records'
// frames): its arguments are the scene's, the parameters, `in`, the hits and the ray
// counter.
template <class Hit, class Kernel>
std::vector<Hit> FinalGather::launch(Kernel& kernel, size_t points, Rays rays,
                                     const cl::Buffer& in) const {
    const size_t n = points * static_cast<size_t>(rays.count());
    cl::Buffer out(cl_.context(), CL_MEM_WRITE_ONLY, n * sizeof(Hit));
    RayCounter counter(cl_);
    set_args(kernel, device_.nodes, device_.prims, device_.materials,
             launch_params(points, rays), in, out, counter.buffer);
    cl_.launch(kernel, global_range(n));
    std::vector<Hit> hits;
    read_back(cl_, out, hits, n);
    rays_ += counter.read();
    return hits;
}

std::vector<Vec3> FinalGather::gather(const std::vector<abi::HitRecord>& points,
                                      HostPool& pool, Rays rays,
                                      std::vector<float>* harmonic_distance) const {
    std::vector<Vec3> e(points.size());
    if (harmonic_distance) harmonic_distance->assign(points.size(), 0.0f);
    const size_t per_point = static_cast<size_t>(rays.count());
    const size_t chunk = std::max<size_t>(1, kRaysPerLaunch / per_point);
    for (size_t first = 0; first < points.size(); first += chunk) {
        const size_t count = std::min(chunk, points.size() - first);
        const std::vector<abi::HitRecord> part(points.begin() + first,
                                               points.begin() + first + count);
        const auto hits = launch<abi::GatherHit>(trace_, count, rays, upload(cl_, part));
        std::vector<int> misses(count, 0);
        pool.ranges(static_cast<int>(count), [&](int b, int end) {
            // Ray-major over the chunk: ray k of neighbouring points leaves in the same
            // stratum and lands near the last one, so that consecutive lookups read the
            // same records. Each point still sums its rays in order k = 0, 1, ...
            const size_t m = static_cast<size_t>(end - b);
            std::vector<Vec3> sum(m, Vec3(0.0f));
            std::vector<float> inverse_distances(m, 0.0f);
            for (size_t k = 0; k < per_point; ++k)
                for (size_t j = 0; j < m; ++j) {
                    const size_t i = static_cast<size_t>(b) + j;
                    const abi::GatherHit& g = hits[i * per_point + k];
                    if (g.material < 0) continue;
                    const Vec3 x = vec(g.position), n = vec(g.normal);
                    inverse_distances[j] +=
                        1.0f /
                        std::max(length(x - vec(points[first + i].position)), 1e-6f);
                    // Where no record agrees (a corner, a thin object): the global map.
                    Vec3 irr;
                    if (!lookup_records() || !records_.lookup(x, n, irr)) {
                        irr = map_.irradiance(x, n, estimate_);
                        if (lookup_records()) ++misses[i];
                    }
                    sum[j] =
                        sum[j] + vec(g.weight) * vec(materials_[g.material].color0) * irr;
                }
            for (size_t j = 0; j < m; ++j) {
                const size_t i = static_cast<size_t>(b) + j;
                e[first + i] = sum[j] / static_cast<float>(per_point);
                if (harmonic_distance)
                    (*harmonic_distance)[first + i] =
                        harmonic_mean(per_point, inverse_distances[j]);
            }
        });
        for (int m : misses) record_misses_ += m;
    }
    return e;
}

std::vector<GatherRecord> FinalGather::records(const std::vector<float>& xy,
                                               HostPool& pool) const {
    const size_t total = xy.size() / 2, per_point = static_cast<size_t>(rays().count());
    std::vector<GatherRecord> out(total);
    const size_t chunk = std::max<size_t>(1, kRaysPerLaunch / per_point);
    for (size_t first = 0; first < total; first += chunk) {
        const size_t count = std::min(chunk, total - first);
        const std::vector<float> part(xy.begin() + 2 * first,
                                      xy.begin() + 2 * (first + count));
        // Each record's camera hit once, then its gather rays from it.
        cl::Buffer primaries(cl_.context(), CL_MEM_WRITE_ONLY,
                             count * sizeof(abi::HitRecord));
        cl::Buffer frames(cl_.context(), CL_MEM_READ_WRITE,
                          count * sizeof(abi::GatherFrame));
        RayCounter counter(cl_);
        const cl::Buffer in = upload(cl_, part);  // alive until the kernel has run
        set_args(frames_, device_.nodes, device_.prims, device_.materials, device_.camera,
                 launch_params(count, rays()), in, primaries, frames, counter.buffer);
        cl_.launch(frames_, global_range(count));
        rays_ += counter.read();
        const auto hits = launch<abi::GatherDualHit>(dual_, count, rays(), frames);
        std::vector<abi::HitRecord> prim;
        read_back(cl_, primaries, prim, count);
        pool.ranges(static_cast<int>(count), [&](int b, int end) {
            // Ray-major, as in gather(); each record sums its rays in order k.
            struct Sums {
                Vec3 e{0.0f}, dx{0.0f}, dy{0.0f};
                float inverse_distances = 0;  // rays that escape count as infinitely far
            };
            const size_t m = static_cast<size_t>(end - b);
            std::vector<Sums> sums(m);
            for (size_t k = 0; k < per_point; ++k)
                for (size_t j = 0; j < m; ++j) {
                    const size_t i = static_cast<size_t>(b) + j;
                    if (prim[i].material < 0) continue;
                    const abi::GatherDualHit& g = hits[i * per_point + k];
                    if (g.material < 0) continue;
                    Sums& s = sums[j];
                    s.inverse_distances +=
                        1.0f /
                        std::max(length(vec(g.position) - vec(prim[i].position)), 1e-6f);
                    Vec3 irr, grad[3];
                    if (!records_.smooth(vec(g.position), vec(g.normal), irr, grad))
                        continue;
                    // dL/dp = grad E(x') . dx'/dp; the weight and albedo are constant
                    // along the surface.
                    const Vec3 w = vec(g.weight) * vec(materials_[g.material].color0);
                    const Vec3 jx = vec(g.dx_dpx), jy = vec(g.dx_dpy);
                    s.e = s.e + w * irr;
                    s.dx = s.dx + w * (grad[0] * jx.x + grad[1] * jx.y + grad[2] * jx.z);
                    s.dy = s.dy + w * (grad[0] * jy.x + grad[1] * jy.y + grad[2] * jy.z);
                }
            const float inv = 1.0f / static_cast<float>(per_point);
            for (size_t j = 0; j < m; ++j) {
                const size_t i = static_cast<size_t>(b) + j;
                GatherRecord& r = out[first + i];
                r.valid = prim[i].material >= 0;
                if (!r.valid) continue;
                r.material = prim[i].material;
                r.position = vec(prim[i].position);
                r.normal = vec(prim[i].normal);
                r.e = sums[j].e * inv;
                r.de_dpx = sums[j].dx * inv;
                r.de_dpy = sums[j].dy * inv;
                r.harmonic_distance = harmonic_mean(per_point, sums[j].inverse_distances);
            }
        });
    }
    return out;
}

}  // namespace apm
