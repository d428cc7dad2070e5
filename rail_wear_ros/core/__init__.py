"""Pure computational core: geometry, contact mechanics, vehicle dynamics, stability, wear, design.

Modules here import numpy/scipy (and optionally numba) only -- never rclpy, never file formats.
A test (test/test_architecture.py) enforces it.

Numba cache guard. Kernels are compiled with ``cache=True``; numba checks a cached function against
its OWN source file only, so a cached ``kernel.rhs`` survives an edit of ``wheel_rail.wheelset_contact``
that it calls -- and runs the old code silently (measured: right-hand sides off by up to 1e-2
relative in a working tree). Unless ``NUMBA_CACHE_DIR`` is set by the user, the cache therefore goes
to ``core/__pycache__/numba-<hash of every core source file>``: any edit of the core starts a fresh
cache.
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def source_hash(root: Path) -> str:
    """SHA-1 (12 hex digits) of the relative paths and contents of every .py file below ``root``."""
    h = hashlib.sha1()
    for p in sorted(Path(root).rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def _guard_numba_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return                                   # the user's choice
    here = Path(__file__).resolve().parent
    path = str(here / "__pycache__" / f"numba-{source_hash(here)}")
    if "numba" in sys.modules:                   # numba already configured: set it directly
        import numba
        if not numba.config.CACHE_DIR:
            numba.config.CACHE_DIR = path
    else:
        os.environ["NUMBA_CACHE_DIR"] = path


_guard_numba_cache()
