// Stack-based traversal of the flattened binary BVH (engine/accel builds it with
// Embree's rtcBuildBVH): nearer child first, primitives stored in leaf order.
#ifndef APM_BVH_H
#define APM_BVH_H

#include "apm/geometry.h"
#include "apm/ray_offset.h"

#define APM_BVH_STACK 64

typedef struct SceneRef {
    __global const BvhNode* nodes;
    __global const Prim* prims;
} SceneRef;

// ---- The traversal skeleton ----
// OpenCL C has no templates: APM_BVH_WALK(Name, State, Box, Leaf, Cut) defines
//   void Name(SceneRef s, float3 dir, State* st)
// the depth-first walk, nearer child first along the split axis of dir. It asks
// `bool Box(__global const BvhNode* n, State* st, float* enter)` whether to enter a node
// (and at which distance), at an entered leaf calls `bool Leaf(SceneRef s, __global const
// BvhNode* n, State* st)` and stops when that returns true, and reads `float Cut(State*
// st)`, the distance beyond which nothing can be found any more, which only Leaf
// lowers. As Bvh_Traverse below: both children's boxes are tested at their parent, a
// missed child is never pushed, and a pushed child whose entry lies beyond the cut-off
// by the time it is popped is dropped without loading it. For one ray that is the test
// at the pop itself: a box entered at e that passed with an earlier cut-off c' >= c
// passes with c exactly when e <= c. For several rays tested at once, *enter is the
// nearest one's entry and Cut the largest cut-off, which keeps every node that one of
// them still needs. The footprint traversals (footprint.h) are instances with their own
// always-inline callbacks, so each is compiled as if written out by hand.
#define APM_BVH_WALK(Name, State, Box, Leaf, Cut)                    \
    APM_INLINE void Name(SceneRef s, float3 dir, State* st) {        \
        int dir_neg[3] = {dir.x < 0.0f, dir.y < 0.0f, dir.z < 0.0f}; \
        int stack[APM_BVH_STACK];                                    \
        float stack_t[APM_BVH_STACK];                                \
        int sp = 0, node = 0;                                        \
        float enter;                                                 \
        if (!Box(s.nodes, st, &enter)) return;                       \
        while (true) {                                               \
            __global const BvhNode* n = s.nodes + node;              \
            int count = n->count;                                    \
            if (count > 0) {                                         \
                if (Leaf(s, n, st)) return;                          \
            } else {                                                 \
                int near = node + 1, far = n->offset;                \
                if (dir_neg[-count - 1]) {                           \
                    near = far;                                      \
                    far = node + 1;                                  \
                }                                                    \
                float t_near, t_far;                                 \
                bool hit_near = Box(s.nodes + near, st, &t_near);    \
                bool hit_far = Box(s.nodes + far, st, &t_far);       \
                if (hit_near) {                                      \
                    if (hit_far) {                                   \
                        stack[sp] = far;                             \
                        stack_t[sp++] = t_far;                       \
                    }                                                \
                    node = near;                                     \
                    continue;                                        \
                }                                                    \
                if (hit_far) {                                       \
                    node = far;                                      \
                    continue;                                        \
                }                                                    \
            }                                                        \
            do {                                                     \
                if (sp == 0) return;                                 \
                --sp;                                                \
            } while (stack_t[sp] > Cut(st));                         \
            node = stack[sp];                                        \
        }                                                            \
    }

// ---- Plain rays: closest hit, or any hit (shadow rays) ----
// The walk of APM_BVH_WALK written out for one ray (docs/PERFORMANCE.md, "Ray rates"),
// the first to have that loop: the same order and culling, so the hits are those of
// an APM_BVH_WALK instance bit for bit, ties included
// (Traversal.SameHitsAsTheGenericWalkBitForBit, against tests/kernels_cl/trace_rays.cl's
// walk with fmin/fmax).

// The slab test, cheaper than with fmin/fmax and with the same results. Each axis's entry
// and exit planes are picked by the direction's sign (`neg`: all bits set where inv_d <
// 0) rather than sorted with fmin/fmax, and the reductions are plain compares, which
// compile to single min/max instructions where fmin/fmax also handle NaN. Without NaNs
// the picked planes give fmin/fmax's values exactly (rounding is monotonic). A NaN, 0 *
// inf, needs an infinite inv_d (`parallel`: the ray moves parallel to a coordinate plane)
// and an origin on a box's plane; it is resolved as fmin/fmax resolve it. Returns the
// entry distance too.
APM_INLINE float Max_DropNaN(float acc, float x) { return x > acc ? x : acc; }
APM_INLINE float Min_DropNaN(float acc, float x) { return x < acc ? x : acc; }

APM_INLINE bool Box_Enter(__global const BvhNode* node, float3 o, float3 inv_d, int4 neg,
                          bool parallel, float tmin, float tmax, float* enter_out) {
    __global const float* f = (__global const float*)node;
    float4 bmin = vload4(0, f), bmax = vload4(1, f);  // w: offset and count, unused
    float3 t_near = (select(bmin, bmax, neg).xyz - o) * inv_d;
    float3 t_far = (select(bmax, bmin, neg).xyz - o) * inv_d;
    float3 lo = t_near, hi = t_far;
    if (parallel) {
        // A NaN takes the other plane's value, as in fmin/fmax; two NaNs drop out below.
        lo = select(t_near, t_far, isnan(t_near));
        hi = select(t_far, t_near, isnan(t_far));
    }
    float enter = Max_DropNaN(Max_DropNaN(Max_DropNaN(tmin, lo.x), lo.y), lo.z);
    float leave = Min_DropNaN(Min_DropNaN(Min_DropNaN(tmax, hi.x), hi.y), hi.z);
    *enter_out = enter;
    return enter <= leave;
}

// Tests a leaf's primitives against the closest hit so far; true when `any_hit` and one
// was found.
APM_INLINE bool Ray_Leaf(SceneRef s, __global const BvhNode* n, const Ray* ray,
                         bool any_hit, Hit* hit) {
    int first = n->offset, end = first + n->count;
    for (int pi = first; pi < end; ++pi) {
        float t, u, v;
        if (Prim_Intersect(s.prims + pi, ray, hit->t, &t, &u, &v)) {
            hit->t = t;
            hit->prim = pi;
            hit->u = u;
            hit->v = v;
            if (any_hit) return true;
        }
    }
    return false;
}

// Closest hit in (ray.tmin, ray.tmax); `any_hit` returns at the first one (shadow rays).
APM_INLINE Hit Bvh_Traverse(SceneRef s, const Ray* ray, bool any_hit) {
    Hit hit;
    hit.t = ray->tmax;
    hit.prim = -1;
    hit.u = hit.v = 0.0f;
    const float3 o = ray->o, inv_d = 1.0f / ray->d;
    const float tmin = ray->tmin;
    const int dir_neg[3] = {ray->d.x < 0.0f, ray->d.y < 0.0f, ray->d.z < 0.0f};
    const int4 neg = isless((float4)(inv_d, 0.0f), (float4)(0.0f));
    const bool parallel = any(isinf(inv_d));
    int stack[APM_BVH_STACK];
    float stack_t[APM_BVH_STACK];
    int sp = 0, node = 0;
    float enter;
    if (!Box_Enter(s.nodes, o, inv_d, neg, parallel, tmin, hit.t, &enter)) return hit;
    while (true) {
        __global const BvhNode* n = s.nodes + node;
        int count = n->count;
        if (count > 0) {
            if (Ray_Leaf(s, n, ray, any_hit, &hit)) return hit;
        } else {
            int near = node + 1, far = n->offset;
            if (dir_neg[-count - 1]) {
                near = far;
                far = node + 1;
            }
            float t_near, t_far;
            bool hit_near =
                Box_Enter(s.nodes + near, o, inv_d, neg, parallel, tmin, hit.t, &t_near);
            bool hit_far =
                Box_Enter(s.nodes + far, o, inv_d, neg, parallel, tmin, hit.t, &t_far);
            if (hit_near) {
                if (hit_far) {
                    stack[sp] = far;
                    stack_t[sp++] = t_far;
                }
                node = near;
                continue;
            }
            if (hit_far) {
                node = far;
                continue;
            }
        }
        // Pop the next child whose box the ray enters before the closest hit so far.
        do {
            if (sp == 0) return hit;
            --sp;
        } while (stack_t[sp] > hit.t);
        node = stack[sp];
    }
}

// ---- A closest hit as shading sees it ----
typedef struct SurfaceHit {
    float3 x;    // the hit point, recomputed from the surface (Prim_HitPoint)
    float3 err;  // its absolute error bound, for Offset_RayOrigin
    float3 n;    // unit geometric normal, flipped to face the incoming ray
    bool front;  // the ray arrived on the geometric normal's side
    __global const Material* m;
} SurfaceHit;

APM_INLINE SurfaceHit Surface_At(SceneRef s, __global const Material* materials,
                                 const Ray* ray, Hit h) {
    SurfaceHit sh;
    __global const Prim* p = s.prims + h.prim;
    sh.m = materials + p->material;
    sh.x = Prim_HitPoint(p, ray->o + h.t * ray->d, h.u, h.v, &sh.err);
    float3 ng = Prim_Normal(p, sh.x);
    sh.front = dot(ng, ray->d) < 0.0f;
    sh.n = sh.front ? ng : -ng;
    return sh;
}

#endif  // APM_BVH_H
