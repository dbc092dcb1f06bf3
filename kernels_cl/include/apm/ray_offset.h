// Robust ray origins (docs/METHOD.md §6, "Spawning rays"): a hit point is recomputed from
// its surface with a conservative bound on its round-off, and a ray leaving it starts
// from the point pushed along the geometric normal just past that bound, on the side it
// leaves to (Pharr, Jakob and Humphreys, Physically Based Rendering, 4th ed., 2023,
// §6.8). The push scales with the hit's own coordinates, so it stays negligible in a
// small scene far from the origin and in a large one alike, where a scene-wide epsilon
// is either too small somewhere or larger than the scene's details. Rays spawned this
// way start at tmin = 0.
//
// Plain floats and Float3, so that the host (C++) and the kernels (OpenCL C) share one
// text; the kernels get float3 forms at the end.
#ifndef APM_RAY_OFFSET_H
#define APM_RAY_OFFSET_H

#include "apm/abi.h"

#if APM_DEVICE_CODE
#define APM_FABS fabs
#define APM_SQRT sqrt
#define APM_NEXTAFTER nextafter
#define APM_HUGE INFINITY
#else
#include <cmath>
#define APM_FABS std::fabs
#define APM_SQRT std::sqrt
#define APM_NEXTAFTER std::nextafter
#define APM_HUGE HUGE_VALF
namespace apm::abi {
#endif

// gamma(n) = n u / (1 - n u), u = 2^-24: bounds the relative round-off of n successive
// float operations.
APM_INLINE float Ray_Gamma(float n) { return n * 0x1p-24f / (1.0f - n * 0x1p-24f); }

// The operation counts of the bounds below. Each covers two things: the round-off of the
// recomputed hit point, and that of the intersection test a spawned ray makes against
// the same surface (which must see its origin on the right side, or it re-hits at
// t ~ 0), with margin for OpenCL's sqrt and division (up to 3 ulp) and -cl-mad-enable.
// Sphere: reprojection ~5, |o - c|^2 - r^2 ~6, r vs sqrt(r^2) 1. Planar: p0 + u e1 +
// v e2 3, the Moller-Trumbore triple product on (o - p0) ~6 (for triangles whose
// |e1||e2| / |e1 x e2| is a few at most; slivers need more).
#define APM_RAY_ERROR_SPHERE 12.0f
#define APM_RAY_ERROR_PLANAR 12.0f

// Shadow rays end this fraction short of their (offset) end point: the intersection
// test's own round-off in t on the target's surface (pbrt's ShadowEpsilon).
#define APM_SHADOW_EPSILON 1e-4f

// The sphere point nearest x (centre p->p0, radius p->e1.x), with the bound on its
// distance from the sphere's surface per coordinate in *error.
APM_INLINE Float3 Sphere_HitPoint(APM_GLOBAL const Prim* p, Float3 x, Float3* error) {
    float dx = x.x - p->p0.x, dy = x.y - p->p0.y, dz = x.z - p->p0.z;
    float s = p->e1.x / APM_SQRT(dx * dx + dy * dy + dz * dz);
    dx *= s, dy *= s, dz *= s;
    Float3 r;
    r.x = p->p0.x + dx, r.y = p->p0.y + dy, r.z = p->p0.z + dz;
    // The reprojected offset from the centre, then the rounding of centre + offset.
    float g = Ray_Gamma(APM_RAY_ERROR_SPHERE), g1 = Ray_Gamma(1.0f);
    error->x = g * APM_FABS(dx) + g1 * APM_FABS(r.x);
    error->y = g * APM_FABS(dy) + g1 * APM_FABS(r.y);
    error->z = g * APM_FABS(dz) + g1 * APM_FABS(r.z);
    return r;
}

// The bound for any point p0 + u e1 + v e2 with u, v in [0, 1] of a planar primitive
// or area light (one bound per primitive: it does not depend on u, v).
APM_INLINE Float3 Planar_PointError(Float3 p0, Float3 e1, Float3 e2) {
    float g = Ray_Gamma(APM_RAY_ERROR_PLANAR);
    Float3 e;
    e.x = g * (APM_FABS(p0.x) + APM_FABS(e1.x) + APM_FABS(e2.x));
    e.y = g * (APM_FABS(p0.y) + APM_FABS(e1.y) + APM_FABS(e2.y));
    e.z = g * (APM_FABS(p0.z) + APM_FABS(e1.z) + APM_FABS(e2.z));
    return e;
}

// The hit point of a quad or triangle from its parameters (not o + t d, whose error
// grows with the ray's length), with its bound.
APM_INLINE Float3 Planar_HitPoint(APM_GLOBAL const Prim* p, float u, float v,
                                  Float3* error) {
    *error = Planar_PointError(p->p0, p->e1, p->e2);
    Float3 r;
    r.x = p->p0.x + u * p->e1.x + v * p->e2.x;
    r.y = p->p0.y + u * p->e1.y + v * p->e2.y;
    r.z = p->p0.z + u * p->e1.z + v * p->e2.z;
    return r;
}

// A hit on p: x = o + t d as the ray found it, (u, v) its planar parameters.
APM_INLINE Float3 Prim_HitPointF3(APM_GLOBAL const Prim* p, Float3 x, float u, float v,
                                  Float3* error) {
    return p->type == APM_PRIM_SPHERE ? Sphere_HitPoint(p, x, error)
                                      : Planar_HitPoint(p, u, v, error);
}

// p + offset, rounded one float further away from p, so that the rounding of the sum
// cannot bring it back inside the bound.
APM_INLINE float Ray_OffsetCoordinate(float p, float offset) {
    float r = p + offset;
    if (offset > 0.0f) return APM_NEXTAFTER(r, APM_HUGE);
    if (offset < 0.0f) return APM_NEXTAFTER(r, -APM_HUGE);
    return r;
}

// The origin of a ray leaving p (within `error` of the surface with unit geometric
// normal n) in direction w: p moved along n, to w's side, by the bound's extent along n.
APM_INLINE Float3 Ray_OffsetOrigin(Float3 p, Float3 error, Float3 n, Float3 w) {
    float d = APM_FABS(n.x) * error.x + APM_FABS(n.y) * error.y + APM_FABS(n.z) * error.z;
    if (n.x * w.x + n.y * w.y + n.z * w.z < 0.0f) d = -d;
    Float3 r;
    r.x = Ray_OffsetCoordinate(p.x, d * n.x);
    r.y = Ray_OffsetCoordinate(p.y, d * n.y);
    r.z = Ray_OffsetCoordinate(p.z, d * n.z);
    return r;
}

// Where a shadow ray from x to point q of a light ends: on an area light, q offset
// towards x, so that the light's own surface is not in the way; a point light's q.
APM_INLINE Float3 Light_ShadowEndF3(APM_GLOBAL const Light* l, Float3 q, Float3 x) {
    if (l->type != APM_LIGHT_AREA) return q;
    Float3 w;
    w.x = x.x - q.x, w.y = x.y - q.y, w.z = x.z - q.z;
    return Ray_OffsetOrigin(q, Planar_PointError(l->p0, l->e1, l->e2), l->n, w);
}

#if !APM_DEVICE_CODE
}  // namespace apm::abi
#endif
#undef APM_FABS
#undef APM_SQRT
#undef APM_NEXTAFTER
#undef APM_HUGE

#if APM_DEVICE_CODE
#include "apm/math.h"

// ---- float3 forms for the kernels ----
APM_INLINE float3 Prim_HitPoint(__global const Prim* p, float3 x, float u, float v,
                                float3* p_error) {
    Float3 e;
    float3 r = F3(Prim_HitPointF3(p, ToFloat3(x), u, v, &e));
    *p_error = F3(e);
    return r;
}

APM_INLINE float3 Offset_RayOrigin(float3 p, float3 p_error, float3 n, float3 w) {
    return F3(Ray_OffsetOrigin(ToFloat3(p), ToFloat3(p_error), ToFloat3(n), ToFloat3(w)));
}

APM_INLINE float3 Light_ShadowEnd(__global const Light* l, float3 q, float3 x) {
    return F3(Light_ShadowEndF3(l, ToFloat3(q), ToFloat3(x)));
}
#endif

#endif  // APM_RAY_OFFSET_H
