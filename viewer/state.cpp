// ViewerState helpers.
#include "viewer/state.h"

namespace apm::viewer {

void ViewerState::set_a(RenderData data) {
    const bool resized =
        !a || a->frame.width != data.frame.width || a->frame.height != data.frame.height;
    a = std::move(data);
    const nlohmann::json* settings =
        a->has_stats() ? json_at(a->stats, "settings") : nullptr;
    knobs = knob_values(settings);
    if (!a->scene_path.empty()) scene_path = a->scene_path;
    if (a->exr_path != watch.path()) watch = RenderWatch(a->exr_path);
    if (resized) view.fit_pending = true;
    if (selected && (selected->x >= a->frame.width || selected->y >= a->frame.height))
        selected.reset();
    dirty = true;
}

bool ViewerState::reload_changed() {
    std::optional<RenderData> now = reload_if_changed(watch);
    if (!now) return false;
    now->label = a ? a->label : now->label;
    set_a(std::move(*now));
    message = "reloaded " + a->exr_path;
    return true;
}

bool ViewerState::start_rerender() {
    if (scene_path.empty()) {
        message = "re-render: no scene file (give --scene or type it in the panel)";
        return false;
    }
    if (job.running()) return false;
    const nlohmann::json* base = nullptr;
    if (base_on_render && a && a->has_stats()) base = json_at(a->stats, "settings");
    RenderRequest req;
    req.scene_path = scene_path;
    req.overrides = rerender_overrides(base, knobs);
    req.overrides.insert(req.overrides.end(), extra_overrides.begin(),
                         extra_overrides.end());
    req.threads = threads;
    req.label = "re-render " + std::to_string(++rerenders);
    message.clear();
    return job.start(std::move(req));
}

bool ViewerState::collect_rerender() {
    if (!job.finished()) return false;
    std::optional<RenderData> r = job.take_result();
    if (!r) {
        message = "re-render: " + job.error();
        return false;
    }
    if (keep_previous_as_b && a) b = std::move(a);
    set_a(std::move(*r));
    message = "re-rendered: " + a->label;
    return true;
}

}  // namespace apm::viewer
