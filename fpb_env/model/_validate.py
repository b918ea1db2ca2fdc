"""Argument checks shared by the specs, presets, friction laws and ground motions.

Each check names the argument and quotes the value in its message: ``TypeError`` for a value of
the wrong type (a string, a bool where a number is due, a number where a bool is due),
``ValueError`` for a value of the right type outside its range.
"""

from __future__ import annotations

import math
import numbers
import warnings

import numpy as np


def number(name: str, value, *, low: float = -math.inf, low_open: bool = False,
           high: float = math.inf, high_open: bool = False, allow_inf: bool = False) -> float:  # fmt: skip
    """``value`` as a float within ``[low, high]`` (ends open if ``*_open``), finite unless
    ``allow_inf``.

    Raises
    ------
    TypeError
        If ``value`` is not a real number (bools are refused: ``True`` is not a length).
    ValueError
        If it is NaN, infinite (without ``allow_inf``) or out of range.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{name} must be a finite number{' or inf' if allow_inf else ''}, got {value!r}")
    if x < low or (low_open and x == low) or x > high or (high_open and x == high):
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        raise ValueError(f"{name} must be in {lo}{low!r}, {high!r}{hi}, got {value!r}")
    return x


def positive(name: str, value, *, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``)."""
    x = number(name, value, allow_inf=allow_inf)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive{'' if allow_inf else ' and finite'}, got {value!r}")
    return x


def integer(name: str, value, *, low: int = 1) -> int:
    """``value`` as an int >= ``low`` (bools refused)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if int(value) < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def boolean(name: str, value) -> bool:
    """``value`` if it is a bool (or numpy bool): a truthy string such as ``"no"`` is refused."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be a bool (True or False), got {value!r} ({type(value).__name__})")
    return bool(value)


def choice(name: str, value, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def text(name: str, value) -> str:
    """``value`` if it is a string."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, got {value!r} ({type(value).__name__})")
    return value


def warn_outside(name: str, value: float, low: float, high: float, unit: str, why: str = "") -> None:
    """Warn (``UserWarning``) if ``value`` lies outside the plausible range ``[low, high]``."""
    if not low <= value <= high:
        extra = f"; {why}" if why else ""
        warnings.warn(f"{name} = {value!r} {unit} is outside the plausible range [{low:g}, {high:g}] {unit}"
                      f"{extra}", UserWarning, stacklevel=4)  # fmt: skip
