"""NumPy dtypes mirroring kernels_cl/include/apm/abi.h, for the pyopencl tests.

Their sizes are checked against the device compiler's by python/tests/test_abi.py.
"""

import numpy as np

f3 = ("<f4", (3,))

PRIM_SPHERE, PRIM_TRIANGLE, PRIM_QUAD = 0, 1, 2

Prim = np.dtype(
    [("p0", f3), ("type", "<i4"), ("e1", f3), ("material", "<i4"),
     ("e2", f3), ("object", "<i4"), ("n", f3), ("pad", "<i4")]
)
BvhNode = np.dtype(
    [("bmin", f3), ("offset", "<i4"), ("bmax", f3), ("count", "<i4")]
)


def single_leaf_bvh(prims: np.ndarray) -> np.ndarray:
    """A one-node BVH holding every primitive: isolates the primitive tests."""
    node = np.zeros(1, BvhNode)
    lo = np.full(3, np.inf, np.float32)
    hi = np.full(3, -np.inf, np.float32)
    for p in prims:
        if p["type"] == PRIM_SPHERE:
            r = p["e1"][0]
            lo, hi = np.minimum(lo, p["p0"] - r), np.maximum(hi, p["p0"] + r)
        else:
            pts = [p["p0"], p["p0"] + p["e1"], p["p0"] + p["e2"], p["p0"] + p["e1"] + p["e2"]]
            lo, hi = np.minimum(lo, np.min(pts, 0)), np.maximum(hi, np.max(pts, 0))
    node["bmin"], node["bmax"] = lo - 1e-3, hi + 1e-3
    node["offset"], node["count"] = 0, len(prims)
    return node


# ---- Added for the dual-number tests (python/tests/test_dual_*.py) ----
MAT_DIFFUSE, MAT_MIRROR, MAT_DIELECTRIC, MAT_PHONG, MAT_EMITTER = 0, 1, 2, 3, 4
LIGHT_AREA, LIGHT_POINT = 0, 1

Material = np.dtype(
    [("color0", f3), ("type", "<i4"), ("color1", f3), ("ior", "<f4"),
     ("exponent", "<f4"), ("light", "<i4"), ("pad0", "<i4"), ("pad1", "<i4")]
)
Light = np.dtype(
    [("p0", f3), ("type", "<i4"), ("e1", f3), ("prim", "<i4"), ("e2", f3), ("area", "<f4"),
     ("n", f3), ("power_lum", "<f4"), ("radiance", f3), ("pad", "<i4")]
)
Camera = np.dtype(
    [("origin", f3), ("width", "<i4"), ("forward", f3), ("height", "<i4"),
     ("right", f3), ("pad0", "<i4"), ("up", f3), ("pad1", "<i4")]
)


def prim_bounds(p) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds of one primitive (as engine/accel's prim_bounds)."""
    if p["type"] == PRIM_SPHERE:
        r = p["e1"][0]
        return p["p0"] - r, p["p0"] + r
    pts = [p["p0"], p["p0"] + p["e1"], p["p0"] + p["e2"]]
    if p["type"] == PRIM_QUAD:
        pts.append(p["p0"] + p["e1"] + p["e2"])
    return np.min(pts, 0), np.max(pts, 0)


def build_bvh(prims: np.ndarray, leaf_size: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A median-split BVH in bvh.h's flattened layout (depth first, left child next,
    inner offset = right child, count = -(axis + 1)), for test scenes with several
    nodes. Returns (nodes, prims in leaf order)."""
    bounds = [prim_bounds(p) for p in prims]
    nodes: list[np.ndarray] = []
    order: list[int] = []

    def build(idx: list[int]) -> int:
        lo = np.min([bounds[i][0] for i in idx], 0)
        hi = np.max([bounds[i][1] for i in idx], 0)
        me = len(nodes)
        node = np.zeros((), BvhNode)
        node["bmin"], node["bmax"] = lo - 1e-5, hi + 1e-5
        nodes.append(node)
        if len(idx) <= leaf_size:
            node["offset"], node["count"] = len(order), len(idx)
            order.extend(idx)
            return me
        centres = np.array([(bounds[i][0] + bounds[i][1]) / 2 for i in idx])
        axis = int(np.argmax(centres.max(0) - centres.min(0)))
        sorted_idx = [idx[k] for k in np.argsort(centres[:, axis], kind="stable")]
        half = len(idx) // 2
        build(sorted_idx[:half])
        node["offset"] = build(sorted_idx[half:])
        node["count"] = -(axis + 1)
        return me

    build(list(range(len(prims))))
    return np.array(nodes, BvhNode), prims[np.array(order)]
