#include "engine/render/inspect.h"

#include <fmt/format.h>

#include <stdexcept>

#include "engine/cl/device_scene.h"
#include "engine/render/compile.h"

namespace apm {

namespace {
constexpr int kMaxOffsets = 8, kMaxHops = 8;  // APM_MAX_OFFSETS, APM_PATH_MAX
// Offsets_Pixel's points (predict.h).
constexpr float kDx[8] = {-0.5f, 0.5f, 0.5f, -0.5f, 0.0f, 0.5f, 0.0f, -0.5f};
constexpr float kDy[8] = {-0.5f, -0.5f, 0.5f, 0.5f, -0.5f, 0.0f, 0.5f, 0.0f};
}  // namespace

PixelInspection inspect_pixel(const Scene& scene, ClContext& cl, int x, int y) {
    if (x < 0 || y < 0 || x >= scene.width || y >= scene.height)
        throw std::runtime_error(
            fmt::format("pixel ({}, {}) is outside the image", x, y));
    CompiledScene cs = compile_scene(scene);
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    cl::Kernel k(cl.build("eye_trace.cl",
                          fmt::format("-DPARAM_DUAL_ORDER={}", scene.adaptive.order)),
                 "Eye_Inspect");
    abi::EyeParams p{};
    p.max_specular_depth = scene.sampling.max_specular_depth;
    p.ray_epsilon = cs.ray_epsilon;
    p.aa_midpoints = scene.adaptive.aa_midpoints;
    const int words = 3 + kMaxHops * (1 + 2 * kMaxOffsets);
    // APM_AA_BRANCH_DEPTH = 3 in eye_trace.cl: patterns of the first 3 glass hits,
    // refraction beyond.
    const uint32_t deep = ~0u << 3;
    std::vector<int> w;
    uint32_t bits = 0;
    for (uint32_t branches = 0; branches < 8; ++branches) {
        bits = deep | branches;
        std::vector<int> init(words, -2);
        cl::Buffer out(cl.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                       words * sizeof(int), init.data());
        int a = 0;
        k.setArg(a++, dev.nodes);
        k.setArg(a++, dev.prims);
        k.setArg(a++, dev.materials);
        k.setArg(a++, dev.camera);
        k.setArg(a++, p);
        k.setArg(a++, y * scene.width + x);
        k.setArg(a++, bits);
        k.setArg(a++, out);
        cl.queue().enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(1));
        read_back(cl, out, w, words);
        if (w[2] != 0 || w[1] <= 1) break;  // disagrees, or no specular hit to branch at
    }

    PixelInspection r;
    const int points = w[0], hops = w[1];
    r.disagree = static_cast<uint32_t>(w[2]);
    r.refract_bits = bits;
    r.predicted.assign(points, {});
    r.actual.assign(points, {});
    for (int k2 = 0; k2 < points; ++k2) r.dx.push_back(kDx[k2]), r.dy.push_back(kDy[k2]);
    for (int h = 0; h < hops; ++h) {
        const int* row = &w[3 + h * (1 + 2 * kMaxOffsets)];
        r.centre.push_back(row[0]);
        for (int k2 = 0; k2 < points; ++k2) {
            r.predicted[k2].push_back(row[1 + k2]);
            r.actual[k2].push_back(row[1 + kMaxOffsets + k2]);
        }
    }
    return r;
}

}  // namespace apm
