"""Resource limits: a run whose buffers would exceed a memory budget is refused before allocating.

Every front end that sizes buffers from a time step and a duration (``simulate``, ``Stepper``,
``BatchStepper``, the envs) calls :func:`check_buffers` first, so that ``dt=1e-9`` or a
century-long record ends in a ``ValueError`` that names dt, the duration and the memory it would
need, not in the operating system's out-of-memory killer.

The budget is ``DEFAULT_MAX_BYTES`` (4 GiB), or the environment variable ``FPB_ENV_MAX_BYTES``
(bytes; suffixes ``K``, ``M``, ``G`` accepted, e.g. ``FPB_ENV_MAX_BYTES=16G``) when set.
"""

from __future__ import annotations

import math
import os

from ..model._validate import show as _show

DEFAULT_MAX_BYTES = 4 * 2**30  # [bytes]
ENV_VAR = "FPB_ENV_MAX_BYTES"
_SUFFIX = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def max_bytes() -> int:
    """The memory budget of one run's buffers [bytes]: ``FPB_ENV_MAX_BYTES`` or the default."""
    raw = os.environ.get(ENV_VAR, "").strip()
    if not raw:
        return DEFAULT_MAX_BYTES
    mult = _SUFFIX.get(raw[-1].upper(), 1)
    num = raw[:-1] if raw[-1].upper() in _SUFFIX else raw
    try:
        value = float(num) * mult
    except ValueError:
        raise ValueError(f"{ENV_VAR} must be a number of bytes (e.g. 16G), got {_show(raw)}") from None
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{ENV_VAR} must be a positive number of bytes, got {_show(raw)}")
    return int(value)


def format_bytes(n: float) -> str:
    """``n`` bytes in a readable unit (``'1.5 GiB'``)."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_buffers(n_steps: int | float, bytes_per_step: int | float, *, dt: float, duration: float,
                  what: str = "this run") -> None:  # fmt: skip
    """Refuse a run whose buffers, ``n_steps * bytes_per_step``, would exceed :func:`max_bytes`.

    Parameters
    ----------
    n_steps : int or float
        Rows of the time-first buffers (steps, or steps times bridges) [-].
    bytes_per_step : int or float
        Bytes one row takes over all buffers [bytes].
    dt : float
        The time step, quoted in the message [s].
    duration : float
        The duration, quoted in the message [s].
    what : str
        What is being sized, for the message.

    Raises
    ------
    ValueError
        If the buffers would exceed the budget; the message names dt, the duration, the memory
        needed and how to raise the limit.
    """
    need = float(n_steps) * float(bytes_per_step)
    limit = max_bytes()
    if not need <= limit:  # also refuses a NaN size
        raise ValueError(
            f"{what}: dt = {_show(dt)} s over a duration of {_show(duration)} s is {float(n_steps):.4g} steps, "
            f"whose buffers would need {format_bytes(need)}, over the limit of {format_bytes(limit)}; "
            f"use a longer dt or a shorter duration, or raise the limit with {ENV_VAR} (e.g. "
            f"{ENV_VAR}=16G)"
        )


def check_bytes(need: int | float, what: str, how: str = "") -> None:
    """Refuse an allocation of ``need`` bytes over :func:`max_bytes` (``ValueError`` naming
    ``what``, the estimated bytes and the budget; ``how`` says what to lower)."""
    limit = max_bytes()
    if not float(need) <= limit:  # also refuses a NaN size
        raise ValueError(
            f"{what} would need about {format_bytes(float(need))}, over the limit of {format_bytes(limit)}; "
            + (f"{how}, " if how else "")
            + f"or raise the limit with {ENV_VAR} (e.g. {ENV_VAR}=16G)"
        )
