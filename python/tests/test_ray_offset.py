"""Robust ray origins (kernels_cl/include/apm/ray_offset.h), run through
tests/kernels_cl/ray_offset_probe.cl: rays hit spheres, quads and triangles whose size and
distance from the origin range over 1e-3..1e7; at each hit the probe offsets the hit
point to the side of a random spawn direction (grazing ones included) and traces the
spawned ray against the same primitive. In float64, against the exact surface of the
stored float32 primitive:

- the offset origin is strictly on the spawn direction's side of the surface;
- the spawned ray does not hit the primitive again at t ~ 0 (a plane never again; a
  sphere only at its far side, when it enters);
- the offset is tiny next to the hit's magnitude and the primitive's size."""

import numpy as np
import pyopencl as cl
import pytest

from apm import abi, kernels

N = 20000


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_dirs(rng, n):
    return unit(rng.normal(size=(n, 3)))


def scene(rng, kind):
    """N primitives of the kind, one per ray; the exact surface point each ray aims at
    and its float64 normal there."""
    size = 10.0 ** rng.uniform(-3, 7, N)
    # At most 1e3 sizes from the origin (so that the primitive spans many floats) and
    # within the validated coordinate bound.
    dist = np.minimum(size * 10.0 ** rng.uniform(-3, 3, N), 1e7)
    centre = random_dirs(rng, N) * dist[:, None]
    prims = np.zeros(N, abi.Prim)
    prims["type"] = kind
    if kind == abi.PRIM_SPHERE:
        r = size.astype(np.float32)
        prims["p0"] = centre
        prims["e1"][:, 0], prims["e1"][:, 1] = r, r * r
        nrm = random_dirs(rng, N)
        target = prims["p0"].astype(np.float64) + nrm * r[:, None].astype(np.float64)
        return prims, target, nrm
    e1 = random_dirs(rng, N)
    # e2 at 30..150 degrees from e1: no slivers (ray_offset.h's bound assumes none).
    perp = unit(np.cross(e1, random_dirs(rng, N)))
    phi = rng.uniform(np.pi / 6, 5 * np.pi / 6, N)[:, None]
    e2 = np.cos(phi) * e1 + np.sin(phi) * perp
    aspect = 10.0 ** rng.uniform(-0.5, 0.5, N)[:, None]
    prims["p0"] = centre
    prims["e1"] = e1 * size[:, None]
    prims["e2"] = e2 * (size[:, None] * aspect)
    p0, f1, f2 = (prims[k].astype(np.float64) for k in ("p0", "e1", "e2"))
    nrm = unit(np.cross(f1, f2))
    prims["n"] = nrm
    uv = rng.uniform(0.01, 0.99, (N, 2))
    if kind == abi.PRIM_TRIANGLE:
        flip = uv.sum(axis=1) > 1
        uv[flip] = 1 - uv[flip]
    target = p0 + uv[:, :1] * f1 + uv[:, 1:] * f2
    return prims, target, nrm


def rays(rng, target, nrm, size, both_sides):
    """Rays from outside (a sphere) or either side (a plane) towards the targets, and the
    spawn directions: either side of the surface, from grazing (cos 1e-4) to normal."""
    side = np.where(rng.uniform(size=N) < 0.5, 1.0, -1.0)[:, None]
    cos = 10.0 ** rng.uniform(-4, 0, N)[:, None]
    tangent = unit(np.cross(nrm, random_dirs(rng, N)))
    w = unit(side * cos * nrm + np.sqrt(1 - cos * cos) * tangent)
    incoming = unit(nrm + rng.uniform(0.2, 1.0, (N, 1)) * random_dirs(rng, N))
    from_side = np.where(both_sides & (rng.uniform(size=N) < 0.5), -1.0, 1.0)[:, None]
    o = target + incoming * from_side * (size * 10.0 ** rng.uniform(0, 2, N))[:, None]
    return o, unit(target - o), w


def run_probe(ctx, queue, prims, o, d, w):
    program = kernels.build(ctx, "ray_offset_probe.cl")
    data = np.concatenate([o, d, w], axis=1).astype(np.float32)
    mf = cl.mem_flags
    buf = lambda a: cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a)
    out = np.empty((N, 12), np.float32)
    out_buf = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    program.Probe_Spawn(queue, (N,), None, buf(prims), buf(data), out_buf, np.int32(N))
    cl.enqueue_copy(queue, out, out_buf)
    return out, data[:, 6:9].astype(np.float64)


def signed_distance(prims, kind, x):
    """Of points x to the exact surfaces of the float32 primitives: > 0 on the side the
    geometric normal points to. A sphere's radius is e1.x for the reprojection and
    sqrt(e1.y) for the intersection test: the worse of the two."""
    p0 = prims["p0"].astype(np.float64)
    if kind == abi.PRIM_SPHERE:
        dc = np.linalg.norm(x - p0, axis=1)
        r1 = prims["e1"][:, 0].astype(np.float64)
        r2 = np.sqrt(prims["e1"][:, 1].astype(np.float64))
        return np.where(dc > r1, np.minimum(dc - r1, dc - r2), np.maximum(dc - r1, dc - r2))
    n = unit(np.cross(prims["e1"].astype(np.float64), prims["e2"].astype(np.float64)))
    return np.einsum("ij,ij->i", x - p0, n)


@pytest.mark.parametrize("kind", [abi.PRIM_SPHERE, abi.PRIM_QUAD, abi.PRIM_TRIANGLE],
                         ids=["sphere", "quad", "triangle"])
def test_offset_origin_is_robust(ctx, queue, kind):
    rng = np.random.default_rng(7 + kind)
    prims, target, nrm = scene(rng, kind)
    size = prims["e1"][:, 0].astype(np.float64) if kind == abi.PRIM_SPHERE else \
        np.linalg.norm(prims["e1"].astype(np.float64), axis=1)
    o, d, w = rays(rng, target, nrm, size, kind != abi.PRIM_SPHERE)
    out, w32 = run_probe(ctx, queue, prims, o, d, w)
    hit = out[:, 10] > 0
    assert hit.mean() > 0.95, "the probe rays aim at the primitives"
    x, po, t2 = (out[hit, 0:3].astype(np.float64), out[hit, 6:9].astype(np.float64),
                 out[hit, 9].astype(np.float64))
    side = out[hit, 11]
    pr = prims[hit]

    # Strictly on the spawn direction's side of the exact surface.
    dist = signed_distance(pr, kind, po)
    wrong = ~(dist * side > 0)
    assert not wrong.any(), f"{wrong.sum()} of {hit.sum()} origins on the wrong side"

    # No re-hit at t ~ 0: a plane is never hit again; a sphere only when the spawned ray
    # enters it, at its far side (the chord 2 r cos, in float64 from the offset origin).
    if kind == abi.PRIM_SPHERE:
        c = pr["p0"].astype(np.float64)
        ww = w32[hit]
        b = np.einsum("ij,ij->i", po - c, ww)
        cc = np.einsum("ij,ij->i", po - c, po - c) - pr["e1"][:, 0].astype(np.float64) ** 2
        far = -b + np.sqrt(np.maximum(b * b - cc, 0))
        enters = side < 0
        assert not (t2[~enters] >= 0).any(), "an outgoing ray re-hit its sphere"
        assert np.all(t2[enters] > 0.5 * far[enters]), "an entering ray re-hit near 0"
    else:
        assert not (t2 >= 0).any(), f"{(t2 >= 0).sum()} spawned rays re-hit their plane"

    # Tiny next to the hit's magnitude and the primitive's size.
    scale = np.maximum(np.linalg.norm(x, axis=1), size[hit])
    offset = np.linalg.norm(po - x, axis=1)
    assert np.all(offset < 1e-5 * scale), np.max(offset / scale)
