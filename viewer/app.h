// The GLFW + Dear ImGui main loop (modelled on Dear ImGui's
// examples/example_glfw_opengl3/main.cpp), and the one-frame screenshot mode.
#pragma once

#include "viewer/core/view_options.h"
#include "viewer/state.h"

namespace apm::viewer {

// Opens the window and runs until it is closed, or, with opt.screenshot, draws a
// few frames, saves the last one and returns. The exit code.
int run_gui(ViewerState& state, const ViewerOptions& opt);

}  // namespace apm::viewer
