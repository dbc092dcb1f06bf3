#include "engine/cli/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

namespace apm::cli {

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled), stage_start_(Clock::now()), render_start_(stage_start_) {}

ProgressLine::~ProgressLine() { clear(); }

void ProgressLine::clear() {
    if (enabled_ && drawn_) std::fputs("\r\033[K", stderr);
    drawn_ = false;
}

void ProgressLine::update(double f, const char* stage) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (stage_ != stage) stage_ = stage, stage_start_ = now;
    const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
    const double total = std::chrono::duration<double>(now - render_start_).count();
    // The whole render's share done, timed from the first stage with work; else the
    // stage's own fraction and clock.
    double done = f >= 0 ? work_done(stages_, stage, f) : -1;
    if (done >= 0 && !work_started_) work_started_ = true, work_start_ = stage_start_;
    const double clock =
        done >= 0 ? std::chrono::duration<double>(now - work_start_).count() : elapsed;
    if (done < 0) done = f;
    std::string eta = "";
    if (done > 0.02 && done < 1)
        eta = fmt::format(", ETA {:.1f} s", clock * (1 - done) / done);
    std::string bar;
    if (f >= 0) {
        const int filled = static_cast<int>(std::clamp(f, 0.0, 1.0) * 24);
        bar = fmt::format(" [{:#<{}}{: <{}}] {:3d}%", "", filled, "", 24 - filled,
                          static_cast<int>(f * 100));
    }
    fmt::print(stderr, "\r\033[K{:<10}{} {:.1f} s{} (total {:.1f} s)", stage, bar,
               elapsed, eta, total);
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace apm::cli
