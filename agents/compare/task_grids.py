"""The controllers of a task's own comparison (:mod:`agents.compare.task_run`), per action channel.

Each controller (:class:`TaskCtl`) is a factory and a list of grid points; one with more than
one point is tuned on the task's training split by the task's own criterion. The grids are the
comparison's and the headroom table's (the cost goal: a task's comparison within 3 min with its
references cached):

* device (``fpb_env/FPBBridgeYield-v0``) -- passive: the levels of :data:`agents.passive.CONSTANT_LEVELS`
  between 0 and 1 (as the 1-D comparison's ``constant_<level>`` rows) and ``constant``, the
  best level of the headroom's passive grid (:func:`agents.headroom.grids.passive`, with the
  task's own levels) on training; semi-active: the classical laws of
  :func:`agents.compare.runs.specs` with their grids there (Lyapunov bang-bang, clipped optimal,
  modulated friction, displacement trigger: :data:`CLASSICAL`), and the headroom's structured
  causal laws (:func:`agents.headroom.grids.causal`, with the task's own), one tuned controller
  per family (the intensity ratchet; each signal of :class:`~agents.headroom.laws.DeviceLaw`);
* friction (``fpb_env/FPBBridgeRecentre-v0``) -- passive: ``friction_low`` (0), ``friction_high``
  (1) and ``constant`` (the headroom's 11 friction levels, tuned); semi-active: the friction
  bang-bang law of ``specs()`` and the headroom's :class:`~agents.headroom.laws.FrictionLaw`
  families (release after the shaking, ratchets on the peak ``|ag|``, the pier shear and the deck
  displacement, deck-velocity feedback);
* both (``fpb_env/FPBBridgeCombined-v1``) -- passive: ``constant``, the best of the headroom's 36
  pairs of device and friction levels; semi-active: the headroom's 30 pairs of laws in three
  families (a device law with a constant friction, a constant device with a friction law, two
  laws), the four pairs of two constants left to the passive grid.

``quick``: the classical laws' quick grids of ``specs()`` and at most two points of the other
grids (their first and last), for smoke runs.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..headroom.grids import Candidate, causal, passive
from ..passive import CONSTANT_LEVELS, ConstantFriction, ConstantLevel
from .runs import specs

#: the classical laws of ``specs()`` run here (with their grids there); its intensity ratchet is the
#: headroom's family instead (the same law, the headroom's grid with ``pga_ref``)
CLASSICAL = ("lyapunov", "clipped_optimal", "modulated_friction", "displacement_trigger", "friction_bang_bang")


@dataclass
class TaskCtl:
    """A controller of a task's comparison: ``factory(env, **point)`` for each grid point."""

    name: str
    group: str  # "passive" or "semi-active"
    factory: Callable[..., Any]
    points: list[dict]

    @property
    def tuned(self) -> bool:
        """Whether it is tuned on the training split (more than one point)."""
        return len(self.points) > 1


def point_json(point: dict) -> dict:
    """A grid point as JSON (a pair's laws by their labels)."""
    return json.loads(json.dumps(point, default=str))


def describe(ctl: TaskCtl, point: dict) -> str:
    """``Factory(name=value, ...)`` of one point."""
    return Candidate(ctl.factory, point).label


def _product(grid: dict[str, list]) -> list[dict]:
    import itertools

    keys = list(grid)
    return [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*grid.values())]


def _family(c: Candidate, channel: str) -> str:
    """The family name of a headroom causal law (module doc)."""
    p = c.params
    if channel == "both":
        d_const = p["device"].factory is ConstantLevel
        f_const = p["friction"].factory is ConstantFriction
        return {(False, True): "pair_device_law", (True, False): "pair_friction_law",
                (False, False): "pair_two_laws"}.get((d_const, f_const), "")  # fmt: skip
    name = {"IntensityRatchet": "intensity_ratchet", "DeviceLaw": "law", "FrictionLaw": "law"}.get(
        c.factory.__name__, c.factory.__name__.lower())
    if name != "law":
        return name
    sig = p.get("signal", "")
    if sig == "ground_acc_peak" and p.get("exponent") == 0.0:
        return "release_after_shaking"
    return {"ground_acc_peak": "ratchet_ground_acc", "pier_shear_peak": "ratchet_pier_shear",
            "deck_disp_peak": "ratchet_deck_disp", "pier_ductility_peak": "ratchet_ductility",
            "deck_disp": "feedback_deck_disp", "deck_vel": "feedback_deck_vel"}.get(sig, f"law_{sig}")  # fmt: skip


def _families(cands: list[Candidate], channel: str) -> list[TaskCtl]:
    fams: dict[str, TaskCtl] = {}
    for c in cands:
        fam = _family(c, channel)
        if not fam:  # a pair of two constants: a passive setting
            continue
        ctl = fams.setdefault(fam, TaskCtl(fam, "semi-active", c.factory, []))
        if ctl.factory is not c.factory:
            raise ValueError(f"family {fam!r} mixes {ctl.factory.__name__} and {c.factory.__name__}")
        ctl.points.append(dict(c.params))
    return list(fams.values())


def task_controllers(tk: Any, quick: bool = False) -> list[TaskCtl]:
    """The controllers of task ``tk``'s comparison (module doc), every one on ``tk.env_id``."""
    ch = tk.channel
    grid = passive(ch, tk.env_id)
    const = TaskCtl("constant", "passive", grid[0].factory, [dict(c.params) for c in grid])
    fixed: list[TaskCtl] = []
    if ch == "device":
        fixed = [TaskCtl(f"constant_{lv:g}", "passive", ConstantLevel, [{"level": lv}]) for lv in CONSTANT_LEVELS[1:-1]]
    elif ch == "friction":
        fixed = [TaskCtl("friction_low", "passive", ConstantFriction, [{"level": 0.0}]),
                 TaskCtl("friction_high", "passive", ConstantFriction, [{"level": 1.0}])]
    env_of = {"device": "fpb_env/FPBBridge-v1", "friction": "fpb_env/FPBBridgeFriction-v1"}.get(ch)
    classical = [TaskCtl(sp.name, sp.group, sp.factory, _product(sp.quick_grid if quick else sp.grid))
                 for sp in specs() if sp.env_id == env_of and sp.name in CLASSICAL]  # fmt: skip
    out = [*fixed, const, *_families(causal(ch, tk.env_id), ch)]
    if quick:
        for ctl in out:
            ctl.points = ctl.points[:1] + ctl.points[-1:] if len(ctl.points) > 1 else ctl.points
    return [*out[:len(fixed) + 1], *classical, *out[len(fixed) + 1:]]
