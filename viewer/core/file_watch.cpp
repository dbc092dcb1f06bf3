#include "viewer/core/file_watch.h"

#include <sys/stat.h>

#include "engine/output/output_set.h"
#include "engine/output/writers.h"

namespace apm::viewer {

FileStamp stamp_of(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return {};
    return {true, static_cast<uint64_t>(st.st_dev), static_cast<uint64_t>(st.st_ino),
            static_cast<uint64_t>(st.st_size),
            static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

RenderWatch::RenderWatch(const std::string& exr_path, Clock::duration interval)
    : interval_(interval) {
    if (exr_path.empty()) return;
    const OutputPaths paths = OutputPaths::from_exr(exr_path);
    exr_ = paths.exr;
    stats_ = paths.stats;
    seen_ = stamps();
}

std::vector<FileStamp> RenderWatch::stamps() const {
    return {stamp_of(exr_), stamp_of(stats_)};
}

bool RenderWatch::poll(Clock::time_point now) {
    if (exr_.empty() || now - last_poll_ < interval_) return false;
    last_poll_ = now;
    polled_ = stamps();
    return polled_.front().exists && polled_ != seen_;
}

std::optional<RenderData> reload_if_changed(RenderWatch& watch,
                                            RenderWatch::Clock::time_point now) {
    if (!watch.poll(now)) return std::nullopt;
    RenderData data;
    try {
        data = load_render(watch.path());
        if (data.has_stats() &&
            !mismatched_outputs(data.stats, OutputPaths::from_exr(watch.path()).stats)
                 .empty())
            return std::nullopt;
    } catch (const std::runtime_error&) {  // LoadError, OutputError
        return std::nullopt;
    }
    watch.take();
    return data;
}

}  // namespace apm::viewer
