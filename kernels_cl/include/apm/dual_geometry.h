// Rays with derivatives: the seeded rays of the three callers (photon, camera; the light's
// shadow segment is built in footprint.h), ray-primitive intersection with derivatives in
// geometry.h's conventions, and the specular continuations (mirror reflection, dielectric
// reflection and refraction) that carry the derivatives along a specular chain.
#ifndef APM_DUAL_GEOMETRY_H
#define APM_DUAL_GEOMETRY_H

#include "apm/camera.h"
#include "apm/dual.h"
#include "apm/geometry.h"

typedef struct DRay {
    DVec3 o, d;  // d is unit, so its derivatives keep d.d = 1 to the order carried
    float tmin, tmax;
} DRay;

// A centre hit with derivatives.
typedef struct DHit {
    Dual t;      // distance along the ray
    Dual u, v;   // quad/triangle parameters of the hit point (sphere: 0)
    DVec3 x;     // hit point
    DVec3 n;     // unit geometric normal, not flipped towards the ray (as Prim_Normal)
    int prim;    // index into the BVH-ordered primitive array, -1 on a miss
    int object;  // Prim.object of that primitive, -1 on a miss
} DHit;

// ---- Seeded rays ----
// Photon (ALGORITHM.md section 2): seed PN = PL + VD with identity Jacobian, origin PL
// fixed, direction normalize(PN - PL).
APM_INLINE DRay DRay_Photon(float3 origin, float3 seed_point, float tmin) {
    DRay r;
    r.o = DVec3_Const(origin);
    r.d = DVec3_Normalize(DVec3_AddF(DVec3_Seed(seed_point), -origin));
    r.tmin = tmin;
    r.tmax = INFINITY;
    return r;
}

// Pinhole camera ray through image-plane point (x, y) in pixels (camera.h's
// Camera_Direction); seed variables 0 and 1 are x and y.
APM_INLINE DRay DRay_Camera(__global const Camera* c, float x, float y) {
    Dual sx = Dual_AddF(Dual_Var(x, 0) * (2.0f / (float)c->width), -1.0f);
    Dual sy = Dual_AddF(Dual_Var(y, 1) * (-2.0f / (float)c->height), 1.0f);
    DVec3 d = DVec3_Add(DVec3_FromScaled(F3(c->right), sx), DVec3_FromScaled(F3(c->up), sy));
    DRay r;
    r.o = DVec3_Const(F3(c->origin));
    r.d = DVec3_Normalize(DVec3_AddF(d, F3(c->forward)));
    r.tmin = 0.0f;
    r.tmax = INFINITY;
    return r;
}

// ---- The smooth quantities that decide hit or miss ----
// They are defined whether the centre ray hits or misses, so that their expansion predicts
// a neighbour's hit from a centre miss (ALGORITHM.md section 2).

// Sphere: |o + t d - c|^2 = r^2 with unit d has the roots t = -b +- sqrt(disc).
APM_INLINE void DSphere_Eval(__global const Prim* p, const DRay* ray, Dual* b, Dual* disc) {
    DVec3 oc = DVec3_AddF(ray->o, -F3(p->p0));
    *b = DVec3_Dot(oc, ray->d);
    *disc = Dual_Sqr(*b) - Dual_AddF(DVec3_Dot(oc, oc), -p->e1.y);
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

// Quad/triangle: distance t to the plane and the parameters (u, v) of o + t d in the frame
// p0 + u e1 + v e2 (the values of geometry.h's Moller-Trumbore up to round-off). Rational
// in the ray, hence smooth across every edge; a ray parallel to the plane gets t = -1.
APM_INLINE void DPlanar_Eval(__global const Prim* p, const DRay* ray, Dual* t, Dual* u,
                             Dual* v) {
    float3 n = F3(p->n), e1 = F3(p->e1), e2 = F3(p->e2);
    Dual dn = DVec3_DotF(ray->d, n);
    if (fabs(dn.s0) < APM_PLANAR_MIN_COS) {
        *t = Dual_Const(-1.0f);
        *u = *v = Dual_Const(-1.0f);
        return;
    }
    // Dual basis of the plane: a1.e1 = a2.e2 = 1, a1.e2 = a2.e1 = 0.
    float3 c1 = cross(e2, n), c2 = cross(n, e1);
    float3 a1 = c1 / dot(e1, c1), a2 = c2 / dot(e2, c2);
    DVec3 po = DVec3_AddF(ray->o, -F3(p->p0));
    *t = Dual_Div(-DVec3_DotF(po, n), dn);
    DVec3 r = DVec3_Add(po, DVec3_MulD(ray->d, *t));  // hit point - p0
    *u = DVec3_DotF(r, a1);
    *v = DVec3_DotF(r, a2);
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
APM_INLINE bool DPrim_Intersect(__global const Prim* p, const DRay* ray, float tmax, Dual* t,
                                Dual* u, Dual* v) {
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

// Mirror (or dielectric) reflection; the origin is lifted eps off the surface on the
// incident side and tmin = eps, as the engine's kernels do.
APM_INLINE DRay DRay_Reflect(const DRay* in, const DHit* h, float eps) {
    bool front;
    DVec3 n = DHit_FacingNormal(h, in, &front);
    DRay r;
    r.o = DVec3_Add(h->x, DVec3_Scale(n, eps));
    r.d = DVec3_Reflect(in->d, n);
    r.tmin = eps;
    r.tmax = INFINITY;
    return r;
}

// Dielectric refraction (ior: the material's; entering or leaving decided on the centre).
// *info gets the Fresnel reflectance, sin^2 of the transmitted angle and the TIR flag; at
// TIR the returned ray has a zero direction and must not be traced.
APM_INLINE DRay DRay_Refract(const DRay* in, const DHit* h, float ior, float eps,
                             DRefract* info) {
    bool front;
    DVec3 n = DHit_FacingNormal(h, in, &front);
    *info = DVec3_Refract(in->d, n, front ? 1.0f / ior : ior);
    DRay r;
    r.o = DVec3_Sub(h->x, DVec3_Scale(n, eps));
    r.d = info->d;
    r.tmin = eps;
    r.tmax = INFINITY;
    return r;
}

#endif  // APM_DUAL_GEOMETRY_H
