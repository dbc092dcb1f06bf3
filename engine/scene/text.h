// Reading the user's text: numbers, and how error messages quote it.
#pragma once

#include <charconv>
#include <string>
#include <string_view>
#include <system_error>

#include "engine/scene/scene.h"

namespace apm {

// Whole-text number parsing, decimal only: yaml-cpp's own conversion reads "010" as octal
// and accepts quoted strings, Assimp's OBJ reader takes "01" and 10^20 in atoi(); neither
// is what a file means.
template <class T>
bool parse_whole(std::string_view s, T& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size();
}

// How messages quote the user's text: on one line and at most about kMaxEchoBytes long,
// so that binary junk or a 10 MB value cannot flood the terminal. Control bytes become
// \n, \t or \xNN; a longer text is cut at a UTF-8 character boundary and ends in "...".
inline std::string echo(std::string_view s) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        // Cut before a character that would not fit, never inside a UTF-8 sequence.
        if (out.size() >= kMaxEchoBytes &&
            ((c & 0xC0) != 0x80 || out.size() >= kMaxEchoBytes + 3))
            return out + "...";
        if (c == '\n')
            out += "\\n";
        else if (c == '\t')
            out += "\\t";
        else if (c < 0x20 || c == 0x7f)
            out += {'\\', 'x', hex[c >> 4], hex[c & 15]};
        else
            out += char(c);
    }
    return out;
}

}  // namespace apm
