#include "engine/render/renderer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include "engine/cl/device_scene.h"
#include "engine/photon/photon_map.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/compile.h"
#include "engine/render/eye_pass.h"

namespace apm {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

nlohmann::json vec_json(Vec3 v) { return {v.x, v.y, v.z}; }

// Runs f(begin, end) over [0, n) split into contiguous chunks, one per thread.
template <typename F>
void parallel_ranges(int n, int threads, F f) {
    threads = std::max(1, std::min(threads, n));
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
        int b = static_cast<int>(static_cast<long long>(n) * t / threads);
        int e = static_cast<int>(static_cast<long long>(n) * (t + 1) / threads);
        pool.emplace_back(f, b, e);
    }
    for (auto& th : pool) th.join();
}

// Counts the stored photons that project into each pixel (ignoring occlusion): the
// photons.density layer, an overlay of where photons were spent.
void photon_density(const abi::Camera& cam, const std::vector<abi::Photon>& photons,
                    std::vector<float>& out) {
    Vec3 o(cam.origin.x, cam.origin.y, cam.origin.z);
    Vec3 f(cam.forward.x, cam.forward.y, cam.forward.z);
    Vec3 r(cam.right.x, cam.right.y, cam.right.z), u(cam.up.x, cam.up.y, cam.up.z);
    float r2 = dot(r, r), u2 = dot(u, u);
    for (const auto& p : photons) {
        Vec3 d = Vec3(p.position.x, p.position.y, p.position.z) - o;
        float z = dot(d, f);
        if (z <= 0) continue;
        float sx = dot(d, r) / (z * r2), sy = dot(d, u) / (z * u2);
        int x = static_cast<int>(std::floor((sx + 1) * 0.5f * cam.width));
        int y = static_cast<int>(std::floor((1 - sy) * 0.5f * cam.height));
        if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) continue;
        out[static_cast<size_t>(y) * cam.width + x] += 1;
    }
}

}  // namespace

RenderResult render(const Scene& scene, ClContext& cl, const RenderOptions& options) {
    auto t_total = Clock::now();
    auto report = [&](double f, const char* stage) {
        if (options.progress) options.progress(f, stage);
    };
    int threads = options.threads > 0 ? options.threads
                                      : std::max(1u, std::thread::hardware_concurrency());
    nlohmann::json time;

    // ---- Compile stage and BVH ----
    CompiledScene cs = compile_scene(scene);
    time["bvh"] = cs.bvh_seconds;
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);

    // ---- Kernel programs (PoCL compiles to bitcode here, machine code at first launch)
    // ----
    auto t = Clock::now();
    const std::string knobs = fmt::format("-DPARAM_DUAL_ORDER={}", scene.adaptive.order);
    PhotonTracer tracer(cl, dev, cs.lights, cs.caustic_targets, cs.ray_epsilon, knobs);
    EyePass eye(cl, dev, scene, cs.ray_epsilon, knobs);
    time["kernel_build"] = since(t);

    // ---- Step 1: photon tracing ----
    report(0.0, "photons");
    PhotonTraceResult photons = tracer.trace(emission_for(scene), scene.seed);
    time["photon_trace"] = photons.seconds;

    // ---- Photon maps: the caustic map, and the global photons that carry indirect
    // light (>= 1 diffuse bounce before), so direct light and caustics are not counted
    // twice ----
    t = Clock::now();
    PhotonMap caustic_map(photons.caustic);
    std::vector<abi::Photon> indirect;
    for (const auto& p : photons.global)
        if (p.info & APM_PHOTON_DIFFUSE_BEFORE) indirect.push_back(p);
    PhotonMap indirect_map(std::move(indirect));
    time["kdtree"] = since(t);
    EstimateSettings est{scene.photons.k, scene.photons.max_radius, scene.photons.filter,
                         scene.photons.cone_k};

    // ---- Step 2: eye pass, tile by tile ----
    t = Clock::now();
    const int W = scene.width, H = scene.height, total = W * H;
    RenderResult result;
    Frame& fr = result.frame;
    fr.resize(W, H);
    const int tile = std::max(256, 65536 / (scene.sampling.aa * scene.sampling.aa));
    const bool adaptive_aa =
        scene.mode == Mode::Adaptive && scene.adaptive.aa && scene.sampling.aa > 1;
    long long eye_rays = 0, shadow_rays = 0, aa_supersampled = 0, light_oversampled = 0;
    // Per pixel: shading points, and how many were light-oversampled for each reason.
    std::vector<int> points(total, 0), oversampled(total, 0), by_shade(total, 0),
        by_shadow(total, 0), by_highlight(total, 0);
    TileResult tr;
    double kernel_s = 0;
    for (int first = 0; first < total; first += tile) {
        int count = std::min(tile, total - first);
        auto tk = Clock::now();
        std::vector<int> side = adaptive_aa ? eye.classify(first, count)
                                            : std::vector<int>(count, scene.sampling.aa);
        if (adaptive_aa) eye_rays += count;  // the centre rays with derivatives
        for (int i = 0; i < count; ++i) {
            const bool split = side[i] > 1;
            fr.refine_aa[first + i] = split ? 1.0f : 0.0f;
            aa_supersampled += split;
        }
        eye.run(first, side, tr);
        kernel_s += since(tk);
        eye_rays += tr.eye_rays;
        shadow_rays += tr.shadow_rays;
        const int mh = tr.max_hits;
        // Gathers in image order (nanoflann is 1.5-3x faster than in random order).
        parallel_ranges(count, threads, [&](int b, int e) {
            for (int i = b; i < e; ++i) {
                int pixel = first + i;
                Vec3 direct, caustic, ind;
                for (int s = tr.sample_offset[i]; s < tr.sample_offset[i + 1]; ++s) {
                    size_t sample = static_cast<size_t>(s);
                    direct = direct + Vec3(tr.emission[3 * sample],
                                           tr.emission[3 * sample + 1],
                                           tr.emission[3 * sample + 2]);
                    for (int h = 0; h < tr.hit_counts[sample]; ++h) {
                        size_t slot = sample * mh + h;
                        const abi::HitRecord& r = tr.hits[slot];
                        direct =
                            direct + Vec3(tr.direct[3 * slot], tr.direct[3 * slot + 1],
                                          tr.direct[3 * slot + 2]);
                        Vec3 x(r.position.x, r.position.y, r.position.z);
                        Vec3 n(r.normal.x, r.normal.y, r.normal.z);
                        const abi::Float3& a = cs.materials[r.material].color0;
                        Vec3 w = Vec3(r.weight.x, r.weight.y, r.weight.z) *
                                 Vec3(a.x, a.y, a.z) * std::numbers::inv_pi_v<float>;
                        caustic = caustic + w * caustic_map.irradiance(x, n, est);
                        ind = ind + w * indirect_map.irradiance(x, n, est);
                        const int d = tr.decisions[slot];
                        ++points[pixel];
                        oversampled[pixel] += (d & APM_DECIDE_OVERSAMPLED) != 0;
                        by_shade[pixel] += (d & APM_DECIDE_SHADE) != 0;
                        by_shadow[pixel] += (d & APM_DECIDE_SHADOW) != 0;
                        by_highlight[pixel] += (d & APM_DECIDE_HIGHLIGHT) != 0;
                    }
                }
                for (int c = 0; c < 3; ++c) {
                    size_t k = 3 * static_cast<size_t>(pixel) + c;
                    fr.direct[k] = direct[c];
                    fr.caustic[k] = caustic[c];
                    fr.indirect[k] = ind[c];
                    fr.beauty[k] = direct[c] + caustic[c] + ind[c];
                }
            }
        });
        report(static_cast<double>(first + count) / total, "eye pass");
    }
    time["eye_pass"] = since(t);
    // Of which: the eye and direct-light kernels; the rest is photon-map gathers.
    time["eye_kernels"] = kernel_s;
    time["gathers"] = time["eye_pass"].get<double>() - kernel_s;

    // ---- Decision maps: the fraction of each pixel's shading points that were
    // light-oversampled for each reason. Conventional mode oversamples everywhere
    // without a reason: all three maps hold the oversampled fraction there. ----
    const bool adaptive_light = scene.mode == Mode::Adaptive && scene.adaptive.light;
    for (int p = 0; p < total; ++p) {
        light_oversampled += oversampled[p] > 0;
        if (points[p] == 0) continue;
        const float inv = 1.0f / static_cast<float>(points[p]);
        if (adaptive_light) {
            fr.refine_shade[p] = by_shade[p] * inv;
            fr.refine_shadow[p] = by_shadow[p] * inv;
            fr.refine_highlight[p] = by_highlight[p] * inv;
        } else {
            fr.refine_shade[p] = fr.refine_shadow[p] = fr.refine_highlight[p] =
                oversampled[p] * inv;
        }
    }
    photon_density(cs.camera, photons.caustic, fr.photon_density);
    photon_density(cs.camera, photons.global, fr.photon_density);

    auto map_json = [](const MapStats& m) {
        return nlohmann::json{{"emitted", m.emitted},
                              {"stored", m.stored},
                              {"refined_cells", m.refined_cells},
                              {"refined_for_spread", m.refined_for_spread}};
    };
    nlohmann::json& st = result.stats;
    st["mode"] = to_string(scene.mode);
    st["device"] = cl.description();
    st["image"] = {{"width", W}, {"height", H}};
    st["photons"] = {{"caustic", map_json(photons.caustic_stats)},
                     {"global", map_json(photons.global_stats)}};
    st["photons"]["global"]["emitted_power"] =
        vec_json(photons.global_stats.emitted_power);
    Vec3 light_total;
    for (const auto& l : cs.lights) light_total = light_total + light_power(l);
    st["photons"]["light_power"] = vec_json(light_total);
    st["photons"]["indirect_used"] = indirect_map.size();
    st["photons"]["map_bytes"] = caustic_map.memory_bytes() + indirect_map.memory_bytes();
    st["pixels"] = {{"total", total},
                    {"light_oversampled", light_oversampled},
                    {"aa_supersampled", aa_supersampled}};
    st["rays"] = {{"eye", eye_rays},
                  {"shadow", shadow_rays},
                  {"photon", photons.global_stats.rays + photons.caustic_stats.rays}};
    st["scene"] = {{"path", scene.path},
                   {"objects", scene.objects.size()},
                   {"primitives", cs.prims.size()},
                   {"bvh_nodes", cs.bvh.nodes.size()},
                   {"bvh_depth", cs.bvh.depth},
                   {"lights", cs.lights.size()}};
    st["settings"] = scene.settings;
    time["total"] = since(t_total);
    st["time_s"] = time;
    result.caustic_photons = std::move(photons.caustic);
    result.global_photons = std::move(photons.global);
    return result;
}

}  // namespace apm
