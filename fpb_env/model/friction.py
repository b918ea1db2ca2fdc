"""Friction laws of the sliding interfaces.

Units: velocity [m/s], coefficients [-], rate ``a`` [s/m]. A friction element's capacity is
``multiplier * mu(|v|) * W`` [N], with ``W`` its normal load [N] and ``multiplier`` a per-step
control input (1 for a passive element).

References: the paper's eq. 4 (Coulomb) and eq. 5 (Mokha, Constantinou & Reinhorn 1990):
``mu = mu_max - (mu_max - mu_min) exp(-a |v|)``. At zero velocity ``mu = mu_min``: a stuck element
breaks away when its shear reaches ``mu_min W``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _validate as check
from ._validate import show as _show


def _check_mu(name: str, value: float) -> float:
    mu = check.number(name, value)
    if not (0.0 <= mu < 1.0) or not math.isfinite(mu):
        raise ValueError(f"{name} must be in [0, 1), got {_show(value)}")
    return mu


@dataclass(frozen=True)
class CoulombFriction:
    """Constant friction coefficient (the paper's eq. 4).

    Parameters
    ----------
    mu : float
        Friction coefficient [-], in [0, 1).
    """

    mu: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", _check_mu("mu", self.mu))

    @property
    def mu_max(self) -> float:
        """Coefficient at high velocity [-] (equal to ``mu``)."""
        return self.mu

    @property
    def mu_min(self) -> float:
        """Coefficient at zero velocity [-] (equal to ``mu``)."""
        return self.mu

    @property
    def rate(self) -> float:
        """Rate parameter [s/m] (0: no velocity dependence)."""
        return 0.0

    def coefficient(self, velocity: np.ndarray | float) -> np.ndarray:
        """Friction coefficient at sliding velocity ``velocity`` [m/s]."""
        return np.full_like(np.asarray(velocity, dtype=float), self.mu)


@dataclass(frozen=True)
class MokhaFriction:
    """Velocity-dependent friction of PTFE-steel interfaces (the paper's eq. 5).

    Parameters
    ----------
    mu_max : float
        Coefficient at high sliding velocity [-].
    mu_min : float
        Coefficient at zero velocity [-] (the breakaway value), ``mu_min <= mu_max``.
    rate : float
        The rate ``a`` of eq. 5 [s/m], non-negative.
    """

    mu_max: float
    mu_min: float
    rate: float

    def __post_init__(self) -> None:
        mu_max = _check_mu("mu_max", self.mu_max)
        mu_min = _check_mu("mu_min", self.mu_min)
        if mu_min > mu_max:
            raise ValueError(f"mu_min must not exceed mu_max, got mu_min={_show(mu_min)} > mu_max={_show(mu_max)}")
        rate = check.number("rate", self.rate)
        if not math.isfinite(rate) or rate < 0.0:
            raise ValueError(f"rate must be non-negative and finite, got {_show(self.rate)}")
        object.__setattr__(self, "mu_max", mu_max)
        object.__setattr__(self, "mu_min", mu_min)
        object.__setattr__(self, "rate", rate)

    def coefficient(self, velocity: np.ndarray | float) -> np.ndarray:
        """Friction coefficient at sliding velocity ``velocity`` [m/s] (eq. 5)."""
        v = np.abs(np.asarray(velocity, dtype=float))
        return self.mu_max - (self.mu_max - self.mu_min) * np.exp(-self.rate * v)


FrictionLaw = CoulombFriction | MokhaFriction


def friction_from_dict(data: dict) -> FrictionLaw:
    """Build a friction law from ``{"law": "coulomb", "mu": ...}`` or ``{"law": "mokha", ...}``."""
    if not isinstance(data, dict):
        raise TypeError(f"friction must be a dict such as {{'law': 'coulomb', 'mu': 0.05}}, got {_show(data)}")
    law = str(data.get("law", "")).lower()
    need = {"coulomb": ("mu",), "mokha": ("mu_max", "mu_min")}.get(law, ())
    missing = [k for k in need if k not in data]
    if law == "mokha" and "a_s_per_m" not in data and "rate" not in data:
        missing.append("rate")
    if missing:
        raise ValueError(f"friction law {_show(law)} needs {missing}, got {_show(data)}")
    if law == "coulomb":
        return CoulombFriction(data["mu"])
    if law == "mokha":
        rate = data.get("a_s_per_m", data.get("rate"))
        return MokhaFriction(data["mu_max"], data["mu_min"], rate)
    raise ValueError(f"friction law must be 'coulomb' or 'mokha', got {data.get('law')!r}")
