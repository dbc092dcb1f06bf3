"""What identifies an engine build, for caches of its renders (the benchmarks'
references): its version and the bytes of the binary that renders."""

from __future__ import annotations

import hashlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def engine_identity(binary: Path, version: str) -> str:
    """The engine's version and a hash of the binary that renders, with its embedded
    kernels (the version string alone stays the same across code changes)."""
    h = hashlib.sha256(version.encode())
    h.update(binary.read_bytes())
    for f in sorted((ROOT / "kernels_cl").rglob("*")):
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()
