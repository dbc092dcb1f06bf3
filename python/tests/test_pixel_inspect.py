"""The viewer's pixel inspection (Eye_Inspect in kernels_cl/eye_trace.cl) reports what the
prediction really computed: per hop, Predict_Path's centre objects and the objects that
Predict_PathHops predicts at each neighbour point, and Eye_Classify's decision.

A probe kernel appended to the expanded eye_trace.cl calls Predict_Path and
Predict_PathHops directly, with the branch pattern that Eye_Inspect reports, for every
pixel of a small scene with a mirror and a glass sphere."""

from __future__ import annotations

import numpy as np
import pyopencl as cl
import pytest

from apm import abi, kernels

W, H = 40, 30
MAX_SPECULAR = 6
PATH_MAX = 8  # APM_PATH_MAX, checked against the kernel below
OFFSETS = 8  # APM_MAX_OFFSETS, likewise

PixelInspect = np.dtype(
    [("points", "<i4"), ("hops", "<i4"), ("disagree", "<u4"), ("refract_bits", "<u4"),
     ("dx", "<f4", (OFFSETS,)), ("dy", "<f4", (OFFSETS,)), ("centre", "<i4", (PATH_MAX,)),
     ("predicted", "<i4", (PATH_MAX, OFFSETS)), ("actual", "<i4", (PATH_MAX, OFFSETS))]
)
EyeParams = abi.EyeParams

# Per pixel: the constants as the kernel sees them, Predict_Path's (disagree, length,
# objects), Predict_PathHops's (disagree, length, objects) and its per-hop objects.
PROBE = r"""
__kernel void Probe_Constants(__global int* out) {
    out[0] = APM_PATH_MAX;
    out[1] = APM_MAX_OFFSETS;
    out[2] = (int)sizeof(PixelInspect);
}

__kernel void Probe_PredictPath(__global const BvhNode* nodes, __global const Prim* prims,
                                __global const Material* materials,
                                __global const Camera* camera, EyeParams params,
                                __global const uint* refract_bits, __global int* out) {
    int pixel = get_global_id(0);
    if (pixel >= camera->width * camera->height) return;
    SceneRef s = {nodes, prims};
    Offsets o = Offsets_Pixel(params.aa_midpoints != 0);
    float2 c = Pixel_Centre(camera, pixel);
    DRay ray = DRay_Camera(camera, c.x, c.y);
    int hops = params.max_specular_depth + 1;
    uint bits = refract_bits[pixel];
    PathPrediction a = Predict_Path(s, materials, ray, &o, hops, bits);
    int8 per_hop[APM_PATH_MAX];
    PathPrediction b = Predict_PathHops(s, materials, ray, &o, hops, bits, per_hop);
    __global int* w = out + pixel * (4 + 2 * APM_PATH_MAX + APM_PATH_MAX * 8);
    w[0] = (int)a.disagree;
    w[1] = a.length;
    w[2] = (int)b.disagree;
    w[3] = b.length;
    for (int h = 0; h < APM_PATH_MAX; ++h) {
        w[4 + h] = h < a.length ? a.objects[h] : -2;
        w[4 + APM_PATH_MAX + h] = h < b.length ? b.objects[h] : -2;
        vstore8(h < b.length ? per_hop[h] : (int8)(-2), 0,
                w + 4 + 2 * APM_PATH_MAX + 8 * h);
    }
}
"""


def quad(corner, e1, e2, obj, mat):
    p = np.zeros((), abi.Prim)
    p["type"], p["p0"], p["e1"], p["e2"] = abi.PRIM_QUAD, corner, e1, e2
    p["object"], p["material"] = obj, mat
    n = np.cross(e1, e2)
    p["n"] = n / np.linalg.norm(n)
    return p


def sphere(c, r, obj, mat):
    p = np.zeros((), abi.Prim)
    p["type"], p["p0"], p["e1"], p["object"], p["material"] = (
        abi.PRIM_SPHERE, c, (r, r * r, 0), obj, mat)
    return p


def scene():
    prims = [
        quad((-3, -1, -3), (0, 0, 6), (6, 0, 0), 0, 0),  # floor, facing up
        quad((-3, -1, -3), (6, 0, 0), (0, 5, 0), 1, 0),  # back wall, facing +z
        sphere((-0.9, -0.2, -0.8), 0.8, 2, 1),  # mirror
        sphere((0.9, -0.3, 0.0), 0.7, 3, 2),  # glass
        quad((1.5, -1, -2.5), (0, 0, 2), (0, 2, 0), 4, 0),  # a wall seen in the glass
    ]
    nodes, leaf_prims = abi.build_bvh(np.array(prims, abi.Prim))
    mats = np.zeros(3, abi.Material)
    mats["type"] = [abi.MAT_DIFFUSE, abi.MAT_MIRROR, abi.MAT_DIELECTRIC]
    mats["color0"] = 0.8
    mats["ior"] = 1.5
    mats["light"] = -1
    cam = np.zeros(1, abi.Camera)
    cam["origin"], cam["forward"] = (0, 0.3, 4), (0, -0.08, -1)
    cam["forward"] /= np.linalg.norm(cam["forward"])
    th = np.tan(np.radians(20))
    cam["right"], cam["up"] = (th * W / H, 0, 0), (0, th, 0)
    cam["width"], cam["height"] = W, H
    return nodes, leaf_prims, mats, cam


@pytest.fixture(scope="module", params=[0, 1], ids=["corners", "midpoints"])
def run(request, ctx, queue):
    midpoints = request.param
    program = cl.Program(ctx, kernels.expand("eye_trace.cl") + PROBE).build(
        options=kernels.base_options())
    mf = cl.mem_flags
    buf = lambda a: cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a)
    nodes, prims, mats, cam = (buf(a) for a in scene())
    params = np.zeros((), EyeParams)
    params["num_pixels"], params["aa_n"] = W * H, 4
    params["max_specular_depth"] = MAX_SPECULAR
    params["aa_midpoints"] = midpoints

    constants = np.zeros(3, np.int32)
    c_buf = cl.Buffer(ctx, mf.WRITE_ONLY, constants.nbytes)
    program.Probe_Constants(queue, (1,), None, c_buf)
    cl.enqueue_copy(queue, constants, c_buf)

    side = np.zeros(W * H, np.int32)
    side_buf = cl.Buffer(ctx, mf.WRITE_ONLY, side.nbytes)
    program.Eye_Classify(queue, (W * H,), None, nodes, prims, mats, cam, params, side_buf)
    cl.enqueue_copy(queue, side, side_buf)

    inspect = np.zeros(W * H, PixelInspect)
    one = np.zeros(1, PixelInspect)
    one_buf = cl.Buffer(ctx, mf.WRITE_ONLY, one.nbytes)
    for pixel in range(W * H):
        program.Eye_Inspect(queue, (1,), None, nodes, prims, mats, cam, params,
                            np.int32(pixel), one_buf)
        cl.enqueue_copy(queue, one, one_buf)
        inspect[pixel] = one[0]

    words = 4 + 2 * PATH_MAX + PATH_MAX * 8
    probe = np.zeros((W * H, words), np.int32)
    probe_buf = cl.Buffer(ctx, mf.WRITE_ONLY, probe.nbytes)
    program.Probe_PredictPath(queue, (W * H,), None, nodes, prims, mats, cam, params,
                              buf(np.ascontiguousarray(inspect["refract_bits"])),
                              probe_buf)
    cl.enqueue_copy(queue, probe, probe_buf)
    return midpoints, constants, side, inspect, probe


def test_the_report_layout_is_the_kernels(run):
    midpoints, constants, _, inspect, _ = run
    # A copy of a constant or of the struct that drifts from abi.h shifts every field.
    assert constants.tolist() == [PATH_MAX, OFFSETS, PixelInspect.itemsize]
    points = 8 if midpoints else 4
    assert (inspect["points"] == points).all()
    square_x = [-0.5, 0.5, 0.5, -0.5, 0.0, 0.5, 0.0, -0.5]
    square_y = [-0.5, -0.5, 0.5, 0.5, -0.5, 0.0, 0.5, 0.0]
    assert (inspect["dx"][:, :points] == square_x[:points]).all()
    assert (inspect["dy"][:, :points] == square_y[:points]).all()


def test_the_report_is_predict_path_per_hop(run):
    _, _, _, inspect, probe = run
    n = PATH_MAX
    disagree, length = probe[:, 0], probe[:, 1]
    objects, per_hop = probe[:, 4:4 + n], probe[:, 4 + 2 * n:].reshape(-1, n, 8)
    # The per-hop output changes nothing of the prediction itself.
    assert (probe[:, 2] == disagree).all()
    assert (probe[:, 3] == length).all()
    assert (probe[:, 4 + n:4 + 2 * n] == objects).all()
    # The inspector reports exactly that prediction.
    assert (inspect["disagree"].astype(np.int64) == disagree.astype(np.uint32)).all()
    assert (inspect["hops"] == length).all()
    assert (inspect["centre"] == objects).all()
    points = inspect["points"][0]
    assert (inspect["predicted"][:, :, :points] == per_hop[:, :, :points]).all()
    # Not vacuous: specular chains, disagreements and agreeing pixels all occur.
    assert (length >= 3).sum() > 10
    assert 20 < (disagree != 0).sum() < len(disagree) - 100
    # Where a point is predicted to agree, its predicted objects are the centre's.
    for p in range(len(inspect)):
        for k in range(points):
            if not (inspect["disagree"][p] >> k) & 1:
                h = inspect["hops"][p]
                assert (inspect["predicted"][p, :h, k] == inspect["centre"][p, :h]).all()


def test_the_report_is_the_aa_decision(run):
    _, _, side, inspect, _ = run
    # The render supersamples exactly the pixels the inspector says disagree.
    assert ((side > 1) == (inspect["disagree"] != 0)).all()
    # The traced neighbours: a hit or a miss at every hop of the centre path they reach,
    # -2 beyond the centre path.
    for p in range(len(inspect)):
        h = inspect["hops"][p]
        assert (inspect["actual"][p, h:] == -2).all()
        assert (inspect["actual"][p, 0, :inspect["points"][p]] >= -1).all()
