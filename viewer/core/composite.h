// The displayed image: a layer of one render (or the difference of two), exposed and
// tone-mapped to 8-bit sRGB, with the refinement overlays blended on top. Plain C++,
// independent of OpenGL, so that the tests check exactly what the viewer shows.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/output/srgb.h"
#include "viewer/core/render_data.h"

namespace apm::viewer {

using Rgb = std::array<float, 3>;  // display-referred, [0, 1]

enum class ToneMap {
    Clamp,     // the engine's PNG preview: clamp to [0, 1] (docs/OUTPUTS.md)
    Reinhard,  // v / (1 + v)
    Aces,      // Narkowicz's ACES filmic fit
};

// Blend order, bottom to top.
enum class Overlay { Density, AA, Shade, Shadow, Highlight, Indirect, Photons };
inline constexpr int kOverlayCount = 7;

struct OverlayInfo {
    Overlay id;
    const char* name;            // flag name: --overlay aa,shadow,photons
    const char* label;           // UI
    std::optional<Layer> layer;  // the engine's layer it shows (none: the photon dump)
    Rgb color;                   // default colour
};
const std::vector<OverlayInfo>& overlays();
const OverlayInfo& overlay_info(Overlay id);
std::optional<Overlay> overlay_from_name(std::string_view name);
std::optional<ToneMap> tone_map_from_name(std::string_view name);
const char* to_string(ToneMap t);

struct OverlayStyle {
    bool enabled = false;
    Rgb color{1, 1, 1};
    float opacity = 0.6f;
};

// The edge-photon overlay: photons of the dump at their projected pixel, coloured by
// adaptive refinement depth from `color` (depth 0) to `deep_color` (the deepest).
struct PhotonStyle {
    Rgb deep_color{1.0f, 0.15f, 0.1f};
    int min_depth = 0;  // hide photons refined fewer times
    bool caustic = true, global = true;
    bool facing_only = true;  // drop photons on surfaces turned away from the camera
    bool edge_only = false;   // only photons of edge and fold refinements, not spread
};

enum class Source { A, B, Difference };  // which render the base image shows

struct CompositeSettings {
    Layer layer = Layer::Beauty;
    float exposure = 0;  // stops: values are multiplied by 2^exposure
    ToneMap tone_map = ToneMap::Clamp;
    Source source = Source::A;
    float diff_exposure = 0;  // stops, for |A - B|
    std::array<OverlayStyle, kOverlayCount> overlay;
    PhotonStyle photons;

    CompositeSettings();  // default colours, every overlay off
    OverlayStyle& style(Overlay o) { return overlay[static_cast<size_t>(o)]; }
    const OverlayStyle& style(Overlay o) const { return overlay[static_cast<size_t>(o)]; }
};

struct Image8 {  // RGBA, 8 bits, row 0 at the top
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
    const uint8_t* at(int x, int y) const {
        return &rgba[(static_cast<size_t>(y) * width + x) * 4];
    }
};

// One channel value (scene-referred) to display [0, 1], sRGB-encoded; NaN -> 0.
float tone_map(float v, ToneMap t);
using apm::to_byte;  // display [0, 1] to 8 bits

// The render the base image and the overlays come from: B when showing B, else A.
const RenderData* shown_render(const RenderData* a, const RenderData* b,
                               const CompositeSettings& s);

// The displayed image. `a` must be valid; `b` may be null. When B is missing or its
// size differs, the base falls back to A and `note` says why.
Image8 composite(const RenderData& a, const RenderData* b, const CompositeSettings& s,
                 std::string* note = nullptr);

// Whether an overlay has anything to show for render `r` (null: none loaded) and, if
// not, why; the panel disables it then. Edge photons need the photon dump, which a
// render writes only with --dump-photons; an in-process re-render keeps its photons.
struct OverlayAvailability {
    bool available = true;
    std::string reason;  // short, beside the overlay's name: "no photon dump"
    std::string hint;    // what gives the overlay something to show, or empty
};
OverlayAvailability overlay_availability(const RenderData* r, Overlay o);

// The per-pixel overlay alpha in [0, 1] for a map overlay (everything but Photons).
float overlay_alpha(const RenderData& r, Overlay o, size_t pixel, float opacity);

}  // namespace apm::viewer
