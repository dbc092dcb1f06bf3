// indirect: final_gather (docs/METHOD.md §9): from each shading point, rays_x * rays_y
// stratified cosine-distributed rays, each followed through mirrors and glass to the
// diffuse or glossy point it reaches. The host reads the precomputed irradiance there.
// The seeds are the pixel position x, y: two dual variables (dual.h, lanes pruned).
#ifndef PARAM_DUAL_VARS
#define PARAM_DUAL_VARS 2
#endif
#include "apm/bvh.h"
#include "apm/dual_geometry.h"
#include "apm/material.h"

// A gather ray from an origin already off its surface (Offset_RayOrigin, ray_offset.h).
APM_INLINE Ray Gather_Ray(float3 o, float3 d) {
    Ray r;
    r.o = o;
    r.d = d;
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    return r;
}

// The stratified cosine direction of ray k of rays_x * rays_y about n, in the frame
// (t, b, n).
APM_INLINE float3 Gather_Local(GatherParams params, int k, Rng* rng) {
    float u1 = ((float)(k % params.rays_x) + Rng_Next(rng)) / (float)params.rays_x;
    float u2 = ((float)(k / params.rays_x) + Rng_Next(rng)) / (float)params.rays_y;
    float2 d = Sample_ConcentricDisk(u1, u2);
    return (float3)(d.x, d.y, sqrt(fmax(0.0f, 1.0f - d.x * d.x - d.y * d.y)));
}

// Follows `ray` through mirrors and glass to the diffuse or glossy point it reaches. A
// dielectric is reflected or refracted at random by its Fresnel reflectance (one path
// per ray, its expected weight the two branches' sum). *prim: the primitive of the
// first hit when that is the gather hit itself (no specular bounce), else -1.
APM_INLINE GatherHit Gather_Follow(SceneRef s, __global const Material* materials,
                                   GatherParams params, Ray ray, Rng* rng, int* traced,
                                   int* prim) {
    GatherHit g;
    g.position = g.normal = g.weight = ToFloat3((float3)(0.0f));
    g.material = -1;
    g.pad0 = g.pad1 = 0;
    *prim = -1;
    float3 throughput = (float3)(1.0f);
    for (int depth = 0;; ++depth) {
        ++*traced;
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) break;
        __global const Prim* p = s.prims + h.prim;
        __global const Material* m = materials + p->material;
        // An emitter seen directly: the eye pass's direct light has it; seen through
        // mirrors or glass from a diffuse point: the caustic map has it.
        if (m->type == APM_MAT_EMITTER) break;
        float3 err;
        float3 xh = Prim_HitPoint(p, ray.o + h.t * ray.d, h.u, h.v, &err);
        float3 ng = Prim_Normal(p, xh);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 n = front ? ng : -ng;
        if (!Material_IsSpecular(m->type)) {
            g.position = ToFloat3(xh);
            g.normal = ToFloat3(n);
            g.material = p->material;
            g.weight = ToFloat3(throughput);
            if (depth == 0) *prim = h.prim;
            break;
        }
        if (depth >= params.max_specular_depth) break;
        Specular sp = Specular_At(m, ray.d, n, front);
        bool refract = sp.fresnel < 1.0f && Rng_Next(rng) >= sp.fresnel;
        if (m->type == APM_MAT_MIRROR || refract) throughput *= F3(m->color0);
        float3 d = refract ? Refract(ray.d, n, sp.eta) : Reflect(ray.d, n);
        ray = Gather_Ray(Offset_RayOrigin(xh, err, n, d), d);
    }
    return g;
}

// One work-item per (point, ray): ray k of point i is work-item i * rays + k.
__kernel void Gather_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials, GatherParams params,
                           __global const HitRecord* points, __global GatherHit* out,
                           __global volatile int* rays) {
    const int per_point = params.rays_x * params.rays_y;
    const int gid = get_global_id(0);
    if (gid >= params.num_points * per_point) return;
    const int k = gid % per_point;
    const HitRecord hr = points[gid / per_point];
    const float3 n = F3(hr.normal);
    Rng rng =
        Rng_Init(params.seed, (uint)hr.pixel, hr.sample * (uint)per_point + (uint)k);
    float3 l = Gather_Local(params, k, &rng), t, b;
    Onb_Build(n, &t, &b);
    // The eye pass offset the shading point to the side of n already.
    Ray ray = Gather_Ray(F3(hr.position), normalize(l.x * t + l.y * b + l.z * n));
    int traced = 0, prim;
    out[gid] = Gather_Follow((SceneRef){nodes, prims}, materials, params, ray, &rng,
                             &traced, &prim);
    atomic_add(rays, traced);
}

// ---- The irradiance cache's records (docs/METHOD.md §9) ----
// The random stream of every record's gather rays (no pixel has this index).
#define APM_RECORD_STREAM 0xffffffffu

// Onb_Build with derivatives: the gather frame follows the dual normal, so the gather
// directions turn with it (the rotational gradient).
APM_INLINE void DOnb_Build(DVec3 n, DVec3* t, DVec3* b) {
    float s = n.z.s0 >= 0.0f ? 1.0f : -1.0f;
    Dual a = -Dual_Recip(Dual_AddF(n.z, s));
    Dual c = Dual_Mul(Dual_Mul(n.x, n.y), a);
    *t = DVec3_Make(Dual_AddF(s * Dual_Mul(Dual_Sqr(n.x), a), 1.0f), s * c, -s * n.x);
    *b = DVec3_Make(c, Dual_AddF(Dual_Mul(Dual_Sqr(n.y), a), s), -n.y);
}

// A DVec3 from its value and its first derivatives in the two seed variables (the
// pixel's x and y); higher terms zero. The gather's outputs read first derivatives only,
// which no higher term feeds.
APM_INLINE DVec3 DVec3_FromGradient(Float3 v, Float3 dpx, Float3 dpy) {
    DVec3 r = DVec3_Const(F3(v));
    r.x.s1 = dpx.x;
    r.y.s1 = dpx.y;
    r.z.s1 = dpx.z;
    r.x.s2 = dpy.x;
    r.y.s2 = dpy.y;
    r.z.s2 = dpy.z;
    return r;
}
// The lanes DVec3_FromGradient fills: d a / d (image x) and d a / d (image y).
APM_INLINE Float3 DVec3_DPx(DVec3 a) {
    return ToFloat3((float3)(a.x.s1, a.y.s1, a.z.s1));
}
APM_INLINE Float3 DVec3_DPy(DVec3 a) {
    return ToFloat3((float3)(a.x.s2, a.y.s2, a.z.s2));
}

// One work-item per record. A record is the camera ray through image point points[i]
// (pixels), with derivatives with respect to it, to its first hit; when that hit is
// diffuse or glossy it writes the hit as the record's frame (frames[i]) and as its
// primary (primaries[i]; material -1: not diffuse or glossy, no record). Traced once
// here, not once per gather ray.
__kernel void Gather_RecordFrames(
    __global const BvhNode* nodes, __global const Prim* prims,
    __global const Material* materials, __global const Camera* camera,
    GatherParams params, __global const float* points, __global HitRecord* primaries,
    __global GatherFrame* frames, __global volatile int* rays) {
    const int i = get_global_id(0);
    if (i >= params.num_points) return;
    const float px = points[2 * i], py = points[2 * i + 1];
    SceneRef s = {nodes, prims};
    DRay eye = DRay_Camera(camera, px, py);
    Ray r = {DVec3_Value(eye.o), DVec3_Value(eye.d), 0.0f, INFINITY};
    Hit h = Bvh_Traverse(s, &r, false);
    DHit dh;
    dh.prim = h.prim;
    bool ok = h.prim >= 0 &&
              !Material_IsSpecular(materials[prims[h.prim].material].type) &&
              materials[prims[h.prim].material].type != APM_MAT_EMITTER &&
              DPrim_Intersect(prims + h.prim, &eye, INFINITY, &dh.t, &dh.u, &dh.v);
    GatherFrame f;
    f.x = f.x_dpx = f.x_dpy = f.n = f.n_dpx = f.n_dpy = f.surface = f.error =
        ToFloat3((float3)(0.0f));
    f.prim = -1;
    f.pad0 = f.pad1 = f.pad2 = f.pad3 = f.pad4 = f.pad5 = f.pad6 = 0;
    HitRecord pr;
    pr.position = pr.normal = pr.weight = pr.wo = ToFloat3((float3)(0.0f));
    pr.material = -1;
    pr.pixel = -1;
    pr.sample = 0;
    pr.pad = 0;
    if (ok) {
        DHit_Finish(&dh, prims, &eye);
        bool front;
        DVec3 n = DHit_FacingNormal(&dh, &eye, &front);
        float3 x = DVec3_Value(dh.x), nv = DVec3_Value(n);
        pr.position = ToFloat3(x);
        pr.material = prims[h.prim].material;
        pr.normal = ToFloat3(nv);
        pr.pixel = (int)py * camera->width + (int)px;
        pr.weight = ToFloat3((float3)(1.0f));
        pr.wo = ToFloat3(-DVec3_Value(eye.d));
        f.prim = h.prim;
        f.x = ToFloat3(x);
        f.x_dpx = DVec3_DPx(dh.x);
        f.x_dpy = DVec3_DPy(dh.x);
        f.n = ToFloat3(nv);
        f.n_dpx = DVec3_DPx(n);
        f.n_dpy = DVec3_DPy(n);
        float3 err;
        f.surface =
            ToFloat3(Prim_HitPoint(prims + h.prim, r.o + h.t * r.d, h.u, h.v, &err));
        f.error = ToFloat3(err);
    }
    primaries[i] = pr;
    frames[i] = f;
    atomic_add(rays, 1);
}

// One work-item per (record, ray): ray k of record i is work-item i * rays + k. Its
// gather ray leaves the record's frame (Gather_RecordFrames) in a frame that follows the
// hit's dual normal, and a ray that reaches a diffuse point without a specular bounce
// returns that point's derivatives (the translational and rotational parts together).
// Rays through mirrors or glass return zero derivatives, and a record with no frame
// returns misses.
__kernel void Gather_Records(__global const BvhNode* nodes, __global const Prim* prims,
                             __global const Material* materials, GatherParams params,
                             __global const GatherFrame* frames,
                             __global GatherDualHit* out, __global volatile int* rays) {
    const int per_point = params.rays_x * params.rays_y;
    const int gid = get_global_id(0);
    if (gid >= params.num_points * per_point) return;
    const int k = gid % per_point, i = gid / per_point;
    SceneRef s = {nodes, prims};
    const GatherFrame f = frames[i];
    GatherDualHit o;
    o.position = o.normal = o.weight = o.dx_dpx = o.dx_dpy = ToFloat3((float3)(0.0f));
    o.material = -1;
    o.pad0 = o.pad1 = o.pad2 = o.pad3 = 0;
    if (f.prim >= 0) {
        DVec3 n = DVec3_FromGradient(f.n, f.n_dpx, f.n_dpy);
        DVec3 xd = DVec3_FromGradient(f.x, f.x_dpx, f.x_dpy);
        float3 x = F3(f.x), nv = F3(f.n);
        // Every record of a pass draws the same jitter for its ray k, so that the Monte
        // Carlo error of neighbouring records is correlated: their difference, which the
        // cache's placement compares, is the irradiance's change and not noise.
        Rng rng = Rng_Init(params.seed, APM_RECORD_STREAM, (uint)k);
        float3 l = Gather_Local(params, k, &rng);
        DVec3 t, b;
        DOnb_Build(n, &t, &b);
        DRay g;
        DRay_FromNowhere(&g);  // DPrim_Intersect below, not a footprint traversal
        g.d = DVec3_Normalize(DVec3_Add(
            DVec3_Add(DVec3_Scale(t, l.x), DVec3_Scale(b, l.y)), DVec3_Scale(n, l.z)));
        Ray gv =
            Gather_Ray(Offset_RayOrigin(F3(f.surface), F3(f.error), nv, DVec3_Value(g.d)),
                       DVec3_Value(g.d));
        // The offset moves the value only: the derivatives stay the hit point's.
        g.o = DVec3_AddF(xd, gv.o - x);
        g.tmin = gv.tmin;
        g.tmax = INFINITY;
        int prim, traced = 0;
        GatherHit gh = Gather_Follow(s, materials, params, gv, &rng, &traced, &prim);
        o.position = gh.position;
        o.material = gh.material;
        o.normal = gh.normal;
        o.weight = gh.weight;
        Dual tt, uu, vv;
        if (prim >= 0 && DPrim_Intersect(prims + prim, &g, INFINITY, &tt, &uu, &vv)) {
            DVec3 xg = DVec3_Add(g.o, DVec3_MulD(g.d, tt));
            o.dx_dpx = DVec3_DPx(xg);
            o.dx_dpy = DVec3_DPy(xg);
        }
        atomic_add(rays, traced);
    }
    out[gid] = o;
}
