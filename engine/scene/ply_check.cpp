// PLY headers (Turk, "The PLY Polygon File Format", 1994): `format`, `element NAME N`
// and `property TYPE NAME` / `property list COUNT_TYPE VALUE_TYPE NAME` lines up to
// `end_header`.

#include "engine/scene/ply_check.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/scene/text.h"

namespace apm {
namespace {

std::vector<std::string_view> words(std::string_view l) {
    std::vector<std::string_view> out;
    size_t pos = 0;
    while (true) {
        pos = l.find_first_not_of(" \t\r", pos);
        if (pos == std::string_view::npos) return out;
        size_t end = l.find_first_of(" \t\r", pos);
        if (end == std::string_view::npos) end = l.size();
        out.push_back(l.substr(pos, end - pos));
        pos = end;
    }
}

// The bytes of a binary PLY scalar type; 1 for a name it does not know (Assimp refuses
// those itself).
uint64_t type_bytes(std::string_view t) {
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" ||
        t == "float32")
        return 4;
    if (t == "double" || t == "float64") return 8;
    return 1;
}

struct Property {
    bool list = false;
    uint64_t count_bytes = 0, value_bytes = 0;  // a list's count, then each value
};

struct Element {
    std::string_view name;
    uint64_t count = 0;
    size_t line = 0;
    std::vector<Property> properties;
};

// A binary file's count of list values: `bytes` little- or big-endian, unsigned (a
// negative signed count reads as huge and fails the size check).
uint64_t read_count(std::string_view b, uint64_t n, bool big_endian) {
    uint64_t v = 0;
    for (uint64_t i = 0; i < n; ++i) {
        const uint64_t byte = static_cast<unsigned char>(b[big_endian ? i : n - 1 - i]);
        v = (v << 8) | byte;
    }
    return v;
}

}  // namespace

void check_ply_header(std::string_view bytes, const std::string& origin) {
    std::vector<Element> elements;
    bool ascii = true, big_endian = false;
    size_t pos = 0, line = 0;
    while (true) {
        const size_t nl = bytes.find('\n', pos);
        // Assimp's reader loops forever without it.
        if (nl == std::string_view::npos)
            throw SceneError(
                fmt::format("{}: the header has no end_header line", origin));
        const auto w = words(bytes.substr(pos, nl - pos));
        pos = nl + 1;
        ++line;
        if (w.empty()) continue;
        if (w[0] == "end_header") break;
        if (w[0] == "format" && w.size() > 1) {
            ascii = w[1] == "ascii";
            big_endian = w[1] == "binary_big_endian";
        }
        if (w[0] == "element" && w.size() >= 3) {
            Element e{w[1], 0, line, {}};
            if (!parse_whole(w[2], e.count))
                throw SceneError(
                    fmt::format("{}:{}: element count '{}' is not a whole number", origin,
                                line, echo(w[2])));
            elements.push_back(e);
        }
        if (w[0] == "property" && !elements.empty()) {
            Property p;
            p.list = w.size() > 1 && w[1] == "list";
            p.count_bytes = type_bytes(w.size() > 2 ? w[p.list ? 2 : 1] : "");
            p.value_bytes = p.list ? type_bytes(w.size() > 3 ? w[3] : "") : 0;
            elements.back().properties.push_back(p);
        }
    }
    const std::string_view body = bytes.substr(pos);
    auto too_many = [&](const Element& e) {
        throw SceneError(fmt::format(
            "{}:{}: the header declares {} '{}' elements, more than the {} bytes after "
            "it hold",
            origin, e.line, e.count, echo(e.name), body.size()));
    };
    // At least: a binary element its properties' sizes (a list its count), an ASCII one
    // a digit and a separator a property.
    uint64_t needed = 0;
    for (const Element& e : elements) {
        uint64_t each = 0;
        for (const Property& p : e.properties) each += ascii ? 2 : p.count_bytes;
        each = std::max<uint64_t>(each, 1);
        if (e.count > (body.size() - needed) / each) too_many(e);
        needed += e.count * each;
    }
    // Then the exact size, list by list: Assimp's binary reader loops forever on a file
    // that ends early, and its ASCII reader takes the elements it finds.
    if (ascii) {
        size_t at = 0;
        auto token = [&](const Element& e) {
            at = body.find_first_not_of(" \t\r\n", at);
            if (at == std::string_view::npos) too_many(e);
            const size_t end = std::min(body.find_first_of(" \t\r\n", at), body.size());
            const std::string_view t = body.substr(at, end - at);
            at = end;
            return t;
        };
        for (const Element& e : elements)
            for (uint64_t i = 0; i < e.count; ++i)
                for (const Property& p : e.properties) {
                    const std::string_view t = token(e);
                    uint64_t n = 0;
                    if (!p.list) continue;
                    if (!parse_whole(t, n))
                        throw SceneError(
                            fmt::format("{}: a '{}' element's list length '{}' is not a "
                                        "whole number",
                                        origin, echo(e.name), echo(t)));
                    for (uint64_t k = 0; k < n; ++k) token(e);
                }
        return;
    }
    uint64_t at = 0;
    for (const Element& e : elements)
        for (uint64_t i = 0; i < e.count; ++i)
            for (const Property& p : e.properties) {
                if (p.count_bytes > body.size() - at) too_many(e);
                if (!p.list) {
                    at += p.count_bytes;
                    continue;
                }
                const uint64_t n = read_count(body.substr(at), p.count_bytes, big_endian);
                at += p.count_bytes;
                if (n > (body.size() - at) / p.value_bytes) too_many(e);
                at += n * p.value_bytes;
            }
}

}  // namespace apm
