// Plain ray casting through the BVH: the kernels with which the tests compare the
// traversal against Embree and the benchmark measures rays per second.
#include "apm/bvh.h"

// rays: origin xyz, tmin, direction xyz, tmax (8 floats per ray).
APM_INLINE Ray Ray_Load(__global const float* rays, int i) {
    __global const float* r = rays + 8 * i;
    Ray ray;
    ray.o = vload3(0, r);
    ray.tmin = r[3];
    ray.d = vload3(0, r + 4);
    ray.tmax = r[7];
    return ray;
}

// ---- The same rays through the generic APM_BVH_WALK skeleton ----
// (the footprint traversal's) with the fmin/fmax slab test: the baseline that
// Bvh_Traverse must match hit for hit, and the benchmark's "walk" column. Until
// 2026-12-25 the skeleton tested each box when it was popped, as plain rays did before
// Bvh_Traverse had its own loop.
typedef struct RayWalk {
    const Ray* ray;
    float3 inv_d;
    Hit hit;  // the closest so far; hit.t bounds the search
    bool any_hit;
} RayWalk;

// The slab test with fmin/fmax, as plain rays had it; bvh.h's Box_Enter gives the same
// results faster.
APM_INLINE bool Box_Hit(__global const BvhNode* node, float3 o, float3 inv_d, float tmin,
                        float tmax, float* enter_out) {
    float3 bmin = vload3(0, node->bmin), bmax = vload3(0, node->bmax);
    float3 t0 = (bmin - o) * inv_d, t1 = (bmax - o) * inv_d;
    float3 lo = fmin(t0, t1), hi = fmax(t0, t1);
    float enter = fmax(fmax(lo.x, lo.y), fmax(lo.z, tmin));
    float leave = fmin(fmin(hi.x, hi.y), fmin(hi.z, tmax));
    *enter_out = enter;
    return enter <= leave;
}

APM_INLINE bool RayWalk_Box(__global const BvhNode* n, RayWalk* w, float* enter) {
    return Box_Hit(n, w->ray->o, w->inv_d, w->ray->tmin, w->hit.t, enter);
}
APM_INLINE float RayWalk_Cut(const RayWalk* w) { return w->hit.t; }

APM_INLINE bool RayWalk_Leaf(SceneRef s, __global const BvhNode* n, RayWalk* w) {
    for (int i = 0; i < n->count; ++i) {
        int pi = n->offset + i;
        float t, u, v;
        if (Prim_Intersect(s.prims + pi, w->ray, w->hit.t, &t, &u, &v)) {
            w->hit.t = t;
            w->hit.prim = pi;
            w->hit.u = u;
            w->hit.v = v;
            if (w->any_hit) return true;
        }
    }
    return false;
}

APM_BVH_WALK(Bvh_WalkRay, RayWalk, RayWalk_Box, RayWalk_Leaf, RayWalk_Cut)

APM_INLINE Hit Walk_Traverse(SceneRef s, const Ray* ray, bool any_hit) {
    RayWalk w;
    w.ray = ray;
    w.inv_d = 1.0f / ray->d;
    w.hit.t = ray->tmax;
    w.hit.prim = -1;
    w.hit.u = w.hit.v = 0.0f;
    w.any_hit = any_hit;
    Bvh_WalkRay(s, ray->d, &w);
    return w.hit;
}

// Results: hit_t = distance (-1 on a miss), hit_prim = primitive index (-1 on a miss).
#define APM_TRACE_KERNELS(Closest, Occluded, Traverse)                                \
    __kernel void Closest(__global const BvhNode* nodes, __global const Prim* prims,  \
                          __global const float* rays, __global float* hit_t,          \
                          __global int* hit_prim, int num_rays) {                     \
        int i = get_global_id(0);                                                     \
        if (i >= num_rays) return;                                                    \
        Ray ray = Ray_Load(rays, i);                                                  \
        SceneRef s = {nodes, prims};                                                  \
        Hit h = Traverse(s, &ray, false);                                             \
        hit_t[i] = h.prim >= 0 ? h.t : -1.0f;                                         \
        hit_prim[i] = h.prim;                                                         \
    }                                                                                 \
    __kernel void Occluded(__global const BvhNode* nodes, __global const Prim* prims, \
                           __global const float* rays, __global int* occluded,        \
                           int num_rays) {                                            \
        int i = get_global_id(0);                                                     \
        if (i >= num_rays) return;                                                    \
        Ray ray = Ray_Load(rays, i);                                                  \
        SceneRef s = {nodes, prims};                                                  \
        occluded[i] = Traverse(s, &ray, true).prim >= 0;                              \
    }

APM_TRACE_KERNELS(Trace_Closest, Trace_Occluded, Bvh_Traverse)
APM_TRACE_KERNELS(Walk_Closest, Walk_Occluded, Walk_Traverse)
