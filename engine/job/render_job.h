// One render from a loaded scene to its output set (docs/OUTPUTS.md): the path that
// the command line, the Python module (docs/PYTHON.md), Table 1 and the viewer's
// re-render share, so that they check, render and write alike:
//   resource check -> output folders -> plan -> device -> render (checkpoints) -> output.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/cl/cl_context.h"
#include "engine/output/writers.h"
#include "engine/render/integrator.h"
#include "engine/render/progressive.h"
#include "engine/render/resource_plan.h"
#include "engine/scene/scene.h"

namespace apm {

// The engine's version (the EXR's apm:version, `apm-engine --version`).
const char* engine_version();

// The overrides of the command line's --passes and --time (0 and < 0: none); a target
// error alone (target_relmse > 0, no time) runs passes until it is reached.
std::vector<Override> progressive_overrides(int passes, double time,
                                            double target_relmse = 0);

// What a render writes: the images (the format by extension) and, beside the first of
// them, its stats and, on request, its photons and its profile.
struct OutputSpec {
    std::vector<std::string> images{"out/render.exr"};
    std::string layers = "all";  // select_layers
    bool stats = true;
    bool dump_photons = false;
    bool profile = false;      // the Chrome trace of JobSettings::profile
    std::string profile_file;  // its name; empty: OUT.profile.json
};

// Writes whole output sets of a render: every file to its temporary, the stats naming
// the others' SHA-256 (a mixed set shows), then all renamed together.
class OutputWriter {
  public:
    // Checks every name and the layers before anything is read or rendered; throws
    // OutputError (std::invalid_argument for the layers).
    explicit OutputWriter(OutputSpec spec);
    // The images, then the stats and the photons (as far as written).
    const std::vector<std::string>& files() const { return files_; }
    // Like `mkdir -p` for every missing folder; then checks that each is writable and
    // that no name is given twice (OutputError). Returns how many temporaries of an
    // earlier, killed render it removed.
    int prepare() const;
    // `check` runs between the files (none: not interruptible); when it throws, the
    // set is abandoned and the previous one stays. `profile`: the render's, whose
    // trace and summary the set then holds (null: none).
    void write(const RenderResult& r, float exposure,
               const std::function<void()>& check = {}, Profile* profile = nullptr) const;

  private:
    OutputSpec spec_;
    std::vector<ImageFormat> formats_;
    OutputPaths side_;
    std::string profile_;  // the trace's name, empty without one
    std::vector<std::string> files_;
    std::vector<const FrameLayer*> layers_;
};

// Progressive stops beyond the scene's own passes and time (docs/OUTPUTS.md,
// "Progressive renders").
struct ProgressiveStops {
    int checkpoint_every = 0;  // rewrite the outputs with the mean every K passes
    double target_relmse = 0;  // stop once relMSE against `reference` is below this
    std::string reference;     // an EXR of the render's size
};

struct JobSettings {
    int threads = 0;          // host threads for the gathers; 0 = all cores
    uint64_t max_memory = 0;  // bytes; 0: the memory available
    std::string device;       // ClContext's spec (when no context is given)
    ProgressiveStops stops;
    // Records the job's stages and kernel launches (render --profile); the context the
    // job opens then profiles its queue. A context given to the job keeps its own
    // (ClContext::profile). Must outlive the job.
    Profile* profile = nullptr;
};

// The callers' view of a job; every hook may be empty.
struct JobHooks {
    // The render's progress points (integrator.h): throwing apm::Interrupted there stops
    // it (a progressive render then returns the mean of its complete passes).
    Progress progress;
    // A step outside the render ("device", "checkpoint", "output"); never cancels.
    std::function<void(const char* stage)> stage;
    // The resource plan, once the render fits (the progress line's ETA weights).
    std::function<void(const ResourceEstimate&)> planned;
    // A cancellation point outside the render (the device opened, between output files):
    // throws apm::Interrupted to stop.
    std::function<void()> check;
    // A progressive render's pass count, elapsed time and estimate of the rest.
    PassStatusCallback passes;
};

// The resource plan of `scene`; throws std::runtime_error (its one-line message) when
// its memory does not fit `max_memory` or the memory available, and warns when it is
// slow, before any file, device or photon work.
ResourceEstimate check_resources(const Scene& scene, uint64_t max_memory);

// Renders `scene` and, with a writer, writes its output set (checkpoints included).
// `cl`: a context kept between renders; null opens settings.device's. Throws what
// load, render and the writers throw (SceneError, OutputError, ClError, Interrupted,
// std::runtime_error); an interrupted progressive render returns with `interrupted`.
RenderResult run_render_job(const Scene& scene, const JobSettings& settings,
                            const OutputWriter* writer, const JobHooks& hooks = {},
                            ClContext* cl = nullptr);

}  // namespace apm
