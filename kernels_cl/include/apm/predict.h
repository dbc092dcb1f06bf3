// Taylor predictions of dual numbers at neighbour offsets (docs/METHOD.md §2): the
// offset sets of the three callers, predicted values at up to 8 offsets at once (one lane
// per offset), bitmasks of offsets whose predicted test differs from the centre's, and
// the compact code of a path classification.
#ifndef APM_PREDICT_H
#define APM_PREDICT_H

#include "apm/dual.h"

// Up to 8 offsets, structure of arrays: offset k is lane k, so a prediction at every
// offset is a few float8 multiply-adds.
typedef struct Offsets {
    float8 x, y, z;
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    float8 xx, yy, xy;  // as below, without the third variable (dual.h: lanes pruned)
#elif APM_DUAL_HESSIAN
    // x^2/2, y^2/2, z^2/2, xy, xz, yz: the second-order term d^T H d / 2 as a dot product
    // with the Hessian lanes.
    float8 xx, yy, zz, xy, xz, yz;
#endif
    int count;  // lanes 0 .. count-1 are used; the others are zero and never reported
} Offsets;

APM_INLINE Offsets Offsets_FromLanes(float8 x, float8 y, float8 z, int count) {
    int8 used = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(count);
    Offsets o;
    o.x = select((float8)(0.0f), x, used);
    o.y = select((float8)(0.0f), y, used);
    o.z = select((float8)(0.0f), z, used);
#if APM_DUAL_HESSIAN
    o.xx = 0.5f * o.x * o.x;
    o.yy = 0.5f * o.y * o.y;
    o.xy = o.x * o.y;
#if APM_DUAL_3VARS
    o.zz = 0.5f * o.z * o.z;
    o.xz = o.x * o.z;
    o.yz = o.y * o.z;
#endif
#endif
    o.count = count;
    return o;
}

// Photons (docs/METHOD.md §3): the 4 corners of the square of half-size h orthogonal
// to axis (the emission direction VD) at the seed point, in the Onb_Build frame (t, b):
// k = 0: -t-b, 1: +t-b, 2: +t+b, 3: -t+b (times h).
APM_INLINE Offsets Offsets_Square(float3 axis, float h) {
    float3 t, b;
    Onb_Build(axis, &t, &b);
    float4 st = (float4)(-h, h, h, -h), sb = (float4)(-h, -h, h, h);
    float8 x = (float8)(st * t.x + sb * b.x, (float4)(0.0f));
    float8 y = (float8)(st * t.y + sb * b.y, (float4)(0.0f));
    float8 z = (float8)(st * t.z + sb * b.z, (float4)(0.0f));
    return Offsets_FromLanes(x, y, z, 4);
}

// Area light (docs/METHOD.md §4; the paper's Fig. 4): its 4 vertices and 4 edge midpoints
// relative to its centre, for a parallelogram p0 + u e1 + v e2: k = 0..3: the vertices
// (u, v) = (0,0), (1,0), (1,1), (0,1); k = 4..7: the edge midpoints (1/2,0), (1,1/2),
// (1/2,1), (0,1/2).
APM_INLINE Offsets Offsets_Light(float3 e1, float3 e2) {
    float8 su = (float8)(APM_SQUARE_POINTS_X);
    float8 sv = (float8)(APM_SQUARE_POINTS_Y);
    return Offsets_FromLanes(su * e1.x + sv * e2.x, su * e1.y + sv * e2.y,
                             su * e1.z + sv * e2.z, 8);
}

// Anti-aliasing (docs/METHOD.md §4): a pixel's 4 corners and optionally its 4 edge
// midpoints, in pixels from its centre (seed variables x, y), in APM_SQUARE_POINTS order.
APM_INLINE Offsets Offsets_Pixel(bool midpoints) {
    float8 x = (float8)(APM_SQUARE_POINTS_X);
    float8 y = (float8)(APM_SQUARE_POINTS_Y);
    return Offsets_FromLanes(
        x, y, (float8)(0.0f),
        midpoints ? APM_PIXEL_POINTS_MIDPOINTS : APM_PIXEL_POINTS_CORNERS);
}

// Bits of the used lanes.
APM_INLINE uint Offsets_Mask(const Offsets* o) { return (1u << o->count) - 1u; }

// Lane k set (-1) -> bit k.
APM_INLINE uint Mask_Bits(int8 m) {
    int8 b = m & (int8)(1, 2, 4, 8, 16, 32, 64, 128);
    int4 q = b.lo | b.hi;
    int2 p = q.lo | q.hi;
    return (uint)(p.x | p.y);
}

APM_INLINE float Lanes_Max(float8 a) {
    float4 q = fmax(a.lo, a.hi);
    float2 p = fmax(q.lo, q.hi);
    return fmax(p.x, p.y);
}
APM_INLINE float Lanes_Min(float8 a) {
    float4 q = fmin(a.lo, a.hi);
    float2 p = fmin(q.lo, q.hi);
    return fmin(p.x, p.y);
}

// ---- Taylor predictions ----
// First order: f + grad f . d.
APM_INLINE float Dual_Predict1(Dual a, float3 d) { return a.s0 + dot(a.s123, d); }
// Full order of the build: + d^T H d / 2 at PARAM_DUAL_ORDER=2.
APM_INLINE float Dual_Predict(Dual a, float3 d) {
    float p = Dual_Predict1(a, d);
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    p += 0.5f * (a.s4 * d.x * d.x + a.s5 * d.y * d.y) + a.s6 * d.x * d.y;
#elif APM_DUAL_HESSIAN
    p += 0.5f * (a.s4 * d.x * d.x + a.s5 * d.y * d.y + a.s6 * d.z * d.z) +
         a.s7 * d.x * d.y + a.s8 * d.x * d.z + a.s9 * d.y * d.z;
#endif
    return p;
}

// The gradient at offset d: grad f + H d at order 2; grad f at order 1.
APM_INLINE float3 Dual_GradAt(Dual a, float3 d) {
    float3 g = a.s123;
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    g += (float3)(a.s4 * d.x + a.s6 * d.y, a.s6 * d.x + a.s5 * d.y, 0.0f);
#elif APM_DUAL_HESSIAN
    g += (float3)(a.s4 * d.x + a.s7 * d.y + a.s8 * d.z,
                  a.s7 * d.x + a.s5 * d.y + a.s9 * d.z,
                  a.s8 * d.x + a.s9 * d.y + a.s6 * d.z);
#endif
    return g;
}

// The same at every offset (lane k: offset k).
APM_INLINE float8 Dual_PredictAt1(Dual a, const Offsets* o) {
#if APM_DUAL_3VARS
    return a.s0 + a.s1 * o->x + a.s2 * o->y + a.s3 * o->z;
#else
    return a.s0 + a.s1 * o->x + a.s2 * o->y;
#endif
}
APM_INLINE float8 Dual_PredictAt(Dual a, const Offsets* o) {
    float8 p = Dual_PredictAt1(a, o);
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    p += a.s4 * o->xx + a.s5 * o->yy + a.s6 * o->xy;
#elif APM_DUAL_HESSIAN
    p += a.s4 * o->xx + a.s5 * o->yy + a.s6 * o->zz + a.s7 * o->xy + a.s8 * o->xz +
         a.s9 * o->yz;
#endif
    return p;
}

// Offsets whose predicted value lies on the other side of threshold from the centre's
// value ("> threshold" is the test; bit k for offset k).
APM_INLINE uint Predict_Crossings(Dual a, float threshold, const Offsets* o) {
    int8 side = Dual_PredictAt(a, o) > threshold;
    int8 centre = (int8)(a.s0 > threshold ? -1 : 0);
    return Mask_Bits(side ^ centre) & Offsets_Mask(o);
}

// ---- Path classification ----
// A path's classification (docs/METHOD.md §2: the object ids hit along its specular
// chain up to and including the first diffuse hit, or a miss) as a 32-bit code: FNV-1a
// over (object + 1) per hop, 0 for a miss. Equal paths give equal codes.
#define APM_PATH_CODE_INIT 2166136261u
APM_INLINE uint PathCode_Push(uint code, int object) {
    return (code ^ (uint)(object + 1)) * 16777619u;
}

#endif  // APM_PREDICT_H
