// What the viewer's panels share: the loaded renders, the composite settings, the
// view transform, the inspected pixel and the re-render job.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "viewer/core/composite.h"
#include "viewer/core/file_watch.h"
#include "viewer/core/inspector.h"
#include "viewer/core/render_data.h"
#include "viewer/core/rerender.h"
#include "viewer/core/view_options.h"

namespace apm::viewer {

// Image placement in the canvas: screen = canvas origin + offset + pixel * zoom.
struct ViewTransform {
    float zoom = 1;
    float offset_x = 0, offset_y = 0;
    bool fit_pending = true;  // fit (or apply `fixed_zoom`) at the next frame
    std::optional<float> fixed_zoom;
};

struct ViewerState {
    std::optional<RenderData> a, b;  // the render on show, the one compared with it
    CompositeSettings comp;
    bool dirty = true;  // the composite (and the texture) must be rebuilt
    Image8 image;
    std::string composite_note;

    ViewTransform view;
    RenderWatch watch;  // A's files on disk (set_a follows A's path)
    std::optional<PixelPos> selected, hovered;
    Inspector inspector;  // keeps the selected pixel's scene re-trace between frames

    // Re-render panel.
    std::string scene_path;  // --scene, else from the render
    RenderJob job;
    std::vector<int> knobs;                 // values of rerender_knobs()
    std::vector<Override> extra_overrides;  // --set keys that are not knobs
    bool base_on_render = true;             // start from the loaded render's settings
    bool keep_previous_as_b = true;         // the old A becomes B after a re-render
    int threads = 0;
    int rerenders = 0;
    std::string save_path = "out/viewer.exr";

    std::string compare_path;  // compare panel's input
    std::string message;       // last error or notice, shown in the sidebar

    bool show_ui = true;
    // Sections open at start (ImGui keeps a header's state once drawn).
    bool rerender_open = false, compare_open = false;

    // The render on show (B when flipped to it).
    const RenderData* shown() const {
        return a ? shown_render(&*a, b ? &*b : nullptr, comp) : nullptr;
    }
    void set_a(RenderData data);  // new A: knobs from its settings, refit
    // A whose files changed on disk (a progressive render's checkpoint) read again,
    // keeping the view, the overlays, B and the selected pixel; true then.
    bool reload_changed();
    // Starts a re-render with the knobs (and the render's settings when
    // base_on_render); false with `message` set when it cannot start.
    bool start_rerender();
    // A finished re-render becomes A (the old A becoming B when asked); true then.
    bool collect_rerender();
};

}  // namespace apm::viewer
