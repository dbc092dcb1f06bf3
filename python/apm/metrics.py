"""Image metrics for comparing renders: relative MSE, RMSE and mean FLIP.

Reading goes through OpenImageIO, FLIP is NVIDIA's own implementation
(``flip-evaluator``); only the two one-line error formulas are written here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


def read_rgb(path: str | Path) -> np.ndarray:
    """The beauty R, G, B channels of an image as float64 HxWx3 (EXR or PNG)."""
    return read_layer(path, "")


def read_layer(path: str | Path, layer: str) -> np.ndarray:
    """The LAYER.R, LAYER.G, LAYER.B channels of an EXR as float64 HxWx3 (docs/OUTPUTS.md);
    the empty layer is the beauty R, G, B."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise OSError(f"cannot read {path}: {oiio.geterror()}")
    spec = inp.spec()
    pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
    inp.close()
    if pixels is None:
        raise OSError(f"cannot read {path}")
    pixels = np.asarray(pixels, np.float64).reshape(spec.height, spec.width, spec.nchannels)
    names = list(spec.channelnames)
    wanted = [f"{layer}.{c}" if layer else c for c in ("R", "G", "B")]
    try:
        idx = [names.index(c) for c in wanted]
    except ValueError:
        raise OSError(f"{path}: no {', '.join(wanted)} channels") from None
    return pixels[..., idx]


def relative_mse(test: np.ndarray, ref: np.ndarray, eps: float = 0.01) -> float:
    """mean((x - r)^2 / (r^2 + eps)) over pixels and channels."""
    test, ref = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    _check(test, ref)
    return float(np.mean((test - ref) ** 2 / (ref * ref + eps)))


def rmse(test: np.ndarray, ref: np.ndarray) -> float:
    test, ref = np.asarray(test, np.float64), np.asarray(ref, np.float64)
    _check(test, ref)
    return float(np.sqrt(np.mean((test - ref) ** 2)))


def mean_flip(test: np.ndarray, ref: np.ndarray) -> tuple[float, np.ndarray]:
    """HDR-FLIP (linear inputs) mean error and the per-pixel error map."""
    import flip_evaluator as flip

    _check(test, ref)
    ref32 = np.ascontiguousarray(np.maximum(ref, 0), np.float32)
    test32 = np.ascontiguousarray(np.maximum(test, 0), np.float32)
    error_map, mean, _ = flip.evaluate(ref32, test32, "HDR", inputsRGB=False, applyMagma=False)
    return float(mean), np.asarray(error_map)


def _check(a: np.ndarray, b: np.ndarray) -> None:
    if a.shape != b.shape:
        raise ValueError(f"image sizes differ: {a.shape} vs {b.shape}")


@dataclass
class Comparison:
    relative_mse: float
    rmse: float
    flip: float


def compare(test: np.ndarray, ref: np.ndarray) -> Comparison:
    return Comparison(relative_mse(test, ref), rmse(test, ref), mean_flip(test, ref)[0])


def write_difference(path: str | Path, test: np.ndarray, ref: np.ndarray) -> None:
    """The FLIP error map, magma-coloured, as an 8-bit PNG."""
    import flip_evaluator as flip
    import OpenImageIO as oiio

    ref32 = np.ascontiguousarray(np.maximum(ref, 0), np.float32)
    test32 = np.ascontiguousarray(np.maximum(test, 0), np.float32)
    error_map, _, _ = flip.evaluate(ref32, test32, "HDR", inputsRGB=False, applyMagma=True)
    img = np.clip(np.asarray(error_map, np.float32), 0, 1)
    out = oiio.ImageOutput.create(str(path))
    spec = oiio.ImageSpec(img.shape[1], img.shape[0], 3, oiio.UINT8)
    if out is None or not out.open(str(path), spec):
        raise OSError(f"cannot write {path}: {oiio.geterror()}")
    out.write_image(np.ascontiguousarray(img[..., :3]))
    out.close()
