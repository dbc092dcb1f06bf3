// Ray rates of the OpenCL traversal against Embree on the same rays, in one run:
// primary, incoherent and shadow rays on a scene (default scenes/cornell.yaml), plus
// optionally the stage times, peak memory and photon-map bytes of a full render.
#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include "apm/ray_offset.h"
#include "engine/accel/embree_scene.h"
#include "engine/cl/device_scene.h"
#include "engine/render/compile.h"
#include "engine/render/renderer.h"
#include "tests/kernels_cl/test_kernels.h"

namespace {

using Clock = std::chrono::steady_clock;

struct RaySet {
    std::string name;
    std::vector<float> rays;  // 8 floats per ray: origin, tmin, direction, tmax
    bool shadow = false;
    size_t size() const { return rays.size() / 8; }
};

void set_ray(RTCRay& r, const float* s) {
    r.org_x = s[0], r.org_y = s[1], r.org_z = s[2], r.tnear = s[3];
    r.dir_x = s[4], r.dir_y = s[5], r.dir_z = s[6], r.tfar = s[7];
    r.mask = ~0u, r.time = 0, r.flags = 0, r.id = 0;
}

template <typename F>
void threaded(size_t n, int threads, F f) {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
        pool.emplace_back(f, n * t / threads, n * (t + 1) / threads);
    for (auto& th : pool) th.join();
}

double embree1(const apm::EmbreeScene& es, const RaySet& rs, int threads) {
    auto t0 = Clock::now();
    threaded(rs.size(), threads, [&](size_t b, size_t e) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        for (size_t i = b; i < e; ++i) {
            if (rs.shadow) {
                RTCRay r;
                set_ray(r, &rs.rays[8 * i]);
                rtcOccluded1(es.scene(), &ctx, &r);
            } else {
                RTCRayHit rh;
                set_ray(rh.ray, &rs.rays[8 * i]);
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(es.scene(), &ctx, &rh);
            }
        }
    });
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

double embree16(const apm::EmbreeScene& es, const RaySet& rs, int threads) {
    auto t0 = Clock::now();
    size_t packets = (rs.size() + 15) / 16;
    threaded(packets, threads, [&](size_t b, size_t e) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        alignas(64) RTCRayHit16 rh;
        alignas(64) int valid[16];
        for (size_t p = b; p < e; ++p) {
            for (int k = 0; k < 16; ++k) {
                size_t i = std::min(rs.size() - 1, 16 * p + k);
                const float* s = &rs.rays[8 * i];
                valid[k] = 16 * p + k < rs.size() ? -1 : 0;
                rh.ray.org_x[k] = s[0], rh.ray.org_y[k] = s[1], rh.ray.org_z[k] = s[2];
                rh.ray.tnear[k] = s[3], rh.ray.dir_x[k] = s[4], rh.ray.dir_y[k] = s[5];
                rh.ray.dir_z[k] = s[6], rh.ray.tfar[k] = s[7], rh.ray.mask[k] = ~0u;
                rh.ray.time[k] = 0, rh.ray.flags[k] = 0, rh.ray.id[k] = 0;
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            }
            if (rs.shadow)
                rtcOccluded16(valid, es.scene(), &ctx, &rh.ray);
            else
                rtcIntersect16(valid, es.scene(), &ctx, &rh);
        }
    });
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// prefix "Trace": Bvh_Traverse; "Walk": the same rays through the APM_BVH_WALK skeleton.
struct OpenClTracer {
    apm::ClContext& cl;
    cl::Kernel closest, occluded;
    cl::Buffer nodes, prims;
    OpenClTracer(apm::ClContext& c, const apm::CompiledScene& cs,
                 const std::string& prefix)
        : cl(c), nodes(apm::upload(c, cs.bvh.nodes)), prims(apm::upload(c, cs.prims)) {
        cl::Program p = c.build(apm::test_kernels::sources(), "trace_rays.cl");
        closest = cl::Kernel(p, (prefix + "_Closest").c_str());
        occluded = cl::Kernel(p, (prefix + "_Occluded").c_str());
    }
    double run(const RaySet& rs) {
        int n = static_cast<int>(rs.size());
        cl::Buffer rays = apm::upload(cl, rs.rays);
        cl::Buffer t(cl.context(), CL_MEM_WRITE_ONLY, n * sizeof(float));
        cl::Buffer id(cl.context(), CL_MEM_WRITE_ONLY, n * sizeof(int));
        cl::Kernel& k = rs.shadow ? occluded : closest;
        k.setArg(0, nodes), k.setArg(1, prims), k.setArg(2, rays);
        if (rs.shadow) {
            k.setArg(3, id), k.setArg(4, n);
        } else {
            k.setArg(3, t), k.setArg(4, id), k.setArg(5, n);
        }
        cl.queue().finish();
        auto t0 = Clock::now();
        cl.queue().enqueueNDRangeKernel(k, cl::NullRange, apm::global_range(n),
                                        cl::NDRange(apm::kLocalSize));
        cl.queue().finish();
        return std::chrono::duration<double>(Clock::now() - t0).count();
    }
};

// Primary rays through pixel centres; incoherent rays leave their hit points in
// cosine-distributed directions; shadow rays join them to random points on the lights.
std::vector<RaySet> make_rays(const apm::CompiledScene& cs, const apm::EmbreeScene& es,
                              int width, int height) {
    std::vector<RaySet> sets(3);
    sets[0].name = "primary", sets[1].name = "incoherent", sets[2].name = "shadow";
    sets[2].shadow = true;
    const auto& c = cs.camera;
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(0, 1);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            float sx = 2 * (x + 0.5f) / width - 1, sy = 1 - 2 * (y + 0.5f) / height;
            apm::Vec3 d(c.forward.x + sx * c.right.x + sy * c.up.x,
                        c.forward.y + sx * c.right.y + sy * c.up.y,
                        c.forward.z + sx * c.right.z + sy * c.up.z);
            d = apm::normalize(d);
            float r[8] = {c.origin.x, c.origin.y, c.origin.z, 0, d.x, d.y, d.z, INFINITY};
            sets[0].rays.insert(sets[0].rays.end(), r, r + 8);
            RTCRayHit rh;
            set_ray(rh.ray, r);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(es.scene(), &ctx, &rh);
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
            apm::Vec3 n =
                apm::normalize(apm::Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
            if (apm::dot(n, d) > 0) n = n * -1.0f;
            // o + t d, offset off the surface as the kernels' origins are (a bound for
            // o + t d with its terms' sizes; benchmark rays need no more).
            apm::Vec3 o(r[0], r[1], r[2]), hit = o + d * rh.ray.tfar;
            const float g = apm::abi::Ray_Gamma(APM_RAY_ERROR_PLANAR);
            const apm::abi::Float3 err{g * (std::fabs(o.x) + std::fabs(hit.x)),
                                       g * (std::fabs(o.y) + std::fabs(hit.y)),
                                       g * (std::fabs(o.z) + std::fabs(hit.z))};
            const apm::abi::Float3 nf{n.x, n.y, n.z};
            const apm::abi::Float3 off =
                apm::abi::Ray_OffsetOrigin({hit.x, hit.y, hit.z}, err, nf, nf);
            apm::Vec3 p(off.x, off.y, off.z);
            // Cosine direction about n.
            float a = 2 * std::numbers::pi_v<float> * u(rng), rad = std::sqrt(u(rng));
            apm::Vec3 t = std::fabs(n.x) > 0.5f ? apm::Vec3(0, 1, 0) : apm::Vec3(1, 0, 0);
            apm::Vec3 b1 = apm::normalize(apm::cross(n, t)), b2 = apm::cross(n, b1);
            apm::Vec3 w = b1 * (rad * std::cos(a)) + b2 * (rad * std::sin(a)) +
                          n * std::sqrt(std::max(0.0f, 1 - rad * rad));
            w = apm::normalize(w);
            float ri[8] = {p.x, p.y, p.z, 0, w.x, w.y, w.z, INFINITY};
            sets[1].rays.insert(sets[1].rays.end(), ri, ri + 8);
            const auto& l = cs.lights[0];
            apm::Vec3 q(l.p0.x, l.p0.y, l.p0.z);
            if (l.type == APM_LIGHT_AREA) {
                float s1 = u(rng), s2 = u(rng);
                q = q + apm::Vec3(l.e1.x, l.e1.y, l.e1.z) * s1 +
                    apm::Vec3(l.e2.x, l.e2.y, l.e2.z) * s2;
            }
            apm::Vec3 to = q - p;
            float dist = apm::length(to);
            to = to / dist;
            float rs[8] = {p.x,  p.y,  p.z,  0,
                           to.x, to.y, to.z, dist * (1 - APM_SHADOW_EPSILON)};
            sets[2].rays.insert(sets[2].rays.end(), rs, rs + 8);
        }
    }
    return sets;
}

long peak_rss_kb() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return u.ru_maxrss;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"apm-bench-rays: OpenCL traversal vs Embree on the same rays"};
    std::string scene_path = "scenes/cornell.yaml";
    int width = 400, height = 300, reps = 5;
    int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    bool full_render = false;
    std::vector<std::string> sets;
    app.add_option("scene", scene_path, "Scene file");
    app.add_option("--width", width, "Camera rays across (default 400)");
    app.add_option("--height", height, "Camera rays down (default 300)");
    app.add_option("--reps", reps, "Repetitions; the median is reported");
    app.add_option("--threads", threads, "Embree threads (PoCL uses every core)");
    app.add_flag("--render", full_render, "Also time a full render and its peak memory");
    app.add_option("--set", sets, "Scene overrides for --render");
    CLI11_PARSE(app, argc, argv);

    try {
        std::vector<apm::Override> overrides = {{"image.width", std::to_string(width)},
                                                {"image.height", std::to_string(height)}};
        apm::Scene scene = apm::load_scene(scene_path, overrides);
        apm::CompiledScene cs = apm::compile_scene(scene);
        apm::EmbreeScene es(cs.prims);
        apm::ClContext cl;
        OpenClTracer ocl(cl, cs, "Trace"), walk(cl, cs, "Walk");
        std::vector<RaySet> rays = make_rays(cs, es, width, height);
        fmt::print("# {} ({} primitives), {}\n", scene_path, cs.prims.size(),
                   cl.description());
        fmt::print(
            "# median of {} interleaved runs, Mrays/s; ratios: median of the runs' own; "
            "Embree with {} threads\n\n",
            reps, threads);
        fmt::print(
            "| rays | count | OpenCL | Embree 1 | Embree 16 | OpenCL / Embree 1 | "
            "OpenCL / Embree 16 | walk | walk / Embree 1 |\n"
            "|---|---|---|---|---|---|---|---|---|\n");
        for (const auto& rs : rays) {
            ocl.run(rs);  // warm-up: PoCL generates machine code at the first launch
            walk.run(rs);
            std::vector<double> a, b, c, w;
            for (int r = 0; r < reps; ++r) {
                a.push_back(ocl.run(rs));
                b.push_back(embree1(es, rs, threads));
                c.push_back(embree16(es, rs, threads));
                w.push_back(walk.run(rs));
            }
            // Ratios: the median of each repetition's own ratio, whose three runs follow
            // one another, so that a slower spell on the shared machine cancels out.
            std::vector<double> ab, ac, wb;
            for (int r = 0; r < reps; ++r) {
                ab.push_back(b[r] / a[r]), ac.push_back(c[r] / a[r]);
                wb.push_back(b[r] / w[r]);
            }
            double n = static_cast<double>(rs.size()) * 1e-6;
            double ra = n / median(a), rb = n / median(b), rc = n / median(c),
                   rw = n / median(w);
            fmt::print(
                "| {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.2f} | {:.2f} | {:.1f} | "
                "{:.2f} |\n",
                rs.name, rs.size(), ra, rb, rc, median(ab), median(ac), rw, median(wb));
        }
        if (full_render) {
            std::vector<apm::Override> ov;
            for (const auto& s : sets) ov.push_back(apm::parse_override(s));
            apm::Scene full = apm::load_scene(scene_path, ov);
            apm::RenderResult r = apm::render(full, cl);
            const auto& st = r.stats;
            fmt::print("\n## full render ({}, {}x{})\n\n", st["mode"].get<std::string>(),
                       full.width, full.height);
            for (auto& [k, v] : st["time_s"].items())
                fmt::print("- time_s.{}: {:.3f}\n", k, v.get<double>());
            long long in_maps = st["photons"]["caustic"]["stored"].get<long long>() +
                                st["photons"]["indirect_used"].get<long long>();
            fmt::print("- peak RSS: {:.1f} MiB\n", peak_rss_kb() / 1024.0);
            fmt::print(
                "- photon maps: {} photons, {:.1f} bytes each including the kd-trees\n",
                in_maps, st["photons"]["map_bytes"].get<double>() / in_maps);
            fmt::print("- rays: eye {}, shadow {}, photon {}\n", st["rays"]["eye"].dump(),
                       st["rays"]["shadow"].dump(), st["rays"]["photon"].dump());
        }
    } catch (const std::exception& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        return 1;
    }
    return 0;
}
