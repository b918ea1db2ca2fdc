"""The grids of the headroom table, per action channel, and the loading of a task's record sets.

Passive (:data:`PASSIVE`): constant levels. Device: 0, 0.04, 0.06, 0.08, 0.09, ..., 0.14, 0.16,
0.2, 0.3, 0.5, 1 (15 levels, fine around v1's best constant 0.12). Friction: 0, 0.1, ..., 1 (11
levels of the multiplier range 0.5-4, multiplier ``0.5 + 3.5 s``).

Causal (:func:`causal`), small grids on purpose (the cost limit: a task's table in about 3 min):

* device -- issue 11's 24-point ``IntensityRatchet`` grid (level_ref 0.06, 0.08, 0.10, 0.12 x
  exponent 0.25, 0.5, 1 x pga_ref 0.3, 0.6 g); ratchets on the observed peak pier shear and the
  peak deck displacement (level_ref 0.08, 0.12 x exponent 0.5, 1); release after the strong
  shaking (constant 0.10, 0.12, 0.14 while shaking, then 0 or 0.05); a state-feedback level
  on the deck displacement ``|u|`` (0.1, 0.2 at 0.1 m): 40 laws;
* friction -- release after the strong shaking (1, 0.6, 0.3 while shaking, then 0, after 2 or
  5 s of quiet); ratchets with release on the peak ``|ag|``, the peak pier shear and the peak deck
  displacement; state feedback on the deck velocity ``|v|`` (``min((|v| / x_ref)^exponent, 1)`` with
  x_ref 0.25, 0.5, 1 m/s and exponent 0.5, 1; and half of it at 0.5 m/s): 21 laws.

Both channels (``control="both"``, :class:`~agents.headroom.laws.PairLaw`): passive, the
product of the device levels 0, 0.06, 0.1, 0.12, 0.16, 0.3 and the friction levels 0, 0.1, 0.3,
0.5, 0.8, 1 (36 pairs); causal, every pair of five device laws (the constants 0.1 and 0.12, two
intensity ratchets, a release after the strong shaking) and six friction laws (the constants 0
and 0.1, around the best passive pairs; two deck-velocity feedbacks; a ratchet on the peak deck
displacement and a hold-then-release, both released after the shaking): 30 pairs (four of them
two constants).

Per task (:data:`TASK_PASSIVE`, :data:`TASK_CAUSAL`, added to the channel's grids by
:func:`passive` and :func:`causal`):

* ``fpb_env/FPBBridgeYield-v0`` (yielding piers) -- the passive device levels 0.18, 0.25, 0.35,
  0.4 and 0.7 (its best constants are higher than v1's); ratchets on the observed peak pier
  ductility with a floor (``clip(level_ref mu_obs^exponent, level_min, 1)``: level_min 0.08,
  0.12 x level_ref 0.3, 0.5 x exponent 1, 2) and stronger intensity ratchets (level_ref 0.16,
  0.2 x exponent 1, 1.5 at 0.3 g): 12 more laws.

Units: levels [-]; ``pga_ref`` [g]; ``quiet`` [s]; the signals' (``agents.headroom.laws``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..adaptive import IntensityRatchet
from ..passive import ConstantFriction, ConstantLevel
from .laws import DeviceLaw, FrictionLaw, PairLaw


@dataclass(frozen=True)
class Candidate:
    """One setting of a grid: ``factory(env, **params)``."""

    factory: Callable[..., Any]
    params: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``Factory(name=value, ...)``."""
        return f"{self.factory.__name__}({', '.join(f'{k}={v}' for k, v in self.params.items())})"

    def describe(self) -> str:
        """The setting as text (the table's)."""
        return self.label

    def __str__(self) -> str:  # a Candidate inside another's params (PairLaw) shows as its label
        return self.label


def _product(factory, **axes) -> list[Candidate]:
    keys = list(axes)
    return [Candidate(factory, dict(zip(keys, vals, strict=True))) for vals in itertools.product(*axes.values())]


DEVICE_LEVELS = (0.0, 0.04, 0.06, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.16, 0.2, 0.3, 0.5, 1.0)
FRICTION_LEVELS = tuple(k / 10 for k in range(11))
#: the pairs' levels (``control="both"``): a coarser product of the two grids (the cost limit)
PAIR_DEVICE_LEVELS = (0.0, 0.06, 0.1, 0.12, 0.16, 0.3)
PAIR_FRICTION_LEVELS = (0.0, 0.1, 0.3, 0.5, 0.8, 1.0)


def _pair(device: Candidate, friction: Candidate) -> Candidate:
    return Candidate(PairLaw, {"device": device, "friction": friction})


PASSIVE: dict[str, list[Candidate]] = {
    "device": [Candidate(ConstantLevel, {"level": lv}) for lv in DEVICE_LEVELS],
    "friction": [Candidate(ConstantFriction, {"level": lv}) for lv in FRICTION_LEVELS],
    "both": [_pair(Candidate(ConstantLevel, {"level": d}), Candidate(ConstantFriction, {"level": f}))
             for d in PAIR_DEVICE_LEVELS for f in PAIR_FRICTION_LEVELS],
}


#: settings the oracle also tries per record (the friction grid's midpoints: a 0.05 grid in all)
ORACLE_EXTRA: dict[str, list[Candidate]] = {
    "device": [],  # the device's oracle is refined by agents.oracle.oracle_constant instead
    "friction": [Candidate(ConstantFriction, {"level": k / 20}) for k in range(1, 20, 2)],
    "both": [],
}


YIELD_ENV = "fpb_env/FPBBridgeYield-v0"
#: more passive settings of a task (env id -> settings), in both its passive grid and its oracle
TASK_PASSIVE: dict[str, list[Candidate]] = {
    YIELD_ENV: [Candidate(ConstantLevel, {"level": lv}) for lv in (0.18, 0.25, 0.35, 0.4, 0.7)],
}
#: more causal laws of a task (env id -> laws)
TASK_CAUSAL: dict[str, list[Candidate]] = {
    YIELD_ENV: [
        *_product(DeviceLaw, signal=("pier_ductility_peak",), level_ref=(0.3, 0.5), exponent=(1.0, 2.0),
                  x_ref=(1.0,), level_min=(0.08, 0.12)),
        *_product(IntensityRatchet, level_ref=(0.16, 0.2), exponent=(1.0, 1.5), pga_ref=(0.3,)),
    ],
}  # fmt: skip


def passive(channel: str, task_id: str | None = None) -> list[Candidate]:
    """The passive settings of a channel (:data:`PASSIVE`), with the task's own
    (:data:`TASK_PASSIVE`) sorted in by level."""
    grid = [*PASSIVE[channel], *TASK_PASSIVE.get(task_id, [])]
    return sorted(grid, key=lambda c: c.params.get("level", 0.0))


def causal(channel: str, task_id: str | None = None) -> list[Candidate]:
    """The causal laws of a channel, then the task's own (:data:`TASK_CAUSAL`; module doc)."""
    return [*_causal(channel), *TASK_CAUSAL.get(task_id, [])]


def _causal(channel: str) -> list[Candidate]:
    if channel == "device":
        return [
            *_product(IntensityRatchet, level_ref=(0.06, 0.08, 0.10, 0.12), exponent=(0.25, 0.5, 1.0),
                      pga_ref=(0.3, 0.6)),
            *_product(DeviceLaw, signal=("pier_shear_peak",), level_ref=(0.08, 0.12), exponent=(0.5, 1.0),
                      x_ref=(1.0,)),
            *_product(DeviceLaw, signal=("deck_disp_peak",), level_ref=(0.08, 0.12), exponent=(0.5, 1.0),
                      x_ref=(0.1,)),
            *_product(DeviceLaw, signal=("ground_acc_peak",), level_ref=(0.10, 0.12, 0.14), exponent=(0.0,),
                      release=(0.0, 0.05), quiet=(3.0,)),
            *_product(DeviceLaw, signal=("deck_disp",), level_ref=(0.1, 0.2), exponent=(1.0,), x_ref=(0.1,)),
        ]  # fmt: skip
    if channel == "friction":
        return [
            *_product(FrictionLaw, signal=("ground_acc_peak",), level_ref=(1.0, 0.6, 0.3), exponent=(0.0,),
                      release=(0.0,), quiet=(2.0, 5.0)),
            *_product(FrictionLaw, signal=("ground_acc_peak",), level_ref=(0.3, 0.6), exponent=(0.5, 1.0),
                      x_ref=(0.3,), release=(0.0,), quiet=(3.0,)),
            *_product(FrictionLaw, signal=("pier_shear_peak",), level_ref=(0.3, 0.6), exponent=(1.0,),
                      x_ref=(1.0,), release=(0.0,), quiet=(3.0,)),
            *_product(FrictionLaw, signal=("deck_disp_peak",), level_ref=(0.5, 1.0), exponent=(1.0,),
                      x_ref=(0.1,), release=(0.0,), quiet=(3.0,)),
            *_product(FrictionLaw, signal=("deck_vel",), level_ref=(1.0,), exponent=(0.5, 1.0),
                      x_ref=(0.25, 0.5, 1.0)),
            Candidate(FrictionLaw, {"signal": "deck_vel", "level_ref": 0.5, "exponent": 1.0, "x_ref": 0.5}),
        ]  # fmt: skip
    if channel == "both":
        dev = [Candidate(ConstantLevel, {"level": 0.1}), Candidate(ConstantLevel, {"level": 0.12}),
               Candidate(IntensityRatchet, {"level_ref": 0.1, "exponent": 0.5, "pga_ref": 0.3}),
               Candidate(IntensityRatchet, {"level_ref": 0.12, "exponent": 0.25, "pga_ref": 0.6}),
               Candidate(DeviceLaw, {"signal": "ground_acc_peak", "level_ref": 0.12, "exponent": 0.0,
                                     "release": 0.05, "quiet": 3.0})]
        fric = [Candidate(ConstantFriction, {"level": 0.0}), Candidate(ConstantFriction, {"level": 0.1}),
                Candidate(FrictionLaw, {"signal": "deck_vel", "level_ref": 0.3, "exponent": 1.0, "x_ref": 0.5}),
                Candidate(FrictionLaw, {"signal": "deck_vel", "level_ref": 1.0, "exponent": 1.0, "x_ref": 0.25}),
                Candidate(FrictionLaw, {"signal": "deck_disp_peak", "level_ref": 0.3, "exponent": 1.0,
                                        "x_ref": 0.1, "release": 0.0, "quiet": 3.0}),
                Candidate(FrictionLaw, {"signal": "ground_acc_peak", "level_ref": 0.3, "exponent": 0.0,
                                        "release": 0.0, "quiet": 2.0})]
        return [_pair(d, f) for d in dev for f in fric]
    raise ValueError(f"channel must be 'device', 'friction' or 'both', got {channel!r}")


def load_set(name: str) -> list:
    """The records of a named set (:data:`fpb_env.benchmark.tasks.TRAIN_SETS` ...; the ``-pairs``
    sets of the bidirectional task are ``GroundMotionPair`` s)."""
    if name == "synthetic-pairs-train":  # the bidirectional task's (record pairs)
        from ..compare.runs2d import synthetic_training_pairs

        return synthetic_training_pairs()
    if name in ("farfield-pairs", "nearfield-pairs"):
        from fpb_env.motion.pair_loading import load_fema_p695_pairs

        return list(load_fema_p695_pairs(name.removesuffix("-pairs")))
    if name == "synthetic-train":
        from ..compare.runs import training_suite

        return training_suite(quick=False, fema=False)
    if name == "paper":
        from fpb_env.analysis.paper import paper_records
        from fpb_env.motion.shipped import paper_records_dir

        return list(paper_records(paper_records_dir()).values())
    from fpb_env.motion.suites import farfield_split, load_fema_p695

    if name == "farfield-val":
        return list(farfield_split()[1])
    if name in ("farfield", "nearfield", "nearfield_pulse", "nearfield_no_pulse"):
        return list(load_fema_p695(name))
    raise ValueError(f"unknown record set {name!r}")


def load_split(sets: tuple[str, ...]) -> list:
    """The records of the sets, first of each name kept."""
    from fpb_env.benchmark.settings import unique

    return unique(g for s in sets for g in load_set(s))
