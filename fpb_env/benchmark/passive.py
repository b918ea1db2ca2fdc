"""Passive baselines: constant device levels, constant bearing friction, the conventional bridge.

* :class:`ConstantLevel` -- a passive slip-force device at the left abutment whose capacity is a
  constant fraction ``level`` of ``device_capacity`` (2 W = 15.4 MN for the paper's bridge).
  ``level = 0`` (action -1) is the roller: the **isolated** bridge (exactly, see the env docs);
  ``level = 1`` (action +1) holds the deck end: the **hinged** bridge (the device never slips
  under the paper's records). :func:`isolated` and :func:`hinged` build those two.
* :class:`ConstantFriction` -- the bearings' friction multiplier held at a normalised level of
  ``friction_multiplier_range`` (``FPBBridgeFriction-v0``); :func:`friction_low` (level 0, the
  range's lower end, c = 0.5 by default) and :func:`friction_high` (level 1, c = 4).
* :func:`conventional_result` -- the conventional bridge (deck pinned to the pier tops, no
  isolation, no device) through :func:`fpb_env.simulate`. It is not an env controller (there is
  nothing to control): the comparison reports it as a *baseline* row and normalises by it.

The isolated, hinged and conventional bridges are the benchmark's references
(:func:`fpb_env.benchmark.references`); the study specs name these controllers
``"fpb_env.benchmark.passive:ConstantLevel"`` (the old path ``agents.passive`` re-exports them).

Levels are normalised [-]; forces [N].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model import _validate as check
from ..model.presets import paper_bridge
from ..motion.ground_motion import GroundMotion
from ..sim.results import SimulationResult
from ..sim.simulator import simulate
from .controller import Controller


class _Constant(Controller):
    """One level held constant on the channel ``drives[0]`` (subclasses name the channel)."""

    def __init__(self, env: Any = None, level: float = 0.0, **layout: Any) -> None:
        self.params = {"level": check.number("level", level, low=0.0, high=1.0)}
        super().__init__(env, **layout)

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {self.drives[0]: np.full(obs.shape[0], self.params["level"])}


class ConstantLevel(_Constant):
    """A passive device: the level held constant.

    Parameters
    ----------
    env : gymnasium.Env
        An env with an abutment device (``FPBBridge-v0`` or ``FPBBridgeCombined-v0``).
    level : float
        Device capacity as a fraction of ``device_capacity`` [-], in [0, 1].
    """

    drives = ("device",)


class ConstantFriction(_Constant):
    """Bearing friction held at a constant normalised level of the multiplier range.

    Parameters
    ----------
    env : gymnasium.Env
        An env with bearing friction control (``FPBBridgeFriction-v0``).
    level : float
        Normalised level [-] in [0, 1]: multiplier ``c = c_lo + level (c_hi - c_lo)``.
    """

    drives = ("friction",)


def isolated(env: Any = None, **layout: Any) -> ConstantLevel:
    """The isolated bridge: device level 0 (action -1), a roller at both abutments."""
    return ConstantLevel(env, 0.0, **layout)


def hinged(env: Any = None, **layout: Any) -> ConstantLevel:
    """The hinged bridge: device level 1 (action +1), the deck end held."""
    return ConstantLevel(env, 1.0, **layout)


def friction_low(env: Any = None, **layout: Any) -> ConstantFriction:
    """Passive-low bearing friction: the lower end of the multiplier range."""
    return ConstantFriction(env, 0.0, **layout)


def friction_high(env: Any = None, **layout: Any) -> ConstantFriction:
    """Passive-high bearing friction: the upper end of the multiplier range."""
    return ConstantFriction(env, 1.0, **layout)


def conventional_result(
    gm: GroundMotion, dt: float = 0.005, duration: float | None = None,
    ground_load: str = "complete", overrides: dict[str, Any] | None = None,
) -> SimulationResult:  # fmt: skip
    """The conventional bridge under ``gm``.

    Parameters
    ----------
    gm : GroundMotion
        The record (unscaled or scaled, as the env ran it).
    dt : float
        Simulation step [s]: the env's ``dt`` (0.005 s), so histories share the env's grid.
    duration : float, optional
        Simulated time [s]; pass the env episode's length (record + tail) so that RMS values
        are time means over the same window. Default: the record's duration.
    ground_load : {"complete", "free"}
        The ground-load form; ``"complete"`` as the env's default bridges (the paper's
        ``"free"`` form gives about 1.6 % lower pier shears on El Centro).
    overrides : dict, optional
        ``paper_bridge`` overrides (a study's bridge variant, e.g. ``weight_ratio``).
    """
    bridge = paper_bridge("conventional", **{"ground_load": ground_load, **dict(overrides or {})})
    return simulate(bridge, gm, dt=dt, duration=duration)
