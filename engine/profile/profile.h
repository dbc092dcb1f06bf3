// A render's profile (docs/OUTPUTS.md, "The profile"): host spans of the stages that
// the stats' time_s names, and the device's start and end of every kernel launch, as a
// Chrome trace (the "traceEvents" JSON that Perfetto and chrome://tracing open) and as
// a summary for the stats. Recorded only by `render --profile`: without it no stage
// records anything and the queue has no profiling enabled.
#pragma once

#include <CL/cl.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace apm {

class Profile {
  public:
    using Clock = std::chrono::steady_clock;

    Profile();
    ~Profile();  // releases the launches' events
    Profile(const Profile&) = delete;
    Profile& operator=(const Profile&) = delete;

    // The stage `name` ran on the rendering thread from `begin` to `end`.
    void add_span(const std::string& name, Clock::time_point begin,
                  Clock::time_point end);
    // A launch of `kernel` whose event is `event` (retained here), enqueued at host
    // time `enqueued`. Its device times are read when they are first asked for.
    void add_launch(const std::string& kernel, cl_event event,
                    Clock::time_point enqueued);

    // Times in microseconds since the profile was made, on the host's clock.
    struct Span {
        std::string name;
        double begin_us = 0, end_us = 0;
    };
    // A launch's device times (CL_PROFILING_COMMAND_START and END) moved onto the host
    // clock by the offset between its enqueue time and CL_PROFILING_COMMAND_QUEUED:
    // the device clock need not be the host's.
    struct Launch {
        std::string kernel;
        double queued_us = 0, begin_us = 0, end_us = 0;
    };
    const std::vector<Span>& spans() const { return spans_; }
    // Waits for the launches not read yet; throws std::runtime_error when a device
    // does not report an event's times.
    const std::vector<Launch>& launches();

    // The Chrome trace: the host spans on thread 1, the kernel launches on thread 2
    // ("OpenCL queue"), "X" events with ts and dur in microseconds.
    nlohmann::json trace();
    // For the stats' "profile": {"kernels": {NAME: {"seconds", "launches"}},
    // "stages": {NAME: seconds}}, each the sum over its events.
    nlohmann::json summary();

  private:
    struct Pending {
        std::string kernel;
        cl_event event;
        Clock::time_point enqueued;
    };
    double micros(Clock::time_point t) const;

    Clock::time_point origin_;
    std::vector<Span> spans_;
    std::vector<Pending> pending_;
    std::vector<Launch> launches_;
};

// Times one stage of a render: stop() returns its seconds (the stats' time_s) and,
// when `profile` is not null, records the same interval as its span, so that the two
// agree exactly.
class StageTimer {
  public:
    StageTimer(Profile* profile, const char* name)
        : profile_(profile), name_(name), begin_(Profile::Clock::now()) {}
    double stop() const;

  private:
    Profile* profile_;
    const char* name_;
    Profile::Clock::time_point begin_;
};

}  // namespace apm
