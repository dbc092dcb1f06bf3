// One render as the viewer holds it: the EXR layers (as an apm::Frame), the stats
// JSON and the photon dump beside it (docs/OUTPUTS.md), or the same from an
// in-process apm::render. Plain C++, no OpenGL: the tests load renders with it.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "apm/abi.h"
#include "engine/output/frame.h"
#include "engine/output/layers.h"
#include "engine/render/renderer.h"
#include "viewer/core/view_camera.h"

namespace apm::viewer {

class LoadError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// ---- The frame's layers (engine/output/layers.h) ----

enum class Layer {  // kFrameLayers' rows, in order
    Beauty,
    Direct,
    Caustic,
    Indirect,
    RefineAA,
    RefineShade,
    RefineShadow,
    RefineHighlight,
    RefineIndirect,
    PhotonDensity,
    Variance,
};

// A row of the engine's kFrameLayers with its enumerator.
struct LayerInfo : FrameLayer {
    Layer id;
};

// In the order of kFrameLayers (Layer's order).
const std::vector<LayerInfo>& layers();
const LayerInfo& layer_info(Layer id);
std::optional<Layer> layer_from_name(std::string_view name);

// ---- Photons of the dump, projected once with the render's camera ----

struct ProjectedPhoton {
    int pixel;      // row-major index in the image
    uint8_t depth;  // adaptive refinement depth (Photon.info bits 16..23)
    uint8_t map;    // APM_MAP_GLOBAL or APM_MAP_CAUSTIC
    bool facing;    // its surface normal faces the camera
    bool edge;      // APM_PHOTON_EDGE: its cell descends from an edge or fold refinement
};

inline int photon_depth(const abi::Photon& p) {
    return static_cast<int>((p.info >> APM_PHOTON_DEPTH_SHIFT) & 0xffu);
}

struct RenderData {
    std::string label;       // what the UI calls it: the file name, or "re-render 2"
    std::string exr_path;    // empty for an in-process render not saved yet
    std::string scene_path;  // in-process renders; else stats["scene"]["path"]
    Frame frame;
    nlohmann::json stats;  // null when there was no stats file
    std::vector<abi::Photon> caustic, global;
    bool has_photons = false;           // from the dump, or kept by an in-process render
    std::optional<abi::Camera> camera;  // from stats "settings"
    std::vector<ProjectedPhoton> projected;
    int max_photon_depth = 0;
    float max_density = 0;
    std::vector<std::string> warnings;  // missing side files, channels, camera

    bool valid() const { return frame.width > 0 && frame.height > 0; }
    bool has_stats() const { return stats.is_object(); }
    // stats["settings"] at a dotted path ("sampling.aa"), or nullptr.
    const nlohmann::json* setting(std::string_view path) const;
};

// Reads OUT.exr and, where present, the stats and the photon dump beside it
// (OutputPaths::from_exr). Throws LoadError for a path not ending in .exr or an EXR
// that cannot be read; a missing stats file, a bad side file or a missing channel
// only adds a warning (a missing dump not even that: the dump is opt-in).
RenderData load_render(const std::string& exr_path);

// The same from an in-process render (the re-render panel), with its photons
// straight from memory: no dump file is written or read.
RenderData render_data_from_result(RenderResult&& result, std::string label,
                                   std::string scene_path);

// Writes a render's four files as one set with the engine's writers (OutputSet; an
// in-process render's stats have no time_s.output), the stats with their "outputs"
// manifest (kept in `data` too), and sets its exr_path and label; creates the folder.
// Throws apm::OutputError.
void save_render(RenderData& data, const std::string& exr_path);

// Camera, photon projection and density maximum; load_render calls it.
void prepare(RenderData& data);

// A JSON value at a dotted path below `root`, or nullptr.
const nlohmann::json* json_at(const nlohmann::json& root, std::string_view path);

}  // namespace apm::viewer
