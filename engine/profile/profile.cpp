#include "engine/profile/profile.h"

#include <fmt/format.h>

#include <map>
#include <stdexcept>

namespace apm {

namespace {

cl_ulong event_time(cl_event event, cl_profiling_info what, const std::string& kernel) {
    cl_ulong ns = 0;
    const cl_int err = clGetEventProfilingInfo(event, what, sizeof(ns), &ns, nullptr);
    if (err != CL_SUCCESS)
        throw std::runtime_error(fmt::format(
            "the device reports no profiling times for kernel {} (OpenCL error {})",
            kernel, err));
    return ns;
}

nlohmann::json thread_name(int tid, const char* name) {
    return {{"ph", "M"},
            {"pid", 1},
            {"tid", tid},
            {"name", "thread_name"},
            {"args", {{"name", name}}}};
}

}  // namespace

Profile::Profile() : origin_(Clock::now()) {}

Profile::~Profile() {
    for (const Pending& p : pending_) clReleaseEvent(p.event);
}

double Profile::micros(Clock::time_point t) const {
    return std::chrono::duration<double, std::micro>(t - origin_).count();
}

void Profile::add_span(const std::string& name, Clock::time_point begin,
                       Clock::time_point end) {
    spans_.push_back({name, micros(begin), micros(end)});
}

void Profile::add_launch(const std::string& kernel, cl_event event,
                         Clock::time_point enqueued) {
    clRetainEvent(event);
    pending_.push_back({kernel, event, enqueued});
}

const std::vector<Profile::Launch>& Profile::launches() {
    for (Pending& p : pending_) {
        clWaitForEvents(1, &p.event);
        const cl_ulong queued =
            event_time(p.event, CL_PROFILING_COMMAND_QUEUED, p.kernel);
        const cl_ulong start = event_time(p.event, CL_PROFILING_COMMAND_START, p.kernel);
        const cl_ulong end = event_time(p.event, CL_PROFILING_COMMAND_END, p.kernel);
        const double at = micros(p.enqueued);
        launches_.push_back({p.kernel, at, at + double(start - queued) * 1e-3,
                             at + double(end - queued) * 1e-3});
        clReleaseEvent(p.event);
    }
    pending_.clear();
    return launches_;
}

nlohmann::json Profile::trace() {
    nlohmann::json events = nlohmann::json::array();
    events.push_back(thread_name(1, "host"));
    events.push_back(thread_name(2, "OpenCL queue"));
    for (const Span& s : spans_)
        events.push_back({{"name", s.name},
                          {"cat", "stage"},
                          {"ph", "X"},
                          {"pid", 1},
                          {"tid", 1},
                          {"ts", s.begin_us},
                          {"dur", s.end_us - s.begin_us}});
    for (const Launch& l : launches())
        events.push_back({{"name", l.kernel},
                          {"cat", "kernel"},
                          {"ph", "X"},
                          {"pid", 1},
                          {"tid", 2},
                          {"ts", l.begin_us},
                          {"dur", l.end_us - l.begin_us},
                          {"args", {{"queued_us", l.begin_us - l.queued_us}}}});
    return {{"traceEvents", events}, {"displayTimeUnit", "ms"}};
}

nlohmann::json Profile::summary() {
    std::map<std::string, double> stages;
    for (const Span& s : spans_) stages[s.name] += (s.end_us - s.begin_us) * 1e-6;
    struct Sum {
        double seconds = 0;
        int launches = 0;
    };
    std::map<std::string, Sum> sums;
    for (const Launch& l : launches()) {
        Sum& k = sums[l.kernel];
        k.seconds += (l.end_us - l.begin_us) * 1e-6;
        ++k.launches;
    }
    nlohmann::json kernels = nlohmann::json::object();
    for (const auto& [name, k] : sums)
        kernels[name] = {{"seconds", k.seconds}, {"launches", k.launches}};
    return {{"stages", stages}, {"kernels", kernels}};
}

double StageTimer::stop() const {
    const Profile::Clock::time_point end = Profile::Clock::now();
    if (profile_) profile_->add_span(name_, begin_, end);
    return std::chrono::duration<double>(end - begin_).count();
}

}  // namespace apm
