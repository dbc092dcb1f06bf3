// Stats panel: the Table 1 rows of A, and of B beside them when loaded.
#include <string>

#include "viewer/core/stats_table.h"
#include "viewer/panels/panels.h"

namespace apm::viewer {

void stats_panel(ViewerState& s) {
    const RenderData* a = s.a ? &*s.a : nullptr;
    const RenderData* b = s.b ? &*s.b : nullptr;
    if (!a || !a->has_stats()) {
        ImGui::TextDisabled("no stats for A");
        return;
    }
    const bool with_b = b && b->has_stats();
    const int cols = with_b ? 3 : 2;
    const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV |
                                  ImGuiTableFlags_SizingStretchProp;
    if (!ImGui::BeginTable("stats", cols, flags)) return;
    ImGui::TableSetupColumn("", ImGuiTableColumnFlags_WidthStretch, 1.3f);
    ImGui::TableSetupColumn("A", ImGuiTableColumnFlags_WidthStretch, 1.0f);
    if (with_b) ImGui::TableSetupColumn("B", ImGuiTableColumnFlags_WidthStretch, 1.0f);
    ImGui::TableHeadersRow();
    std::string section;
    for (const auto& row : stats_rows()) {
        if (row.section != section) {
            section = row.section;
            ImGui::TableNextRow();
            ImGui::TableSetColumnIndex(0);
            ImGui::TextDisabled("%s", section.c_str());
        }
        ImGui::TableNextRow();
        ImGui::TableSetColumnIndex(0);
        ImGui::TextUnformatted(row.label.c_str());
        ImGui::TableSetColumnIndex(1);
        ImGui::TextUnformatted(format_row(row, a->stats).c_str());
        if (with_b) {
            ImGui::TableSetColumnIndex(2);
            ImGui::TextUnformatted(format_row(row, b->stats).c_str());
        }
    }
    ImGui::EndTable();
    auto device = a->stats.find("device");
    if (device != a->stats.end() && device->is_string())
        ImGui::TextDisabled("%s", device->get<std::string>().c_str());
}

}  // namespace apm::viewer
