// Scene files: YAML text -> --set overrides -> table-driven validation -> apm::Scene.
//
// The reference for users is docs/SCENE_FORMAT.md; keep it in step with the tables below.
// Every accepted key is listed exactly once, in a Field table (one per section, material
// type, shape type and light type). The same tables check the input, fill the structs of
// scene.h, and write Scene::settings back, so adding a key (or a whole section such as a
// future `adaptive:`) is one table row, or one table plus one row in sections().
//
// Everything is checked before anything expensive happens (mesh files are read last), and
// every problem becomes a SceneError "FILE:LINE:COL: message", or "--set PATH=VALUE:
// message" when the offending node came from a command-line override.

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <istream>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <variant>

#include "engine/scene/input_file.h"
#include "engine/scene/mesh_import.h"
#include "engine/scene/mitsuba_xml.h"
#include "engine/scene/scene.h"
#include "engine/scene/text.h"
#include "engine/scene/transform.h"

namespace apm {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// ---------------------------------------------------------------------------
// Enumerations: one name table per enum serves parsing, messages, settings and to_string.

template <class E>
struct Named {
    std::string_view name;
    E value;
};

constexpr Named<Mode> kModes[] = {{"adaptive", Mode::Adaptive},
                                  {"conventional", Mode::Conventional},
                                  {"reference", Mode::Reference}};
constexpr Named<IndirectEstimator> kIndirect[] = {
    {"direct", IndirectEstimator::Direct},
    {"final_gather", IndirectEstimator::FinalGather},
    {"auto", IndirectEstimator::Auto}};
constexpr Named<PhotonFilter> kFilters[] = {{"cone", PhotonFilter::Cone},
                                            {"none", PhotonFilter::None}};
constexpr Named<PassDecisions> kDecisions[] = {{"repredict", PassDecisions::Repredict},
                                               {"reuse", PassDecisions::Reuse}};
constexpr Named<MaterialType> kMaterialTypes[] = {
    {"diffuse", MaterialType::Diffuse},
    {"mirror", MaterialType::Mirror},
    {"dielectric", MaterialType::Dielectric},
    {"phong", MaterialType::Phong}};

// The name table of enumeration E.
template <class E>
std::span<const Named<E>> names_of() {
    if constexpr (std::is_same_v<E, Mode>)
        return kModes;
    else if constexpr (std::is_same_v<E, IndirectEstimator>)
        return kIndirect;
    else if constexpr (std::is_same_v<E, PhotonFilter>)
        return kFilters;
    else if constexpr (std::is_same_v<E, MaterialType>)
        return kMaterialTypes;
    else if constexpr (std::is_same_v<E, PassDecisions>)
        return kDecisions;
    else
        static_assert(sizeof(E) == 0, "an enumeration without a name table");
}

template <class E>
std::string_view name_of(E value) {
    for (const auto& n : names_of<E>())
        if (n.value == value) return n.name;
    return "?";
}

// "a, b or c", for "expected ..." messages.
std::string one_of(const std::vector<std::string_view>& names) {
    std::string s;
    for (size_t i = 0; i < names.size(); ++i) {
        if (i > 0) s += (i + 1 == names.size()) ? " or " : ", ";
        s += names[i];
    }
    return s;
}

// The names of a table whose entries have a `name` (enum names, shape or light types).
template <class Table>
std::string type_list(const Table& table) {
    std::vector<std::string_view> names;
    for (const auto& entry : table) names.push_back(entry.name);
    return one_of(names);
}

template <class E>
std::string one_of_enum() {
    return type_list(names_of<E>());
}

// ---------------------------------------------------------------------------
// Field tables.

// A constraint on a number (every component, for vectors), with its wording for messages.
struct Rule {
    bool (*ok)(double) = nullptr;  // null: any finite number
    const char* text = "";
};

constexpr Rule kAny{};
constexpr Rule kPositive{[](double v) { return v > 0; }, "> 0"};
constexpr Rule kNonNegative{[](double v) { return v >= 0; }, ">= 0"};
constexpr Rule kAtLeastOne{[](double v) { return v >= 1; }, ">= 1"};
constexpr Rule kUnit{[](double v) { return v >= 0 && v <= 1; }, "in [0, 1]"};
// Positions and lengths: within the scene extent (kMaxCoordinate).
constexpr Rule kCoordinate{[](double v) { return std::fabs(v) <= kMaxCoordinate; },
                           "within the scene extent, |x| <= 1e7"};
constexpr Rule kLength{[](double v) { return v > 0 && v <= kMaxCoordinate; },
                       "in (0, 1e7] (the scene extent)"};
constexpr Rule kOpenUnit{[](double v) { return v > 0 && v < 1; }, "in (0, 1)"};
constexpr Rule kPasses{[](double v) { return v >= 1 && v <= 1e6; }, "in [1, 1000000]"};
constexpr Rule kSeconds{[](double v) { return v >= 0 && v <= 1e7; },
                        "in [0, 1e7] seconds"};
constexpr Rule kLengthOrZero{[](double v) { return v >= 0 && v <= kMaxCoordinate; },
                             "in [0, 1e7] (the scene extent; 0 = automatic)"};
constexpr Rule kFov{[](double v) { return v > 0 && v < 180; }, "in (0, 180) degrees"};
// Image sides: an upper bound keeps a typo (an extra 0) from becoming a huge allocation.
constexpr Rule kImageSide{[](double v) { return v >= 1 && v <= 16384; }, "in [1, 16384]"};
// The m light samples are stratified on a sqrt(m) x sqrt(m) grid.
constexpr Rule kPerfectSquare{[](double v) {
                                  auto r = std::llround(std::sqrt(v));
                                  return v >= 1 && double(r * r) == v;
                              },
                              "a positive perfect square (1, 4, 9, 16, ...)"};

template <class T>
using Member =
    std::variant<int T::*, uint32_t T::*, float T::*, Vec3 T::*, std::string T::*,
                 bool T::*, Mode T::*, IndirectEstimator T::*, PhotonFilter T::*,
                 PassDecisions T::*, Transform T::*>;

// One key of one section. The value's YAML type follows from the member's C++ type:
// int / uint32_t: integer; float: number; Vec3: [x, y, z] (or a scalar if broadcast);
// std::string: scalar text; bool: true/false; enums: one of the enum's names;
// Transform: one step map or a list of them (Loader::transform_value).
template <class T>
struct Field {
    const char* key;
    Member<T> member;
    Rule rule = kAny;
    bool broadcast = false;  // Vec3: a scalar s stands for [s, s, s] (colours, scale)
    bool required = false;
};

template <class T>
using Fields = std::vector<Field<T>>;

// Top level, image:, camera:, photons:, sampling:, output:.
const Fields<Scene> kRootFields = {
    {.key = "mode", .member = &Scene::mode},
    {.key = "indirect", .member = &Scene::indirect},
    {.key = "seed", .member = &Scene::seed},
};
const Fields<Scene> kImageFields = {
    {.key = "width", .member = &Scene::width, .rule = kImageSide},
    {.key = "height", .member = &Scene::height, .rule = kImageSide},
};
const Fields<CameraSpec> kCameraFields = {
    {.key = "position", .member = &CameraSpec::position, .rule = kCoordinate},
    {.key = "look_at", .member = &CameraSpec::look_at, .rule = kCoordinate},
    {.key = "up", .member = &CameraSpec::up},
    {.key = "fov", .member = &CameraSpec::fov_deg, .rule = kFov},
};
const Fields<PhotonSettings> kPhotonFields = {
    // 0 photons is allowed for either map: it switches that map off.
    {.key = "caustic", .member = &PhotonSettings::caustic, .rule = kNonNegative},
    {.key = "global", .member = &PhotonSettings::global, .rule = kNonNegative},
    {.key = "k", .member = &PhotonSettings::k, .rule = kAtLeastOne},
    {.key = "max_radius", .member = &PhotonSettings::max_radius, .rule = kLength},
    {.key = "filter", .member = &PhotonSettings::filter},
    {.key = "cone_k", .member = &PhotonSettings::cone_k, .rule = kAtLeastOne},
    {.key = "max_bounces", .member = &PhotonSettings::max_bounces, .rule = kAtLeastOne},
};
const Fields<SamplingSettings> kSamplingFields = {
    {.key = "light_samples",
     .member = &SamplingSettings::light_samples,
     .rule = kPerfectSquare},
    {.key = "aa", .member = &SamplingSettings::aa, .rule = kAtLeastOne},
    {.key = "max_specular_depth",
     .member = &SamplingSettings::max_specular_depth,
     .rule = kNonNegative},
    {.key = "min_throughput", .member = &SamplingSettings::min_throughput, .rule = kUnit},
    {.key = "spp", .member = &SamplingSettings::spp, .rule = kAtLeastOne},
    {.key = "max_depth", .member = &SamplingSettings::max_depth, .rule = kNonNegative},
    {.key = "rr_depth", .member = &SamplingSettings::rr_depth, .rule = kNonNegative},
};
constexpr Rule kOrder{[](double v) { return v == 1 || v == 2; }, "1 or 2"};
constexpr Rule kSplit{[](double v) { return v >= 2; }, ">= 2"};
const Fields<AdaptiveSettings> kAdaptiveFields = {
    {.key = "photons", .member = &AdaptiveSettings::photons},
    {.key = "light", .member = &AdaptiveSettings::light},
    {.key = "aa", .member = &AdaptiveSettings::aa},
    {.key = "order", .member = &AdaptiveSettings::order, .rule = kOrder},
    {.key = "caustic", .member = &AdaptiveSettings::caustic, .rule = kNonNegative},
    {.key = "global", .member = &AdaptiveSettings::global, .rule = kNonNegative},
    {.key = "split", .member = &AdaptiveSettings::split, .rule = kSplit},
    {.key = "max_depth", .member = &AdaptiveSettings::max_depth, .rule = kNonNegative},
    {.key = "max_cells", .member = &AdaptiveSettings::max_cells, .rule = kNonNegative},
    {.key = "caustic_spread",
     .member = &AdaptiveSettings::caustic_spread,
     .rule = kNonNegative},
    {.key = "caustic_budget",
     .member = &AdaptiveSettings::caustic_budget,
     .rule = kNonNegative},
    {.key = "global_budget",
     .member = &AdaptiveSettings::global_budget,
     .rule = kNonNegative},
    {.key = "stop_levels",
     .member = &AdaptiveSettings::stop_levels,
     .rule = kNonNegative},
    {.key = "aa_midpoints", .member = &AdaptiveSettings::aa_midpoints},
    {.key = "highlight_threshold",
     .member = &AdaptiveSettings::highlight_threshold,
     .rule = kUnit},
};
const Fields<ProgressiveSettings> kProgressiveFields = {
    {.key = "passes", .member = &ProgressiveSettings::passes, .rule = kPasses},
    {.key = "time", .member = &ProgressiveSettings::time, .rule = kSeconds},
    {.key = "alpha", .member = &ProgressiveSettings::alpha, .rule = kOpenUnit},
    // 0: each map's mean k-nearest radius in pass 1.
    {.key = "radius", .member = &ProgressiveSettings::radius, .rule = kLengthOrZero},
    {.key = "decisions", .member = &ProgressiveSettings::decisions},
};
const Fields<GatherSettings> kGatherFields = {
    {.key = "rays", .member = &GatherSettings::rays, .rule = kPerfectSquare},
    {.key = "cache", .member = &GatherSettings::cache},
    {.key = "record_stride",
     .member = &GatherSettings::record_stride,
     .rule = kAtLeastOne},
    {.key = "cache_spacing",
     .member = &GatherSettings::cache_spacing,
     .rule = kAtLeastOne},
    {.key = "cache_threshold",
     .member = &GatherSettings::cache_threshold,
     .rule = kNonNegative},
};
const Fields<OutputSettings> kOutputFields = {
    {.key = "exposure", .member = &OutputSettings::exposure},
};

// Materials, by type. Reflectances are limited to [0, 1] because photon tracing uses them
// as Russian-roulette probabilities.
const std::map<MaterialType, Fields<MaterialSpec>> kMaterialFields = {
    {MaterialType::Diffuse,
     {{.key = "albedo",
       .member = &MaterialSpec::albedo,
       .rule = kUnit,
       .broadcast = true}}},
    {MaterialType::Mirror,
     {{.key = "reflectance",
       .member = &MaterialSpec::reflectance,
       .rule = kUnit,
       .broadcast = true}}},
    {MaterialType::Dielectric,
     {{.key = "ior", .member = &MaterialSpec::ior, .rule = kPositive},
      {.key = "tint", .member = &MaterialSpec::tint, .rule = kUnit, .broadcast = true}}},
    {MaterialType::Phong,
     {{.key = "kd", .member = &MaterialSpec::kd, .rule = kUnit, .broadcast = true},
      {.key = "ks", .member = &MaterialSpec::ks, .rule = kUnit, .broadcast = true},
      {.key = "exponent", .member = &MaterialSpec::exponent, .rule = kPositive}}},
};

// Shapes and lights are read into one flat record each; the type's table says which of
// its members that type accepts. Geometry keys are required: a shape without them is a
// typo.
struct ShapeSpec {
    Vec3 center, corner, edge1, edge2, min, max, translate;
    Vec3 scale{1.0f};
    float radius = 1;
    std::string material, name, file;
    Transform transform;  // after the entry's own geometry keys
};

enum class ShapeKind { Sphere, Quad, Box, Mesh };

struct ShapeType {
    std::string_view name;
    ShapeKind kind;
    Fields<ShapeSpec> fields;
};

// A key every entry of its type must have (a position or length, unless told).
template <class T, class M>
Field<T> required(const char* key, M T::*member, Rule rule = kCoordinate) {
    return {.key = key, .member = member, .rule = rule, .required = true};
}

const Field<ShapeSpec> kShapeMaterial{
    .key = "material", .member = &ShapeSpec::material, .required = true};
const Field<ShapeSpec> kShapeName{.key = "name", .member = &ShapeSpec::name};
const Field<ShapeSpec> kShapeTransform{.key = "transform",
                                       .member = &ShapeSpec::transform};

const std::vector<ShapeType> kShapeTypes = {
    {"sphere",
     ShapeKind::Sphere,
     {required("center", &ShapeSpec::center),
      required("radius", &ShapeSpec::radius, kLength), kShapeMaterial, kShapeName,
      kShapeTransform}},
    {"quad",
     ShapeKind::Quad,
     {required("corner", &ShapeSpec::corner), required("edge1", &ShapeSpec::edge1),
      required("edge2", &ShapeSpec::edge2), kShapeMaterial, kShapeName, kShapeTransform}},
    {"box",
     ShapeKind::Box,
     {required("min", &ShapeSpec::min), required("max", &ShapeSpec::max), kShapeMaterial,
      kShapeName, kShapeTransform}},
    {"mesh",
     ShapeKind::Mesh,
     {required("file", &ShapeSpec::file, kAny),
      {.key = "translate", .member = &ShapeSpec::translate, .rule = kCoordinate},
      // Positive only: a mirroring scale would silently flip the triangles' winding.
      {.key = "scale", .member = &ShapeSpec::scale, .rule = kLength, .broadcast = true},
      // Optional: without it each material of the file is an object of its own.
      {.key = "material", .member = &ShapeSpec::material},
      kShapeName,
      kShapeTransform}},
};

struct LightSpec {
    Vec3 corner, center, edge1, edge2, position;
    Vec3 radiance{1.0f}, intensity{1.0f};
};

enum class LightKind { Area, Point };

struct LightType {
    std::string_view name;  // the `type:` value
    std::string_view what;  // how messages name it
    LightKind kind;
    Fields<LightSpec> fields;
};

const std::vector<LightType> kLightTypes = {
    {"area",
     "area light",
     LightKind::Area,
     // corner and center are alternatives (exactly one): checked after reading.
     {{.key = "corner", .member = &LightSpec::corner, .rule = kCoordinate},
      {.key = "center", .member = &LightSpec::center, .rule = kCoordinate},
      required("edge1", &LightSpec::edge1),
      required("edge2", &LightSpec::edge2),
      {.key = "radiance",
       .member = &LightSpec::radiance,
       .rule = kNonNegative,
       .broadcast = true}}},
    {"point",
     "point light",
     LightKind::Point,
     {required("position", &LightSpec::position),
      {.key = "intensity",
       .member = &LightSpec::intensity,
       .rule = kNonNegative,
       .broadcast = true}}},
};

// ---------------------------------------------------------------------------
// Helpers.

// Shortest text that reads back as the same float (fmt would print a double's digits).
std::string fmt_float(float v) { return fmt::format("{}", v); }

// Shortest decimal text of a float, read back as a double: settings JSON then shows 0.1,
// not 0.10000000149011612.
double float_to_json(float v) {
    double d = 0;
    std::string s = fmt::format("{}", v);
    std::from_chars(s.data(), s.data() + s.size(), d);
    return d;
}

json vec_to_json(Vec3 v) {
    return json::array({float_to_json(v.x), float_to_json(v.y), float_to_json(v.z)});
}

std::string describe(const YAML::Node& n) {
    switch (n.Type()) {
        case YAML::NodeType::Null:
            return "nothing";
        case YAML::NodeType::Scalar:
            return n.Tag() == "!" ? fmt::format("the string \"{}\"", echo(n.Scalar()))
                                  : fmt::format("'{}'", echo(n.Scalar()));
        case YAML::NodeType::Sequence:
            return fmt::format("a list of {} {}", n.size(),
                               n.size() == 1 ? "item" : "items");
        case YAML::NodeType::Map:
            return "a map";
        default:
            return "an undefined value";
    }
}

// A quad or area light is degenerate when its edges are zero or (nearly) parallel.
bool degenerate(Vec3 e1, Vec3 e2) {
    float area = length(cross(e1, e2));
    return !(area > 1e-6f * length(e1) * length(e2)) || !std::isfinite(area);
}

std::string trim(std::string_view s) {
    auto b = s.find_first_not_of(" \t\r\n");
    if (b == std::string_view::npos) return {};
    auto e = s.find_last_not_of(" \t\r\n");
    return std::string(s.substr(b, e - b + 1));
}

std::vector<std::string> split_path(const std::string& path) {
    std::vector<std::string> parts;
    size_t start = 0;
    while (true) {
        size_t dot = path.find('.', start);
        parts.push_back(path.substr(start, dot - start));
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    return parts;
}

// How messages name the keys of a section ("photons.k") or of an entry ("radius of
// sphere").
struct Where {
    std::string name;  // "" is the top level
    bool section = true;
    std::string label(std::string_view key) const {
        if (name.empty()) return std::string(key);
        return section ? fmt::format("{}.{}", name, key)
                       : fmt::format("{} of {}", key, name);
    }
    std::string in() const { return name.empty() ? "at top level" : "in " + name; }
};

using Present = std::map<std::string, YAML::Node>;  // key -> its value node, as read

// ---------------------------------------------------------------------------
// Reading: YAML of one document and bounded depth (files: engine/scene/input_file.h).

// A read-only stream over a string, without the copy std::istringstream makes.
struct TextBuf : std::streambuf {
    explicit TextBuf(const std::string& s) {
        char* p = const_cast<char*>(s.data());
        setg(p, p, p + s.size());
    }
};

// yaml-cpp silently reads only the first of several documents, and nests up to 2000
// levels before it fails: this pass over the parser's events refuses both, with their
// position.
class StructureCheck : public YAML::EventHandler {
  public:
    void OnDocumentStart(const YAML::Mark& m) override {
        if (++documents_ > 1)
            throw YAML::ParserException(
                m, "a second YAML document starts here (a scene file holds one)");
    }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  const std::string&) override {}
    void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                         YAML::EmitterStyle::value) override {
        enter(m);
    }
    void OnSequenceEnd() override { --depth_; }
    void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                    YAML::EmitterStyle::value) override {
        enter(m);
    }
    void OnMapEnd() override { --depth_; }

  private:
    void enter(const YAML::Mark& m) {
        if (++depth_ > kMaxYamlDepth)
            throw YAML::ParserException(
                m, fmt::format("maps and lists nested more than {} deep", kMaxYamlDepth));
    }
    int documents_ = 0, depth_ = 0;
};

// Parses one YAML document; throws YAML::Exception.
YAML::Node parse_yaml(const std::string& text) {
    {
        TextBuf buf(text);
        std::istream in(&buf);
        YAML::Parser parser(in);
        StructureCheck check;
        while (parser.HandleNextDocument(check)) {
        }
    }
    TextBuf buf(text);
    std::istream in(&buf);
    return YAML::Load(in);
}

// ---------------------------------------------------------------------------
// Error reporting: where did a node come from?

class Reporter {
  public:
    // xml_lines: for YAML converted from Mitsuba XML, the XML line of each YAML line;
    // messages then name that line (engine/scene/mitsuba_xml.h).
    Reporter(std::string origin, const std::vector<Override>& overrides,
             const std::vector<int>* xml_lines = nullptr)
        : origin_(std::move(origin)), overrides_(overrides), xml_lines_(xml_lines) {}

    // Remembers n (and everything below it, keys included) as coming from override i.
    void adopt(const YAML::Node& n, size_t i) {
        adopted_.emplace_back(n, i);
        if (n.IsMap()) {
            for (auto it = n.begin(); it != n.end(); ++it) {
                adopt(it->first, i);
                adopt(it->second, i);
            }
        } else if (n.IsSequence()) {
            for (auto it = n.begin(); it != n.end(); ++it) adopt(*it, i);
        }
    }

    [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const {
        for (const auto& [node, i] : adopted_)
            if (node.is(at)) fail_override(i, message);
        fail_mark(at.Mark(), message);
    }

    [[noreturn]] void fail_mark(const YAML::Mark& m, const std::string& message) const {
        if (m.is_null() || m.line < 0)
            throw SceneError(fmt::format("{}: {}", origin_, message));
        if (xml_lines_) {
            const int line =
                size_t(m.line) < xml_lines_->size() ? (*xml_lines_)[m.line] : 0;
            if (line <= 0) throw SceneError(fmt::format("{}: {}", origin_, message));
            throw SceneError(fmt::format("{}:{}: {}", origin_, line, message));
        }
        throw SceneError(
            fmt::format("{}:{}:{}: {}", origin_, m.line + 1, m.column + 1, message));
    }

    [[noreturn]] void fail_override(size_t i, const std::string& message) const {
        throw SceneError(fmt::format("--set {}={}: {}", echo(overrides_[i].path),
                                     echo(overrides_[i].value), message));
    }

  private:
    std::string origin_;
    const std::vector<Override>& overrides_;
    std::vector<std::pair<YAML::Node, size_t>> adopted_;
    const std::vector<int>* xml_lines_;
};

// ---------------------------------------------------------------------------
// Overrides: edits of the YAML tree, made before any validation.

void apply_override(YAML::Node& root, const std::vector<Override>& overrides,
                    size_t index, Reporter& rep) {
    const Override& ov = overrides[index];
    YAML::Node value;
    try {
        value = parse_yaml(ov.value);
    } catch (const YAML::Exception& e) {
        rep.fail_override(index, fmt::format("value is not valid YAML: {}", echo(e.msg)));
    }
    std::vector<std::string> parts = split_path(ov.path);
    for (const auto& p : parts)
        if (p.empty()) rep.fail_override(index, "empty key in the path");

    if (root.IsNull()) root.reset(YAML::Node(YAML::NodeType::Map));
    if (!root.IsMap())
        rep.fail_override(index, "the scene file is not a map of sections");

    // Node::reset() rebinds `cur`; plain assignment would overwrite the node it refers
    // to.
    YAML::Node cur = root;
    std::string walked;  // the path so far, for messages
    for (size_t i = 0; i < parts.size(); ++i) {
        const std::string& key = parts[i];
        const bool last = i + 1 == parts.size();
        std::string here =
            walked.empty() ? "the top level" : fmt::format("'{}'", echo(walked));
        if (cur.IsSequence()) {
            // Sequences are indexed by number only (a string key would turn yaml-cpp's
            // sequence into a map).
            size_t idx = 0;
            if (!parse_whole(std::string_view(key), idx))
                rep.fail_override(index, fmt::format("{} is a list: '{}' is not an index",
                                                     here, echo(key)));
            if (idx >= cur.size())
                rep.fail_override(
                    index,
                    fmt::format("index {} is past the end of {} ({} {})", idx, here,
                                cur.size(), cur.size() == 1 ? "entry" : "entries"));
            if (last) {
                cur[idx] = value;
                rep.adopt(value, index);
            } else {
                YAML::Node next = cur[idx];
                cur.reset(next);
            }
        } else if (cur.IsMap()) {
            YAML::Node existing = cur[key];
            const bool is_new = !existing.IsDefined();
            YAML::Node next;
            if (last) {
                next = value;
            } else if (is_new || existing.IsNull()) {
                next = YAML::Node(YAML::NodeType::Map);  // missing intermediate map
            } else {
                next.reset(existing);
            }
            if (last || is_new || existing.IsNull()) {
                cur[key] = next;
                rep.adopt(next, index);
                if (is_new) {  // the key node is new too: errors about it name this --set
                    for (auto it = cur.begin(); it != cur.end(); ++it)
                        if (it->first.IsScalar() && it->first.Scalar() == key) {
                            rep.adopt(it->first, index);
                            break;
                        }
                }
            }
            cur.reset(next);
        } else {
            rep.fail_override(index,
                              fmt::format("{} is {}, not a map", here, describe(cur)));
        }
        walked += (walked.empty() ? "" : ".") + key;
    }
}

// ---------------------------------------------------------------------------
// The loader: reads the (overridden) tree into a Scene.

class Loader {
  public:
    Loader(Reporter& rep, fs::path base_dir)
        : rep_(rep), base_dir_(std::move(base_dir)) {}
    Scene run(const YAML::Node& root);
    // Scene::settings of a scene: every section's effective values.
    static json settings_of(const Scene& scene);

  private:
    // One top-level key: how to read it and, for settings sections, how to write it back.
    struct Section {
        std::string key;
        std::function<void(Loader&, const YAML::Node&)> read;
        std::function<json(const Scene&)> settings;  // empty: not part of Scene::settings
    };
    static const std::vector<Section>& sections();
    template <class T>
    static Section struct_section(std::string key, const Fields<T>& fields,
                                  T& (*target)(Scene&),
                                  void (*check)(Loader&, const YAML::Node&,
                                                const Present&, const T&) = nullptr);
    static Section value_section(const Field<Scene>& field);

    // Scalars and vectors.
    [[noreturn]] void fail(const YAML::Node& at, const std::string& m) const {
        rep_.fail(at, m);
    }
    double number(const YAML::Node& n, const std::string& label, Rule rule) const;
    long long integer(const YAML::Node& n, const std::string& label, Rule rule,
                      long long lo, long long hi) const;
    Vec3 vec3(const YAML::Node& n, const std::string& label, Rule rule,
              bool broadcast) const;
    Vec3d vec3d(const YAML::Node& n, const std::string& label, Rule rule,
                bool broadcast) const;
    Transform transform_value(const YAML::Node& n, const std::string& label) const;
    // transform_value into `out`, out of line: inlined into read_value<T>, GCC would
    // warn about the (never used) Transform member of every other T.
    [[gnu::noinline]] void read_transform(const YAML::Node& n, const std::string& label,
                                          Transform& out) const {
        out = transform_value(n, label);
    }
    Transform transform_step(const YAML::Node& n, const std::string& label) const;
    std::string text(const YAML::Node& n, const std::string& label) const;
    template <class E>
    E choice(const YAML::Node& n, const std::string& label) const;

    template <class T>
    void read_value(const Field<T>& f, const YAML::Node& v, const std::string& label,
                    T& out) const;
    template <class T>
    Present read_fields(const YAML::Node& map, const Where& where,
                        const Fields<T>& fields, T& out,
                        std::string_view discriminator = {}) const;
    template <class T>
    static json write_fields(const Fields<T>& fields, const T& in);

    // Collections.
    void read_materials(const YAML::Node& n);
    template <class Spec, class Table, class Each>
    void typed_entries(const YAML::Node& n, const char* list, const char* entry,
                       const char* example, const Table& table, Each each);
    void read_shapes(const YAML::Node& n);
    void read_lights(const YAML::Node& n);
    std::optional<YAML::Node> find_key(const YAML::Node& map, std::string_view key) const;
    template <class Table>
    const auto& find_type(const YAML::Node& t, std::string_view what,
                          const Table& types) const;
    int material_index(const YAML::Node& ref) const;
    Vec3 placed(const Vec3d& v, const YAML::Node& at, std::string_view what) const;
    Quad transformed(const Quad& q, const Transform& t, const YAML::Node& at,
                     std::string_view what) const;
    void load_meshes();
    static void check_camera(Loader& l, const YAML::Node& node, const Present& p,
                             const CameraSpec& c);

    Reporter& rep_;
    fs::path base_dir_;
    Scene scene_;
    std::vector<std::pair<std::string, YAML::Node>> material_names_;  // file order

    struct PendingMesh {
        std::string file;
        YAML::Node file_node;  // for messages
        Vec3 translate, scale;
        int object;
        bool file_materials;  // no `material:`: one object per material of the file
        Transform transform;
        std::optional<YAML::Node> transform_node;  // given: for messages
    };
    std::vector<PendingMesh> meshes_;
};

// The part of the scene a section fills: the scene itself (image:), or one member.
Scene& whole_scene(Scene& s) { return s; }
template <auto Member>
auto& member(Scene& s) {
    return s.*Member;
}

// Every top-level key, in processing order (materials before the shapes that name them).
const std::vector<Loader::Section>& Loader::sections() {
    static const std::vector<Section> list = {
        struct_section("image", kImageFields, &whole_scene),
        struct_section("camera", kCameraFields, &member<&Scene::camera>,
                       &Loader::check_camera),
        {"materials", &Loader::read_materials, {}},
        {"shapes", &Loader::read_shapes, {}},
        {"lights", &Loader::read_lights, {}},
        struct_section("photons", kPhotonFields, &member<&Scene::photons>),
        struct_section("sampling", kSamplingFields, &member<&Scene::sampling>),
        struct_section("adaptive", kAdaptiveFields, &member<&Scene::adaptive>),
        struct_section("progressive", kProgressiveFields, &member<&Scene::progressive>),
        struct_section("final_gather", kGatherFields, &member<&Scene::final_gather>),
        struct_section("output", kOutputFields, &member<&Scene::output>),
        value_section(kRootFields[0]),
        value_section(kRootFields[1]),
        value_section(kRootFields[2]),
    };
    return list;
}

template <class T>
Loader::Section Loader::struct_section(std::string key, const Fields<T>& fields,
                                       T& (*target)(Scene&),
                                       void (*check)(Loader&, const YAML::Node&,
                                                     const Present&, const T&)) {
    Section s;
    s.key = key;
    s.read = [key, &fields, target, check](Loader& l, const YAML::Node& node) {
        T& out = target(l.scene_);
        Present p = l.read_fields(node, Where{key, true}, fields, out);
        if (check) check(l, node, p, out);
    };
    s.settings = [&fields, target](const Scene& scene) {
        // target() only selects a member; nothing is written through it here.
        return write_fields(fields, target(const_cast<Scene&>(scene)));
    };
    return s;
}

Loader::Section Loader::value_section(const Field<Scene>& field) {
    Section s;
    s.key = field.key;
    s.read = [&field](Loader& l, const YAML::Node& node) {
        l.read_value(field, node, field.key, l.scene_);
    };
    s.settings = [&field](const Scene& scene) {
        return write_fields(Fields<Scene>{field}, scene)[field.key];
    };
    return s;
}

double Loader::number(const YAML::Node& n, const std::string& label, Rule rule) const {
    double v = 0;
    // A quoted scalar is a string, even if it looks like a number.
    if (!n.IsScalar() || n.Tag() == "!" || !parse_whole(std::string_view(n.Scalar()), v))
        fail(n, fmt::format("{} must be a number, got {}", label, describe(n)));
    if (!std::isfinite(v) || std::fabs(v) > std::numeric_limits<float>::max())
        fail(n, fmt::format("{} must be a finite number, got {}", label, describe(n)));
    if (rule.ok && !rule.ok(v))
        fail(n, fmt::format("{} must be {}, got {}", label, rule.text, echo(n.Scalar())));
    return v;
}

long long Loader::integer(const YAML::Node& n, const std::string& label, Rule rule,
                          long long lo, long long hi) const {
    long long v = 0;
    if (!n.IsScalar() || n.Tag() == "!" ||
        !parse_whole(std::string_view(n.Scalar()), v)) {
        double d = 0;
        bool numeric = n.IsScalar() && n.Tag() != "!" &&
                       parse_whole(std::string_view(n.Scalar()), d);
        if (numeric && std::isfinite(d) && d == std::floor(d))  // integral but too big
            fail(n, fmt::format("{} must be an integer in [{}, {}], got {}", label, lo,
                                hi, echo(n.Scalar())));
        fail(n, fmt::format("{} must be an integer, got {}", label, describe(n)));
    }
    if (rule.ok && !rule.ok(double(v)))
        fail(n, fmt::format("{} must be {}, got {}", label, rule.text, echo(n.Scalar())));
    if (v < lo || v > hi)
        fail(n, fmt::format("{} must be an integer in [{}, {}], got {}", label, lo, hi,
                            echo(n.Scalar())));
    return v;
}

Vec3d Loader::vec3d(const YAML::Node& n, const std::string& label, Rule rule,
                    bool broadcast) const {
    if (broadcast && n.IsScalar()) {
        const double s = number(n, label, rule);
        return {s, s, s};
    }
    if (!n.IsSequence())
        fail(n,
             fmt::format("{} must be {}, got {}", label,
                         broadcast ? "a number or a list [r, g, b]" : "a list [x, y, z]",
                         describe(n)));
    if (n.size() != 3)
        fail(n, fmt::format("{} must have 3 components, got {}", label, n.size()));
    Vec3d v{};
    for (size_t i = 0; i < 3; ++i) v[i] = number(n[i], label, rule);
    return v;
}

Vec3 Loader::vec3(const YAML::Node& n, const std::string& label, Rule rule,
                  bool broadcast) const {
    return to_vec3(vec3d(n, label, rule, broadcast));
}

// A shape's `transform:` (docs/SCENE_FORMAT.md, "Transforms"): one step, or a list of
// steps applied in order, the first listed first (Mitsuba's <transform> order).
Transform Loader::transform_value(const YAML::Node& n, const std::string& label) const {
    if (n.IsMap()) return transform_step(n, label);
    if (!n.IsSequence() || n.size() == 0)
        fail(n, fmt::format("{} must be a map like {{rotate: {{axis: [0, 1, 0], degrees: "
                            "90}}}} or a list of them, got {}",
                            label, describe(n)));
    Transform t;
    for (const YAML::Node& step : n) t = t.then(transform_step(step, label));
    if (!t.finite())
        fail(n, fmt::format("{} overflows: its composed matrix is not finite", label));
    return t;
}

Transform Loader::transform_step(const YAML::Node& n, const std::string& label) const {
    if (!n.IsMap() || n.size() != 1)
        fail(n, fmt::format(
                    "a step of {} must be a map of one key (translate, rotate, "
                    "scale or matrix), got {}",
                    label,
                    n.IsMap() ? fmt::format("a map of {} keys", n.size()) : describe(n)));
    const auto it = n.begin();
    const YAML::Node k = it->first;  // a copy: it-> yields a temporary
    const YAML::Node v = it->second;
    const std::string key = k.IsScalar() ? k.Scalar() : std::string();
    const std::string step = fmt::format("{} of {}", key, label);
    if (key == "translate")
        return Transform::translate(vec3d(v, step, kCoordinate, false));
    if (key == "scale") {
        const Vec3d s = vec3d(v, step, kAny, true);
        return Transform::scale(s);
    }
    if (key == "rotate") {
        if (!v.IsMap())
            fail(v,
                 fmt::format("{} must be a map {{axis: [x, y, z], degrees: d}}, got {}",
                             step, describe(v)));
        std::optional<Vec3d> axis;
        std::optional<double> degrees;
        for (auto r = v.begin(); r != v.end(); ++r) {
            const YAML::Node rk = r->first;
            const std::string name = rk.IsScalar() ? rk.Scalar() : std::string();
            if (name == "axis" && !axis)
                axis = vec3d(r->second, "axis of " + step, kAny, false);
            else if (name == "degrees" && !degrees)
                degrees = number(r->second, "degrees of " + step, kAny);
            else
                fail(rk,
                     fmt::format("unknown or repeated key {} in {} (expected axis and "
                                 "degrees)",
                                 describe(rk), step));
        }
        if (!axis || !degrees)
            fail(v,
                 fmt::format("missing key '{}' in {}", axis ? "degrees" : "axis", step));
        if ((*axis)[0] == 0 && (*axis)[1] == 0 && (*axis)[2] == 0)
            fail(v, fmt::format("axis of {} must not be zero", step));
        return Transform::rotate(*axis, *degrees);
    }
    if (key == "matrix") {
        if (!v.IsSequence() || v.size() != 16)
            fail(v, fmt::format("{} must be a list of 16 numbers (a 4x4 matrix, row by "
                                "row), got {}",
                                step, describe(v)));
        std::array<double, 16> rows{};
        for (size_t i = 0; i < 16; ++i) rows[i] = number(v[i], step, kAny);
        const Transform t = Transform::from_rows(rows);
        if (!t.affine())
            fail(v, fmt::format("{} must be affine: its last row must be [0, 0, 0, 1]",
                                step));
        return t;
    }
    fail(k, fmt::format("unknown step {} in {} (expected translate, rotate, scale or "
                        "matrix)",
                        describe(k), label));
}

std::string Loader::text(const YAML::Node& n, const std::string& label) const {
    if (!n.IsScalar())
        fail(n, fmt::format("{} must be a name, got {}", label, describe(n)));
    return n.Scalar();
}

template <class E>
E Loader::choice(const YAML::Node& n, const std::string& label) const {
    if (n.IsScalar())
        for (const auto& c : names_of<E>())
            if (c.name == n.Scalar()) return c.value;
    fail(n, fmt::format("{} must be {}, got {}", label, one_of_enum<E>(), describe(n)));
}

template <class T>
void Loader::read_value(const Field<T>& f, const YAML::Node& v, const std::string& label,
                        T& out) const {
    std::visit(
        [&](auto m) {
            using M = std::remove_cvref_t<decltype(out.*m)>;
            if constexpr (std::is_same_v<M, int>)
                out.*m = int(integer(v, label, f.rule, INT_MIN, INT_MAX));
            else if constexpr (std::is_same_v<M, uint32_t>)
                out.*m = uint32_t(integer(v, label, f.rule, 0, UINT32_MAX));
            else if constexpr (std::is_same_v<M, float>)
                out.*m = float(number(v, label, f.rule));
            else if constexpr (std::is_same_v<M, Vec3>)
                out.*m = vec3(v, label, f.rule, f.broadcast);
            else if constexpr (std::is_same_v<M, std::string>)
                out.*m = text(v, label);
            else if constexpr (std::is_same_v<M, Transform>)
                read_transform(v, label, out.*m);
            else if constexpr (std::is_same_v<M, bool>) {
                bool b = false;
                if (!v.IsScalar() || v.Tag() == "!" || !YAML::convert<bool>::decode(v, b))
                    fail(v, fmt::format("{} must be true or false, got {}", label,
                                        describe(v)));
                out.*m = b;
            } else
                out.*m = choice<M>(v, label);
        },
        f.member);
}

template <class T>
Present Loader::read_fields(const YAML::Node& map, const Where& where,
                            const Fields<T>& fields, T& out,
                            std::string_view discriminator) const {
    Present present;
    // An empty section (`photons:` with nothing below) means "all defaults".
    if (!map.IsNull()) {
        if (!map.IsMap())
            fail(map, fmt::format("{} must be a map of keys, got {}",
                                  where.name.empty() ? "the scene file" : where.name,
                                  describe(map)));
        for (auto it = map.begin(); it != map.end(); ++it) {
            const YAML::Node k = it->first;  // a copy: it-> yields a temporary
            if (!k.IsScalar())
                fail(k, fmt::format("keys must be names, got {} {}", describe(k),
                                    where.in()));
            const std::string key = k.Scalar();
            if (present.count(key))
                fail(k, fmt::format("duplicate key '{}' {}", echo(key), where.in()));
            present.emplace(key, it->second);
            if (key == discriminator) continue;  // read by the caller
            auto f = std::find_if(fields.begin(), fields.end(),
                                  [&](const Field<T>& x) { return key == x.key; });
            if (f == fields.end())
                fail(k, fmt::format("unknown key '{}' {}", echo(key), where.in()));
            read_value(*f, it->second, where.label(key), out);
        }
    }
    for (const auto& f : fields)
        if (f.required && !present.count(f.key))
            fail(map, fmt::format("missing key '{}' {}", f.key, where.in()));
    return present;
}

template <class T>
json Loader::write_fields(const Fields<T>& fields, const T& in) {
    json j = json::object();
    for (const auto& f : fields) {
        std::visit(
            [&](auto m) {
                using M = std::remove_cvref_t<decltype(in.*m)>;
                if constexpr (std::is_same_v<M, float>)
                    j[f.key] = float_to_json(in.*m);
                else if constexpr (std::is_same_v<M, Vec3>)
                    j[f.key] = vec_to_json(in.*m);
                else if constexpr (std::is_enum_v<M>)
                    j[f.key] = std::string(name_of(in.*m));
                else if constexpr (std::is_same_v<M, Transform>)
                    j[f.key] = (in.*m).rows();
                else
                    j[f.key] = in.*m;
            },
            f.member);
    }
    return j;
}

std::optional<YAML::Node> Loader::find_key(const YAML::Node& map,
                                           std::string_view key) const {
    for (auto it = map.begin(); it != map.end(); ++it)
        if (it->first.IsScalar() && it->first.Scalar() == key) return it->second;
    return std::nullopt;
}

// The entry of a type table (kMaterialTypes, kShapeTypes, kLightTypes) that a `type:`
// value names.
template <class Table>
const auto& Loader::find_type(const YAML::Node& t, std::string_view what,
                              const Table& types) const {
    if (!t.IsScalar())
        fail(t, fmt::format("{} type must be a name, got {}", what, describe(t)));
    for (const auto& entry : types)
        if (entry.name == t.Scalar()) return entry;
    fail(t, fmt::format("unknown {} type '{}' (expected {})", what, echo(t.Scalar()),
                        type_list(types)));
}

void Loader::check_camera(Loader& l, const YAML::Node& node, const Present& p,
                          const CameraSpec& c) {
    auto at = [&](const char* key) { return p.count(key) ? p.at(key) : node; };
    Vec3 dir = c.look_at - c.position;
    if (!(length(dir) > 0))
        l.fail(at("look_at"), "camera.look_at must differ from camera.position");
    if (!(length(c.up) > 0)) l.fail(at("up"), "camera.up must not be zero");
    // Sine of the angle between the view direction and up: the camera basis needs both.
    if (!(length(cross(normalize(dir), normalize(c.up))) > 1e-4f))
        l.fail(at("up"), "camera.up must not be parallel to the view direction");
}

void Loader::read_materials(const YAML::Node& n) {
    if (n.IsNull()) return;
    if (!n.IsMap())
        fail(n, fmt::format("materials must be a map of name: {{type: ..., ...}}, got {}",
                            describe(n)));
    for (auto it = n.begin(); it != n.end(); ++it) {
        const YAML::Node k = it->first;  // a copy: it-> yields a temporary
        const YAML::Node v = it->second;
        if (!k.IsScalar())
            fail(k, fmt::format("material names must be names, got {}", describe(k)));
        const std::string name = k.Scalar();
        for (const auto& [other, node] : material_names_)
            if (other == name)
                fail(k, fmt::format("duplicate material '{}'", echo(name)));
        const Where where{fmt::format("material '{}'", echo(name)), false};
        if (!v.IsMap() && !v.IsNull())
            fail(v, fmt::format(
                        "{} must be a map like {{type: diffuse, albedo: 0.8}}, got {}",
                        where.name, describe(v)));
        MaterialSpec m;
        m.name = name;
        // No `type:` means diffuse, the MaterialSpec default.
        if (v.IsMap())
            if (auto t = find_key(v, "type"))
                m.type = find_type(*t, "material", kMaterialTypes).value;
        read_fields(v, Where{fmt::format("{} ({})", where.name, name_of(m.type)), false},
                    kMaterialFields.at(m.type), m, "type");
        if (m.type == MaterialType::Phong) {
            Vec3 sum = m.kd + m.ks;
            if (sum.x > 1 || sum.y > 1 || sum.z > 1)
                fail(v,
                     fmt::format("kd + ks of {} must not exceed 1 in any channel (energy "
                                 "conservation), got [{}, {}, {}]",
                                 where.name, fmt_float(sum.x), fmt_float(sum.y),
                                 fmt_float(sum.z)));
        }
        material_names_.emplace_back(name, k);
        scene_.materials.push_back(m);
    }
}

int Loader::material_index(const YAML::Node& ref) const {
    const std::string& name = ref.Scalar();
    for (size_t i = 0; i < material_names_.size(); ++i)
        if (material_names_[i].first == name) return int(i);
    std::vector<std::string_view> names;
    for (const auto& [n, node] : material_names_) names.push_back(n);
    fail(ref, fmt::format("unknown material '{}' ({})", echo(name),
                          names.empty() ? "no materials are defined"
                                        : "defined: " + echo(one_of(names))));
}

// The entries of a `shapes:` or `lights:` list, each checked to be a map with a known
// `type:`, in file order: each(entry, its type's table row).
// The name an entry's messages use: its shape type, or its light's description.
std::string_view label_of(const ShapeType& t) { return t.name; }
std::string_view label_of(const LightType& t) { return t.what; }

template <class Spec, class Table, class Each>
void Loader::typed_entries(const YAML::Node& n, const char* list, const char* entry,
                           const char* example, const Table& table, Each each) {
    if (n.IsNull()) return;
    if (!n.IsSequence())
        fail(n,
             fmt::format("{} must be a list of entries like - {{type: {}, ...}}, got {}",
                         list, example, describe(n)));
    for (const YAML::Node& e : n) {
        if (!e.IsMap())
            fail(e, fmt::format("a {} must be a map like {{type: {}, ...}}, got {}",
                                entry, example, describe(e)));
        auto tn = find_key(e, "type");
        if (!tn)
            fail(e, fmt::format("missing key 'type' in {} (expected {})", entry,
                                type_list(table)));
        const auto& type = find_type(*tn, entry, table);
        Spec spec;
        Present p = read_fields(e, Where{std::string(label_of(type)), false}, type.fields,
                                spec, "type");
        each(e, type, spec, p);
    }
}

// A point or vector of a transformed shape, checked to be within the scene extent.
Vec3 Loader::placed(const Vec3d& v, const YAML::Node& at, std::string_view what) const {
    for (double c : v)
        if (!(std::fabs(c) <= kMaxCoordinate))
            fail(at, fmt::format("{} after the transform is outside the scene extent "
                                 "(|x| <= 1e7): [{}, {}, {}]",
                                 what, v[0], v[1], v[2]));
    return to_vec3(v);
}

// A parallelogram through the transform; a mirroring one swaps the edges, so that
// cross(edge1, edge2) stays the transformed normal (the front side stays the front).
Quad Loader::transformed(const Quad& q, const Transform& t, const YAML::Node& at,
                         std::string_view what) const {
    Quad r{placed(t.point(to_vec3d(q.corner)), at, fmt::format("{} corner", what)),
           placed(t.vector(to_vec3d(q.edge1)), at, fmt::format("{} edge", what)),
           placed(t.vector(to_vec3d(q.edge2)), at, fmt::format("{} edge", what)),
           q.object};
    if (t.mirrors()) std::swap(r.edge1, r.edge2);
    return r;
}

void Loader::read_shapes(const YAML::Node& n) {
    typed_entries<ShapeSpec>(
        n, "shapes", "shape", "sphere", kShapeTypes,
        [&](const YAML::Node& e, const ShapeType& type, const ShapeSpec& s,
            const Present& p) {
            const std::string kind(type.name);
            const int id = int(scene_.objects.size());
            Object obj;
            obj.kind = kind;
            obj.name = s.name.empty() ? fmt::format("{}#{}", kind, id) : s.name;
            // A mesh without `material:` takes its file's (load_meshes).
            obj.material = p.count("material") ? material_index(p.at("material")) : -1;
            scene_.objects.push_back(obj);

            const Transform& t = s.transform;
            const YAML::Node tn = p.count("transform") ? p.at("transform") : e;
            if (p.count("transform") && t.singular())
                fail(tn,
                     fmt::format("transform of {} is singular (the determinant of its "
                                 "linear part is {}): it flattens the shape",
                                 kind, t.determinant()));
            switch (type.kind) {
                case ShapeKind::Sphere: {
                    const double k = t.uniform_scale();
                    if (!(k > 0))
                        fail(tn,
                             "transform of sphere must scale uniformly (a rotation, "
                             "translation, mirror and one scale factor): a sphere "
                             "cannot be stretched or sheared");
                    const Vec3 center =
                        placed(t.point(to_vec3d(s.center)), tn, "sphere center");
                    const double radius = double(s.radius) * k;
                    if (!(radius <= kMaxCoordinate))
                        fail(tn, fmt::format("sphere radius after the transform is "
                                             "outside the scene extent (<= 1e7): {}",
                                             radius));
                    scene_.spheres.push_back({center, float(radius), id});
                    break;
                }
                case ShapeKind::Quad: {
                    if (degenerate(s.edge1, s.edge2))
                        fail(e, "degenerate quad: edge1 and edge2 are zero or parallel");
                    const Quad q =
                        transformed({s.corner, s.edge1, s.edge2, id}, t, tn, "quad");
                    if (degenerate(q.edge1, q.edge2))
                        fail(tn,
                             "degenerate quad after the transform: its edges are "
                             "parallel");
                    scene_.quads.push_back(q);
                    break;
                }
                case ShapeKind::Box: {
                    for (int a = 0; a < 3; ++a)
                        if (!(s.min[a] < s.max[a]))
                            fail(
                                p.at("max"),
                                fmt::format(
                                    "box max must be greater than min on every axis, but "
                                    "on {} max {} <= min {}",
                                    "xyz"[a], fmt_float(s.max[a]), fmt_float(s.min[a])));
                    // Six faces, each wound so that cross(edge1, edge2) points out of the
                    // box.
                    const Vec3 d = s.max - s.min;
                    const Vec3 ex{d.x, 0, 0}, ey{0, d.y, 0}, ez{0, 0, d.z};
                    const Vec3 lo = s.min;
                    for (const Quad& face : {Quad{lo, ez, ey, id},        // -x
                                             Quad{lo + ex, ey, ez, id},   // +x
                                             Quad{lo, ex, ez, id},        // -y
                                             Quad{lo + ey, ez, ex, id},   // +y
                                             Quad{lo, ey, ex, id},        // -z
                                             Quad{lo + ez, ex, ey, id}})  // +z
                        scene_.quads.push_back(transformed(face, t, tn, "box face"));
                    break;
                }
                case ShapeKind::Mesh: {
                    // Read last, after everything cheap has been checked.
                    PendingMesh m{s.file, p.at("file"),     s.translate, s.scale,
                                  id,     obj.material < 0, t,           {}};
                    if (p.count("transform")) m.transform_node = tn;
                    meshes_.push_back(m);
                    break;
                }
            }
        });
}

void Loader::read_lights(const YAML::Node& n) {
    typed_entries<LightSpec>(
        n, "lights", "light", "area", kLightTypes,
        [&](const YAML::Node& e, const LightType& type, const LightSpec& s,
            const Present& p) {
            auto at = [&](const char* key) { return p.count(key) ? p.at(key) : e; };
            if (type.kind == LightKind::Area) {
                if (p.count("corner") && p.count("center"))
                    fail(p.at("center"), "area light takes corner or center, not both");
                if (!p.count("corner") && !p.count("center"))
                    fail(e, "missing key 'corner' (or 'center') in area light");
                if (degenerate(s.edge1, s.edge2))
                    fail(e,
                         "degenerate area light: edge1 and edge2 are zero or parallel");
                if (!(s.radiance.x > 0 || s.radiance.y > 0 || s.radiance.z > 0))
                    fail(at("radiance"), "area light emits nothing: radiance is zero");
                Vec3 corner =
                    p.count("center") ? s.center - (s.edge1 + s.edge2) * 0.5f : s.corner;
                scene_.area_lights.push_back({corner, s.edge1, s.edge2, s.radiance});
            } else {
                if (!(s.intensity.x > 0 || s.intensity.y > 0 || s.intensity.z > 0))
                    fail(at("intensity"), "point light emits nothing: intensity is zero");
                scene_.point_lights.push_back({s.position, s.intensity});
            }
        });
}

void Loader::load_meshes() {
    for (const PendingMesh& m : meshes_) {
        fs::path file(m.file);
        if (file.is_relative()) file = base_dir_ / file;
        FileRead read = read_input_file(file);
        if (!read.problem.empty())
            fail(m.file_node,
                 fmt::format("mesh file '{}' {} (looked for '{}')", echo(m.file),
                             read.problem, echo(file.string())));
        const std::string origin = echo(file.string());
        // Messages follow the entry's position: "mesh FILE.obj:LINE: ...".
        auto mesh_fail = [&](const std::string& message) {
            fail(m.file_node, fmt::format("mesh {}", message));
        };
        MeshFile mesh;
        try {
            mesh = import_mesh(read.text, file, origin, m.file_materials);
        } catch (const SceneError& e) {
            mesh_fail(e.what());
        }
        const Object entry = scene_.objects[m.object];
        const std::string what = fmt::format("a vertex of mesh {}", echo(m.file));
        size_t triangles = 0;
        for (const MeshPart& part : mesh.parts) {
            std::vector<Triangle> kept;
            for (const Triangle& local : part.triangles) {
                Triangle t = local;
                for (Vec3* v : {&t.v0, &t.v1, &t.v2}) {
                    const Vec3 in_file = *v;
                    *v = *v * m.scale + m.translate;
                    // "FILE:LINE" where the format has lines (OBJ); looked up on
                    // failure only.
                    auto at = [&] {
                        const size_t line = mesh.line_of(in_file);
                        return line ? fmt::format("{}:{}", origin, line) : origin;
                    };
                    for (int a = 0; a < 3; ++a) {
                        if (!std::isfinite(in_file[a]))  // binary PLY, STL or glTF
                            mesh_fail(fmt::format("{}: vertex [{}, {}, {}] is not finite",
                                                  at(), in_file.x, in_file.y, in_file.z));
                        if (!(std::fabs((*v)[a]) <= float(kMaxCoordinate)))
                            mesh_fail(fmt::format(
                                "{}: vertex at [{}, {}, {}] after scale and translate is "
                                "outside the scene extent (|x| <= {:g})",
                                at(), v->x, v->y, v->z, kMaxCoordinate));
                    }
                    // After the mesh's own scale and translate.
                    if (m.transform_node)
                        *v = placed(m.transform.point(to_vec3d(*v)), *m.transform_node,
                                    what);
                }
                // A mirroring transform swaps two vertices so that the winding (the
                // front side) stays the same.
                if (m.transform_node && m.transform.mirrors()) std::swap(t.v1, t.v2);
                // Zero-area triangles (common in exported meshes) carry no surface and
                // would give the tracer a NaN normal: drop them.
                if (length(cross(t.v1 - t.v0, t.v2 - t.v0)) > 0) kept.push_back(t);
            }
            if (kept.empty()) continue;
            int object = m.object;
            if (m.file_materials) {
                if (!part.diffuse)
                    mesh_fail(fmt::format(
                        "{}: has triangles without a material (an OBJ face before any "
                        "usemtl, a PLY or STL file): give the mesh entry a material",
                        origin));
                const Vec3 kd = *part.diffuse;
                if (!(kd.x >= 0 && kd.x <= 1 && kd.y >= 0 && kd.y <= 1 && kd.z >= 0 &&
                      kd.z <= 1))
                    mesh_fail(fmt::format(
                        "{}: material '{}' has the diffuse colour [{}, {}, {}], outside "
                        "[0, 1]",
                        origin, echo(part.material), kd.x, kd.y, kd.z));
                // The first material takes the entry's object, each other one a new one.
                if (triangles > 0) {
                    object = int(scene_.objects.size());
                    scene_.objects.push_back(entry);
                }
                MaterialSpec mat;
                mat.name = fmt::format("{}/{}", entry.name, part.material);
                mat.albedo = kd;
                scene_.objects[object].name = mat.name;
                scene_.objects[object].material = int(scene_.materials.size());
                scene_.materials.push_back(mat);
            }
            triangles += kept.size();
            for (Triangle& t : kept) t.object = object;
            scene_.triangles.insert(scene_.triangles.end(), kept.begin(), kept.end());
        }
        if (triangles == 0) mesh_fail(fmt::format("{} has no triangles", origin));
    }
}

Scene Loader::run(const YAML::Node& root) {
    if (!root.IsMap() && !root.IsNull())
        fail(root, fmt::format("a scene file must be a map of sections (image:, camera:, "
                               "shapes:, ...), got {}",
                               describe(root)));

    // First pass: every top-level key must be known (and appear once).
    std::map<std::string, YAML::Node> given;
    if (root.IsMap()) {
        for (auto it = root.begin(); it != root.end(); ++it) {
            const YAML::Node k = it->first;  // a copy: it-> yields a temporary
            if (!k.IsScalar())
                fail(k,
                     fmt::format("keys must be names, got {} at top level", describe(k)));
            const std::string key = k.Scalar();
            if (given.count(key))
                fail(k, fmt::format("duplicate key '{}' at top level", echo(key)));
            const auto& secs = sections();
            if (std::none_of(secs.begin(), secs.end(),
                             [&](const Section& s) { return s.key == key; }))
                fail(k, fmt::format("unknown key '{}' at top level", echo(key)));
            given.emplace(key, it->second);
        }
    }
    // Then each section in the table's order.
    for (const Section& s : sections()) {
        auto it = given.find(s.key);
        if (it != given.end())
            s.read(*this, it->second);
        else if (!s.settings)  // absent collection
            s.read(*this, YAML::Node());
    }
    if (scene_.objects.empty())
        fail(given.count("shapes") ? given.at("shapes") : root, "scene has no shapes");
    if (scene_.area_lights.empty() && scene_.point_lights.empty())
        fail(given.count("lights") ? given.at("lights") : root, "scene has no lights");

    load_meshes();

    scene_.settings = settings_of(scene_);
    return std::move(scene_);
}

json Loader::settings_of(const Scene& scene) {
    json j = json::object();
    for (const Section& s : sections())
        if (s.settings) j[s.key] = s.settings(scene);
    return j;
}

Scene load_impl(const std::string& text, const std::string& origin,
                const fs::path& base_dir, const std::vector<Override>& overrides,
                const std::vector<int>* xml_lines = nullptr) {
    Reporter rep(origin, overrides, xml_lines);
    try {
        YAML::Node root;
        try {
            root = parse_yaml(text);
        } catch (const YAML::Exception& e) {  // the parser's own message and mark
            rep.fail_mark(e.mark, echo(e.msg));
        }
        for (size_t i = 0; i < overrides.size(); ++i)
            apply_override(root, overrides, i, rep);
        Loader loader(rep, base_dir);
        Scene scene = loader.run(root);
        scene.path = origin;
        // The keys set on the command line, so that one the render ignores can be named
        // in a warning (a file may hold both modes' budgets; --mode picks one).
        for (const auto& ov : overrides) scene.overridden_keys.insert(ov.path);
        return scene;
    } catch (const SceneError&) {
        throw;
    } catch (const YAML::Exception& e) {  // should not happen: every access is checked
        rep.fail_mark(e.mark, echo(e.msg));
    } catch (const std::exception& e) {
        throw SceneError(fmt::format("{}: {}", origin, echo(e.what())));
    }
}

// Mitsuba 3 XML: converted to YAML text, then read like any scene file.
Scene load_mitsuba(const std::string& xml, const std::string& origin,
                   const fs::path& base_dir, const std::vector<Override>& overrides) {
    const MitsubaYaml yaml = mitsuba_to_yaml(xml, origin);
    for (const std::string& w : yaml.warnings) spdlog::warn("{}", w);
    return load_impl(yaml.yaml, origin, base_dir, overrides, &yaml.xml_lines);
}

}  // namespace

Scene load_scene(const std::string& path, const std::vector<Override>& overrides) {
    FileRead file = read_input_file(path);
    if (!file.problem.empty())
        throw SceneError(fmt::format("{}: scene file {}", path, file.problem));
    if (is_mitsuba_xml_path(path))
        return load_mitsuba(file.text, path, fs::path(path).parent_path(), overrides);
    return load_impl(file.text, path, fs::path(path).parent_path(), overrides);
}

Scene load_mitsuba_scene_from_string(const std::string& xml, const std::string& origin,
                                     const std::vector<Override>& overrides) {
    return load_mitsuba(xml, origin, fs::path(), overrides);
}

Scene load_scene_from_string(const std::string& yaml, const std::string& origin,
                             const std::vector<Override>& overrides) {
    return load_impl(yaml, origin, fs::path(), overrides);
}

const nlohmann::json& default_settings() {
    static const json defaults = Loader::settings_of(Scene{});
    return defaults;
}

Override parse_override(const std::string& text) {
    const auto eq = text.find('=');
    if (eq == std::string::npos)
        throw SceneError(fmt::format(
            "--set {}: expected KEY.PATH=VALUE, e.g. image.width=150", echo(text)));
    Override ov{trim(std::string_view(text).substr(0, eq)), text.substr(eq + 1)};
    if (ov.path.empty())
        throw SceneError(
            fmt::format("--set {}: the key path before '=' is empty", echo(text)));
    for (const auto& part : split_path(ov.path))
        if (part.empty())
            throw SceneError(fmt::format("--set {}: empty key in the path '{}'",
                                         echo(text), echo(ov.path)));
    return ov;
}

const char* to_string(Mode m) { return name_of(m).data(); }
const char* to_string(IndirectEstimator e) { return name_of(e).data(); }
const char* to_string(PhotonFilter f) { return name_of(f).data(); }
const char* to_string(PassDecisions d) { return name_of(d).data(); }
const char* to_string(MaterialType t) { return name_of(t).data(); }

}  // namespace apm
