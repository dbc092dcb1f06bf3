// The integrator seam: what turns a compiled scene into an image. Each integrator
// builds its kernel programs when it is made (the kernels stage) and renders passes;
// render() (renderer.h) runs the stages around it, so a new estimator is a new
// Integrator, not a branch inside another one.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "apm/abi.h"
#include "engine/cl/device_scene.h"
#include "engine/output/frame.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"

namespace apm {

// Called with a fraction in [0, 1] and a stage name, from the rendering thread.
using Progress = std::function<void(double, const char*)>;

struct RenderResult {
    Frame frame;
    std::vector<abi::Photon> caustic_photons, global_photons;  // for the photon dump
    nlohmann::json stats;  // the stats JSON, less time_s.output
    abi::Camera camera{};  // the camera it was rendered with (the EXR's matrices)
    // The gather radii the pass used (resolved; 0 for k-nearest estimates).
    float caustic_radius = 0, global_radius = 0;
    // A progressive render stopped by apm::Interrupted after at least one pass: this is
    // the mean of the complete passes.
    bool interrupted = false;
};

// What every integrator renders with; all of it outlives the integrator.
struct RenderContext {
    ClContext& cl;
    const CompiledScene& scene;
    const DeviceScene& device;
    const RenderPlan& plan;
};

// One pass of a render: its index from 1, its random seed and, in a progressive
// render, each photon map's fixed gather radius (kAutoRadius: the map's own mean
// k-nearest radius; 0: the plan's k-nearest estimate). Passes are independent given
// these, so they can run anywhere in any order (docs/METHOD.md, "Progressive passes").
struct PassSpec {
    int index = 1;
    uint32_t seed = 1;
    float caustic_radius = 0, global_radius = 0;
};

class Integrator {
  public:
    virtual ~Integrator() = default;
    // Renders one pass: its frame, its photons and its part of the stats (photons,
    // pixels, rays and the time of its stages).
    virtual RenderResult render_pass(const PassSpec& pass, const Progress& progress) = 0;
};

// The kernels stage: the plan's integrator, its kernel programs built.
std::unique_ptr<Integrator> make_integrator(const RenderContext& context);

}  // namespace apm
