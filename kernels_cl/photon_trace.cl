// Step 1, photon tracing: emits one photon per cell of an emission batch (a
// stratification of one light's direction domain), traces it through the scene and
// appends the photons it stores at diffuse hits.
#include "apm/bvh.h"
#include "apm/footprint.h"
#include "apm/material.h"

// ---- Emission ----
typedef struct Emission {
    float3 origin;  // on the light
    float3 start;   // the photon ray's origin: the origin offset off an area light
    float3 dir, power;
    bool valid;
} Emission;

// Balance-heuristic denominator of caustic emission: the photon density, per unit
// solid angle, of all targets' cones that contain dir (so overlapping cones are not
// counted twice).
APM_INLINE float Caustic_Density(__global const CausticTarget* targets, int num_targets,
                                 float3 x, float3 dir) {
    float density = 0.0f;
    for (int k = 0; k < num_targets; ++k) {
        float3 to_c = F3(targets[k].center) - x;
        float d2 = dot(to_c, to_c);
        float r2 = targets[k].radius * targets[k].radius;
        if (d2 <= r2) continue;
        float cos_max = sqrt(1.0f - r2 / d2);
        if (dot(dir, to_c) * rsqrt(d2) >= cos_max)
            density += (float)targets[k].cells / (2.0f * APM_PI * (1.0f - cos_max));
    }
    return density;
}

// The direction of cell-domain point (s1, s2) for this batch's light and map.
APM_INLINE float3 Photon_Direction(__global const Light* light, EmitBatch b,
                                   __global const CausticTarget* targets, float3 origin,
                                   float s1, float s2, float* cos_max) {
    float3 n = F3(light->n);
    if (b.map == APM_MAP_GLOBAL) {
        *cos_max = -1.0f;
        return light->type == APM_LIGHT_AREA ? Sample_CosineHemisphere(n, s1, s2)
                                             : Sample_UniformSphere(s1, s2);
    }
    // Caustic: uniform in the cone towards this batch's target.
    __global const CausticTarget* t = targets + b.target;
    float3 to_c = F3(t->center) - origin;
    float d2 = dot(to_c, to_c);
    float r2 = t->radius * t->radius;
    *cos_max = d2 > r2 ? sqrt(1.0f - r2 / d2) : 2.0f;  // 2: inside the target
    return Sample_UniformCone(to_c * rsqrt(d2), fmin(*cos_max, 1.0f), s1, s2);
}

APM_INLINE Emission Photon_Emit(__global const Light* light, EmitBatch b,
                                __global const CausticTarget* targets, PhotonCell* cell,
                                Rng* rng) {
    Emission e;
    e.valid = true;
    if (cell->pos_u < 0.0f) {
        cell->pos_u = Rng_Next(rng);
        cell->pos_v = Rng_Next(rng);
    }
    float3 n = F3(light->n);
    if (light->type == APM_LIGHT_AREA)
        e.origin =
            F3(light->p0) + cell->pos_u * F3(light->e1) + cell->pos_v * F3(light->e2);
    else
        e.origin = F3(light->p0);
    // Stratified direction: a jittered point of the cell's rectangle.
    float s1 = cell->u0 + cell->du * Rng_Next(rng);
    float s2 = cell->v0 + cell->dv * Rng_Next(rng);
    float3 le = F3(light->radiance);
    float measure = cell->du * cell->dv;
    float cos_max;
    e.dir = Photon_Direction(light, b, targets, e.origin, s1, s2, &cos_max);
    e.start = light->type == APM_LIGHT_AREA
                  ? Offset_RayOrigin(
                        e.origin, F3(Planar_PointError(light->p0, light->e1, light->e2)),
                        n, e.dir)
                  : e.origin;
    if (b.map == APM_MAP_GLOBAL) {
        e.power = le * (b.power_scale * measure);  // the cell's share of Phi, exactly
        return e;
    }
    if (cos_max > 1.0f) {
        e.valid = false;
        return e;
    }
    float density = Caustic_Density(targets, b.num_targets, e.origin, e.dir);
    float cos_l = light->type == APM_LIGHT_AREA ? dot(e.dir, n) : 1.0f;
    if (cos_l <= 0.0f || density <= 0.0f) {
        e.valid = false;
        return e;
    }
    // Flux through (dA, dw) is L cos dA dw. With position pdf 1/A and the coarse
    // cells' balance-heuristic density of directions, a coarse photon carries
    // L cos A / density (point: I / density); a refined cell's photon the share
    // measure * coarse_cells of that.
    float area = light->type == APM_LIGHT_AREA ? light->area : 1.0f;
    e.power = le * (cos_l * area * measure * (float)b.coarse_cells / density);
    return e;
}

// ---- Adaptive emission (docs/METHOD.md §3) ----
// The predicted distance, on the receiving surface, between the photons the grid would
// emit at neighbouring corners of the cell (the longest of the square's 4 sides): where
// a caustic spreads its photons thinner than the gather can resolve, the cell is split
// although every corner hits the same objects (the inside of a caustic, not its edge).
APM_INLINE float Photon_PredictedSpacing(const PathPrediction* p, const Offsets* o) {
    float8 x = Dual_PredictAt(p->hit.x.x, o), y = Dual_PredictAt(p->hit.x.y, o),
           z = Dual_PredictAt(p->hit.x.z, o);
    // Lane k minus lane k + 1 (mod 4): the sides 0-1, 1-2, 2-3, 3-0.
    float4 sx = x.s0123 - x.s1230, sy = y.s0123 - y.s1230, sz = z.s0123 - z.s1230;
    float4 d2 = sx * sx + sy * sy + sz * sz;
    return sqrt(fmax(fmax(d2.x, d2.y), fmax(d2.z, d2.w)));
}

// Does the map from emission direction to hit point fold inside the cell, the edge of a
// focused caustic (a caustic curve)? There the Jacobian determinant on the receiving
// surface changes sign, while every corner still hits the same objects. The Jacobian at
// the corners needs the Hessian: at order 1 it is constant and nothing folds.
APM_INLINE bool Photon_PredictedFold(const PathPrediction* p, const float3 corner[4]) {
    float3 a = corner[1] - corner[0], c = corner[3] - corner[0];  // the cell's sides
    float3 n = DVec3_Value(p->hit.n);
    float det[5];
    for (int k = 0; k < 5; ++k) {
        float3 d = k < 4 ? corner[k] : (float3)(0.0f);
        float3 gx = Dual_GradAt(p->hit.x.x, d), gy = Dual_GradAt(p->hit.x.y, d),
               gz = Dual_GradAt(p->hit.x.z, d);
        float3 xa = (float3)(dot(gx, a), dot(gy, a), dot(gz, a));
        float3 xc = (float3)(dot(gx, c), dot(gy, c), dot(gz, c));
        det[k] = dot(n, cross(xa, xc));
    }
    bool fold = false;
    for (int k = 0; k < 4; ++k) fold |= (det[k] > 0.0f) != (det[4] > 0.0f);
    return fold;
}

// With the seed PN = PL + VD at the cell's centre direction, predicts the
// classification (the objects along the specular chain up to the first diffuse hit)
// at the neighbouring photons of the cell's corners: the photons the grid would have
// emitted there. Returns APM_CELL_EDGE if any differs or, for a caustic photon, if the
// map to the receiver folds inside the cell; else APM_CELL_SPREAD if the caustic
// photons are predicted to land further apart than b.spread_limit; else 0 (the cell's
// photon is stored). A non-zero result carries the count of disagreeing corners
// (APM_CELL_CORNERS_SHIFT), the host's measure of the error refinement removes. The seed
// is the cell's centre, not the jittered photon, so that whether a cell is refined does
// not depend on where its photon landed: the stored photons stay an unbiased sample of
// the cells they stand for.
APM_INLINE uint Photon_CellRefinement(SceneRef s, __global const Material* materials,
                                      __global const Light* light, EmitBatch b,
                                      __global const CausticTarget* targets,
                                      const PhotonCell* cell, float3 origin, float3 start,
                                      int* rays) {
#ifdef PARAM_PHOTON_ALWAYS_DISAGREE  // tests: every corner disagrees, at every level
    return APM_CELL_EDGE | (4u << APM_CELL_CORNERS_SHIFT);
#endif
    float cos_max;
    float3 centre =
        Photon_Direction(light, b, targets, origin, cell->u0 + 0.5f * cell->du,
                         cell->v0 + 0.5f * cell->dv, &cos_max);
    const float cu[4] = {0.0f, 1.0f, 1.0f, 0.0f}, cv[4] = {0.0f, 0.0f, 1.0f, 1.0f};
    float3 corner[4];  // (PL + d) - PN
    for (int k = 0; k < 4; ++k)
        corner[k] =
            Photon_Direction(light, b, targets, origin, cell->u0 + cu[k] * cell->du,
                             cell->v0 + cv[k] * cell->dv, &cos_max) -
            centre;
    float4 z4 = (float4)(0.0f);
    Offsets o = Offsets_FromLanes(
        (float8)(corner[0].x, corner[1].x, corner[2].x, corner[3].x, z4),
        (float8)(corner[0].y, corner[1].y, corner[2].y, corner[3].y, z4),
        (float8)(corner[0].z, corner[1].z, corner[2].z, corner[3].z, z4), 4);
    DRay ray = DRay_Photon(start, start + centre);
    // The transmitted branch at every dielectric: the one caustics come from. (Not the
    // photon's own Fresnel choice: a decision that depends on it would bias the map.)
    PathPrediction p = Predict_Path(s, materials, ray, &o, APM_PATH_MAX, ~0u);
    *rays += p.length;
    if (p.disagree != 0u)
        return APM_CELL_EDGE |
               ((uint)popcount(p.disagree & 15u) << APM_CELL_CORNERS_SHIFT);
    const uint two = 2u << APM_CELL_CORNERS_SHIFT;  // a fold or a spread counts 2
    // The rest concerns caustic photons: ones that reach a diffuse surface after a
    // specular bounce.
    if (b.map != APM_MAP_CAUSTIC || p.length < 2 || p.hit.prim < 0 ||
        Material_IsSpecular(materials[s.prims[p.hit.prim].material].type))
        return 0u;
    if (Photon_PredictedFold(&p, corner)) return APM_CELL_EDGE | two;
    bool sparse =
        b.spread_limit > 0.0f && Photon_PredictedSpacing(&p, &o) > b.spread_limit;
    return sparse ? APM_CELL_SPREAD | two : 0u;
}

APM_INLINE void Photon_Store(__global Photon* photons, __global ulong* keys,
                             __global volatile int* counter, int capacity, float3 x,
                             float3 n, float3 power, uint info, uint path, uint bounce) {
    int slot = atomic_inc(counter);
    if (slot >= capacity) return;  // the host sees the count, grows the buffer, reruns
    Photon p;
    p.position = ToFloat3(x);
    p.normal_oct = Oct_Encode(n);
    p.power = ToFloat3(power);
    p.info = info;
    photons[slot] = p;
    // Sort key that restores a deterministic order whatever the atomic order was.
    keys[slot] = ((ulong)path << 8) | min(bounce, 255u);
}

// One work-item per cell. With b.refine, a cell whose predicted classification
// disagrees at its corners is not stored but appended to `queue`; the host splits it
// and traces its children in the next launch (one launch per subdivision level).
__kernel void Photon_Trace(__global const BvhNode* nodes, __global const Prim* prims,
                           __global const Material* materials,
                           __global const Light* lights,
                           __global const CausticTarget* targets, EmitBatch b,
                           __global const PhotonCell* cells, __global Photon* photons,
                           __global ulong* keys, __global PhotonCell* queue,
                           __global volatile int* counter) {
    // counter[0]: photons stored (may pass capacity); counter[1]: rays traced;
    // counter[2]: cells queued for refinement (may pass queue_capacity).
    int id = get_global_id(0);
    if (id >= b.num_cells) return;
    PhotonCell cell = cells[id];
    uint path = cell.path;
    Rng rng = Rng_Init(b.seed, path, 0x70686f74U);
    Emission e = Photon_Emit(lights + b.light, b, targets, &cell, &rng);
    if (!e.valid) return;
    SceneRef s = {nodes, prims};
    // Descendants of a cell that straddled an edge: the viewer's edge-photon overlay.
    uint edge = (cell.flags & APM_CELL_EDGE) ? APM_PHOTON_EDGE : 0u;
    int predicted_rays = 0;
    if (b.refine) {
        uint why = Photon_CellRefinement(s, materials, lights + b.light, b, targets,
                                         &cell, e.origin, e.start, &predicted_rays);
        if (why != 0u) {
            // Not stored: its s x s children replace it in the next launch.
            cell.flags |= why;
            int q = atomic_inc(counter + 2);
            if (q < b.queue_capacity) queue[q] = cell;
            atomic_add(counter + 1, predicted_rays);
            return;
        }
    }
    uint depth_bits = (uint)min(cell.depth, 255) << APM_PHOTON_DEPTH_SHIFT;
    Ray ray;
    ray.o = e.start;
    ray.d = e.dir;
    ray.tmin = 0.0f;  // every origin is offset off its surface
    ray.tmax = INFINITY;
    float3 power = e.power;
    bool diffuse_before = false, specular_before = false;
    int bounce = 0;
    for (; bounce < b.max_bounces; ++bounce) {
        Hit h = Bvh_Traverse(s, &ray, false);
        if (h.prim < 0) break;
        __global const Prim* p = prims + h.prim;
        __global const Material* m = materials + p->material;
        if (m->type == APM_MAT_EMITTER) break;  // lights absorb
        float3 err;
        float3 x = Prim_HitPoint(p, ray.o + h.t * ray.d, h.u, h.v, &err);
        float3 ng = Prim_Normal(p, x);
        bool front = dot(ng, ray.d) < 0.0f;
        float3 n = front ? ng : -ng;  // faces the incoming photon
        float u = Rng_Next(&rng);
        if (Material_IsSpecular(m->type)) {
            // One branch, chosen with the Fresnel probability: the tint alone weights it.
            Specular sp = Specular_At(m, ray.d, n, front);
            bool refract = u >= sp.fresnel;
            if (refract || m->type == APM_MAT_MIRROR) power *= F3(m->color0);
            Specular_Continue(x, err, ray.d, n, sp, refract, &ray.o, &ray.d);
            specular_before = true;
        } else {
            // ---- Diffuse or Phong: store, then Russian roulette ----
            uint info = (uint)bounce | (diffuse_before ? APM_PHOTON_DIFFUSE_BEFORE : 0u) |
                        (specular_before ? APM_PHOTON_SPECULAR_BEFORE : 0u) | edge |
                        depth_bits;
            if (b.map == APM_MAP_GLOBAL) {
                Photon_Store(photons, keys, counter, b.capacity, x, n, power, info, path,
                             bounce);
            } else {
                // Caustic map: L S+ D paths only, stored at their first diffuse hit.
                if (specular_before)
                    Photon_Store(photons, keys, counter, b.capacity, x, n, power, info,
                                 path, bounce);
                break;
            }
            float3 kd = F3(m->color0);
            float p_d = clamp(Luminance(kd), 0.0f, 1.0f);
            float p_s = m->type == APM_MAT_PHONG
                            ? clamp(Luminance(F3(m->color1)), 0.0f, 1.0f - p_d)
                            : 0.0f;
            if (u < p_d) {
                ray.d = Sample_CosineHemisphere(n, Rng_Next(&rng), Rng_Next(&rng));
                power *= kd / p_d;
            } else if (u < p_d + p_s) {
                // Phong lobe, pdf (e+1)/(2 pi) cos^e: weight ks (e+2)/(e+1) cos_i.
                float3 r = Reflect(ray.d, n);
                float cos_a = pow(Rng_Next(&rng), 1.0f / (m->exponent + 1.0f));
                float3 t, bt;
                Onb_Build(r, &t, &bt);
                float sin_a = sqrt(fmax(0.0f, 1.0f - cos_a * cos_a));
                float phi = 2.0f * APM_PI * Rng_Next(&rng);
                float3 wi = sin_a * cos(phi) * t + sin_a * sin(phi) * bt + cos_a * r;
                float cos_i = dot(wi, n);
                if (cos_i <= 0.0f) break;
                ray.d = normalize(wi);
                power *= F3(m->color1) *
                         ((m->exponent + 2.0f) / (m->exponent + 1.0f) * cos_i / p_s);
            } else {
                break;  // absorbed
            }
            diffuse_before = true;
            ray.o = Offset_RayOrigin(x, err, n, ray.d);
        }
        ray.tmax = INFINITY;
    }
    atomic_add(counter + 1, min(bounce + 1, b.max_bounces) + predicted_rays);
}
