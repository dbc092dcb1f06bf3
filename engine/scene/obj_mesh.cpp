// OBJ meshes: tinyobjloader parses; a scan of the text's lines first checks what
// tinyobjloader would take silently (`v nan nan nan` reads as 0 0 0, an index past
// INT_MAX wraps around through atoi), and remembers each vertex's line for messages.

#include "engine/scene/obj_mesh.h"

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>
#include <system_error>

#include "engine/scene/text.h"

namespace apm {
namespace {

// The lines of `text` as tinyobjloader reads them: ended by \n, \r or \r\n, each cut at a
// NUL byte (it reads lines as C strings).
template <class Each>
void for_each_line(std::string_view text, Each each) {
    size_t line = 0, pos = 0;
    while (pos < text.size()) {
        size_t end = std::min(text.find_first_of("\r\n", pos), text.size());
        std::string_view l = text.substr(pos, end - pos);
        each(++line, l.substr(0, l.find('\0')));
        const bool crlf =
            end + 1 < text.size() && text[end] == '\r' && text[end + 1] == '\n';
        pos = end + (crlf ? 2 : 1);
    }
}

// Splits a line into words separated by spaces and tabs (tinyobjloader's separators).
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

struct Counts {  // v, vt and vn lines
    int64_t v = 0, vt = 0, vn = 0;
};

// What the scan learns: every vertex's line, in the order tinyobjloader stores them.
struct Scan {
    std::vector<size_t> vertex_line;
};

Scan scan(std::string_view text, const std::string& origin) {
    auto fail = [&](size_t line, const std::string& message) {
        throw SceneError(fmt::format("{}:{}: {}", origin, line, message));
    };
    // First pass: how many vertices of each kind (a face may name a later vertex).
    Counts total;
    Scan out;
    for_each_line(text, [&](size_t line, std::string_view l) {
        auto w = words(l);
        if (w.empty()) return;
        if (w[0] == "v") {
            if (w.size() < 4)
                fail(line,
                     fmt::format("a vertex needs 3 coordinates, got {}", w.size() - 1));
            for (int i = 1; i <= 3; ++i) {
                double d = 0;
                if (!parse_whole(w[i], d) || !std::isfinite(d) ||
                    std::fabs(d) > std::numeric_limits<float>::max())
                    fail(line,
                         fmt::format("vertex coordinate '{}' is not a finite number",
                                     echo(w[i])));
            }
            out.vertex_line.push_back(line);
            ++total.v;
        } else if (w[0] == "vw") {
            // tinyobjloader converts its joint ids from float to int unchecked (undefined
            // behaviour for 1e30, found by tests/fuzz/obj_fuzz.cpp).
            fail(line, "'vw' (skin weights, a tinyobjloader extension) is not supported");
        } else if (w[0] == "vt") {
            ++total.vt;
        } else if (w[0] == "vn") {
            ++total.vn;
        }
    });
    // Second pass: every index of a face, line or point refers to an existing element.
    Counts so_far;
    for_each_line(text, [&](size_t line, std::string_view l) {
        auto w = words(l);
        if (w.empty()) return;
        if (w[0] == "v") ++so_far.v;
        if (w[0] == "vt") ++so_far.vt;
        if (w[0] == "vn") ++so_far.vn;
        if (w[0] != "f" && w[0] != "l" && w[0] != "p") return;
        for (size_t i = 1; i < w.size(); ++i) {
            // v, v/vt, v//vn or v/vt/vn.
            const std::string_view corner = w[i];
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
                    if (!parse_whole(s, idx) || idx == 0 || idx > all[part] ||
                        -idx > before[part])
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
    return out;
}

}  // namespace

std::vector<Triangle> triangles_from_obj(const std::string& text,
                                         const std::string& origin, Vec3 scale,
                                         Vec3 translate, int object) {
    const Scan lines = scan(text, origin);
    tinyobj::ObjReader reader;
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    // No .mtl is read (materials come from the scene file); the warning is ignored.
    if (!reader.ParseFromString(text, "", config)) {
        std::string why = reader.Error();
        while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back())))
            why.pop_back();
        throw SceneError(fmt::format("{}: {}", origin, echo(why)));
    }
    const auto& vertices = reader.GetAttrib().vertices;
    const size_t nv = vertices.size() / 3;
    if (nv != lines.vertex_line.size())  // the scan and the parser disagree: be safe
        throw SceneError(fmt::format("{}: cannot read the file's vertices", origin));
    auto vertex = [&](const tinyobj::index_t& idx) {
        if (idx.vertex_index < 0 || size_t(idx.vertex_index) >= nv)
            throw SceneError(fmt::format(
                "{}: a face refers to vertex {}, but the file has {} vertices", origin,
                int64_t(idx.vertex_index) + 1, nv));
        const size_t i = size_t(idx.vertex_index);
        const Vec3 v =
            Vec3{vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]} * scale +
            translate;
        for (int a = 0; a < 3; ++a)
            if (!(std::fabs(v[a]) <= float(kMaxCoordinate)))
                throw SceneError(fmt::format(
                    "{}:{}: vertex at [{}, {}, {}] after scale and translate is outside "
                    "the scene extent (|x| <= {:g})",
                    origin, lines.vertex_line[i], v.x, v.y, v.z, kMaxCoordinate));
        return v;
    };
    std::vector<Triangle> out;
    for (const auto& shape : reader.GetShapes()) {
        size_t offset = 0;
        for (unsigned char fv : shape.mesh.num_face_vertices) {
            if (offset + fv > shape.mesh.indices.size()) break;  // malformed: be safe
            if (fv == 3) {
                Triangle t{vertex(shape.mesh.indices[offset]),
                           vertex(shape.mesh.indices[offset + 1]),
                           vertex(shape.mesh.indices[offset + 2]), object};
                // Zero-area triangles (common in exported meshes) carry no surface and
                // would give the tracer a NaN normal: drop them.
                if (length(cross(t.v1 - t.v0, t.v2 - t.v0)) > 0) out.push_back(t);
            }
            offset += fv;
        }
    }
    if (out.empty()) throw SceneError(fmt::format("{} has no triangles", origin));
    return out;
}

}  // namespace apm
