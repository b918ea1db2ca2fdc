"""Single-threaded BLAS around the set-up and post-processing of small models.

The matrices here are small (tens of DOFs). Multithreaded OpenBLAS starts threads for every
call, which costs more than the arithmetic and, on a loaded machine, milliseconds per call.
``single_blas`` limits BLAS to one thread for the duration of a call (threadpoolctl); the
previous limits are restored afterwards, so nothing global changes for the caller.
"""

from __future__ import annotations

import functools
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
