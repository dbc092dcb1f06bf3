// The resource plan (engine/render/resource_plan.h): the estimate's terms, the ETA's
// weighting, and the CLI's refusals before any work, the info lines and the
// adaptive.max_cells cap.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numeric>

#include "engine/output/layers.h"
#include "engine/render/render_plan.h"
#include "engine/render/resource_plan.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"
#include "tests/support/images.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;

namespace {

using apm::test::read_file;
using apm::test::TempDir;

apm::Scene cornell(const std::vector<apm::Override>& overrides = {}) {
    return apm::load_scene(APM_SOURCE_DIR "/scenes/cornell.yaml", overrides);
}

apm::ResourceEstimate estimate(const apm::Scene& s) {
    return apm::estimate_resources(apm::make_plan(s), s);
}

const apm::MemoryItem& item(const apm::ResourceEstimate& e, const std::string& name) {
    for (const auto& i : e.items)
        if (i.name == name) return i;
    throw std::runtime_error("no item " + name + " at the peak (" + e.peak_phase + ")");
}

// Every item of every phase, whichever is the peak: the largest image makes the
// image terms the peak, the largest budget the photon terms.
TEST(ResourcePlan, FrameIsChannelsTimesFourBytesTimesPixels) {
    const apm::ResourceEstimate e =
        estimate(cornell({{"image.width", "4000"}, {"image.height", "3000"}}));
    int channels = 0;
    for (const auto& l : apm::kFrameLayers) channels += l.channels;
    EXPECT_EQ(channels, 21);  // 5 RGB layers (variance included) and 6 single ones
    EXPECT_DOUBLE_EQ(item(e, "frame").bytes, double(channels) * 4 * 4000 * 3000);
    EXPECT_GE(e.bytes, 2 * item(e, "frame").bytes);  // the EXR's buffer beside it
    EXPECT_EQ(e.peak_phase, "output");
}

TEST(ResourcePlan, PhotonTermIsLinearInTheBudget) {
    auto global = [](const char* n) {
        return item(estimate(cornell({{"mode", "conventional"}, {"photons.global", n}})),
                    "global photons");
    };
    const apm::MemoryItem a = global("4000000"), b = global("8000000");
    EXPECT_GT(a.bytes, 4e6 * 32);  // at least one 32-byte record per path
    EXPECT_DOUBLE_EQ(b.bytes, 2 * a.bytes);
    EXPECT_NE(a.setting.find("photons.global = 4000000"), std::string::npos) << a.setting;
}

TEST(ResourcePlan, RefinementIsBoundedByMaxCells) {
    auto bound = [](const char* split, const char* cap) {
        return item(estimate(cornell({{"adaptive.global", "4000000"},
                                      {"adaptive.split", split},
                                      {"adaptive.max_cells", cap}})),
                    "global photons");
    };
    // 4^3 = 64 children per coarse cell in theory; 100000^2 per level: both capped.
    const apm::MemoryItem s2 = bound("2", "1000000"), huge = bound("100000", "1000000");
    const double per_path = huge.bound / (4e6 + 1e6);
    EXPECT_DOUBLE_EQ(s2.bound, huge.bound);
    EXPECT_DOUBLE_EQ(bound("100000", "2000000").bound, (4e6 + 2e6) * per_path);
    EXPECT_LE(huge.bytes, huge.bound);
    EXPECT_GT(huge.bytes, 4e6 * per_path);  // some refinement expected
}

TEST(ResourcePlan, RefusalNamesTheLargestSetting) {
    const apm::ResourceEstimate e =
        estimate(cornell({{"image.width", "16384"}, {"image.height", "16384"}}));
    const auto no = apm::memory_refusal(e, 1e9, false);
    ASSERT_TRUE(no);
    EXPECT_EQ(no->rfind("image.width x image.height = 16384 x 16384 needs ~", 0), 0u)
        << *no;
    EXPECT_NE(no->find("the 1.0 GB available"), std::string::npos) << *no;
    EXPECT_NE(no->find("lower image.width/height"), std::string::npos) << *no;
    EXPECT_FALSE(apm::memory_refusal(e, 2 * e.bound, true));
}

TEST(ResourcePlan, WorkFollowsTheSampling) {
    const apm::ResourceEstimate conv = estimate(cornell({{"mode", "conventional"}}));
    const apm::ResourceEstimate more =
        estimate(cornell({{"mode", "conventional"}, {"sampling.light_samples", "256"}}));
    // 300 x 450 pixels x 16 sub-samples start an eye ray each.
    EXPECT_GE(conv.work.eye_rays, 300.0 * 450 * 16);
    EXPECT_DOUBLE_EQ(more.work.shadow_rays, 4 * conv.work.shadow_rays);
    EXPECT_GT(more.work.eye_cost(), conv.work.eye_cost());
    EXPECT_LT(estimate(cornell()).work.shadow_rays, conv.work.shadow_rays);
}

TEST(ResourcePlan, WorkDoneWeighsStagesByTheirCost) {
    const std::vector<apm::StageCost> st = {
        {"photons", 1}, {"kd-trees", 0}, {"eye pass", 3}};
    EXPECT_DOUBLE_EQ(apm::work_done(st, "photons", 0.5), 0.125);
    EXPECT_DOUBLE_EQ(apm::work_done(st, "photons 2", 1.0), 0.25);  // a refinement level
    EXPECT_DOUBLE_EQ(apm::work_done(st, "kd-trees", 0.3), 0.25);
    EXPECT_DOUBLE_EQ(apm::work_done(st, "eye pass", 0.5), 0.625);
    EXPECT_DOUBLE_EQ(apm::work_done(st, "eye pass", 2.0), 1.0);
    EXPECT_EQ(apm::work_done(st, "output", 0.5), -1);
    EXPECT_EQ(apm::work_done({}, "photons", 0.5), -1);
}

TEST(ResourcePlan, RunawayWorkIsWarnedNamingItsSetting) {
    const apm::Scene conv = cornell({{"mode", "conventional"}});
    EXPECT_FALSE(apm::work_warning(estimate(conv), apm::make_plan(conv)));
    const apm::Scene many =
        cornell({{"mode", "conventional"}, {"sampling.light_samples", "99856"}});
    const auto w = apm::work_warning(estimate(many), apm::make_plan(many));
    ASSERT_TRUE(w);
    EXPECT_NE(w->find("shadow rays (sampling.light_samples = 99856"), std::string::npos)
        << *w;
    const apm::Scene aa = cornell({{"mode", "conventional"}, {"sampling.aa", "64"}});
    EXPECT_TRUE(apm::work_warning(estimate(aa), apm::make_plan(aa)));
}

// ---- The CLI ----

using CliRun = apm::test::CommandResult;

CliRun run(const std::string& args) {
    return apm::test::run(apm::test::engine_command(args));
}

int lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

// Refused before the scene's output folder is made, the device opened or a photon
// traced: one error line naming `key`, exit 1, within a second or two.
void expect_refused(const std::string& args, const std::string& key) {
    TempDir dir;
    const fs::path out = dir.path() / "sub" / "r.exr";
    auto t = std::chrono::steady_clock::now();
    CliRun r = run(fmt::format("render {} -o {} --quiet", args, out.string()));
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("needs ~"), std::string::npos) << r.err;
    EXPECT_LT(s, 3.0);
    EXPECT_FALSE(fs::exists(out.parent_path()));
}

TEST(ResourceCli, RefusesAHugeImage) {
    expect_refused(
        "scenes/cornell.yaml --set image.width=16384 --set image.height=16384 "
        "--max-memory 12G",
        "image.width x image.height = 16384 x 16384");
}

TEST(ResourceCli, RefusesTwoBillionPhotons) {
    expect_refused(
        "scenes/cornell.yaml --mode conventional --set photons.global=2000000000",
        "photons.global = 2000000000");
}

TEST(ResourceCli, RefusesCornellUnderMaxMemory) {
    expect_refused("scenes/cornell.yaml --max-memory 100M", "than --max-memory 105 MB");
}

TEST(ResourceCli, InfoPrintsTheEstimate) {
    CliRun r = run("info scenes/cornell.yaml --max-memory 100M");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* s : {"memory     ~", "  frame ", "global photons", "eye rays",
                          "shadow rays", "gathers", "render would refuse"})
        EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
    EXPECT_EQ(r.out.find("slow "), std::string::npos) << r.out;
    r = run("info scenes/cornell.yaml --mode conventional --set sampling.aa=64");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("slow       this render's estimated work is ~"),
              std::string::npos)
        << r.out;
}

const char* kSmall =
    "--set image.width=40 --set image.height=30 --set adaptive.global=3000 "
    "--set adaptive.caustic=500 --set sampling.aa=2 --set sampling.light_samples=4 "
    "--layers beauty,indirect --quiet";

struct Capped {
    CliRun run;
    nlohmann::json stats;
    double indirect_mean = 0;
};

Capped render_small(const TempDir& dir, const std::string& name,
                    const std::string& sets) {
    const fs::path out = dir.path() / (name + ".exr");
    Capped c;
    // The global map's own estimate (indirect: direct), whose power the cap must keep.
    c.run =
        run(fmt::format("render scenes/cornell.yaml {} --set indirect=direct {} -o {}",
                        kSmall, sets, out.string()));
    if (c.run.code != 0) return c;
    c.stats = nlohmann::json::parse(read_file(dir.path() / (name + ".stats.json")));
    const apm::test::FloatImage img = apm::test::read_exr(out);
    const int ch = img.channel("indirect.G");
    EXPECT_GE(ch, 0);
    double sum = 0;
    for (size_t i = ch; i < img.pixels.size(); i += img.channels.size())
        sum += img.pixels[i];
    c.indirect_mean = sum / (img.width * img.height);
    return c;
}

TEST(ResourceCli, TinyMaxCellsStopsRefinementWithAWarning) {
    TempDir dir;
    const Capped full = render_small(dir, "full", "");
    const Capped cap = render_small(dir, "cap", "--set adaptive.max_cells=40");
    ASSERT_EQ(full.run.code, 0) << full.run.err;
    ASSERT_EQ(cap.run.code, 0) << cap.run.err;
    EXPECT_EQ(full.run.err, "");
    EXPECT_FALSE(full.stats["photons"]["global"]["cap_reached"].get<bool>());
    const nlohmann::json& g = cap.stats["photons"]["global"];
    EXPECT_TRUE(g["cap_reached"].get<bool>());
    // 40 children: 10 cells split in 2 x 2, so every path is a coarse cell or one of
    // them.
    EXPECT_EQ(g["refined_cells"].get<long long>(), 10);
    EXPECT_EQ(g["emitted"].get<long long>(), 3000 + 40);
    EXPECT_NE(cap.run.err.find("warning: the global map's refinement stopped at "
                               "adaptive.max_cells = 40"),
              std::string::npos)
        << cap.run.err;
    // The unsplit cells' photons stand for them: no light is lost.
    EXPECT_GT(full.indirect_mean, 0);
    EXPECT_NEAR(cap.indirect_mean / full.indirect_mean, 1.0, 0.05);
    EXPECT_TRUE(cap.stats["resources"]["estimate_bytes"].get<double>() > 1e8);
}

// A split that would add 10^10 children a cell: with the refinement budget lifted,
// adaptive.max_cells caps it (with its warning); with the default budget, the budget
// does, silently. Either way no cell is split and no light is lost.
TEST(ResourceCli, HugeSplitIsCappedNotRunaway) {
    TempDir dir;
    auto t = std::chrono::steady_clock::now();
    const Capped c = render_small(
        dir, "split", "--set adaptive.split=100000 --set adaptive.global_budget=1000000");
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    ASSERT_EQ(c.run.code, 0) << c.run.err;
    EXPECT_TRUE(c.stats["photons"]["global"]["cap_reached"].get<bool>());
    EXPECT_EQ(c.stats["photons"]["global"]["refined_cells"].get<long long>(), 0);
    EXPECT_NE(c.run.err.find("adaptive.max_cells"), std::string::npos) << c.run.err;
    EXPECT_GT(c.indirect_mean, 0);
    EXPECT_LT(s, 30.0);

    const Capped b = render_small(dir, "budget", "--set adaptive.split=100000");
    ASSERT_EQ(b.run.code, 0) << b.run.err;
    EXPECT_TRUE(b.stats["photons"]["global"]["budget_reached"].get<bool>());
    EXPECT_EQ(b.stats["photons"]["global"]["refined_cells"].get<long long>(), 0);
    EXPECT_NEAR(b.indirect_mean / c.indirect_mean, 1.0, 0.05);
}

}  // namespace
