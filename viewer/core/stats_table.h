// The rows of the paper's Table 1 for one render, read from its stats JSON
// (docs/OUTPUTS.md): photons emitted / stored per map, dispersed pixels, stage times
// and rays. The stats panel shows one column per render (A, and B when loaded).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace apm::viewer {

struct StatsRow {
    std::string section;  // "Photons", "Pixels", "Time (s)", "Rays", "Render"
    std::string label;    // "caustic emitted"
    std::string path;     // the stats key, "photons.caustic.emitted"
    enum class Kind { Count, Seconds, Text } kind = Kind::Count;
};

const std::vector<StatsRow>& stats_rows();

// The row's value formatted ("25,000", "1.394", "adaptive"; with the share of all
// pixels for the dispersed-pixel rows), or "-" when the stats lack it.
std::string format_row(const StatsRow& row, const nlohmann::json& stats);
// The raw number, when there is one.
std::optional<double> row_number(const StatsRow& row, const nlohmann::json& stats);

}  // namespace apm::viewer
