#include "engine/render/inspect.h"

#include <fmt/format.h>

#include <stdexcept>

#include "engine/render/compile.h"
#include "engine/render/render_plan.h"

namespace apm {

PixelInspector::PixelInspector(const Scene& scene, ClContext& cl)
    : PixelInspector(scene, cl, compile_scene(scene)) {}

PixelInspector::PixelInspector(const Scene& scene, ClContext& cl, const CompiledScene& cs)
    : cl_(cl),
      width_(scene.width),
      height_(scene.height),
      dev_(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera),
      kernel_(cl.build("eye_trace.cl", make_plan(scene).kernel_options), "Eye_Inspect"),
      out_(cl.context(), CL_MEM_WRITE_ONLY, sizeof(abi::PixelInspect)) {
    const EyeSettings eye = make_plan(scene).eye;
    params_.max_specular_depth = eye.max_specular_depth;
    params_.aa_midpoints = eye.aa_midpoints;
}

abi::PixelInspect PixelInspector::inspect_raw(int x, int y) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_)
        throw std::runtime_error(
            fmt::format("pixel ({}, {}) is outside the image", x, y));
    set_args(kernel_, dev_.nodes, dev_.prims, dev_.materials, dev_.camera, params_,
             y * width_ + x, out_);
    cl_.queue().enqueueNDRangeKernel(kernel_, cl::NullRange, cl::NDRange(1));
    abi::PixelInspect w;
    cl_.queue().enqueueReadBuffer(out_, CL_TRUE, 0, sizeof(w), &w);
    return w;
}

PixelInspection PixelInspector::inspect(int x, int y) {
    const abi::PixelInspect w = inspect_raw(x, y);
    PixelInspection r;
    r.disagree = w.disagree;
    r.refract_bits = w.refract_bits;
    r.dx.assign(w.dx, w.dx + w.points);
    r.dy.assign(w.dy, w.dy + w.points);
    r.centre.assign(w.centre, w.centre + w.hops);
    r.predicted.assign(w.points, {});
    r.actual.assign(w.points, {});
    for (int h = 0; h < w.hops; ++h) {
        for (int k = 0; k < w.points; ++k) {
            r.predicted[k].push_back(w.predicted[h][k]);
            r.actual[k].push_back(w.actual[h][k]);
        }
    }
    return r;
}

PixelInspection inspect_pixel(const Scene& scene, ClContext& cl, int x, int y) {
    return PixelInspector(scene, cl).inspect(x, y);
}

}  // namespace apm
