"""Python side of apm-engine: the engine in-process (docs/PYTHON.md), kernel sources for
the pyopencl tests, and tools.

``apm.load``, ``apm.render`` and ``apm.compare`` are the API; they are imported on
first use, so that the kernel tools (``python -m apm.kernels``, run by the build before
the compiled module exists) need only this folder.
"""

import pkgutil

# The compiled module apm._engine may sit in another folder named apm on sys.path: the
# dev build's build/python/apm (the .pth of scripts/setup.sh lists both).
__path__ = pkgutil.extend_path(__path__, __name__)

_API = {"load", "render", "compare", "Scene", "Render"}


def __getattr__(name):
    if name == "SceneError":
        from apm.errors import SceneError

        return SceneError
    if name in _API:
        from apm import engine

        return getattr(engine, name)
    raise AttributeError(f"module 'apm' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API) + ["SceneError"])
