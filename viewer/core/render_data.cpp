// Loading a render's files (docs/OUTPUTS.md) into a RenderData.
#include "viewer/core/render_data.h"

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "engine/output/output_set.h"
#include "engine/output/writers.h"
#include "engine/photon/photon_map.h"

namespace apm::viewer {

namespace fs = std::filesystem;

namespace {

constexpr bool names(Layer id, std::string_view name) {
    return kFrameLayers[static_cast<size_t>(id)].name == name;
}
static_assert(kFrameLayers.size() == static_cast<size_t>(Layer::Variance) + 1 &&
                  names(Layer::Beauty, "beauty") && names(Layer::Direct, "direct") &&
                  names(Layer::Caustic, "caustic") &&
                  names(Layer::Indirect, "indirect") &&
                  names(Layer::RefineAA, "refine.aa") &&
                  names(Layer::RefineShade, "refine.shade") &&
                  names(Layer::RefineShadow, "refine.shadow") &&
                  names(Layer::RefineHighlight, "refine.highlight") &&
                  names(Layer::RefineIndirect, "refine.indirect") &&
                  names(Layer::PhotonDensity, "photons.density") &&
                  names(Layer::Variance, "variance"),
              "Layer's enumerators are kFrameLayers' rows in order");

}  // namespace

const std::vector<LayerInfo>& layers() {
    static const std::vector<LayerInfo> all = [] {
        std::vector<LayerInfo> v;
        for (size_t i = 0; i < kFrameLayers.size(); ++i)
            v.push_back({kFrameLayers[i], static_cast<Layer>(i)});
        return v;
    }();
    return all;
}

const LayerInfo& layer_info(Layer id) { return layers()[static_cast<size_t>(id)]; }

std::optional<Layer> layer_from_name(std::string_view name) {
    for (const auto& l : layers())
        if (name == l.name) return l.id;
    return std::nullopt;
}

const nlohmann::json* json_at(const nlohmann::json& root, std::string_view path) {
    const nlohmann::json* cur = &root;
    size_t start = 0;
    while (true) {
        if (!cur->is_object()) return nullptr;
        size_t dot = path.find('.', start);
        std::string key(path.substr(
            start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
        auto it = cur->find(key);
        if (it == cur->end()) return nullptr;
        cur = &*it;
        if (dot == std::string_view::npos) return cur;
        start = dot + 1;
    }
}

const nlohmann::json* RenderData::setting(std::string_view path) const {
    if (!has_stats()) return nullptr;
    auto it = stats.find("settings");
    if (it == stats.end()) return nullptr;
    return json_at(*it, path);
}

void prepare(RenderData& d) {
    const size_t n = static_cast<size_t>(d.frame.width) * d.frame.height;
    d.max_density = 0;
    for (size_t i = 0; i < n && i < d.frame.photon_density.size(); ++i)
        d.max_density = std::max(d.max_density, d.frame.photon_density[i]);

    d.camera.reset();
    d.projected.clear();
    d.max_photon_depth = 0;
    if (d.has_stats()) {
        std::string why;
        auto it = d.stats.find("settings");
        d.camera =
            camera_from_settings(it == d.stats.end() ? nlohmann::json() : *it, &why);
        if (!d.camera) {
            d.warnings.push_back("no camera: " + why + " (photon overlay off)");
        } else if (d.camera->width != d.frame.width ||
                   d.camera->height != d.frame.height) {
            d.warnings.push_back(fmt::format(
                "the stats' image size {} x {} is not the EXR's {} x {} (photon overlay "
                "off)",
                d.camera->width, d.camera->height, d.frame.width, d.frame.height));
            d.camera.reset();
        }
    }
    if (!d.camera || !d.has_photons) return;
    const abi::Camera& cam = *d.camera;
    const Vec3 eye = to_vec3(cam.origin);
    d.projected.reserve(d.caustic.size() + d.global.size());
    auto add = [&](const std::vector<abi::Photon>& photons, uint8_t map) {
        for (const auto& p : photons) {
            Vec3 pos(p.position.x, p.position.y, p.position.z);
            int pixel = pixel_of(cam, pos);
            if (pixel < 0) continue;
            int depth = photon_depth(p);
            bool facing = dot(decode_oct(p.normal_oct), eye - pos) > 0;
            bool edge = (p.info & APM_PHOTON_EDGE) != 0;
            d.projected.push_back(
                {pixel, static_cast<uint8_t>(depth), map, facing, edge});
            d.max_photon_depth = std::max(d.max_photon_depth, depth);
        }
    };
    add(d.caustic, APM_MAP_CAUSTIC);
    add(d.global, APM_MAP_GLOBAL);
}

namespace {

void read_exr(const std::string& path, RenderData& d) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw LoadError(fmt::format("cannot read {}: {}", path, OIIO::geterror()));
    const OIIO::ImageSpec spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1)
        throw LoadError(fmt::format("cannot read {}: not a 2-D image", path));
    const int nch = spec.nchannels;
    std::vector<float> pixels(static_cast<size_t>(spec.width) * spec.height * nch);
    // Data window at (x, y) = (0, 0) in the engine's files; OIIO reads it row 0 first.
    if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, pixels.data())) {
        std::string err = in->geterror();
        throw LoadError(fmt::format("cannot read {}: {}", path, err));
    }
    in->close();
    d.frame.resize(spec.width, spec.height);
    const size_t n = static_cast<size_t>(spec.width) * spec.height;
    // Channels by name (OpenEXR stores them sorted, docs/OUTPUTS.md).
    std::vector<std::string> missing;
    for (const auto& layer : layers()) {
        std::vector<float>& out = d.frame.*layer.data;
        auto names = channel_names(layer);
        for (int c = 0; c < layer.channels; ++c) {
            int index = spec.channelindex(names[c]);
            if (index < 0) {
                missing.push_back(names[c]);
                continue;
            }
            for (size_t i = 0; i < n; ++i)
                out[i * layer.channels + c] = pixels[i * nch + index];
        }
    }
    if (!missing.empty()) {
        std::string list;
        for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
        d.warnings.push_back(fmt::format("{} lacks channels {} (shown as 0)",
                                         fs::path(path).filename().string(), list));
    }
}

}  // namespace

RenderData load_render(const std::string& exr_path) {
    // from_exr would take "x.png" for the stem of "x.png.exr"; say what is wrong instead.
    if (!OIIO::Strutil::iends_with(exr_path, ".exr"))
        throw LoadError(fmt::format(
            "{} is not an EXR render (apm-viewer opens the .exr of a render)", exr_path));
    RenderData d;
    OutputPaths paths = OutputPaths::from_exr(exr_path);
    d.exr_path = paths.exr;
    d.label = fs::path(paths.exr).filename().string();
    read_exr(paths.exr, d);

    std::error_code ec;
    if (fs::exists(paths.stats, ec)) {
        try {
            std::ifstream in(paths.stats);
            d.stats = nlohmann::json::parse(in);
            if (!d.stats.is_object()) {
                d.warnings.push_back(paths.stats + ": not a JSON object (ignored)");
                d.stats = nullptr;
            }
        } catch (const nlohmann::json::exception& e) {
            d.warnings.push_back(
                fmt::format("cannot read {}: {}", paths.stats, e.what()));
            d.stats = nullptr;
        }
    } else {
        d.warnings.push_back("no " + paths.stats +
                             " (no stats, sample counts or camera)");
    }
    if (d.has_stats()) {
        try {
            for (const std::string& f : mismatched_outputs(d.stats, paths.stats))
                d.warnings.push_back(fmt::format(
                    "mixed set: {} is not the file {} describes (its SHA-256 differs)", f,
                    paths.stats));
        } catch (const OutputError& e) {
            d.warnings.push_back(e.what());
        }
    }

    if (fs::exists(paths.photons, ec)) {
        try {
            read_photon_dump(paths.photons, d.caustic, d.global);
            d.has_photons = true;
        } catch (const OutputError& e) {
            d.warnings.push_back(e.what());
        }
    }  // no dump is no warning: it is opt-in (overlay_availability says how to get one)
    prepare(d);
    return d;
}

void save_render(RenderData& d, const std::string& exr_path) {
    OutputPaths paths = OutputPaths::from_exr(exr_path);
    fs::path folder = fs::path(paths.exr).parent_path();
    std::error_code ec;
    if (!folder.empty()) fs::create_directories(folder, ec);  // check_writable reports
    check_writable(paths.exr);
    float exposure = 0;
    if (const nlohmann::json* e = d.setting("output.exposure"); e && e->is_number())
        exposure = e->get<float>();
    OutputSet set;  // as the engine writes a render: whole or not at all
    write_exr(set.add(paths.exr), d.frame);
    write_preview(set.add(paths.png), ImageFormat::png, d.frame, exposure);
    write_photon_dump(set.add(paths.photons), d.caustic, d.global);
    nlohmann::json stats = d.has_stats() ? d.stats : nlohmann::json::object();
    stats["outputs"] = set.manifest(fs::path(paths.stats).parent_path().string());
    write_json(set.add(paths.stats), stats);
    set.commit();
    if (d.has_stats()) d.stats = std::move(stats);  // as it now reads back
    d.exr_path = paths.exr;
    d.label = fs::path(paths.exr).filename().string();
}

RenderData render_data_from_result(RenderResult&& r, std::string label,
                                   std::string scene_path) {
    RenderData d;
    d.label = std::move(label);
    d.scene_path = std::move(scene_path);
    d.frame = std::move(r.frame);
    d.stats = std::move(r.stats);
    d.caustic = std::move(r.caustic_photons);
    d.global = std::move(r.global_photons);
    d.has_photons = true;
    prepare(d);
    return d;
}

}  // namespace apm::viewer
