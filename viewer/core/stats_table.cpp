// Table 1 rows from the stats JSON (see stats_table.h).
#include "viewer/core/stats_table.h"

#include <fmt/format.h>

#include <cmath>

#include "viewer/core/render_data.h"

namespace apm::viewer {

namespace {

std::string thousands(long long v) {
    std::string digits = std::to_string(v < 0 ? -v : v), out;
    for (size_t i = 0; i < digits.size(); ++i) {
        if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
        out += digits[i];
    }
    return (v < 0 ? "-" : "") + out;
}

}  // namespace

const std::vector<StatsRow>& stats_rows() {
    using K = StatsRow::Kind;
    static const std::vector<StatsRow> rows = {
        {"Render", "mode", "mode", K::Text},
        {"Render", "width", "image.width", K::Count},
        {"Render", "height", "image.height", K::Count},
        {"Photons", "caustic emitted", "photons.caustic.emitted", K::Count},
        {"Photons", "caustic stored", "photons.caustic.stored", K::Count},
        {"Photons", "caustic refined cells", "photons.caustic.refined_cells", K::Count},
        {"Photons", "  of which for spread", "photons.caustic.refined_for_spread",
         K::Count},
        {"Photons", "global emitted", "photons.global.emitted", K::Count},
        {"Photons", "global stored", "photons.global.stored", K::Count},
        {"Photons", "global refined cells", "photons.global.refined_cells", K::Count},
        {"Pixels", "total", "pixels.total", K::Count},
        {"Pixels", "light oversampled", "pixels.light_oversampled", K::Count},
        {"Pixels", "AA supersampled", "pixels.aa_supersampled", K::Count},
        {"Time (s)", "kernel build", "time_s.kernel_build", K::Seconds},
        {"Time (s)", "BVH", "time_s.bvh", K::Seconds},
        {"Time (s)", "photon trace", "time_s.photon_trace", K::Seconds},
        {"Time (s)", "kd-tree", "time_s.kdtree", K::Seconds},
        {"Time (s)", "eye pass", "time_s.eye_pass", K::Seconds},
        {"Time (s)", "output", "time_s.output", K::Seconds},
        {"Time (s)", "total", "time_s.total", K::Seconds},
        {"Rays", "eye", "rays.eye", K::Count},
        {"Rays", "shadow", "rays.shadow", K::Count},
        {"Rays", "photon", "rays.photon", K::Count},
    };
    return rows;
}

std::optional<double> row_number(const StatsRow& row, const nlohmann::json& stats) {
    const nlohmann::json* v = json_at(stats, row.path);
    if (!v || !v->is_number()) return std::nullopt;
    return v->get<double>();
}

std::string format_row(const StatsRow& row, const nlohmann::json& stats) {
    const nlohmann::json* v = json_at(stats, row.path);
    if (!v) return "-";
    if (row.kind == StatsRow::Kind::Text)
        return v->is_string() ? v->get<std::string>() : v->dump();
    if (!v->is_number()) return "-";
    if (row.kind == StatsRow::Kind::Seconds)
        return fmt::format("{:.3f}", v->get<double>());
    std::string s = thousands(std::llround(v->get<double>()));
    // The dispersed-pixel rows also as a share of all pixels, as in the paper.
    if (row.path == "pixels.light_oversampled" || row.path == "pixels.aa_supersampled") {
        const nlohmann::json* total = json_at(stats, "pixels.total");
        if (total && total->is_number() && total->get<double>() > 0)
            s += fmt::format(" ({:.1f} %)",
                             100.0 * v->get<double>() / total->get<double>());
    }
    return s;
}

}  // namespace apm::viewer
