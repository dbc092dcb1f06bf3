// Stack-based traversal of the flattened binary BVH (engine/accel builds it with
// Embree's rtcBuildBVH): nearer child first, primitives stored in leaf order.
#ifndef APM_BVH_H
#define APM_BVH_H

#include "apm/geometry.h"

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

// Closest hit in (ray.tmin, ray.tmax); `any_hit` returns at the first one (shadow rays).
APM_INLINE Hit Bvh_Traverse(SceneRef s, const Ray* ray, bool any_hit) {
    Hit hit;
    hit.t = ray->tmax;
    hit.prim = -1;
    hit.u = hit.v = 0.0f;
    float3 inv_d = 1.0f / ray->d;
    int dir_neg[3] = {ray->d.x < 0.0f, ray->d.y < 0.0f, ray->d.z < 0.0f};
    int stack[APM_BVH_STACK];
    int sp = 0;
    int node = 0;
    while (true) {
        __global const BvhNode* n = s.nodes + node;
        if (Box_Hit(n, ray->o, inv_d, ray->tmin, hit.t)) {
            if (n->count > 0) {
                for (int i = 0; i < n->count; ++i) {
                    int pi = n->offset + i;
                    float t, u, v;
                    if (Prim_Intersect(s.prims + pi, ray, hit.t, &t, &u, &v)) {
                        hit.t = t;
                        hit.prim = pi;
                        hit.u = u;
                        hit.v = v;
                        if (any_hit) return hit;
                    }
                }
            } else {
                node = Bvh_Descend(n, node, dir_neg, stack, &sp);
                continue;
            }
        }
        if (sp == 0) break;
        node = stack[--sp];
    }
    return hit;
}

#endif  // APM_BVH_H
