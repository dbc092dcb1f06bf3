// The CLI's progress line for progressive renders (engine/cli/progress.h): the pass
// count, the time so far and the ETA from the mean time of the complete passes.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdlib>

#include "engine/cli/progress.h"
#include "tests/support/files.h"
#include "tests/support/run.h"

namespace apm::cli {
namespace {

TEST(ProgressLine, PassCountWithTheEtaOfTheCompletePasses) {
    // Pass 1: nothing complete to time, so no ETA yet.
    EXPECT_EQ(format_passes({1, 20, 0, 0.5, 0}), "pass 1/20, 0.5 s, 20 passes left");
    // 2 passes took 10 s (5 s each); 2.4 s into the third: 18 x 5 - 2.4 = 87.6 s.
    EXPECT_EQ(format_passes({3, 20, 0, 12.4, 10.0}),
              "pass 3/20, 12.4 s, 18 passes left, ETA 87.6 s");
    EXPECT_EQ(format_passes({20, 20, 0, 96.0, 95.0}),
              "pass 20/20, 96.0 s, 1 pass left, ETA 4.0 s");
    // A pass slower than the mean so far: the ETA does not go below zero.
    EXPECT_EQ(format_passes({2, 2, 0, 20.0, 5.0}),
              "pass 2/2, 20.0 s, 1 pass left, ETA 0.0 s");
}

TEST(ProgressLine, TimeBudgetWithTheTimeLeftAndThePassesToGo) {
    EXPECT_EQ(format_passes({1, 0, 60, 0.5, 0}), "pass 1, 0.5 s of 60 s, 59.5 s left");
    // 5 s per pass; the third ends at 15 s, and passes start at 15, 20, ..., 55 s:
    // the one in flight and 9 more.
    EXPECT_EQ(format_passes({3, 0, 60, 12.0, 10.0}),
              "pass 3, 12.0 s of 60 s, 48.0 s left, ~10 passes to go");
    // Past the budget: the pass in flight is the last one.
    EXPECT_EQ(format_passes({13, 0, 60, 61.0, 60.5}),
              "pass 13, 61.0 s of 60 s, 0.0 s left, ~1 pass to go");
}

// A progressive render on a terminal shows its passes; with --quiet, or with stderr
// not a terminal, nothing is drawn.
TEST(ProgressLine, AProgressiveRenderOnATerminalShowsItsPasses) {
    if (std::system("command -v script >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "util-linux 'script' (a pseudo-terminal) is not installed";
    apm::test::TempDir d;
    const std::string render = fmt::format(
        "{} render {}/scenes/cornell.yaml --set image.width=24 --set image.height=36 "
        "--set adaptive.global=1000 --set adaptive.caustic=100 --passes 3 -o {}",
        APM_ENGINE_EXE, APM_SOURCE_DIR, d.file("x.exr"));
    // script(1) runs the command on a pseudo-terminal: stderr is a TTY there.
    auto tty = apm::test::run(fmt::format("script -qec \"{}\" /dev/null", render));
    ASSERT_EQ(tty.code, 0) << tty.err;
    for (const char* text :
         {"pass 1/3, ", "pass 3/3, ", "3 passes left", "1 pass left", "ETA "})
        EXPECT_NE(tty.out.find(text), std::string::npos) << text << "\n" << tty.out;
    auto quiet =
        apm::test::run(fmt::format("script -qec \"{} --quiet\" /dev/null", render));
    ASSERT_EQ(quiet.code, 0) << quiet.err;
    EXPECT_EQ(quiet.out.find("pass 1/3"), std::string::npos) << quiet.out;
    auto piped = apm::test::run(render);  // stderr a pipe
    ASSERT_EQ(piped.code, 0) << piped.err;
    EXPECT_EQ(piped.err.find("pass 1/3"), std::string::npos) << piped.err;
    EXPECT_EQ(piped.err.find("\033[K"), std::string::npos) << piped.err;
}

}  // namespace
}  // namespace apm::cli
