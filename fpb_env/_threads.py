"""Thread settings: single-threaded BLAS for small models, and how OpenMP workers wait.

The matrices here are small (tens of DOFs). Multithreaded OpenBLAS starts threads for every
call, which costs more than the arithmetic and, on a loaded machine, milliseconds per call.
``single_blas`` limits BLAS to one thread for the duration of a call (threadpoolctl); the
previous limits are restored afterwards, so nothing global changes for the caller.

``openmp_wait_defaults`` sets how numba's OpenMP workers wait between parallel regions (the
vector env runs one region per vector step), unless the user has set it: they spin for
``GOMP_SPINCOUNT = 20000`` polls (tens of microseconds, about the Python work between two
steps), then sleep (``OMP_WAIT_POLICY=PASSIVE``). Measured on the 2-core project machine at
N = 256 (``make_vec`` step): 202 us quiet and 450 us beside two CPU hogs, against 228 / 340-640
us for sleeping at once and 198 / 8000 us for spinning without end (``ACTIVE``).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])
_controller = None


def _ctl():
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller


def single_blas(func: F) -> F:
    """Run ``func`` with BLAS limited to one thread (re-entrant: nested calls add no cost)."""
    depth = [0]

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if depth[0]:
            return func(*args, **kwargs)
        depth[0] += 1
        try:
            with _ctl().limit(limits=1, user_api="blas"):
                return func(*args, **kwargs)
        finally:
            depth[0] -= 1

    return wrapper  # type: ignore[return-value]


def openmp_wait_defaults() -> None:
    """Bounded spinning, then sleep, for OpenMP workers, unless ``OMP_WAIT_POLICY`` or
    ``GOMP_SPINCOUNT`` is set already (see the module doc). It takes effect only before
    numba's first parallel launch in the process."""
    if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
        os.environ["GOMP_SPINCOUNT"] = "20000"
