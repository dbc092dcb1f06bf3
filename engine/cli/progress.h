// The progress line of a render on a terminal: the stage, a bar, the stage's elapsed
// time and the render's ETA. No C++ progress-bar library is packaged in Debian 12, so
// this is fmt on stderr; it draws nothing unless stderr is a terminal.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "engine/render/progressive.h"
#include "engine/render/resource_plan.h"

namespace apm::cli {

// The progressive part of the line. With a pass count: "pass 3/20, 12.4 s, 18 passes
// left, ETA 41.2 s"; with a time budget: "pass 3, 12.4 s of 60 s, 47.6 s left, ~11
// passes". The ETA is from the mean time of the complete passes (none: no ETA yet).
std::string format_passes(const PassStatus& status);

class ProgressLine {
  public:
    explicit ProgressLine(bool enabled);
    ~ProgressLine();  // clears the line
    // The stages' estimated costs (the resource plan): the ETA is then the whole
    // render's, from the share of its work done; without them, the stage's own.
    void set_work(std::vector<StageCost> stages) { stages_ = std::move(stages); }
    // f in [0, 1] of `stage`; a new stage name restarts its clock. f < 0: unknown.
    void update(double f, const char* stage);
    // A progressive render: from now on the line shows its passes (format_passes)
    // instead of the one pass's ETA and total.
    void set_passes(const PassStatus& status) { passes_ = status; }
    // Erases the line, so that the next message starts on a clean row.
    void clear();

  private:
    using Clock = std::chrono::steady_clock;
    bool enabled_, drawn_ = false;
    std::string stage_;
    Clock::time_point stage_start_, render_start_;
    std::vector<StageCost> stages_;
    bool work_started_ = false;
    Clock::time_point work_start_;  // when the first stage with a cost began
    std::optional<PassStatus> passes_;
};

}  // namespace apm::cli
