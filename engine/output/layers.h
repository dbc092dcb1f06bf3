// The frame's layers as the EXR stores them (docs/OUTPUTS.md): one table for the
// writer, the viewer's reader, its layer menu and its pixel inspector.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "engine/output/frame.h"

namespace apm {

struct FrameLayer {
    const char* name;    // flag and JSON name: "beauty", "refine.aa", ...
    const char* prefix;  // EXR channel prefix: "" (R,G,B), "direct.", or the channel
    int channels;        // 3 (RGB, interleaved) or 1
    std::vector<float> Frame::*data;
    const char* description;
};

// In the EXR's channel order (the spec's; OpenEXR itself stores them sorted by name).
inline constexpr std::array<FrameLayer, 11> kFrameLayers = {{
    {"beauty", "", 3, &Frame::beauty, "the final image"},
    {"direct", "direct.", 3, &Frame::direct, "direct illumination from the lights"},
    {"caustic", "caustic.", 3, &Frame::caustic, "caustics (caustic photon map)"},
    {"indirect", "indirect.", 3, &Frame::indirect,
     "indirect diffuse (global photon map)"},
    {"refine.aa", "refine.aa", 1, &Frame::refine_aa,
     "1 where the pixel was split into n x n sub-samples"},
    {"refine.shade", "refine.shade", 1, &Frame::refine_shade,
     "fraction of shading points whose light sampling was refined for the shade "
     "prediction"},
    {"refine.shadow", "refine.shadow", 1, &Frame::refine_shadow,
     "the same for the cast-shadow prediction (penumbrae)"},
    {"refine.highlight", "refine.highlight", 1, &Frame::refine_highlight,
     "the same for the highlight prediction"},
    {"refine.indirect", "refine.indirect", 1, &Frame::refine_indirect,
     "1 where the irradiance cache placed a record (final_gather.cache); else 0"},
    {"photons.density", "photons.density", 1, &Frame::photon_density,
     "stored photons projected into each pixel, ignoring occlusion"},
    {"variance", "variance.", 3, &Frame::variance,
     "reference mode: the variance of each pixel's mean (sample variance / spp); 0 in "
     "the photon-mapping modes"},
}};

// A layer's EXR channels: {"R","G","B"}, {"direct.R",...}, {"refine.aa"}.
std::vector<std::string> channel_names(const FrameLayer& layer);

// Every layer of kFrameLayers, in order.
std::vector<const FrameLayer*> all_layers();

// The EXR channels of `layers`, in their order.
std::vector<std::string> exr_channel_names(
    const std::vector<const FrameLayer*>& layers = all_layers());

// The layers of a --layers value, in kFrameLayers order: "all", "beauty", "refine"
// (beauty and the refine.* layers) or a comma-separated list of layer names (or of
// those groups). Throws std::invalid_argument naming the valid names.
std::vector<const FrameLayer*> select_layers(const std::string& spec);

}  // namespace apm
