// Test kernels of the dual-number core (python/tests/test_dual_*.py): every operation,
// intersection, continuation and prediction, written out so that NumPy float64 references
// can check them. Built with PARAM_DUAL_ORDER=1 and 2. Every dual is written as 10 floats
// (Dual_Store: value, gradient, Hessian xx yy zz xy xz yz).
#include "apm/footprint.h"

APM_INLINE void Store3(DVec3 v, __global float* out) {
    Dual_Store(v.x, out);
    Dual_Store(v.y, out + 10);
    Dual_Store(v.z, out + 20);
}

// ---- Operations ----
#define PROBE_OPS 29  // output slots per item, 3 duals (30 floats) each

// in: s0, s1, s2 (the seed point) and eta per item. The test mirrors these expressions.
__kernel void Probe_Ops(__global const float* in, __global float* out, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    __global const float* q = in + 4 * i;
    DVec3 s = DVec3_Seed((float3)(q[0], q[1], q[2]));
    float eta = q[3];
    // Inputs with non-zero Hessians; b > 0 on [-1, 1]^3.
    Dual a = s.x + 0.3f * Dual_Mul(s.y, s.z);
    Dual b = Dual_AddF(s.y - 0.5f * Dual_Mul(s.x, s.z), 2.0f);
    Dual c = s.z + 0.25f * Dual_Mul(s.x, s.x);
    DVec3 va = DVec3_Make(a, b, c);
    DVec3 vb = DVec3_Make(b, Dual_AddF(c, 0.5f), Dual_AddF(Dual_Mul(a, s.z), -1.0f));
    __global float* o = out + (size_t)i * PROBE_OPS * 30;
#define OUT1(k, x) Dual_Store(x, o + 30 * (k))
#define OUT3(k, v) Store3(v, o + 30 * (k))
    OUT1(0, Dual_Add(a, b));
    OUT1(1, Dual_Sub(a, b));
    OUT1(2, Dual_Mul(a, b));
    OUT1(3, Dual_Div(a, b));
    OUT1(4, Dual_Sqrt(b));
    OUT1(5, Dual_Rsqrt(b));
    OUT1(6, Dual_Fabs(a));
    OUT1(7, Dual_Min(a, b));
    OUT1(8, Dual_Max(a, b));
    OUT1(9, Dual_Exp(a));
    OUT1(10, Dual_Log(b));
    OUT1(11, Dual_PowF(b, 2.7f));
    OUT1(12, Dual_Pow(b, a));
    OUT1(13, Dual_Sin(a));
    OUT1(14, Dual_Cos(a));
    OUT1(15, Dual_Recip(b));
    OUT1(16, Dual_Sqr(a));
    OUT1(17, DVec3_Dot(va, vb));
    OUT3(18, DVec3_Cross(va, vb));
    OUT1(19, DVec3_Length(va));
    OUT3(20, DVec3_Normalize(va));
    DVec3 d = DVec3_Normalize(va), nn = DVec3_Normalize(vb);
    OUT3(21, DVec3_Reflect(d, nn));
    // Refraction needs n facing the incident side: flip on the centre's value.
    if (dot(DVec3_Value(d), DVec3_Value(nn)) > 0.0f) nn = DVec3_Neg(nn);
    DRefract r = DVec3_Refract(d, nn, eta);
    OUT3(22, r.d);
    OUT1(23, r.fresnel);
    OUT1(24, r.sin2_t);
    OUT1(25, Dual_DivF(Dual_AddF(Dual_Scale(a, 2.0f), 1.0f), 3.0f));
    OUT3(26, DVec3_CrossF(va, (float3)(0.3f, -0.2f, 0.9f)));
    OUT1(27, DVec3_DotF(vb, (float3)(0.3f, -0.2f, 0.9f)));
    OUT1(28, Dual_FresnelDielectric(-DVec3_Dot(d, nn), eta));  // = slot 23
#undef OUT1
#undef OUT3
}

// Predictions at 8 offsets (3 floats each, after the seed) of a few of the expressions
// above: out per item 4 x 8 floats.
__kernel void Probe_Predict(__global const float* in, __global float* out, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    __global const float* q = in + 27 * i;
    DVec3 s = DVec3_Seed((float3)(q[0], q[1], q[2]));
    float8 ox, oy, oz;
    float tmp[24];
    for (int k = 0; k < 24; ++k) tmp[k] = q[3 + k];
    ox = (float8)(tmp[0], tmp[3], tmp[6], tmp[9], tmp[12], tmp[15], tmp[18], tmp[21]);
    oy = (float8)(tmp[1], tmp[4], tmp[7], tmp[10], tmp[13], tmp[16], tmp[19], tmp[22]);
    oz = (float8)(tmp[2], tmp[5], tmp[8], tmp[11], tmp[14], tmp[17], tmp[20], tmp[23]);
    Offsets o = Offsets_FromLanes(ox, oy, oz, 8);
    Dual a = s.x + 0.3f * Dual_Mul(s.y, s.z);
    Dual b = Dual_AddF(s.y - 0.5f * Dual_Mul(s.x, s.z), 2.0f);
    Dual c = s.z + 0.25f * Dual_Mul(s.x, s.x);
    DVec3 va = DVec3_Make(a, b, c);
    __global float* w = out + 32 * i;
    vstore8(Dual_PredictAt(Dual_Div(a, b), &o), 0, w);
    vstore8(Dual_PredictAt(Dual_Exp(a), &o), 0, w + 8);
    vstore8(Dual_PredictAt(DVec3_Normalize(va).x, &o), 0, w + 16);
    // The single-offset form must agree with the lane form.
    float8 single;
    Dual l = DVec3_Length(va);
    single.s0 = Dual_Predict(l, (float3)(ox.s0, oy.s0, oz.s0));
    single.s1 = Dual_Predict(l, (float3)(ox.s1, oy.s1, oz.s1));
    single.s2 = Dual_Predict(l, (float3)(ox.s2, oy.s2, oz.s2));
    single.s3 = Dual_Predict(l, (float3)(ox.s3, oy.s3, oz.s3));
    single.s4 = Dual_Predict(l, (float3)(ox.s4, oy.s4, oz.s4));
    single.s5 = Dual_Predict(l, (float3)(ox.s5, oy.s5, oz.s5));
    single.s6 = Dual_Predict(l, (float3)(ox.s6, oy.s6, oz.s6));
    single.s7 = Dual_Predict(l, (float3)(ox.s7, oy.s7, oz.s7));
    vstore8(single - Dual_PredictAt(l, &o), 0, w + 24);
}

// The callers' offset sets: lanes x, y, z (24 floats) and the count, for kind 0: square
// (axis, h), 1: light (e1, e2), 2: pixel corners, 3: pixel corners and midpoints.
__kernel void Probe_Offsets(__global const float* in, __global float* out) {
    float3 a = vload3(0, in), b = vload3(1, in);
    int kind = get_global_id(0);
    Offsets o = kind == 0   ? Offsets_Square(a, b.x)
                : kind == 1 ? Offsets_Light(a, b)
                            : Offsets_Pixel(kind == 3);
    __global float* w = out + 25 * kind;
    vstore8(o.x, 0, w);
    vstore8(o.y, 0, w + 8);
    vstore8(o.z, 0, w + 16);
    w[24] = (float)o.count;
}

// ---- Intersections and continuations ----
#define PROBE_HIT_DUALS 19

// in per item (28 floats): s (3), o0 (3), d0 (3), Jo (9, row-major), Jd (9), prim index.
// The ray is o = o0 + Jo s, d = normalize(d0 + Jd s). Out: the smooth quantities (sphere:
// b, c, disc; planar: t, u, v, hit or miss), then at a hit t, u, v, x (3), n (3),
// reflected d (3), refracted d (3), fresnel; flags: hit, tir.
__kernel void Probe_Intersect(__global const Prim* prims, __global const float* in,
                              float ior, __global float* out, __global int* flags,
                              int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    __global const float* q = in + 28 * i;
    DVec3 s = DVec3_Seed(vload3(0, q));
    float3 o0 = vload3(1, q), d0 = vload3(2, q);
    __global const float* jo = q + 9;
    __global const float* jd = q + 18;
    DRay ray;
    ray.o = DVec3_AddF(DVec3_Make(jo[0] * s.x + jo[1] * s.y + jo[2] * s.z,
                                  jo[3] * s.x + jo[4] * s.y + jo[5] * s.z,
                                  jo[6] * s.x + jo[7] * s.y + jo[8] * s.z),
                       o0);
    ray.d =
        DVec3_Normalize(DVec3_AddF(DVec3_Make(jd[0] * s.x + jd[1] * s.y + jd[2] * s.z,
                                              jd[3] * s.x + jd[4] * s.y + jd[5] * s.z,
                                              jd[6] * s.x + jd[7] * s.y + jd[8] * s.z),
                                   d0));
    ray.tmin = 1e-4f;
    ray.tmax = INFINITY;
    DRay_FromNowhere(&ray);
    int pi = (int)q[27];
    __global const Prim* p = prims + pi;
    Dual q0, q1, q2;
    if (p->type == APM_PRIM_SPHERE) {
        DSphere_Terms(p, &ray, &q0, &q1);
        q2 = Dual_Sqr(q0) - q1;
    } else {
        DPlanar_Eval(p, &ray, &q0, &q1, &q2);
    }
    __global float* w = out + (size_t)i * PROBE_HIT_DUALS * 10;
    Dual_Store(q0, w);
    Dual_Store(q1, w + 10);
    Dual_Store(q2, w + 20);
    DHit h;
    h.prim = pi;
    bool hit = DPrim_Intersect(p, &ray, INFINITY, &h.t, &h.u, &h.v);
    flags[2 * i] = hit;
    flags[2 * i + 1] = 0;
    if (!hit) return;
    DHit_Finish(&h, prims, &ray);
    Dual_Store(h.t, w + 30);
    Dual_Store(h.u, w + 40);
    Dual_Store(h.v, w + 50);
    Store3(h.x, w + 60);
    Store3(h.n, w + 90);
    DRay refl = DRay_Reflect(&ray, &h);
    Store3(refl.d, w + 120);
    DRefract info;
    DRay refr = DRay_Refract(&ray, &h, ior, &info);
    Store3(refr.d, w + 150);
    Dual_Store(info.fresnel, w + 180);
    flags[2 * i + 1] = info.tir;
}

// Camera rays: in (x, y) per item; out d (3 duals).
__kernel void Probe_Camera(__global const Camera* camera, __global const float* in,
                           __global float* out, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    DRay r = DRay_Camera(camera, in[2 * i], in[2 * i + 1]);
    Store3(r.d, out + 30 * i);
}

// ---- Footprint traversal and path predictions ----
// Item inputs: mode 0 (photon): PL (3), PN (3); offsets Offsets_Square(PN - PL, h).
// Mode 1/2 (camera): x, y (pixels), 4 floats unused; offsets Offsets_Pixel(mode == 2).
APM_INLINE DRay Probe_Ray(__global const Camera* camera, __global const float* q,
                          int mode, float h, Offsets* o) {
    if (mode == 0) {
        float3 pl = vload3(0, q), pn = vload3(1, q);
        *o = Offsets_Square(normalize(pn - pl), h);
        return DRay_Photon(pl, pn);
    }
    *o = Offsets_Pixel(mode == 2);
    return DRay_Camera(camera, q[0], q[1]);
}

// One hop: out_i per item: centre prim, nodes, then 8 predicted prims and 8 objects;
// out_t: 8 predicted distances.
__kernel void Probe_Footprint(__global const BvhNode* nodes, __global const Prim* prims,
                              __global const Camera* camera, __global const float* in,
                              int mode, float h, __global int* out_i,
                              __global float* out_t, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Offsets o;
    DRay ray = Probe_Ray(camera, in + 6 * i, mode, h, &o);
    SceneRef s = {nodes, prims};
    Footprint f = Footprint_Closest(s, &ray, &o);
    __global int* w = out_i + 18 * i;
    w[0] = f.hit.prim;
    w[1] = f.nodes;
    vstore8(f.prim, 0, w + 2);
    vstore8(f.object, 0, w + 10);
    vstore8(f.t, 0, out_t + 8 * i);
}

// A whole chain: out_i per item: disagree, code, length, nodes, objects[8]; out_f: the
// last hit's t and x (4 duals).
__kernel void Probe_Path(__global const BvhNode* nodes, __global const Prim* prims,
                         __global const Material* materials,
                         __global const Camera* camera, __global const float* in,
                         int mode, float h, int max_hops, uint refract_bits,
                         __global int* out_i, __global float* out_f, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Offsets o;
    DRay ray = Probe_Ray(camera, in + 6 * i, mode, h, &o);
    SceneRef s = {nodes, prims};
    PathPrediction p = Predict_Path(s, materials, ray, &o, max_hops, refract_bits);
    __global int* w = out_i + 12 * i;
    w[0] = (int)p.disagree;
    w[1] = (int)p.code;
    w[2] = p.length;
    w[3] = p.nodes;
    for (int k = 0; k < APM_PATH_MAX; ++k) w[4 + k] = k < p.length ? p.objects[k] : -2;
    __global float* wf = out_f + 40 * i;
    Dual_Store(p.hit.prim >= 0 ? p.hit.t : Dual_Const(0.0f), wf);
    if (p.hit.prim >= 0)
        Store3(p.hit.x, wf + 10);
    else
        Store3(DVec3_Const((float3)(0.0f)), wf + 10);
}

// Area light: in per item x (3), n (3), wo (3), material index. Out per item: shade,
// shadow, highlight, shade_diff, shadow_diff, highlight_diff.
__kernel void Probe_Light(__global const BvhNode* nodes, __global const Prim* prims,
                          __global const Material* materials,
                          __global const Light* lights, __global const float* in,
                          float threshold, __global int* out, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    __global const float* q = in + 10 * i;
    SceneRef s = {nodes, prims};
    LightPrediction r = Predict_AreaLight(s, lights, materials + (int)q[9], vload3(0, q),
                                          vload3(1, q), vload3(2, q), threshold, 0.0f);
    __global int* w = out + 6 * i;
    w[0] = r.shade;
    w[1] = r.shadow;
    w[2] = r.highlight;
    w[3] = (int)r.shade_diff;
    w[4] = (int)r.shadow_diff;
    w[5] = (int)r.highlight_diff;
}

// A camera ray's specular continuations: `hops` continuations off the centre's hits,
// whatever their material (refracted at hop k where bit k of refract_bits is set, else
// reflected), then the
// footprint of the last. out_i per item: the primitive that last ray leaves, its
// centre's hit primitive, then the 8 predicted primitives; out_t: the centre's
// distance, then the 8 predicted distances. Offsets_Pixel with midpoints.
__kernel void Probe_Continuation(__global const BvhNode* nodes,
                                 __global const Prim* prims,
                                 __global const Camera* camera, __global const float* in,
                                 int hops, uint refract_bits, float ior,
                                 __global int* out_i, __global float* out_t, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Offsets o = Offsets_Pixel(true);
    SceneRef s = {nodes, prims};
    DRay ray = DRay_Camera(camera, in[2 * i], in[2 * i + 1]);
    Footprint f = Footprint_Closest(s, &ray, &o);
    for (int k = 0; k < hops && f.hit.prim >= 0; ++k) {
        DRefract info;
        DRay refracted = DRay_Refract(&ray, &f.hit, ior, &info);
        ray = ((refract_bits >> k) & 1u) && !info.tir ? refracted
                                                      : DRay_Reflect(&ray, &f.hit);
        f = Footprint_Closest(s, &ray, &o);
    }
    __global int* w = out_i + 10 * i;
    w[0] = ray.from_prim;
    w[1] = f.hit.prim;
    vstore8(f.prim, 0, w + 2);
    out_t[9 * i] = f.hit.prim >= 0 ? f.hit.t.s0 : INFINITY;
    vstore8(f.t, 0, out_t + 9 * i + 1);
}
