// Robust ray origins (kernels_cl/include/apm/ray_offset.h): each ray i hits its own
// primitive i; the probe recomputes the hit point, offsets it to the side of the spawn
// direction w[i] and traces the spawned ray against the same primitive from tmin = 0.
#include "apm/geometry.h"
#include "apm/ray_offset.h"

// rays: origin xyz, direction xyz, spawn direction xyz (9 floats per ray).
// out (12 floats per ray): hit point xyz, its error bound xyz, the offset origin xyz,
// the spawned ray's t (-1: no hit), the first ray's t (-1: no hit), the normal's side
// (dot(n, w) > 0: 1, else -1).
__kernel void Probe_Spawn(__global const Prim* prims, __global const float* rays,
                          __global float* out, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    __global const Prim* p = prims + i;
    __global float* w_out = out + 12 * i;
    Ray ray = {vload3(0, rays + 9 * i), vload3(1, rays + 9 * i), 0.0f, INFINITY};
    float3 w = vload3(2, rays + 9 * i);
    float t, u, v;
    if (!Prim_Intersect(p, &ray, INFINITY, &t, &u, &v)) {
        for (int k = 0; k < 12; ++k) w_out[k] = -1.0f;
        return;
    }
    float3 err;
    float3 x = Prim_HitPoint(p, ray.o + t * ray.d, u, v, &err);
    float3 ng = Prim_Normal(p, x);
    float3 o = Offset_RayOrigin(x, err, ng, w);
    Ray spawned = {o, w, 0.0f, INFINITY};
    float t2;
    bool again = Prim_Intersect(p, &spawned, INFINITY, &t2, &u, &v);
    vstore3(x, 0, w_out);
    vstore3(err, 1, w_out);
    vstore3(o, 2, w_out);
    w_out[9] = again ? t2 : -1.0f;
    w_out[10] = t;
    w_out[11] = dot(ng, w) > 0.0f ? 1.0f : -1.0f;
}
