// indirect: final_gather (docs/METHOD.md §9): each light path counted once (the furnace's
// energy), agreement with the global map's dense estimate on the Cornell walls, and the
// gather's stats.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "engine/cl/device_scene.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/compile.h"
#include "engine/render/final_gather.h"
#include "engine/render/renderer.h"
#include "tests/support/render.h"

namespace apm {
namespace {

using test::concat;
using test::render_file;

double mean(const std::vector<float>& rgb) {
    double s = 0;
    for (float v : rgb) s += v;
    return s / static_cast<double>(rgb.size());
}

// scenes/furnace.yaml: albedo rho = 0.5, Phi = 12 pi, wall area A = 24. Every bounce
// after the first diffuse hit carries rho Phi / ((1 - rho) A) = pi / 2 of mean
// irradiance, so the indirect layer's radiance is rho / pi * pi / 2 = 0.25; the
// interreflected field of a furnace is nearly uniform, so the image mean is within
// 1 % of the area mean (measured: 0.2499).
TEST(FinalGather, FurnaceCountsEveryPathOnce) {
    const std::string path = "scenes/furnace.yaml";
    RenderResult fg = render_file(path, {{"indirect", "final_gather"}});
    RenderResult pm = render_file(path, {{"indirect", "direct"}});
    const double indirect = mean(fg.frame.indirect), direct = mean(fg.frame.direct);
    std::printf(
        "furnace: final gather indirect %.4f (analytic 0.25), direct %.4f; "
        "beauty %.4f vs the global map's %.4f\n",
        indirect, direct, mean(fg.frame.beauty), mean(pm.frame.beauty));
    EXPECT_EQ(fg.frame.direct, pm.frame.direct);  // the same eye pass
    EXPECT_NEAR(indirect / 0.25, 1.0, 0.02);
    EXPECT_NEAR(mean(fg.frame.beauty) / mean(pm.frame.beauty), 1.0, 0.02);
    // Direct light counted again by the gather (records of all photons read at the
    // shading point itself, or gather rays adding emitters) would add ~the direct
    // layer's mean (0.27) to the indirect one: far outside the 2 % above.
    ASSERT_GT(direct / 0.25, 0.5);
}

// An area light inside the box: gather rays that hit it add nothing (the eye pass's
// direct light has it). Counting its radiance would raise the indirect layer by about
// the light's cosine-weighted solid angle times its radiance (~10 % here).
TEST(FinalGather, GatherRaysThatHitTheLightAddNothing) {
    const char* yaml = R"(
image: {width: 48, height: 48}
camera: {position: [0, 0, 0.9], look_at: [0, -0.3, -1], fov: 90}
materials: {wall: {type: diffuse, albedo: 0.5}}
shapes:
  - {type: box, min: [-1, -1, -1], max: [1, 1, 1], material: wall}
lights:
  - {type: area, center: [0, 0.99, 0], edge1: [1, 0, 0], edge2: [0, 0, 1], radiance: 2}
photons: {caustic: 0, global: 200000, k: 100, max_radius: 0.2}
sampling: {light_samples: 16, aa: 1}
mode: conventional
)";
    ClContext cl;
    RenderResult fg = render(
        load_scene_from_string(yaml, "box.yaml", {{"indirect", "final_gather"}}), cl);
    RenderResult pm = render(load_scene_from_string(yaml, "box.yaml"), cl);
    const double a = mean(fg.frame.indirect), b = mean(pm.frame.indirect);
    std::printf("area-lit box: indirect %.4f (final gather) vs %.4f (global map)\n", a,
                b);
    EXPECT_NEAR(a / b, 1.0, 0.03);
}

// The stats: one gather ray per stratum at every shading point (no specular surfaces
// in the furnace, so no ray continues), one record per record_stride global photons.
TEST(FinalGather, StatsCountRaysPixelsAndRecords) {
    RenderResult r =
        render_file("scenes/furnace.yaml", {{"indirect", "final_gather"},
                                            {"final_gather.rays", "16"},
                                            {"final_gather.record_stride", "5"},
                                            {"image.width", "20"},
                                            {"image.height", "10"}});
    const auto& st = r.stats;
    EXPECT_EQ(st["pixels"]["final_gathered"], 200);
    EXPECT_EQ(st["indirect"]["final_gather_rays"], 200 * 16);
    const long long stored = st["photons"]["global"]["stored"];
    EXPECT_EQ(st["indirect"]["irradiance_records"], (stored + 4) / 5);
    EXPECT_EQ(st["plan"]["final_gather"]["rays_x"], 4);
}

// A supersampled pixel's samples share its gather budget: with aa = 4 every pixel has 16
// samples, each gathered with (8 / 4) x (8 / 4) = 4 of the 64 rays, so the image traces
// as many gather rays as with one sample per pixel (with aa = 3, 9 x 9: about as many),
// and every path is still counted once (the furnace's analytic 0.25,
// FurnaceCountsEveryPathOnce).
TEST(FinalGather, SupersampledPixelsShareTheirGatherRays) {
    const std::vector<Override> base = {{"mode", "conventional"},
                                        {"indirect", "final_gather"},
                                        {"final_gather.rays", "64"}};
    const int pixels = 64 * 64;  // the furnace's own size: the wall's noise averages out
    RenderResult one =
        render_file("scenes/furnace.yaml", concat(base, {{"sampling.aa", "1"}}));
    RenderResult sixteen =
        render_file("scenes/furnace.yaml", concat(base, {{"sampling.aa", "4"}}));
    EXPECT_EQ(one.stats["indirect"]["final_gather_rays"], pixels * 64);
    EXPECT_EQ(sixteen.stats["pixels"]["aa_supersampled"], pixels);
    EXPECT_EQ(sixteen.stats["indirect"]["final_gather_rays"], pixels * 16 * 4);
    // 3 x 3 samples: 8 / 3 rounds to 3 rays per axis, 81 in the pixel.
    RenderResult nine =
        render_file("scenes/furnace.yaml", concat(base, {{"sampling.aa", "3"}}));
    EXPECT_EQ(nine.stats["indirect"]["final_gather_rays"], pixels * 9 * 9);
    const double indirect = mean(sixteen.frame.indirect);
    std::printf(
        "furnace, 16 samples of 4 gather rays: indirect %.4f (analytic 0.25); one "
        "sample of 64: %.4f\n",
        indirect, mean(one.frame.indirect));
    EXPECT_NEAR(indirect / 0.25, 1.0, 0.02);
}

// The reference for the walls: today the global map's own estimate at 5x the photons,
// conventional. When `--mode reference` (the path tracer) lands, the reference becomes
// that render: change this one function.
RenderResult cornell_reference(const std::vector<Override>& base) {
    return render_file(
        "scenes/cornell.yaml",
        concat(base, {{"mode", "conventional"}, {"photons.global", "1000000"}}));
}

// Region means of the room's walls (luminance of the beauty), the final gather against
// the reference: within 3 % (measured at 60 x 90: at most 0.6 %). Not the ceiling: the
// strip of it in view lies within 0.26 of the back wall, where the reference's density
// estimate loses part of its disc past the edge (measured: the final gather 3-4 %
// brighter there, as expected of an estimate made one bounce further away).
TEST(FinalGather, CornellWallsAgreeWithTheReference) {
    const std::vector<Override> base = {{"image.width", "60"},
                                        {"image.height", "90"},
                                        {"sampling.aa", "2"},
                                        {"sampling.light_samples", "16"}};
    RenderResult ref = cornell_reference(base);
    RenderResult fg =
        render_file("scenes/cornell.yaml", concat(base, {{"mode", "conventional"},
                                                         {"indirect", "final_gather"},
                                                         {"photons.global", "200000"}}));
    struct Region {
        const char* name;
        int x0, x1, y0, y1;
    };
    const Region regions[] = {{"back wall", 22, 38, 20, 40},
                              {"left wall", 1, 6, 20, 60},
                              {"right wall", 54, 59, 20, 60},
                              {"floor", 5, 20, 80, 88}};
    auto region_mean = [](const Frame& f, const Region& r) {
        double s = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                const float* p = &f.beauty[3 * (static_cast<size_t>(y) * f.width + x)];
                s += luminance(Vec3(p[0], p[1], p[2]));
            }
        return s / ((r.x1 - r.x0) * (r.y1 - r.y0));
    };
    for (const Region& r : regions) {
        const double a = region_mean(fg.frame, r), b = region_mean(ref.frame, r);
        std::printf("%-10s final gather %.4f, reference %.4f (%+.2f %%)\n", r.name, a, b,
                    100 * (a / b - 1));
        EXPECT_NEAR(a / b, 1.0, 0.03) << r.name;
    }
}

}  // namespace
}  // namespace apm

namespace apm {
namespace {

using test::concat;
using test::render_file;

// The irradiance cache (final_gather.cache): the records' derivatives by the dual numbers
// against central differences of the records' own E, on a floor lit by a small light
// at a finite distance (E falls off smoothly across the image) with a wall beside it.
// max_radius and record_stride keep ~30 records within the smooth field's support, well
// under IrradianceRecords::kSmoothCandidates (so the field has no jumps).
TEST(FinalGatherCache, RecordGradientsMatchFiniteDifferences) {
    const char* yaml = R"(
image: {width: 64, height: 48}
camera: {position: [0, 2, 3], look_at: [0, 0, 0], fov: 50}
materials: {white: {type: diffuse, albedo: 0.7}}
shapes:
  - {type: quad, corner: [-3, 0, 3], edge1: [6, 0, 0], edge2: [0, 0, -6], material: white}
  - {type: quad, corner: [-3, 0, -1], edge1: [6, 0, 0], edge2: [0, 3, 0], material: white}
lights:
  - {type: point, position: [0.5, 1.0, 0.2], intensity: 3}
photons: {caustic: 0, global: 400000, k: 100, max_radius: 0.06}
final_gather: {rays: 256, record_stride: 8}
indirect: final_gather
mode: conventional
)";
    Scene scene = load_scene_from_string(yaml, "floor.yaml");
    RenderPlan plan = make_plan(scene);
    CompiledScene cs = compile_scene(scene);
    ClContext cl;
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    PhotonTracer tracer(cl, dev, cs.lights, cs.caustic_targets);
    PhotonTraceResult photons = tracer.trace(plan.emission, scene.seed);
    RenderContext ctx{cl, cs, dev, plan};
    HostPool pool(plan.threads);
    FinalGather fg(ctx);
    fg.prepare(photons, plan.estimate, 7, pool);

    const float h = 0.01f;  // pixels; every record draws the same gather jitter
    std::vector<float> xy;
    const int px[] = {12, 30, 50}, py[] = {30, 38, 44};
    for (int y : py)
        for (int x : px)
            for (float dx : {0.0f, -h, h, 0.0f, 0.0f}) {
                xy.push_back(x + 0.5f + dx);
                xy.push_back(y + 0.5f);
            }
    // Rows of 5: the centre, x - h, x + h, then y - h, y + h.
    for (size_t i = 0; i < xy.size(); i += 10) {
        xy[i + 7] -= h;
        xy[i + 9] += h;
    }
    std::vector<GatherRecord> r = fg.records(xy, pool);
    // A central difference also sees a gather ray crossing an edge (a visibility
    // change, which no derivative has); h is small enough that few do (measured with
    // the records' shared random stream: 18 of 18 agree).
    int agree = 0, total = 0;
    for (size_t i = 0; i < r.size(); i += 5) {
        ASSERT_TRUE(r[i].valid);
        const double fd_x = (luminance(r[i + 2].e) - luminance(r[i + 1].e)) / (2 * h);
        const double fd_y = (luminance(r[i + 4].e) - luminance(r[i + 3].e)) / (2 * h);
        const double ad_x = luminance(r[i].de_dpx), ad_y = luminance(r[i].de_dpy);
        std::printf("E %.4f  dE/dpx %+.5f (fd %+.5f)  dE/dpy %+.5f (fd %+.5f)\n",
                    luminance(r[i].e), ad_x, fd_x, ad_y, fd_y);
        for (auto [ad, fd] : {std::pair{ad_x, fd_x}, std::pair{ad_y, fd_y}}) {
            agree += std::fabs(ad - fd) <= 0.1 * std::fabs(fd) + 2e-5;
            ++total;
        }
    }
    EXPECT_GE(agree, total * 3 / 4);
}

// A cached, interpolated image against the uncached gather, and refine.indirect against
// the stats.
TEST(FinalGatherCache, InterpolatedImageStaysCloseToTheUncachedGather) {
    const std::vector<Override> base = {
        {"image.width", "60"}, {"image.height", "90"}, {"indirect", "final_gather"}};
    RenderResult plain = render_file("scenes/cornell.yaml", base);
    RenderResult cached = render_file("scenes/cornell.yaml",
                                      concat(base, {{"final_gather.cache", "true"}}));
    double s = 0;
    const auto& a = cached.frame.beauty;
    const auto& b = plain.frame.beauty;
    for (size_t i = 0; i < a.size(); ++i)
        s += (a[i] - b[i]) * (a[i] - b[i]) / (b[i] * b[i] + 0.01);
    const double rel_mse = s / a.size();
    long long flagged = 0;
    for (float v : cached.frame.refine_indirect) flagged += v == 1.0f;
    const long long records = cached.stats["indirect"]["records"];
    std::printf(
        "relMSE cached vs uncached %.5f; %lld records of %zu pixels; rays %lld vs %lld\n",
        rel_mse, records, cached.frame.refine_indirect.size(),
        cached.stats["indirect"]["final_gather_rays"].get<long long>(),
        plain.stats["indirect"]["final_gather_rays"].get<long long>());
    EXPECT_LT(rel_mse, 0.01);
    EXPECT_EQ(flagged, records);
    EXPECT_LT(records, static_cast<long long>(cached.frame.refine_indirect.size()));
    EXPECT_LT(cached.stats["indirect"]["final_gather_rays"].get<long long>(),
              plain.stats["indirect"]["final_gather_rays"].get<long long>());
    for (float v : plain.frame.refine_indirect) ASSERT_EQ(v, 0.0f);
}

}  // namespace
}  // namespace apm
