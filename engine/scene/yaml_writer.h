// A scene file written as YAML text, line by line (docs/SCENE_FORMAT.md), each line
// tagged with the line of the input it came from: the importers of other formats
// (engine/scene/mitsuba_xml.h) write one, and the loader's messages about it then name
// the input's line.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace apm {

class YamlWriter {
  public:
    // Appends `indent` spaces and `text` as one line, from input line `source` (0: none).
    void line(int indent, std::string_view text, int source);
    // `key: value`.
    void entry(int indent, std::string_view key, std::string_view value, int source);

    const std::string& text() const { return text_; }
    // Per line of text() (0-based), the input line it came from (1-based; 0: none).
    const std::vector<int>& sources() const { return sources_; }

    // A YAML double-quoted string: reads back as exactly `s`.
    static std::string quote(std::string_view s);
    // The shortest text that reads back as the same double (finite values only).
    static std::string number(double v);
    // A flow list: [a, b, c].
    static std::string list(std::span<const double> values);

  private:
    std::string text_;
    std::vector<int> sources_;
};

}  // namespace apm
