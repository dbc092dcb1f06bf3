// The CLI's progress line for progressive renders (engine/cli/progress.h): the pass
// count, the time so far and the ETA from the mean time of the complete passes.
#include <gtest/gtest.h>

#include "engine/cli/progress.h"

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

}  // namespace
}  // namespace apm::cli
