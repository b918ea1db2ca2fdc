"""Argument checks shared by every public entry point: the specs, presets, friction laws, ground
motions, the simulator, the envs and the study specs.

Each check names the argument and quotes the value in its message (numbers as plain Python
values: ``0.015``, not ``np.float64(0.015)``; see :func:`show`). ``ValueError`` for a value of the
right type outside its range; :class:`ArgumentTypeError` (both a ``TypeError`` and a
``ValueError``) for a value of the wrong type: a string, a bool where a number is due, a number
where a bool is due. numpy integers and floats are numbers; Python and numpy bools are not.
"""

from __future__ import annotations

import math
import numbers
import warnings

import numpy as np


class ArgumentTypeError(TypeError, ValueError):
    """A value of the wrong type (a bool or a string where a number is due, ...).

    Both a ``TypeError`` (what it is) and a ``ValueError`` (what callers that turn bad input into
    one ``error:`` line catch), as numpy's ``AxisError`` is both a ``ValueError`` and an
    ``IndexError``.
    """


def show(value) -> str:
    """``value`` as quoted in a message: numpy scalars as the plain Python value they hold (``0.015``,
    not ``np.float64(0.015)``), tuples, lists and dicts element by element, anything else by
    ``repr``."""
    return repr(plain(value))


def plain(value):
    """``value`` with numpy scalars (also inside tuples, lists and dict values) as Python scalars."""
    if isinstance(value, np.generic):
        return value.item()
    if type(value) in (tuple, list):  # not a namedtuple: its fields would be lost
        return type(value)(plain(x) for x in value)
    if type(value) is dict:
        return {k: plain(v) for k, v in value.items()}
    return value


def is_number(value) -> bool:
    """Whether ``value`` is a real number: an int, a float or a numpy integer or float; not a
    bool (``True`` is not a length), not a string."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _type_error(name: str, value, what: str) -> ArgumentTypeError:
    return ArgumentTypeError(f"{name} must be {what}, got {show(value)} ({type(value).__name__})")


def number(name: str, value, *, low: float = -math.inf, low_open: bool = False,
           high: float = math.inf, high_open: bool = False, allow_inf: bool = False) -> float:  # fmt: skip
    """``value`` as a float within ``[low, high]`` (ends open if ``*_open``), finite unless
    ``allow_inf``.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not a real number (bools and strings are refused).
    ValueError
        If it is NaN, infinite (without ``allow_inf``) or out of range.
    """
    if not is_number(value):
        raise _type_error(name, value, "a real number")
    x = float(value)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{name} must be a finite number{' or inf' if allow_inf else ''}, got {show(value)}")
    if x < low or (low_open and x == low) or x > high or (high_open and x == high):
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        raise ValueError(f"{name} must be in {lo}{show(low)}, {show(high)}{hi}, got {show(value)}")
    return x


def positive(name: str, value, *, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``)."""
    x = number(name, value, allow_inf=allow_inf)
    if x <= 0.0:
        raise ValueError(f"{name} must be positive{'' if allow_inf else ' and finite'}, got {show(value)}")
    return x


def non_negative(name: str, value, *, strict: bool = False, allow_inf: bool = False) -> float:
    """``value`` as a float >= 0 (> 0 if ``strict``), finite unless ``allow_inf``."""
    x = number(name, value, allow_inf=allow_inf)
    if x < 0.0 or (strict and x == 0.0):
        need = "positive" if strict else "non-negative"
        raise ValueError(f"{name} must be {need}{'' if allow_inf else ' and finite'}, got {show(value)}")
    return x


def number_pair(name: str, value, *, low: float = 0.0) -> tuple[float, float]:
    """``value`` as a pair ``(a, b)`` of finite numbers with ``low <= a <= b``; each entry is
    checked as :func:`number` (a bool or a string in it is refused by name: ``name[1]``)."""
    if isinstance(value, str | bytes | dict) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{name} must be a pair (low, high), got {show(value)}")
    a, b = (number(f"{name}[{i}]", x) for i, x in enumerate(value))
    if a < low or b < a:
        raise ValueError(f"{name} must be finite with {show(low)} <= low <= high, got {show(value)}")
    return a, b


def integer(name: str, value, *, low: int = 1) -> int:
    """``value`` as an int >= ``low`` (bools refused)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise _type_error(name, value, "an integer")
    if int(value) < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {show(value)}")
    return int(value)


def boolean(name: str, value) -> bool:
    """``value`` if it is a bool (or numpy bool): a truthy string such as ``"no"`` is refused."""
    if not isinstance(value, bool | np.bool_):
        raise _type_error(name, value, "a bool (True or False)")
    return bool(value)


def choice(name: str, value, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {show(value)}")
    return value


def text(name: str, value) -> str:
    """``value`` if it is a string."""
    if not isinstance(value, str):
        raise _type_error(name, value, "a string")
    return value


def warn_outside(name: str, value: float, low: float, high: float, unit: str, why: str = "") -> None:
    """Warn (``UserWarning``) if ``value`` lies outside the plausible range ``[low, high]``."""
    if not low <= value <= high:
        extra = f"; {why}" if why else ""
        warnings.warn(f"{name} = {show(value)} {unit} is outside the plausible range [{low:g}, {high:g}] {unit}"
                      f"{extra}", UserWarning, stacklevel=4)  # fmt: skip
