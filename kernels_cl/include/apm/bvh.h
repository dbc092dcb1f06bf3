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

APM_INLINE bool Box_Hit(__global const BvhNode* node, float3 o, float3 inv_d, float tmin,
                        float tmax) {
    float3 bmin = vload3(0, node->bmin), bmax = vload3(0, node->bmax);
    float3 t0 = (bmin - o) * inv_d, t1 = (bmax - o) * inv_d;
    float3 lo = fmin(t0, t1), hi = fmax(t0, t1);
    float enter = fmax(fmax(lo.x, lo.y), fmax(lo.z, tmin));
    float leave = fmin(fmin(hi.x, hi.y), fmin(hi.z, tmax));
    return enter <= leave;
}

// At an inner node: pushes the far child and returns the child on the ray's near side
// of the split (visited first). Shared by every traversal (also footprint.h).
APM_INLINE int Bvh_Descend(__global const BvhNode* n, int node, const int* dir_neg,
                           int* stack, int* sp) {
    int axis = -n->count - 1;
    int left = node + 1, right = n->offset;
    if (dir_neg[axis]) {
        stack[(*sp)++] = left;
        return right;
    }
    stack[(*sp)++] = right;
    return left;
}

// ---- The one traversal skeleton ----
// OpenCL C has no templates: APM_BVH_WALK(Name, State, Box, Leaf) defines
//   void Name(SceneRef s, float3 dir, State* st)
// the depth-first walk, nearer child first along dir. At each node it asks
// `bool Box(__global const BvhNode* n, State* st)` whether to enter it; at an entered
// leaf it calls `bool Leaf(SceneRef s, __global const BvhNode* n, State* st)` and stops
// when that returns true. Every traversal (plain rays here, footprints in footprint.h)
// is one instance with its own always-inline callbacks, so each is compiled as if
// written out by hand.
#define APM_BVH_WALK(Name, State, Box, Leaf)                          \
    APM_INLINE void Name(SceneRef s, float3 dir, State* st) {         \
        int dir_neg[3] = {dir.x < 0.0f, dir.y < 0.0f, dir.z < 0.0f};  \
        int stack[APM_BVH_STACK];                                     \
        int sp = 0, node = 0;                                         \
        while (true) {                                                \
            __global const BvhNode* n = s.nodes + node;               \
            if (Box(n, st)) {                                         \
                if (n->count > 0) {                                   \
                    if (Leaf(s, n, st)) return;                       \
                } else {                                              \
                    node = Bvh_Descend(n, node, dir_neg, stack, &sp); \
                    continue;                                         \
                }                                                     \
            }                                                         \
            if (sp == 0) return;                                      \
            node = stack[--sp];                                       \
        }                                                             \
    }

// ---- Plain rays: closest hit, or any hit (shadow rays) ----
typedef struct RayWalk {
    const Ray* ray;
    float3 inv_d;
    Hit hit;  // the closest so far; hit.t bounds the search
    bool any_hit;
} RayWalk;

APM_INLINE bool RayWalk_Box(__global const BvhNode* n, RayWalk* w) {
    return Box_Hit(n, w->ray->o, w->inv_d, w->ray->tmin, w->hit.t);
}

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

APM_BVH_WALK(Bvh_WalkRay, RayWalk, RayWalk_Box, RayWalk_Leaf)

// Closest hit in (ray.tmin, ray.tmax); `any_hit` returns at the first one (shadow rays).
APM_INLINE Hit Bvh_Traverse(SceneRef s, const Ray* ray, bool any_hit) {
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
