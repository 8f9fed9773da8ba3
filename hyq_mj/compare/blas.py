"""Small matrix work on one BLAS thread.

Building an engine computes each row's spool transition (a 3x3 matrix exponential) and the fit solves many 9x9
systems. Through a multi-threaded OpenBLAS on a busy machine each of these tiny calls waits for its worker threads:
measured here, 6 ms per 3x3 ``scipy.linalg.expm`` against 14 µs on one thread, which made building a 900-row
engine take seconds. ``one_thread()`` sets every OpenBLAS loaded in the process to one thread for its block and
restores the counts afterwards, as ``threadpoolctl`` does (found through ``/proc/self/maps``; a no-op where that or
the library's entry points are missing).
"""

from __future__ import annotations

import contextlib
import ctypes
import pathlib
from typing import Iterator

_SETTERS = ("openblas_set_num_threads", "openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
            "scipy_openblas_set_num_threads64_")


def _libraries() -> list[tuple[object, object]]:
    """(set, get) entry points of every OpenBLAS mapped into this process."""
    maps = pathlib.Path("/proc/self/maps")
    try:
        lines = maps.read_text().splitlines()
    except OSError:
        return []
    paths = sorted({line.split()[-1] for line in lines if "openblas" in line.lower() and ".so" in line})
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for name in _SETTERS:
            setter = getattr(lib, name, None)
            getter = getattr(lib, name.replace("set_num", "get_num"), None)
            if setter is not None and getter is not None:
                getter.restype = ctypes.c_int
                out.append((setter, getter))
                break
    return out


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """Run the block with every loaded OpenBLAS on one thread."""
    libs = _libraries()
    saved = []
    for setter, getter in libs:
        try:
            saved.append((setter, int(getter())))
            setter(1)
        except (OSError, ValueError, ctypes.ArgumentError):
            continue
    try:
        yield
    finally:
        for setter, count in saved:
            setter(count)
