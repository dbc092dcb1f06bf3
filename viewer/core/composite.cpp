// Base image, tone mapping and overlay blending (see composite.h).
#include "viewer/core/composite.h"

#include <algorithm>
#include <cmath>

#include "engine/output/srgb.h"

namespace apm::viewer {

const std::vector<OverlayInfo>& overlays() {
    using O = Overlay;
    using L = Layer;
    static const std::vector<OverlayInfo> all = {
        {O::Density, "density", "Photon density", L::PhotonDensity, {0.1f, 0.9f, 0.3f}},
        {O::AA, "aa", "AA supersampled", L::RefineAA, {1.0f, 0.0f, 1.0f}},
        {O::Shade, "shade", "Light: shade", L::RefineShade, {1.0f, 0.9f, 0.0f}},
        {O::Shadow, "shadow", "Light: shadow", L::RefineShadow, {0.0f, 0.75f, 1.0f}},
        {O::Highlight, "highlight", "Light: highlight", L::RefineHighlight, {1, 0.5f, 0}},
        {O::Indirect,
         "indirect",
         "Irradiance cache records",
         L::RefineIndirect,
         {0.6f, 0.3f, 1.0f}},
        {O::Photons, "photons", "Edge photons", std::nullopt, {0.35f, 0.7f, 1.0f}},
    };
    return all;
}

const OverlayInfo& overlay_info(Overlay id) {
    return overlays()[static_cast<size_t>(id)];
}

std::optional<Overlay> overlay_from_name(std::string_view name) {
    for (const auto& o : overlays())
        if (name == o.name) return o.id;
    return std::nullopt;
}

std::optional<ToneMap> tone_map_from_name(std::string_view name) {
    if (name == "clamp") return ToneMap::Clamp;
    if (name == "reinhard") return ToneMap::Reinhard;
    if (name == "aces") return ToneMap::Aces;
    return std::nullopt;
}

const char* to_string(ToneMap t) {
    switch (t) {
        case ToneMap::Clamp:
            return "clamp";
        case ToneMap::Reinhard:
            return "reinhard";
        case ToneMap::Aces:
            return "aces";
    }
    return "clamp";
}

CompositeSettings::CompositeSettings() {
    for (const auto& o : overlays()) {
        OverlayStyle& s = style(o.id);
        s.color = o.color;
        s.opacity = o.id == Overlay::Density ? 0.5f : 0.6f;
    }
}

float tone_map(float v, ToneMap t) {
    if (std::isnan(v)) return 0;
    v = std::max(v, 0.0f);
    switch (t) {
        case ToneMap::Clamp:
            break;
        case ToneMap::Reinhard:
            v = v / (1 + v);
            break;
        case ToneMap::Aces:
            v = (v * (2.51f * v + 0.03f)) / (v * (2.43f * v + 0.59f) + 0.14f);
            break;
    }
    return linear_to_srgb(v);  // as write_png_preview
}

const RenderData* shown_render(const RenderData* a, const RenderData* b,
                               const CompositeSettings& s) {
    if (s.source == Source::B && b && b->valid()) return b;
    return a;
}

OverlayAvailability overlay_availability(const RenderData* r, Overlay o) {
    auto off = [](std::string reason, std::string hint = {}) {
        return OverlayAvailability{false, std::move(reason), std::move(hint)};
    };
    if (!r) return off("no render");
    if (o == Overlay::Photons) {
        if (!r->has_photons)
            return off("no photon dump",
                       "no photon dump beside this render: render it with apm-engine "
                       "render ... --dump-photons, or re-render it here, to see the edge "
                       "photons");
        if (!r->camera) return off("no camera in the stats");
        if (r->projected.empty()) return off("no photon projects into the image");
    }
    if (o == Overlay::Density && r->max_density <= 0) return off("photons.density is 0");
    return {};
}

float overlay_alpha(const RenderData& r, Overlay o, size_t pixel, float opacity) {
    const std::optional<Layer> layer = overlay_info(o).layer;
    if (!layer) return 0;
    float v = (r.frame.*layer_info(*layer).data)[pixel];
    if (o == Overlay::Density) v = r.max_density > 0 ? v / r.max_density : 0;
    // The layers hold a fraction or a count of refined shading points: any count
    // saturates, a fraction shows as a fainter tint.
    if (std::isnan(v)) v = 0;
    return std::clamp(opacity, 0.0f, 1.0f) * std::clamp(v, 0.0f, 1.0f);
}

namespace {

Rgb lerp(const Rgb& a, const Rgb& b, float t) {
    return {a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
}

void blend(Rgb& dst, const Rgb& c, float alpha) {
    if (alpha <= 0) return;
    for (int k = 0; k < 3; ++k) dst[k] = dst[k] * (1 - alpha) + c[k] * alpha;
}

// The base image in display space, one Rgb per pixel.
std::vector<Rgb> base_image(const RenderData& a, const RenderData* b,
                            const CompositeSettings& s, std::string* note) {
    const LayerInfo& L = layer_info(s.layer);
    const size_t n = static_cast<size_t>(a.frame.width) * a.frame.height;
    const bool b_ok = b && b->valid() && b->frame.width == a.frame.width &&
                      b->frame.height == a.frame.height;
    Source src = s.source;
    if (src != Source::A && !b_ok) {
        if (note)
            *note = !b || !b->valid() ? "no render B loaded: showing A"
                                      : "A and B differ in size: showing A";
        src = Source::A;
    }
    const std::vector<float>& va = a.frame.*L.data;
    const std::vector<float>* vb = b_ok ? &(b->frame.*L.data) : nullptr;
    const float gain =
        std::exp2(src == Source::Difference ? s.diff_exposure : s.exposure);
    std::vector<Rgb> out(n);
    for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) {
            size_t j = L.channels == 3 ? 3 * i + k : i;  // a scalar layer shows as grey
            float v = src == Source::A   ? va[j]
                      : src == Source::B ? (*vb)[j]
                                         : std::fabs(va[j] - (*vb)[j]);
            out[i][k] = tone_map(v * gain, s.tone_map);
        }
    }
    return out;
}

}  // namespace

Image8 composite(const RenderData& a, const RenderData* b, const CompositeSettings& s,
                 std::string* note) {
    if (note) note->clear();
    std::vector<Rgb> img = base_image(a, b, s, note);
    const RenderData& r = *shown_render(&a, b, s);
    const bool same_size =
        r.frame.width == a.frame.width && r.frame.height == a.frame.height;
    const RenderData& ov = same_size ? r : a;  // overlays of the render on show
    const size_t n = img.size();

    // ---- Maps: density below, AA, then the three light-oversampling causes ----
    const OverlayStyle& dens = s.style(Overlay::Density);
    const OverlayStyle& aa = s.style(Overlay::AA);
    const Overlay causes[3] = {Overlay::Shade, Overlay::Shadow, Overlay::Highlight};
    for (size_t i = 0; i < n; ++i) {
        if (dens.enabled)
            blend(img[i], dens.color,
                  overlay_alpha(ov, Overlay::Density, i, dens.opacity));
        if (aa.enabled)
            blend(img[i], aa.color, overlay_alpha(ov, Overlay::AA, i, aa.opacity));
        // A pixel refined for several causes shows their colours' weighted mean, so that
        // no cause hides another.
        Rgb sum{0, 0, 0};
        float wsum = 0, amax = 0;
        for (Overlay c : causes) {
            const OverlayStyle& st = s.style(c);
            if (!st.enabled) continue;
            float al = overlay_alpha(ov, c, i, st.opacity);
            if (al <= 0) continue;
            for (int k = 0; k < 3; ++k) sum[k] += al * st.color[k];
            wsum += al;
            amax = std::max(amax, al);
        }
        if (wsum > 0) blend(img[i], {sum[0] / wsum, sum[1] / wsum, sum[2] / wsum}, amax);
    }

    // ---- Edge photons: the deepest-refined photon of each pixel on top ----
    const OverlayStyle& ph = s.style(Overlay::Photons);
    if (ph.enabled && !ov.projected.empty()) {
        std::vector<int> deepest(n, -1);
        for (const auto& p : ov.projected) {
            if (p.depth < s.photons.min_depth) continue;
            if (p.map == APM_MAP_CAUSTIC ? !s.photons.caustic : !s.photons.global)
                continue;
            if (s.photons.facing_only && !p.facing) continue;
            if (s.photons.edge_only && !p.edge) continue;
            if (static_cast<size_t>(p.pixel) >= n) continue;
            deepest[p.pixel] = std::max<int>(deepest[p.pixel], p.depth);
        }
        const float span = static_cast<float>(std::max(1, ov.max_photon_depth));
        for (size_t i = 0; i < n; ++i)
            if (deepest[i] >= 0)
                blend(img[i], lerp(ph.color, s.photons.deep_color, deepest[i] / span),
                      std::clamp(ph.opacity, 0.0f, 1.0f));
    }

    Image8 out;
    out.width = a.frame.width;
    out.height = a.frame.height;
    out.rgba.resize(n * 4);
    for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) out.rgba[4 * i + k] = to_byte(img[i][k]);
        out.rgba[4 * i + 3] = 255;
    }
    return out;
}

}  // namespace apm::viewer
