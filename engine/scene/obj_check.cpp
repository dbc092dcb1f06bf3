// OBJ text as Assimp 5's ObjFileParser reads it (code/AssetLib/Obj/ObjFileParser.cpp):
// lines end at \n, \r, \0 or \f, a '\' before a line end joins the next line, a line's
// first characters pick its kind ("v " vertex, "vt", "vn", any word starting with f, l
// or p an element), and a `cstype` ... `end` block is skipped. Checked here is what that
// parser would take silently or misread, so that the error can name the line.

#include "engine/scene/obj_check.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/scene/text.h"

namespace apm {
namespace {

bool is_line_end(char c) { return c == '\n' || c == '\r' || c == '\0' || c == '\f'; }

// The line breaks in text[from, to): \n, \r\n and a lone \r each count once.
size_t breaks(std::string_view text, size_t from, size_t to) {
    size_t n = 0;
    for (size_t i = from; i < to; ++i)
        if (text[i] == '\n' ||
            (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n')))
            ++n;
    return n;
}

// each(line, l) for every line Assimp's parser sees, with the number of the text line it
// starts on.
template <class Each>
void for_each_line(std::string_view text, Each each) {
    size_t pos = 0, line = 1;
    std::string joined;
    while (pos < text.size()) {
        const size_t first_line = line;
        size_t seg = pos, i = pos;
        bool was_joined = false;
        joined.clear();
        while (i < text.size()) {
            if (text[i] == '\\' && (i + 1 >= text.size() || is_line_end(text[i + 1]))) {
                // A continuation: the parser skips to just after the next \n.
                joined.append(text.substr(seg, i - seg));
                was_joined = true;
                size_t nl = text.find('\n', i + 1);
                nl = nl == std::string_view::npos ? text.size() : nl + 1;
                line += breaks(text, i, nl);
                i = seg = nl;
                continue;
            }
            if (is_line_end(text[i])) break;
            ++i;
        }
        std::string_view l = text.substr(seg, i - seg);
        if (was_joined) {
            joined.append(l);
            l = joined;
        }
        each(first_line, l);
        if (i < text.size()) line += breaks(text, i, i + 1);
        pos = i + 1;
    }
}

// Splits a line into words separated by spaces and tabs.
std::vector<std::string_view> words(std::string_view l) {
    std::vector<std::string_view> out;
    size_t pos = 0;
    while (true) {
        pos = l.find_first_not_of(" \t", pos);
        if (pos == std::string_view::npos) return out;
        size_t end = l.find_first_of(" \t", pos);
        if (end == std::string_view::npos) end = l.size();
        out.push_back(l.substr(pos, end - pos));
        pos = end;
    }
}

// Whether the parser counts `w` as one of a vertex's numbers (it then reads it with
// fast_atof, whatever follows).
bool counted(std::string_view w) {
    const char c = w[0];
    auto starts = [&](const char* s) {
        if (w.size() < 3) return false;
        for (int i = 0; i < 3; ++i)
            if ((w[i] | 0x20) != s[i]) return false;
        return true;
    };
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || starts("nan") ||
           starts("inf");
}

enum class Kind { Other, Vertex, TexCoord, Normal, Element };

struct Counts {  // vertices, texture coordinates, normals
    int64_t v = 0, vt = 0, vn = 0;
};

// each(line, kind, words after the keyword) for every line but those of a cstype block.
template <class Each>
void for_each_statement(std::string_view text, Each each) {
    bool in_cstype = false;
    for_each_line(text, [&](size_t line, std::string_view l) {
        if (l.empty()) return;
        auto w = words(l);
        if (in_cstype) {
            in_cstype = !(l[0] == 'e' && !w.empty() && w[0] == "end");
            return;
        }
        Kind kind = Kind::Other;
        if (l[0] == 'v' && l.size() > 1) {
            if (l[1] == ' ' || l[1] == '\t') kind = Kind::Vertex;
            if (l[1] == 't') kind = Kind::TexCoord;
            if (l[1] == 'n') kind = Kind::Normal;
        } else if (l[0] == 'f' || l[0] == 'l' || l[0] == 'p') {
            kind = Kind::Element;
        } else if (l[0] == 'c') {
            in_cstype = w[0] == "cstype";
        }
        if (kind == Kind::Other) return;
        each(line, kind, std::vector<std::string_view>(w.begin() + 1, w.end()));
    });
}

// An index the parser's atoi() reads whole: -?[1-9][0-9]*.
bool plain_index(std::string_view s, int64_t& out) {
    const size_t digits = s.size() - (!s.empty() && s[0] == '-');
    if (digits == 0 || digits > 12 || s[s.size() - digits] == '0' || s[0] == '+')
        return false;
    return parse_whole(s, out);
}

}  // namespace

std::vector<ObjVertex> check_obj_text(std::string_view text, const std::string& origin) {
    auto fail = [&](size_t line, const std::string& message) {
        throw SceneError(fmt::format("{}:{}: {}", origin, line, message));
    };
    // First pass: the numbers of each statement, and how many of each kind (a face may
    // name a later vertex).
    Counts total;
    std::vector<ObjVertex> vertices;
    for_each_statement(text, [&](size_t line, Kind kind,
                                 const std::vector<std::string_view>& w) {
        if (kind == Kind::Vertex) {
            size_t n = 0;
            double d = 0, xyz[3] = {0, 0, 0};
            while (n < w.size() && w[n][0] != '#') {
                if (!parse_whole(w[n], d) || !std::isfinite(d) ||
                    std::fabs(d) > std::numeric_limits<float>::max())
                    fail(line,
                         fmt::format("vertex coordinate '{}' is not a finite number",
                                     echo(w[n])));
                if (!counted(w[n]))  // the parser would skip the whole vertex
                    fail(line,
                         fmt::format("vertex coordinate '{}' must start with a digit "
                                     "or sign (write 0.5, not .5)",
                                     echo(w[n])));
                if (n < 3) xyz[n] = d;
                ++n;
            }
            for (size_t i = n; i < w.size(); ++i)
                if (counted(w[i]))
                    fail(line,
                         "a comment on a vertex line must not hold numbers (the "
                         "OBJ reader counts them as coordinates)");
            if (n != 3 && n != 4 && n != 6)
                fail(line,
                     fmt::format("a vertex needs 3 coordinates (4 with a weight, 6 with "
                                 "a colour), got {}",
                                 n));
            if (n == 4 && d == 0)  // the parser divides by it
                fail(line, "a vertex weight must not be 0");
            const double wt = n == 4 ? d : 1;
            vertices.push_back(
                {Vec3{float(xyz[0] / wt), float(xyz[1] / wt), float(xyz[2] / wt)}, line});
            ++total.v;
        } else if (kind == Kind::TexCoord) {
            size_t n = 0;
            for (std::string_view x : w) n += counted(x);
            if (n != 2 && n != 3)
                fail(line,
                     fmt::format("a texture coordinate needs 2 or 3 numbers, got {}", n));
            ++total.vt;
        } else if (kind == Kind::Normal) {
            ++total.vn;
        }
    });
    // Second pass: every index of a face, line or point refers to an existing element.
    Counts so_far;
    for_each_statement(text, [&](size_t line, Kind kind,
                                 const std::vector<std::string_view>& w) {
        if (kind == Kind::Vertex) ++so_far.v;
        if (kind == Kind::TexCoord) ++so_far.vt;
        if (kind == Kind::Normal) ++so_far.vn;
        if (kind != Kind::Element) return;
        for (const std::string_view corner : w) {
            // v, v/vt, v//vn or v/vt/vn.
            const char* what[3] = {"vertex", "texture coordinate", "normal"};
            const int64_t before[3] = {so_far.v, so_far.vt, so_far.vn};
            const int64_t all[3] = {total.v, total.vt, total.vn};
            size_t start = 0;
            for (int part = 0; part < 3; ++part) {
                size_t slash = corner.find('/', start);
                std::string_view s = corner.substr(start, slash - start);
                if (!s.empty() || part == 0) {
                    int64_t idx = 0;
                    // OBJ indices count from 1; negative ones count back from the
                    // element just before the line.
                    if (!plain_index(s, idx) || idx > all[part] || -idx > before[part])
                        fail(line,
                             fmt::format(
                                 "'{}' refers to no {} (the file has {} before this "
                                 "line and {} in all)",
                                 echo(corner), what[part], before[part], all[part]));
                }
                if (slash == std::string_view::npos) break;
                if (part == 2)
                    fail(line, fmt::format("'{}' has more than 3 indices", echo(corner)));
                start = slash + 1;
            }
        }
    });
    return vertices;
}

}  // namespace apm
