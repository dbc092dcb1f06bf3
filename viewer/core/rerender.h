// Re-rendering from the viewer: the list of settings the panel offers (knobs), the
// --set style overrides they make, and a job that runs apm::load_scene and the engine's
// render job (engine/job/render_job.h) in-process on a worker thread while the UI keeps
// drawing.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/cl/cl_context.h"
#include "engine/scene/scene.h"
#include "viewer/core/render_data.h"

namespace apm::viewer {

// One setting of the re-render panel. A new engine setting (an adaptive stage toggle,
// the prediction order, ...) is one more entry in rerender_knobs(); the panel draws
// whatever the list holds.
struct Knob {
    enum class Kind { Int, Choice, Bool };
    std::string key;    // the scene file's dotted key, as for --set
    std::string group;  // panel section
    std::string label;
    std::string help;  // tooltip
    Kind kind = Kind::Int;
    int min = 0, max = 0;              // Int: the slider's range (the loader validates)
    std::vector<std::string> choices;  // Choice: the values, as YAML scalars
};

const std::vector<Knob>& rerender_knobs();

// The knobs' values from a render's stats "settings"; where one is missing, the
// engine's default (apm::default_settings()).
// Int: the number; Choice: the index into choices; Bool: 0 or 1.
std::vector<int> knob_values(const nlohmann::json* settings);
// The YAML text of a knob's value ("20000", "conventional", "true").
std::string knob_yaml(const Knob& knob, int value);
// Sets the knob `key` from text ("20000", "conventional", "true"); false when no knob
// has that key. Throws std::invalid_argument on a value the knob cannot take.
bool set_knob(std::vector<int>& values, const std::string& key, const std::string& text);

// Overrides for a re-render: every leaf of `base_settings` (the loaded render's
// effective settings, so that the re-render repeats it; may be null) except the
// knobs' keys, then the knobs' values.
std::vector<Override> rerender_overrides(const nlohmann::json* base_settings,
                                         const std::vector<int>& values);

struct RenderRequest {
    std::string scene_path;
    std::vector<Override> overrides;
    int threads = 0;    // RenderOptions::threads
    std::string label;  // the RenderData's label
};

// One render at a time on a worker thread. The OpenCL context is made on the first
// render and kept for the next ones.
class RenderJob {
  public:
    RenderJob() = default;
    ~RenderJob();  // cancels a running render and waits for it
    RenderJob(const RenderJob&) = delete;
    RenderJob& operator=(const RenderJob&) = delete;

    // Starts a render; false (and nothing done) while one is running.
    bool start(RenderRequest request);
    bool running() const { return running_; }
    // Asks the running render to stop at its next progress report.
    void cancel() { cancel_ = true; }
    double progress() const { return progress_; }
    std::string stage() const;
    double elapsed_s() const;

    // After a render: its result, once; or empty with error() set (cancelled too).
    std::optional<RenderData> take_result();
    std::string error() const;
    bool finished() const { return finished_; }  // a result or an error is waiting

  private:
    void run(RenderRequest request);

    std::thread thread_;
    std::atomic<bool> running_{false}, cancel_{false}, finished_{false};
    std::atomic<double> progress_{0};
    std::atomic<double> started_{0}, ended_{0};
    mutable std::mutex mutex_;  // guards the members below
    std::string stage_, error_;
    std::optional<RenderData> result_;
    std::unique_ptr<ClContext> cl_;  // used by the worker thread only
};

}  // namespace apm::viewer
