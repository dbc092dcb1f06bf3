// render --profile (docs/OUTPUTS.md, "The profile"): the Chrome trace names every stage
// of the stats' time_s, each kernel launch lies inside the host span of its stage, the
// stats' summary is the sum of the trace's events, and profiling changes no pixel.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "tests/support/files.h"
#include "tests/support/images.h"
#include "tests/support/run.h"

namespace fs = std::filesystem;

namespace {

using apm::test::read_file;
using apm::test::TempDir;
using nlohmann::json;

const char* kSmall =
    "--set image.width=40 --set image.height=60 --set sampling.light_samples=4 "
    "--set sampling.aa=2 --quiet";
// Each mode's own budget, small (a budget another mode ignores would warn).
const std::map<std::string, std::string> kBudget = {
    {"adaptive", "--set adaptive.global=2000 --set adaptive.caustic=400"},
    {"conventional", "--set photons.global=5000 --set photons.caustic=1000"},
    {"reference", "--set sampling.spp=4"}};

apm::test::CommandResult render(const std::string& args) {
    return apm::test::run(apm::test::engine_command(
        fmt::format("render scenes/cornell.yaml {} {}", kSmall, args)));
}

struct Event {
    std::string name;
    double begin, end;  // microseconds
};

// The trace's complete ("X") events of thread `tid` (1: host stages, 2: kernels).
std::vector<Event> events(const json& trace, int tid) {
    std::vector<Event> out;
    for (const json& e : trace.at("traceEvents"))
        if (e.at("ph") == "X" && e.at("tid") == tid) {
            const double ts = e.at("ts"), dur = e.at("dur");
            EXPECT_GE(dur, 0.0) << e.dump();
            out.push_back({e.at("name"), ts, ts + dur});
        }
    return out;
}

bool inside(const Event& k, const Event& s) {
    return k.begin >= s.begin && k.end <= s.end;
}

// The stage whose span holds each kernel (the innermost stage is what the test
// checks: kernels run in the photon, eye-kernel, gather and path stages only).
const std::map<std::string, std::set<std::string>> kKernelStages = {
    {"Photon_Trace", {"photon_trace"}},
    {"Eye_Classify", {"eye_kernels"}},
    {"Eye_Trace", {"eye_kernels"}},
    {"Shade_Direct", {"eye_kernels"}},
    {"Path_Trace", {"path_trace"}},
    // The irradiance cache is built in the maps stage, the other gathers per tile.
    {"Gather_Trace", {"irradiance_cache", "indirect"}},
    {"Gather_Records", {"irradiance_cache", "indirect"}},
    {"Gather_RecordFrames", {"irradiance_cache", "indirect"}},
};

// One profiled render in `mode` (extra arguments after), checked whole.
void check_profiled_render(const std::string& mode, const std::string& extra) {
    SCOPED_TRACE(mode + " " + extra);
    TempDir dir;
    auto r = render(fmt::format("--mode {} {} {} --profile -o {}", mode, kBudget.at(mode),
                                extra, dir.file("p.exr")));
    ASSERT_EQ(r.code, 0) << r.err;
    const json stats = json::parse(read_file(dir.file("p.stats.json")));
    const json trace = json::parse(read_file(dir.file("p.profile.json")));
    // The profile is a member of the output set: the stats record its digest.
    EXPECT_TRUE(stats["outputs"].contains("p.profile.json")) << stats["outputs"].dump();

    const std::vector<Event> stages = events(trace, 1), kernels = events(trace, 2);
    std::map<std::string, double> stage_sum;
    for (const Event& s : stages) stage_sum[s.name] += (s.end - s.begin) * 1e-6;
    for (const auto& [stage, seconds] : stats["time_s"].items()) {
        EXPECT_TRUE(stage_sum.count(stage)) << "no span of stage " << stage;
        EXPECT_NEAR(stats["profile"]["stages"].value(stage, -1.0), stage_sum[stage], 1e-9)
            << stage;
        // The stage timers are the spans (StageTimer): the same interval, except for
        // gathers (the eye pass less its kernels in the stats), total (the stats add
        // the output) and output (its span ends before the stats are written).
        if (stage != "gathers" && stage != "total" && stage != "output")
            EXPECT_NEAR(seconds.get<double>(), stage_sum[stage], 1e-6) << stage;
    }
    if (stats["time_s"].contains("eye_pass"))
        EXPECT_LE(stage_sum["gathers"], stats["time_s"]["eye_pass"].get<double>() + 1e-6);

    ASSERT_FALSE(kernels.empty());
    std::map<std::string, double> kernel_sum;
    std::map<std::string, int> kernel_count;
    for (const Event& k : kernels) {
        kernel_sum[k.name] += (k.end - k.begin) * 1e-6;
        ++kernel_count[k.name];
        ASSERT_TRUE(kKernelStages.count(k.name)) << "unexpected kernel " << k.name;
        int holders = 0;
        for (const Event& s : stages)
            holders += kKernelStages.at(k.name).count(s.name) && inside(k, s);
        EXPECT_EQ(holders, 1) << k.name << " at " << k.begin << ".." << k.end
                              << " us lies in no span of its stage";
        bool in_total = false;
        for (const Event& s : stages) in_total |= s.name == "total" && inside(k, s);
        EXPECT_TRUE(in_total) << k.name;
    }
    const json& summary = stats["profile"]["kernels"];
    EXPECT_EQ(summary.size(), kernel_sum.size()) << summary.dump();
    for (const auto& [name, seconds] : kernel_sum) {
        EXPECT_NEAR(summary[name]["seconds"].get<double>(), seconds, 1e-9) << name;
        EXPECT_EQ(summary[name]["launches"].get<int>(), kernel_count[name]) << name;
    }
    // Kernels run one after another on the in-order queue: those inside a stage's span
    // take no more than the span.
    for (const Event& s : stages) {
        double inside_s = 0;
        for (const Event& k : kernels)
            if (inside(k, s)) inside_s += k.end - k.begin;
        EXPECT_LE(inside_s, s.end - s.begin + 1e-3) << s.name << " at " << s.begin;
    }
    // Every stage of the render lies in its total; loading and the device come before,
    // the output after it.
    Event total{"", 1e300, -1e300};
    for (const Event& s : stages)
        if (s.name == "total")
            total = {"total", std::min(total.begin, s.begin), std::max(total.end, s.end)};
    ASSERT_LT(total.begin, total.end) << "no total span";
    for (const Event& s : stages) {
        EXPECT_GE(s.begin, 0.0) << s.name;
        if (s.name == "scene_load" || s.name == "device")
            EXPECT_LE(s.end, total.begin) << s.name;
        else if (s.name == "output" || s.name == "image_library")
            EXPECT_GE(s.begin, total.end) << s.name;
        else
            EXPECT_TRUE(inside(s, total)) << s.name << " at " << s.begin;
    }
    // The stages the render plan names (kernel_build, the passes' stages) have spans.
    for (const char* name :
         {"scene_load", "device", "bvh", "kernel_build", "output", "image_library"})
        EXPECT_TRUE(stage_sum.count(name)) << name;
    // Each sub-stage lies inside one span of the stage that holds it.
    const std::map<std::string, std::string> kParent = {
        {"eye_kernels", "eye_pass"},    {"gathers", "eye_pass"},
        {"indirect", "gathers"},        {"irradiance_records", "kdtree"},
        {"irradiance_cache", "kdtree"}, {"image_library", "output"}};
    for (const Event& s : stages) {
        if (!kParent.count(s.name)) continue;
        int held = 0;
        for (const Event& p : stages)
            held += p.name == kParent.at(s.name) && inside(s, p);
        EXPECT_EQ(held, 1) << s.name << " at " << s.begin;
    }
}

TEST(Profile, TraceNamesEveryStageAndEachKernelLiesInItsStage) {
    check_profiled_render("adaptive", "");
    check_profiled_render("conventional", "");
    check_profiled_render("reference", "");
    check_profiled_render("adaptive",
                          "--set indirect=final_gather --set final_gather.rays=16 "
                          "--set final_gather.cache=true");
    // Two passes: every stage twice, the summary their sum.
    check_profiled_render("adaptive", "--passes 2");
}

TEST(Profile, AFileNamedByTheFlagHoldsTheTrace) {
    TempDir dir;
    auto r = render(fmt::format("{} --profile={} -o {}", kBudget.at("adaptive"),
                                dir.file("trace.json"), dir.file("p.exr")));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(dir.file("p.profile.json")));
    const json trace = json::parse(read_file(dir.file("trace.json")));
    EXPECT_FALSE(events(trace, 1).empty());
    const json stats = json::parse(read_file(dir.file("p.stats.json")));
    EXPECT_TRUE(stats["outputs"].contains("trace.json")) << stats["outputs"].dump();
}

TEST(Profile, WithoutTheFlagNoProfileIsWrittenAndThePixelsAreTheSame) {
    TempDir dir;
    const std::string budget = kBudget.at("adaptive");
    auto plain = render(budget + " -o " + dir.file("plain.exr"));
    ASSERT_EQ(plain.code, 0) << plain.err;
    auto profiled = render(budget + " --profile -o " + dir.file("prof.exr"));
    ASSERT_EQ(profiled.code, 0) << profiled.err;
    EXPECT_FALSE(fs::exists(dir.file("plain.profile.json")));
    EXPECT_TRUE(fs::exists(dir.file("prof.profile.json")));
    const json stats = json::parse(read_file(dir.file("plain.stats.json")));
    EXPECT_FALSE(stats.contains("profile"));
    const auto a = apm::test::read_exr(dir.file("plain.exr"));
    const auto b = apm::test::read_exr(dir.file("prof.exr"));
    ASSERT_FALSE(a.pixels.empty());
    EXPECT_EQ(a.channels, b.channels);
    EXPECT_TRUE(a.pixels == b.pixels) << "profiling changed the image";
}

}  // namespace
