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

Units: levels [-]; ``pga_ref`` [g]; ``quiet`` [s]; the signals' (``agents.headroom.laws``).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..adaptive import IntensityRatchet
from ..passive import ConstantFriction, ConstantLevel
from .laws import DeviceLaw, FrictionLaw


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


def _product(factory, **axes) -> list[Candidate]:
    keys = list(axes)
    return [Candidate(factory, dict(zip(keys, vals, strict=True))) for vals in itertools.product(*axes.values())]


DEVICE_LEVELS = (0.0, 0.04, 0.06, 0.08, 0.09, 0.10, 0.11, 0.12, 0.13, 0.14, 0.16, 0.2, 0.3, 0.5, 1.0)
FRICTION_LEVELS = tuple(k / 10 for k in range(11))
PASSIVE: dict[str, list[Candidate]] = {
    "device": [Candidate(ConstantLevel, {"level": lv}) for lv in DEVICE_LEVELS],
    "friction": [Candidate(ConstantFriction, {"level": lv}) for lv in FRICTION_LEVELS],
}


#: settings the oracle also tries per record (the friction grid's midpoints: a 0.05 grid in all)
ORACLE_EXTRA: dict[str, list[Candidate]] = {
    "device": [],  # the device's oracle is refined by agents.oracle.oracle_constant instead
    "friction": [Candidate(ConstantFriction, {"level": k / 20}) for k in range(1, 20, 2)],
}


def causal(channel: str) -> list[Candidate]:
    """The causal laws of a channel (module doc)."""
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
    raise ValueError(f"channel must be 'device' or 'friction', got {channel!r}")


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
    if name in ("farfield", "nearfield"):
        return list(load_fema_p695(name))
    raise ValueError(f"unknown record set {name!r}")


def load_split(sets: tuple[str, ...]) -> list:
    """The records of the sets, first of each name kept."""
    from fpb_env.benchmark.settings import unique

    return unique(g for s in sets for g in load_set(s))
