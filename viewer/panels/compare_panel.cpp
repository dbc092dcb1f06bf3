// Compare panel: a second render (B), flipped with A or shown as |A - B|.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <utility>

#include "viewer/panels/panels.h"

namespace apm::viewer {

void compare_panel(ViewerState& s) {
    ImGui::InputTextWithHint("##bpath", "second render, e.g. out/conventional.exr",
                             &s.compare_path);
    ImGui::SameLine();
    if (ImGui::Button("load B")) {
        try {
            s.b = load_render(s.compare_path);
            s.dirty = true;
            s.message.clear();
        } catch (const std::exception& e) {
            s.message = e.what();
        }
    }
    if (!s.b) {
        ImGui::TextDisabled("no render B");
        return;
    }
    ImGui::Text("B: %s (%d x %d)", s.b->label.c_str(), s.b->frame.width,
                s.b->frame.height);
    if (s.a &&
        (s.a->frame.width != s.b->frame.width || s.a->frame.height != s.b->frame.height))
        ImGui::TextColored(ImVec4(1, 0.5f, 0.3f, 1),
                           "A and B differ in size: no flip, no difference");

    int src = static_cast<int>(s.comp.source);
    bool changed = ImGui::RadioButton("A", &src, 0);
    ImGui::SameLine();
    changed |= ImGui::RadioButton("B", &src, 1);
    ImGui::SameLine();
    changed |= ImGui::RadioButton("|A - B|", &src, 2);
    help_marker(
        "Space flips between A and B, D shows the difference. The difference is "
        "of the layer on show, with its own exposure.");
    if (changed) {
        s.comp.source = static_cast<Source>(src);
        s.dirty = true;
    }
    if (ImGui::SliderFloat("diff exposure", &s.comp.diff_exposure, -10.0f, 10.0f,
                           "%+.2f stops"))
        s.dirty = true;
    if (ImGui::Button("swap A and B") && s.a) {
        std::swap(*s.a, *s.b);
        s.dirty = true;
    }
    ImGui::SameLine();
    if (ImGui::Button("close B")) {
        s.b.reset();
        s.comp.source = Source::A;
        s.dirty = true;
    }
    if (!s.composite_note.empty()) ImGui::TextDisabled("%s", s.composite_note.c_str());
}

}  // namespace apm::viewer
