#include "engine/cli/progress.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace apm::cli {

std::string format_passes(const PassStatus& s) {
    const int complete = s.pass - 1;
    const double per_pass = complete > 0 ? s.done_s / complete : -1;
    const double in_flight = s.elapsed_s - s.done_s;
    if (s.max_passes > 0) {
        std::string text =
            fmt::format("pass {}/{}, {:.1f} s", s.pass, s.max_passes, s.elapsed_s);
        const int left = s.max_passes - complete;  // the pass in flight included
        text += fmt::format(", {} pass{} left", left, left == 1 ? "" : "es");
        if (per_pass > 0)
            text +=
                fmt::format(", ETA {:.1f} s", std::max(0.0, left * per_pass - in_flight));
        return text;
    }
    const double left_s = std::max(0.0, s.budget_s - s.elapsed_s);
    std::string text = fmt::format("pass {}, {:.1f} s of {:g} s, {:.1f} s left", s.pass,
                                   s.elapsed_s, s.budget_s, left_s);
    // The pass in flight, and the passes that start before the budget runs out.
    if (per_pass > 0) {
        const double after = left_s - std::max(0.0, per_pass - in_flight);
        const int more = after > 0 ? static_cast<int>(std::ceil(after / per_pass)) : 0;
        text += fmt::format(", ~{} pass{} to go", 1 + more, more == 0 ? "" : "es");
    }
    return text;
}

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
    if (passes_)
        eta = ", " + format_passes(*passes_);
    else if (done > 0.02 && done < 1)
        eta = fmt::format(", ETA {:.1f} s", clock * (1 - done) / done);
    std::string bar;
    if (f >= 0) {
        const int filled = static_cast<int>(std::clamp(f, 0.0, 1.0) * 24);
        bar = fmt::format(" [{:#<{}}{: <{}}] {:3d}%", "", filled, "", 24 - filled,
                          static_cast<int>(f * 100));
    }
    if (passes_)  // the passes' clock replaces the render's total
        fmt::print(stderr, "\r\033[K{:<10}{} {:.1f} s{}", stage, bar, elapsed, eta);
    else
        fmt::print(stderr, "\r\033[K{:<10}{} {:.1f} s{} (total {:.1f} s)", stage, bar,
                   elapsed, eta, total);
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace apm::cli
