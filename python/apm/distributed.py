"""Progressive passes and frame sweeps on a Dask cluster (docs/SCALING.md).

``render(scene, client, passes=N)`` farms the passes of ``apm-engine render --passes N``
out to the workers of a ``dask.distributed.Client``, each pass with its own seed and
radius from the engine's per-pass-index stream and radius schedule
(engine/render/progressive.h), and reduces them in pass-index order with the engine's
own running mean (``PassMean``): the image is the single-process render's, bit for bit.
``render_frames(scene, client, frames=[...])`` renders one task per frame.

    python -m apm.distributed SCENE (--scheduler tcp://HOST:PORT | --workers W)
                              (--passes N | --time S) -o OUT.exr [...]

The scene and its meshes travel to the workers once, under their content hash.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import signal
import sys
import tempfile
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from apm import _engine
from apm.engine import DICT_ORIGIN, Render, Scene, _yaml_value, load

__all__ = ["SceneBundle", "bundle", "render", "render_frames", "main"]

# Test hook (python/tests/test_distributed.py): the worker process that starts pass
# KILL_PASS kills itself with SIGKILL, once: the file KILL_MARKER records that it did.
KILL_PASS = "APM_DISTRIBUTED_KILL_PASS"
KILL_MARKER = "APM_DISTRIBUTED_KILL_MARKER"


@dataclass(frozen=True)
class SceneBundle:
    """A scene as its workers get it: its file (or dict) and every file the loader read
    for it (meshes, MTL files), by path relative to their common folder, and the hash
    of all of it, which keys it on the cluster and in each worker's cache folder."""

    key: str
    scene: str  # the scene file's relative path in `files`
    files: dict[str, bytes] = field(repr=False)
    overrides: tuple[tuple[str, str], ...] = ()


def bundle(scene: Scene | str | Path | Mapping,
           overrides: Mapping[str, Any] | None = None) -> SceneBundle:
    """The scene (a ``Scene``, a file or a dict, as ``apm.load`` takes it) with the files
    it reads. Raises ``SceneError`` as ``load`` does."""
    extra = [(str(k), _yaml_value(v)) for k, v in (overrides or {}).items()]
    if isinstance(scene, Scene):
        extra = list(scene.overrides.items()) + extra
        scene = DICT_ORIGIN if scene.path == DICT_ORIGIN else scene.path
        if scene == DICT_ORIGIN:
            raise ValueError("apm.distributed: give a dict scene as the dict, not as a "
                             "loaded Scene")
    if isinstance(scene, Mapping):
        text = json.dumps(scene, indent=2)
        read = _engine.scene_files(DICT_ORIGIN, text, extra)
        # Meshes of a dict load relative to the working folder: the scene file sits there.
        scene_path = os.path.join(os.getcwd(), "scene.yaml")
        contents = {scene_path: text.encode()}
    else:
        read = _engine.scene_files(str(scene), None, extra)
        scene_path = os.path.abspath(str(scene))
        contents = {}
    for f in read:
        if f not in contents:
            contents[f] = Path(f).read_bytes()
    contents.setdefault(scene_path, Path(scene_path).read_bytes())
    root = os.path.commonpath([os.path.dirname(p) for p in contents])
    files = {os.path.relpath(p, root): b for p, b in sorted(contents.items())}
    h = hashlib.sha256()
    for name, data in files.items():
        h.update(f"{name}\0{len(data)}\0".encode())
        h.update(data)
    for k, v in extra:
        h.update(f"--set {k}={v}\0".encode())
    return SceneBundle(h.hexdigest(), os.path.relpath(scene_path, root), files,
                       tuple(extra))


# --- on the workers ---------------------------------------------------------------

_loaded: dict[tuple, Any] = {}  # (bundle key, frame overrides) -> _engine.Scene


def _materialize(b: SceneBundle) -> Path:
    """The bundle's files in this machine's cache folder (written once, atomically)."""
    base = Path(tempfile.gettempdir()) / "apm-distributed"
    folder = base / b.key[:32]
    if not folder.is_dir():
        base.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=base, prefix=".tmp-"))
        for name, data in b.files.items():
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_bytes(data)
        try:
            os.replace(tmp, folder)
        except OSError:  # another worker of this machine was first
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
    return folder / b.scene


def _scene_on_worker(b: SceneBundle, frame: tuple = ()) -> Any:
    key = (b.key, frame)
    if key not in _loaded:
        _loaded.clear()  # one scene at a time per worker process
        _loaded[key] = _engine.load_scene(str(_materialize(b)), None,
                                          list(b.overrides) + list(frame))
    return _loaded[key]


def _worker_threads(threads: int | None) -> int:
    if threads:
        return threads
    try:
        from distributed import get_worker

        return get_worker().state.nthreads
    except (ImportError, ValueError):
        return 0


def _kill_hook(index: int) -> None:
    if os.environ.get(KILL_PASS) != str(index):
        return
    try:
        with open(os.environ[KILL_MARKER], "x"):
            pass
    except FileExistsError:
        return
    os.kill(os.getpid(), signal.SIGKILL)


def _pass_task(b: SceneBundle, stops: tuple, index: int, r1: tuple[float, float],
               device: str, threads: int | None) -> tuple[Any, float]:
    """Pass `index` of the progressive render `stops` (its passes and time overrides)."""
    _kill_hook(index)
    t = _time.perf_counter()
    scene = _scene_on_worker(b)
    key = json.dumps([b.key, stops, device])
    native = _engine.render_pass(scene, list(stops), key, index, r1[0], r1[1],
                                 _worker_threads(threads), device)
    return native, _time.perf_counter() - t


def _frame_task(b: SceneBundle, frame: tuple, stops: tuple, device: str,
                threads: int | None) -> Any:
    scene = _scene_on_worker(b, frame)
    return _engine.render(scene, list(stops), _worker_threads(threads), device, None)


# --- on the driver ----------------------------------------------------------------

def _identity(x):
    return x


def _scatter(client, b: SceneBundle):
    """The bundle as a future keyed by its content hash: sent to the scheduler once,
    made on one worker, fetched from there by every task that needs it. Not
    client.scatter: scattered data lost with its worker cannot be made again, and every
    task that needs it would fail; a task's result can."""
    return client.submit(_identity, b, key=f"apm-scene-{b.key}", pure=True)


def _stops(passes: int | None, time: float | None) -> tuple:
    if not passes and time is None:
        raise ValueError("apm.distributed.render: give passes=N or time=S")
    return tuple(_engine.progressive_overrides(passes or 0,
                                               -1.0 if time is None else float(time)))


def _outputs(output: str | Path | Sequence[str | Path] | None) -> list[str]:
    if output is None:
        return []
    if isinstance(output, (str, Path)):
        return [str(output)]
    return [str(o) for o in output]


def render(scene: Scene | str | Path | Mapping, client, passes: int | None = None,
           time: float | None = None, *, overrides: Mapping[str, Any] | None = None,
           output: str | Path | Sequence[str | Path] | None = None,
           checkpoint_every: int = 0, layers: str = "all", retries: int = 2,
           device: str | None = None, threads: int | None = None,
           in_flight: int | None = None,
           resources: Mapping[str, float] | None = None) -> Render:
    """The progressive render ``apm-engine render SCENE --passes N`` (or ``--time S``),
    its passes run on the workers of ``client`` (docs/SCALING.md).

    Pass 1 runs first (its photons set the radius every later pass shrinks from, unless
    ``progressive.radius`` is set); then up to ``in_flight`` passes (default: twice the
    workers' threads) are out at once. Results that arrive early wait, and the mean takes
    them in pass-index order, so the image equals the single-process one bit for bit.
    A failed pass task is retried ``retries`` times (a lost worker's task is rescheduled
    by Dask, up to ``distributed.scheduler.allowed-failures``); a pass that fails for
    good is left out, and the stats' ``distributed`` section lists the passes in the
    image and those missing. With ``output``, the output set is written at the end and,
    every ``checkpoint_every`` passes, rewritten atomically with the mean so far.
    ``threads``: each worker's engine threads (default: the worker's own thread count,
    which also caps PoCL's threads when the worker opens its device). ``device``: the
    OpenCL device each worker opens (``--device``; empty: the worker's ``APM_DEVICE``,
    else its first CPU device). ``resources``: Dask worker resources each pass needs,
    e.g. ``{"GPU": 1}`` for workers started with ``--resources GPU=1``.
    """
    from distributed import as_completed

    start = _time.perf_counter()
    stops = _stops(passes, time)
    b = bundle(scene, overrides)
    settings = _engine.load_scene(*_bundle_load_args(scene, b)).settings_json()
    progressive = json.loads(settings)["progressive"]
    alpha = float(progressive["alpha"])
    total = passes if passes else None
    images = _outputs(output)
    dev = device or ""
    if dev:
        _engine.check_device_spec(dev)
    future_b = _scatter(client, b)
    run = hashlib.sha256(f"{b.key}{stops}{dev}{_time.time_ns()}".encode()).hexdigest()[:12]

    def submit(index: int, r1: tuple[float, float], attempt: int = 0):
        return client.submit(_pass_task, future_b, stops, index, r1, dev, threads,
                             key=f"apm-pass-{run}-{index}-{attempt}", retries=retries,
                             pure=False, resources=resources)

    mean = _engine.PassMean(alpha)
    arrived: list[int] = []
    missing: list[int] = []
    workers: dict[int, str] = {}

    first = submit(1, (0.0, 0.0))
    try:
        p1, s1 = first.result()
    except Exception as e:  # noqa: BLE001 (whatever the task raised)
        raise RuntimeError(f"apm.distributed: pass 1 failed ({e}); no image") from e
    r1 = (p1.caustic_radius, p1.global_radius)
    mean.add(p1, 1, s1)
    arrived.append(1)

    if in_flight is None:
        in_flight = max(2, 2 * sum(client.nthreads().values()))
    buffered: dict[int, tuple[Any, float] | None] = {}  # None: failed for good
    next_index = 2  # the next pass to submit
    reduce_at = 2  # the next pass the mean takes
    seq = as_completed()
    index_of = {}

    def budget_left() -> bool:
        return time is None or _time.perf_counter() - start < time

    def fill() -> None:
        nonlocal next_index
        while (len(index_of) < in_flight and (total is None or next_index <= total)
               and budget_left()):
            f = submit(next_index, r1)
            index_of[f.key] = next_index
            seq.add(f)
            next_index += 1

    def checkpoint() -> None:
        if images and checkpoint_every > 0 and mean.passes % checkpoint_every == 0:
            _stamp(mean, arrived, missing, workers, client, start)
            _engine_write(mean.mean(), images, layers)

    checkpoint()
    fill()
    resubmitted: dict[int, int] = {}
    for f in seq:
        index = index_of.pop(f.key)
        got = None
        try:
            if f.status == "error":  # it failed for good (after its retries)
                raise LookupError
            got = f.result()
        except LookupError:
            pass
        except Exception:  # noqa: BLE001 (cancelled: its result was lost with a worker)
            if resubmitted.get(index, 0) < retries:
                resubmitted[index] = resubmitted.get(index, 0) + 1
                again = submit(index, r1, resubmitted[index])
                index_of[again.key] = index
                seq.add(again)
                f.release()
                continue
        buffered[index] = got
        f.release()
        while reduce_at in buffered:
            got = buffered.pop(reduce_at)
            if got is None:
                missing.append(reduce_at)
            else:
                mean.add(got[0], reduce_at, got[1])
                arrived.append(reduce_at)
                checkpoint()
            reduce_at += 1
        fill()
    # As the engine's: "time" when the budget stopped it before its passes.
    stopped_by = "time" if time is not None and (total is None or next_index <= total) \
        else "passes"
    _stamp(mean, arrived, missing, workers, client, start)
    result = Render(mean.finish(stopped_by))
    if images:
        result.write(*images, layers=layers)
    return result


def _bundle_load_args(scene, b: SceneBundle) -> tuple:
    if isinstance(scene, Mapping):
        return DICT_ORIGIN, json.dumps(scene, indent=2), list(b.overrides)
    path = scene.path if isinstance(scene, Scene) else str(scene)
    return path, None, list(b.overrides)


def _stamp(mean, arrived, missing, workers, client, start) -> None:
    mean.merge_stats(json.dumps({
        "distributed": {"workers": len(client.nthreads()),
                        "passes": len(arrived),
                        "pass_indices": arrived,
                        "missing_passes": missing},
        "time_s": {"total": _time.perf_counter() - start}}))


def _engine_write(native, images: list[str], layers: str) -> None:
    Render(native).write(*images, layers=layers)


def frame_outputs(output: str, count: int) -> list[str]:
    """The output names of `count` frames: `output` with `{frame}` formatted (e.g.
    out/sweep/f{frame:03d}.exr), else `_NNNN` before the extension."""
    if "{frame" in output:
        return [output.format(frame=i) for i in range(count)]
    stem, ext = os.path.splitext(output)
    return [f"{stem}_{i:04d}{ext}" for i in range(count)]


def render_frames(scene: Scene | str | Path | Mapping, client,
                  frames: Sequence[Mapping[str, Any]], *, passes: int | None = None,
                  time: float | None = None, overrides: Mapping[str, Any] | None = None,
                  output: str | None = None, layers: str = "all", retries: int = 2,
                  device: str | None = None, threads: int | None = None,
                  resources: Mapping[str, float] | None = None) -> list[Render]:
    """A sweep or an animation: one task per frame, each the render of the scene with that
    frame's overrides on top (``--set`` by dotted path, ``{"seed": 3}``,
    ``{"camera.position": [0, 1, 3]}``), as ``apm.render`` gives it. ``passes``/``time``
    make each frame progressive. A failed task is retried ``retries`` times; a frame
    that fails for good raises. With ``output``, frame i is written as
    ``frame_outputs(output, len(frames))[i]``. The scene's files travel once."""
    b = bundle(scene, overrides)
    stops = tuple(_engine.progressive_overrides(passes or 0,
                                                -1.0 if time is None else float(time)))
    dev = device or ""
    if dev:
        _engine.check_device_spec(dev)
    frame_sets = [tuple((str(k), _yaml_value(v)) for k, v in f.items()) for f in frames]
    for fs in frame_sets:  # a bad override fails here, before any task
        _engine.load_scene(*_bundle_load_args(scene, b)[:2], list(b.overrides) + list(fs))
    future_b = _scatter(client, b)
    futures = [client.submit(_frame_task, future_b, fs, stops, dev, threads,
                             retries=retries, pure=False, resources=resources)
               for fs in frame_sets]
    results = [Render(n) for n in client.gather(futures)]
    if output:
        for r, name in zip(results, frame_outputs(output, len(results))):
            r.write(name, layers=layers)
    return results


# --- command line -----------------------------------------------------------------

def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m apm.distributed",
        description="A progressive render's passes on a Dask cluster (docs/SCALING.md).")
    ap.add_argument("scene")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="a running scheduler, tcp://HOST:PORT "
                       "(or tls://...; Dask's configuration sets the security)")
    where.add_argument("--workers", type=int, default=2,
                       help="without --scheduler: a LocalCluster of this many "
                       "single-threaded worker processes (default 2)")
    budget = ap.add_mutually_exclusive_group(required=True)
    budget.add_argument("--passes", type=int)
    budget.add_argument("--time", type=float)
    ap.add_argument("-o", "--output", action="append", required=True,
                    help="an output image (.exr, .png, .jpg); repeatable")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--checkpoint-every", type=int, default=0, metavar="K")
    ap.add_argument("--layers", default="all")
    ap.add_argument("--retries", type=int, default=2)
    ap.add_argument("--device", default=None)
    a = ap.parse_args(argv)
    overrides = {}
    for s in a.set:
        k, sep, v = s.partition("=")
        if not sep:
            print(f"error: --set {s}: expected KEY=VALUE", file=sys.stderr)
            return 2
        overrides[k] = v
    from distributed import Client, LocalCluster

    from apm.errors import SceneError

    try:
        if a.scheduler:
            client, cluster = Client(a.scheduler), None
        else:
            # Worker processes on 127.0.0.1 only (docs/SCALING.md, "Scheduler security").
            cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1,
                                   processes=True, host="127.0.0.1",
                                   dashboard_address=None)
            client = Client(cluster)
        with client:
            r = render(a.scene, client, passes=a.passes, time=a.time,
                       overrides=overrides, output=a.output,
                       checkpoint_every=a.checkpoint_every, layers=a.layers,
                       retries=a.retries, device=a.device)
        if cluster is not None:
            cluster.close()
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except (OSError, RuntimeError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    d = r.stats["distributed"]
    print(f"{d['passes']} passes on {d['workers']} workers in "
          f"{r.stats['time_s']['total']:.1f} s -> {', '.join(a.output)}"
          + (f"; missing passes {d['missing_passes']}" if d["missing_passes"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
