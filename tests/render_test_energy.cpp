// Photon power bookkeeping, checked against analytic expectations.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "engine/cl/device_scene.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"

namespace apm {
namespace {

// A closed 2 x 2 x 2 box of one diffuse albedo with a point light inside: every photon
// hits a wall first, and Russian roulette at albedo rho stores on average
// sum_k rho^k = 1 / (1 - rho) photons per emitted photon, each carrying its emitted
// power.
std::string furnace(double albedo, const char* light) {
    return fmt::format(R"(
materials: {{wall: {{type: diffuse, albedo: {}}}}}
shapes:
  - {{type: box, min: [-1, -1, -1], max: [1, 1, 1], material: wall}}
  - {{type: sphere, center: [0.3, -0.5, 0.2], radius: 0.2, material: wall}}
lights:
  - {}
photons: {{global: 200000, caustic: 0, max_bounces: 64}}
mode: conventional
)",
                       albedo, light);
}

struct Traced {
    PhotonTraceResult result;
    Vec3 light_power;
};

Traced trace(const std::string& yaml) {
    Scene scene = load_scene_from_string(yaml, "furnace.yaml");
    CompiledScene cs = compile_scene(scene);
    ClContext cl;
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    PhotonTracer tracer(cl, dev, cs.lights, cs.caustic_targets);
    Traced t{tracer.trace(make_plan(scene).emission, scene.seed), {}};
    for (const auto& l : cs.lights) t.light_power = t.light_power + light_power(l);
    return t;
}

// absorb_max: an upper bound on the fraction of hits that land on the light itself
// (an area light is a surface that absorbs); 0 for a point light.
void check_furnace(const std::string& light, double rho, double absorb_max) {
    // Boxes are built from outward-facing quads; the photons hit their back faces,
    // which store like front faces (diffuse is two-sided).
    Traced t = trace(furnace(rho, light.c_str()));
    const auto& g = t.result.global_stats;
    ASSERT_EQ(g.emitted, 200000);
    double per_photon = double(g.stored) / double(g.emitted);
    // Geometric count with mean 1/(1-rho), variance rho/(1-rho)^2: 5 sigma.
    double sigma = std::sqrt(rho / ((1 - rho) * (1 - rho)) / g.emitted);
    std::printf("rho %.2f: stored per emitted %.4f, expected %.4f (sigma %.4f)\n", rho,
                per_photon, 1 / (1 - rho), sigma);
    double lowest = 1 / (1 - rho * (1 - absorb_max));
    EXPECT_GT(per_photon, lowest - 5 * sigma);
    EXPECT_LT(per_photon, 1 / (1 - rho) + 5 * sigma);

    // Power: first hits carry exactly the light's power; all hits 1/(1-rho) of it.
    double first = 0, all = 0;
    for (const auto& p : t.result.global) {
        double lum = luminance(Vec3(p.power.x, p.power.y, p.power.z));
        all += lum;
        if ((p.info & APM_PHOTON_BOUNCE_MASK) == 0) first += lum;
    }
    double phi = luminance(t.light_power);
    EXPECT_NEAR(first / phi, 1.0, 1e-4);
    EXPECT_NEAR(all / phi, per_photon, 1e-3 * per_photon);  // RR keeps grey power fixed
    EXPECT_NEAR(luminance(g.emitted_power) / phi, 1.0, 1e-6);
}

TEST(Energy, FurnacePointLight) {
    check_furnace("{type: point, position: [0, 0.5, 0], intensity: 3}", 0.5, 0.0);
}

TEST(Energy, FurnaceAreaLightHighAlbedo) {
    // Area light facing down inside the box, just under the lid; it covers 0.25 of the
    // box's 24 square units, so it receives (well) under twice that share of the hits.
    check_furnace(
        "{type: area, center: [0, 0.99, 0], edge1: [0.5, 0, 0], edge2: [0, 0, 0.5], "
        "radiance: 2}",
        0.8, 2 * 0.25 / 24);
}

TEST(Energy, CausticPhotonsOnlyAfterSpecularBounce) {
    Traced t = trace(R"(
materials:
  floor: {type: diffuse, albedo: 0.5}
  glass: {type: dielectric, ior: 1.5}
shapes:
  - {type: quad, corner: [-5, 0, 5], edge1: [10, 0, 0], edge2: [0, 0, -10], material: floor}
  - {type: sphere, center: [0, 1, 0], radius: 0.5, material: glass}
lights:
  - {type: point, position: [0, 3, 0], intensity: 10}
photons: {global: 1000, caustic: 20000}
mode: conventional
)");
    const auto& c = t.result.caustic_stats;
    EXPECT_EQ(c.emitted, 20000);
    ASSERT_GT(c.stored, 15000);  // most photons aimed at the glass reach the floor
    double power = 0;
    for (const auto& p : t.result.caustic) {
        EXPECT_TRUE(p.info & APM_PHOTON_SPECULAR_BEFORE);
        EXPECT_FALSE(p.info & APM_PHOTON_DIFFUSE_BEFORE);
        EXPECT_NEAR(p.position.y, 0.0f, 1e-3f);
        power += luminance(Vec3(p.power.x, p.power.y, p.power.z));
    }
    // The flux into the sphere's cone is I * 2 pi (1 - cos theta_max); glass passes
    // all of it on (tint 1), minus what reflects off at grazing angles and escapes
    // upwards: the stored power lies between 80 % and 100 % of it.
    double cos_max = std::sqrt(1 - 0.25 / 4.0);
    double cone = 10 * 2 * M_PI * (1 - cos_max);
    std::printf("caustic power stored %.4f of the cone's %.4f\n", power, cone);
    EXPECT_LT(power, cone * 1.0001);
    EXPECT_GT(power, cone * 0.8);
}

// Adaptive emission splits cells where the predicted classification disagrees; the
// children carry their parent's power between them, so the first hits of a closed box
// still carry exactly the light's power, however much was refined.
TEST(Energy, AdaptiveRefinementKeepsEmittedPowerExact) {
    for (const char* light :
         {"{type: point, position: [0, 0.5, 0], intensity: 3}",
          "{type: area, center: [0, 0.99, 0], edge1: [0.5, 0, 0], edge2: [0, 0, 0.5], "
          "radiance: 2}"}) {
        std::string yaml = furnace(0.5, light);
        yaml.replace(
            yaml.find("mode: conventional"), 18,
            "mode: adaptive\nadaptive: {global: 20000, caustic: 0, max_depth: 4}");
        Traced t = trace(yaml);
        const auto& g = t.result.global_stats;
        EXPECT_GT(g.refined_cells, 100) << "the sphere's silhouette must be refined";
        EXPECT_EQ(g.emitted, 20000 + 4 * g.refined_cells);
        double first = 0;
        int depth_max = 0;
        for (const auto& p : t.result.global) {
            if ((p.info & APM_PHOTON_BOUNCE_MASK) != 0) continue;
            first += luminance(Vec3(p.power.x, p.power.y, p.power.z));
            depth_max =
                std::max<int>(depth_max, (p.info >> APM_PHOTON_DEPTH_SHIFT) & 0xff);
        }
        std::printf(
            "refined %lld cells, deepest %d, first-hit power / light power %.6f\n",
            g.refined_cells, depth_max, first / luminance(t.light_power));
        EXPECT_EQ(depth_max, 4);
        EXPECT_NEAR(first / luminance(t.light_power), 1.0, 1e-4);
    }
}

TEST(Budget, StratifyAndSplitAreExact) {
    for (int n : {1, 7, 5000, 25000, 100000, 500000, 499979}) {
        int a, b;
        stratify(n, a, b);
        EXPECT_EQ(a * b, n);
        EXPECT_LE(a, b);
    }
    std::vector<int> s = split_budget(10, {1, 1, 1});
    EXPECT_EQ(s[0] + s[1] + s[2], 10);
    EXPECT_EQ(split_budget(100, {3, 1}), (std::vector<int>{75, 25}));
}

}  // namespace
}  // namespace apm
