// The weak case of adaptive emission (docs/METHOD.md §8): the stop rule, the refinement
// budget and the sub-gather-radius caustic targets. Whatever they leave unsplit, the
// emitted power stays the light's power exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>
#include <tuple>

#include "engine/cl/device_scene.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"
#include "tests/support/render.h"

namespace apm {
namespace {

using namespace apm::test;

PhotonTraceResult trace(const Scene& scene, const std::string& options = "",
                        EmissionLayout* layout = nullptr) {
    CompiledScene cs = compile_scene(scene);
    ClContext cl;
    DeviceScene dev(cl, cs.bvh.nodes, cs.prims, cs.materials, cs.lights, cs.camera);
    const RenderPlan plan = make_plan(scene);
    PhotonTracer tracer(cl, dev, cs.lights, cs.caustic_targets,
                        plan.kernel_options + options);
    return tracer.trace(plan.emission, scene.seed, {}, layout);
}

// The power of the photons stored at their first hit, per channel, in float64. In a
// closed room of diffuse surfaces every emitted photon is stored once at bounce 0 with
// the power it left the light with, so this is the emitted power.
std::array<double, 3> first_hit_power(const std::vector<abi::Photon>& photons) {
    std::array<double, 3> s{0, 0, 0};
    for (const auto& p : photons) {
        if ((p.info & APM_PHOTON_BOUNCE_MASK) != 0) continue;
        s[0] += p.power.x;
        s[1] += p.power.y;
        s[2] += p.power.z;
    }
    return s;
}

void expect_power(const std::array<double, 3>& got, double want) {
    for (double c : got) EXPECT_NEAR(c, want, 1e-5 * want);
}

// A closed diffuse room, 2 x 2 x 2, lit by a 0.5 x 0.5 area light of radiance 10 under
// its ceiling (power pi A L), its floor covered by n x n diffuse spheres of radius r.
std::string tiny_spheres(int n, double r) {
    std::string s = R"(
materials: {white: {type: diffuse, albedo: 0.6}}
shapes:
  - {type: quad, corner: [-1, 0, -1], edge1: [0, 0, 2], edge2: [2, 0, 0], material: white}
  - {type: quad, corner: [-1, 2, -1], edge1: [2, 0, 0], edge2: [0, 0, 2], material: white}
  - {type: quad, corner: [-1, 0, -1], edge1: [2, 0, 0], edge2: [0, 2, 0], material: white}
  - {type: quad, corner: [-1, 0, 1], edge1: [0, 2, 0], edge2: [2, 0, 0], material: white}
  - {type: quad, corner: [-1, 0, -1], edge1: [0, 2, 0], edge2: [0, 0, 2], material: white}
  - {type: quad, corner: [1, 0, -1], edge1: [0, 0, 2], edge2: [0, 2, 0], material: white}
)";
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            s += "  - {type: sphere, center: [" +
                 std::to_string(-0.9 + 1.8 * (i + 0.5) / n) + ", " + std::to_string(r) +
                 ", " + std::to_string(-0.9 + 1.8 * (j + 0.5) / n) +
                 "], radius: " + std::to_string(r) + ", material: white}\n";
    s += R"(lights:
  - {type: area, center: [0, 1.999, 0], edge1: [0.5, 0, 0], edge2: [0, 0, 0.5], radiance: 10}
photons: {caustic: 0, global: 100000, max_radius: 0.05}
mode: adaptive
)";
    return s;
}
const double kTinySpheresPower = M_PI * 0.25 * 10;

int corners(const abi::PhotonCell& c) {
    return int((c.flags & APM_CELL_CORNERS_MASK) >> APM_CELL_CORNERS_SHIFT);
}

// Many tiny spheres, where groups of children keep disagreeing: the stop rule fires, and
// the photons still carry exactly the light's power.
TEST(WeakCase, StopKeepsEmittedPowerExact) {
    Scene scene = load_scene_from_string(tiny_spheres(40, 0.02), "tiny.yaml",
                                         {{"adaptive.global", "4000"},
                                          {"adaptive.global_budget", "100"},
                                          {"adaptive.stop_levels", "1"}});
    PhotonTraceResult r = trace(scene);
    std::printf("stopped %lld of %lld refined, %lld emitted, %zu photons\n",
                r.global_stats.stopped_cells,
                r.global_stats.refined_cells + r.global_stats.stopped_cells,
                r.global_stats.emitted, r.global.size());
    ASSERT_GT(r.global_stats.stopped_cells, 20);
    EXPECT_FALSE(r.global_stats.budget_reached);
    expect_power(first_hit_power(r.global), kTinySpheresPower);
    // The uniform emission's total, the same sum over other cells.
    Scene conv =
        load_scene_from_string(tiny_spheres(40, 0.02), "tiny.yaml",
                               {{"mode", "conventional"}, {"photons.global", "4000"}});
    expect_power(first_hit_power(trace(conv).global), kTinySpheresPower);
}

// Every corner disagrees at every level (a kernel switch for this test): the cells whose
// children disagree stop_levels levels in a row are traced whole, so every leaf lies at
// depth stop_levels - 1, or at max_depth where that comes first.
TEST(WeakCase, AlwaysDisagreeingCellsStopAtTheConfiguredLevel) {
    const int coarse = 60;
    for (auto [levels, max_depth] : {std::pair{1, 3}, {2, 3}, {3, 4}, {3, 2}, {0, 2}}) {
        Scene scene =
            load_scene_from_string(tiny_spheres(2, 0.1), "box.yaml",
                                   {{"adaptive.global", std::to_string(coarse)},
                                    {"adaptive.global_budget", "100"},
                                    {"adaptive.max_depth", std::to_string(max_depth)},
                                    {"adaptive.stop_levels", std::to_string(levels)}});
        EmissionLayout layout;
        PhotonTraceResult r = trace(scene, " -DPARAM_PHOTON_ALWAYS_DISAGREE", &layout);
        const bool stops = levels > 0 && levels - 1 < max_depth;
        const int leaf_depth = stops ? levels - 1 : max_depth;
        SCOPED_TRACE("stop_levels " + std::to_string(levels) + ", max_depth " +
                     std::to_string(max_depth));
        ASSERT_EQ(layout.batches.size(), 1u);
        const auto& leaves = layout.batches[0].leaves;
        long long want = coarse;
        for (int d = 0; d < leaf_depth; ++d) want *= 4;
        EXPECT_EQ(static_cast<long long>(leaves.size()), want);
        for (const auto& c : leaves) ASSERT_EQ(c.depth, leaf_depth);
        EXPECT_EQ(r.global_stats.stopped_cells, stops ? want : 0);
        EXPECT_EQ(r.global_stats.refined_cells, (want - coarse) / 3);
        for (const auto& rc : r.refined) EXPECT_LT(rc.cell.depth, leaf_depth);
        expect_power(first_hit_power(r.global), kTinySpheresPower);
    }
}

// Budgets smaller than the first level's demand: the children stay within each, the
// cells split are those with the most disagreeing corners, and the power is exact.
TEST(WeakCase, BudgetCapsTheRefinedCells) {
    for (const char* multiple : {"0.01", "0.02", "0.03"}) {
        SCOPED_TRACE(multiple);
        const long long budget = std::llround(std::stod(multiple) * 100000);
        Scene scene = load_scene_from_string(tiny_spheres(40, 0.02), "tiny.yaml",
                                             {{"adaptive.global", "4000"},
                                              {"adaptive.global_budget", multiple},
                                              {"adaptive.stop_levels", "0"}});
        EmissionLayout layout;
        PhotonTraceResult r = trace(scene, "", &layout);
        const MapStats& g = r.global_stats;
        EXPECT_TRUE(g.budget_reached);
        EXPECT_FALSE(g.cap_reached);
        EXPECT_LE(g.refined_paths, budget);
        EXPECT_GT(g.refined_paths, budget - 4);
        // Depth-0 cells left unsplit by the budget still carry the kernel's corner count.
        std::array<int, 5> split{}, left{};
        for (const auto& rc : r.refined)
            if (rc.cell.depth == 0) ++split[corners(rc.cell)];
        for (const auto& c : layout.batches[0].leaves)
            if (c.depth == 0) ++left[corners(c)];
        std::printf(
            "budget %lld: level-0 cells split, by corners 1-4: %d %d %d %d; left: %d %d "
            "%d "
            "%d\n",
            budget, split[1], split[2], split[3], split[4], left[1], left[2], left[3],
            left[4]);
        int least_split = 5, most_left = 0;
        for (int k = 1; k <= 4; ++k) {
            if (split[k] && least_split == 5) least_split = k;
            if (left[k]) most_left = k;
        }
        ASSERT_GT(most_left, 0) << "the budget did not bind at level 0";
        EXPECT_GE(least_split, most_left);
        expect_power(first_hit_power(r.global), kTinySpheresPower);
    }
}

// Cornell under the defaults refines exactly the cells it refines without budgets (they
// do not bind there, and its specular spheres are larger than the gather radius), so
// its image is unchanged; the stop rule, off by default, trims only a few percent.
TEST(WeakCase, CornellStillRefinesItsEdges) {
    auto refined = [](const std::vector<Override>& sets) {
        PhotonTraceResult r = trace(load_scene("scenes/cornell.yaml", sets));
        // Path ids move after a stop, so cells are compared by where they are.
        std::array<std::multiset<std::tuple<int, float, float>>, 2> s;
        for (const auto& rc : r.refined)
            s[rc.map == APM_MAP_CAUSTIC].insert({rc.cell.depth, rc.cell.u0, rc.cell.v0});
        EXPECT_FALSE(r.global_stats.budget_reached);
        EXPECT_FALSE(r.caustic_stats.budget_reached);
        return s;
    };
    const auto def = refined({});
    const auto unlimited =
        refined({{"adaptive.caustic_budget", "100"}, {"adaptive.global_budget", "100"}});
    const auto stopped = refined({{"adaptive.stop_levels", "2"}});
    std::printf(
        "refined global / caustic: defaults %zu / %zu, no budgets %zu / %zu, "
        "stop_levels 2 %zu / %zu\n",
        def[0].size(), def[1].size(), unlimited[0].size(), unlimited[1].size(),
        stopped[0].size(), stopped[1].size());
    EXPECT_GT(def[0].size(), 10000u);
    EXPECT_GT(def[1].size(), 10000u);
    EXPECT_EQ(def[0], unlimited[0]);
    EXPECT_EQ(def[1], unlimited[1]);
    // Measured: 14,233 of 14,328 global cells, 13,635 of 13,924 caustic.
    EXPECT_GT(double(stopped[0].size()), 0.98 * def[0].size());
    EXPECT_GT(double(stopped[1].size()), 0.95 * def[1].size());
    EXPECT_TRUE(std::includes(def[0].begin(), def[0].end(), stopped[0].begin(),
                              stopped[0].end()));
}

// The weak case under the default budgets: the global children stay within 0.15 x
// photons.global (here 15,000), and the tiny specular spheres (smaller than the gather
// radius) get no caustic refinement.
TEST(WeakCase, ManySpheresStaysWithinTheBudget) {
    Scene scene = load_scene("scenes/many_spheres.yaml", {{"adaptive.global", "20000"},
                                                          {"photons.global", "100000"}});
    PhotonTraceResult r = trace(scene);
    std::printf("global %lld children, %lld refined; caustic %lld refined\n",
                r.global_stats.refined_paths, r.global_stats.refined_cells,
                r.caustic_stats.refined_cells);
    EXPECT_TRUE(r.global_stats.budget_reached);
    EXPECT_LE(r.global_stats.refined_paths, 15000);
    EXPECT_GT(r.global_stats.refined_cells, 0);
    EXPECT_EQ(r.caustic_stats.refined_cells, 0);
}

}  // namespace
}  // namespace apm
