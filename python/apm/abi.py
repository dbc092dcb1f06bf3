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
