"""Damage states: a demand column of the results table and a threshold that it must reach.

Conventions
-----------
* A state is **exceeded** by a run when its demand ``value >= threshold`` (reached or exceeded,
  the usual "P(DS >= ds | IM)" of fragility analysis). A demand equal to the threshold counts.
* Demands are the columns of the study results table (one row per run), in the units of that
  table: ``sliding_ratio`` = peak bearing sliding / bearing radius R [-]; ``max_sliding_m`` [m];
  ``pier_drift_ratio`` = peak pier-top displacement relative to the ground / pier height [-];
  ``device_force_ratio`` = peak abutment-device force / W (W = 7700 kN for the paper bridge) [-].
* The paper bridge's piers are **linear-elastic**: a drift-ratio state on them is a
  linear-elastic demand compared with a limit calibrated on nonlinear RC columns. It says where
  the elastic demand would reach that limit, not that the pier is damaged in the model.

This module imports numpy only; :func:`exceedances` works on a pandas DataFrame (the caller's)
and imports pandas inside the function.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..model._validate import show as _show

__all__ = [
    "DEFAULT_DAMAGE_STATES", "DEFAULT_ID_COLUMNS", "DamageState", "default_damage_states", "exceedances",
    "require_columns",
]  # fmt: skip

PAPER_RADIUS_M = 0.778  # [m], R of the paper bridge's bearings (fpb_env.model.presets)


@dataclass(frozen=True)
class DamageState:
    """One damage state: exceeded by a run whose ``column`` value is ``>= threshold``.

    Parameters
    ----------
    name : str
        Label of the state (non-empty), e.g. ``"pier_drift_moderate"``.
    column : str
        The results-table column holding the demand (non-empty), e.g. ``"pier_drift_ratio"``.
    threshold : float
        Finite, positive limit, in the units of ``column``.
    source : str
        Where the threshold comes from (a citation, or an honest "engineering choice").
    note : str
        Caveats, e.g. ``"linear-elastic demand: the piers are linear"``.

    Raises
    ------
    ValueError
        If ``name`` or ``column`` is empty or not a string, or ``threshold`` is not a finite
        positive number; the message names the field and quotes the value.
    """

    name: str
    column: str
    threshold: float
    source: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        for field in ("name", "column"):
            v = getattr(self, field)
            if not isinstance(v, str) or not v.strip():
                raise ValueError(f"DamageState {field} must be a non-empty string, got {_show(v)}")
        t = self.threshold
        ok = isinstance(t, int | float | np.integer | np.floating) and not isinstance(t, bool | np.bool_)
        if not ok or not math.isfinite(float(t)) or float(t) <= 0.0:
            raise ValueError(f"DamageState threshold must be a finite positive number, got {_show(t)} "
                             f"(state {self.name!r})")
        object.__setattr__(self, "threshold", float(t))
        for field in ("source", "note"):
            if not isinstance(getattr(self, field), str):
                raise ValueError(f"DamageState {field} must be a string, got {_show(getattr(self, field))}")

    def exceeded(self, values) -> np.ndarray:
        """Boolean array: ``values >= threshold`` (``values`` in the units of :attr:`column`).

        Raises
        ------
        ValueError
            If any value is NaN (a failed run has no demand: drop it before, on purpose).
        """
        v = np.asarray(values, dtype=float)
        if np.isnan(v).any():
            raise ValueError(f"column {self.column!r} has {int(np.isnan(v).sum())} NaN values (state {self.name!r})")
        return v >= self.threshold


# --- the documented defaults ----------------------------------------------------------------
_SMALL_ANGLE_SOURCE = (
    "Zayas, Low & Mahin (1990), 'A simple pendulum technique for achieving seismic isolation', Earthquake "
    "Spectra 6(2); Constantinou et al. (2007), MCEER-07-0012: the FP bearing's restoring force W*u/R (period "
    "2*pi*sqrt(R/g)) is the small-displacement form of the pendulum's; the limit D/R = 0.25 is our choice, not a "
    "value from those sources"
)
_SMALL_ANGLE_NOTE = (
    "the linear pendulum model (restoring force W*u/R) assumes u << R: at u/R = 0.25 the sliding angle is "
    "asin(0.25) = 14.5 deg and cos(angle) = 0.968, i.e. about 3 % error in the restoring stiffness; beyond it "
    "the model's own assumption is strained (0.25 R = {d:.3f} m for R = {r:g} m)"
)
_DRIFT_SOURCE = (
    "levels named after the HAZUS-MH bridge damage states (slight/moderate/extensive/complete, qualitative "
    "descriptions); the drift-ratio values 0.007/0.015/0.025/0.05 are indicative RC bridge-column limits of the "
    "order used in analytical bridge fragility studies (e.g. Choi, DesRoches & Nielson 2004, Eng. Struct. "
    "26(2):187-199, which, as far as we recall, states its column limits as ductility ratios, not drifts); the "
    "values were NOT checked against a source here: verify or replace them before citing"
)
_DRIFT_NOTE = (
    "linear-elastic demand: the piers are linear, so this is where the elastic pier drift would reach an RC "
    "column limit, not modelled damage"
)
_DEVICE_SOURCE = (
    "engineering choice, no published value: the abutment must resist a horizontal force equal to the "
    "superstructure weight W (7700 kN); the paper bridge's device slips at level x 2 W"
)
_DEVICE_NOTE = "|F|/W of the abutment device (J9); a demand on the abutment, not a device failure"

_DRIFT_LIMITS = (("slight", 0.007), ("moderate", 0.015), ("extensive", 0.025), ("complete", 0.05))


def _sliding_ratio_state(radius_m: float) -> DamageState:
    return DamageState(
        "bearing_small_angle", "sliding_ratio", 0.25, _SMALL_ANGLE_SOURCE,
        _SMALL_ANGLE_NOTE.format(d=0.25 * radius_m, r=radius_m),
    )  # fmt: skip


def default_damage_states(displacement_capacity_m: float | None = None,
                          radius_m: float = PAPER_RADIUS_M) -> tuple[DamageState, ...]:  # fmt: skip
    """The default damage states, optionally with a bearing displacement-capacity state.

    Parameters
    ----------
    displacement_capacity_m : float, optional
        The bearings' displacement capacity [m] (a design value the user knows; the paper gives
        none). If given, the state ``bearing_capacity``: ``max_sliding_m >= capacity`` is added.
    radius_m : float
        Bearing radius R [m] (0.778 m for the paper bridge); it only documents the D/R state in
        metres and bounds the capacity (a sliding of R or more is off the spherical surface).

    Returns
    -------
    tuple of DamageState
        Bearing sliding D/R >= 0.25, pier drift ratio >= 0.007 / 0.015 / 0.025 / 0.05, device
        force >= 1.0 W, then ``bearing_capacity`` if requested. See each state's ``source``.

    Raises
    ------
    ValueError
        If ``radius_m`` is not finite and positive, or ``displacement_capacity_m`` is not in
        ``(0, radius_m)``.
    """
    if not isinstance(radius_m, int | float) or isinstance(radius_m, bool) or not (0.0 < radius_m < math.inf):
        raise ValueError(f"radius_m must be a finite positive number [m], got {_show(radius_m)}")
    states = [_sliding_ratio_state(float(radius_m))]
    states += [
        DamageState(f"pier_drift_{level}", "pier_drift_ratio", limit, _DRIFT_SOURCE, _DRIFT_NOTE)
        for level, limit in _DRIFT_LIMITS
    ]
    states.append(DamageState("device_force_1W", "device_force_ratio", 1.0, _DEVICE_SOURCE, _DEVICE_NOTE))
    if displacement_capacity_m is not None:
        c = displacement_capacity_m
        if (not isinstance(c, int | float) or isinstance(c, bool) or not math.isfinite(c)
                or not 0.0 < c < radius_m):  # fmt: skip
            raise ValueError(f"displacement_capacity_m must be in (0, radius_m = {_show(radius_m)}) [m], "
                             f"got {_show(c)}")
        states.append(DamageState(
            "bearing_capacity", "max_sliding_m", float(c),
            "user-given bearing displacement capacity [m]",
            f"peak sliding |DB - DP| reaches the capacity {c:g} m (D/R = {c / radius_m:.3f})",
        ))  # fmt: skip
    return tuple(states)


DEFAULT_DAMAGE_STATES: tuple[DamageState, ...] = default_damage_states()

#: Run-identifying columns that :func:`exceedances` keeps when they are present.
DEFAULT_ID_COLUMNS = ("controller", "variant", "record", "recording", "seed", "im", "im_value", "stripe")


def _check_states(states: Iterable[DamageState]) -> tuple[DamageState, ...]:
    out = tuple(states)
    if not out:
        raise ValueError("states must hold at least one DamageState, got none")
    for s in out:
        if not isinstance(s, DamageState):
            raise ValueError(f"states must be DamageState objects, got {_show(s)}")
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        raise ValueError(f"damage state names must be unique, got {names}")
    return out


def require_columns(df, columns: Sequence[str], what: str = "results table") -> None:
    """Raise ``ValueError`` naming the ``columns`` missing from ``df`` and listing those present."""
    missing = list(dict.fromkeys(c for c in columns if c not in df.columns))
    if missing:
        raise ValueError(f"{what} has no column(s) {missing}; available: {sorted(map(str, df.columns))}")


def exceedances(df, states: Iterable[DamageState] = DEFAULT_DAMAGE_STATES, keep: Sequence[str] | None = None):
    """Long table of exceedances: one row per run x damage state.

    Parameters
    ----------
    df : pandas.DataFrame
        The results table, one row per run.
    states : iterable of DamageState
        The states to evaluate (names unique). Every state's ``column`` must be in ``df``.
    keep : sequence of str, optional
        Columns of ``df`` to carry into the output; by default those of
        :data:`DEFAULT_ID_COLUMNS` that ``df`` has.

    Returns
    -------
    pandas.DataFrame
        The ``keep`` columns, then ``run`` (the row's position in ``df``), ``damage_state``,
        ``column``, ``threshold``, ``value`` (the demand) and ``exceeded`` (bool,
        ``value >= threshold``); states in the given order, runs in ``df`` order within each.

    Raises
    ------
    ValueError
        If ``df`` is empty, a state's column or a ``keep`` column is missing (the message names
        it and lists the available columns), or a demand is NaN.
    """
    import pandas as pd

    states = _check_states(states)
    if len(df) == 0:
        raise ValueError("results table is empty (no runs)")
    require_columns(df, [s.column for s in states])
    keep = [c for c in DEFAULT_ID_COLUMNS if c in df.columns] if keep is None else list(keep)
    require_columns(df, keep)
    base = df[keep].reset_index(drop=True)
    base.insert(len(keep), "run", np.arange(len(df)))
    parts = []
    for s in states:
        values = df[s.column].to_numpy(dtype=float)
        part = base.copy()
        part["damage_state"] = s.name
        part["column"] = s.column
        part["threshold"] = s.threshold
        part["value"] = values
        part["exceeded"] = s.exceeded(values)
        parts.append(part)
    return pd.concat(parts, ignore_index=True)
