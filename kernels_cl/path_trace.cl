// The reference integrator (docs/METHOD.md, "The reference path tracer"): an unbiased
// path tracer on the photon mapper's BVH, materials and lights. Next-event estimation
// at every diffuse or Phong vertex (area and point lights), combined with BSDF sampling
// by the power heuristic where both can reach an area light; specular vertices follow
// one Fresnel-chosen branch; Russian roulette by throughput after rr_depth bounces.
// Random numbers are counter-based per (seed, pixel, sample): images do not depend on
// the tiling or on the thread count.
#include "apm/bvh.h"
#include "apm/camera.h"
#include "apm/material.h"

APM_INLINE float PT_PowerHeuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    return a2 / (a2 + b2);
}

// ---- The BSDF of the photon mapper's diffuse and Phong materials ----
// Material_Brdf (material.h) is the value; sampling follows photon_trace.cl's lobes
// (cosine for kd, the Phong lobe (e+1)/(2 pi) cos^e about the mirror direction for ks),
// chosen with probabilities proportional to their luminance, without absorption.
typedef struct PT_Lobes {
    float p_diffuse, p_glossy;  // selection probabilities, summing to 1 (or both 0)
} PT_Lobes;

APM_INLINE PT_Lobes PT_LobesOf(__global const Material* m) {
    PT_Lobes l;
    float d = fmax(Luminance(F3(m->color0)), 0.0f);
    float s = m->type == APM_MAT_PHONG ? fmax(Luminance(F3(m->color1)), 0.0f) : 0.0f;
    float sum = d + s;
    l.p_diffuse = sum > 0.0f ? d / sum : 0.0f;
    l.p_glossy = sum > 0.0f ? s / sum : 0.0f;
    return l;
}

// Solid-angle density of sampling wi at a vertex with normal n (facing wo).
APM_INLINE float PT_BsdfPdf(__global const Material* m, PT_Lobes l, float3 n, float3 wo,
                            float3 wi) {
    float cos_i = dot(n, wi);
    if (cos_i <= 0.0f) return 0.0f;
    float pdf = l.p_diffuse * cos_i * APM_INV_PI;
    if (l.p_glossy > 0.0f) {
        float cos_a = dot(wi, Reflect(-wo, n));
        if (cos_a > 0.0f)
            pdf += l.p_glossy * (m->exponent + 1.0f) * (0.5f * APM_INV_PI) *
                   pow(cos_a, m->exponent);
    }
    return pdf;
}

// A direction from the mixture; false when it falls below the surface (f = 0 there).
APM_INLINE bool PT_BsdfSample(__global const Material* m, PT_Lobes l, float3 n, float3 wo,
                              Rng* rng, float3* wi) {
    float u = Rng_Next(rng), u1 = Rng_Next(rng), u2 = Rng_Next(rng);
    if (u < l.p_diffuse) {
        *wi = Sample_CosineHemisphere(n, u1, u2);
    } else {
        float3 r = Reflect(-wo, n);
        float cos_a = pow(u1, 1.0f / (m->exponent + 1.0f));
        float sin_a = sqrt(fmax(0.0f, 1.0f - cos_a * cos_a));
        float phi = 2.0f * APM_PI * u2;
        float3 t, b;
        Onb_Build(r, &t, &b);
        *wi = normalize(sin_a * cos(phi) * t + sin_a * sin(phi) * b + cos_a * r);
    }
    return dot(*wi, n) > 0.0f;
}

// ---- Next-event estimation: every light, one sample each ----
APM_INLINE float3 PT_LightSample(SceneRef s, __global const Light* light,
                                 __global const Material* m, PT_Lobes lobes, float3 x,
                                 float3 x_err, float3 n, float3 wo, Rng* rng, int* rays) {
    // Robust origins and ends (ray_offset.h), as shade.cl's shadow rays.
    float3 o = Offset_RayOrigin(x, x_err, n, n);
    float u1 = Rng_Next(rng), u2 = Rng_Next(rng);
    float3 target = light->type == APM_LIGHT_POINT
                        ? F3(light->p0)
                        : F3(light->p0) + u1 * F3(light->e1) + u2 * F3(light->e2);
    float3 to_l = Light_ShadowEnd(light, target, o) - o;
    float d2 = dot(to_l, to_l);
    float dist = sqrt(d2);
    float3 wi = to_l / dist;
    float cos_x = dot(n, wi);
    if (cos_x <= 0.0f) return (float3)(0.0f);
    float3 le = F3(light->radiance);
    float g;  // the sample's weight: cos_x / (solid-angle pdf), times the MIS weight
    if (light->type == APM_LIGHT_POINT) {
        g = cos_x / d2;  // delta light: NEE only, radiant intensity over d^2
    } else {
        float cos_l = -dot(F3(light->n), wi);
        if (cos_l <= 0.0f) return (float3)(0.0f);  // one-sided: its back is dark
        float pdf_light = d2 / (cos_l * light->area);
        float pdf_bsdf = PT_BsdfPdf(m, lobes, n, wo, wi);
        g = cos_x / pdf_light * PT_PowerHeuristic(pdf_light, pdf_bsdf);
    }
    Ray ray = {o, wi, 0.0f, dist * (1.0f - APM_SHADOW_EPSILON)};
    ++*rays;
    if (Bvh_Traverse(s, &ray, true).prim >= 0) return (float3)(0.0f);
    return Material_Brdf(m, n, wo, wi) * le * g;
}

typedef struct PT_Sample {
    float3 radiance;
    int eye, shadow, bounce;  // rays traced
} PT_Sample;

// One path through pixel coordinates (x, y).
APM_INLINE PT_Sample PT_Path(SceneRef s, __global const Material* materials,
                             __global const Light* lights, __global const Camera* camera,
                             int num_lights, int max_depth, int rr_depth, float x,
                             float y, Rng* rng) {
    PT_Sample out = {(float3)(0.0f), 1, 0, 0};
    Ray ray;
    ray.o = F3(camera->origin);
    ray.d = Camera_Direction(camera, x, y);
    ray.tmin = 0.0f;
    ray.tmax = INFINITY;
    float3 throughput = (float3)(1.0f);
    // The last vertex's BSDF-sampling density (0: a specular or camera vertex, whose
    // direction light sampling cannot produce, so an emitter it reaches counts fully).
    float pdf_bsdf = 0.0f;
    for (int bounce = 0;; ++bounce) {
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) break;  // black background
        SurfaceHit sh = Surface_At(s, materials, &ray, h);
        __global const Material* m = sh.m;
        if (m->type == APM_MAT_EMITTER) {
            // Lights are one-sided and absorb, as in eye_trace.cl and photon_trace.cl.
            if (sh.front) {
                float w = 1.0f;
                if (pdf_bsdf > 0.0f) {
                    __global const Light* l = lights + m->light;
                    float cos_l = -dot(F3(l->n), ray.d);
                    float pdf_light = h.t * h.t / (cos_l * l->area);
                    w = PT_PowerHeuristic(pdf_bsdf, pdf_light);
                }
                out.radiance += throughput * F3(m->color0) * w;
            }
            break;
        }
        if (bounce >= max_depth) break;
        float3 wo = -ray.d;
        if (Material_IsSpecular(m->type)) {
            // One branch, chosen with the Fresnel probability: the tint alone weights it
            // (photon_trace.cl's specular step).
            Specular sp = Specular_At(m, ray.d, sh.n, sh.front);
            bool refract = Rng_Next(rng) >= sp.fresnel;
            if (refract || m->type == APM_MAT_MIRROR) throughput *= F3(m->color0);
            float3 d = refract ? Refract(ray.d, sh.n, sp.eta) : Reflect(ray.d, sh.n);
            ray.o = Offset_RayOrigin(sh.x, sh.err, sh.n, d);
            ray.d = d;
            pdf_bsdf = 0.0f;
        } else {
            PT_Lobes lobes = PT_LobesOf(m);
            if (lobes.p_diffuse + lobes.p_glossy <= 0.0f) break;  // black
            for (int li = 0; li < num_lights; ++li)
                out.radiance +=
                    throughput * PT_LightSample(s, lights + li, m, lobes, sh.x, sh.err,
                                                sh.n, wo, rng, &out.shadow);
            float3 wi;
            if (!PT_BsdfSample(m, lobes, sh.n, wo, rng, &wi)) break;
            pdf_bsdf = PT_BsdfPdf(m, lobes, sh.n, wo, wi);
            if (pdf_bsdf <= 0.0f) break;
            throughput *= Material_Brdf(m, sh.n, wo, wi) * (dot(sh.n, wi) / pdf_bsdf);
            ray.o = Offset_RayOrigin(sh.x, sh.err, sh.n, wi);
            ray.d = wi;
        }
        // Russian roulette by throughput: unbiased, so no depth truncation is needed.
        if (bounce + 1 >= rr_depth) {
            float q = fmin(0.95f, fmax(throughput.x, fmax(throughput.y, throughput.z)));
            if (q <= 0.0f || Rng_Next(rng) >= q) break;
            throughput /= q;
        }
        ray.tmin = 0.0f;  // the offset origin is off the surface
        ray.tmax = INFINITY;
        ++out.bounce;
    }
    return out;
}

// One work-item per pixel of the tile: spp jittered paths through the pixel, their
// mean (mean) and the variance of that mean (the sample variance / spp; 0 for spp 1).
// rays[0..2]: eye, shadow and bounce rays traced.
__kernel void Path_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                         __global const Material* materials, __global const Light* lights,
                         __global const Camera* camera, int num_lights, int first_pixel,
                         int num_pixels, int spp, int max_depth, int rr_depth, uint seed,
                         __global float* mean, __global float* variance,
                         __global volatile int* rays) {
    int i = get_global_id(0);
    if (i >= num_pixels) return;
    int pixel = first_pixel + i;
    SceneRef s = {nodes, prims};
    float px = (float)(pixel % camera->width), py = (float)(pixel / camera->width);
    // Welford's running mean and sum of squared deviations, per channel.
    float3 mu = (float3)(0.0f), m2 = (float3)(0.0f);
    int eye = 0, shadow = 0, bounce = 0;
    for (int k = 0; k < spp; ++k) {
        Rng rng = Rng_Init(seed ^ 0x7061746bU, (uint)pixel, (uint)k);
        float x = px + Rng_Next(&rng), y = py + Rng_Next(&rng);
        PT_Sample smp = PT_Path(s, materials, lights, camera, num_lights, max_depth,
                                rr_depth, x, y, &rng);
        float3 delta = smp.radiance - mu;
        mu += delta / (float)(k + 1);
        m2 += delta * (smp.radiance - mu);
        eye += smp.eye;
        shadow += smp.shadow;
        bounce += smp.bounce;
    }
    vstore3(mu, i, mean);
    vstore3(spp > 1 ? m2 / ((float)(spp - 1) * (float)spp) : (float3)(0.0f), i, variance);
    atomic_add(rays, eye);
    atomic_add(rays + 1, shadow);
    atomic_add(rays + 2, bounce);
}
