// Cost of the dual-number tracing core: rays per second of the footprint traversal
// (kernels_cl/include/apm/footprint.h) with first- and second-order duals against
// plain-float traversal (Bvh_Traverse) on the same rays of one scene (default
// scenes/cornell.yaml), interleaved in one run. The kernels are
// tests/kernels_cl/dual_bench.cl; docs/PERFORMANCE.md ("Dual-number cost") has the
// figures and how to rerun.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "engine/cl/device_scene.h"
#include "engine/render/compile.h"
#include "engine/scene/scene.h"
#include "tests/kernels_cl/test_kernels.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Variant {
    std::string stage;  // which rays
    std::string name;   // plain | order 1 | order 2
    cl::Kernel kernel;
    std::vector<double> rates;  // rays per second, one per round
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "apm-bench-footprint: footprint traversal with duals vs plain traversal"};
    std::string scene_path = "scenes/cornell.yaml";
    int rounds = 9, repeat = 3;
    std::vector<std::string> sets, stages;
    app.add_option("scene", scene_path, "Scene file");
    app.add_option("--rounds", rounds, "Interleaved rounds; the median is reported");
    app.add_option("--repeat", repeat, "Launches per timing");
    app.add_option("--set", sets, "Scene overrides, e.g. image.width=600");
    app.add_option("--stage", stages, "Only these rays: primary, shadow, path")
        ->check(CLI::IsMember({"primary", "shadow", "path"}));
    CLI11_PARSE(app, argc, argv);
    try {
        std::vector<apm::Override> overrides;
        for (const auto& s : sets) overrides.push_back(apm::parse_override(s));
        apm::Scene scene = apm::load_scene(scene_path, overrides);
        apm::CompiledScene cs = apm::compile_scene(scene);
        apm::ClContext cl;
        apm::DeviceScene ds(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights,
                            cs.camera);
        if (cs.lights.empty() || cs.lights[0].type != APM_LIGHT_AREA)
            throw std::runtime_error("the shadow rays need an area light as light 0");
        const size_t pixels = static_cast<size_t>(cs.camera.width) * cs.camera.height;
        const cl::NDRange global = apm::global_range(pixels), local(apm::kLocalSize);

        // ---- Programs: the plain kernels come from the order-1 build ----
        // The camera's rays seed 2 variables, as in the engine's eye kernels
        // (PARAM_DUAL_VARS, kernels_cl/include/apm/dual.h); the light's centre 3.
        auto build = [&](int order, int vars) {
            return cl.build(
                apm::test_kernels::sources(), "dual_bench.cl",
                fmt::format("-DPARAM_DUAL_ORDER={} -DPARAM_DUAL_VARS={}", order, vars));
        };
        cl::Program p1 = build(1, 3), p2 = build(2, 3);
        cl::Program p1_xy = build(1, 2), p2_xy = build(2, 2);
        cl::Buffer out(cl.context(), CL_MEM_WRITE_ONLY, pixels * sizeof(int));
        cl::Buffer points(cl.context(), CL_MEM_READ_WRITE, pixels * 4 * sizeof(float));

        // Primary hits: the origins of the shadow rays.
        cl::Kernel primary(p1, "Bench_Primary");
        primary.setArg(0, ds.nodes), primary.setArg(1, ds.prims),
            primary.setArg(2, ds.camera);
        primary.setArg(3, out), primary.setArg(4, points);
        cl.queue().enqueueNDRangeKernel(primary, cl::NullRange, global, local);
        std::vector<float> host_points;
        apm::read_back(cl, points, host_points, 4 * pixels);
        size_t shadow_rays = 0;
        for (size_t i = 0; i < pixels; ++i) shadow_rays += host_points[4 * i + 3] != 0.0f;

        std::vector<Variant> variants;
        auto add = [&](const std::string& stage, const std::string& name, cl::Program& p,
                       const char* kernel, auto&&... args) {
            if (!stages.empty() &&
                std::find(stages.begin(), stages.end(), stage) == stages.end())
                return;
            cl::Kernel k(p, kernel);
            int i = 0;
            (k.setArg(i++, args), ...);
            variants.push_back({stage, name, k, {}});
        };
        cl_int n_pixels = static_cast<cl_int>(pixels);
        // Bench_Primary rewrites the same points each time it runs.
        add("primary", "plain", p1, "Bench_Primary", ds.nodes, ds.prims, ds.camera, out,
            points);
        add("primary", "order 1", p1_xy, "Bench_FootprintPrimary", ds.nodes, ds.prims,
            ds.camera, out);
        add("primary", "order 2", p2_xy, "Bench_FootprintPrimary", ds.nodes, ds.prims,
            ds.camera, out);
        add("primary", "order 1, 3 lanes", p1, "Bench_FootprintPrimary", ds.nodes,
            ds.prims, ds.camera, out);
        add("primary", "order 2, 3 lanes", p2, "Bench_FootprintPrimary", ds.nodes,
            ds.prims, ds.camera, out);
        add("shadow", "plain", p1, "Bench_Shadow", ds.nodes, ds.prims, ds.lights, points,
            n_pixels, out);
        add("shadow", "order 1", p1, "Bench_FootprintShadow", ds.nodes, ds.prims,
            ds.lights, points, n_pixels, out);
        add("shadow", "order 2", p2, "Bench_FootprintShadow", ds.nodes, ds.prims,
            ds.lights, points, n_pixels, out);
        add("path", "plain", p1, "Bench_Path", ds.nodes, ds.prims, ds.materials,
            ds.camera, out);
        add("path", "order 1", p1_xy, "Bench_FootprintPath", ds.nodes, ds.prims,
            ds.materials, ds.camera, out);
        add("path", "order 2", p2_xy, "Bench_FootprintPath", ds.nodes, ds.prims,
            ds.materials, ds.camera, out);
        add("path", "order 1, 3 lanes", p1, "Bench_FootprintPath", ds.nodes, ds.prims,
            ds.materials, ds.camera, out);
        add("path", "order 2, 3 lanes", p2, "Bench_FootprintPath", ds.nodes, ds.prims,
            ds.materials, ds.camera, out);

        // ---- Warm-up: PoCL generates machine code at the first launch ----
        for (auto& v : variants)
            cl.queue().enqueueNDRangeKernel(v.kernel, cl::NullRange, global, local);
        cl.queue().finish();

        // ---- Interleaved rounds, the order rotated each round ----
        for (int r = 0; r < rounds; ++r) {
            for (size_t j = 0; j < variants.size(); ++j) {
                Variant& v = variants[(j + r) % variants.size()];
                auto t0 = Clock::now();
                for (int k = 0; k < repeat; ++k)
                    cl.queue().enqueueNDRangeKernel(v.kernel, cl::NullRange, global,
                                                    local);
                cl.queue().finish();
                double s = std::chrono::duration<double>(Clock::now() - t0).count();
                double rays =
                    static_cast<double>(v.stage == "shadow" ? shadow_rays : pixels);
                v.rates.push_back(rays * repeat / s);
            }
        }

        fmt::print(
            "# {} ({} primitives, {} BVH nodes), {}x{} pixels, {} shadow rays, {}\n",
            scene_path, cs.prims.size(), cs.bvh.nodes.size(), cs.camera.width,
            cs.camera.height, shadow_rays, cl.description());
        fmt::print(
            "# median of {} interleaved rounds of {} launches; Mrays/s (path: "
            "Mpaths/s)\n",
            rounds, repeat);
        fmt::print(
            "# primary: camera rays, footprint of the 4 pixel corners; shadow: hit -> "
            "light centre, footprint of its 8 points; path: the specular chain\n"
            "# primary and path seed 2 dual variables (pixel x, y) as the eye kernels "
            "do; '3 lanes': the full 3-variable duals\n\n");
        fmt::print("| rays | traversal | Mrays/s | cost vs plain |\n|---|---|---|---|\n");
        for (const auto& v : variants) {
            // The ratio of each round against that round's plain rate, then the median.
            std::vector<double> ratio;
            for (const auto& p : variants)
                if (p.stage == v.stage && p.name == "plain")
                    for (size_t r = 0; r < v.rates.size(); ++r)
                        ratio.push_back(p.rates[r] / v.rates[r]);
            fmt::print("| {} | {} | {:.2f} | x{:.2f} |\n", v.stage, v.name,
                       median(v.rates) / 1e6, median(ratio));
        }
    } catch (const std::exception& e) {
        fmt::print(stderr, "error: {}\n", e.what());
        return 1;
    }
    return 0;
}
