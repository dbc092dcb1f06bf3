#include "engine/render/eye_pass.h"

#include <cmath>

namespace apm {

EyePass::EyePass(ClContext& cl, const DeviceScene& scene, const Scene& s, float eps,
                 const std::string& options)
    : cl_(cl), scene_(scene) {
    cl::Program eye = cl.build("eye_trace.cl", options);
    classify_ = cl::Kernel(eye, "Eye_Classify");
    eye_ = cl::Kernel(eye, "Eye_Trace");
    shade_ = cl::Kernel(cl.build("shade.cl", options), "Shade_Direct");
    const bool adaptive = s.mode == Mode::Adaptive;
    params_.adaptive_light = adaptive && s.adaptive.light;
    params_.aa_midpoints = s.adaptive.aa_midpoints;
    params_.highlight_threshold = s.adaptive.highlight_threshold;
    params_.aa_n = s.sampling.aa;
    params_.max_hits = kMaxHits;
    params_.max_specular_depth = s.sampling.max_specular_depth;
    params_.min_throughput = s.sampling.min_throughput;
    params_.ray_epsilon = eps;
    params_.seed = s.seed;
    params_.num_lights = scene.num_lights;
    int side = static_cast<int>(std::lround(std::sqrt(s.sampling.light_samples)));
    params_.light_samples_x = side;
    params_.light_samples_y = s.sampling.light_samples / side;
}

std::vector<int> EyePass::classify(int first_pixel, int num_pixels) {
    abi::EyeParams p = params_;
    p.first_pixel = first_pixel;
    p.num_pixels = num_pixels;
    cl::Buffer side(cl_.context(), CL_MEM_WRITE_ONLY, num_pixels * sizeof(int));
    int a = 0;
    classify_.setArg(a++, scene_.nodes);
    classify_.setArg(a++, scene_.prims);
    classify_.setArg(a++, scene_.materials);
    classify_.setArg(a++, scene_.camera);
    classify_.setArg(a++, p);
    classify_.setArg(a++, side);
    cl_.queue().enqueueNDRangeKernel(classify_, cl::NullRange, global_range(num_pixels),
                                     cl::NDRange(kLocalSize));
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
            sample_sub.push_back(s | (side[i] << 16));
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

    int a = 0;
    eye_.setArg(a++, scene_.nodes);
    eye_.setArg(a++, scene_.prims);
    eye_.setArg(a++, scene_.materials);
    eye_.setArg(a++, scene_.camera);
    eye_.setArg(a++, p);
    eye_.setArg(a++, pixel_buf);
    eye_.setArg(a++, sub_buf);
    eye_.setArg(a++, hits);
    eye_.setArg(a++, counts);
    eye_.setArg(a++, emission);
    eye_.setArg(a++, cl::Buffer(rays));
    auto& q = cl_.queue();
    q.enqueueNDRangeKernel(eye_, cl::NullRange, global_range(samples),
                           cl::NDRange(kLocalSize));

    cl::Buffer shadow_rays(ctx, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sizeof(int),
                           zero);
    a = 0;
    shade_.setArg(a++, scene_.nodes);
    shade_.setArg(a++, scene_.prims);
    shade_.setArg(a++, scene_.materials);
    shade_.setArg(a++, scene_.lights);
    shade_.setArg(a++, p);
    shade_.setArg(a++, hits);
    shade_.setArg(a++, counts);
    shade_.setArg(a++, direct);
    shade_.setArg(a++, decisions);
    shade_.setArg(a++, shadow_rays);
    q.enqueueNDRangeKernel(shade_, cl::NullRange, global_range(slots),
                           cl::NDRange(kLocalSize));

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

}  // namespace apm
