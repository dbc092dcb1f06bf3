// Ray-primitive intersection (plain floats) for the three primitive kinds.
#ifndef APM_GEOMETRY_H
#define APM_GEOMETRY_H

#include "apm/math.h"

typedef struct Ray {
    float3 o;
    float3 d;  // unit length
    float tmin, tmax;
} Ray;

typedef struct Hit {
    float t;
    int prim;  // index into the (BVH-ordered) primitive array, -1 on a miss
    float u, v;
} Hit;

// Sphere: the nearer root inside (tmin, tmax), else the farther one.
APM_INLINE bool Sphere_Intersect(__global const Prim* p, const Ray* ray, float tmax,
                                 float* t_out) {
    float3 oc = ray->o - F3(p->p0);
    float b = dot(oc, ray->d);
    float c = dot(oc, oc) - p->e1.y;
    float disc = b * b - c;
    if (disc < 0.0f) return false;
    float sq = sqrt(disc);
    float t = -b - sq;
    if (t <= ray->tmin) t = -b + sq;
    if (t <= ray->tmin || t >= tmax) return false;
    *t_out = t;
    return true;
}

// Moller-Trumbore; `quad` accepts the whole parallelogram u, v in [0, 1].
APM_INLINE bool Planar_Intersect(__global const Prim* p, const Ray* ray, float tmax,
                                 bool quad, float* t_out, float* u_out, float* v_out) {
    float3 e1 = F3(p->e1), e2 = F3(p->e2);
    float3 pv = cross(ray->d, e2);
    float det = dot(e1, pv);
    if (fabs(det) < 1e-20f) return false;
    float inv = 1.0f / det;
    float3 tv = ray->o - F3(p->p0);
    float u = dot(tv, pv) * inv;
    if (u < 0.0f || u > 1.0f) return false;
    float3 qv = cross(tv, e1);
    float v = dot(ray->d, qv) * inv;
    if (v < 0.0f || (quad ? v > 1.0f : u + v > 1.0f)) return false;
    float t = dot(e2, qv) * inv;
    if (t <= ray->tmin || t >= tmax) return false;
    *t_out = t;
    *u_out = u;
    *v_out = v;
    return true;
}

APM_INLINE bool Prim_Intersect(__global const Prim* p, const Ray* ray, float tmax,
                               float* t, float* u, float* v) {
    if (p->type == APM_PRIM_SPHERE) {
        *u = 0.0f;
        *v = 0.0f;
        return Sphere_Intersect(p, ray, tmax, t);
    }
    return Planar_Intersect(p, ray, tmax, p->type == APM_PRIM_QUAD, t, u, v);
}

// Unit geometric normal at a hit point x (not flipped towards the ray).
APM_INLINE float3 Prim_Normal(__global const Prim* p, float3 x) {
    if (p->type == APM_PRIM_SPHERE) return normalize(x - F3(p->p0));
    return F3(p->n);
}

#endif  // APM_GEOMETRY_H
