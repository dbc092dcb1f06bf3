#include "engine/render/resource_plan.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "apm/abi.h"
#include "engine/output/layers.h"
#include "engine/photon/photon_map.h"
#include "engine/render/eye_pass.h"

namespace apm {

namespace {

// ---- Calibration: the shipped scenes' stats and peak RSS in both modes
// (tests/bench/memory_estimate.py; docs/PERFORMANCE.md, "Resource plan") ----
// PoCL, OpenImageIO, Embree and the compiled kernels: the peak RSS of a 4 x 4 render.
constexpr double kRuntimeBytes = 233e6;
// Photons stored per emitted path (global: 2.0-2.5 in closed rooms, 0.2-0.8 in open
// scenes; caustic: at most one) and rays per path, the refinement's predicted paths
// included.
constexpr double kStoredPerGlobalPath = 2.5, kStoredPerCausticPath = 1.0;
constexpr double kRaysPerGlobalPath = 2.8, kRaysPerCausticPath = 2.0;
constexpr double kPredictionRaysPerPath = 1.0;
// Of the global photons, those with a diffuse bounce behind them (the indirect map),
// and the bytes per photon of a map beside its record: nanoflann's index array and node
// pool, and the stored-to-given index (photons.map_bytes).
constexpr double kIndirectShare = 0.6;
constexpr double kTreeBytesPerPhoton = 15;
// Adaptive refinement: the share of coarse cells queued at level 0 (global 0.01-0.2,
// caustic 0.3-1.7). Edges are curves in the emission domain, so a refined cell has
// about `split` of its split^2 children refined again.
constexpr double kQueuedShare[2] = {0.6, 0.08};  // caustic, global
// The eye pass: the share of pixels adaptive AA supersamples (0.02-0.17), of shading
// points adaptive light sampling oversamples (0.1), shading points per sub-sample
// and eye rays per sub-sample (the specular chain).
constexpr double kAaShare = 0.05, kLightShare = 0.1;
constexpr double kHitsPerSample = 0.95, kEyeRaysPerSample = 1.2;
// Seconds on the reference machine (2 cores; the ETA uses their ratios only): a
// photon ray with its read-back and sort, an eye or shadow ray, a gather (k = 100),
// a kd-tree's n log2 n.
constexpr double kSecondsPerPhotonRay = 2.5e-7, kSecondsPerRay = 5e-8;
constexpr double kSecondsPerGather = 2e-6, kSecondsPerTreeStep = 9e-9;

// Bytes of ShadingCounts per pixel (eye_pass.h: five ints).
constexpr double kCountsBytesPerPixel = 5 * sizeof(int);

bool specular(MaterialType t) {
    return t == MaterialType::Mirror || t == MaterialType::Dielectric;
}

// Photon paths of one map: the coarse cells plus the children refinement adds, as
// expected and at most (up to adaptive.max_cells).
struct MapPaths {
    double coarse = 0, expected = 0, bound = 0;
};

MapPaths map_paths(const EmissionSettings& es, int cells, double queued_share) {
    MapPaths p;
    p.coarse = p.expected = p.bound = cells;
    if (!es.refine || es.max_depth <= 0 || cells <= 0) return p;
    const double s = es.split, cap = es.max_cells;
    // Level d (from 1) has cells * share * s^2 * s^(d-1) children.
    double children = 0, level = cells * queued_share * s * s;
    for (int d = 1; d <= es.max_depth && children < cap; ++d, level *= s)
        children += level;
    p.expected = cells + std::min(children, cap);
    // The theoretical (s^2)^depth growth, under the cap.
    double all = 0, full = cells;
    for (int d = 1; d <= es.max_depth && all < cap; ++d) all += (full *= s * s);
    p.bound = cells + std::min(all, cap);
    return p;
}

std::string pretty(double v) {
    if (v >= 1e9) return fmt::format("{:.3g}G", v / 1e9);
    if (v >= 1e6) return fmt::format("{:.3g}M", v / 1e6);
    return fmt::format("{:.0f}", v);
}

}  // namespace

double WorkEstimate::photons_cost() const { return photon_rays * kSecondsPerPhotonRay; }
double WorkEstimate::kdtree_cost() const {
    return photons_stored * std::log2(photons_stored + 2) * kSecondsPerTreeStep;
}
double WorkEstimate::eye_cost() const {
    return (eye_rays + shadow_rays) * kSecondsPerRay + gathers * kSecondsPerGather;
}

ResourceEstimate estimate_resources(const RenderPlan& plan, const Scene& scene) {
    const EmissionSettings& es = plan.emission;
    const EyeSettings& eye = plan.eye;
    const bool adaptive_budget = es.refine;
    const double px = double(plan.width) * plan.height;
    const std::string image =
        fmt::format("image.width x image.height = {} x {}", plan.width, plan.height);

    // ---- Photons: the caustic map only where a specular object can be aimed at ----
    bool targets = false;
    for (const Object& o : scene.objects)
        targets = targets || specular(scene.materials[o.material].type);
    const bool lights = !scene.area_lights.empty() || !scene.point_lights.empty();
    const MapPaths caustic =
        map_paths(es, targets && lights ? es.caustic : 0, kQueuedShare[0]);
    const MapPaths global = map_paths(es, lights ? es.global : 0, kQueuedShare[1]);
    auto key = [&](const char* map) {
        return fmt::format("{}.{}", adaptive_budget ? "adaptive" : "photons", map);
    };
    auto photon_setting = [&](const char* map, int cells) {
        std::string s = fmt::format("{} = {}", key(map), cells);
        if (adaptive_budget)
            s += fmt::format(" (adaptive.split {}, max_depth {}, max_cells {})", es.split,
                             es.max_depth, es.max_cells);
        return s;
    };
    const double P = sizeof(abi::Photon);
    const MemoryItem caustic_photons{
        "caustic photons", caustic.expected * kStoredPerCausticPath * P,
        caustic.bound * kStoredPerCausticPath * P, photon_setting("caustic", es.caustic),
        adaptive_budget ? "adaptive.caustic or adaptive.max_cells" : "photons.caustic"};
    const MemoryItem global_photons{
        "global photons", global.expected * kStoredPerGlobalPath * P,
        global.bound * kStoredPerGlobalPath * P, photon_setting("global", es.global),
        adaptive_budget ? "adaptive.global or adaptive.max_cells" : "photons.global"};
    // The largest launch (photon_tracer.cpp): its cells on the host and the device,
    // the kernel's photon and key buffers (as far as they are written) and their
    // read-back copies with the sort's index.
    auto launch_bytes = [&](double cells, double per_path) {
        return cells * 2 * sizeof(abi::PhotonCell) +
               cells * per_path * (2 * (P + sizeof(uint64_t)) + sizeof(uint32_t));
    };
    const bool g_larger =
        global.bound * kStoredPerGlobalPath >= caustic.bound * kStoredPerCausticPath;
    const MemoryItem& big = g_larger ? global_photons : caustic_photons;
    const MapPaths& big_paths = g_larger ? global : caustic;
    const double per_path = g_larger ? kStoredPerGlobalPath : kStoredPerCausticPath;
    // Refinement's largest launch is one level's children, under the cap.
    const double widest = std::max(big_paths.coarse, big_paths.bound - big_paths.coarse);
    const MemoryItem trace{"photon trace buffers",
                           launch_bytes(big_paths.coarse, per_path),
                           launch_bytes(widest, per_path), big.setting, big.lower};
    const double tree = P + kTreeBytesPerPhoton;
    const double c_stored = caustic.expected * kStoredPerCausticPath,
                 g_stored = global.expected * kStoredPerGlobalPath;
    const double c_bound = caustic.bound * kStoredPerCausticPath,
                 g_bound = global.bound * kStoredPerGlobalPath;
    const MemoryItem maps{
        "photon maps (kd-trees)", (c_stored + kIndirectShare * g_stored) * tree,
        (c_bound + kIndirectShare * g_bound) * tree, big.setting, big.lower};

    // ---- Image: the frame's layers, the eye pass's counts, the EXR's buffer ----
    int channels = 0;
    for (const FrameLayer& l : kFrameLayers) channels += l.channels;
    const double frame_bytes = px * channels * sizeof(float);
    const MemoryItem frame{"frame", frame_bytes, frame_bytes, image,
                           "image.width/height"};
    const MemoryItem counts{"shading counts", px * kCountsBytesPerPixel,
                            px * kCountsBytesPerPixel, image, "image.width/height"};
    // write_exr interleaves every chosen layer into one buffer (all layers: at most).
    const MemoryItem exr{"exr buffer", frame_bytes, frame_bytes, image,
                         "image.width/height"};

    // ---- Eye-pass tiles (eye_pass.cpp): per tile, the read-back copies of every
    // sub-sample's hit slots (and their indirect estimates), and on the device the
    // slots the kernels write; at most every pixel of a tile is supersampled ----
    const int aa = eye.aa_n;
    const double n2 = double(aa) * aa;
    const double tile = std::min(px, std::max(256.0, std::floor(65536 / n2)));
    // Sub-samples per pixel that shade: adaptive AA splits a share of the pixels.
    const double spp = eye.adaptive_aa ? (1 - kAaShare) + kAaShare * n2 : n2;
    auto tile_bytes = [&](double samples) {
        const double slots = samples * EyePass::kMaxHits;
        const double host_slot = sizeof(abi::HitRecord) + 4 * sizeof(float) + sizeof(int);
        const double sample = 2 * sizeof(int) + sizeof(int) + 3 * sizeof(float);
        const double device_hit = sizeof(abi::HitRecord) + 4 * sizeof(float);
        return slots * host_slot + samples * (2 * sample + kHitsPerSample * device_hit);
    };
    const MemoryItem tiles{"eye-pass tiles", tile_bytes(tile * spp),
                           tile_bytes(tile * n2),
                           fmt::format("sampling.aa = {} ({} sub-samples a tile at most)",
                                       aa, pretty(tile * n2)),
                           "sampling.aa"};

    // ---- Scene and runtime ----
    const double prims =
        double(scene.spheres.size() + scene.quads.size() + scene.triangles.size());
    // Prims on host and device, about 2 BVH nodes each, Embree's build.
    const double scene_bytes =
        prims * (2 * sizeof(abi::Prim) + 4 * sizeof(abi::BvhNode) + 256);
    const MemoryItem scene_item{"scene and bvh", scene_bytes, scene_bytes,
                                fmt::format("{} primitives", prims), "the mesh sizes"};
    const MemoryItem runtime{"opencl runtime", kRuntimeBytes, kRuntimeBytes,
                             "the OpenCL runtime", ""};

    // ---- Phases: what is alive together ----
    const std::vector<std::pair<const char*, std::vector<MemoryItem>>> phases = {
        {"photon trace", {runtime, scene_item, caustic_photons, global_photons, trace}},
        {"eye pass",
         {runtime, scene_item, caustic_photons, global_photons, maps, frame, counts,
          tiles}},
        {"output", {runtime, scene_item, caustic_photons, global_photons, frame, exr}},
    };
    ResourceEstimate e;
    for (const auto& [name, items] : phases) {
        double bytes = 0, bound = 0;
        for (const MemoryItem& i : items) bytes += i.bytes, bound += i.bound;
        if (bound > e.bound) {
            e.bound = bound;
            e.bound_phase = name;
            e.bound_items = items;
        }
        if (bytes > e.bytes) {
            e.bytes = bytes;
            e.peak_phase = name;
            e.items = items;
        }
    }
    auto by = [](double MemoryItem::*v) {
        return [v](const MemoryItem& a, const MemoryItem& b) { return a.*v > b.*v; };
    };
    std::stable_sort(e.items.begin(), e.items.end(), by(&MemoryItem::bytes));
    std::stable_sort(e.bound_items.begin(), e.bound_items.end(), by(&MemoryItem::bound));

    // ---- Work ----
    WorkEstimate& w = e.work;
    w.photon_paths = caustic.expected + global.expected;
    w.photon_rays = caustic.expected * kRaysPerCausticPath +
                    global.expected * kRaysPerGlobalPath +
                    (es.refine ? w.photon_paths * kPredictionRaysPerPath : 0);
    w.photons_stored = c_stored + g_stored;
    // Adaptive AA traces every pixel's centre with duals first.
    w.eye_rays = px * ((eye.adaptive_aa ? 1 : 0) + spp) * kEyeRaysPerSample;
    w.shading_points = px * spp * kHitsPerSample;
    const double m = double(eye.light_samples_x) * eye.light_samples_y;
    // Adaptive light sampling: one sample with duals, m where a prediction disagrees.
    const double per_area = eye.adaptive_light ? 1 + kLightShare * m : m;
    w.shadow_rays = w.shading_points * (per_area * double(scene.area_lights.size()) +
                                        double(scene.point_lights.size()));
    w.gathers = w.shading_points * (c_stored > 0 ? 2 : 1);
    return e;
}

nlohmann::json ResourceEstimate::to_json() const {
    nlohmann::json items_json = nlohmann::json::object();
    for (const MemoryItem& i : items)
        items_json[i.name] = {{"bytes", std::llround(i.bytes)},
                              {"bound", std::llround(i.bound)}};
    return {{"estimate_bytes", std::llround(bytes)},
            {"bound_bytes", std::llround(bound)},
            {"peak_phase", peak_phase},
            {"bound_phase", bound_phase},
            {"items", items_json},
            {"work",
             {{"photon_paths", std::llround(work.photon_paths)},
              {"photon_rays", std::llround(work.photon_rays)},
              {"eye_rays", std::llround(work.eye_rays)},
              {"shadow_rays", std::llround(work.shadow_rays)},
              {"shading_points", std::llround(work.shading_points)},
              {"gathers", std::llround(work.gathers)}}}};
}

std::string format_bytes(double b) {
    if (b >= 1e9) return fmt::format("{:.1f} GB", b / 1e9);
    if (b >= 1e6) return fmt::format("{:.0f} MB", b / 1e6);
    return fmt::format("{:.0f} kB", b / 1e3);
}

namespace {

// The first number in `line` after `key` (a /proc/meminfo "MemAvailable: N kB").
double read_number(const std::string& path, const std::string& key = "") {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        if (line.compare(0, key.size(), key) != 0) continue;
        std::istringstream s(line.substr(key.size()));
        double v = -1;
        if (s >> v) return v;
        return -1;  // "max": no limit
    }
    return -1;
}

}  // namespace

double available_memory_bytes() {
    double avail = read_number("/proc/meminfo", "MemAvailable:") * 1024;
    if (avail <= 0)
        avail = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    // cgroup v2, then v1 (whose "no limit" is a huge number).
    const double pairs[2][2] = {
        {read_number("/sys/fs/cgroup/memory.max"),
         read_number("/sys/fs/cgroup/memory.current")},
        {read_number("/sys/fs/cgroup/memory/memory.limit_in_bytes"),
         read_number("/sys/fs/cgroup/memory/memory.usage_in_bytes")}};
    for (const auto& [limit, used] : pairs)
        if (limit > 0 && limit < 1e18 && used >= 0)
            avail = std::min(avail, std::max(0.0, limit - used));
    return avail;
}

std::optional<std::string> memory_refusal(const ResourceEstimate& e, double limit,
                                          bool flag) {
    if (e.bound <= limit) return std::nullopt;
    // The largest item names the setting; the runtime is no setting.
    const MemoryItem* top = nullptr;
    std::vector<std::string> parts;
    for (const MemoryItem& i : e.bound_items) {
        if (i.lower.empty() || i.bound < 0.01 * e.bound) continue;
        if (!top) top = &i;
        if (parts.size() < 4)
            parts.push_back(fmt::format("{} {}", i.name, format_bytes(i.bound)));
    }
    const std::string against =
        flag ? fmt::format("--max-memory {}", format_bytes(limit))
             : fmt::format("the {} available", format_bytes(limit));
    return fmt::format(
        "{} needs ~{} ({}, ...), more than {}; lower {} or raise --max-memory",
        top ? top->setting : "this render", format_bytes(e.bound), fmt::join(parts, ", "),
        against, top ? top->lower : "the budgets");
}

std::string describe(const ResourceEstimate& e) {
    std::string out = fmt::format(
        "memory     ~{} expected peak ({}), at most {} ({}; render refuses above it)\n",
        format_bytes(e.bytes), e.peak_phase, format_bytes(e.bound), e.bound_phase);
    for (const MemoryItem& i : e.items)
        out +=
            fmt::format("  {:<24} {:>9}  {}\n", i.name, format_bytes(i.bytes), i.setting);
    const WorkEstimate& w = e.work;
    out += fmt::format(
        "work       photon paths {}, photon rays {}, eye rays {}, shadow rays {}, "
        "gathers {}\n",
        pretty(w.photon_paths), pretty(w.photon_rays), pretty(w.eye_rays),
        pretty(w.shadow_rays), pretty(w.gathers));
    return out;
}

std::vector<StageCost> stage_costs(const WorkEstimate& w) {
    return {{"photons", w.photons_cost()},
            {"kd-trees", w.kdtree_cost()},
            {"eye pass", w.eye_cost()}};
}

double work_done(const std::vector<StageCost>& stages, const std::string& stage,
                 double f) {
    double total = 0, before = -1, own = 0;
    for (const StageCost& s : stages) {
        if (before < 0 && stage.compare(0, s.stage.size(), s.stage) == 0) {
            before = total;
            own = s.cost;
        }
        total += s.cost;
    }
    if (before < 0 || total <= 0) return -1;
    return (before + std::clamp(f, 0.0, 1.0) * own) / total;
}

std::optional<std::string> work_warning(const ResourceEstimate& e, const RenderPlan& plan,
                                        double seconds) {
    const WorkEstimate& w = e.work;
    const double total = w.photons_cost() + w.kdtree_cost() + w.eye_cost();
    if (total <= seconds) return std::nullopt;
    const EyeSettings& eye = plan.eye;
    const std::string image =
        fmt::format("image.width x image.height = {} x {}", plan.width, plan.height);
    const std::string aa = fmt::format("sampling.aa = {}", eye.aa_n);
    const struct {
        double cost;
        std::string what;
    } parts[] = {
        {w.photons_cost(),
         fmt::format("{} photon rays ({} = {} / {} = {})", pretty(w.photon_rays),
                     plan.emission.refine ? "adaptive.caustic" : "photons.caustic",
                     plan.emission.caustic,
                     plan.emission.refine ? "adaptive.global" : "photons.global",
                     plan.emission.global)},
        {w.eye_rays * kSecondsPerRay,
         fmt::format("{} eye rays ({}, {})", pretty(w.eye_rays), aa, image)},
        {w.shadow_rays * kSecondsPerRay,
         fmt::format("{} shadow rays (sampling.light_samples = {}, {})",
                     pretty(w.shadow_rays), eye.light_samples_x * eye.light_samples_y,
                     aa)},
        {w.gathers * kSecondsPerGather,
         fmt::format("{} photon-map gathers ({}, {})", pretty(w.gathers), aa, image)},
    };
    const auto* top = &parts[0];
    for (const auto& p : parts)
        if (p.cost > top->cost) top = &p;
    return fmt::format(
        "this render's estimated work is ~{:.0f} min on a 2-core machine, mostly {}",
        total / 60, top->what);
}

std::vector<std::string> cap_warnings(const nlohmann::json& stats) {
    std::vector<std::string> out;
    for (const char* map : {"caustic", "global"}) {
        const nlohmann::json& m = stats["photons"][map];
        if (m.value("cap_reached", false))
            out.push_back(fmt::format(
                "the {} map's refinement stopped at adaptive.max_cells = {} (its other "
                "disagreeing cells were traced unsplit); raise adaptive.max_cells for "
                "finer edges",
                map, stats["plan"]["emission"]["max_cells"].get<long long>()));
    }
    return out;
}

}  // namespace apm
