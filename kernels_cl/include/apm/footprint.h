// Footprint traversal and path predictions: the one header the photon, eye and light
// kernels include (docs/METHOD.md §2-4).
//
// The footprint traversal walks bvh.h's flattened BVH like Bvh_Traverse, but visits every
// node whose box the centre ray or one of the predicted neighbour rays meets (tested
// against the beam enclosing them, or ray by ray where they spread wide), evaluates those
// primitives with derivatives, and predicts the closest primitive at each neighbour
// offset - so that an object the centre misses but a neighbour hits is found. On top of
// it: one hop of a path with its disagreement bits (Predict_Hop), a whole specular chain
// (Predict_Path) and the area-light tests (Predict_AreaLight).
#ifndef APM_FOOTPRINT_H
#define APM_FOOTPRINT_H

#include "apm/bvh.h"
#include "apm/dual_geometry.h"
#include "apm/material.h"
#include "apm/predict.h"

// Relative padding of the boxes and of the distance cut-offs against round-off, so that
// a primitive an offset's predicted ray hits is never culled: the slab test and the
// primitive's own test round differently.
#define APM_FOOTPRINT_PAD 1e-4f

// ---- The predicted rays ----
// Each offset's predicted ray, structure of arrays (lane k: offset k; unused lanes hold
// the centre's): the predicted origin and the predicted, not normalised, direction. The
// terms of a planar primitive are linear in the ray, so their predictions (at either
// order) are these rays' terms: one float8 multiply-add per term and axis, with the
// primitive's plain data broadcast from memory, where predicting each dual term costs a
// lane broadcast per partial (docs/PERFORMANCE.md, "Dual-number cost").
typedef struct PredRays {
    float8 ox, oy, oz;
    float8 dx, dy, dz;
} PredRays;

APM_INLINE PredRays PredRays_Make(const DRay* ray, const Offsets* o) {
    int8 used = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(o->count);
    float3 oc = DVec3_Value(ray->o), dc = DVec3_Value(ray->d);
    PredRays r;
    r.ox = select((float8)(oc.x), Dual_PredictAt(ray->o.x, o), used);
    r.oy = select((float8)(oc.y), Dual_PredictAt(ray->o.y, o), used);
    r.oz = select((float8)(oc.z), Dual_PredictAt(ray->o.z, o), used);
    r.dx = select((float8)(dc.x), Dual_PredictAt(ray->d.x, o), used);
    r.dy = select((float8)(dc.y), Dual_PredictAt(ray->d.y, o), used);
    r.dz = select((float8)(dc.z), Dual_PredictAt(ray->d.z, o), used);
    return r;
}

// ---- Culling: the beam enclosing the rays, or the rays one by one ----
// Every primitive's prediction at an offset is that offset's predicted ray's exact hit
// (Footprint_Prim), so a node that none of those rays (nor the centre's) meets before its
// cut-off holds nothing that changes a result, and any test that keeps every such node
// gives the same results. Two are used, chosen per ray:
// - the beam: interval bounds of the rays' origins and unit directions, one box test per
//   node, cheap while the rays stay close together (camera rays, shadow rays);
// - the rays themselves, 8 lanes in one slab test per node, where they spread wide and
//   the beam would meet much of the scene (after a bounce off a small sphere).
// On axes where every direction is negative the beam is mirrored (neg), so that the box
// test sees positive directions; on axes where directions change sign (straddle) a box
// is entered from either side and never left.
typedef struct Beam {
    float3 olo, ohi;     // origin interval (mirrored on neg axes)
    float3 inv_fast;     // 1 / largest direction (straddle: 1 / largest positive)
    float3 inv_slow;     // 1 / smallest direction (straddle: 1 / largest negative's size)
    int3 neg, straddle;  // -1 where set
} Beam;

// The rays one by one, with fewer than 8 offsets, so that the centre's ray is in the
// unused lanes: with 8 (shadow rays to the light's points) it would need a test of its
// own at every node, and the beam stays cheaper.
typedef struct RayLanes {
    float8 ix, iy, iz;  // 1 / unit direction, kept finite (no 0 * inf in the slab test)
} RayLanes;

// Unit directions' spread (largest axis range) beyond which the rays are tested one by
// one: the beam then meets several times the nodes its rays do.
#define APM_FOOTPRINT_WIDE 0.25f

typedef struct Packet {
    // Each offset's unit direction (its origin: PredRays).
    float8 ux, uy, uz;
    // Length of each offset's predicted direction (1 in unused lanes): a first-order
    // prediction of a unit vector is longer than 1 by up to ~|J d|^2 / 2, and plane
    // distances along it are rescaled by it so that every t is a distance.
    float8 dlen;
    bool per_ray;
    Beam beam;       // when !per_ray
    RayLanes lanes;  // when per_ray
} Packet;

APM_INLINE float8 Inverse_Finite8(float8 d) { return clamp(1.0f / d, -1e20f, 1e20f); }

APM_INLINE Packet Packet_Make(const DRay* ray, const Offsets* o, const PredRays* pr) {
    int8 used = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(o->count);
    float3 dc = DVec3_Value(ray->d);
    float8 il = rsqrt(fmax(pr->dx * pr->dx + pr->dy * pr->dy + pr->dz * pr->dz, 1e-30f));
    Packet p;
    p.ux = select((float8)(dc.x), pr->dx * il, used);
    p.uy = select((float8)(dc.y), pr->dy * il, used);
    p.uz = select((float8)(dc.z), pr->dz * il, used);
    p.dlen = select((float8)(1.0f), 1.0f / il, used);
    float3 dlo = (float3)(Lanes_Min(p.ux), Lanes_Min(p.uy), Lanes_Min(p.uz));
    float3 dhi = (float3)(Lanes_Max(p.ux), Lanes_Max(p.uy), Lanes_Max(p.uz));
    float3 sd = dhi - dlo;
    p.per_ray = o->count < 8 && fmax(fmax(sd.x, sd.y), sd.z) > APM_FOOTPRINT_WIDE;
    if (p.per_ray) {
        p.lanes.ix = Inverse_Finite8(p.ux);
        p.lanes.iy = Inverse_Finite8(p.uy);
        p.lanes.iz = Inverse_Finite8(p.uz);
        return p;
    }
    // A fixed origin (camera and shadow rays) is every offset's: no reductions.
    float3 olo = DVec3_Value(ray->o), ohi = olo;
    if (!DVec3_IsConst(ray->o)) {
        olo = (float3)(Lanes_Min(pr->ox), Lanes_Min(pr->oy), Lanes_Min(pr->oz));
        ohi = (float3)(Lanes_Max(pr->ox), Lanes_Max(pr->oy), Lanes_Max(pr->oz));
    }
    // Padded against round-off only: the rays between the offsets need not be inside.
    float3 po = APM_FOOTPRINT_PAD * (ohi - olo) + 1e-6f * (fabs(olo) + fabs(ohi));
    float3 pd = APM_FOOTPRINT_PAD * sd + 1e-7f;
    olo -= po;
    ohi += po;
    dlo -= pd;
    dhi += pd;
    Beam* b = &p.beam;
    b->neg = dhi < 0.0f;
    b->straddle = (dlo <= 0.0f) & (dhi >= 0.0f);
    b->olo = select(olo, -ohi, b->neg);
    b->ohi = select(ohi, -olo, b->neg);
    float3 fast = select(dhi, -dlo, b->neg), slow = select(dlo, -dhi, b->neg);
    b->inv_fast = 1.0f / fast;
    b->inv_slow = select(1.0f / slow, 1.0f / -dlo, b->straddle);
    return p;
}

// Does the box meet some ray of the beam at a distance in [tmin, tmax]? Conservative: per
// axis, the union over the beam's rays of the parameter ranges inside the slab. *enter:
// the distance from which it may. The reductions are compares that drop a NaN (bvh.h's
// Max_DropNaN), which give fmax/fmin's result in one instruction each.
APM_INLINE bool Box_HitBeam(__global const BvhNode* node, const Beam* b, float tmin,
                            float tmax, float* enter_out) {
    float3 lo = vload3(0, node->bmin), hi = vload3(0, node->bmax);
    float3 bmin = select(lo, -hi, b->neg), bmax = select(hi, -lo, b->neg);
    float3 n0 = bmin - b->ohi;  // > 0: every origin is before the slab
    float3 n1 = bmax - b->olo;  // < 0: every origin is past it
    float3 t0 = n0 * select(b->inv_slow, b->inv_fast, n0 >= 0.0f);
    float3 t1 = n1 * select(b->inv_fast, b->inv_slow, n1 >= 0.0f);
    // Straddling axes: an origin inside the slab may stay in it forever; from outside,
    // the fastest direction towards the slab enters first.
    float3 ts =
        select(select((float3)(-INFINITY), (b->olo - bmax) * b->inv_slow, b->olo > bmax),
               n0 * b->inv_fast, n0 > 0.0f);
    t0 = select(t0, ts, b->straddle);
    t1 = select(t1, (float3)(INFINITY), b->straddle);
    float enter = Max_DropNaN(Max_DropNaN(Max_DropNaN(tmin, t0.x), t0.y), t0.z);
    float leave = Min_DropNaN(Min_DropNaN(Min_DropNaN(tmax, t1.x), t1.y), t1.z);
    *enter_out = enter;
    return enter <= leave;
}

// Lane-wise min and max by compares: one instruction each where fmin/fmax also test for
// NaN, which the slab test below cannot produce (finite inverses).
APM_INLINE float8 Min8(float8 a, float8 b) { return select(b, a, a < b); }
APM_INLINE float8 Max8(float8 a, float8 b) { return select(b, a, a > b); }

// Does the box, padded against round-off, meet some ray of the lanes (origins pr) at a
// distance in [tmin, its cut-off cut8]? *enter: the nearest such ray's entry distance.
APM_INLINE bool Box_HitLanes(__global const BvhNode* node, const RayLanes* l,
                             const PredRays* pr, float tmin, float8 cut8,
                             float* enter_out) {
    float3 lo = vload3(0, node->bmin), hi = vload3(0, node->bmax);
    float3 e = hi - lo;
    float3 pad =
        APM_FOOTPRINT_PAD * fmax(fmax(e.x, e.y), e.z) + 1e-6f * (fabs(lo) + fabs(hi));
    lo -= pad;
    hi += pad;
    float8 x0 = (lo.x - pr->ox) * l->ix, x1 = (hi.x - pr->ox) * l->ix;
    float8 y0 = (lo.y - pr->oy) * l->iy, y1 = (hi.y - pr->oy) * l->iy;
    float8 z0 = (lo.z - pr->oz) * l->iz, z1 = (hi.z - pr->oz) * l->iz;
    float8 enter =
        Max8(Max8(Min8(x0, x1), Min8(y0, y1)), Max8(Min8(z0, z1), (float8)(tmin)));
    float8 leave = Min8(Min8(Max8(x0, x1), Max8(y0, y1)), Min8(Max8(z0, z1), cut8));
    float8 in = select((float8)(INFINITY), enter, enter <= leave);
    float4 q = Min8(in, in.s45670123).lo;
    float2 r = select(q.hi, q.lo, q.lo < q.hi);
    float first = r.x < r.y ? r.x : r.y;
    *enter_out = first;
    return first < INFINITY;
}

// The node test of a walk: cut8 its rays' cut-offs, cut the largest of them and the
// centre's.
APM_INLINE bool Box_HitPacket(__global const BvhNode* node, const Packet* p,
                              const PredRays* pr, float tmin, float8 cut8, float cut,
                              float* enter) {
    if (p->per_ray) return Box_HitLanes(node, &p->lanes, pr, tmin, cut8, enter);
    return Box_HitBeam(node, &p->beam, tmin, cut, enter);
}

// ---- Primitives on a dual ray ----
// One primitive: returns the centre's distance (INFINITY: no hit beyond tmin, or none
// below centre_below) and writes in *t8 the predicted distance at each offset (INFINITY:
// predicted miss, or none below bound's lane): the exact hit of the offset's predicted
// ray (PredRays; unit directions and lengths in pk), so that culling by those rays drops
// nothing.
// far_root: a sphere the ray leaves inward (DRay.from_inside), whose near root is the
// point left. The bounds are what the caller can still use (its closest distances so
// far; a shadow test's unblocked segments), so that a plane beyond them all costs only
// its distances. With `dual`, a centre hit gets its t, u, v with derivatives in *hit.
APM_INLINE float Footprint_Prim(__global const Prim* p, const DRay* ray,
                                const PredRays* pr, const Packet* pk, float8 bound,
                                float centre_below, bool dual, bool far_root, float8* t8,
                                DHit* hit) {
    float tmin = ray->tmin;
    float tc = INFINITY;
    *t8 = (float8)(INFINITY);
    float3 oc = DVec3_Value(ray->o), dc = DVec3_Value(ray->d);
    if (p->type == APM_PRIM_SPHERE) {
        // The root rule takes the near root only beyond near_min.
        float near_min = far_root ? INFINITY : tmin;
        // Each offset's terms are those of its predicted ray (unit direction), so that
        // its hit is that ray's exact one, as for planar primitives: a first-order
        // prediction of the terms themselves (products of the ray's duals) can report a
        // hit far from every predicted ray, where only the enclosing beam would find it.
        float3 ctr = F3(p->p0);
        float8 px = pr->ox - ctr.x, py = pr->oy - ctr.y, pz = pr->oz - ctr.z;
        float8 b8 = px * pk->ux + py * pk->uy + pz * pk->uz;
        float8 c8 = (px * px + py * py + pz * pz) - p->e1.y;
        float8 d8 = b8 * b8 - c8;
        int8 real = d8 >= 0.0f;
        Dual b, c;
        DSphere_Terms(p, ray, &b, &c);
        if (any(real)) {
            float8 r8 = Sphere_Root8(b8, d8, near_min);
            *t8 = select(*t8, r8, real & (r8 > tmin) & (r8 < bound));
        }
        float disc = b.s0 * b.s0 - c.s0;
        tc = disc >= 0.0f ? Sphere_Root(b.s0, disc, near_min) : -1.0f;
        tc = tc > tmin && tc < centre_below ? tc : INFINITY;
        if (dual && tc < INFINITY) {
            hit->t = DSphere_T(b, Dual_Sqr(b) - c, near_min);
            hit->u = hit->v = Dual_Const(0.0f);
        }
        return tc;
    }
    bool quad = p->type == APM_PRIM_QUAD;
    float3 n = F3(p->n), p0 = F3(p->p0);
    // The predicted terms of DPlanar_Terms, from the predicted rays (PredRays). The
    // predicted den, du, dv are those of the predicted (not unit) direction: tp is the
    // parameter along it, which (u, v) need; tp * dlen is the distance.
    float8 px = pr->ox - p0.x, py = pr->oy - p0.y, pz = pr->oz - p0.z;
    float8 den8 = pr->dx * n.x + pr->dy * n.y + pr->dz * n.z;
    float8 tp = -(px * n.x + py * n.y + pz * n.z) / den8;
    float8 tt = tp * pk->dlen;
    int8 ok = (tt > tmin) & (tt < bound) & (fabs(den8) >= APM_PLANAR_MIN_COS * pk->dlen);
    // The centre: the value lanes of DPlanar_Terms, the same expressions on floats.
    float3 po = oc + -p0;
    float den = dc.x * n.x + dc.y * n.y + dc.z * n.z;
    bool centre = fabs(den) >= APM_PLANAR_MIN_COS;
    float t = 0.0f;
    if (centre) {
        t = -(po.x * n.x + po.y * n.y + po.z * n.z) / den;
        centre = t > tmin && t < centre_below;
    }
    if (!centre && !any(ok)) return tc;  // the plane is beyond every bound
    float3 a1, a2;
    Planar_DualBasis(p, &a1, &a2);
    float8 u8 = (px * a1.x + py * a1.y + pz * a1.z) +
                tp * (pr->dx * a1.x + pr->dy * a1.y + pr->dz * a1.z);
    float8 v8 = (px * a2.x + py * a2.y + pz * a2.z) +
                tp * (pr->dx * a2.x + pr->dy * a2.y + pr->dz * a2.z);
    *t8 = select(*t8, tt, ok & Planar_Inside8(u8, v8, quad));
    if (centre) {
        float pu = po.x * a1.x + po.y * a1.y + po.z * a1.z;
        float du = dc.x * a1.x + dc.y * a1.y + dc.z * a1.z;
        float pv = po.x * a2.x + po.y * a2.y + po.z * a2.z;
        float dv = dc.x * a2.x + dc.y * a2.y + dc.z * a2.z;
        if (Planar_Inside(pu + t * du, pv + t * dv, quad)) tc = t;
    }
    if (dual && tc < INFINITY) {
        // Its terms with derivatives only for a new closest hit.
        DPlanarTerms k = DPlanar_Terms(p, ray);
        DPlanar_FromTerms(&k, &hit->t, &hit->u, &hit->v);
    }
    return tc;
}

// ---- Closest hit with the footprint ----
typedef struct Footprint {
    DHit hit;     // the centre's closest hit with derivatives (hit.prim -1: a miss)
    float8 t;     // predicted distance of each offset's closest hit (ray tmax: none)
    int8 prim;    // predicted closest primitive at each offset, -1: none
    int8 object;  // its Prim.object, -1: none
    int nodes;    // nodes visited, a cost statistic
} Footprint;

typedef struct FootprintWalk {
    const DRay* ray;
    const Offsets* o;
    PredRays pr;
    Packet packet;
    Footprint f;
    float best;  // the centre's closest distance so far
    // Each ray's cut-off: beyond its closest hit so far nothing is closer (padded).
    float8 cut8;
    float cut;  // the largest of them and the centre's
    int8 used;
} FootprintWalk;

APM_INLINE bool FootprintWalk_Box(__global const BvhNode* n, FootprintWalk* w,
                                  float* enter) {
    ++w->f.nodes;
    return Box_HitPacket(n, &w->packet, &w->pr, w->ray->tmin, w->cut8, w->cut, enter);
}
APM_INLINE float FootprintWalk_Cut(const FootprintWalk* w) { return w->cut; }

APM_INLINE bool FootprintWalk_Leaf(SceneRef s, __global const BvhNode* n,
                                   FootprintWalk* w) {
    const DRay* ray = w->ray;
    for (int i = 0; i < n->count; ++i) {
        int pi = n->offset + i;
        __global const Prim* p = s.prims + pi;
        // The primitive left: a plane or a sphere left outward is not met again.
        bool from = pi == ray->from_prim;
        if (from && !(ray->from_inside && p->type == APM_PRIM_SPHERE)) continue;
        float8 t8;
        float tc = Footprint_Prim(p, ray, &w->pr, &w->packet, w->f.t, w->best, true, from,
                                  &t8, &w->f.hit);
        if (tc < w->best) {
            w->best = tc;
            w->f.hit.prim = pi;
        }
        int8 closer = t8 < w->f.t;
        w->f.t = select(w->f.t, t8, closer);
        w->f.prim = select(w->f.prim, (int8)(pi), closer);
        w->f.object = select(w->f.object, (int8)(p->object), closer);
    }
    float cut_centre = w->best * (1.0f + APM_FOOTPRINT_PAD);
    w->cut8 = select((float8)(w->best), w->f.t, w->used) * (1.0f + APM_FOOTPRINT_PAD);
    w->cut = fmax(Lanes_Max(w->cut8), cut_centre);
    return false;
}

APM_BVH_WALK(Footprint_Walk, FootprintWalk, FootprintWalk_Box, FootprintWalk_Leaf,
             FootprintWalk_Cut)

// Closest hit of the centre ray in (tmin, tmax) with derivatives, and the predicted
// closest primitive at each offset. tmin >= 0.
APM_INLINE Footprint Footprint_Closest(SceneRef s, const DRay* ray, const Offsets* o) {
    FootprintWalk w;
    w.ray = ray;
    w.o = o;
    w.f.hit.prim = w.f.hit.object = -1;
    w.f.hit.t = Dual_Const(ray->tmax);
    w.f.hit.u = w.f.hit.v = Dual_Const(0.0f);
    w.f.nodes = 0;
    w.used = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(o->count);
    // Unused lanes start at distance 0: never updated (their rays are the centre's).
    w.f.t = select((float8)(0.0f), (float8)(ray->tmax), w.used);
    w.f.prim = w.f.object = (int8)(-1);
    w.best = ray->tmax;
    w.cut8 = (float8)(ray->tmax);
    w.cut = ray->tmax;
    w.pr = PredRays_Make(ray, o);
    w.packet = Packet_Make(ray, o, &w.pr);
    Footprint_Walk(s, DVec3_Value(ray->d), &w);
    if (w.f.hit.prim >= 0) {
        DHit_Finish(&w.f.hit, s.prims, ray);
    } else {
        w.f.hit.x = w.f.hit.n =
            DVec3_Const((float3)(0.0f));  // defined, though meaningless
    }
    return w.f;
}

// ---- Shadow segments with the footprint ----
typedef struct ShadowFootprint {
    bool occluded;  // the centre segment is blocked
    uint mask;      // bit k: the segment to offset k is predicted blocked
    int nodes;
} ShadowFootprint;

typedef struct ShadowWalk {
    DRay ray;
    const Offsets* o;
    PredRays pr;
    Packet packet;
    float8 cut8;   // each ray's segment length (padded), -INFINITY once it is blocked
    float cut;     // the largest of them and the centre's
    float8 tmax8;  // each offset's segment length (0 in unused lanes)
    uint all;      // the used offsets' bits
    int8 blocked;
    int8 unused;
    ShadowFootprint r;
} ShadowWalk;

APM_INLINE bool ShadowWalk_Box(__global const BvhNode* n, ShadowWalk* w, float* enter) {
    ++w->r.nodes;
    return Box_HitPacket(n, &w->packet, &w->pr, w->ray.tmin, w->cut8, w->cut, enter);
}
APM_INLINE float ShadowWalk_Cut(const ShadowWalk* w) { return w->cut; }

APM_INLINE bool ShadowWalk_Leaf(SceneRef s, __global const BvhNode* n, ShadowWalk* w) {
    DHit unused;
    for (int i = 0; i < n->count; ++i) {
        float8 t8;
        // Only what can still change: unblocked segments, an unblocked centre.
        float8 bound = select(w->tmax8, (float8)(-INFINITY), w->blocked);
        float below = w->r.occluded ? -INFINITY : w->ray.tmax;
        float tc = Footprint_Prim(s.prims + n->offset + i, &w->ray, &w->pr, &w->packet,
                                  bound, below, false, false, &t8, &unused);
        w->r.occluded |= tc < w->ray.tmax;
        w->blocked |= t8 < w->tmax8;
    }
    // Unused lanes hold the centre's ray.
    int8 done = w->blocked | (w->unused & (int8)(w->r.occluded ? -1 : 0));
    w->cut8 = select(w->cut8, (float8)(-INFINITY), done);
    float cut_centre =
        w->r.occluded ? -INFINITY : w->ray.tmax * (1.0f + APM_FOOTPRINT_PAD);
    w->cut = fmax(Lanes_Max(w->cut8), cut_centre);
    w->r.mask = Mask_Bits(w->blocked) & w->all;
    // Everything blocked: nothing left to disagree about.
    return w->r.occluded && w->r.mask == w->all;
}

APM_BVH_WALK(Shadow_Walk, ShadowWalk, ShadowWalk_Box, ShadowWalk_Leaf, ShadowWalk_Cut)

// Is the segment from -> to blocked (a hit in (tmin, (1 - APM_SHADOW_EPSILON) |to -
// from|), as shade.cl's shadow rays: ray_offset.h), and at which offsets is it
// predicted blocked; both end points may move with the seed (for the area light only
// `to` does).
APM_INLINE ShadowFootprint Footprint_Occluded(SceneRef s, DVec3 from, DVec3 to,
                                              const Offsets* o, float tmin) {
    ShadowWalk w;
    w.r.occluded = false;
    w.r.mask = 0u;
    w.r.nodes = 0;
    DVec3 dv = DVec3_Sub(to, from);
    Dual inv_len = Dual_Rsqrt(DVec3_Dot(dv, dv));
    Dual len = Dual_Recip(inv_len);
    w.ray.o = from;
    w.ray.d = DVec3_MulD(dv, inv_len);
    w.ray.tmin = tmin;
    w.ray.tmax = len.s0 * (1.0f - APM_SHADOW_EPSILON);
    DRay_FromNowhere(&w.ray);  // as shade.cl's shadow rays: an offset origin only
    w.o = o;
    int8 used = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(o->count);
    w.tmax8 = select((float8)(0.0f), Dual_PredictAt(len, o) * (1.0f - APM_SHADOW_EPSILON),
                     used);
    w.all = Offsets_Mask(o);
    w.blocked = (int8)(0);
    w.unused = ~used;
    w.cut8 = select((float8)(w.ray.tmax), w.tmax8, used) * (1.0f + APM_FOOTPRINT_PAD);
    w.cut = fmax(Lanes_Max(w.cut8), w.ray.tmax * (1.0f + APM_FOOTPRINT_PAD));
    w.pr = PredRays_Make(&w.ray, o);
    w.packet = Packet_Make(&w.ray, o, &w.pr);
    Shadow_Walk(s, DVec3_Value(w.ray.d), &w);
    return w.r;
}

// ---- One hop of a path ----
// The footprint traversal of ray; *disagree gets the offsets whose predicted hit differs
// from the centre's: by object (the classification), and where the centre's hit is
// specular also by primitive, because the continuation's derivatives are those of the
// centre's primitive (a mirror box's other face reflects elsewhere).
APM_INLINE Footprint Predict_Hop(SceneRef s, __global const Material* materials,
                                 const DRay* ray, const Offsets* o, uint* disagree) {
    Footprint f = Footprint_Closest(s, ray, o);
    int8 differs = f.object != (int8)(f.hit.object);
    if (f.hit.prim >= 0 &&
        Material_IsSpecular(materials[s.prims[f.hit.prim].material].type))
        differs |= f.prim != (int8)(f.hit.prim);
    *disagree |= Mask_Bits(differs) & Offsets_Mask(o);
    return f;
}

// ---- A whole specular chain ----
typedef struct PathPrediction {
    uint
        disagree;  // bit k: offset k's predicted classification differs from the centre's
    uint code;     // the centre's classification (PathCode_Push over objects[])
    int length;    // hops in the centre's classification
    int objects[APM_PATH_MAX];  // the centre's object per hop, -1: a miss
    DHit hit;    // the centre's last hit with derivatives (prim -1: the path missed)
    float3 dir;  // the centre's direction arriving at that hit (value)
    int nodes;   // footprint nodes visited, all hops
} PathPrediction;

// Traces ray with derivatives through mirror and dielectric hits up to the first
// non-specular hit, a miss, or max_hops hops (at most APM_PATH_MAX), and predicts the
// classification at every offset. At the k-th dielectric hit bit k of refract_bits picks
// the refracted branch (else the reflected one); a centre TIR forces reflection, and
// offsets predicted across the critical angle disagree when refraction was asked for.
// hop_objects (0: not wanted; a constant 0 compiles the stores away): per hop, each
// offset's predicted object (Footprint.object), for the viewer's inspector.
APM_INLINE PathPrediction Predict_PathHops(SceneRef s, __global const Material* materials,
                                           DRay ray, const Offsets* o, int max_hops,
                                           uint refract_bits, int8* hop_objects) {
    PathPrediction r;
    r.disagree = 0u;
    r.code = APM_PATH_CODE_INIT;
    r.length = 0;
    r.nodes = 0;
    r.hit.prim = r.hit.object = -1;
    r.dir = DVec3_Value(ray.d);
    int dielectric = 0;
    max_hops = min(max_hops, APM_PATH_MAX);
    for (int hop = 0; hop < max_hops; ++hop) {
        Footprint f = Predict_Hop(s, materials, &ray, o, &r.disagree);
        r.nodes += f.nodes;
        if (hop_objects) hop_objects[r.length] = f.object;
        r.objects[r.length++] = f.hit.object;
        r.code = PathCode_Push(r.code, f.hit.object);
        r.hit = f.hit;
        r.dir = DVec3_Value(ray.d);
        if (f.hit.prim < 0) break;
        __global const Material* m = materials + s.prims[f.hit.prim].material;
        if (!Material_IsSpecular(m->type)) break;
        if (m->type == APM_MAT_DIELECTRIC && ((refract_bits >> dielectric++) & 1u)) {
            DRefract info;
            DRay t = DRay_Refract(&ray, &f.hit, m->ior, &info);
            r.disagree |= Predict_Crossings(info.sin2_t, 1.0f, o);
            ray = info.tir ? DRay_Reflect(&ray, &f.hit) : t;
        } else {
            ray = DRay_Reflect(&ray, &f.hit);
        }
    }
    return r;
}

APM_INLINE PathPrediction Predict_Path(SceneRef s, __global const Material* materials,
                                       DRay ray, const Offsets* o, int max_hops,
                                       uint refract_bits) {
    return Predict_PathHops(s, materials, ray, o, max_hops, refract_bits, 0);
}

// ---- Area light: shade, shadow and highlight (docs/METHOD.md §4) ----
typedef struct LightPrediction {
    bool shade;      // centre lit geometrically: n.wi > 0 and the light faces x
    bool shadow;     // centre segment x -> L blocked
    bool highlight;  // centre inside the Phong highlight (false for other materials)
    // Bit k: the test at light point k (Offsets_Light order) is predicted to differ from
    // the centre's.
    uint shade_diff, shadow_diff, highlight_diff;
    int nodes;
} LightPrediction;

// The cosine threshold equivalent to the highlight threshold, a fraction of the Phong
// lobe's peak (cos^e > threshold): the lobe is monotone in the cosine, and the cosine,
// nearly linear in L, predicts far better than its e-th power does.
APM_INLINE float Phong_HighlightCosine(__global const Material* m, float threshold) {
    if (Luminance(F3(m->color1)) <= 0.0f) return 2.0f;  // no lobe: never inside
    return pow(fmax(threshold, 0.0f), 1.0f / m->exponent);
}

// The three tests at shading point x (normal n facing the viewer wo) with the light's
// centre L as seed, predicted at its 8 points. The shadow segment is traced only when
// some light point may be lit (shade or shade_diff); tmin as in shade.cl (0 from an
// offset x).
APM_INLINE LightPrediction Predict_AreaLight(SceneRef s, __global const Light* light,
                                             __global const Material* m, float3 x,
                                             float3 n, float3 wo,
                                             float highlight_threshold, float tmin) {
    LightPrediction r;
    r.shadow = r.highlight = false;
    r.shadow_diff = r.highlight_diff = 0u;
    r.nodes = 0;
    float3 e1 = F3(light->e1), e2 = F3(light->e2), ln = F3(light->n);
    Offsets o = Offsets_Light(e1, e2);
    uint all = Offsets_Mask(&o);
    DVec3 l = DVec3_Seed(F3(light->p0) + 0.5f * (e1 + e2));
    DVec3 to_l = DVec3_AddF(l, -x);
    DVec3 wi = DVec3_MulD(to_l, Dual_Rsqrt(DVec3_Dot(to_l, to_l)));
    // ---- shade (attached shadow) ----
    Dual cos_x = DVec3_DotF(wi, n), cos_l = -DVec3_DotF(wi, ln);
    r.shade = cos_x.s0 > 0.0f && cos_l.s0 > 0.0f;
    int8 lit = (Dual_PredictAt(cos_x, &o) > 0.0f) & (Dual_PredictAt(cos_l, &o) > 0.0f);
    r.shade_diff = Mask_Bits(lit ^ (int8)(r.shade ? -1 : 0)) & all;
    // ---- shadow (cast shadow) ----
    if (r.shade || r.shade_diff) {
        // The segment ends where shade.cl's does: l offset towards x (a constant shift).
        float3 end = Light_ShadowEnd(light, DVec3_Value(l), x);
        DVec3 l_end = l;
        l_end.x.s0 = end.x;
        l_end.y.s0 = end.y;
        l_end.z.s0 = end.z;
        ShadowFootprint sf = Footprint_Occluded(s, DVec3_Const(x), l_end, &o, tmin);
        r.shadow = sf.occluded;
        r.shadow_diff = (r.shadow ? ~sf.mask : sf.mask) & all;
        r.nodes = sf.nodes;
    }
    // ---- highlight ----
    if (m->type == APM_MAT_PHONG) {
        // Reflect(-wi, n) = 2 (wi.n) n - wi; c = its cosine with wo.
        DVec3 refl = DVec3_Sub(DVec3_FromScaled(n, 2.0f * cos_x), wi);
        Dual c = DVec3_DotF(refl, wo);
        float c_thr = Phong_HighlightCosine(m, highlight_threshold);
        r.highlight = c.s0 > c_thr;
        r.highlight_diff = Predict_Crossings(c, c_thr, &o);
    }
    return r;
}

#endif  // APM_FOOTPRINT_H
