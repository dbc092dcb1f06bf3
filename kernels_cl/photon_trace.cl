// Step 1, photon tracing: emits one photon per cell of an emission batch (a
// stratification of one light's direction domain), traces it through the scene and
// appends the photons it stores at diffuse hits.
#include "apm/bvh.h"
#include "apm/material.h"

// ---- Emission ----
typedef struct Emission {
    float3 origin, dir, power;
    bool valid;
} Emission;

// Balance-heuristic denominator of caustic emission: the photon density, per unit
// solid angle, of all targets' cones that contain dir (so overlapping cones are not
// counted twice).
APM_INLINE float Caustic_Density(__global const CausticTarget* targets, int num_targets,
                                 float3 x, float3 dir) {
    float density = 0.0f;
    for (int k = 0; k < num_targets; ++k) {
        float3 to_c = F3(targets[k].center) - x;
        float d2 = dot(to_c, to_c);
        float r2 = targets[k].radius * targets[k].radius;
        if (d2 <= r2) continue;
        float cos_max = sqrt(1.0f - r2 / d2);
        if (dot(dir, to_c) * rsqrt(d2) >= cos_max)
            density += (float)targets[k].cells / (2.0f * APM_PI * (1.0f - cos_max));
    }
    return density;
}

APM_INLINE Emission Photon_Emit(__global const Light* light, EmitBatch b,
                                __global const CausticTarget* targets, int cell, Rng* rng) {
    Emission e;
    e.valid = true;
    int cx = cell % b.grid_x, cy = cell / b.grid_x;
    float u1 = Rng_Next(rng), u2 = Rng_Next(rng);
    float3 n = F3(light->n);
    if (light->type == APM_LIGHT_AREA)
        e.origin = F3(light->p0) + u1 * F3(light->e1) + u2 * F3(light->e2);
    else
        e.origin = F3(light->p0);
    // Stratified direction: cell (cx, cy) of the grid over [0,1)^2, jittered.
    float s1 = ((float)cx + Rng_Next(rng)) / (float)b.grid_x;
    float s2 = ((float)cy + Rng_Next(rng)) / (float)b.grid_y;
    float3 le = F3(light->radiance);
    if (b.map == APM_MAP_GLOBAL) {
        if (light->type == APM_LIGHT_AREA) {
            e.dir = Sample_CosineHemisphere(n, s1, s2);
        } else {
            e.dir = Sample_UniformSphere(s1, s2);
        }
        e.power = le * b.power_scale;  // Phi / cells, exactly
        return e;
    }
    // Caustic: uniform in the cone towards this batch's target.
    __global const CausticTarget* t = targets + b.target;
    float3 to_c = F3(t->center) - e.origin;
    float d2 = dot(to_c, to_c);
    float r2 = t->radius * t->radius;
    if (d2 <= r2) {
        e.valid = false;
        return e;
    }
    float cos_max = sqrt(1.0f - r2 / d2);
    e.dir = Sample_UniformCone(to_c * rsqrt(d2), cos_max, s1, s2);
    float density = Caustic_Density(targets, b.num_targets, e.origin, e.dir);
    float cos_l = light->type == APM_LIGHT_AREA ? dot(e.dir, n) : 1.0f;
    if (cos_l <= 0.0f || density <= 0.0f) {
        e.valid = false;
        return e;
    }
    // Flux through (dA, dw) is L cos dA dw; with position pdf 1/A and the balance
    // density of directions, a photon carries L cos A / density (point: I / density).
    float area = light->type == APM_LIGHT_AREA ? light->area : 1.0f;
    e.power = le * (cos_l * area / density);
    return e;
}

APM_INLINE void Photon_Store(__global Photon* photons, __global uint* keys,
                             __global volatile int* counter, int capacity, float3 x,
                             float3 n, float3 power, uint info, uint path, uint bounce) {
    int slot = atomic_inc(counter);
    if (slot >= capacity) return;  // the host sees the count, grows the buffer, reruns
    Photon p;
    p.position = ToFloat3(x);
    p.normal_oct = Oct_Encode(n);
    p.power = ToFloat3(power);
    p.info = info;
    photons[slot] = p;
    // Sort key that restores a deterministic order whatever the atomic order was.
    keys[slot] = (path << 8) | min(bounce, 255u);
}

__kernel void Photon_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials,
                           __global const Light* lights,
                           __global const CausticTarget* targets, EmitBatch b,
                           __global Photon* photons, __global uint* keys,
                           __global volatile int* counter) {
    // counter[0]: photons stored (may pass capacity); counter[1]: rays traced.
    int cell = get_global_id(0);
    if (cell >= b.grid_x * b.grid_y) return;
    uint path = (uint)(b.first_path + cell);
    Rng rng = Rng_Init(b.seed, path, 0x70686f74U);
    Emission e = Photon_Emit(lights + b.light, b, targets, cell, &rng);
    if (!e.valid) return;
    SceneRef s = {nodes, prims};
    Ray ray;
    ray.o = e.origin;
    ray.d = e.dir;
    ray.tmin = b.ray_epsilon;
    ray.tmax = INFINITY;
    float3 power = e.power;
    bool diffuse_before = false, specular_before = false;
    int bounce = 0;
    for (; bounce < b.max_bounces; ++bounce) {
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) break;
        __global const Prim* p = prims + h.prim;
        __global const Material* m = materials + p->material;
        if (m->type == APM_MAT_EMITTER) break;  // lights absorb
        float3 x = ray.o + h.t * ray.d;
        float3 ng = Prim_Normal(p, x);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 n = front ? ng : -ng;  // faces the incoming photon
        float u = Rng_Next(&rng);
        if (m->type == APM_MAT_MIRROR) {
            ray.d = Reflect(ray.d, n);
            power *= F3(m->color0);
            specular_before = true;
        } else if (m->type == APM_MAT_DIELECTRIC) {
            float eta = front ? 1.0f / m->ior : m->ior;
            float fr = Fresnel_Dielectric(-dot(ray.d, n), eta);
            if (u < fr) {
                ray.d = Reflect(ray.d, n);
            } else {
                ray.d = Refract(ray.d, n, eta);
                power *= F3(m->color0);
                n = -n;  // continue on the far side
            }
            specular_before = true;
        } else {
            // ---- Diffuse or Phong: store, then Russian roulette ----
            uint info = (uint)bounce | (diffuse_before ? APM_PHOTON_DIFFUSE_BEFORE : 0u) |
                        (specular_before ? APM_PHOTON_SPECULAR_BEFORE : 0u);
            if (b.map == APM_MAP_GLOBAL) {
                Photon_Store(photons, keys, counter, b.capacity, x, n, power, info, path,
                             bounce);
            } else {
                // Caustic map: L S+ D paths only, stored at their first diffuse hit.
                if (specular_before)
                    Photon_Store(photons, keys, counter, b.capacity, x, n, power, info,
                                 path, bounce);
                break;
            }
            float3 kd = F3(m->color0);
            float p_d = clamp(Luminance(kd), 0.0f, 1.0f);
            float p_s = m->type == APM_MAT_PHONG
                            ? clamp(Luminance(F3(m->color1)), 0.0f, 1.0f - p_d)
                            : 0.0f;
            if (u < p_d) {
                ray.d = Sample_CosineHemisphere(n, Rng_Next(&rng), Rng_Next(&rng));
                power *= kd / p_d;
            } else if (u < p_d + p_s) {
                // Phong lobe sampling (pdf (e+1)/(2 pi) cos^e): weight ks (e+2)/(e+1) cos_i.
                float3 r = Reflect(ray.d, n);
                float cos_a = pow(Rng_Next(&rng), 1.0f / (m->exponent + 1.0f));
                float3 t, bt;
                Onb_Build(r, &t, &bt);
                float sin_a = sqrt(fmax(0.0f, 1.0f - cos_a * cos_a));
                float phi = 2.0f * APM_PI * Rng_Next(&rng);
                float3 wi = sin_a * cos(phi) * t + sin_a * sin(phi) * bt + cos_a * r;
                float cos_i = dot(wi, n);
                if (cos_i <= 0.0f) break;
                ray.d = normalize(wi);
                power *= F3(m->color1) *
                         ((m->exponent + 2.0f) / (m->exponent + 1.0f) * cos_i / p_s);
            } else {
                break;  // absorbed
            }
            diffuse_before = true;
        }
        ray.o = x + n * b.ray_epsilon;
        ray.tmin = b.ray_epsilon;
        ray.tmax = INFINITY;
    }
    atomic_add(counter + 1, min(bounce + 1, b.max_bounces));
}
