#include "engine/render/eye_pass.h"

#include "apm/shared_math.h"
#include "engine/render/decisions.h"
#include "engine/render/indirect.h"
#include "engine/render/parallel.h"

namespace apm {

EyePass::EyePass(ClContext& cl, const DeviceScene& scene, const RenderPlan& plan)
    : cl_(cl), scene_(scene) {
    cl::Program eye = cl.build("eye_trace.cl", plan.kernel_options);
    classify_ = cl::Kernel(eye, "Eye_Classify");
    eye_ = cl::Kernel(eye, "Eye_Trace");
    shade_ = cl::Kernel(cl.build("shade.cl", plan.kernel_options), "Shade_Direct");
    const EyeSettings& s = plan.eye;
    params_.adaptive_light = s.adaptive_light;
    params_.aa_midpoints = s.aa_midpoints;
    params_.jitter_single = plan.is_progressive() ? 1 : 0;
    params_.highlight_threshold = s.highlight_threshold;
    params_.aa_n = s.aa_n;
    params_.max_hits = kMaxHits;
    params_.max_specular_depth = s.max_specular_depth;
    params_.min_throughput = s.min_throughput;
    params_.seed = s.seed;
    params_.num_lights = scene.num_lights;
    params_.light_samples_x = s.light_samples_x;
    params_.light_samples_y = s.light_samples_y;
}

std::vector<int> EyePass::classify(int first_pixel, int num_pixels) {
    abi::EyeParams p = params_;
    p.first_pixel = first_pixel;
    p.num_pixels = num_pixels;
    cl::Buffer side(cl_.context(), CL_MEM_WRITE_ONLY, num_pixels * sizeof(int));
    set_args(classify_, scene_.nodes, scene_.prims, scene_.materials, scene_.camera, p,
             side);
    cl_.launch(classify_, global_range(num_pixels));
    std::vector<int> out;
    read_back(cl_, side, out, num_pixels);
    return out;
}

void EyePass::run(int first_pixel, const std::vector<int>& side, TileResult& out) {
    abi::EyeParams p = params_;
    const int num_pixels = static_cast<int>(side.size());
    p.first_pixel = first_pixel;
    p.num_pixels = num_pixels;
    out.sample_offset.assign(num_pixels + 1, 0);
    std::vector<int> sample_pixel, sample_sub;
    for (int i = 0; i < num_pixels; ++i) {
        const int n = side[i] * side[i];
        for (int s = 0; s < n; ++s) {
            sample_pixel.push_back(first_pixel + i);
            sample_sub.push_back(APM_SUBSAMPLE_PACK(s, side[i]));
        }
        out.sample_offset[i + 1] = out.sample_offset[i] + n;
    }
    const size_t samples = sample_pixel.size();
    p.num_samples = static_cast<int>(samples);
    const size_t slots = samples * p.max_hits;
    auto& ctx = cl_.context();
    cl::Buffer pixel_buf = upload(cl_, sample_pixel), sub_buf = upload(cl_, sample_sub);
    cl::Buffer hits(ctx, CL_MEM_READ_WRITE, slots * sizeof(abi::HitRecord));
    cl::Buffer counts(ctx, CL_MEM_READ_WRITE, samples * sizeof(int));
    cl::Buffer emission(ctx, CL_MEM_WRITE_ONLY, samples * 3 * sizeof(float));
    cl::Buffer direct(ctx, CL_MEM_WRITE_ONLY, slots * 3 * sizeof(float));
    cl::Buffer decisions(ctx, CL_MEM_WRITE_ONLY, slots * sizeof(int));
    int zero[2] = {0, 0};
    cl::Buffer rays(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof(zero), zero);

    set_args(eye_, scene_.nodes, scene_.prims, scene_.materials, scene_.camera, p,
             pixel_buf, sub_buf, hits, counts, emission, rays);
    auto& q = cl_.queue();
    cl_.launch(eye_, global_range(samples));

    cl::Buffer shadow_rays(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof(int),
                           zero);
    set_args(shade_, scene_.nodes, scene_.prims, scene_.materials, scene_.lights, p, hits,
             counts, direct, decisions, shadow_rays);
    cl_.launch(shade_, global_range(slots));

    out.first_pixel = first_pixel;
    out.num_pixels = num_pixels;
    out.max_hits = p.max_hits;
    read_back(cl_, hits, out.hits, slots);
    read_back(cl_, counts, out.hit_counts, samples);
    read_back(cl_, emission, out.emission, samples * 3);
    read_back(cl_, direct, out.direct, slots * 3);
    read_back(cl_, decisions, out.decisions, slots);
    int n = 0;
    q.enqueueReadBuffer(rays, CL_TRUE, 0, sizeof(int), &n);
    out.eye_rays = n;
    q.enqueueReadBuffer(shadow_rays, CL_TRUE, 0, sizeof(int), &n);
    out.shadow_rays = n;
}

namespace {
// The tile's AA sub-sample sides: n without adaptive AA; else replayed from `reused`,
// else predicted (`eye_rays` counts the centre rays with duals; recorded into `reused`).
std::vector<int> aa_sides(EyePass& eye, const RenderPlan& plan, int first, int count,
                          ReusedDecisions* reused, long long& eye_rays) {
    if (!plan.eye.adaptive_aa) return std::vector<int>(count, plan.eye.aa_n);
    if (reused && reused->recorded)
        return {reused->aa_side.begin() + first, reused->aa_side.begin() + first + count};
    std::vector<int> side = eye.classify(first, count);
    eye_rays += count;
    if (reused) {
        reused->aa_side.resize(static_cast<size_t>(plan.width) * plan.height);
        std::copy(side.begin(), side.end(), reused->aa_side.begin() + first);
    }
    return side;
}
}  // namespace

EyePassResult run_eye_pass(EyePass& eye, const RenderPlan& plan,
                           const std::vector<abi::Material>& materials,
                           const PhotonMap& caustic_map,
                           const EstimateSettings& caustic_estimate,
                           const IndirectEstimate& indirect, HostPool& pool, Frame& fr,
                           const std::function<void(double, const char*)>& progress,
                           ReusedDecisions* reused) {
    Profile* profile = eye.profile();
    const StageTimer pass(profile, "eye_pass");
    const int total = plan.width * plan.height;
    const int aa = plan.eye.aa_n;
    const int tile = std::max(256, 65536 / (aa * aa));
    const EstimateSettings& est = caustic_estimate;
    EyePassResult res;
    ShadingCounts& c = res.counts;
    for (auto* v :
         {&c.points, &c.oversampled, &c.by_shade, &c.by_shadow, &c.by_highlight})
        v->assign(total, 0);
    TileResult tr;
    std::vector<Vec3> ind_irradiance;
    for (int first = 0; first < total; first += tile) {
        int count = std::min(tile, total - first);
        const StageTimer kernels(profile, "eye_kernels");
        std::vector<int> side = aa_sides(eye, plan, first, count, reused, res.eye_rays);
        for (int i = 0; i < count; ++i) {
            const bool split = side[i] > 1;
            fr.refine_aa[first + i] = split ? 1.0f : 0.0f;
            res.aa_supersampled += split;
        }
        eye.run(first, side, tr);
        res.kernel_seconds += kernels.stop();
        const StageTimer gathers(profile, "gathers");
        res.eye_rays += tr.eye_rays;
        res.shadow_rays += tr.shadow_rays;
        const int mh = tr.max_hits;
        const StageTimer indirect_light(profile, "indirect");
        indirect.irradiance(tr, ind_irradiance, pool);
        indirect_light.stop();
        // Gathers in image order (nanoflann is 1.5-3x faster than in random order).
        pool.ranges(count, [&](int b, int e) {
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
                        const abi::Float3& a = materials[r.material].color0;
                        Vec3 w = Vec3(r.weight.x, r.weight.y, r.weight.z) *
                                 Vec3(a.x, a.y, a.z) * APM_INV_PI;
                        caustic = caustic + w * caustic_map.irradiance(x, n, est);
                        ind = ind + w * ind_irradiance[slot];
                        const int d = tr.decisions[slot];
                        ++c.points[pixel];
                        c.oversampled[pixel] += (d & APM_DECIDE_OVERSAMPLED) != 0;
                        c.by_shade[pixel] += (d & APM_DECIDE_SHADE) != 0;
                        c.by_shadow[pixel] += (d & APM_DECIDE_SHADOW) != 0;
                        c.by_highlight[pixel] += (d & APM_DECIDE_HIGHLIGHT) != 0;
                    }
                }
                for (int k = 0; k < 3; ++k) {
                    size_t j = 3 * static_cast<size_t>(pixel) + k;
                    fr.direct[j] = direct[k];
                    fr.caustic[j] = caustic[k];
                    fr.indirect[j] = ind[k];
                    fr.beauty[j] = direct[k] + caustic[k] + ind[k];
                }
            }
        });
        gathers.stop();
        if (progress) progress(static_cast<double>(first + count) / total, "eye pass");
    }
    res.seconds = pass.stop();
    return res;
}

}  // namespace apm
