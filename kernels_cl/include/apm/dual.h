// Forward-mode dual numbers (docs/METHOD.md §2): a value with its gradient and, with
// PARAM_DUAL_ORDER=2, its symmetric Hessian, with respect to up to 3 seed variables.
//
// One code path for both orders: a Dual is one OpenCL vector whose layout depends on the
// knob, and every rule is written once. The linear part of a rule (value, gradient and
// the f' * H term of the Hessian) is one vector expression over all lanes; the
// second-order outer-product terms are added under #if APM_DUAL_HESSIAN. Inside a
// work-item these are SIMD instructions, which PoCL cannot get by vectorising across
// work-items in traversal loops (docs/PERFORMANCE.md, "PoCL pitfalls", 5).
//
// Lanes: s0 value, s1..s3 d/ds0..d/ds2, and (order 2) s4..s9 the Hessian entries
// xx, yy, zz, xy, xz, yz. Order 2 uses a float16 of which s10..s15 are padding: never
// read, and possibly not zero (inf * 0 in a padding lane is harmless).
//
// Lanes pruned per stage: a kernel file whose seeds are 2 variables (the camera's pixel
// x, y) defines PARAM_DUAL_VARS 2 before its includes. Then the predictions skip the
// third variable, and an order-2 Dual is a float8: s0 value, s1 s2 the gradient, s3 the
// third partial (kept, zero, so that .s123 stays the gradient), s4 s5 s6 the Hessian
// entries xx, yy, xy, s7 padding. Every kept lane is computed by the same expression as
// in the full layout, so the values equal the full duals'
// (python/tests/test_dual_lanes.py); seed variable 2 (Dual_Var(v, 2), DVec3_Seed) must
// not be used.
//
// Conventions where a function is not differentiable:
// - Dual_Min / Dual_Max: at a tie the FIRST argument is returned with its derivatives.
// - Dual_Fabs at 0: the derivatives of +a (the v >= 0 side).
// - Dual_Sqrt / Dual_Rsqrt at v <= 0: the derivative factors use max(v, 1e-30), so a
//   tangent ray gives huge but finite derivatives (no NaN in unused gradient lanes).
// - Dual_Log, Dual_PowF with a non-integer exponent, Dual_Pow: v > 0 only.
#ifndef APM_DUAL_H
#define APM_DUAL_H

#include "apm/math.h"

#ifndef PARAM_DUAL_ORDER
#define PARAM_DUAL_ORDER 1
#endif

#ifndef PARAM_DUAL_VARS
#define PARAM_DUAL_VARS 3
#endif
#if PARAM_DUAL_VARS != 2 && PARAM_DUAL_VARS != 3
#error "PARAM_DUAL_VARS must be 2 or 3"
#endif
#define APM_DUAL_3VARS (PARAM_DUAL_VARS == 3)

#if PARAM_DUAL_ORDER == 1
typedef float4 Dual;  // 16 bytes: one SSE register
#define APM_DUAL_HESSIAN 0
#elif PARAM_DUAL_ORDER == 2 && !APM_DUAL_3VARS
typedef float8 Dual;  // 32 bytes: one AVX2 register
#define APM_DUAL_HESSIAN 1
#elif PARAM_DUAL_ORDER == 2
typedef float16 Dual;  // 64 bytes: one AVX-512 register (two AVX2 ones)
#define APM_DUAL_HESSIAN 1
#else
#error "PARAM_DUAL_ORDER must be 1 or 2"
#endif

// Smallest argument of the sqrt/rsqrt derivative factors (see the header comment).
#define APM_DUAL_SQRT_FLOOR 1e-30f

// ---- Construction and access ----
APM_INLINE Dual Dual_Const(float v) {
    Dual r = (Dual)(0.0f);
    r.s0 = v;
    return r;
}

// Seed variable i (0, 1 or 2) with value v: gradient e_i, Hessian zero.
APM_INLINE Dual Dual_Var(float v, int i) {
    Dual r = (Dual)(0.0f);
    r.s0 = v;
    r.s1 = i == 0 ? 1.0f : 0.0f;
    r.s2 = i == 1 ? 1.0f : 0.0f;
    r.s3 = i == 2 ? 1.0f : 0.0f;
    return r;
}

APM_INLINE float Dual_Value(Dual a) { return a.s0; }
APM_INLINE float3 Dual_Grad(Dual a) { return a.s123; }

// Hessian entry (i, j); zero at order 1.
APM_INLINE float Dual_Hess(Dual a, int i, int j) {
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    if (i == j) return i == 0 ? a.s4 : (i == 1 ? a.s5 : 0.0f);
    return i + j == 1 ? a.s6 : 0.0f;
#elif APM_DUAL_HESSIAN
    if (i == j) return i == 0 ? a.s4 : (i == 1 ? a.s5 : a.s6);
    int k = i + j;  // (0,1) -> 1, (0,2) -> 2, (1,2) -> 3
    return k == 1 ? a.s7 : (k == 2 ? a.s8 : a.s9);
#else
    return 0.0f;
#endif
}

// Value, gradient and Hessian (xx, yy, zz, xy, xz, yz; zeros at order 1): 10 floats, the
// same for both orders so that tests and debug dumps read one format.
APM_INLINE void Dual_Store(Dual a, __global float* out) {
    out[0] = a.s0;
    out[1] = a.s1;
    out[2] = a.s2;
    out[3] = a.s3;
#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
    out[4] = a.s4;
    out[5] = a.s5;
    out[6] = 0.0f;
    out[7] = a.s6;
    out[8] = out[9] = 0.0f;
#elif APM_DUAL_HESSIAN
    out[4] = a.s4;
    out[5] = a.s5;
    out[6] = a.s6;
    out[7] = a.s7;
    out[8] = a.s8;
    out[9] = a.s9;
#else
    for (int i = 4; i < 10; ++i) out[i] = 0.0f;
#endif
}

#if APM_DUAL_HESSIAN && !APM_DUAL_3VARS
// Hessian lanes of g_a g_b^T + g_b g_a^T (xx, yy, xy), zero elsewhere: the second-order
// term of the product rule (and, with a == b, twice that of the chain rule).
APM_INLINE Dual Dual_Outer(Dual a, Dual b) {
    Dual ai = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, a.s1, a.s2, a.s1, 0.0f);
    Dual aj = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, a.s1, a.s2, a.s2, 0.0f);
    Dual bi = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, b.s1, b.s2, b.s1, 0.0f);
    Dual bj = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, b.s1, b.s2, b.s2, 0.0f);
    return ai * bj + aj * bi;
}
#elif APM_DUAL_HESSIAN
// Hessian lanes of g_a g_b^T + g_b g_a^T, zero elsewhere: the second-order term of the
// product rule (and, with a == b, twice that of the chain rule).
APM_INLINE Dual Dual_Outer(Dual a, Dual b) {
    Dual ai = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, a.s1, a.s2, a.s3, a.s1, a.s1, a.s2, 0.0f,
                     0.0f, 0.0f, 0.0f, 0.0f, 0.0f);
    Dual aj = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, a.s1, a.s2, a.s3, a.s2, a.s3, a.s3, 0.0f,
                     0.0f, 0.0f, 0.0f, 0.0f, 0.0f);
    Dual bi = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, b.s1, b.s2, b.s3, b.s1, b.s1, b.s2, 0.0f,
                     0.0f, 0.0f, 0.0f, 0.0f, 0.0f);
    Dual bj = (Dual)(0.0f, 0.0f, 0.0f, 0.0f, b.s1, b.s2, b.s3, b.s2, b.s3, b.s3, 0.0f,
                     0.0f, 0.0f, 0.0f, 0.0f, 0.0f);
    return ai * bj + aj * bi;
}
#endif

// f(a) from f(v), f'(v), f''(v): gradient f' g, Hessian f' H + f'' g g^T.
APM_INLINE Dual Dual_Chain(Dual a, float f, float df, float ddf) {
    Dual r = df * a;
#if APM_DUAL_HESSIAN
    r += (0.5f * ddf) * Dual_Outer(a, a);
#endif
    r.s0 = f;
    return r;
}

// ---- Arithmetic ----
// Linear operations act on all lanes alike.
APM_INLINE Dual Dual_Add(Dual a, Dual b) { return a + b; }
APM_INLINE Dual Dual_Sub(Dual a, Dual b) { return a - b; }
APM_INLINE Dual Dual_Neg(Dual a) { return -a; }
APM_INLINE Dual Dual_Scale(Dual a, float s) { return a * s; }
APM_INLINE Dual Dual_AddF(Dual a, float s) {
    a.s0 += s;
    return a;
}

APM_INLINE Dual Dual_Mul(Dual a, Dual b) {
    Dual r = a.s0 * b + b.s0 * a;  // gradient and a H_b + b H_a; lane 0 fixed below
#if APM_DUAL_HESSIAN
    r += Dual_Outer(a, b);
#endif
    r.s0 = a.s0 * b.s0;
    return r;
}

APM_INLINE Dual Dual_Sqr(Dual a) { return Dual_Chain(a, a.s0 * a.s0, 2.0f * a.s0, 2.0f); }

APM_INLINE Dual Dual_Recip(Dual a) {
    float r = 1.0f / a.s0;
    return Dual_Chain(a, r, -r * r, 2.0f * r * r * r);
}

APM_INLINE Dual Dual_Div(Dual a, Dual b) { return Dual_Mul(a, Dual_Recip(b)); }

// a / s for a plain divisor.
APM_INLINE Dual Dual_DivF(Dual a, float s) { return a * (1.0f / s); }

APM_INLINE Dual Dual_Sqrt(Dual a) {
    float s = sqrt(fmax(a.s0, 0.0f));
    float rs = rsqrt(fmax(a.s0, APM_DUAL_SQRT_FLOOR));
    // f' = 1 / (2 sqrt v), f'' = -1 / (4 v sqrt v)
    return Dual_Chain(a, s, 0.5f * rs, -0.25f * rs * rs * rs);
}

APM_INLINE Dual Dual_Rsqrt(Dual a) {
    float rs = rsqrt(fmax(a.s0, APM_DUAL_SQRT_FLOOR));
    float r3 = rs * rs * rs;
    // f' = -v^(-3/2) / 2, f'' = 3 v^(-5/2) / 4
    return Dual_Chain(a, rsqrt(a.s0), -0.5f * r3, 0.75f * r3 * rs * rs);
}

APM_INLINE Dual Dual_Fabs(Dual a) { return a.s0 >= 0.0f ? a : -a; }
APM_INLINE Dual Dual_Min(Dual a, Dual b) { return a.s0 <= b.s0 ? a : b; }
APM_INLINE Dual Dual_Max(Dual a, Dual b) { return a.s0 >= b.s0 ? a : b; }

APM_INLINE Dual Dual_Exp(Dual a) {
    float e = exp(a.s0);
    return Dual_Chain(a, e, e, e);
}

APM_INLINE Dual Dual_Log(Dual a) {
    float r = 1.0f / a.s0;
    return Dual_Chain(a, log(a.s0), r, -r * r);
}

// a^p for a plain exponent; v > 0, or any v for an integer p.
APM_INLINE Dual Dual_PowF(Dual a, float p) {
    // Three pows rather than v^(p-2) * v^2, which is 0 * inf at v = 0 for p < 2.
    float v = a.s0;
    return Dual_Chain(a, pow(v, p), p * pow(v, p - 1.0f),
                      p * (p - 1.0f) * pow(v, p - 2.0f));
}

// a^b with both dual: exp(b log a), v > 0.
APM_INLINE Dual Dual_Pow(Dual a, Dual b) { return Dual_Exp(Dual_Mul(b, Dual_Log(a))); }

APM_INLINE Dual Dual_Sin(Dual a) {
    float s = sin(a.s0), c = cos(a.s0);
    return Dual_Chain(a, s, c, -s);
}

APM_INLINE Dual Dual_Cos(Dual a) {
    float s = sin(a.s0), c = cos(a.s0);
    return Dual_Chain(a, c, -s, -c);
}

// ---- 3-vectors of duals ----
// Array of structures: each component is one Dual vector, so vector algebra is a short
// sequence of full-width Dual operations.
typedef struct DVec3 {
    Dual x, y, z;
} DVec3;

APM_INLINE DVec3 DVec3_Make(Dual x, Dual y, Dual z) {
    DVec3 r = {x, y, z};
    return r;
}
APM_INLINE DVec3 DVec3_Const(float3 v) {
    return DVec3_Make(Dual_Const(v.x), Dual_Const(v.y), Dual_Const(v.z));
}
// The seed point: value v, Jacobian the identity (docs/METHOD.md §2: the seeds).
APM_INLINE DVec3 DVec3_Seed(float3 v) {
    return DVec3_Make(Dual_Var(v.x, 0), Dual_Var(v.y, 1), Dual_Var(v.z, 2));
}
APM_INLINE float3 DVec3_Value(DVec3 a) { return (float3)(a.x.s0, a.y.s0, a.z.s0); }
// Whether every derivative term of a is zero (a constant, e.g. a pinhole camera's or a
// shading point's origin): then its prediction at every offset is its value.
APM_INLINE bool DVec3_IsConst(DVec3 a) {
    Dual terms = fabs(a.x) + fabs(a.y) + fabs(a.z);
    terms.s0 = 0.0f;
    return all(terms == (Dual)(0.0f));
}

APM_INLINE DVec3 DVec3_Add(DVec3 a, DVec3 b) {
    return DVec3_Make(a.x + b.x, a.y + b.y, a.z + b.z);
}
APM_INLINE DVec3 DVec3_Sub(DVec3 a, DVec3 b) {
    return DVec3_Make(a.x - b.x, a.y - b.y, a.z - b.z);
}
APM_INLINE DVec3 DVec3_Neg(DVec3 a) { return DVec3_Make(-a.x, -a.y, -a.z); }
APM_INLINE DVec3 DVec3_Scale(DVec3 a, float s) {
    return DVec3_Make(a.x * s, a.y * s, a.z * s);
}
APM_INLINE DVec3 DVec3_AddF(DVec3 a, float3 b) {
    return DVec3_Make(Dual_AddF(a.x, b.x), Dual_AddF(a.y, b.y), Dual_AddF(a.z, b.z));
}
// a * s for a dual scalar s.
APM_INLINE DVec3 DVec3_MulD(DVec3 a, Dual s) {
    return DVec3_Make(Dual_Mul(a.x, s), Dual_Mul(a.y, s), Dual_Mul(a.z, s));
}
// v * s for a plain vector v and a dual scalar s.
APM_INLINE DVec3 DVec3_FromScaled(float3 v, Dual s) {
    return DVec3_Make(v.x * s, v.y * s, v.z * s);
}

APM_INLINE Dual DVec3_Dot(DVec3 a, DVec3 b) {
    return Dual_Mul(a.x, b.x) + Dual_Mul(a.y, b.y) + Dual_Mul(a.z, b.z);
}
// Dot with a plain vector: linear, so no product-rule terms.
APM_INLINE Dual DVec3_DotF(DVec3 a, float3 b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

APM_INLINE DVec3 DVec3_Cross(DVec3 a, DVec3 b) {
    return DVec3_Make(Dual_Mul(a.y, b.z) - Dual_Mul(a.z, b.y),
                      Dual_Mul(a.z, b.x) - Dual_Mul(a.x, b.z),
                      Dual_Mul(a.x, b.y) - Dual_Mul(a.y, b.x));
}
APM_INLINE DVec3 DVec3_CrossF(DVec3 a, float3 b) {
    return DVec3_Make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z,
                      a.x * b.y - a.y * b.x);
}

APM_INLINE Dual DVec3_Length(DVec3 a) { return Dual_Sqrt(DVec3_Dot(a, a)); }
APM_INLINE DVec3 DVec3_Normalize(DVec3 a) {
    return DVec3_MulD(a, Dual_Rsqrt(DVec3_Dot(a, a)));
}

// Mirror reflection of d about the unit normal n (either orientation).
APM_INLINE DVec3 DVec3_Reflect(DVec3 d, DVec3 n) {
    return DVec3_Sub(d, DVec3_MulD(n, Dual_Scale(DVec3_Dot(d, n), 2.0f)));
}

// ---- Dielectric boundary ----
// Unpolarised Fresnel reflectance (material.h's Fresnel_Dielectric with derivatives) from
// cos_i and cos_t; both positive.
APM_INLINE Dual Dual_FresnelTerms(Dual cos_i, Dual cos_t, float eta) {
    Dual ei = eta * cos_i, et = eta * cos_t;
    Dual rs = Dual_Div(ei - cos_t, ei + cos_t);
    Dual rp = Dual_Div(cos_i - et, cos_i + et);
    return 0.5f * (Dual_Sqr(rs) + Dual_Sqr(rp));
}

// sin^2 of the transmitted angle, eta^2 (1 - cos_i^2): total internal reflection at >= 1.
APM_INLINE Dual Dual_Sin2T(Dual cos_i, float eta) {
    return (eta * eta) * Dual_Max(Dual_AddF(-Dual_Sqr(cos_i), 1.0f), Dual_Const(0.0f));
}

// Reflectance for cos_i > 0 on the incident side, eta = n_incident / n_transmitted; 1 (a
// constant) at total internal reflection.
APM_INLINE Dual Dual_FresnelDielectric(Dual cos_i, float eta) {
    Dual sin2_t = Dual_Sin2T(cos_i, eta);
    if (sin2_t.s0 >= 1.0f) return Dual_Const(1.0f);
    return Dual_FresnelTerms(cos_i, Dual_Sqrt(Dual_AddF(-sin2_t, 1.0f)), eta);
}

typedef struct DRefract {
    DVec3 d;       // refracted unit direction; zero at total internal reflection
    Dual fresnel;  // reflectance R (transmittance 1 - R); the constant 1 at TIR
    Dual sin2_t;   // TIR where it reaches 1: predict it to find the critical-angle edge
    bool tir;      // the centre is totally internally reflected
} DRefract;

// Snell refraction of unit d about the unit normal n facing the incident side (d.n < 0),
// eta = n_incident / n_transmitted; material.h's Refract with derivatives.
APM_INLINE DRefract DVec3_Refract(DVec3 d, DVec3 n, float eta) {
    DRefract r;
    Dual cos_i = -DVec3_Dot(d, n);
    r.sin2_t = Dual_Sin2T(cos_i, eta);
    r.tir = r.sin2_t.s0 >= 1.0f;
    if (r.tir) {
        r.d = DVec3_Const((float3)(0.0f));
        r.fresnel = Dual_Const(1.0f);
        return r;
    }
    Dual cos_t = Dual_Sqrt(Dual_AddF(-r.sin2_t, 1.0f));
    // eta d + (eta cos_i - cos_t) n is unit for unit d, n: no renormalisation needed.
    r.d = DVec3_Add(DVec3_Scale(d, eta), DVec3_MulD(n, eta * cos_i - cos_t));
    r.fresnel = Dual_FresnelTerms(cos_i, cos_t, eta);
    return r;
}

#endif  // APM_DUAL_H
