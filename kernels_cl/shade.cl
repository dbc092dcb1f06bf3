// Step 2, direct light: for each recorded shading point, the light arriving from every
// light source. An area light gets m stratified shadow-ray samples (conventional, or
// where the adaptive shade/shadow/highlight predictions disagree) or one evaluation at
// its centre (adaptive, where they all agree: eq. 3.14 of the paper).
#include "apm/bvh.h"
#include "apm/footprint.h"
#include "apm/light.h"
#include "apm/material.h"

// From x (a hit record's position, already offset off its surface) to light point q,
// stopping short of the light's own surface (ray_offset.h).
APM_INLINE Ray Shadow_Ray(__global const Light* light, float3 x, float3 q) {
    float3 to = Light_ShadowEnd(light, q, x) - x;
    float dist = length(to);
    Ray ray = {x, to / dist, 0.0f, dist * (1.0f - APM_SHADOW_EPSILON)};
    return ray;
}

APM_INLINE float3 Light_Direct(SceneRef s, __global const Light* light,
                               __global const Material* m, float3 x, float3 n, float3 wo,
                               EyeParams params, Rng* rng, int* rays, int* decision) {
    float3 sum = (float3)(0.0f);
    if (light->type == APM_LIGHT_POINT) {
        float3 to_l = F3(light->p0) - x;
        float d2 = dot(to_l, to_l);
        float dist = sqrt(d2);
        float3 wi = to_l / dist;
        float cos_x = dot(n, wi);
        if (cos_x <= 0.0f) return sum;
        Ray ray = Shadow_Ray(light, x, F3(light->p0));
        ++*rays;
        if (Bvh_Traverse(s, &ray, true).prim >= 0) return sum;
        return Material_Brdf(m, n, wo, wi) * F3(light->radiance) * (cos_x / d2);
    }
    float3 ln = F3(light->n), p0 = F3(light->p0), e1 = F3(light->e1), e2 = F3(light->e2);
    int lx = params.light_samples_x, ly = params.light_samples_y;
    if (params.adaptive_light) {
        // ---- The three tests at the light's centre, predicted at its 8 points ----
        LightPrediction lp =
            Predict_AreaLight(s, light, m, x, n, wo, params.highlight_threshold, 0.0f);
        ++*rays;
        *decision |= (lp.shade_diff ? APM_DECIDE_SHADE : 0) |
                     (lp.shadow_diff ? APM_DECIDE_SHADOW : 0) |
                     (lp.highlight_diff ? APM_DECIDE_HIGHLIGHT : 0);
        if (!(lp.shade_diff | lp.shadow_diff | lp.highlight_diff)) {
            if (!lp.shade || lp.shadow) return sum;  // in shade or shadow: no light
            // Wholly visible: the diffuse part in closed form (pi * form factor is the
            // integral over the light that the m samples estimate), the glossy part
            // evaluated once at the centre (eq. 3.14).
            float3 le = F3(light->radiance);
            float3 diffuse = Material_DiffuseAlbedo(m) * APM_INV_PI;
            float3 out = diffuse * le * (APM_PI * Light_FormFactor(x, n, p0, e1, e2));
            if (m->type == APM_MAT_PHONG) {
                float3 to_l = p0 + 0.5f * (e1 + e2) - x;
                float d2 = dot(to_l, to_l);
                float3 wi = to_l * rsqrt(d2);
                float g = dot(n, wi) * -dot(ln, wi) / d2;
                out += (Material_Brdf(m, n, wo, wi) - diffuse) * le * (g * light->area);
            }
            return out;
        }
    }
    if (lx * ly > 1) *decision |= APM_DECIDE_OVERSAMPLED;
    for (int j = 0; j < ly; ++j) {
        for (int i = 0; i < lx; ++i) {
            float u = ((float)i + Rng_Next(rng)) / (float)lx;
            float v = ((float)j + Rng_Next(rng)) / (float)ly;
            float3 to_l = p0 + u * e1 + v * e2 - x;
            float d2 = dot(to_l, to_l);
            float dist = sqrt(d2);
            float3 wi = to_l / dist;
            float cos_x = dot(n, wi), cos_l = -dot(ln, wi);
            if (cos_x <= 0.0f || cos_l <= 0.0f) continue;
            Ray ray = Shadow_Ray(light, x, p0 + u * e1 + v * e2);
            ++*rays;
            if (Bvh_Traverse(s, &ray, true).prim >= 0) continue;
            sum += Material_Brdf(m, n, wo, wi) * (cos_x * cos_l / d2);
        }
    }
    return sum * F3(light->radiance) * (light->area / (float)(lx * ly));
}

// One work-item per hit-record slot; direct = weight * reflected direct radiance.
__kernel void Shade_Direct(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials,
                           __global const Light* lights, EyeParams params,
                           __global const HitRecord* hits, __global const int* hit_counts,
                           __global float* direct, __global int* decisions,
                           __global volatile int* rays) {
    int slot = get_global_id(0);
    if (slot >= params.num_samples * params.max_hits) return;
    int sample = slot / params.max_hits;
    if (slot % params.max_hits >= hit_counts[sample]) return;
    HitRecord r = hits[slot];
    SceneRef s = {nodes, prims};
    Rng rng = Rng_Init(params.seed ^ 0x5ad0beefU, (uint)r.pixel,
                       r.sample * (uint)params.max_hits + (uint)(slot % params.max_hits));
    float3 x = F3(r.position), n = F3(r.normal), wo = F3(r.wo);
    __global const Material* m = materials + r.material;
    float3 sum = (float3)(0.0f);
    int traced = 0, decision = 0;
    for (int l = 0; l < params.num_lights; ++l)
        sum += Light_Direct(s, lights + l, m, x, n, wo, params, &rng, &traced, &decision);
    vstore3(sum * F3(r.weight), slot, direct);
    decisions[slot] = decision;
    atomic_add(rays, traced);
}
