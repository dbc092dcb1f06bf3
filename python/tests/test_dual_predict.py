"""Predicted classifications (kernels_cl/include/apm/footprint.h, through
tests/kernels_cl/dual_probe.cl) against the truth: the neighbour rays traced exactly in
float64 NumPy through the same tiny scenes.

For every (ray, offset) the truth says whether the neighbour's classification differs from
the centre's ("edge"); the kernel predicts it (a disagreement bit). Printed figures (pytest
-s): precision = P(edge | predicted) and recall = P(predicted | edge), over all rays.

Asserted: the missed edges and the false alarms inside the first-order validity range.
An edge is inside it when (a) the neighbour has already crossed it at 3/4 of its offset,
and (b) the rays arriving at the hop where the classification changes are nearly linear
in the offset: their first-order error is under MAX_NONLINEARITY of their spread (measured
from the neighbours at +-offset). Then the first-order prediction places the crossing
within ~1/10 of the offset of the truth, so the edge must be found. An agreement is judged
where the truth agrees out to 4/3 of the offset and the rays are nearly linear at every
hop. Outside that range (after a grazing bounce off a curved mirror the neighbour rays of
these footprints spread by up to a radian) no expansion is valid and only the overall
figures are reported."""

from __future__ import annotations

import numpy as np
import pytest

from apm import abi
from test_dual_common import ORDERS, empty, launch, probe, read, to_device

MAX_HOPS = 8
# float64's stand-in for ray_offset.h's origin offsets (~1e-6 in this unit-sized room): a
# continuation starts this far off the surface, on the side it leaves to, at tmin = 0.
EPS = 1e-6
MAT_DIFFUSE, MAT_MIRROR, MAT_GLASS, MAT_PHONG, MAT_EMITTER = range(5)
IOR = 1.5


# ---- Scenes ----
class Scene:
    def __init__(self):
        self.prims: list[np.ndarray] = []

    def quad(self, corner, e1, e2, obj, mat, kind=abi.PRIM_QUAD):
        p = np.zeros((), abi.Prim)
        p["type"], p["p0"], p["e1"], p["e2"] = kind, corner, e1, e2
        p["object"], p["material"] = obj, mat
        nrm = np.cross(e1, e2)
        p["n"] = nrm / np.linalg.norm(nrm)
        self.prims.append(p)

    def triangle(self, v0, e1, e2, obj, mat):
        self.quad(v0, e1, e2, obj, mat, kind=abi.PRIM_TRIANGLE)

    def sphere(self, c, r, obj, mat):
        p = np.zeros((), abi.Prim)
        p["type"], p["p0"], p["e1"], p["object"], p["material"] = (
            abi.PRIM_SPHERE, c, (r, r * r, 0), obj, mat)
        self.prims.append(p)

    def finish(self, leaf_size=2):
        self.nodes, self.leaf_prims = abi.build_bvh(np.array(self.prims, abi.Prim), leaf_size)
        self.p = self.leaf_prims  # the kernel's (leaf-ordered) array, used by the reference
        mats = np.zeros(5, abi.Material)
        mats["type"] = [abi.MAT_DIFFUSE, abi.MAT_MIRROR, abi.MAT_DIELECTRIC, abi.MAT_PHONG,
                        abi.MAT_EMITTER]
        mats["color0"] = 0.7
        mats["color1"] = 0.5  # Phong ks
        mats["ior"] = IOR
        mats["exponent"] = 50
        mats["light"] = -1
        self.materials = mats
        return self


def room() -> Scene:
    """Floor, two walls, three spheres (diffuse, mirror, glass), a tilted card, a triangle
    and a two-triangle mesh (one object), lit from above."""
    s = Scene()
    s.quad((-3, 0, -3), (0, 0, 6), (6, 0, 0), 0, MAT_DIFFUSE)  # floor, normal +y
    s.quad((-3, 0, -2), (6, 0, 0), (0, 3, 0), 1, MAT_DIFFUSE)  # back wall, +z
    s.quad((-2, 0, -2), (0, 3, 0), (0, 0, 4), 2, MAT_DIFFUSE)  # left wall, +x
    s.sphere((-0.9, 0.5, 0.0), 0.5, 3, MAT_DIFFUSE)
    s.sphere((0.7, 0.45, -0.7), 0.45, 4, MAT_MIRROR)
    s.sphere((0.6, 0.4, 0.9), 0.4, 5, MAT_GLASS)
    s.quad((-0.6, 1.2, -1.2), (0.9, 0, 0), (0, 0.2, 0.6), 6, MAT_DIFFUSE)  # card
    s.triangle((-1.4, 0.05, 1.0), (0.8, 0.6, 0.2), (0.3, 0.9, -0.5), 7, MAT_DIFFUSE)
    a, b = np.array([0.9, 1.5, 0.0]), np.array([1.6, 1.5, 0.2])
    c, d = np.array([1.6, 1.9, -0.5]), np.array([0.9, 1.9, -0.7])
    s.triangle(a, b - a, c - a, 8, MAT_DIFFUSE)  # the mesh: shared diagonal a-c
    s.triangle(a, c - a, d - a, 8, MAT_DIFFUSE)
    return s.finish()


PL = np.array([0.2, 3.2, 0.4])  # the photons' emission point


# ---- float64 reference tracer ----
def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def prim_t(p, o, d, tmin):
    """geometry.h's intersection rules in float64: distance or inf."""
    if p["type"] == abi.PRIM_SPHERE:
        oc = o - p["p0"].astype(np.float64)
        b = _dot(oc, d)
        disc = b * b - (_dot(oc, oc) - float(p["e1"][1]))
        sq = np.sqrt(np.maximum(disc, 0))
        t = np.where(-b - sq > tmin, -b - sq, -b + sq)
        return np.where((disc >= 0) & (t > tmin), t, np.inf)
    p0, e1, e2 = (p[k].astype(np.float64) for k in ("p0", "e1", "e2"))
    nrm = np.cross(e1, e2)
    a1, a2 = np.cross(e2, nrm), np.cross(nrm, e1)
    a1, a2 = a1 / np.dot(e1, a1), a2 / np.dot(e2, a2)
    den = d @ nrm
    ok = np.abs(den) > 1e-12 * np.linalg.norm(nrm)
    with np.errstate(all="ignore"):
        t = ((p0 - o) @ nrm) / np.where(ok, den, 1.0)
    x = o + t[..., None] * d - p0
    u, v = x @ a1, x @ a2
    quad = p["type"] == abi.PRIM_QUAD
    inside = (u >= 0) & (v >= 0) & (((u <= 1) & (v <= 1)) if quad else (u + v <= 1))
    return np.where(ok & inside & (t > tmin), t, np.inf)


def closest(prims, o, d, tmin):
    ts = np.stack([prim_t(p, o, d, tmin) for p in prims], axis=-1)
    k = np.argmin(ts, axis=-1)
    t = np.take_along_axis(ts, k[..., None], -1)[..., 0]
    return t, np.where(np.isfinite(t), k, -1)


def classify(scene, o, d, tmin, refract_bits=0, max_hops=MAX_HOPS, rays=False):
    """Predict_Path's chain in float64: (N, MAX_HOPS) object ids per hop, -1 a miss, -2
    past the end; with rays=True also (N, MAX_HOPS, 7): the ray arriving at each hop
    (origin, direction) and its hit distance."""
    prims, mats = scene.p, scene.materials
    n = len(o)
    o, d = o.copy(), d.copy()
    tmin = np.full(n, tmin, np.float64)
    classes = np.full((n, MAX_HOPS), -2)
    hop_rays = np.full((n, MAX_HOPS, 7), np.nan)
    alive = np.ones(n, bool)
    dielectric = np.zeros(n, int)
    for hop in range(max_hops):
        t = np.full(n, np.inf)
        pi = np.full(n, -1)
        idx = np.nonzero(alive)[0]
        if len(idx) == 0:
            break
        ts = np.stack([prim_t(p, o[idx], d[idx], tmin[idx]) for p in prims], -1)
        k = np.argmin(ts, axis=-1)
        tk = ts[np.arange(len(idx)), k]
        t[idx] = tk
        pi[idx] = np.where(np.isfinite(tk), k, -1)
        obj = np.where(pi >= 0, prims["object"][pi], -1)
        classes[alive, hop] = obj[alive]
        hop_rays[alive, hop] = np.column_stack([o, d, t])[alive]
        mat = np.where(pi >= 0, mats["type"][prims["material"][np.maximum(pi, 0)]], -1)
        spec = (mat == abi.MAT_MIRROR) | (mat == abi.MAT_DIELECTRIC)
        alive &= (pi >= 0) & spec
        if not alive.any():
            break
        x = o + np.where(np.isfinite(t), t, 0)[:, None] * d
        pp = prims[np.maximum(pi, 0)]
        sph = pp["type"] == abi.PRIM_SPHERE
        ng = np.where(sph[:, None], (x - pp["p0"]) / pp["e1"][:, :1], pp["n"])
        front = _dot(ng, d) < 0
        nf = np.where(front[:, None], ng, -ng)
        refl = d - 2 * _dot(d, nf)[:, None] * nf
        diel = mat == abi.MAT_DIELECTRIC
        want = diel & (((refract_bits >> np.minimum(dielectric, 31)) & 1) == 1)
        dielectric += diel
        eta = np.where(front, 1 / IOR, IOR)
        cos_i = -_dot(d, nf)
        sin2 = eta * eta * np.maximum(1 - cos_i * cos_i, 0)
        refr_ok = want & (sin2 < 1)
        cos_t = np.sqrt(np.maximum(1 - sin2, 0))
        refr = eta[:, None] * d + (eta * cos_i - cos_t)[:, None] * nf
        new_d = np.where(refr_ok[:, None], refr, refl)
        new_o = np.where(refr_ok[:, None], x - EPS * nf, x + EPS * nf)
        o = np.where(alive[:, None], new_o, o)
        d = np.where(alive[:, None], new_d, d)
        tmin[:] = 0
    return (classes, hop_rays) if rays else classes


def onb(n):
    """math.h's Onb_Build (Duff et al.)."""
    s = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1 / (s + n[:, 2])
    c = n[:, 0] * n[:, 1] * a
    t = np.stack([1 + s * n[:, 0] ** 2 * a, s * c, -s * n[:, 0]], -1)
    b = np.stack([c, s + n[:, 1] ** 2 * a, -n[:, 1]], -1)
    return t, b


def square_offsets(axis, h):
    """Offsets_Square: (N, 4, 3)."""
    t, b = onb(axis)
    st = np.array([-1, 1, 1, -1.0]) * h
    sb = np.array([-1, -1, 1, 1.0]) * h
    return st[None, :, None] * t[:, None] + sb[None, :, None] * b[:, None]


# ---- Running the kernels ----
def run_path(ctx, queue, order, scene, inp, mode, h, refract_bits, camera=None):
    n = len(inp)
    out_i, buf_i = empty(ctx, (n, 12), np.int32)
    out_f, buf_f = empty(ctx, (n, 4, 10), np.float32)
    cam = camera if camera is not None else np.zeros(1, abi.Camera)
    launch(probe(ctx, order).Probe_Path, queue, n, to_device(ctx, scene.nodes),
        to_device(ctx, scene.leaf_prims),
        to_device(ctx, scene.materials), to_device(ctx, cam),
        to_device(ctx, np.ascontiguousarray(inp, np.float32)), np.int32(mode), np.float32(h),
        np.int32(MAX_HOPS), np.uint32(refract_bits), buf_i, buf_f, np.int32(n))
    return read(queue, out_i, buf_i), read(queue, out_f, buf_f)


def metrics(name, order, predicted, edge, clear_edge, clear_same, max_miss, max_false):
    """Prints precision/recall of 'edge detected' per (ray, offset) and asserts the bounds
    on missed clear edges and on false alarms where the truth clearly agrees."""
    tp = np.sum(predicted & edge)
    precision = tp / max(predicted.sum(), 1)
    recall = tp / max(edge.sum(), 1)
    clear_recall = np.sum(predicted & clear_edge) / max(clear_edge.sum(), 1)
    false_rate = np.sum(predicted & clear_same) / max(clear_same.sum(), 1)
    print(f"  {name:<22} order {order}: edges {edge.sum():5d}/{edge.size:5d}  "
          f"precision {precision:.3f}  recall {recall:.3f}  "
          f"recall(clear) {clear_recall:.3f} of {clear_edge.sum():4d}  "
          f"false alarms(clear) {false_rate:.4f}")
    assert clear_edge.sum() >= 30, f"{name}: too few clear edges to judge"
    assert 1 - clear_recall <= max_miss, f"{name}: missed {1 - clear_recall:.3f} clear edges"
    assert false_rate <= max_false, f"{name}: false alarms {false_rate:.4f}"
    return precision, recall


# First-order error of the neighbour rays, relative to their spread, above which an edge
# or an agreement is outside the first-order validity range and not judged.
MAX_NONLINEARITY = 0.1


def truth_edges(classes_at):
    """classes_at(f) -> (classes (N, K, MAX_HOPS), rays (N, K, MAX_HOPS, 7)) of the
    neighbours at fraction f of their offsets. Returns (edge, clear_edge, clear_same) as
    (N, K) booleans:
    - edge: the neighbour's classification differs from the centre's;
    - clear_edge: an edge inside the first-order validity range: already crossed at 3/4
      of the offset (into the classification it ends with), and the rays arriving at the
      hop where it first differs are nearly linear in the offset (see nonlinearity);
    - clear_same: no edge out to 4/3 of the offset (nor at 1/2), nearly linear at every
      hop."""
    c0, r0 = classes_at(0.0)
    cp, rp = classes_at(1.0)
    cm, rm = classes_at(-1.0)
    diff = lambda c: np.any(c != c0, axis=-1)
    edge = diff(cp)
    c34, _ = classes_at(0.75)
    crossed = edge & diff(c34) & np.all(c34 == cp, axis=-1)
    same = ~edge & ~diff(classes_at(0.5)[0]) & ~diff(classes_at(4 / 3)[0])
    # Nonlinearity of the ray arriving at each hop, from the neighbours at +-offset: the
    # second difference (~ twice the first-order error) over the first difference (~ twice
    # the spread), measured at the centre's hit distance (3 for a miss). Defined where the
    # centre, +offset and -offset agree on every earlier hop.
    t_ref = np.where(np.isfinite(r0[..., 6]), r0[..., 6], 3.0)[..., None]
    point = lambda r: r[..., 0:3] + t_ref * r[..., 3:6]
    p0, pp, pm = point(r0), point(rp), point(rm)
    rho = np.linalg.norm(pp + pm - 2 * p0, axis=-1) / np.maximum(
        np.linalg.norm(pp - pm, axis=-1), 1e-12)
    before = lambda c: np.concatenate(
        [np.ones(c.shape[:-1] + (1,), bool), np.cumprod(c == c0, axis=-1)[..., :-1] == 1], -1)
    defined = before(cp) & before(cm) & (c0 != -2)
    linear = defined & (rho < MAX_NONLINEARITY)
    first = np.argmax(cp != c0, axis=-1)  # the hop where an edge first differs
    linear_at_edge = np.take_along_axis(linear, first[..., None], -1)[..., 0]
    linear_all = np.all(linear | (c0 == -2), axis=-1)
    return edge, crossed & linear_at_edge, same & linear_all


# ---- Photon paths ----
def photon_targets(scene, case, rng, n, h):
    """Points that the seeds PN aim at: near sphere silhouettes (as seen from PL), near
    quad and triangle edges, on the mirror sphere, or on the glass sphere."""
    spheres = [p for p in scene.prims if p["type"] == abi.PRIM_SPHERE]
    if case == "silhouette":
        p = [spheres[i] for i in rng.integers(0, len(spheres), n)]
        c = np.array([q["p0"] for q in p], np.float64)
        r = np.array([q["e1"][0] for q in p], np.float64)
        axis = _normalize(c - PL)
        w = _normalize(np.cross(axis, rng.normal(size=(n, 3))))
        dist = np.linalg.norm(c - PL, axis=1)
        # The silhouette from PL: the tangent cone's rim, +- a few footprints.
        rho = r * dist / np.sqrt(dist ** 2 - r ** 2) + rng.uniform(-3, 3, n) * h * dist
        return c + rho[:, None] * w
    if case == "edges":
        planar = [p for p in scene.prims if p["type"] != abi.PRIM_SPHERE and p["object"] >= 6]
        p = [planar[i] for i in rng.integers(0, len(planar), n)]
        p0 = np.array([q["p0"] for q in p], np.float64)
        e1 = np.array([q["e1"] for q in p], np.float64)
        e2 = np.array([q["e2"] for q in p], np.float64)
        quad = np.array([q["type"] == abi.PRIM_QUAD for q in p])
        s = rng.uniform(0, 1, n)
        which = rng.integers(0, 3, n)
        # A point on edge e1 (v = 0), e2 (u = 0) or the far edge (quad: u = 1; tri: u+v=1).
        u = np.where(which == 0, s, np.where(which == 1, 0, np.where(quad, 1, s)))
        v = np.where(which == 0, 0, np.where(which == 1, s, np.where(quad, s, 1 - s)))
        x = p0 + u[:, None] * e1 + v[:, None] * e2
        dist = np.linalg.norm(x - PL, axis=1)
        size = rng.uniform(0, 3, n) * h * dist
        jitter = _normalize(rng.normal(size=(n, 3))) * size[:, None]
        return x + jitter
    sph = spheres[1] if case == "reflection" else spheres[2]
    c, r = sph["p0"].astype(np.float64), float(sph["e1"][0])
    nrm = _normalize(rng.normal(size=(n, 3)))
    nrm = np.where(_dot(nrm, PL - c)[:, None] < 0, -nrm, nrm)  # the lit cap
    return c + 0.98 * r * nrm


PHOTON_CASES = {  # case: (h, refract_bits, rays)
    "silhouette": (0.004, 0xFF, 3000),
    "edges": (0.004, 0xFF, 3000),
    "reflection": (0.01, 0xFF, 3000),
    "refraction": (0.01, 0xFF, 3000),
}
# Missed clear edges allowed (measured: at most 0.005, refraction at first order).
MAX_MISS = 0.02
# False alarms allowed where the truth clearly agrees (measured: at most 0.013).
MAX_FALSE = 0.02


@pytest.fixture(scope="module")
def room_scene():
    return room()


_truth_cache: dict = {}


def photon_case(scene, case):
    """The rays of one case and their float64 truth, computed once for both orders."""
    if case not in _truth_cache:
        h, bits, n = PHOTON_CASES[case]
        rng = np.random.default_rng(list(PHOTON_CASES).index(case) + 100)
        target = photon_targets(scene, case, rng, n, h)
        pn = (PL + _normalize(target - PL)).astype(np.float32)
        pl32 = np.broadcast_to(PL, pn.shape).astype(np.float32)
        pl64, pn64 = pl32.astype(np.float64), pn.astype(np.float64)
        offsets = square_offsets(_normalize(pn64 - pl64), h)

        def classes_at(f):
            pts = pn64[:, None] + f * offsets
            d = _normalize(pts - pl64[:, None]).reshape(-1, 3)
            o = np.repeat(pl64, 4, axis=0)
            c, r = classify(scene, o, d, 0.0, bits, rays=True)
            return c.reshape(n, 4, MAX_HOPS), r.reshape(n, 4, MAX_HOPS, 7)

        centre = classify(scene, pl64, _normalize(pn64 - pl64), 0.0, bits)
        _truth_cache[case] = (np.concatenate([pl32, pn], 1), centre, truth_edges(classes_at))
    return _truth_cache[case]


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("case", list(PHOTON_CASES))
def test_photon_classification_against_traced_neighbours(ctx, queue, room_scene, case, order):
    h, bits, n = PHOTON_CASES[case]
    inp, centre, (edge, clear_edge, clear_same) = photon_case(room_scene, case)
    out_i, _ = run_path(ctx, queue, order, room_scene, inp, 0, h, bits)
    disagree = out_i[:, 0].view(np.uint32)
    predicted = ((disagree[:, None] >> np.arange(4)) & 1) == 1
    # The centre's classification must be exactly the traced one.
    agree = np.all(out_i[:, 4:12] == centre, axis=1)
    assert agree.mean() > 0.995, f"centre classification differs in {1 - agree.mean():.4f}"
    keep = agree[:, None]
    if case in ("reflection", "refraction"):
        # Judge the chain: rays whose centre path has a specular bounce and goes on.
        keep = keep & (out_i[:, 2] >= 2)[:, None]
    metrics(case, order, predicted & keep, edge & keep, clear_edge & keep, clear_same & keep,
            MAX_MISS, MAX_FALSE)


# ---- Footprint ----
@pytest.mark.parametrize("order", ORDERS)
def test_small_sphere_missed_by_the_centre_is_found(ctx, queue, order):
    """A sphere so small that only one corner ray of the photon's square hits it: the
    centre misses it (and so would Bvh_Traverse), the footprint traversal reports that
    corner as disagreeing, with the sphere as its predicted closest primitive."""
    s = Scene()
    s.quad((-3, 0, -3), (0, 0, 6), (6, 0, 0), 0, MAT_DIFFUSE)
    # Clutter so that the small sphere sits in its own subtree of the BVH.
    for i in range(6):
        s.sphere((-2.5 + i, 0.3, -2.5), 0.2, 1 + i, MAT_DIFFUSE)
    pl = np.array([0.0, 3.0, 0.0])
    vd = _normalize(np.array([[0.05, -1.0, 0.02]]))
    h = 0.01
    corner = 2
    off = square_offsets(vd, h)[0]
    d2 = _normalize(vd[0] + off[corner])
    centre_sphere = pl + 1.5 / -d2[1] * d2  # on corner 2's ray, 1.5 below PL
    s.sphere(centre_sphere, 0.006, 9, MAT_DIFFUSE)
    s.finish(leaf_size=1)
    inp = np.concatenate([pl, pl + vd[0]])[None].astype(np.float32)
    out_i, _ = run_path(ctx, queue, order, s, inp, 0, h, 0)
    # The truth: only the corner ray hits the small sphere.
    o = np.repeat(pl[None], 5, 0)
    d = _normalize(np.concatenate([vd, vd + off]))
    truth = classify(s, o, d, 0.0)[:, 0]
    assert truth[0] == 0 and truth[1 + corner] == 9
    assert all(truth[1 + k] == 0 for k in range(4) if k != corner)
    assert out_i[0, 4] == 0  # centre: the floor
    assert out_i[0, 0] == 1 << corner, f"disagree bits {out_i[0, 0]:#x}"
    # The per-offset prediction names the sphere at that corner.
    fo, fb = empty(ctx, (1, 18), np.int32)
    ft, fbt = empty(ctx, (1, 8), np.float32)
    launch(probe(ctx, order).Probe_Footprint, queue, 1, to_device(ctx, s.nodes),
        to_device(ctx, s.leaf_prims),
        to_device(ctx, np.zeros(1, abi.Camera)), to_device(ctx, inp), np.int32(0),
        np.float32(h), fb, fbt, np.int32(1))
    fo = read(queue, fo, fb)
    assert s.leaf_prims["object"][fo[0, 2 + corner]] == 9
    assert fo[0, 10 + corner] == 9
    print(f"\n  small sphere: disagree {out_i[0, 0]:#x}, nodes visited {fo[0, 1]} "
          f"of {len(s.nodes)}")


def room_with_small_spheres() -> Scene:
    """room() and 400 small spheres (radius 0.02-0.06) in one leaf each: a BVH deep
    enough for culling to matter, with the paper's weak case in it."""
    s = room()
    rng = np.random.default_rng(11)
    for i in range(400):
        c = rng.uniform((-1.8, 0.1, -1.8), (2.5, 2.8, 2.5))
        s.sphere(c, rng.uniform(0.02, 0.06), 20 + i, [MAT_DIFFUSE, MAT_MIRROR][i % 2])
    return s.finish(leaf_size=1)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("h", [0.01, 0.2])
@pytest.mark.parametrize("small_spheres", [False, True])
def test_culling_drops_no_predicted_hit(ctx, queue, room_scene, order, h, small_spheres):
    """The per-offset predictions through the multi-node BVH equal those of one leaf
    holding every primitive (no culling), on rays near edges. At h = 0.01 the unit
    directions spread by ~0.02 and the nodes are tested against the beam; at h = 0.2 by
    ~0.4, beyond APM_FOOTPRINT_WIDE (footprint.h), and each ray is tested by itself."""
    scene = room_with_small_spheres() if small_spheres else room_scene
    rng = np.random.default_rng(5)
    n = 2000
    target = np.concatenate([photon_targets(scene, "silhouette", rng, n // 2, h),
                             photon_targets(scene, "edges", rng, n // 2, h)])
    pn = PL + _normalize(target - PL)
    inp = np.concatenate([np.broadcast_to(PL, pn.shape), pn], 1).astype(np.float32)
    results = []
    for nodes, prims in [(scene.nodes, scene.leaf_prims),
                         (abi.single_leaf_bvh(scene.leaf_prims), scene.leaf_prims)]:
        oi, bi = empty(ctx, (n, 18), np.int32)
        ot, bt = empty(ctx, (n, 8), np.float32)
        launch(probe(ctx, order).Probe_Footprint, queue, n, to_device(ctx, nodes),
            to_device(ctx, prims),
            to_device(ctx, np.zeros(1, abi.Camera)), to_device(ctx, inp), np.int32(0),
            np.float32(h), bi, bt, np.int32(n))
        results.append((read(queue, oi, bi), read(queue, ot, bt)))
    (bvh_i, bvh_t), (flat_i, flat_t) = results
    np.testing.assert_array_equal(bvh_i[:, 0], flat_i[:, 0])
    np.testing.assert_array_equal(bvh_i[:, 2:18], flat_i[:, 2:18])
    np.testing.assert_array_equal(bvh_t, flat_t)
    visited = bvh_i[:, 1].mean()
    print(f"\n  footprint nodes visited: {visited:.1f} of {len(scene.nodes)} on average")
    # Culling at all; in the deep BVH, most of it.
    assert visited < (0.25 if small_spheres else 1.0) * len(scene.nodes)


# ---- Anti-aliasing ----
def make_camera(width, height, origin, look_at, fov_deg):
    cam = np.zeros(1, abi.Camera)
    fwd = _normalize(np.asarray(look_at, float) - origin)
    right = _normalize(np.cross(fwd, [0, 1, 0]))
    up = np.cross(right, fwd)
    tan = np.tan(np.radians(fov_deg) / 2)
    cam["origin"], cam["width"], cam["height"] = origin, width, height
    cam["forward"], cam["right"], cam["up"] = fwd, right * tan * width / height, up * tan
    return cam


def camera_dirs(cam, x, y):
    c = cam[0]
    F, R, U = (c[k].astype(np.float64) for k in ("forward", "right", "up"))
    sx = 2 * x / int(c["width"]) - 1
    sy = 1 - 2 * y / int(c["height"])
    return _normalize(F + sx[..., None] * R + sy[..., None] * U)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("midpoints", [False, True], ids=["corners", "corners+midpoints"])
def test_pixel_classification_against_traced_neighbours(ctx, queue, room_scene, order,
                                                        midpoints):
    w, hgt = 96, 72
    cam = make_camera(w, hgt, np.array([0.3, 1.7, 4.0]), (0.0, 0.6, -0.3), 55)
    ys, xs = np.mgrid[0:hgt, 0:w]
    px = (xs.ravel() + 0.5).astype(np.float32)
    py = (ys.ravel() + 0.5).astype(np.float32)
    n = len(px)
    inp = np.zeros((n, 6), np.float32)
    inp[:, 0], inp[:, 1] = px, py
    bits = 0xFF
    out_i, _ = run_path(ctx, queue, order, room_scene, inp, 2 if midpoints else 1, 0, bits,
                        cam)
    k = 8 if midpoints else 4
    predicted = ((out_i[:, 0].view(np.uint32)[:, None] >> np.arange(k)) & 1) == 1
    off = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5],
                    [0, -0.5], [0.5, 0], [0, 0.5], [-0.5, 0]])[:k]
    origin = cam[0]["origin"].astype(np.float64)

    def classes_at(f):
        x = px.astype(np.float64)[:, None] + f * off[:, 0]
        y = py.astype(np.float64)[:, None] + f * off[:, 1]
        d = camera_dirs(cam, x, y).reshape(-1, 3)
        o = np.broadcast_to(origin, d.shape)
        c, r = classify(room_scene, o, d, 0.0, bits, rays=True)
        return c.reshape(n, k, MAX_HOPS), r.reshape(n, k, MAX_HOPS, 7)

    key = ("pixels", midpoints)
    if key not in _truth_cache:  # the same truth for both orders
        _truth_cache[key] = (classes_at(0.0)[0][:, 0], truth_edges(classes_at))
    centre, (edge, clear_edge, clear_same) = _truth_cache[key]
    agree = np.all(out_i[:, 4:12] == centre, axis=1)
    assert agree.mean() > 0.995
    name = "pixels" + ("+mid" if midpoints else "")
    metrics(name, order, predicted & agree[:, None], edge & agree[:, None],
            clear_edge & agree[:, None], clear_same & agree[:, None], MAX_MISS, MAX_FALSE)
    px_pred, px_edge = predicted.any(1), edge.any(1)
    print(f"  {'':<22} pixels supersampled {px_pred.mean():.3f}, with a true edge "
          f"{px_edge.mean():.3f}, edge pixels missed {np.mean(~px_pred[px_edge]):.3f}")


# ---- Area light ----
def light_scene():
    s = Scene()
    s.quad((-3, 0, -3), (0, 0, 6), (6, 0, 0), 0, MAT_DIFFUSE)  # floor
    s.sphere((0.1, 1.0, 0.0), 0.3, 1, MAT_DIFFUSE)  # occluder
    s.quad((-0.9, 1.4, -0.8), (0.5, 0, 0), (0, 0.05, 0.4), 2, MAT_DIFFUSE)  # occluding card
    corner, e1, e2 = np.array([-0.3, 2.5, -0.3]), np.array([0.6, 0, 0]), np.array([0, 0, 0.6])
    s.quad(corner, e1, e2, 3, MAT_EMITTER)  # the light's own quad, normal -y
    s.finish()
    light = np.zeros(1, abi.Light)
    light["type"], light["p0"], light["e1"], light["e2"] = abi.LIGHT_AREA, corner, e1, e2
    light["n"], light["area"], light["radiance"] = (0, -1, 0), 0.36, 10
    light["prim"] = int(np.nonzero(s.leaf_prims["object"] == 3)[0][0])
    s.light = light
    # A wide lobe, so that its threshold cone (51 degrees, below) is curved little across
    # the light and highlight borders inside the validity range occur.
    s.materials["exponent"][MAT_PHONG] = 10
    return s


LIGHT_UV = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5]])


def light_truth(s, x, n, wo, c_thr, frac):
    """shade, shadow, highlight at the light points moved `frac` of the way from the
    centre: (N, 8) booleans each."""
    lt = s.light[0]
    p0, e1, e2 = (lt[k].astype(np.float64) for k in ("p0", "e1", "e2"))
    centre = p0 + 0.5 * (e1 + e2)
    pts = centre + frac * ((LIGHT_UV[:, :1] - 0.5) * e1 + (LIGHT_UV[:, 1:] - 0.5) * e2)
    to_l = pts[None] - x[:, None]  # (N, 8, 3)
    dist = np.linalg.norm(to_l, axis=-1)
    wi = to_l / dist[..., None]
    shade = (_dot(wi, n[:, None]) > 0) & (-_dot(wi, lt["n"].astype(np.float64)) > 0)
    o = np.repeat(x, 8, 0)
    t, _ = closest(s.p, o, wi.reshape(-1, 3), 0.0)
    shadow = (t < (1 - 1e-4) * dist.ravel()).reshape(-1, 8)
    refl = 2 * _dot(wi, n[:, None])[..., None] * n[:, None] - wi
    c = _dot(refl, wo[:, None])
    highlight = c > c_thr
    # The smooth scalars the shade and highlight tests threshold (for the validity range).
    return shade, shadow, highlight, _dot(wi, n[:, None]), c


@pytest.mark.parametrize("order", ORDERS)
def test_area_light_predictions_against_traced_light_points(ctx, queue, order):
    s = light_scene()
    rng = np.random.default_rng(7)
    n = 3000
    lt = s.light[0]
    centre = lt["p0"] + 0.5 * (lt["e1"] + lt["e2"])
    # Shadow set: floor points around the occluders' penumbrae. Shade set: points between
    # floor and light with random normals. Highlight set: floor points, Phong, with the
    # viewer placed so that the lobe's threshold cone crosses the light.
    xs = np.column_stack(
        [rng.uniform(-1.3, 1.3, n), np.full(n, 1e-4), rng.uniform(-1.3, 1.3, n)])
    ns = np.tile([0.0, 1.0, 0.0], (n, 1))
    xa = np.column_stack(
        [rng.uniform(-1, 1, n), rng.uniform(1.6, 2.3, n), rng.uniform(-1, 1, n)])
    na = _normalize(rng.normal(size=(n, 3)))
    xh = np.column_stack([rng.uniform(-1, 1, n), np.full(n, 1e-4), rng.uniform(-1, 1, n)])
    to_c = _normalize(centre - xh)
    tilt = _normalize(np.cross(to_c, rng.normal(size=(n, 3))))
    ang = np.radians(rng.uniform(30, 75, n))
    wprime = np.cos(ang)[:, None] * to_c + np.sin(ang)[:, None] * tilt
    wo = 2 * wprime[:, 1:2] * np.array([0, 1.0, 0]) - wprime  # mirror about the floor normal
    x = np.concatenate([xs, xa, xh])
    nn = np.concatenate([ns, na, ns])
    w = np.concatenate([np.tile([0, 1.0, 0], (2 * n, 1)), wo])
    mat = np.concatenate([np.zeros(2 * n), np.full(n, MAT_PHONG)])
    inp = np.column_stack([x, nn, w, mat]).astype(np.float32)
    threshold = 0.01  # of the lobe's peak
    c_thr = threshold ** (1 / 10)
    out, buf = empty(ctx, (3 * n, 6), np.int32)
    launch(probe(ctx, order).Probe_Light, queue, 3 * n, to_device(ctx, s.nodes),
        to_device(ctx, s.leaf_prims),
        to_device(ctx, s.materials), to_device(ctx, s.light), to_device(ctx, inp),
        np.float32(threshold), buf, np.int32(3 * n))
    out = read(queue, out, buf)
    f64 = inp.astype(np.float64)
    x, nn, w = f64[:, 0:3], f64[:, 3:6], f64[:, 6:9]
    truth = {f: light_truth(s, x, nn, w, c_thr, f) for f in (-1.0, 0.0, 0.5, 0.75, 1.0, 4 / 3)}
    sets = {"shade": (slice(n, 2 * n), 0), "shadow": (slice(0, n), 1),
            "highlight": (slice(2 * n, 3 * n), 2)}
    print()
    for name, (rows, k) in sets.items():
        centre_t = truth[0.0][k][rows, 0]
        assert np.mean(out[rows, k] == centre_t) > 0.995, f"{name}: centre test differs"
        predicted = ((out[rows, 3 + k][:, None] >> np.arange(8)) & 1) == 1
        differs = lambda f: truth[f][k][rows] != centre_t[:, None]
        edge = differs(1.0)
        clear_edge = edge & differs(0.75)
        clear_same = ~edge & ~differs(0.5) & ~differs(4 / 3)
        if name == "shadow":
            # Shadow is predicted only where the light may be lit (it always is here).
            assert np.all(truth[0.0][0][rows])
        else:
            # The validity range, as for paths: the thresholded scalar (cos at x for shade -
            # the light faces every point of this set - and the lobe cosine for highlight)
            # nearly linear across the offset.
            g = {f: truth[f][3 if name == "shade" else 4][rows] for f in (-1.0, 0.0, 1.0)}
            rho = np.abs(g[1.0] + g[-1.0] - 2 * g[0.0]) / np.maximum(
                np.abs(g[1.0] - g[-1.0]), 1e-12)
            clear_edge &= rho < MAX_NONLINEARITY
            clear_same &= rho < MAX_NONLINEARITY
        # Shadow: no validity filter (its deciding quantity is per occluder), hence the
        # looser bounds (measured at first order: 0.026 missed, 0.017 false alarms).
        metrics(f"light {name}", order, predicted, edge, clear_edge, clear_same,
                0.05 if name == "shadow" else MAX_MISS, 0.03 if name == "shadow" else MAX_FALSE)



# ---- Continuations leave their primitive ----
def cornell_spheres() -> Scene:
    """scenes/cornell.yaml's room and spheres (diffuse, mirror, glass; objects 6, 7, 8)."""
    s = Scene()
    for corner, e1, e2 in [((-1, 0, -1.5), (0, 0, 3), (2, 0, 0)),
                           ((-1, 3, -1.5), (2, 0, 0), (0, 0, 3)),
                           ((-1, 0, -1.5), (2, 0, 0), (0, 3, 0)),
                           ((-1, 0, 1.5), (0, 3, 0), (2, 0, 0)),
                           ((-1, 0, -1.5), (0, 3, 0), (0, 0, 3)),
                           ((1, 0, -1.5), (0, 0, 3), (0, 3, 0))]:
        s.quad(corner, e1, e2, len(s.prims), MAT_DIFFUSE)
    s.sphere((-0.5, 0.38, -0.95), 0.38, 6, MAT_DIFFUSE)
    s.sphere((0.45, 0.38, -1.0), 0.38, 7, MAT_MIRROR)
    s.sphere((0.2, 0.38, -0.45), 0.38, 8, MAT_GLASS)
    return s.finish()


def run_continuation(ctx, queue, order, scene, cam, px, py, hops, refract_bits):
    n = len(px)
    inp = np.stack([px, py], 1).astype(np.float32)
    out_i, buf_i = empty(ctx, (n, 10), np.int32)
    out_t, buf_t = empty(ctx, (n, 9), np.float32)
    launch(probe(ctx, order).Probe_Continuation, queue, n, to_device(ctx, scene.nodes),
        to_device(ctx, scene.leaf_prims), to_device(ctx, cam), to_device(ctx, inp),
        np.int32(hops), np.uint32(refract_bits), np.float32(IOR), buf_i, buf_t,
        np.int32(n))
    return read(queue, out_i, buf_i), read(queue, out_t, buf_t)


@pytest.mark.parametrize("order", ORDERS)
def test_continuation_lanes_do_not_hit_the_primitive_they_leave(ctx, queue, order):
    """Only the centre of a continuation starts offset off the surface it leaves; its
    neighbour lanes start from the surface's Taylor expansion at tmin = 0, and where the
    neighbour rays spread wide (the mirror sphere seen through the glass one) they
    re-hit it at t ~ 0: a false disagreement that supersampled ~1,200 of Cornell's
    pixels for nothing. A convex sphere left outwards (reflected off the mirror or the
    glass, refracted out of the glass) is never met again; entering the glass, only its
    far side is (which guards against skipping it too: the near root is not met there)."""
    scene = cornell_spheres()
    w, hgt = 300, 450
    cam = make_camera(w, hgt, np.array([0.0, 1.5, 1.45]), (0.0, 1.2, -1.5), 70)
    ys, xs = np.mgrid[0:hgt, 0:w]
    px, py = xs.ravel() + 0.5, ys.ravel() + 0.5
    mirror, glass = (int(np.flatnonzero(scene.leaf_prims["object"] == o)[0]) for o in (7, 8))
    self_hits = {}
    for left, hops, bits, what in [(mirror, 1, 0, "mirror, reflected"),
                                   (glass, 1, 0, "glass, reflected"),
                                   (glass, 2, 0b11, "glass, refracted out"),
                                   (mirror, 3, 0b011, "glass, glass, mirror")]:
        oi, _ = run_continuation(ctx, queue, order, scene, cam, px, py, hops, bits)
        sel = oi[:, 0] == left
        assert sel.sum() > 100, what
        assert np.all(oi[sel, 1] != left), what  # the centre's robust origin
        self_hits[what] = int(np.any(oi[sel, 2:10] == left, axis=1).sum())
        print(f"\n  {what:<22} order {order}: {sel.sum():6d} pixels, {self_hits[what]} with "
              f"a lane on the sphere left")
    # Entering the glass sphere: every lane meets it again on its far side.
    oi, ot = run_continuation(ctx, queue, order, scene, cam, px, py, 1, 1)
    sel = (oi[:, 0] == glass) & np.all(oi[:, 1:10] == glass, axis=1)
    assert sel.sum() > 1000
    chord = ot[sel, :1]
    assert np.all(chord > 0.05)
    near = np.any(ot[sel, 1:] < 0.5 * chord, axis=1).sum()
    print(f"  glass, refracted in    order {order}: {sel.sum():6d} pixels, {near} with a "
          f"lane short of the far side")
    assert not any(self_hits.values()), self_hits
    assert near == 0
