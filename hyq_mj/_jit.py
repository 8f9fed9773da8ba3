"""Compilation of the hydraulic laws with numba (on first call, cached on disk).

``jit(f)`` compiles ``f`` on first call and caches the machine code on disk. The plain Python function stays
available as ``f.py_func``: the tests run both and compare them. Setting the environment variable
``NUMBA_DISABLE_JIT=1`` runs everything as plain Python (slow, but the same code).
"""

from __future__ import annotations

from typing import Callable, TypeVar

import numba

F = TypeVar("F", bound=Callable)


def jit(function: F) -> F:
    """Compile ``function`` in nopython mode, with an on-disk cache and IEEE-exact arithmetic."""
    return numba.njit(cache=True, fastmath=False, error_model="numpy")(function)
