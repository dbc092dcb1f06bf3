// indirect: final_gather (docs/METHOD.md §9): from each shading point, rays_x * rays_y
// stratified cosine-distributed rays, each followed through mirrors and glass to the
// diffuse or glossy point it reaches. The host reads the precomputed irradiance there.
#include "apm/bvh.h"
#include "apm/material.h"

// Every gather ray leaves its surface here: the origin lifted eps along n, the normal on
// the side the ray leaves to.
APM_INLINE Ray Gather_Spawn(float3 x, float3 n, float3 d, float eps) {
    Ray r;
    r.o = x + n * eps;
    r.d = d;
    r.tmin = eps;
    r.tmax = INFINITY;
    return r;
}

// One work-item per (point, ray): ray k of point i is work-item i * rays + k.
// A dielectric is reflected or refracted at random by its Fresnel reflectance (one path
// per ray, its expected weight the two branches' sum).
__kernel void Gather_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials, GatherParams params,
                           __global const HitRecord* points, __global GatherHit* out,
                           __global volatile int* rays) {
    const int per_point = params.rays_x * params.rays_y;
    const int gid = get_global_id(0);
    if (gid >= params.num_points * per_point) return;
    const int k = gid % per_point;
    const HitRecord hr = points[gid / per_point];
    const float3 n0 = F3(hr.normal);
    Rng rng =
        Rng_Init(params.seed, (uint)hr.pixel, hr.sample * (uint)per_point + (uint)k);
    float u1 = ((float)(k % params.rays_x) + Rng_Next(&rng)) / (float)params.rays_x;
    float u2 = ((float)(k / params.rays_x) + Rng_Next(&rng)) / (float)params.rays_y;
    Ray ray = Gather_Spawn(F3(hr.position), n0, Sample_CosineHemisphere(n0, u1, u2),
                           params.ray_epsilon);

    SceneRef s = {nodes, prims};
    GatherHit g;
    g.position = g.normal = g.weight = ToFloat3((float3)(0.0f));
    g.material = -1;
    g.pad0 = g.pad1 = 0;
    float3 throughput = (float3)(1.0f);
    int traced = 0;
    for (int depth = 0;; ++depth) {
        ++traced;
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) break;
        __global const Prim* p = prims + h.prim;
        __global const Material* m = materials + p->material;
        // An emitter seen directly: the eye pass's direct light has it; seen through
        // mirrors or glass from a diffuse point: the caustic map has it.
        if (m->type == APM_MAT_EMITTER) break;
        float3 xh = ray.o + h.t * ray.d;
        float3 ng = Prim_Normal(p, xh);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 n = front ? ng : -ng;
        if (!Material_IsSpecular(m->type)) {
            g.position = ToFloat3(xh);
            g.normal = ToFloat3(n);
            g.material = p->material;
            g.weight = ToFloat3(throughput);
            break;
        }
        if (depth >= params.max_specular_depth) break;
        Specular sp = Specular_At(m, ray.d, n, front);
        bool refract = sp.fresnel < 1.0f && Rng_Next(&rng) >= sp.fresnel;
        if (m->type == APM_MAT_MIRROR || refract) throughput *= F3(m->color0);
        float3 d = refract ? Refract(ray.d, n, sp.eta) : Reflect(ray.d, n);
        ray = Gather_Spawn(xh, refract ? -n : n, d, params.ray_epsilon);
    }
    atomic_add(rays, traced);
    out[gid] = g;
}
