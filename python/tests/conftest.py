import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

# A fresh kernel cache per run: stale PoCL/pyopencl caches must not hide a change.
os.environ.setdefault("PYOPENCL_NO_CACHE", "1")


@pytest.fixture(scope="session")
def ctx():
    import pyopencl as cl

    platforms = cl.get_platforms()
    devices = [d for p in platforms for d in p.get_devices(cl.device_type.CPU)]
    if not devices:
        devices = [d for p in platforms for d in p.get_devices()]
    return cl.Context([devices[0]])


@pytest.fixture(scope="session")
def queue(ctx):
    import pyopencl as cl

    return cl.CommandQueue(ctx)
