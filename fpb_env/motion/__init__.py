"""Ground motions: the record container, record files, synthetic motions, suites, response spectra,
record pairs (two horizontal components) and their rotation-independent spectra.

Accelerations in m/s^2 inside; g only at I/O (``pga_g``).

The pair names below are imported on first use (PEP 562), so ``import fpb_env`` does not load
scipy.signal for them.
"""

from __future__ import annotations

import importlib

#: public name -> the module that defines it
_LAZY = {
    "GroundMotionPair": ".pairs",
    "RotDSpectrum": ".rotd",
    "geomean_spectrum": ".rotd",
    "rotd_spectrum": ".rotd",
    "load_pair": ".pair_loading",
    "load_pairs": ".pair_loading",
    "load_fema_p695_pairs": ".pair_loading",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
