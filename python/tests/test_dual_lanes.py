"""Lanes pruned per stage (kernels_cl/include/apm/dual.h, PARAM_DUAL_VARS): the kernels
whose seeds are the 2 pixel coordinates (eye_trace.cl, final_gather.cl) carry duals
without the third variable: at order 2 a float8 instead of a float16, and predictions
without its terms. Their values must equal the full 3-variable duals' exactly: the same
camera rays, footprints and specular chains through tests/kernels_cl/dual_probe.cl,
built both ways, compared bit for bit (the kept partials and Hessian entries included)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from apm import kernels
from test_dual_common import ORDERS, empty, launch, read, to_device
from test_dual_predict import IOR, MAX_HOPS, cornell_spheres, make_camera, room

VARS = (2, 3)
# Lanes of Dual_Store that involve the third variable: d/ds2, zz, xz, yz.
THIRD = [3, 6, 8, 9]


@functools.lru_cache(maxsize=None)
def _program(ctx, order: int, nvars: int):
    return kernels.build(ctx, "dual_probe.cl",
                         {"PARAM_DUAL_ORDER": order, "PARAM_DUAL_VARS": nvars})


@functools.lru_cache(maxsize=None)
def _scenes():
    w, h = 120, 90
    return [(room(), make_camera(w, h, np.array([0.3, 1.7, 4.0]), (0.0, 0.6, -0.3), 55)),
            (cornell_spheres(),
             make_camera(w, h, np.array([0.0, 1.5, 1.45]), (0.0, 1.2, -1.5), 70))]


def _pixels(cam, seed):
    """Every pixel at a random point inside it: the footprints straddle every edge."""
    c = cam[0]
    w, h = int(c["width"]), int(c["height"])
    rng = np.random.default_rng(seed)
    ys, xs = np.mgrid[0:h, 0:w]
    inp = np.zeros((w * h, 6), np.float32)
    inp[:, 0] = xs.ravel() + rng.uniform(0.05, 0.95, w * h)
    inp[:, 1] = ys.ravel() + rng.uniform(0.05, 0.95, w * h)
    return inp


def _run(ctx, queue, order, nvars, scene, cam, inp, mode):
    prog = _program(ctx, order, nvars)
    n = len(inp)
    nodes, prims = to_device(ctx, scene.nodes), to_device(ctx, scene.leaf_prims)
    dcam, din = to_device(ctx, cam), to_device(ctx, inp)
    xy = to_device(ctx, np.ascontiguousarray(inp[:, :2]))
    out = {}
    d, bd = empty(ctx, (n, 3, 10), np.float32)
    launch(prog.Probe_Camera, queue, n, dcam, xy, bd, np.int32(n))
    out["camera d"] = read(queue, d, bd)
    fi, bfi = empty(ctx, (n, 18), np.int32)
    ft, bft = empty(ctx, (n, 8), np.float32)
    launch(prog.Probe_Footprint, queue, n, nodes, prims, dcam, din, np.int32(mode),
           np.float32(0), bfi, bft, np.int32(n))
    out["footprint prims"], out["footprint t"] = read(queue, fi, bfi), read(queue, ft, bft)
    pi, bpi = empty(ctx, (n, 12), np.int32)
    pf, bpf = empty(ctx, (n, 4, 10), np.float32)
    launch(prog.Probe_Path, queue, n, nodes, prims, to_device(ctx, scene.materials), dcam,
           din, np.int32(mode), np.float32(0), np.int32(MAX_HOPS), np.uint32(0xFF), bpi,
           bpf, np.int32(n))
    out["path bits"], out["path hit"] = read(queue, pi, bpi), read(queue, pf, bpf)
    ci, bci = empty(ctx, (n, 10), np.int32)
    ct, bct = empty(ctx, (n, 9), np.float32)
    launch(prog.Probe_Continuation, queue, n, nodes, prims, dcam, xy, np.int32(2),
           np.uint32(1), np.float32(IOR), bci, bct, np.int32(n))
    out["continuation prims"] = read(queue, ci, bci)
    out["continuation t"] = read(queue, ct, bct)
    return out


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("mode", [1, 2], ids=["corners", "corners+midpoints"])
def test_pruned_lane_duals_equal_full_duals(ctx, queue, order, mode):
    for k, (scene, cam) in enumerate(_scenes()):
        inp = _pixels(cam, 11 * k + mode)
        pruned, full = (_run(ctx, queue, order, v, scene, cam, inp, mode) for v in VARS)
        for name in full:
            np.testing.assert_array_equal(pruned[name], full[name], err_msg=name)
        # The comparison means something: the kept partials (and at order 2 the Hessian
        # entries) vary, and the full duals' third-variable lanes are the zeros pruned.
        hit = full["path hit"][full["path bits"][:, 2] > 0]
        assert np.count_nonzero(hit[..., 1:3]) > hit[..., 1:3].size // 2
        if order == 2:
            assert np.count_nonzero(hit[..., [4, 5, 7]]) > hit[..., [4, 5, 7]].size // 4
        for name in ("camera d", "path hit"):
            assert not np.any(full[name][..., THIRD]), name
        assert np.any(full["footprint prims"][:, 2:6] != full["footprint prims"][:, [0]])
