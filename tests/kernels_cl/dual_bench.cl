// Kernels of the dual-number cost benchmark (tests/bench/bench_footprint.cpp): the same
// rays traced by plain-float traversal (Bvh_Traverse) and by the footprint traversal with
// derivatives (footprint.h), built with PARAM_DUAL_ORDER=1 and 2. Each writes a result
// that depends on all of its work, so that nothing is optimised away.
#include "apm/footprint.h"

// The camera ray through the centre of pixel i.
APM_INLINE Ray PixelRay(__global const Camera* camera, int i) {
    float x = (float)(i % camera->width) + 0.5f, y = (float)(i / camera->width) + 0.5f;
    Ray ray = {F3(camera->origin), Camera_Direction(camera, x, y), 0.0f, INFINITY};
    return ray;
}

// ---- Primary rays: one per pixel centre ----
// points: the hit point offset off the surface (xyz) and 1, or w = 0 on a miss; they are
// the origins of the shadow benchmark.
__kernel void Bench_Primary(__global const BvhNode* nodes, __global const Prim* prims,
                            __global const Camera* camera, __global int* out,
                            __global float4* points) {
    int i = get_global_id(0);
    if (i >= camera->width * camera->height) return;
    SceneRef s = {nodes, prims};
    Ray ray = PixelRay(camera, i);
    Hit h = Bvh_Traverse(s, &ray, false);
    out[i] = h.prim;
    float4 p = (float4)(0.0f);
    if (h.prim >= 0) {
        float3 err;
        float3 xh = Prim_HitPoint(prims + h.prim, ray.o + h.t * ray.d, h.u, h.v, &err);
        float3 ng = Prim_Normal(prims + h.prim, xh);
        float3 nf = dot(ng, ray.d) < 0.0f ? ng : -ng;
        p = (float4)(Offset_RayOrigin(xh, err, nf, nf), 1.0f);
    }
    points[i] = p;
}

// The same rays with derivatives w.r.t. the pixel position and the footprint of the
// pixel's 4 corners; out: prim | disagreement bits << 24.
__kernel void Bench_FootprintPrimary(__global const BvhNode* nodes,
                                     __global const Prim* prims,
                                     __global const Camera* camera, __global int* out) {
    int i = get_global_id(0);
    int n = camera->width * camera->height;
    if (i >= n) return;
    float x = (float)(i % camera->width) + 0.5f, y = (float)(i / camera->width) + 0.5f;
    SceneRef s = {nodes, prims};
    DRay ray = DRay_Camera(camera, x, y);
    Offsets o = Offsets_Pixel(false);
    Footprint f = Footprint_Closest(s, &ray, &o);
    uint bits = Mask_Bits(f.object != (int8)(f.hit.object)) & Offsets_Mask(&o);
    out[i] = f.hit.prim | (int)(bits << 24);
}

// ---- Shadow rays: from each primary hit to the centre of light 0 ----
__kernel void Bench_Shadow(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Light* lights, __global const float4* points,
                           int n, __global int* out) {
    int i = get_global_id(0);
    if (i >= n) return;
    float4 p = points[i];
    if (p.w == 0.0f) return;
    float3 l = F3(lights->p0) + 0.5f * (F3(lights->e1) + F3(lights->e2));
    float3 to_l = l - p.xyz;
    float dist = length(to_l);
    Ray ray = {p.xyz, to_l / dist, 0.0f, dist * (1.0f - APM_SHADOW_EPSILON)};
    SceneRef s = {nodes, prims};
    out[i] = Bvh_Traverse(s, &ray, true).prim >= 0;
}

// The same segments with the light's centre as seed, predicted at its 8 points.
__kernel void Bench_FootprintShadow(__global const BvhNode* nodes,
                                    __global const Prim* prims,
                                    __global const Light* lights,
                                    __global const float4* points, int n,
                                    __global int* out) {
    int i = get_global_id(0);
    if (i >= n) return;
    float4 p = points[i];
    if (p.w == 0.0f) return;
    float3 e1 = F3(lights->e1), e2 = F3(lights->e2);
    Offsets o = Offsets_Light(e1, e2);
    DVec3 l = DVec3_Seed(F3(lights->p0) + 0.5f * (e1 + e2));
    SceneRef s = {nodes, prims};
    ShadowFootprint sf = Footprint_Occluded(s, DVec3_Const(p.xyz), l, &o, 0.0f);
    out[i] = (int)sf.occluded | (int)(sf.mask << 1);
}

// ---- Pixel paths: the primary ray through its specular chain ----
// Plain: reflect at mirrors, refract at dielectrics (reflect at TIR), up to the first
// non-specular hit or 8 hops; out: the object codes' hash.
__kernel void Bench_Path(__global const BvhNode* nodes, __global const Prim* prims,
                         __global const Material* materials,
                         __global const Camera* camera, __global int* out) {
    int i = get_global_id(0);
    if (i >= camera->width * camera->height) return;
    SceneRef s = {nodes, prims};
    Ray ray = PixelRay(camera, i);
    uint code = APM_PATH_CODE_INIT;
    for (int hop = 0; hop < APM_PATH_MAX; ++hop) {
        Hit h = Bvh_Traverse(s, &ray, false);
        code = PathCode_Push(code, h.prim >= 0 ? prims[h.prim].object : -1);
        if (h.prim < 0) break;
        __global const Material* m = materials + prims[h.prim].material;
        if (!Material_IsSpecular(m->type)) break;
        float3 err;
        float3 xh = Prim_HitPoint(prims + h.prim, ray.o + h.t * ray.d, h.u, h.v, &err);
        float3 ng = Prim_Normal(prims + h.prim, xh);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 nf = front ? ng : -ng;
        // The engine's specular step; refract unless totally reflected (fresnel 1).
        Specular sp = Specular_At(m, ray.d, nf, front);
        bool refract = m->type == APM_MAT_DIELECTRIC && sp.fresnel < 1.0f;
        Specular_Continue(xh, err, ray.d, nf, sp, refract, &ray.o, &ray.d);
    }
    out[i] = (int)code;
}

// With derivatives and the 4 pixel corners (Predict_Path, same branch choice).
__kernel void Bench_FootprintPath(__global const BvhNode* nodes,
                                  __global const Prim* prims,
                                  __global const Material* materials,
                                  __global const Camera* camera, __global int* out) {
    int i = get_global_id(0);
    int n = camera->width * camera->height;
    if (i >= n) return;
    float x = (float)(i % camera->width) + 0.5f, y = (float)(i / camera->width) + 0.5f;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(false);
    PathPrediction p =
        Predict_Path(s, materials, DRay_Camera(camera, x, y), &o, APM_PATH_MAX, ~0u);
    out[i] = (int)(p.code ^ (p.disagree << 24));
}
