// Step 2, eye pass: traces each pixel sub-sample through its Whitted-style specular
// chain (mirror reflection; dielectric reflection and refraction, both followed) and
// records every diffuse or glossy shading point it reaches. Light seen along the chain
// is accumulated as emission.
// The seeds are the pixel position x, y: two dual variables (dual.h, lanes pruned).
#ifndef PARAM_DUAL_VARS
#define PARAM_DUAL_VARS 2
#endif
#include "apm/bvh.h"
#include "apm/camera.h"
#include "apm/footprint.h"
#include "apm/material.h"

#define APM_EYE_STACK 16

typedef struct EyeBranch {
    float3 o, d, throughput;
    int depth;
} EyeBranch;

// ---- Adaptive anti-aliasing (docs/METHOD.md §4) ----
// The ray through the pixel centre, with derivatives with respect to the image-plane
// coordinates, through its specular chain; its classification predicted at the pixel's
// neighbour points o. Eye paths split at dielectrics (Eye_Trace below follows both
// branches), so every branch pattern of the first APM_AA_BRANCH_DEPTH dielectric hits is
// tried (deeper hits refract) until one disagrees: a light seen by refraction, internal
// reflection and refraction counts. Returns that prediction (else the last one tried),
// *refract_bits its pattern; hop_objects as in Predict_PathHops.
APM_INLINE float2 Pixel_Centre(__global const Camera* camera, int pixel) {
    return (float2)((float)(pixel % camera->width) + 0.5f,
                    (float)(pixel / camera->width) + 0.5f);
}

APM_INLINE PathPrediction Pixel_Predict(SceneRef s, __global const Material* materials,
                                        __global const Camera* camera, EyeParams params,
                                        int pixel, const Offsets* o, uint* refract_bits,
                                        int8* hop_objects) {
    float2 c = Pixel_Centre(camera, pixel);
    DRay ray = DRay_Camera(camera, c.x, c.y);
    int hops = params.max_specular_depth + 1;
    const uint deep = ~0u << APM_AA_BRANCH_DEPTH;
    PathPrediction p;
    for (uint branches = 0; branches < (1u << APM_AA_BRANCH_DEPTH); ++branches) {
        *refract_bits = deep | branches;
        p = Predict_PathHops(s, materials, ray, o, hops, *refract_bits, hop_objects);
        // Disagrees, or no specular hit: every further pattern is the same path.
        if (p.disagree || p.length <= 1) break;
    }
    return p;
}

// One work-item per pixel of the tile: side[i] = n where the prediction at the pixel's
// corners (and edge midpoints) disagrees (supersample), else 1 (the centre alone).
__kernel void Eye_Classify(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials,
                           __global const Camera* camera, EyeParams params,
                           __global int* side) {
    int i = get_global_id(0);
    if (i >= params.num_pixels) return;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(params.aa_midpoints != 0);
    uint bits;
    PathPrediction p =
        Pixel_Predict(s, materials, camera, params, params.first_pixel + i, &o, &bits, 0);
    side[i] = p.disagree ? params.aa_n : 1;
}

// ---- One pixel, for the viewer's inspector ----
// Eye_Classify's decision for the pixel, per hop, with the object a ray traced for real
// through each neighbour point hits (plain floats, the same branch choices).
__kernel void Eye_Inspect(__global const BvhNode* nodes, __global const Prim* prims,
                          __global const Material* materials,
                          __global const Camera* camera, EyeParams params, int pixel,
                          __global PixelInspect* out) {
    if (get_global_id(0) != 0) return;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(params.aa_midpoints != 0);
    int8 predicted[APM_PATH_MAX];
    uint bits;
    PathPrediction p =
        Pixel_Predict(s, materials, camera, params, pixel, &o, &bits, predicted);
    out->points = o.count;
    out->hops = p.length;
    out->disagree = p.disagree;
    out->refract_bits = bits;
    vstore8(o.x, 0, out->dx);
    vstore8(o.y, 0, out->dy);
    for (int hop = 0; hop < APM_PATH_MAX; ++hop) {
        bool in = hop < p.length;
        out->centre[hop] = in ? p.objects[hop] : -2;
        vstore8(in ? predicted[hop] : (int8)(-2), 0, out->predicted[hop]);
        vstore8((int8)(-2), 0, out->actual[hop]);
    }
    float2 c = Pixel_Centre(camera, pixel);
    for (int k = 0; k < o.count; ++k) {
        Ray r;
        r.o = F3(camera->origin);
        r.d = Camera_Direction(camera, c.x + out->dx[k], c.y + out->dy[k]);
        r.tmin = 0.0f;
        r.tmax = INFINITY;
        int dielectric = 0;
        for (int hop = 0; hop < p.length; ++hop) {
            Hit h = Bvh_Traverse(s, &r, false);
            out->actual[hop][k] = h.prim < 0 ? -1 : prims[h.prim].object;
            if (h.prim < 0) break;
            __global const Material* m = materials + prims[h.prim].material;
            if (!Material_IsSpecular(m->type)) break;
            float3 err;
            float3 xh = Prim_HitPoint(prims + h.prim, r.o + h.t * r.d, h.u, h.v, &err);
            float3 ng = Prim_Normal(prims + h.prim, xh);
            bool front = dot(ng, r.d) < 0.0f;
            float3 n = front ? ng : -ng;
            Specular sp = Specular_At(m, r.d, n, front);
            bool refract = m->type == APM_MAT_DIELECTRIC &&
                           ((bits >> dielectric++) & 1u) && sp.fresnel < 1.0f;
            Specular_Continue(xh, err, r.d, n, sp, refract, &r.o, &r.d);
        }
    }
}

// Russian roulette for a specular branch whose throughput fell below `threshold`: it
// goes on with probability luminance / threshold, its throughput divided by that, so
// the chain stays unbiased (dropping it would darken glass and mirrors in every pass
// alike, a bias that no number of progressive passes removes).
APM_INLINE bool Eye_Survives(float3* throughput, float threshold, Rng* rng) {
    float l = Luminance(*throughput);
    if (l >= threshold) return true;
    if (!(l > 0.0f) || Rng_Next(rng) * threshold >= l) return false;
    *throughput *= threshold / l;
    return true;
}

// One work-item per sub-sample of the tile. sample_pixel[s] is its pixel;
// sample_sub[s] = APM_SUBSAMPLE_PACK(sub-sample index, side): a supersampled pixel has
// side = n and n x n stratified, jittered sub-samples; a pixel that is not has side = 1
// and one sample at its centre (anywhere in it with params.jitter_single).
__kernel void Eye_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                        __global const Material* materials, __global const Camera* camera,
                        EyeParams params, __global const int* sample_pixel,
                        __global const int* sample_sub, __global HitRecord* hits,
                        __global int* hit_counts, __global float* emission,
                        __global volatile int* rays) {
    int sample = get_global_id(0);
    if (sample >= params.num_samples) return;
    int pixel = sample_pixel[sample];
    int sub = sample_sub[sample] & APM_SUBSAMPLE_INDEX_MASK;
    int side = sample_sub[sample] >> APM_SUBSAMPLE_SIDE_SHIFT;
    int per_pixel = side * side;
    Rng rng = Rng_Init(params.seed, (uint)pixel, (uint)sub);
    float px = (float)(pixel % camera->width), py = (float)(pixel / camera->width);
    float x = px + 0.5f, y = py + 0.5f;
    if (side > 1) {
        x = px + ((float)(sub % side) + Rng_Next(&rng)) / (float)side;
        y = py + ((float)(sub / side) + Rng_Next(&rng)) / (float)side;
    } else if (params.jitter_single) {
        x = px + Rng_Next(&rng);
        y = py + Rng_Next(&rng);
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
        ray.tmin = 0.0f;  // spawned origins are offset off their surface
        ray.tmax = INFINITY;
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) continue;  // black background
        SurfaceHit sh = Surface_At(s, materials, &ray, h);
        __global const Material* m = sh.m;
        float3 xh = sh.x, n = sh.n, err = sh.err;
        bool front = sh.front;
        if (m->type == APM_MAT_EMITTER) {
            if (front) emitted += br.throughput * F3(m->color0);
            continue;
        }
        if (!Material_IsSpecular(m->type)) {
            if (count < params.max_hits) {
                HitRecord r;
                // Offset to the side the shadow rays leave to.
                r.position = ToFloat3(Offset_RayOrigin(xh, err, n, n));
                r.material = prims[h.prim].material;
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
        // Both branches, each weighted by its share: a mirror's reflection its tint; a
        // dielectric's reflection its Fresnel reflectance, its refraction the tinted
        // rest.
        Specular spec = Specular_At(m, ray.d, n, front);
        float3 refl_t = m->type == APM_MAT_MIRROR ? br.throughput * F3(m->color0)
                                                  : br.throughput * spec.fresnel;
        bool refracts = spec.fresnel < 1.0f;
        float3 refr_t = refracts ? br.throughput * (1.0f - spec.fresnel) * F3(m->color0)
                                 : (float3)(0.0f);
        if (refracts && Eye_Survives(&refr_t, params.min_throughput, &rng) &&
            sp < APM_EYE_STACK) {
            Specular_Continue(xh, err, ray.d, n, spec, true, &stack[sp].o, &stack[sp].d);
            stack[sp].throughput = refr_t;
            stack[sp].depth = br.depth + 1;
            ++sp;
        }
        if (Eye_Survives(&refl_t, params.min_throughput, &rng) && sp < APM_EYE_STACK) {
            Specular_Continue(xh, err, ray.d, n, spec, false, &stack[sp].o, &stack[sp].d);
            stack[sp].throughput = refl_t;
            stack[sp].depth = br.depth + 1;
            ++sp;
        }
    }
    atomic_add(rays, traced);
    hit_counts[sample] = count;
    vstore3(emitted, sample, emission);
}
