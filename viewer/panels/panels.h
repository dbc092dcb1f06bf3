// The viewer's panels, one per file. Each draws into the current ImGui window (the
// sidebar's collapsing sections, or its own window for the inspector) and changes
// the shared ViewerState; none of them touches OpenGL.
#pragma once

#include <imgui.h>

#include "viewer/gl/texture.h"
#include "viewer/state.h"

namespace apm::viewer {

void view_panel(ViewerState& s);       // layer, exposure, tone mapping, zoom
void overlays_panel(ViewerState& s);   // refinement overlays: toggle, colour, opacity
void compare_panel(ViewerState& s);    // second render: flip or difference
void rerender_panel(ViewerState& s);   // changed settings, worker-thread render
void stats_panel(ViewerState& s);      // Table 1 rows of A (and B)
void inspector_panel(ViewerState& s);  // the selected pixel

// The image canvas in [canvas_min, canvas_max): draws the texture, zooms with the
// wheel, pans with a drag, selects the pixel under a click. Mouse input is ignored
// while ImGui wants it (io.WantCaptureMouse).
void image_view(ViewerState& s, const GlTexture& tex, ImVec2 canvas_min,
                ImVec2 canvas_max);

// Helpers shared by the panels.
void help_marker(const char* text);  // "(?)" with a tooltip
void fit_view(ViewerState& s, ImVec2 canvas_size);

}  // namespace apm::viewer
