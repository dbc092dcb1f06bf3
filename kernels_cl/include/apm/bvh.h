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
// lowers. Both children's boxes are tested at their parent, a missed child is never
// pushed, and a pushed child whose entry lies beyond the cut-off by the time it is
// popped is dropped without loading it. For one ray that is the test
// at the pop itself: a box entered at e that passed with an earlier cut-off c' >= c
// passes with c exactly when e <= c. For several rays tested at once, *enter is the
// nearest one's entry and Cut the largest cut-off, which keeps every node that one of
// them still needs. Plain rays (Bvh_Traverse below) and the footprint traversals
// (footprint.h) are instances with their own always-inline callbacks, so each is
// compiled as if written out by hand.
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
// An APM_BVH_WALK instance with its own slab test (docs/PERFORMANCE.md, "Ray rates"):
// the hits are those of tests/kernels_cl/trace_rays.cl's walk with fmin/fmax bit for
// bit, ties included (Traversal.SameHitsAsTheGenericWalkBitForBit).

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

// A plain ray's walk state: the slab test's per-ray terms and the closest hit so far.
typedef struct PlainWalk {
    const Ray* ray;
    float3 inv_d;
    int4 neg;
    bool parallel, any_hit;
    Hit hit;  // hit.t bounds the search
} PlainWalk;

APM_INLINE bool PlainWalk_Box(__global const BvhNode* n, PlainWalk* w, float* enter) {
    return Box_Enter(n, w->ray->o, w->inv_d, w->neg, w->parallel, w->ray->tmin, w->hit.t,
                     enter);
}
APM_INLINE bool PlainWalk_Leaf(SceneRef s, __global const BvhNode* n, PlainWalk* w) {
    return Ray_Leaf(s, n, w->ray, w->any_hit, &w->hit);
}
APM_INLINE float PlainWalk_Cut(const PlainWalk* w) { return w->hit.t; }

APM_BVH_WALK(Plain_Walk, PlainWalk, PlainWalk_Box, PlainWalk_Leaf, PlainWalk_Cut)

// Closest hit in (ray.tmin, ray.tmax); `any_hit` returns at the first one (shadow rays).
APM_INLINE Hit Bvh_Traverse(SceneRef s, const Ray* ray, bool any_hit) {
    PlainWalk w;
    w.ray = ray;
    w.inv_d = 1.0f / ray->d;
    w.neg = isless((float4)(w.inv_d, 0.0f), (float4)(0.0f));
    w.parallel = any(isinf(w.inv_d));
    w.any_hit = any_hit;
    w.hit.t = ray->tmax;
    w.hit.prim = -1;
    w.hit.u = w.hit.v = 0.0f;
    Plain_Walk(s, ray->d, &w);
    return w.hit;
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
