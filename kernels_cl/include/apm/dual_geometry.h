// Rays with derivatives: the seeded rays of the three callers (photon, camera; the
// light's shadow segment is built in footprint.h), ray-primitive intersection with
// derivatives in geometry.h's conventions, and the specular continuations (mirror
// reflection, dielectric reflection and refraction) that carry the derivatives along a
// specular chain.
#ifndef APM_DUAL_GEOMETRY_H
#define APM_DUAL_GEOMETRY_H

#include "apm/camera.h"
#include "apm/dual.h"
#include "apm/geometry.h"
#include "apm/ray_offset.h"

typedef struct DRay {
    DVec3 o, d;  // d is unit, so its derivatives keep d.d = 1 to the order carried
    float tmin, tmax;
    // The primitive the ray leaves (-1: none) and whether it leaves into a sphere's
    // inside. Only the centre's origin is offset off that surface: a neighbour's
    // predicted origin lies on the surface's expansion, and where the neighbours spread
    // wide it re-hit the surface at t ~ 0 from tmin = 0. So the footprint traversal
    // (footprint.h) takes no hit on it but a sphere's far root when leaving inward.
    int from_prim;
    bool from_inside;
} DRay;

// A ray that leaves no primitive.
APM_INLINE void DRay_FromNowhere(DRay* r) {
    r->from_prim = -1;
    r->from_inside = false;
}

// A centre hit with derivatives.
typedef struct DHit {
    Dual t;          // distance along the ray
    Dual u, v;       // quad/triangle parameters of the hit point (sphere: 0)
    DVec3 x;         // hit point: its value recomputed from the surface (ray_offset.h)
    float3 x_error;  // bound on the value's round-off (ray_offset.h)
    DVec3 n;     // unit geometric normal, not flipped towards the ray (as Prim_Normal)
    int prim;    // index into the BVH-ordered primitive array, -1 on a miss
    int object;  // Prim.object of that primitive, -1 on a miss
} DHit;

// ---- Seeded rays ----
// Photon (docs/METHOD.md §2): seed PN = PL + VD with identity Jacobian, origin PL
// fixed (already offset off the light, ray_offset.h), direction normalize(PN - PL).
APM_INLINE DRay DRay_Photon(float3 origin, float3 seed_point) {
    DRay r;
    r.o = DVec3_Const(origin);
    r.d = DVec3_Normalize(DVec3_AddF(DVec3_Seed(seed_point), -origin));
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    DRay_FromNowhere(&r);  // the light is not in the BVH
    return r;
}

// Pinhole camera ray through image-plane point (x, y) in pixels (camera.h's
// Camera_Direction); seed variables 0 and 1 are x and y.
APM_INLINE DRay DRay_Camera(__global const Camera* c, float x, float y) {
    Dual sx = Dual_AddF(Dual_Var(x, 0) * (2.0f / (float)c->width), -1.0f);
    Dual sy = Dual_AddF(Dual_Var(y, 1) * (-2.0f / (float)c->height), 1.0f);
    DVec3 d =
        DVec3_Add(DVec3_FromScaled(F3(c->right), sx), DVec3_FromScaled(F3(c->up), sy));
    DRay r;
    r.o = DVec3_Const(F3(c->origin));
    r.d = DVec3_Normalize(DVec3_AddF(d, F3(c->forward)));
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    DRay_FromNowhere(&r);
    return r;
}

// ---- The smooth quantities that decide hit or miss ----
// They are defined whether the centre ray hits or misses, so that their expansion
// predicts a neighbour's hit from a centre miss (docs/METHOD.md §2). The terms below
// are polynomial in the ray (origin, direction); the decisions (disc >= 0, t in range,
// (u, v) inside) are rational or quadratic in them and are evaluated exactly, per offset,
// from the terms' predictions (footprint.h). Expanding t, u, v themselves would expand a
// rational function with a pole where the ray is parallel to the plane: after a curved
// mirror the second-order expansion then overshoots into false hits (measured: 3x the
// false alarms; see python/tests/test_dual_predict.py).

// Sphere: |o + t d - centre|^2 = r^2 with unit d: b = (o - centre).d,
// c = |o - centre|^2 - r^2, roots t = -b +- sqrt(b^2 - c).
APM_INLINE void DSphere_Terms(__global const Prim* p, const DRay* ray, Dual* b, Dual* c) {
    DVec3 oc = DVec3_AddF(ray->o, -F3(p->p0));
    *b = DVec3_Dot(oc, ray->d);
    *c = Dual_AddF(DVec3_Dot(oc, oc), -p->e1.y);
}

// b and the discriminant b^2 - c.
APM_INLINE void DSphere_Eval(__global const Prim* p, const DRay* ray, Dual* b,
                             Dual* disc) {
    Dual c;
    DSphere_Terms(p, ray, b, &c);
    *disc = Dual_Sqr(*b) - c;
}

// geometry.h's root rule: the nearer root if beyond tmin, else the farther one.
APM_INLINE float Sphere_Root(float b, float disc, float tmin) {
    float sq = sqrt(fmax(disc, 0.0f));
    float t = -b - sq;
    return t > tmin ? t : sq - b;
}
APM_INLINE float8 Sphere_Root8(float8 b, float8 disc, float tmin) {
    float8 sq = sqrt(fmax(disc, 0.0f));
    float8 t = -b - sq;
    return select(sq - b, t, t > tmin);
}
// The same root with derivatives; disc > 0 (a centre hit).
APM_INLINE Dual DSphere_T(Dual b, Dual disc, float tmin) {
    Dual sq = Dual_Sqrt(disc);
    Dual t = -b - sq;
    return t.s0 > tmin ? t : sq - b;
}

// Rays this close to parallel to a plane are treated as missing it (cosine with the
// normal; float round-off on a unit direction is ~1e-7).
#define APM_PLANAR_MIN_COS 1e-9f

// Quad/triangle p0 + u e1 + v e2 with unit normal n: the plane distance t = num / den and
// the parameters u = pu + t du, v = pv + t dv of o + t d, where (a1, a2 the dual basis of
// e1, e2 in the plane) num = (p0 - o).n, den = d.n, pu = (o - p0).a1, du = d.a1, and the
// same with a2 for v. All six are linear in the ray.
typedef struct DPlanarTerms {
    Dual num, den, pu, du, pv, dv;
} DPlanarTerms;

// Dual basis of the plane: a1.e1 = a2.e2 = 1, a1.e2 = a2.e1 = 0. Both normalisers are
// n.(e1 x e2), so one division serves.
APM_INLINE void Planar_DualBasis(__global const Prim* p, float3* a1, float3* a2) {
    float3 n = F3(p->n), e1 = F3(p->e1), e2 = F3(p->e2);
    float3 c1 = cross(e2, n), c2 = cross(n, e1);
    float inv = 1.0f / dot(e1, c1);
    *a1 = c1 * inv;
    *a2 = c2 * inv;
}

APM_INLINE DPlanarTerms DPlanar_Terms(__global const Prim* p, const DRay* ray) {
    float3 n = F3(p->n), a1, a2;
    Planar_DualBasis(p, &a1, &a2);
    DVec3 po = DVec3_AddF(ray->o, -F3(p->p0));
    DPlanarTerms k;
    k.num = -DVec3_DotF(po, n);
    k.den = DVec3_DotF(ray->d, n);
    k.pu = DVec3_DotF(po, a1);
    k.du = DVec3_DotF(ray->d, a1);
    k.pv = DVec3_DotF(po, a2);
    k.dv = DVec3_DotF(ray->d, a2);
    return k;
}

// t, u, v with derivatives (the values of geometry.h's Moller-Trumbore up to round-off);
// a ray parallel to the plane gets t = u = v = -1.
APM_INLINE void DPlanar_FromTerms(const DPlanarTerms* k, Dual* t, Dual* u, Dual* v) {
    if (fabs(k->den.s0) < APM_PLANAR_MIN_COS) {
        *t = *u = *v = Dual_Const(-1.0f);
        return;
    }
    *t = Dual_Div(k->num, k->den);
    *u = k->pu + Dual_Mul(*t, k->du);
    *v = k->pv + Dual_Mul(*t, k->dv);
}

APM_INLINE void DPlanar_Eval(__global const Prim* p, const DRay* ray, Dual* t, Dual* u,
                             Dual* v) {
    DPlanarTerms k = DPlanar_Terms(p, ray);
    DPlanar_FromTerms(&k, t, u, v);
}

APM_INLINE bool Planar_Inside(float u, float v, bool quad) {
    return u >= 0.0f && v >= 0.0f && (quad ? u <= 1.0f && v <= 1.0f : u + v <= 1.0f);
}
APM_INLINE int8 Planar_Inside8(float8 u, float8 v, bool quad) {
    int8 in = (u >= 0.0f) & (v >= 0.0f);
    return in & (quad ? (u <= 1.0f) & (v <= 1.0f) : (u + v <= 1.0f));
}

// ---- Centre intersection with derivatives ----
// geometry.h's Prim_Intersect on the centre (value) ray, returning t and (u, v) with
// derivatives.
APM_INLINE bool DPrim_Intersect(__global const Prim* p, const DRay* ray, float tmax,
                                Dual* t, Dual* u, Dual* v) {
    if (p->type == APM_PRIM_SPHERE) {
        Dual b, disc;
        DSphere_Eval(p, ray, &b, &disc);
        *u = *v = Dual_Const(0.0f);
        if (disc.s0 < 0.0f) return false;
        *t = DSphere_T(b, disc, ray->tmin);
    } else {
        DPlanar_Eval(p, ray, t, u, v);
        if (!Planar_Inside(u->s0, v->s0, p->type == APM_PRIM_QUAD)) return false;
    }
    return t->s0 > ray->tmin && t->s0 < tmax;
}

// Fills a hit's point and normal from its t and primitive.
APM_INLINE void DHit_Finish(DHit* h, __global const Prim* prims, const DRay* ray) {
    __global const Prim* p = prims + h->prim;
    h->object = p->object;
    h->x = DVec3_Add(ray->o, DVec3_MulD(ray->d, h->t));
    // The value as the plain kernels compute it, for a robust spawn; the derivatives stay
    // those of o + t d.
    float3 x = Prim_HitPoint(p, DVec3_Value(h->x), h->u.s0, h->v.s0, &h->x_error);
    h->x.x.s0 = x.x;
    h->x.y.s0 = x.y;
    h->x.z.s0 = x.z;
    if (p->type == APM_PRIM_SPHERE)
        h->n = DVec3_Scale(DVec3_AddF(h->x, -F3(p->p0)), 1.0f / p->e1.x);
    else
        h->n = DVec3_Const(F3(p->n));
}

// ---- Specular continuations ----
// The geometric normal turned towards the incoming ray; which side is decided on the
// centre, so the neighbours share the centre's branch.
APM_INLINE DVec3 DHit_FacingNormal(const DHit* h, const DRay* in, bool* front) {
    *front = dot(DVec3_Value(h->n), DVec3_Value(in->d)) < 0.0f;
    return *front ? h->n : DVec3_Neg(h->n);
}

// The origin of a continuation leaving hit h in direction w: the hit point with its
// value offset off the surface (ray_offset.h). The offset is a constant shift, so the
// origin's derivatives stay those of the hit point.
APM_INLINE DVec3 DHit_SpawnOrigin(const DHit* h, DVec3 n, DVec3 w) {
    float3 o =
        Offset_RayOrigin(DVec3_Value(h->x), h->x_error, DVec3_Value(n), DVec3_Value(w));
    DVec3 r = h->x;
    r.x.s0 = o.x;
    r.y.s0 = o.y;
    r.z.s0 = o.z;
    return r;
}

// Mirror (or dielectric) reflection, traced from tmin = 0.
APM_INLINE DRay DRay_Reflect(const DRay* in, const DHit* h) {
    bool front;
    DVec3 n = DHit_FacingNormal(h, in, &front);
    DRay r;
    r.d = DVec3_Reflect(in->d, n);
    r.o = DHit_SpawnOrigin(h, n, r.d);
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    r.from_prim = h->prim;
    r.from_inside = !front;  // reflected inside a sphere (or behind a plane: no matter)
    return r;
}

// Dielectric refraction (ior: the material's; entering or leaving decided on the centre).
// *info gets the Fresnel reflectance, sin^2 of the transmitted angle and the TIR flag; at
// TIR the returned ray has a zero direction and must not be traced.
APM_INLINE DRay DRay_Refract(const DRay* in, const DHit* h, float ior, DRefract* info) {
    bool front;
    DVec3 n = DHit_FacingNormal(h, in, &front);
    *info = DVec3_Refract(in->d, n, front ? 1.0f / ior : ior);
    DRay r;
    r.d = info->d;
    // Into the surface (a zero direction at TIR is never traced).
    r.o = DHit_SpawnOrigin(h, n, DVec3_Neg(n));
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    r.from_prim = h->prim;
    r.from_inside = front;
    return r;
}

#endif  // APM_DUAL_GEOMETRY_H
