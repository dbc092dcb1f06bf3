// The reference path tracer (reference mode) against closed forms, its own variance
// layer and the photon mapper. Tolerances are 3 sigma, sigma from the variance layer.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "apm/shared_math.h"
#include "engine/render/camera.h"
#include "engine/render/compile.h"
#include "engine/render/renderer.h"

namespace apm {
namespace {

RenderResult render_yaml(const std::string& yaml, const std::vector<Override>& ov = {},
                         int threads = 0) {
    Scene scene = load_scene_from_string(yaml, "reference.yaml", ov);
    ClContext cl;
    return render(scene, cl, {threads, {}});
}

// The mean of a layer over a rectangle of pixels, per channel, and the standard error
// of that mean from the variance layer (pixels are independent estimates).
struct RegionMean {
    std::array<double, 3> mean{}, sigma{};
};

RegionMean region_mean(const Frame& f, int x0, int y0, int x1, int y1) {
    RegionMean r;
    const double n = double(x1 - x0) * (y1 - y0);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i = (size_t(y) * f.width + x) * 3 + c;
                r.mean[c] += f.beauty[i] / n;
                r.sigma[c] += f.variance[i] / (n * n);
            }
    for (double& s : r.sigma) s = std::sqrt(s);
    return r;
}

double layer_mean(const std::vector<float>& v) {
    double sum = 0;
    for (float x : v) sum += x;
    return sum / double(v.size());
}

// ---- 1. Furnace: a diffuse sphere of albedo rho around a point light at its centre ----
// Inside a sphere of radius R every point sees every surface element dA with
// cos cos' / d^2 = 1 / (4 R^2), so the irradiance any distribution of outgoing radiance
// L(y) produces is the same everywhere: pi times its mean over the sphere. The point
// light's irradiance is uniform too, E0 = I / R^2, so the outgoing radiance is uniform,
// L = rho / pi (E0 + pi L), that is L = rho I / (pi R^2 (1 - rho)), every bounce of the
// series 1 + rho + rho^2 + ... included.
std::string sphere_furnace(double rho, double intensity) {
    return fmt::format(R"(
image: {{width: 24, height: 24}}
camera: {{position: [0.2, -0.1, 0.3], look_at: [0, 0, -1], up: [0, 1, 0], fov: 100}}
materials: {{wall: {{type: diffuse, albedo: {}}}}}
shapes:
  - {{type: sphere, center: [0, 0, 0], radius: 1, material: wall}}
lights:
  - {{type: point, position: [0, 0, 0], intensity: {}}}
mode: reference
sampling: {{spp: 64}}
)",
                       rho, intensity);
}

TEST(Reference, SphereFurnaceConvergesToTheWholeSeries) {
    const double intensity = 3;
    for (double rho : {0.5, 0.8}) {
        RenderResult r = render_yaml(sphere_furnace(rho, intensity));
        const double expected = rho * intensity / (APM_PI * (1 - rho));
        RegionMean m = region_mean(r.frame, 0, 0, 24, 24);
        for (int c = 0; c < 3; ++c) {
            // 3 sigma, plus 1e-4 for the rays' robust origin offsets off the walls
            // (shadow rays are shorter by it: a relative 2 eps / R) and single precision.
            EXPECT_NEAR(m.mean[c], expected, 3 * m.sigma[c] + 1e-4 * expected)
                << "rho " << rho << " channel " << c << " sigma " << m.sigma[c];
            EXPECT_LT(m.sigma[c], 0.01 * expected);  // the test resolves a 1% bias
        }
        // A truncated series is told apart: two bounces miss rho^2 of it.
        RenderResult cut =
            render_yaml(sphere_furnace(rho, intensity), {{"sampling.max_depth", "2"}});
        RegionMean t = region_mean(cut.frame, 0, 0, 24, 24);
        EXPECT_NEAR(t.mean[0], expected * (1 - rho * rho), 3 * t.sigma[0] + 1e-4);
        // One bounce is the point light alone: next-event estimation is exact, every
        // path returns rho I / (pi R^2) (to the offset above) and the variance is 0.
        RenderResult one =
            render_yaml(sphere_furnace(rho, intensity), {{"sampling.max_depth", "1"}});
        for (size_t i = 0; i < one.frame.beauty.size(); ++i) {
            ASSERT_NEAR(one.frame.beauty[i], rho * intensity / APM_PI, 1e-4);
            ASSERT_LT(one.frame.variance[i], 1e-10);
        }
    }
}

// ---- 2. Direct light from a rectangle onto a floor, by closed form ----
// Nothing but a floor under a downward-facing light (which absorbs): no interreflection.
std::string floor_under_light(const std::string& material) {
    return fmt::format(R"(
image: {{width: 12, height: 12}}
camera: {{position: [0.1, 0.9, 0.05], look_at: [0.1, 0, 0.05], up: [0, 0, -1], fov: 70}}
materials: {{floor: {}}}
shapes:
  - {{type: quad, corner: [-5, 0, -5], edge1: [0, 0, 10], edge2: [10, 0, 0], material: floor}}
lights:
  - {{type: area, corner: [-1.5, 1, -1.2], edge1: [3, 0, 0], edge2: [0, 0, 2.4], radiance: 5}}
mode: reference
sampling: {{spp: 4096}}
)",
                       material);
}

using D3 = std::array<double, 3>;
D3 sub(D3 a, D3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(D3 a, D3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
D3 cross(D3 a, D3 b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]};
}
D3 unit(D3 a) {
    const double l = std::sqrt(dot(a, a));
    return {a[0] / l, a[1] / l, a[2] / l};
}

const D3 kLightCorner = {-1.5, 1, -1.2}, kLightE1 = {3, 0, 0}, kLightE2 = {0, 0, 2.4};
constexpr double kLe = 5;
const D3 kUp = {0, 1, 0};

// Lambert's contour formula: the form factor from a point x with normal n (the whole
// polygon above its horizon) to the polygon, 1/(2 pi) sum_i beta_i cos gamma_i.
double polygon_form_factor(D3 x) {
    const D3 c = kLightCorner, a = {c[0] + kLightE1[0], c[1], c[2]},
             b = {a[0], a[1], a[2] + kLightE2[2]}, d = {c[0], c[1], c[2] + kLightE2[2]};
    const std::array<D3, 4> v = {unit(sub(c, x)), unit(sub(a, x)), unit(sub(b, x)),
                                 unit(sub(d, x))};
    double sum = 0;
    for (int i = 0; i < 4; ++i) {
        const D3 g = cross(v[i], v[(i + 1) % 4]);
        const double beta = std::atan2(std::sqrt(dot(g, g)), dot(v[i], v[(i + 1) % 4]));
        sum += beta * dot(kUp, unit(g));
    }
    return std::abs(sum) / (2 * APM_PI);
}

// The Phong BRDF of kernels_cl/include/apm/material.h (Material_Brdf) in double.
struct Phong {
    double kd, ks, e;
    double operator()(D3 wo, D3 wi) const {
        const D3 r = {-wi[0], wi[1], -wi[2]};  // -wi reflected about the floor's +y
        const double c = dot(r, wo);
        return kd / APM_PI + (c > 0 ? ks * (e + 2) / (2 * APM_PI) * std::pow(c, e) : 0);
    }
};

// Reflected radiance towards wo by midpoint quadrature over the light.
double quadrature(D3 x, D3 wo, const Phong& f, int n = 96) {
    const double area = kLightE1[0] * kLightE2[2];
    double sum = 0;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const D3 p = {kLightCorner[0] + kLightE1[0] * (i + 0.5) / n, kLightCorner[1],
                          kLightCorner[2] + kLightE2[2] * (j + 0.5) / n};
            const D3 to = sub(p, x);
            const double d2 = dot(to, to);
            const D3 wi = unit(to);
            sum += f(wo, wi) * wi[1] * wi[1] / d2;  // cos_x = cos_l = wi.y
        }
    return sum * kLe * area / (double(n) * n);
}

// The expected pixel value: the radiance averaged over the pixel's footprint (paths
// are jittered uniformly over it).
template <class Radiance>
double pixel_expectation(const abi::Camera& cam, int px, int py, Radiance radiance) {
    const int s = 4;
    double sum = 0;
    const D3 o = {cam.origin.x, cam.origin.y, cam.origin.z};
    for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
            const Vec3 d =
                camera_direction(cam, px + (i + 0.5f) / s, py + (j + 0.5f) / s);
            const double t = -o[1] / d.y;
            const D3 x = {o[0] + t * d.x, 0, o[2] + t * d.z};
            sum += radiance(x, D3{-d.x, -d.y, -d.z});
        }
    return sum / (s * s);
}

TEST(Reference, DirectLightMatchesTheClosedForms) {
    const Scene scene = load_scene_from_string(floor_under_light("{type: diffuse}"), "x");
    const abi::Camera cam = compile_scene(scene).camera;
    const std::array<std::array<int, 2>, 5> pixels = {
        {{0, 0}, {11, 0}, {5, 6}, {0, 11}, {11, 11}}};
    // The quadrature agrees with Lambert's closed form for a diffuse BRDF.
    const D3 probe = {0.3, 0, 0.4};
    EXPECT_NEAR(quadrature(probe, kUp, {0.7, 0, 1}),
                0.7 * kLe * polygon_form_factor(probe), 1e-4);

    // Diffuse: L = rho Le F (E = pi Le F and L = rho E / pi).
    RenderResult diffuse = render_yaml(floor_under_light("{type: diffuse, albedo: 0.7}"));
    // Phong: the light's image in the glossy lobe is in view; BSDF sampling, light
    // sampling and their MIS weights must agree with the BRDF for this to hold. The
    // light is large, so that BSDF sampling carries most of the highlight.
    const Phong phong{0.3, 0.5, 10};
    RenderResult glossy =
        render_yaml(floor_under_light("{type: phong, kd: 0.3, ks: 0.5, exponent: 10}"));
    for (auto [px, py] : pixels) {
        const size_t i = (size_t(py) * 12 + px) * 3;
        const double want_d = pixel_expectation(
            cam, px, py, [](D3 x, D3) { return 0.7 * kLe * polygon_form_factor(x); });
        EXPECT_NEAR(diffuse.frame.beauty[i], want_d,
                    3 * std::sqrt(diffuse.frame.variance[i]))
            << "diffuse pixel " << px << "," << py;
        const double want_g = pixel_expectation(
            cam, px, py, [&](D3 x, D3 wo) { return quadrature(x, wo, phong, 64); });
        EXPECT_NEAR(glossy.frame.beauty[i], want_g,
                    3 * std::sqrt(glossy.frame.variance[i]))
            << "phong pixel " << px << "," << py;
        // Precise enough to mean something: sigma below 1.5% of the value.
        EXPECT_LT(std::sqrt(glossy.frame.variance[i]), 0.015 * want_g);
    }
}

// ---- 3. Determinism ----
TEST(Reference, SameSeedSameImageForAnyThreadCount) {
    const std::string yaml = sphere_furnace(0.5, 3);
    const std::vector<Override> small = {{"sampling.spp", "4"}};
    RenderResult a = render_yaml(yaml, small, 1), b = render_yaml(yaml, small, 2),
                 c = render_yaml(yaml, small, 1);
    EXPECT_EQ(a.frame.beauty, b.frame.beauty);
    EXPECT_EQ(a.frame.variance, b.frame.variance);
    EXPECT_EQ(a.frame.beauty, c.frame.beauty);
    EXPECT_EQ(a.stats["rays"], b.stats["rays"]);
    RenderResult other = render_yaml(yaml, {{"sampling.spp", "4"}, {"seed", "2"}}, 1);
    EXPECT_NE(a.frame.beauty, other.frame.beauty);
}

// ---- 4. The variance layer ----
TEST(Reference, VarianceLayerIsTheVarianceOfThePixelMean) {
    const std::string yaml = sphere_furnace(0.8, 3);
    const double v16 =
        layer_mean(render_yaml(yaml, {{"sampling.spp", "16"}}).frame.variance);
    const double v32 =
        layer_mean(render_yaml(yaml, {{"sampling.spp", "32"}}).frame.variance);
    EXPECT_NEAR(v32 / v16, 0.5, 0.1);

    // Across independent seeds, the pixel means scatter by what the layer says.
    const int seeds = 8;
    std::vector<std::vector<float>> means;
    double layer = 0;
    for (int s = 1; s <= seeds; ++s) {
        RenderResult r =
            render_yaml(yaml, {{"sampling.spp", "16"}, {"seed", fmt::format("{}", s)}});
        means.push_back(r.frame.beauty);
        layer += layer_mean(r.frame.variance) / seeds;
    }
    double scatter = 0;
    const size_t n = means[0].size();
    for (size_t i = 0; i < n; ++i) {
        double mu = 0, m2 = 0;
        for (const auto& m : means) mu += m[i] / seeds;
        for (const auto& m : means) m2 += (m[i] - mu) * (m[i] - mu);
        scatter += m2 / (seeds - 1) / double(n);
    }
    EXPECT_NEAR(scatter / layer, 1.0, 0.2);
}

// ---- 5. The photon mapper agrees on the Cornell room's walls ----
TEST(Reference, CornellWallsAgreeWithConventionalPhotonMapping) {
    const std::vector<Override> size = {{"image.width", "60"}, {"image.height", "90"}};
    Scene ref_scene =
        load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml",
                   {size[0], size[1], {"mode", "reference"}, {"sampling.spp", "64"}});
    Scene pm_scene = load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml",
                                {size[0], size[1], {"mode", "conventional"}});
    ClContext cl;
    RenderResult ref = render(ref_scene, cl), pm = render(pm_scene, cl);
    EXPECT_EQ(ref.stats["mode"], "reference");
    EXPECT_EQ(ref.stats["plan"]["integrator"], "reference");
    EXPECT_GT(ref.stats["rays"]["shadow"].get<long long>(), 0);
    // Rectangles of the 60 x 90 image (x0, y0, x1, y1) on the left (red), right (green)
    // and back walls, away from their edges and from the spheres.
    const std::array<std::array<int, 4>, 4> walls = {
        {{1, 15, 7, 50}, {53, 15, 59, 50}, {18, 8, 42, 30}, {18, 35, 42, 50}}};
    for (const auto& w : walls) {
        RegionMean a = region_mean(ref.frame, w[0], w[1], w[2], w[3]);
        RegionMean b = region_mean(pm.frame, w[0], w[1], w[2], w[3]);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(a.mean[c] / b.mean[c], 1.0, 0.05)
                << "region " << w[0] << "," << w[1] << " channel " << c;
    }
    // Only beauty and variance are the path tracer's; the photon-mapping layers are 0,
    // and the photon mapper has no variance layer.
    for (const auto* layer :
         {&ref.frame.direct, &ref.frame.caustic, &ref.frame.indirect,
          &ref.frame.refine_aa, &ref.frame.photon_density, &pm.frame.variance})
        EXPECT_EQ(layer_mean(*layer), 0.0);
    EXPECT_GT(layer_mean(ref.frame.variance), 0.0);
}

// ---- The plan ----
TEST(Reference, PlanWarnsAboutPhotonBudgetsAndReadsTheSamplingKeys) {
    Scene s =
        load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", {{"mode", "reference"},
                                                           {"photons.global", "1000"},
                                                           {"sampling.spp", "8"},
                                                           {"sampling.max_depth", "5"}});
    RenderPlan p = make_plan(s);
    EXPECT_EQ(p.integrator, IntegratorKind::Reference);
    EXPECT_EQ(p.path.spp, 8);
    EXPECT_EQ(p.path.max_depth, 5);
    EXPECT_EQ(p.emission.global, 0);
    ASSERT_EQ(p.warnings.size(), 1u);
    EXPECT_NE(p.warnings[0].find("photons.global is ignored in reference mode"),
              std::string::npos)
        << p.warnings[0];
    Scene conv = load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml",
                            {{"mode", "conventional"}, {"sampling.spp", "8"}});
    ASSERT_EQ(make_plan(conv).warnings.size(), 1u);
    EXPECT_NE(make_plan(conv).warnings[0].find("sampling.spp is ignored"),
              std::string::npos);
}

}  // namespace
}  // namespace apm
