"""The engine in-process (docs/PYTHON.md): ``load`` a scene, ``render`` it, ``write`` its
output set, ``compare`` images. Rendering goes through the same entry point as
``apm-engine render`` (engine/job/render_job.h), so a render here is the command line's
render, bit for bit, with the same settings.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from apm import _engine, metrics
from apm.errors import SceneError

__all__ = ["Scene", "Render", "SceneError", "load", "render", "compare"]

# The origin of a scene given as a dict, in messages and SceneError.file.
DICT_ORIGIN = "<dict>"


def _yaml_value(value: Any) -> str:
    """An override's value as the command line's --set text: strings as they are, the
    rest as JSON (flow-style YAML: true, 150, [0, 1, 5])."""
    return value if isinstance(value, str) else json.dumps(value)


class Scene:
    """A validated scene (``load``): its file or dict and the overrides applied."""

    def __init__(self, native: _engine.Scene):
        self._native = native

    path = property(lambda self: self._native.path, doc="the file, or '<dict>'")
    width = property(lambda self: self._native.width)
    height = property(lambda self: self._native.height)

    @property
    def overrides(self) -> dict[str, str]:
        return dict(self._native.overrides)

    @property
    def settings(self) -> dict:
        """Every effective setting, as stats.json's "settings" has them."""
        return json.loads(self._native.settings_json())

    def __repr__(self) -> str:
        return f"apm.Scene({self.path!r}, {self.width} x {self.height})"


def load(scene: str | Path | Mapping, overrides: Mapping[str, Any] | None = None) -> Scene:
    """Loads and validates a scene file, or a dict holding what its YAML would hold.

    ``overrides`` are the command line's ``--set`` by dotted path, e.g.
    ``{"image.width": 150, "mode": "conventional"}``. Raises ``SceneError``.
    """
    pairs = [(str(k), _yaml_value(v)) for k, v in (overrides or {}).items()]
    if isinstance(scene, Mapping):
        # JSON is YAML; indented, so that a SceneError's line points into it.
        return Scene(_engine.load_scene(DICT_ORIGIN, json.dumps(scene, indent=2), pairs))
    return Scene(_engine.load_scene(str(scene), None, pairs))


class Render:
    """A finished render. ``image`` and ``layers`` view the engine's frame without a
    copy (read-only); ``stats`` is stats.json's content less what writing adds
    ("outputs", time_s.output)."""

    def __init__(self, native: _engine.Render):
        self._native = native
        self._layers: dict[str, np.ndarray] | None = None
        self._stats: dict | None = None

    @property
    def image(self) -> np.ndarray:
        """The beauty layer, H x W x 3 float32, linear RGB."""
        return self.layers["beauty"]

    @property
    def layers(self) -> dict[str, np.ndarray]:
        """The EXR's layers by name (docs/OUTPUTS.md): H x W x 3 or H x W float32."""
        if self._layers is None:
            self._layers = {name: np.asarray(self._native.layer(name))
                            for name in _engine.layer_names()}
        return self._layers

    @property
    def stats(self) -> dict:
        if self._stats is None:
            self._stats = json.loads(self._native.stats_json())
        return self._stats

    @property
    def interrupted(self) -> bool:
        """A progressive render stopped early: the mean of its complete passes."""
        return self._native.interrupted

    def write(self, path: str | Path, *more: str | Path, layers: str = "all",
              stats: bool = True, dump_photons: bool = False) -> None:
        """Writes the output set ``apm-engine render -o PATH [-o MORE ...]`` writes: each
        image by its extension (.exr with ``layers``, .png, .jpg) and, beside the first,
        PATH.stats.json (and PATH.photons.ply), all or nothing (docs/OUTPUTS.md)."""
        images = [str(p) for p in (path, *more)]
        self._native.write(images, layers, stats, dump_photons)

    def __repr__(self) -> str:
        h, w, _ = self.image.shape
        return f"apm.Render({self.stats.get('mode')}, {w} x {h})"


def render(scene: Scene | str | Path | Mapping, mode: str | None = None,
           seed: int | None = None, passes: int | None = None, time: float | None = None,
           threads: int = 0, device: str | None = None,
           progress: Callable[[float | None, str], Any] | None = None) -> Render:
    """Renders a scene (a ``Scene``, or what ``load`` takes) as ``apm-engine render``
    would with ``--mode``, ``--seed``, ``--passes``, ``--time``, ``--threads`` and
    ``--device``. The GIL is released meanwhile.

    ``progress(fraction, stage)`` is called at the engine's progress points (fraction in
    [0, 1], or None for a stage of unknown length); if it raises, the render stops at
    that point and the exception propagates. Ctrl-C (KeyboardInterrupt) stops it too.
    """
    if not isinstance(scene, Scene):
        scene = load(scene)
    extra = []
    if mode is not None:
        extra.append(("mode", mode))
    if seed is not None:
        extra.append(("seed", str(int(seed))))
    extra += _engine.progressive_overrides(passes or 0, -1.0 if time is None else time)
    if device:
        _engine.check_device_spec(device)
    return Render(_engine.render(scene._native, extra, int(threads), device or "",
                                 progress))


def _image(x: Render | np.ndarray | str | Path) -> np.ndarray:
    if isinstance(x, Render):
        return x.image
    if isinstance(x, (str, Path)):
        return metrics.read_rgb(x)
    return np.asarray(x)


def compare(test: Render | np.ndarray | str | Path,
            reference: Render | np.ndarray | str | Path) -> dict[str, float]:
    """relative_mse (mean((x − r)² / (r² + 0.01))), rmse and mean HDR-FLIP ("flip") of
    ``test`` against ``reference``: renders, H x W x 3 arrays or image files, as
    ``python -m apm.compare --json`` prints them."""
    return asdict(metrics.compare(_image(test), _image(reference)))
