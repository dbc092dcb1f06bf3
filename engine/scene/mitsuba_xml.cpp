// Mitsuba 3 XML -> YAML scene text. What is read, how it maps and what is refused is in
// docs/SCENE_FORMAT.md, "Mitsuba 3 XML scenes"; keep the two in step.
//
// Every element and property is either converted, ignored with a warning (what steers
// only Mitsuba itself), or refused with an error naming the element and its line: after
// a plugin has taken the properties it knows, any left over is an error, so nothing is
// dropped without a word. Ranges (albedo in [0, 1], fov in (0, 180), ...) are left to
// the YAML loader, whose messages then name the XML line the value came from.

#include "engine/scene/mitsuba_xml.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <optional>
#include <pugixml.hpp>
#include <set>
#include <string_view>

#include "engine/scene/scene.h"
#include "engine/scene/text.h"
#include "engine/scene/transform.h"
#include "engine/scene/yaml_writer.h"

namespace apm {
namespace {

namespace fs = std::filesystem;
using Node = pugi::xml_node;

// Deeper nesting than a scene needs (scene > shape > bsdf > twosided > bsdf > rgb is 6):
// the same bound as the YAML loader's.
constexpr int kMaxXmlDepth = kMaxYamlDepth;
// A value after $parameter substitution: far more than any property needs, and a bound on
// what "$a$a$a..." could make of a long default.
constexpr size_t kMaxValueBytes = size_t(1) << 20;

// Mitsuba 3's named indices of refraction (its ior.h), by name.
const std::map<std::string_view, double> kNamedIor = {
    {"vacuum", 1.0},      {"helium", 1.00004},         {"hydrogen", 1.00013},
    {"air", 1.00028},     {"carbon dioxide", 1.00045}, {"water", 1.3330},
    {"acetone", 1.36},    {"ethanol", 1.361},          {"carbon tetrachloride", 1.461},
    {"glycerol", 1.4729}, {"benzene", 1.501},          {"silicone oil", 1.52045},
    {"bromine", 1.661},   {"water ice", 1.31},         {"fused quartz", 1.458},
    {"pyrex", 1.470},     {"acrylic glass", 1.49},     {"polypropylene", 1.49},
    {"bk7", 1.5046},      {"sodium chloride", 1.544},  {"amber", 1.55},
    {"pet", 1.5750},      {"diamond", 2.419},
};

// Smooth `plastic` is mapped as a `roughplastic` of this roughness (Phong has no delta
// lobe): exponent 2 / alpha^2 - 2 = 19998.
constexpr double kSmoothPlasticAlpha = 0.01;

const std::set<std::string_view> kPropertyTags = {"float",  "integer", "boolean",
                                                  "string", "rgb",     "spectrum",
                                                  "point",  "vector",  "transform"};

// A YAML material entry converted from one BSDF element (not the kernels' Material).
struct MaterialEntry {
    std::string name;
    std::string type;  // the YAML material type
    struct Value {
        std::string key, value;
        int line;
    };
    std::vector<Value> values;
    int line;  // of the BSDF element
};

class Converter {
  public:
    Converter(const std::string& xml, const std::string& origin, const MeshPathMap& paths)
        : xml_(xml), origin_(origin), mesh_path_(paths) {
        for (size_t i = 0; i < xml.size(); ++i)
            if (xml[i] == '\n') newlines_.push_back(i);
    }
    MitsubaYaml run();

  private:
    // The properties of one plugin element, by name, and its nested objects.
    struct Props {
        Node owner;
        std::map<std::string, Node> by_name;
        std::set<std::string> taken;
        std::vector<Node> objects;  // bsdf, emitter, ref, film, ... in file order
    };

    int line_of(ptrdiff_t offset) const {
        if (offset < 0) return 0;
        return int(std::upper_bound(newlines_.begin(), newlines_.end(), size_t(offset)) -
                   newlines_.begin()) +
               1;
    }
    int line_of(Node n) const { return line_of(n.offset_debug()); }
    [[noreturn]] void fail(Node n, const std::string& message) const {
        const int line = line_of(n);
        if (line == 0) throw SceneError(fmt::format("{}: {}", origin_, message));
        throw SceneError(fmt::format("{}:{}: {}", origin_, line, message));
    }
    void warn(Node n, const std::string& message) {
        warnings_.push_back(fmt::format("{}:{}: {}", origin_, line_of(n), message));
    }
    // How messages name an element: <shape type="sphere">, <float name="radius">.
    std::string tag(Node n) const {
        std::string s = fmt::format("<{}", echo(n.name()));
        for (const char* a : {"type", "name", "id"})
            if (n.attribute(a))
                s += fmt::format(" {}=\"{}\"", a, echo(n.attribute(a).value()));
        return s + ">";
    }

    std::string value(Node n, const char* attribute) const;
    bool has(Node n, const char* attribute) const { return bool(n.attribute(attribute)); }
    std::string required(Node n, const char* attribute) const {
        if (!has(n, attribute))
            fail(n, fmt::format("{} needs the attribute '{}'", tag(n), attribute));
        return value(n, attribute);
    }
    void allow_attributes(Node n, std::initializer_list<std::string_view> allowed) const;
    void no_children(Node n) const {
        for (Node c : n.children())
            fail(c.type() == pugi::node_element ? c : n,
                 fmt::format("{} cannot hold {}", tag(n),
                             c.type() == pugi::node_element ? tag(c) : "text"));
    }
    std::vector<double> numbers(Node n, const std::string& text) const;
    double number(Node n, const std::string& text) const;

    void check_depth(Node n, int depth) const;
    Props properties(Node plugin) const;
    std::optional<Node> take(Props& p, const std::string& name,
                             std::initializer_list<std::string_view> tags) const;
    double take_float(Props& p, const std::string& name, double fallback,
                      int* line = nullptr);
    std::array<double, 3> take_colour(Props& p, const std::string& name,
                                      std::array<double, 3> fallback,
                                      int* line = nullptr);
    std::array<double, 3> take_point(Props& p, const std::string& name,
                                     std::array<double, 3> fallback, int* line = nullptr);
    std::optional<std::string> take_string(Props& p, const std::string& name);
    bool take_bool(Props& p, const std::string& name, bool fallback);
    int take_int(Props& p, const std::string& name, int fallback, int* line = nullptr);
    Transform take_transform(Props& p, const std::string& name, int* line = nullptr);
    double take_ior(Props& p, const std::string& name, double fallback);
    void ignore(Props& p, const std::string& name, const std::string& why);
    void finish(const Props& p) const;

    Transform transform(Node n) const;
    Transform transform_step(Node n) const;
    std::array<double, 3> triple(Node n, double fallback) const;  // x, y, z or value

    void read_defaults(Node scene);
    void read_sensor(Node sensor);
    void read_shape(Node shape);
    void read_point_light(Node emitter);
    Node resolve_ref(Node ref) const;
    const MaterialEntry& material_of(Node bsdf);
    std::string unique_name(std::string name) {
        while (material_names_.count(name)) name += "'";
        material_names_.insert(name);
        return name;
    }
    MaterialEntry material_spec(Node bsdf, int depth);
    bool is_black_diffuse(Node bsdf);

    const std::string& xml_;
    std::string origin_;
    const MeshPathMap& mesh_path_;
    std::vector<size_t> newlines_;
    std::map<std::string, std::string> params_;     // <default> name -> value
    std::map<std::string, Node> ids_;               // top-level objects by id
    std::map<const void*, size_t> material_index_;  // BSDF element -> materials_
    std::vector<MaterialEntry> materials_;
    std::set<std::string> material_names_, used_materials_;
    std::vector<std::string> warnings_;
    std::string default_material_;
    bool have_sensor_ = false;
    YamlWriter image_, camera_, shapes_, lights_;
};

// An attribute's text with every $parameter replaced by its <default> value.
std::string Converter::value(Node n, const char* attribute) const {
    const std::string_view raw = n.attribute(attribute).value();
    std::string out;
    for (size_t i = 0; i < raw.size();) {
        if (raw[i] != '$') {
            out += raw[i++];
        } else {
            size_t j = i + 1;
            while (j < raw.size() &&
                   (std::isalnum(static_cast<unsigned char>(raw[j])) || raw[j] == '_'))
                ++j;
            const std::string name(raw.substr(i + 1, j - i - 1));
            if (name.empty())
                fail(n, fmt::format("{}: '$' in '{}' is not followed by a parameter name",
                                    tag(n), echo(raw)));
            const auto it = params_.find(name);
            if (it == params_.end())
                fail(n, fmt::format(
                            "{}: undefined parameter '${}' (no <default name=\"{}\">)",
                            tag(n), echo(name), echo(name)));
            out += it->second;
            i = j;
        }
        if (out.size() > kMaxValueBytes)
            fail(n, fmt::format("{}: attribute '{}' is longer than {} bytes after "
                                "$parameter substitution",
                                tag(n), attribute, kMaxValueBytes));
    }
    return out;
}

void Converter::allow_attributes(Node n,
                                 std::initializer_list<std::string_view> allowed) const {
    for (pugi::xml_attribute a : n.attributes())
        if (std::find(allowed.begin(), allowed.end(), std::string_view(a.name())) ==
            allowed.end())
            fail(n,
                 fmt::format("unsupported attribute '{}' of {}", echo(a.name()), tag(n)));
}

// Mitsuba's lists of numbers: separated by commas and/or white space.
std::vector<double> Converter::numbers(Node n, const std::string& text) const {
    std::vector<double> out;
    size_t i = 0;
    while (i < text.size()) {
        while (i < text.size() &&
               (text[i] == ',' || std::isspace(static_cast<unsigned char>(text[i]))))
            ++i;
        if (i == text.size()) break;
        size_t j = i;
        while (j < text.size() && text[j] != ',' &&
               !std::isspace(static_cast<unsigned char>(text[j])))
            ++j;
        double v = 0;
        const std::string_view token(text.data() + i, j - i);
        if (!parse_whole(token, v) || !std::isfinite(v))
            fail(n, fmt::format("{}: '{}' is not a finite number", tag(n), echo(token)));
        out.push_back(v);
        i = j;
    }
    return out;
}

double Converter::number(Node n, const std::string& text) const {
    const std::vector<double> v = numbers(n, text);
    if (v.size() != 1)
        fail(n, fmt::format("{} must hold one number, got '{}'", tag(n), echo(text)));
    return v[0];
}

void Converter::check_depth(Node n, int depth) const {
    if (depth > kMaxXmlDepth)
        fail(n, fmt::format("elements nested more than {} deep", kMaxXmlDepth));
    for (Node c : n.children()) check_depth(c, depth + 1);
}

Converter::Props Converter::properties(Node plugin) const {
    Props p;
    p.owner = plugin;
    for (Node c : plugin.children()) {
        if (c.type() != pugi::node_element)
            fail(plugin,
                 fmt::format("{} holds text, which Mitsuba's format does not have",
                             tag(plugin)));
        const std::string name = c.name();
        if (kPropertyTags.count(name)) {
            const std::string key = required(c, "name");
            if (!p.by_name.emplace(key, c).second)
                fail(c, fmt::format("property '{}' of {} is given twice", echo(key),
                                    tag(plugin)));
        } else if (name == "texture") {
            fail(c, fmt::format("{}: textures are not supported (apm-engine's materials "
                                "are uniform colours)",
                                tag(c)));
        } else {
            p.objects.push_back(c);
        }
    }
    return p;
}

std::optional<Node> Converter::take(Props& p, const std::string& name,
                                    std::initializer_list<std::string_view> tags) const {
    const auto it = p.by_name.find(name);
    if (it == p.by_name.end()) return std::nullopt;
    p.taken.insert(name);
    const Node n = it->second;
    if (std::find(tags.begin(), tags.end(), std::string_view(n.name())) == tags.end()) {
        std::vector<std::string_view> want(tags);
        std::string list;
        for (size_t i = 0; i < want.size(); ++i)
            list += fmt::format("{}<{}>", i ? (i + 1 == want.size() ? " or " : ", ") : "",
                                want[i]);
        fail(n, fmt::format("property '{}' of {} must be {}, got {}", echo(name),
                            tag(p.owner), list, tag(n)));
    }
    return n;
}

double Converter::take_float(Props& p, const std::string& name, double fallback,
                             int* line) {
    const auto n = take(p, name, {"float", "integer"});
    if (!n) return fallback;
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    if (line) *line = line_of(*n);
    return number(*n, required(*n, "value"));
}

int Converter::take_int(Props& p, const std::string& name, int fallback, int* line) {
    const auto n = take(p, name, {"integer"});
    if (!n) return fallback;
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    if (line) *line = line_of(*n);
    const std::string text = required(*n, "value");
    long long v = 0;
    if (!parse_whole(std::string_view(text), v) || v < INT32_MIN || v > INT32_MAX)
        fail(*n, fmt::format("{} must be an integer, got '{}'", tag(*n), echo(text)));
    return int(v);
}

std::array<double, 3> Converter::take_colour(Props& p, const std::string& name,
                                             std::array<double, 3> fallback, int* line) {
    const auto n = take(p, name, {"rgb", "spectrum", "float"});
    if (!n) {
        // A texture by reference (<ref name="reflectance" id="...">) is an object.
        for (Node o : p.objects)
            if (std::string_view(o.name()) == "ref" && value(o, "name") == name)
                fail(o, fmt::format("{}: property '{}' of {} refers to an object; only "
                                    "uniform colours are supported (no textures)",
                                    tag(o), echo(name), tag(p.owner)));
        return fallback;
    }
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    if (line) *line = line_of(*n);
    const std::string text = required(*n, "value");
    if (std::string_view(n->name()) == "spectrum" && text.find(':') != std::string::npos)
        fail(*n,
             fmt::format("{}: spectra given by wavelength are not supported (a single "
                         "value or <rgb> is)",
                         tag(*n)));
    const std::vector<double> v = numbers(*n, text);
    if (v.size() == 1) return {v[0], v[0], v[0]};
    if (v.size() == 3 && std::string_view(n->name()) == "rgb") return {v[0], v[1], v[2]};
    fail(*n, fmt::format(
                 "{} must hold {}, got '{}'", tag(*n),
                 std::string_view(n->name()) == "rgb" ? "1 or 3 numbers" : "one number",
                 echo(text)));
}

// x, y and z attributes (each defaulting to `fallback`), or one `value` of 1 or 3
// numbers.
std::array<double, 3> Converter::triple(Node n, double fallback) const {
    if (has(n, "value")) {
        if (has(n, "x") || has(n, "y") || has(n, "z"))
            fail(n, fmt::format("{} takes value or x, y, z, not both", tag(n)));
        const std::vector<double> v = numbers(n, value(n, "value"));
        if (v.size() == 1) return {v[0], v[0], v[0]};
        if (v.size() == 3) return {v[0], v[1], v[2]};
        fail(n, fmt::format("{} must hold 1 or 3 numbers, got {}", tag(n), v.size()));
    }
    std::array<double, 3> r{fallback, fallback, fallback};
    const char* axes[] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i)
        if (has(n, axes[i])) r[size_t(i)] = number(n, value(n, axes[i]));
    return r;
}

std::array<double, 3> Converter::take_point(Props& p, const std::string& name,
                                            std::array<double, 3> fallback, int* line) {
    const auto n = take(p, name, {"point", "vector"});
    if (!n) return fallback;
    allow_attributes(*n, {"name", "value", "x", "y", "z"});
    no_children(*n);
    if (line) *line = line_of(*n);
    return triple(*n, 0);
}

std::optional<std::string> Converter::take_string(Props& p, const std::string& name) {
    const auto n = take(p, name, {"string"});
    if (!n) return std::nullopt;
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    return required(*n, "value");
}

bool Converter::take_bool(Props& p, const std::string& name, bool fallback) {
    const auto n = take(p, name, {"boolean"});
    if (!n) return fallback;
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    const std::string v = required(*n, "value");
    if (v == "true") return true;
    if (v == "false") return false;
    fail(*n, fmt::format("{} must be true or false, got '{}'", tag(*n), echo(v)));
}

Transform Converter::take_transform(Props& p, const std::string& name, int* line) {
    const auto n = take(p, name, {"transform"});
    if (!n) return Transform();
    if (line) *line = line_of(*n);
    return transform(*n);
}

// An index of refraction: a number or one of Mitsuba's names.
double Converter::take_ior(Props& p, const std::string& name, double fallback) {
    const auto n = take(p, name, {"float", "string"});
    if (!n) return fallback;
    allow_attributes(*n, {"name", "value"});
    no_children(*n);
    const std::string text = required(*n, "value");
    if (std::string_view(n->name()) == "float") return number(*n, text);
    const auto it = kNamedIor.find(text);
    if (it == kNamedIor.end())
        fail(*n, fmt::format("{}: unknown index of refraction '{}' (a number or one of "
                             "Mitsuba's names such as bk7, water, air)",
                             tag(*n), echo(text)));
    return it->second;
}

void Converter::ignore(Props& p, const std::string& name, const std::string& why) {
    const auto it = p.by_name.find(name);
    if (it == p.by_name.end()) return;
    p.taken.insert(name);
    warn(it->second,
         fmt::format("{} of {} is ignored: {}", tag(it->second), tag(p.owner), why));
}

void Converter::finish(const Props& p) const {
    for (const auto& [name, n] : p.by_name)
        if (!p.taken.count(name))
            fail(n, fmt::format("unsupported property {} of {}", tag(n), tag(p.owner)));
}

// A <transform>: its steps applied in file order (each one left-multiplies, as
// Mitsuba's).
Transform Converter::transform(Node n) const {
    allow_attributes(n, {"name"});
    Transform t;
    for (Node step : n.children()) {
        if (step.type() != pugi::node_element)
            fail(n, fmt::format("{} holds text", tag(n)));
        t = t.then(transform_step(step));
    }
    if (!t.finite())
        fail(n, fmt::format("{}: its composed matrix is not finite", tag(n)));
    return t;
}

Transform Converter::transform_step(Node n) const {
    const std::string_view kind = n.name();
    no_children(n);
    if (kind == "translate") {
        allow_attributes(n, {"x", "y", "z", "value"});
        return Transform::translate(triple(n, 0));
    }
    if (kind == "scale") {
        allow_attributes(n, {"x", "y", "z", "value"});
        return Transform::scale(triple(n, 1));
    }
    if (kind == "rotate") {
        allow_attributes(n, {"x", "y", "z", "value", "angle"});
        const double angle = number(n, required(n, "angle"));
        const std::array<double, 3> axis = triple(n, 0);
        if (axis[0] == 0 && axis[1] == 0 && axis[2] == 0)
            fail(n, fmt::format("{}: the rotation axis is zero", tag(n)));
        return Transform::rotate(axis, angle);
    }
    if (kind == "matrix") {
        allow_attributes(n, {"value"});
        const std::vector<double> v = numbers(n, required(n, "value"));
        std::array<double, 16> rows{};
        if (v.size() == 16) {
            std::copy(v.begin(), v.end(), rows.begin());
        } else if (v.size() == 9) {  // a 3x3 linear part
            for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j)
                    rows[size_t(i * 4 + j)] = v[size_t(i * 3 + j)];
            rows[15] = 1;
        } else {
            fail(n,
                 fmt::format("{} must hold 16 (or 9) numbers, got {}", tag(n), v.size()));
        }
        const Transform t = Transform::from_rows(rows);
        if (!t.affine())
            fail(n,
                 fmt::format("{}: a projective matrix (its last row is not 0 0 0 1) is "
                             "not supported",
                             tag(n)));
        return t;
    }
    if (kind == "lookat") {
        allow_attributes(n, {"origin", "target", "up"});
        const auto vec = [&](const char* a, std::array<double, 3> fallback) {
            if (!has(n, a)) return fallback;
            const std::vector<double> v = numbers(n, value(n, a));
            if (v.size() != 3)
                fail(n, fmt::format("{}: '{}' must hold 3 numbers, got {}", tag(n), a,
                                    v.size()));
            return std::array<double, 3>{v[0], v[1], v[2]};
        };
        const auto o = vec("origin", {0, 0, 0}), target = vec("target", {0, 0, 1}),
                   up = vec("up", {0, 1, 0});
        const auto sub = [](std::array<double, 3> a, std::array<double, 3> b) {
            return std::array<double, 3>{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
        };
        const auto cross = [](std::array<double, 3> a, std::array<double, 3> b) {
            return std::array<double, 3>{a[1] * b[2] - a[2] * b[1],
                                         a[2] * b[0] - a[0] * b[2],
                                         a[0] * b[1] - a[1] * b[0]};
        };
        const auto unit = [&](std::array<double, 3> a, const char* what) {
            const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            if (!(l > 0) || !std::isfinite(l))
                fail(n, fmt::format("{}: {}", tag(n), what));
            return std::array<double, 3>{a[0] / l, a[1] / l, a[2] / l};
        };
        const auto dir = unit(sub(target, o), "target equals origin");
        const auto left = unit(cross(up, dir), "up is zero or parallel to the view");
        const auto new_up = cross(dir, left);
        // Mitsuba's lookat: the columns left, up, dir and the origin.
        return Transform::from_rows({left[0], new_up[0], dir[0], o[0],  //
                                     left[1], new_up[1], dir[1], o[1],  //
                                     left[2], new_up[2], dir[2], o[2],  //
                                     0, 0, 0, 1});
    }
    fail(n,
         fmt::format("unsupported transform step {} (expected translate, rotate, scale, "
                     "matrix or lookat)",
                     tag(n)));
}

std::string vec_text(std::array<double, 3> v) { return YamlWriter::list(v); }
std::array<double, 3> add(std::array<double, 3> a, std::array<double, 3> b) {
    return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}

void Converter::read_defaults(Node scene) {
    for (Node c : scene.children("default")) {
        allow_attributes(c, {"name", "value"});
        no_children(c);
        const std::string name = c.attribute("name").value();
        if (!has(c, "name") || !has(c, "value"))
            fail(c, "<default> needs the attributes 'name' and 'value'");
        if (name.empty() || !std::all_of(name.begin(), name.end(), [](char ch) {
                return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
            }))
            fail(c,
                 fmt::format("<default>: '{}' is not a parameter name (letters, digits "
                             "and _)",
                             echo(name)));
        if (!params_.emplace(name, c.attribute("value").value()).second)
            fail(c, fmt::format("<default name=\"{}\"> is given twice", echo(name)));
    }
}

Node Converter::resolve_ref(Node ref) const {
    allow_attributes(ref, {"id", "name"});
    no_children(ref);
    const std::string id = required(ref, "id");
    const auto it = ids_.find(id);
    if (it == ids_.end())
        fail(ref, fmt::format("<ref id=\"{}\"> refers to no object declared before it",
                              echo(id)));
    return it->second;
}

void Converter::read_sensor(Node sensor) {
    if (have_sensor_) {
        warn(sensor,
             fmt::format("{} is ignored: apm-engine renders the first sensor only",
                         tag(sensor)));
        return;
    }
    have_sensor_ = true;
    allow_attributes(sensor, {"type", "id", "name"});
    if (value(sensor, "type") != "perspective")
        fail(sensor,
             fmt::format("unsupported sensor {} (apm-engine's camera is a pinhole: "
                         "type=\"perspective\")",
                         tag(sensor)));
    Props p = properties(sensor);
    int width = 768, height = 576, film_line = line_of(sensor);
    int width_line = film_line, height_line = film_line;
    for (Node o : p.objects) {
        const std::string_view kind = o.name();
        if (kind == "sampler") {
            warn(o, fmt::format("{} is ignored: the sample counts are apm-engine's own "
                                "(sampling:, --mode)",
                                tag(o)));
        } else if (kind == "film") {
            allow_attributes(o, {"type", "id", "name"});
            if (value(o, "type") != "hdrfilm")
                fail(o, fmt::format("unsupported film {} (type=\"hdrfilm\" is)", tag(o)));
            film_line = width_line = height_line = line_of(o);
            Props f = properties(o);
            width = take_int(f, "width", width, &width_line);
            height = take_int(f, "height", height, &height_line);
            for (const char* k : {"pixel_format", "component_format", "file_format",
                                  "sample_border", "compensate", "banner"})
                ignore(f, k, "apm-engine writes its own outputs (docs/OUTPUTS.md)");
            for (Node fo : f.objects) {
                if (std::string_view(fo.name()) == "rfilter")
                    warn(fo, fmt::format("{} is ignored: apm-engine's pixel samples are "
                                         "uniform over the pixel (a box filter)",
                                         tag(fo)));
                else
                    fail(fo,
                         fmt::format("unsupported element {} in {}", tag(fo), tag(o)));
            }
            finish(f);
        } else {
            fail(o, fmt::format("unsupported element {} in {}", tag(o), tag(sensor)));
        }
    }
    int fov_line = line_of(sensor), world_line = line_of(sensor);
    if (!p.by_name.count("fov"))
        fail(sensor, fmt::format("{} needs <float name=\"fov\"> (focal_length is not "
                                 "supported)",
                                 tag(sensor)));
    const double fov = take_float(p, "fov", 0, &fov_line);
    const std::string axis = take_string(p, "fov_axis").value_or("x");
    const Transform m = take_transform(p, "to_world", &world_line);
    for (const char* k : {"near_clip", "far_clip"})
        ignore(p, k, "apm-engine's camera does not clip");
    finish(p);

    // The vertical field of view, from the axis Mitsuba measures it on.
    const double w = width, h = height;
    const double t = std::tan(fov * std::numbers::pi / 360);
    double tan_v = 0;
    if (axis == "y" || (axis == "smaller" && h <= w) || (axis == "larger" && h >= w))
        tan_v = t;
    else if (axis == "x" || axis == "smaller" || axis == "larger")
        tan_v = t * h / w;
    else if (axis == "diagonal")
        tan_v = t * h / std::sqrt(w * w + h * h);
    else
        fail(sensor,
             fmt::format("{}: fov_axis must be x, y, diagonal, smaller or larger, "
                         "got '{}'",
                         tag(sensor), echo(axis)));
    // (0, 180) or the loader reports the range, at the fov's line.
    const double vfov =
        fov > 0 && fov < 180 ? 360 / std::numbers::pi * std::atan(tan_v) : fov;

    // A pinhole camera's frame: a rotation, uniformly scaled at most, not mirrored.
    if (!(m.uniform_scale() > 0) || m.mirrors())
        fail(p.by_name.count("to_world") ? p.by_name.at("to_world") : sensor,
             fmt::format("the sensor's to_world must be a rotation and translation (a "
                         "uniform scale at most, no mirroring)"));
    const auto position = m.point({0, 0, 0});
    auto dir = m.vector({0, 0, 1});
    const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (double& c : dir) c /= len;

    // One <lookat>: its own target and up, as written (what the YAML camera means).
    std::array<double, 3> look_at = add(position, dir), up = m.vector({0, 1, 0});
    if (p.by_name.count("to_world")) {
        const Node world = p.by_name.at("to_world");
        const Node step = world.first_child();
        if (std::string_view(step.name()) == "lookat" && !step.next_sibling()) {
            const auto vec = [&](const char* a, std::array<double, 3> fallback) {
                if (!has(step, a)) return fallback;
                const std::vector<double> v = numbers(step, value(step, a));
                return std::array<double, 3>{v[0], v[1], v[2]};  // 3: transform() checked
            };
            look_at = vec("target", {0, 0, 1});
            up = vec("up", {0, 1, 0});
        }
    }

    image_.line(0, "image:", film_line);
    image_.entry(2, "width", std::to_string(width), width_line);
    image_.entry(2, "height", std::to_string(height), height_line);
    camera_.line(0, "camera:", line_of(sensor));
    camera_.entry(2, "position", vec_text(position), world_line);
    camera_.entry(2, "look_at", vec_text(look_at), world_line);
    camera_.entry(2, "up", vec_text(up), world_line);
    camera_.entry(2, "fov", YamlWriter::number(vfov), fov_line);
}

// Whether a BSDF is a black diffuse one (the absorber apm-engine's area lights are).
bool Converter::is_black_diffuse(Node bsdf) {
    const MaterialEntry& m = material_of(bsdf);
    if (m.type != "diffuse") return false;
    for (const auto& v : m.values)
        if (v.key == "albedo") return v.value == "[0, 0, 0]";
    return false;
}

const MaterialEntry& Converter::material_of(Node bsdf) {
    const auto it = material_index_.find(bsdf.internal_object());
    if (it != material_index_.end()) return materials_[it->second];
    MaterialEntry m = material_spec(bsdf, 0);
    m.line = line_of(bsdf);
    m.name = unique_name(has(bsdf, "id") ? std::string(bsdf.attribute("id").value())
                                         : fmt::format("{} (line {})", m.type, m.line));
    material_index_.emplace(bsdf.internal_object(), materials_.size());
    materials_.push_back(std::move(m));
    return materials_.back();
}

MaterialEntry Converter::material_spec(Node bsdf, int depth) {
    allow_attributes(bsdf, {"type", "id", "name"});
    const std::string type = required(bsdf, "type");
    Props p = properties(bsdf);
    MaterialEntry m;
    const auto colour = [&](const char* key, const char* prop,
                            std::array<double, 3> fallback) {
        int line = line_of(bsdf);
        const auto c = take_colour(p, prop, fallback, &line);
        m.values.push_back({key, vec_text(c), line});
    };
    const auto no_objects = [&] {
        for (Node o : p.objects)
            fail(o, fmt::format("unsupported element {} in {}", tag(o), tag(bsdf)));
    };
    if (type == "twosided") {
        // apm-engine's surfaces scatter alike on both sides: the inner BSDF as it is.
        if (p.objects.size() != 1 || depth > 8)
            fail(bsdf, fmt::format("{} must hold exactly one BSDF", tag(bsdf)));
        Node inner = p.objects[0];
        if (std::string_view(inner.name()) == "ref") inner = resolve_ref(inner);
        if (std::string_view(inner.name()) != "bsdf")
            fail(p.objects[0], fmt::format("{} must hold a BSDF, got {}", tag(bsdf),
                                           tag(p.objects[0])));
        finish(p);
        return material_spec(inner, depth + 1);
    }
    no_objects();
    if (type == "diffuse") {
        m.type = "diffuse";
        colour("albedo", "reflectance", {0.5, 0.5, 0.5});
    } else if (type == "conductor") {
        m.type = "mirror";
        const auto preset = take_string(p, "material");
        if (p.by_name.count("eta") || p.by_name.count("k") ||
            (preset && *preset != "none"))
            fail(bsdf, fmt::format("{}: only the perfect mirror (material=\"none\") is "
                                   "supported, not a metal's complex index of refraction",
                                   tag(bsdf)));
        colour("reflectance", "specular_reflectance", {1, 1, 1});
    } else if (type == "dielectric") {
        m.type = "dielectric";
        const double in = take_ior(p, "int_ior", kNamedIor.at("bk7"));
        const double out = take_ior(p, "ext_ior", kNamedIor.at("air"));
        if (!(out > 0)) fail(bsdf, fmt::format("{}: ext_ior must be > 0", tag(bsdf)));
        m.values.push_back({"ior", YamlWriter::number(in / out), line_of(bsdf)});
        int line = line_of(bsdf);
        const auto r = take_colour(p, "specular_reflectance", {1, 1, 1}, &line);
        if (r != std::array<double, 3>{1, 1, 1})
            fail(p.by_name.at("specular_reflectance"),
                 fmt::format("{}: specular_reflectance other than 1 is not supported "
                             "(apm-engine's dielectric reflects by Fresnel alone)",
                             tag(bsdf)));
        colour("tint", "specular_transmittance", {1, 1, 1});
    } else if (type == "plastic" || type == "roughplastic") {
        // docs/SCENE_FORMAT.md, "plastic -> phong".
        m.type = "phong";
        double alpha = kSmoothPlasticAlpha;
        if (type == "roughplastic") {
            const auto dist = take_string(p, "distribution").value_or("beckmann");
            if (dist != "beckmann" && dist != "ggx")
                fail(p.by_name.at("distribution"),
                     fmt::format("{}: distribution must be beckmann or ggx, got '{}'",
                                 tag(bsdf), echo(dist)));
            alpha = take_float(p, "alpha", 0.1);
            if (!(alpha > 0 && alpha <= 1))
                fail(p.by_name.count("alpha") ? p.by_name.at("alpha") : bsdf,
                     fmt::format("{}: alpha must be in (0, 1]", tag(bsdf)));
            p.taken.insert("sample_visible");  // sampling only: the image is the same
        }
        const double eta = take_ior(p, "int_ior", kNamedIor.at("polypropylene")) /
                           take_ior(p, "ext_ior", kNamedIor.at("air"));
        if (take_bool(p, "nonlinear", false))
            fail(p.by_name.at("nonlinear"),
                 fmt::format("{}: nonlinear=\"true\" has no Phong mapping", tag(bsdf)));
        const double f0 = std::pow((eta - 1) / (eta + 1), 2);
        int kd_line = line_of(bsdf), ks_line = line_of(bsdf);
        auto kd = take_colour(p, "diffuse_reflectance", {0.5, 0.5, 0.5}, &kd_line);
        auto ks = take_colour(p, "specular_reflectance", {1, 1, 1}, &ks_line);
        for (int i = 0; i < 3; ++i) {
            kd[size_t(i)] *= 1 - f0;
            ks[size_t(i)] *= f0;
        }
        m.values.push_back({"kd", vec_text(kd), kd_line});
        m.values.push_back({"ks", vec_text(ks), ks_line});
        m.values.push_back(
            {"exponent", YamlWriter::number(2 / (alpha * alpha) - 2), line_of(bsdf)});
    } else {
        fail(bsdf, fmt::format("unsupported BSDF {} (supported: diffuse, conductor, "
                               "dielectric, plastic, roughplastic, twosided)",
                               tag(bsdf)));
    }
    finish(p);
    return m;
}

void Converter::read_shape(Node shape) {
    allow_attributes(shape, {"type", "id", "name"});
    const std::string type = required(shape, "type");
    Props p = properties(shape);
    std::optional<Node> bsdf, emitter;
    for (Node o : p.objects) {
        const std::string_view kind = o.name();
        Node target = o;
        if (kind == "ref") {
            if (has(o, "name") && value(o, "name") != "bsdf")
                fail(o,
                     fmt::format("unsupported reference {} in {}", tag(o), tag(shape)));
            target = resolve_ref(o);
        }
        const std::string_view what = target.name();
        if (what == "bsdf") {
            if (bsdf) fail(o, fmt::format("{} has a second BSDF", tag(shape)));
            bsdf = target;
        } else if (what == "emitter" && kind != "ref") {
            if (emitter) fail(o, fmt::format("{} has a second emitter", tag(shape)));
            emitter = o;
        } else {
            fail(o, fmt::format("unsupported element {} in {}", tag(o), tag(shape)));
        }
    }
    int world_line = line_of(shape);
    const Transform m = take_transform(p, "to_world", &world_line);
    const bool flip = take_bool(p, "flip_normals", false);
    const std::string name =
        has(shape, "id") ? std::string(shape.attribute("id").value()) : std::string();

    if (emitter) {
        allow_attributes(*emitter, {"type", "id", "name"});
        const std::string etype = required(*emitter, "type");
        if (etype != "area")
            fail(*emitter,
                 fmt::format("unsupported emitter {} in {}", tag(*emitter), tag(shape)));
        if (type != "rectangle")
            fail(*emitter, fmt::format("{}: apm-engine's area lights are parallelograms: "
                                       "only a rectangle may emit, not {}",
                                       tag(*emitter), tag(shape)));
        Props e = properties(*emitter);
        for (Node o : e.objects)
            fail(o, fmt::format("unsupported element {} in {}", tag(o), tag(*emitter)));
        int radiance_line = line_of(*emitter);
        const auto radiance = take_colour(e, "radiance", {1, 1, 1}, &radiance_line);
        finish(e);
        finish(p);
        if (!bsdf || !is_black_diffuse(*bsdf))
            warn(shape,
                 fmt::format("the BSDF of the emitting {} is ignored: apm-engine's "
                             "area lights absorb all light that falls on them",
                             tag(shape)));
        std::array<double, 3> e1 = m.vector({2, 0, 0}), e2 = m.vector({0, 2, 0});
        if (m.mirrors() != flip) std::swap(e1, e2);  // the front stays the transformed +z
        const int at = line_of(*emitter);
        lights_.line(2, "- type: area", at);
        lights_.entry(4, "corner", vec_text(m.point({-1, -1, 0})), world_line);
        lights_.entry(4, "edge1", vec_text(e1), world_line);
        lights_.entry(4, "edge2", vec_text(e2), world_line);
        lights_.entry(4, "radiance", vec_text(radiance), radiance_line);
        return;
    }

    const int at = line_of(shape);
    static const std::map<std::string, std::string_view> kShapeTypes = {
        {"sphere", "sphere"},
        {"rectangle", "quad"},
        {"cube", "box"},
        {"obj", "mesh"},
        {"ply", "mesh"}};
    const auto kind = kShapeTypes.find(type);
    if (kind == kShapeTypes.end())
        fail(shape,
             fmt::format("unsupported shape {} (supported: sphere, rectangle, cube, "
                         "obj, ply)",
                         tag(shape)));
    shapes_.line(2, fmt::format("- type: {}", kind->second), at);
    if (!name.empty()) shapes_.entry(4, "name", YamlWriter::quote(name), at);
    if (flip && type != "rectangle")
        fail(p.by_name.at("flip_normals"),
             fmt::format("flip_normals of {} is not supported (of a rectangle it is)",
                         tag(shape)));
    if (type == "sphere") {
        int center_line = at, radius_line = at;
        const auto c = take_point(p, "center", {0, 0, 0}, &center_line);
        const double r = take_float(p, "radius", 1, &radius_line);
        shapes_.entry(4, "center", vec_text(c), center_line);
        shapes_.entry(4, "radius", YamlWriter::number(r), radius_line);
    } else if (type == "rectangle") {
        // [-1, 1]^2 in the xy plane, facing +z.
        shapes_.entry(4, "corner", "[-1, -1, 0]", at);
        shapes_.entry(4, "edge1", flip ? "[0, 2, 0]" : "[2, 0, 0]", at);
        shapes_.entry(4, "edge2", flip ? "[2, 0, 0]" : "[0, 2, 0]", at);
    } else if (type == "cube") {
        shapes_.entry(4, "min", "[-1, -1, -1]", at);
        shapes_.entry(4, "max", "[1, 1, 1]", at);
    } else if (type == "obj" || type == "ply") {
        int file_line = at;
        const auto file_node = take(p, "filename", {"string"});
        if (!file_node)
            fail(shape, fmt::format("{} needs <string name=\"filename\">", tag(shape)));
        file_line = line_of(*file_node);
        std::string file = *take_string(p, "filename");
        if (mesh_path_) file = mesh_path_(file);
        shapes_.entry(4, "file", YamlWriter::quote(file), file_line);
        if (!take_bool(p, "face_normals", false))
            warn(shape, fmt::format("{}: vertex normals are not used: apm-engine shades "
                                    "triangles flat (as face_normals=\"true\")",
                                    tag(shape)));
        p.taken.insert("flip_tex_coords");  // texture coordinates are not used
    } else {
        fail(shape,
             fmt::format("unsupported shape {} (supported: sphere, rectangle, cube, "
                         "obj, ply)",
                         tag(shape)));
    }
    finish(p);

    std::string material;
    if (bsdf) {
        material = material_of(*bsdf).name;
    } else {
        // Mitsuba's default BSDF: diffuse, reflectance 0.5.
        if (default_material_.empty()) {
            default_material_ = unique_name("default");
            materials_.push_back(
                {default_material_, "diffuse", {{"albedo", "[0.5, 0.5, 0.5]", at}}, at});
        }
        material = default_material_;
    }
    used_materials_.insert(material);
    shapes_.entry(4, "material", YamlWriter::quote(material), bsdf ? line_of(*bsdf) : at);
    if (p.by_name.count("to_world"))
        shapes_.entry(4, "transform",
                      fmt::format("{{matrix: {}}}", YamlWriter::list(m.rows())),
                      world_line);
}

void Converter::read_point_light(Node emitter) {
    Props p = properties(emitter);
    for (Node o : p.objects)
        fail(o, fmt::format("unsupported element {} in {}", tag(o), tag(emitter)));
    int position_line = line_of(emitter), world_line = position_line,
        intensity_line = position_line;
    auto position = take_point(p, "position", {0, 0, 0}, &position_line);
    if (p.by_name.count("to_world")) {
        if (p.by_name.count("position"))
            fail(emitter,
                 fmt::format("{} takes position or to_world, not both", tag(emitter)));
        position = take_transform(p, "to_world", &world_line).point({0, 0, 0});
        position_line = world_line;
    }
    const auto intensity = take_colour(p, "intensity", {1, 1, 1}, &intensity_line);
    finish(p);
    lights_.line(2, "- type: point", line_of(emitter));
    lights_.entry(4, "position", vec_text(position), position_line);
    lights_.entry(4, "intensity", vec_text(intensity), intensity_line);
}

MitsubaYaml Converter::run() {
    pugi::xml_document doc;
    const pugi::xml_parse_result parsed = doc.load_buffer(
        xml_.data(), xml_.size(), pugi::parse_default, pugi::encoding_utf8);
    if (!parsed) {
        const int line = line_of(parsed.offset);
        throw SceneError(fmt::format("{}:{}: XML syntax error: {}", origin_, line,
                                     parsed.description()));
    }
    Node scene;
    for (Node c : doc.children()) {
        if (c.type() != pugi::node_element) continue;
        if (scene || std::string_view(c.name()) != "scene")
            fail(c, fmt::format("a Mitsuba scene file holds one <scene> element, got {}",
                                tag(c)));
        scene = c;
    }
    if (!scene) throw SceneError(fmt::format("{}: no <scene> element", origin_));
    check_depth(scene, 1);
    allow_attributes(scene, {"version"});
    read_defaults(scene);

    for (Node c : scene.children()) {
        if (c.type() != pugi::node_element)
            fail(scene, "<scene> holds text, which Mitsuba's format does not have");
        const std::string_view kind = c.name();
        if (kind == "default") continue;
        if (has(c, "id")) {
            const std::string id = c.attribute("id").value();
            if (!ids_.emplace(id, c).second)
                fail(c, fmt::format("id '{}' is used twice", echo(id)));
        }
        if (kind == "integrator" || kind == "sampler" || kind == "rfilter") {
            warn(c, fmt::format("{} is ignored: apm-engine renders with its own "
                                "integrators and settings (--mode, sampling:)",
                                tag(c)));
        } else if (kind == "sensor") {
            read_sensor(c);
        } else if (kind == "bsdf") {
            material_of(c);  // checked now, written when a shape uses it
        } else if (kind == "shape") {
            read_shape(c);
        } else if (kind == "emitter") {
            allow_attributes(c, {"type", "id", "name"});
            const std::string type = required(c, "type");
            if (type == "point")
                read_point_light(c);
            else if (type == "area")
                fail(c, "<emitter type=\"area\"> belongs inside the <shape> that emits");
            else
                fail(c, fmt::format("unsupported emitter {} (supported: area, point{})",
                                    tag(c),
                                    type == "envmap" || type == "constant"
                                        ? "; apm-engine has no environment light"
                                        : ""));
        } else if (kind == "texture") {
            fail(c,
                 fmt::format("{}: textures are not supported (apm-engine's materials are "
                             "uniform colours)",
                             tag(c)));
        } else {
            fail(c, fmt::format("unsupported element {}", tag(c)));
        }
    }
    if (!have_sensor_) fail(scene, "the scene has no <sensor type=\"perspective\">");

    YamlWriter out;
    const auto append = [&](const YamlWriter& w) {
        std::string_view text = w.text();
        for (int source : w.sources()) {
            const size_t eol = text.find('\n');
            out.line(0, text.substr(0, eol), source);
            text.remove_prefix(eol + 1);
        }
    };
    append(image_);
    append(camera_);
    // Materials in order of first use; those only lights used are left out (the lights
    // are apm-engine's own black absorbers).
    out.line(0, "materials:", line_of(scene));
    for (const MaterialEntry& m : materials_) {
        if (!used_materials_.count(m.name)) continue;
        out.line(2, YamlWriter::quote(m.name) + ":", m.line);
        out.entry(4, "type", m.type, m.line);
        for (const auto& v : m.values) out.entry(4, v.key, v.value, v.line);
    }
    out.line(0, "shapes:", line_of(scene));
    append(shapes_);
    out.line(0, "lights:", line_of(scene));
    append(lights_);
    return {out.text(), out.sources(), warnings_};
}

}  // namespace

MitsubaYaml mitsuba_to_yaml(const std::string& xml, const std::string& origin,
                            const MeshPathMap& mesh_path) {
    return Converter(xml, origin, mesh_path).run();
}

std::string convert_mitsuba_file(const std::string& xml_path,
                                 const std::string& yaml_path) {
    load_scene(xml_path);  // every check, with the XML's lines; throws SceneError
    std::ifstream in(xml_path, std::ios::binary);
    const std::string xml{std::istreambuf_iterator<char>(in),
                          std::istreambuf_iterator<char>()};
    const fs::path xml_dir = fs::absolute(fs::path(xml_path)).parent_path();
    const fs::path yaml_dir = fs::absolute(fs::path(yaml_path)).parent_path();
    const MeshPathMap rebase = [&](const std::string& file) {
        if (fs::path(file).is_absolute()) return file;
        return (xml_dir / file).lexically_normal().lexically_relative(yaml_dir).string();
    };
    const MitsubaYaml y = mitsuba_to_yaml(xml, xml_path, rebase);
    return fmt::format(
               "# Converted from the Mitsuba 3 scene {} by apm-engine convert\n"
               "# (docs/SCENE_FORMAT.md, \"Mitsuba 3 XML scenes\").\n",
               fs::path(xml_path).filename().string()) +
           y.yaml;
}

bool is_mitsuba_xml_path(const std::string& path) {
    const std::string ext = fs::path(path).extension().string();
    return ext.size() == 4 && ext[0] == '.' && std::tolower(ext[1]) == 'x' &&
           std::tolower(ext[2]) == 'm' && std::tolower(ext[3]) == 'l';
}

}  // namespace apm
