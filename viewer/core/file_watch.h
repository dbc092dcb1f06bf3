// Reloading a render that changes on disk: a progressive render's checkpoints
// (--checkpoint-every, docs/OUTPUTS.md) replace its files while the viewer shows them.
// The engine writes each file under a temporary name and renames it onto its own, so
// the name always holds a whole file, and a new file there has a new identity.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "viewer/core/render_data.h"

namespace apm::viewer {

// A file's identity on disk: a rename onto the name changes the inode, a rewrite in
// place the size or modification time. `exists` is false for a missing file.
struct FileStamp {
    bool exists = false;
    uint64_t device = 0, inode = 0, size = 0;
    int64_t mtime_ns = 0;
    bool operator==(const FileStamp&) const = default;
};
FileStamp stamp_of(const std::string& path);

// Watches a render's files (its EXR and the stats beside it, renamed last): poll()
// says when they changed since they were last taken, looking at most once per
// `interval`. Only the files' own names are looked at, never a temporary beside them.
class RenderWatch {
  public:
    using Clock = std::chrono::steady_clock;
    RenderWatch() = default;
    // Watches `exr_path` from its present state (empty: nothing).
    explicit RenderWatch(const std::string& exr_path,
                         Clock::duration interval = std::chrono::seconds(1));
    const std::string& path() const { return exr_; }
    // True when a file changed since the last take(), checked at most once per
    // interval (`now` for the tests). A missing EXR is no change: it is being
    // replaced, or gone, and the render on show stays.
    bool poll(Clock::time_point now = Clock::now());
    // The state the last true poll() saw becomes the one seen (after a reload of it:
    // a change after that poll is seen by the next one).
    void take() { seen_ = polled_; }

  private:
    std::vector<FileStamp> stamps() const;
    std::string exr_, stats_;
    Clock::duration interval_{};
    Clock::time_point last_poll_{};
    std::vector<FileStamp> seen_, polled_;
};

// The watched render read again when poll() says it changed; nullopt when it did not,
// or when what is there now cannot be shown yet: an EXR that cannot be read, or a set
// that is mixed (the new EXR renamed, its stats not yet). Those are tried again at the
// next poll, the render on show staying until then.
std::optional<RenderData> reload_if_changed(
    RenderWatch& watch, RenderWatch::Clock::time_point now = RenderWatch::Clock::now());

}  // namespace apm::viewer
