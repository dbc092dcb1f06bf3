// The whole render of one scene: compile, BVH, photon tracing, kd-trees, eye pass with
// photon-map gathers, and the frame and statistics that engine/output writes.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "apm/abi.h"
#include "engine/cl/cl_context.h"
#include "engine/output/frame.h"
#include "engine/scene/scene.h"

namespace apm {

struct RenderOptions {
    int threads = 0;  // host threads for the gathers; 0 = all cores
    // Called with a fraction in [0, 1] and a stage name, from the rendering thread.
    std::function<void(double, const char*)> progress;
};

struct RenderResult {
    Frame frame;
    std::vector<abi::Photon> caustic_photons, global_photons;  // for the photon dump
    nlohmann::json stats;  // DESIGN.md "Stats JSON", less time_s.output
};

// Throws ClError (device problems) or std::runtime_error.
RenderResult render(const Scene& scene, ClContext& cl, const RenderOptions& options = {});

}  // namespace apm
