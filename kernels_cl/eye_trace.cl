// Step 2, eye pass: traces each pixel sub-sample through its Whitted-style specular
// chain (mirror reflection; dielectric reflection and refraction, both followed) and
// records every diffuse or glossy shading point it reaches. Light seen along the chain
// is accumulated as emission.
#include "apm/bvh.h"
#include "apm/camera.h"
#include "apm/footprint.h"
#include "apm/material.h"

#define APM_EYE_STACK 16

typedef struct EyeBranch {
    float3 o, d, throughput;
    int depth;
} EyeBranch;

// ---- Adaptive anti-aliasing (ALGORITHM.md section 4, steps 2.1-2.2) ----
// One work-item per pixel of the tile: the ray through the pixel centre, with
// derivatives with respect to the image-plane coordinates, through its specular chain;
// its classification predicted at the pixel's corners (and edge midpoints). side[i] = n
// where any prediction differs (supersample), else 1 (the centre alone).
// Eye paths split at dielectrics (eye_trace below follows both branches), so every
// branch pattern of the first APM_AA_BRANCH_DEPTH dielectric hits is checked (deeper
// hits refract): a light seen by refraction, internal reflection and refraction counts.
#define APM_AA_BRANCH_DEPTH 3
__kernel void Eye_Classify(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials,
                           __global const Camera* camera, EyeParams params,
                           __global int* side) {
    int i = get_global_id(0);
    if (i >= params.num_pixels) return;
    int pixel = params.first_pixel + i;
    float x = (float)(pixel % camera->width) + 0.5f;
    float y = (float)(pixel / camera->width) + 0.5f;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(params.aa_midpoints != 0);
    DRay ray = DRay_Camera(camera, x, y);
    int hops = params.max_specular_depth + 1;
    const uint deep = ~0u << APM_AA_BRANCH_DEPTH;
    uint disagree = 0u;
    for (uint branches = 0; branches < (1u << APM_AA_BRANCH_DEPTH) && !disagree;
         ++branches) {
        PathPrediction p = Predict_Path(s, materials, ray, &o, hops, params.ray_epsilon,
                                        deep | branches);
        disagree = p.disagree;
        if (p.length <= 1) break;  // no specular hit: every pattern is the same path
    }
    side[i] = disagree ? params.aa_n : 1;
}

// ---- One pixel, for the viewer's inspector ----
// The classification of the pixel's centre path (branches chosen by refract_bits as in
// Predict_Path), per hop: the centre's object, each offset's predicted object, and the
// object a ray traced for real through that neighbour point hits (plain floats, same
// branch choices). out: [0] offsets, [1] hops, [2] disagree mask, then per hop
// 1 + 2 * APM_MAX_OFFSETS ints: centre, predicted[8], actual[8] (-1: a miss,
// -2: the neighbour's path ended before this hop).
__kernel void Eye_Inspect(__global const BvhNode* nodes, __global const Prim* prims,
                          __global const Material* materials,
                          __global const Camera* camera, EyeParams params, int pixel,
                          uint refract_bits, __global int* out) {
    if (get_global_id(0) != 0) return;
    const int stride = 1 + 2 * APM_MAX_OFFSETS;
    float x = (float)(pixel % camera->width) + 0.5f;
    float y = (float)(pixel / camera->width) + 0.5f;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(params.aa_midpoints != 0);
    DRay ray = DRay_Camera(camera, x, y);
    int max_hops = min(params.max_specular_depth + 1, APM_PATH_MAX);
    uint disagree = 0u;
    int hops = 0, dielectric = 0;
    for (int hop = 0; hop < max_hops; ++hop) {
        Footprint f = Predict_Hop(s, materials, &ray, &o, &disagree);
        __global int* row = out + 3 + hop * stride;
        row[0] = f.hit.object;
        vstore8(f.object, 0, row + 1);
        hops = hop + 1;
        if (f.hit.prim < 0) break;
        __global const Material* m = materials + prims[f.hit.prim].material;
        if (!Material_IsSpecular(m->type)) break;
        if (m->type == APM_MAT_DIELECTRIC && ((refract_bits >> dielectric++) & 1u)) {
            DRefract info;
            DRay t = DRay_Refract(&ray, &f.hit, m->ior, params.ray_epsilon, &info);
            ray = info.tir ? DRay_Reflect(&ray, &f.hit, params.ray_epsilon) : t;
        } else {
            ray = DRay_Reflect(&ray, &f.hit, params.ray_epsilon);
        }
    }
    out[0] = o.count;
    out[1] = hops;
    out[2] = (int)disagree;
    float ox[8], oy[8];
    vstore8(o.x, 0, ox);
    vstore8(o.y, 0, oy);
    for (int k = 0; k < o.count; ++k) {
        Ray r;
        r.o = F3(camera->origin);
        r.d = Camera_Direction(camera, x + ox[k], y + oy[k]);
        r.tmin = 0.0f;
        r.tmax = INFINITY;
        int d = 0;
        bool alive = true;
        for (int hop = 0; hop < hops; ++hop) {
            __global int* actual = out + 3 + hop * stride + 1 + APM_MAX_OFFSETS;
            if (!alive) {
                actual[k] = -2;
                continue;
            }
            Hit h = Bvh_Traverse(s, &r, false);
            actual[k] = h.prim < 0 ? -1 : prims[h.prim].object;
            if (h.prim < 0) {
                alive = false;
                continue;
            }
            __global const Material* m = materials + prims[h.prim].material;
            float3 xh = r.o + h.t * r.d;
            float3 ng = Prim_Normal(prims + h.prim, xh);
            bool front = dot(ng, r.d) < 0.0f;
            float3 n = front ? ng : -ng;
            alive = Material_IsSpecular(m->type);
            if (!alive) continue;
            bool refract = m->type == APM_MAT_DIELECTRIC && ((refract_bits >> d++) & 1u);
            float eta = front ? 1.0f / m->ior : m->ior;
            if (refract && Fresnel_Dielectric(-dot(r.d, n), eta) < 1.0f) {
                r.d = Refract(r.d, n, eta);
                r.o = xh - n * params.ray_epsilon;
            } else {
                r.d = Reflect(r.d, n);
                r.o = xh + n * params.ray_epsilon;
            }
            r.tmin = params.ray_epsilon;
        }
    }
}

// One work-item per sub-sample of the tile. sample_pixel[s] is its pixel;
// sample_sub[s] = sub-sample index | (side << 16): a supersampled pixel has side = n
// and n x n stratified, jittered sub-samples; a pixel that is not has side = 1 and
// one sample at its centre.
__kernel void Eye_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                        __global const Material* materials, __global const Camera* camera,
                        EyeParams params, __global const int* sample_pixel,
                        __global const int* sample_sub, __global HitRecord* hits,
                        __global int* hit_counts, __global float* emission,
                        __global volatile int* rays) {
    int sample = get_global_id(0);
    if (sample >= params.num_samples) return;
    int pixel = sample_pixel[sample];
    int sub = sample_sub[sample] & 0xffff;
    int side = sample_sub[sample] >> 16;
    int per_pixel = side * side;
    Rng rng = Rng_Init(params.seed, (uint)pixel, (uint)sub);
    float px = (float)(pixel % camera->width), py = (float)(pixel / camera->width);
    float x = px + 0.5f, y = py + 0.5f;
    if (side > 1) {
        x = px + ((float)(sub % side) + Rng_Next(&rng)) / (float)side;
        y = py + ((float)(sub / side) + Rng_Next(&rng)) / (float)side;
    }

    SceneRef s = {nodes, prims};
    EyeBranch stack[APM_EYE_STACK];
    int sp = 0;
    stack[sp].o = F3(camera->origin);
    stack[sp].d = Camera_Direction(camera, x, y);
    stack[sp].throughput = (float3)(1.0f / (float)per_pixel);
    stack[sp].depth = 0;
    ++sp;
    int count = 0;
    float3 emitted = (float3)(0.0f);
    __global HitRecord* out = hits + (size_t)sample * params.max_hits;

    int traced = 0;
    while (sp > 0) {
        EyeBranch br = stack[--sp];
        ++traced;
        Ray ray;
        ray.o = br.o;
        ray.d = br.d;
        ray.tmin = br.depth == 0 ? 0.0f : params.ray_epsilon;
        ray.tmax = INFINITY;
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) continue;  // black background
        __global const Prim* p = prims + h.prim;
        __global const Material* m = materials + p->material;
        float3 xh = ray.o + h.t * ray.d;
        float3 ng = Prim_Normal(p, xh);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 n = front ? ng : -ng;
        if (m->type == APM_MAT_EMITTER) {
            if (front) emitted += br.throughput * F3(m->color0);
            continue;
        }
        if (!Material_IsSpecular(m->type)) {
            if (count < params.max_hits) {
                HitRecord r;
                r.position = ToFloat3(xh + n * params.ray_epsilon);
                r.material = p->material;
                r.normal = ToFloat3(n);
                r.pixel = pixel;
                r.weight = ToFloat3(br.throughput);
                r.sample = (uint)sub;
                r.wo = ToFloat3(-ray.d);
                r.pad = 0;
                out[count++] = r;
            }
            continue;
        }
        // ---- Specular chain: push the continuations that still matter ----
        if (br.depth >= params.max_specular_depth) continue;
        float3 refl_t, refr_t = (float3)(0.0f);
        float3 refr_d = (float3)(0.0f);
        if (m->type == APM_MAT_MIRROR) {
            refl_t = br.throughput * F3(m->color0);
        } else {
            float eta = front ? 1.0f / m->ior : m->ior;
            float fr = Fresnel_Dielectric(-dot(ray.d, n), eta);
            refl_t = br.throughput * fr;
            if (fr < 1.0f) {
                refr_t = br.throughput * (1.0f - fr) * F3(m->color0);
                refr_d = Refract(ray.d, n, eta);
            }
        }
        if (Luminance(refr_t) >= params.min_throughput && sp < APM_EYE_STACK) {
            stack[sp].o = xh - n * params.ray_epsilon;
            stack[sp].d = refr_d;
            stack[sp].throughput = refr_t;
            stack[sp].depth = br.depth + 1;
            ++sp;
        }
        if (Luminance(refl_t) >= params.min_throughput && sp < APM_EYE_STACK) {
            stack[sp].o = xh + n * params.ray_epsilon;
            stack[sp].d = Reflect(ray.d, n);
            stack[sp].throughput = refl_t;
            stack[sp].depth = br.depth + 1;
            ++sp;
        }
    }
    atomic_add(rays, traced);
    hit_counts[sample] = count;
    vstore3(emitted, sample, emission);
}
