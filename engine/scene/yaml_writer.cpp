#include "engine/scene/yaml_writer.h"

#include <fmt/format.h>

namespace apm {

void YamlWriter::line(int indent, std::string_view text, int source) {
    text_.append(size_t(indent), ' ');
    text_ += text;
    text_ += '\n';
    sources_.push_back(source);
}

void YamlWriter::entry(int indent, std::string_view key, std::string_view value,
                       int source) {
    line(indent, fmt::format("{}: {}", key, value), source);
}

std::string YamlWriter::quote(std::string_view s) {
    static const char* hex = "0123456789abcdef";
    std::string out = "\"";
    for (const char ch : s) {
        const unsigned char c = static_cast<unsigned char>(ch);
        if (c == '"' || c == '\\')
            out += {'\\', ch};
        else if (c < 0x20 || c == 0x7f)
            out += {'\\', 'x', hex[c >> 4], hex[c & 15]};
        else
            out += ch;  // UTF-8 passes through
    }
    return out + "\"";
}

std::string YamlWriter::number(double v) { return fmt::format("{}", v); }

std::string YamlWriter::list(std::span<const double> values) {
    std::string out = "[";
    for (size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + number(values[i]);
    return out + "]";
}

}  // namespace apm
