// Step 1's adaptive emission against independent truth: refined cells against the
// cells whose corners really see different objects (float64 brute force), and the
// power reaching each surface against conventional emission.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine/cl/device_scene.h"
#include "engine/photon/photon_map.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"
#include "tests/geometry64.h"
#include "tests/support/render.h"

namespace apm {
namespace {

using namespace apm::test;

PhotonTraceResult trace(const Scene& scene) {
    CompiledScene cs = compile_scene(scene);
    ClContext cl;
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    const RenderPlan plan = make_plan(scene);
    PhotonTracer tracer(cl, dev, cs.lights, cs.caustic_targets, plan.kernel_options);
    return tracer.trace(plan.emission, scene.seed);
}

// A point light over a floor, a sphere and a small quad: seen from the light, the
// silhouettes of the sphere and the quad and the floor's outline are the edges.
const char* kEdges = R"(
materials: {floor: {type: diffuse, albedo: 0.5}, grey: {type: diffuse, albedo: 0.5}}
shapes:
  - {type: quad, corner: [-4, 0, 4], edge1: [8, 0, 0], edge2: [0, 0, -8], material: floor}
  - {type: sphere, center: [0.8, 0.6, 0.2], radius: 0.4, material: grey}
  - {type: quad, corner: [-1.2, 1.0, -0.3], edge1: [0.6, 0, 0], edge2: [0, 0, 0.6], material: grey}
lights:
  - {type: point, position: [0, 3, 0], intensity: 5}
adaptive: {global: 40000, caustic: 0, max_depth: 1}
mode: adaptive
)";

// The direction of point-light cell-domain point (s1, s2): math.h's
// Sample_UniformSphere, restated in float64.
V sphere_dir(double s1, double s2) {
    double z = 1 - 2 * s1, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * M_PI * s2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}

void check_edges(int order) {
    Scene scene = load_scene_from_string(kEdges, "edges.yaml",
                                         {{"adaptive.order", std::to_string(order)}});
    PhotonTraceResult r = trace(scene);
    int gx, gy;
    stratify(scene.adaptive.global, gx, gy);
    std::set<std::pair<int, int>> refined;
    for (const auto& rc : r.refined)
        if (rc.cell.depth == 0)
            refined.insert(
                {int(std::lround(rc.cell.u0 * gx)), int(std::lround(rc.cell.v0 * gy))});
    const V o = v(scene.point_lights[0].position);
    int straddle = 0, found = 0;
    for (int cy = 0; cy < gy; ++cy) {
        for (int cx = 0; cx < gx; ++cx) {
            int first =
                cast(scene, o, sphere_dir(double(cx) / gx, double(cy) / gy)).object;
            bool edge = false;
            for (int c = 1; c < 4; ++c) {
                V d = sphere_dir(double(cx + (c & 1)) / gx, double(cy + (c >> 1)) / gy);
                edge |= cast(scene, o, d).object != first;
            }
            straddle += edge;
            found += edge && refined.count({cx, cy});
        }
    }
    double recall = double(found) / straddle, precision = double(found) / refined.size();
    std::printf(
        "order %d: %d of %d coarse cells straddle an edge; %zu refined; recall %.3f, "
        "precision %.3f\n",
        order, straddle, gx * gy, refined.size(), recall, precision);
    ASSERT_GT(straddle, 200);
    EXPECT_GT(recall, 0.9);
    EXPECT_GT(precision, 0.5);
}

TEST(AdaptivePhotons, RefinedCellsAreTheCellsThatStraddleEdgesFirstOrder) {
    check_edges(1);
}
TEST(AdaptivePhotons, RefinedCellsAreTheCellsThatStraddleEdgesSecondOrder) {
    check_edges(2);
}

// Float64 refraction (Snell), written independently of the kernels: d unit, n facing
// against d, eta = n_from / n_to. False at total internal reflection.
bool refract64(V d, V n, double eta, V& t) {
    double ci = -dot(n, d), k = 1 - eta * eta * (1 - ci * ci);
    if (k < 0) return false;
    t = add(mul(d, eta), mul(n, eta * ci - std::sqrt(k)));
    return true;
}

// The edge of a focused caustic is a fold of the map from emission direction to floor
// point, where its Jacobian changes sign: the caustic ring of a ball lens, and the
// point where the rays cross its axis. The classification does not change there, so
// only the fold prediction (order 2: the Jacobian at the corners from the Hessian) can
// refine those cells. The ball of scenes/caustics.yaml, 0.2 lower, so that the floor
// lies between the marginal and the paraxial focus and cuts the caustic surface.
// Truth in float64: the ball is symmetric about the light's axis, so the floor point of
// direction (s1, s2) of the cone is a signed radius rho(s1) along phi = 2 pi s2, and the
// Jacobian's sign is that of rho * rho'; a grid row of cells folds where rho or rho'
// changes sign inside it.
const char* kLens = R"(
materials: {floor: {type: diffuse, albedo: 0.7}, glass: {type: dielectric, ior: 1.5}}
shapes:
  - {type: quad, corner: [-3, 0, -3], edge1: [0, 0, 6], edge2: [6, 0, 0], material: floor}
  - {type: sphere, center: [0, 1.0, 0], radius: 0.5, material: glass}
lights:
  - {type: point, position: [0, 3.0, 0], intensity: 20}
adaptive: {order: 2, caustic: 3000, global: 0, max_depth: 1}
mode: adaptive
)";

TEST(AdaptivePhotons, CausticFoldsAreRefinedAtSecondOrder) {
    Scene scene = load_scene_from_string(kLens, "lens.yaml");
    PhotonTraceResult r = trace(scene);
    const Sphere& ball = scene.spheres.at(0);
    const V light = v(scene.point_lights.at(0).position), c = v(ball.center);
    const double radius = ball.radius, ior = scene.materials.at(1).ior;
    const double d2 = dot(sub(c, light), sub(c, light));
    const double cos_max = std::sqrt(1 - radius * radius / d2);
    // The cone axis is -y here; Onb_Build(-y) gives t = +x, so phi = 0 is +x.
    ASSERT_NEAR(light[0] - c[0], 0, 1e-9);
    ASSERT_NEAR(light[2] - c[2], 0, 1e-9);
    auto rho = [&](double s1) -> double {
        double cos_t = 1 - s1 * (1 - cos_max), sin_t = std::sqrt(1 - cos_t * cos_t);
        V d = {sin_t, -cos_t, 0};
        V o = light;
        for (int pass = 0; pass < 2; ++pass) {  // into the ball, then out of it
            V oc = sub(o, c);
            double b = dot(oc, d), cc = dot(oc, oc) - radius * radius;
            double disc = b * b - cc;
            if (disc < 0) return NAN;
            double t = pass == 0 ? -b - std::sqrt(disc) : -b + std::sqrt(disc);
            o = add(o, mul(d, t));
            V n = norm(sub(o, c));
            if (pass == 1) n = mul(n, -1);
            if (!refract64(d, n, pass == 0 ? 1 / ior : ior, d)) return NAN;
        }
        if (d[1] >= 0) return NAN;
        return o[0] - d[0] * o[1] / d[1];  // the floor is y = 0
    };
    int gx, gy;
    stratify(scene.adaptive.caustic, gx, gy);  // one light, one target: the whole grid
    const int sub_samples = 64;
    std::vector<bool> fold_row(gx, false);
    for (int cx = 0; cx < gx; ++cx) {
        double prev_r = NAN, prev_dr = NAN;
        for (int k = 0; k <= sub_samples; ++k) {
            const double h = 1e-7;
            double s1 = std::clamp((cx + double(k) / sub_samples) / gx, h, 1 - h);
            double r0 = rho(s1), dr = rho(s1 + h) - rho(s1 - h);
            if (std::isnan(r0) || std::isnan(dr)) continue;
            if (!std::isnan(prev_r) &&
                ((r0 > 0) != (prev_r > 0) || (dr > 0) != (prev_dr > 0)))
                fold_row[cx] = true;
            prev_r = r0, prev_dr = dr;
        }
    }
    std::vector<int> refined_row(gx, 0);
    for (const auto& rc : r.refined)
        if (rc.map == APM_MAP_CAUSTIC && rc.cell.depth == 0)
            ++refined_row[int(std::lround(rc.cell.u0 * gx))];
    int true_cells = 0, found = 0, refined = 0, near_fold = 0;
    for (int cx = 0; cx < gx; ++cx) {
        bool near = fold_row[cx] || (cx > 0 && fold_row[cx - 1]) ||
                    (cx + 1 < gx && fold_row[cx + 1]);
        true_cells += fold_row[cx] ? gy : 0;
        found += fold_row[cx] ? refined_row[cx] : 0;
        refined += refined_row[cx];
        near_fold += near ? refined_row[cx] : 0;
        if (fold_row[cx] || refined_row[cx])
            std::printf("row %d (s1 %.3f-%.3f): fold %d, refined %d of %d\n", cx,
                        double(cx) / gx, double(cx + 1) / gx, int(fold_row[cx]),
                        refined_row[cx], gy);
    }
    double recall = double(found) / true_cells, precision = double(near_fold) / refined;
    std::printf(
        "fold rows: %d cells, %d refined (recall %.3f); %d refined in all, %.3f of "
        "them in or next to a fold row\n",
        true_cells, found, recall, refined, precision);
    // Measured: both fold rows refined whole (recall 1.000); the one false alarm is the
    // outermost row, where the cone grazes the ball and the Hessian's extrapolation to
    // the tangent corner predicts a sign change that is not there (precision 0.667).
    ASSERT_GT(true_cells, 0);
    EXPECT_GT(recall, 0.9);
    EXPECT_GT(precision, 0.5);
}

// First-hit power per surface orientation (the stored normal's dominant axis and sign,
// spheres apart), adaptive vs conventional: both are unbiased estimates of the same
// flux, so they agree within their Monte Carlo error.
void check_flux(const std::string& path) {
    auto bins = [](const PhotonTraceResult& r) {
        std::array<double, 7> b{};
        std::array<double, 7> b2{};
        for (const auto& p : r.global) {
            if ((p.info & APM_PHOTON_BOUNCE_MASK) != 0) continue;
            Vec3 n = decode_oct(p.normal_oct);
            int axis = std::fabs(n.x) > 0.999f   ? 0
                       : std::fabs(n.y) > 0.999f ? 1
                       : std::fabs(n.z) > 0.999f ? 2
                                                 : 3;
            int bin = axis == 3 ? 6 : 2 * axis + (n[axis] > 0);
            double w = luminance(Vec3(p.power.x, p.power.y, p.power.z));
            b[bin] += w;
            b2[bin] += w * w;
        }
        return std::make_pair(b, b2);
    };
    Scene conv = load_scene(path, {{"mode", "conventional"},
                                   {"photons.global", "100000"},
                                   {"photons.caustic", "0"}});
    Scene adap = load_scene(path, {{"mode", "adaptive"},
                                   {"adaptive.global", "20000"},
                                   {"adaptive.caustic", "0"},
                                   {"seed", "5"}});
    auto [c, c2] = bins(trace(conv));
    auto [a, a2] = bins(trace(adap));
    for (int k = 0; k < 7; ++k) {
        // Var of a sum of independent photon powers <= sum of squares.
        double sigma = std::sqrt(c2[k] + a2[k]);
        std::printf("%s bin %d: conventional %.4f, adaptive %.4f (sigma %.4f)\n",
                    path.c_str(), k, c[k], a[k], sigma);
        EXPECT_NEAR(a[k], c[k], 5 * sigma + 1e-9) << "bin " << k;
    }
}

TEST(AdaptivePhotons, FluxPerSurfaceMatchesConventionalCornell) {
    check_flux("scenes/cornell.yaml");
}
TEST(AdaptivePhotons, FluxPerSurfaceMatchesConventionalManySpheres) {
    check_flux("scenes/many_spheres.yaml");
}

}  // namespace
}  // namespace apm

#include "engine/render/renderer.h"

namespace apm {
namespace {

double caustic_relative_mse(const Frame& a, const Frame& r) {
    double s = 0;
    for (size_t i = 0; i < a.caustic.size(); ++i) {
        double d = a.caustic[i] - r.caustic[i];
        s += d * d / (double(r.caustic[i]) * r.caustic[i] + 0.01);
    }
    return s / a.caustic.size();
}

// A scene that isolates a caustic (scenes/caustics.yaml, caustic layer only): the
// adaptive caustic map at a coarse budget against a dense conventional reference, next
// to conventional maps with the coarse budget and with the same number of photons
// emitted (refinements included). Only the photon stage differs (AA and light stages
// off), and every render uses the same seed, so the eye and shading samples are common
// to all of them and the differences are the photon maps'. Splitting at edges alone
// leaves the adaptive map level with the conventional one (the edges are the ball's
// silhouette; the halo inside is what the gather resolves badly), so the claim is
// tested with the spread refinement on (adaptive.caustic_spread, the scene's 0.5).
TEST(AdaptivePhotons, CausticImageAgainstDenseReference) {
    const std::string path = "scenes/caustics.yaml";
    std::vector<Override> base = {{"photons.global", "0"},  {"adaptive.global", "0"},
                                  {"adaptive.aa", "false"}, {"adaptive.light", "false"},
                                  {"image.width", "80"},    {"image.height", "60"}};
    auto run = [&](const std::vector<Override>& extra) {
        return render_file(path, concat(base, extra));
    };
    RenderResult ref = run({{"mode", "conventional"}, {"photons.caustic", "300000"}});
    auto adaptive = [&](const char* spread) {
        return run({{"mode", "adaptive"},
                    {"adaptive.caustic", "3000"},
                    {"adaptive.caustic_spread", spread}});
    };
    auto conventional = [&](long long n) {
        return run({{"mode", "conventional"}, {"photons.caustic", std::to_string(n)}});
    };
    auto emitted = [](const RenderResult& r) {
        return r.stats["photons"]["caustic"]["emitted"].get<long long>();
    };
    RenderResult ad = adaptive("0.5");
    RenderResult edges_only = adaptive("0");
    RenderResult same = conventional(emitted(ad));
    RenderResult coarse = conventional(3000);
    double e_ad = caustic_relative_mse(ad.frame, ref.frame);
    double e_same = caustic_relative_mse(same.frame, ref.frame);
    double e_coarse = caustic_relative_mse(coarse.frame, ref.frame);
    double e_edges = caustic_relative_mse(edges_only.frame, ref.frame);
    std::printf(
        "caustic relMSE vs reference: adaptive (3000 coarse, %lld emitted, %lld cells "
        "refined for spread) %.5f; conventional same emitted %.5f; conventional 3000 "
        "%.5f; adaptive edges only (%lld emitted) %.5f\n",
        emitted(ad),
        ad.stats["photons"]["caustic"]["refined_for_spread"].get<long long>(), e_ad,
        e_same, e_coarse, emitted(edges_only), e_edges);
    EXPECT_GT(emitted(ad), 3000);
    EXPECT_GT(ad.stats["photons"]["caustic"]["refined_for_spread"].get<long long>(), 0);
    EXPECT_EQ(edges_only.stats["photons"]["caustic"]["refined_for_spread"], 0);
    // Measured: 0.00046 against 0.00106 at equal emission (0.00078-0.00149 over
    // coarse budgets of 2,800-3,200) and 0.00984 at 3,000.
    EXPECT_LT(e_ad, 0.8 * e_same);
    EXPECT_LT(e_ad, 0.5 * e_coarse);
}

// The spread refinement moves photons, not power: the caustic power stored per unit of
// light power agrees with a dense conventional map within Monte Carlo error.
TEST(AdaptivePhotons, SpreadRefinementKeepsTheCausticPower) {
    auto total = [](const std::vector<abi::Photon>& ps) {
        double s = 0, s2 = 0;
        for (const auto& p : ps) {
            double w = luminance(Vec3(p.power.x, p.power.y, p.power.z));
            s += w;
            s2 += w * w;
        }
        return std::make_pair(s, s2);
    };
    std::vector<Override> base = {{"photons.global", "0"}, {"adaptive.global", "0"}};
    auto with = [&](const std::vector<Override>& extra) {
        return load_scene("scenes/caustics.yaml", concat(base, extra));
    };
    PhotonTraceResult a = trace(with({{"mode", "adaptive"},
                                      {"adaptive.caustic", "3000"},
                                      {"adaptive.caustic_spread", "0.5"}}));
    PhotonTraceResult c =
        trace(with({{"mode", "conventional"}, {"photons.caustic", "100000"}}));
    auto [sa, sa2] = total(a.caustic);
    auto [sc, sc2] = total(c.caustic);
    double sigma = std::sqrt(sa2 + sc2);
    std::printf(
        "caustic power: adaptive %.4f (%zu photons, %lld refined for spread), "
        "conventional %.4f (%zu), sigma %.4f\n",
        sa, a.caustic.size(), a.caustic_stats.refined_for_spread, sc, c.caustic.size(),
        sigma);
    ASSERT_GT(a.caustic_stats.refined_for_spread, 100);
    EXPECT_NEAR(sa, sc, 5 * sigma);
}

}  // namespace
}  // namespace apm
