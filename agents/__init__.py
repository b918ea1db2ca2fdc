"""Controllers for the ``fpb_env`` environments, their tuning, learning and the comparison: the
application built on the library's benchmark, :mod:`fpb_env.benchmark` (the criterion, the
references, the batched evaluation, the result cache; the library never imports this package).

* :mod:`agents.base` -- the ``Controller`` interface (SB3 ``predict`` + ``reset``; the library's
  :mod:`fpb_env.benchmark.controller`);
* :mod:`agents.passive` -- constant device levels (isolated, hinged), constant friction, and the
  conventional bridge as a simulated baseline (:mod:`fpb_env.benchmark.passive`), and the
  comparison's sweep of constant levels;
* :mod:`agents.semi_active` -- classical semi-active laws (Lyapunov bang-bang, clipped-optimal,
  modulated homogeneous friction, displacement trigger, bang-bang bearing friction);
* :mod:`agents.adaptive` -- a causal adaptive law (the level ratchets up with the running peak
  ground acceleration);
* :mod:`agents.evaluation` -- grid-search tuning, and the library's batched and single-env runs
  on fixed records, the references and the mean criterion under their old paths;
* :mod:`agents.oracle` -- non-causal references: the per-record oracle constant and the
  clairvoyant schedule;
* :mod:`agents.compare` -- the ``fpb-env compare`` command (runs, goals, report, figures);
* :mod:`agents.rl`, :mod:`agents.policy` and :mod:`agents.train` -- RL models, loading them
  as controllers (ours and rl-baselines3-zoo's run folders), and the ``fpb-env train`` command;
* :mod:`agents.sweep`, :mod:`agents.sweep_trial` and :mod:`agents.sweep_tuner` -- ``fpb-env train
  --tune``: Ray Tune sweeps of such runs and the export of the best trial.

torch and stable-baselines3 are imported only by the RL modules (``rl``, ``policy``, ``train``,
``_runs``, the ``sweep*`` modules); Ray only inside the functions of ``sweep_trial`` and
``sweep_tuner`` that run a sweep (the ``[distributed]`` extra).
"""

from __future__ import annotations

from .adaptive import IntensityRatchet
from .base import Controller, action_layout
from .passive import ConstantFriction, ConstantLevel, friction_high, friction_low, hinged, isolated
from .semi_active import (
    ClippedOptimal,
    DisplacementTrigger,
    FrictionBangBang,
    LyapunovBangBang,
    ModulatedFriction,
)

__all__ = [
    "ClippedOptimal", "ConstantFriction", "ConstantLevel", "Controller", "DisplacementTrigger",
    "FrictionBangBang", "IntensityRatchet", "LyapunovBangBang", "ModulatedFriction", "action_layout",
    "friction_high", "friction_low", "hinged", "isolated",
]  # fmt: skip
