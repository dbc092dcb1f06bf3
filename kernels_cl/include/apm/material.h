// Scattering functions: the diffuse and Phong BRDFs, mirror reflection, and the
// dielectric's Fresnel reflectance and Snell refraction.
#ifndef APM_MATERIAL_H
#define APM_MATERIAL_H

#include "apm/math.h"
#include "apm/ray_offset.h"

APM_INLINE float3 Reflect(float3 d, float3 n) { return d - 2.0f * dot(d, n) * n; }

// Unpolarised Fresnel reflectance at a dielectric boundary; cos_i > 0 measured on the
// incident side, eta = n_incident / n_transmitted. Returns 1 for total internal
// reflection.
APM_INLINE float Fresnel_Dielectric(float cos_i, float eta) {
    float sin2_t = eta * eta * fmax(0.0f, 1.0f - cos_i * cos_i);
    if (sin2_t >= 1.0f) return 1.0f;
    float cos_t = sqrt(1.0f - sin2_t);
    float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

// Snell refraction of unit d about the unit normal n facing the incident side.
APM_INLINE float3 Refract(float3 d, float3 n, float eta) {
    float cos_i = -dot(d, n);
    float sin2_t = eta * eta * fmax(0.0f, 1.0f - cos_i * cos_i);
    float cos_t = sqrt(fmax(0.0f, 1.0f - sin2_t));
    return normalize(eta * d + (eta * cos_i - cos_t) * n);
}

APM_INLINE bool Material_IsSpecular(int type) {
    return type == APM_MAT_MIRROR || type == APM_MAT_DIELECTRIC;
}

// ---- The specular step of the photon and eye paths (plain floats) ----
// At a mirror or dielectric hit, with n the unit normal facing the incident direction d
// (front: d arrived on the geometric normal's side).
typedef struct Specular {
    float fresnel;  // reflected fraction: 1 for a mirror and at total internal reflection
    float eta;      // dielectric: n_incident / n_transmitted
} Specular;

APM_INLINE Specular Specular_At(__global const Material* m, float3 d, float3 n,
                                bool front) {
    Specular sp;
    sp.fresnel = 1.0f;
    sp.eta = 1.0f;
    if (m->type == APM_MAT_DIELECTRIC) {
        sp.eta = front ? 1.0f / m->ior : m->ior;
        sp.fresnel = Fresnel_Dielectric(-dot(d, n), sp.eta);
    }
    return sp;
}

// The continuation from hit point x (within p_error of the surface): the refracted
// direction (refract; needs fresnel < 1) or the reflected one, its origin offset off the
// surface on the side it leaves to (ray_offset.h; trace it from tmin = 0).
APM_INLINE void Specular_Continue(float3 x, float3 p_error, float3 d, float3 n,
                                  Specular sp, bool refract, float3* o_out,
                                  float3* d_out) {
    *d_out = refract ? Refract(d, n, sp.eta) : Reflect(d, n);
    *o_out = Offset_RayOrigin(x, p_error, n, *d_out);
}

// The diffuse part of a shading point's BRDF times pi (its "albedo"), which the
// photon-map estimates use.
APM_INLINE float3 Material_DiffuseAlbedo(__global const Material* m) {
    return F3(m->color0);
}

// BRDF value for unit n (facing wo), wo (towards the viewer) and wi (towards the light).
// Phong is the normalised modified Phong lobe ks (e+2)/(2 pi) cos^e(alpha).
APM_INLINE float3 Material_Brdf(__global const Material* m, float3 n, float3 wo,
                                float3 wi) {
    float3 f = F3(m->color0) * APM_INV_PI;
    if (m->type == APM_MAT_PHONG) {
        float c = dot(Reflect(-wi, n), wo);
        if (c > 0.0f)
            f += F3(m->color1) * ((m->exponent + 2.0f) * (0.5f * APM_INV_PI)) *
                 pow(c, m->exponent);
    }
    return f;
}

#endif  // APM_MATERIAL_H
