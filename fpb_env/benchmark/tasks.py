"""The control suite's tasks: an env id, its criterion and its record split, one entry each.

A :class:`Task` names what a controller is judged on: the env id it runs on, the per-record
criterion (``score(row, ref)`` of the raw criteria ``row`` against the record's references
``ref``, as :func:`~fpb_env.benchmark.criterion.record_score`), and the names of the record sets
of its training, validation and test splits (the application layer, ``agents.headroom``, loads
them). Under every task's env id the float64 episode return is minus the task's score.

Tasks (:data:`TASKS`):

* ``fpb_env/FPBBridge-v1`` -- the abutment device, the v1 criterion
  ``(J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged) / 3``. Issue 11 measured no causal room on it.
* ``fpb_env/FPBBridgeFriction-v1`` -- the bearing friction with the v1 criterion (no device:
  ``(J1 / J1_iso + J3 / J3_iso) / 3``): the re-centring task without its residual term, to
  show how much of that task's room the residual term makes.
* ``fpb_env/FPBBridgeRecentre-v0`` -- re-centring with bearing friction: the semi-active bearing
  friction of ``FPBBridgeFriction-v1`` (the same dynamics, observation and actuator lag), whose
  criterion adds the residual bearing displacement to v1's terms, with v1's weight 1/3:

      score = (J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged + D_r / D_r,lim) / 3

  ``D_r`` the residual bearing displacement (max over the bearings of the sliding ``|DB - DP|`` at
  the window's end, record + 5 s tail: ``SimulationResult.residual_bearing_displacement``, the
  measures' ``residual_bearing_disp``), ``D_r,lim`` = :data:`RESIDUAL_LIMIT`. The friction env
  has no device, so J9 = 0 and the score is ``(J1 + J3 + D_r / D_r,lim) / 3``.

* ``fpb_env/FPBBridge2D-v0`` -- bidirectional: the bridge shaken by both horizontal components
  of each record pair at once, the abutment device in each direction (two actions), the v1
  criterion on resultant peaks:

      score = (VPR / VPR_iso + DBR / DBR_iso + FDR / FDR_hinged) / 3

  ``VPR`` the peak resultant pier base shear ``max_i max_t sqrt(VPx_i^2 + VPy_i^2)``, ``DBR``
  the peak resultant bearing sliding (deck minus pier top: what the bearing's displacement
  capacity limits), ``FDR`` the peak resultant force of the two devices; the isolated bridge
  (both devices at 0) and the hinged one (both at 1) on the same pair and angle. Why: v1's
  terms, per direction, are the pier's demand, the isolator's demand and the abutment's; with
  two components the demands that the designer checks are the resultants (the FPB's friction and
  its displacement capacity are circular: Mosqueda, Whittaker & Fenves 2004, "Characterization
  and modeling of friction pendulum bearings subjected to multiple components of excitation", J.
  Struct. Eng. 130(3):433-442, who found that only a coupled, resultant-based model matches
  bidirectional tests; a bearing's displacement capacity is a radius), and a pier shaken in two
  directions is checked on its resultant shear. The per-direction ratios (v1's form in each
  direction) would let a controller trade one direction's peak against the other's. Splits:
  training on 8 synthetic pairs (two independent Clough-Penzien components each) and the 22 FEMA
  P695 far-field pairs; test on the 28 near-field pairs (both components of each recording,
  component a along the deck: incidence 0 deg, :data:`BIDIRECTIONAL_INCIDENCE`). Its evaluation
  is :mod:`fpb_env.benchmark.batch2d`, whose raw criteria name the resultant peaks ``J1``,
  ``J3``, ``J9`` so that the score is :func:`~fpb_env.benchmark.criterion.record_score` itself.

The residual limit. EN 1998-2:2005 (Eurocode 8, bridges), clause 7.7.1 "lateral restoring
capability", bounds the isolation system's residual displacement by ``d_r = F_0 / K_p``, the
force at zero displacement over the post-elastic (restoring) stiffness; for a friction pendulum
``F_0 = mu W`` and ``K_p = W / R``, so ``d_r = mu R``: the largest offset at which the pendulum
cannot overcome friction. The limit here is that of the paper's bearing at its nominal
(high-speed) friction, ``mu_max R = 0.0374 x 0.778 m = 0.0291 m``, so a passive bearing at the
nominal friction scores at most about 1 on the term. The clause and its ``d_r`` are cited
from the literature on it (e.g. Katsaras, Panagiotakos & Kolias 2008, "Restoring capability of
bilinear hysteretic seismic isolation systems", Earthquake Eng. Struct. Dyn. 37:557-575); the
standard's text itself was not available to check here. The AASHTO Guide Specifications for
Seismic Isolation Design (2010/2014, art. 12.2) state the restoring requirement as a period or
a force increment, not as a displacement.

* ``fpb_env/FPBBridgeYield-v0`` -- yielding piers: the abutment device of ``FPBBridge-v1`` on
  the paper bridge with both piers on non-ductile (pre-1971) column hinges
  (``bridge={"pier_hinge": "non_ductile"}``), whose criterion adds the piers' damage to v1's
  terms, with v1's weight 1/3:

      score = (J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged
               + max(mu - 1, 0) / (mu_lim - 1) + theta_r / theta_r,lim) / 3

  ``mu`` the peak displacement ductility demand over the piers (the measures' ``pier_ductility``:
  peak ``|DP| / Delta_y``, ``Delta_y = M_y h^2 / 3EI``), ``theta_r`` the residual drift ratio
  (``residual_drift_ratio``: ``|DP| / h`` at the window's end), ``mu_lim`` =
  :data:`DUCTILITY_LIMIT`, ``theta_r,lim`` = :data:`DRIFT_LIMIT`. The references (J1_iso, J3_iso,
  J9_hinged) are those of the same hinged-pier bridge (:attr:`Task.bridge`), as the env's reward
  computes them. The ductility term counts the plastic part of the drift only (0 while the pier
  is elastic, 1 at the limit), so the term is damage, not a second pier-shear term.

* ``fpb_env/FPBBridgeCombined-v1`` -- the device and the bearing friction together on near-field
  pulses: v1's criterion ``(J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged) / 3`` (the id's return is
  already minus it: ``tests/test_benchmark_reward.py``), tested on the FEMA P695 near-field
  pulse records (:data:`PULSE_TEST_SETS`), tuned on the far-field and the near-field records
  without a pulse (:data:`PULSE_TRAIN_SETS`). The criterion is defended as v1's: a velocity pulse
  drives the isolators' displacement demand (J3) and, through the restoring force, the piers'
  shear (J1); a stiffer device or more friction cuts the first and raises the abutment force
  (J9) and the second. No residual or damage term is added: the bridge has elastic piers.

The ductility limit, 1.5. The substructure of an isolated bridge is designed to stay essentially
elastic: the AASHTO Guide Specifications for Seismic Isolation Design (2010/2014) design it with
a response modification factor R = 1.5 and EN 1998-2:2005 (chapter 7, isolated bridges) with a
behaviour factor q <= 1.5 ("limited ductile"); by the equal-displacement rule the displacement
ductility demand is about R, so mu_lim = 1.5. It also fits the column: as-built circular
columns with lap-spliced bars in the hinge zone lost strength at displacement ductility of
about 1.5 in the UCSD tests (Chai, Priestley & Seible 1991, "Seismic retrofit of circular bridge
columns for enhanced flexural performance", ACI Struct. J. 88(5):572-584). Caltrans SDC's
mu_D <= 4 (single-column bents) is for new ductile columns and does not apply to this one. All
three are cited from memory; none of the texts was available here to check.

The residual drift limit, 1 %. The Japan Road Association's Specifications for Highway Bridges,
Part V Seismic Design (1996, kept in 2002), bound the residual displacement of a pier after the
design earthquake by 1/100 of its height (from the pier base to the superstructure's centre of
inertia; here the pier height), the limit set after the 1995 Kobe earthquake, when piers left
leaning by more than about 1.75 % had to be demolished (Kawashima, MacRae, Hoshikuma & Nagaya
1998, "Residual displacement response spectrum", J. Struct. Eng. 124(5):523-530). Cited from
memory, not re-read here.

Units: ``RESIDUAL_LIMIT`` [m]; ``DUCTILITY_LIMIT``, ``DRIFT_LIMIT`` and the scores [-].
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .criterion import record_score
from .settings import DEVICE_ENV_V1, FRICTION_ENV_V1

RECENTRE_ENV = "fpb_env/FPBBridgeRecentre-v0"
#: [m] the residual bearing displacement limit of the re-centring task: ``mu_max R`` of the
#: paper's bearing (EN 1998-2 7.7.1's ``d_r = F_0 / K_p``; module notes)
RESIDUAL_LIMIT = 0.0374 * 0.778
RESIDUAL_KEY = "residual_bearing_disp"  # the measures' entry [m]

YIELD_ENV = "fpb_env/FPBBridgeYield-v0"
#: the yielding-pier task's bridge (the env's ``bridge`` argument, and the references')
YIELD_BRIDGE = {"pier_hinge": "non_ductile"}
#: [-] the displacement ductility limit of the yielding-pier task (module notes)
DUCTILITY_LIMIT = 1.5
#: [-] the residual drift ratio limit of the yielding-pier task, 1 % (module notes)
DRIFT_LIMIT = 0.01
DUCTILITY_KEY, DRIFT_KEY = "pier_ductility", "residual_drift_ratio"  # the measures' entries [-]

COMBINED_ENV_V1 = "fpb_env/FPBBridgeCombined-v1"
#: the near-field pulse task's splits: trained on records without a velocity pulse, tested on those with one
PULSE_TRAIN_SETS = ("synthetic-train", "farfield", "nearfield_no_pulse")
PULSE_TEST_SETS = ("nearfield_pulse",)

#: the record sets of the splits (loaded by ``agents.headroom.records``): 8 synthetic
#: Clough-Penzien motions (seeds 1000-1007), the FEMA P695 far-field set and its validation
#: part, the paper's three records and the FEMA P695 near-field set
TRAIN_SETS = ("synthetic-train", "farfield")
#: the bidirectional task's record sets (pairs; ``agents.headroom.grids.load_set``): 8 synthetic
#: pairs (seeds 1000-1007), the FEMA P695 far-field pairs and the near-field pairs
TRAIN_SETS_2D = ("synthetic-pairs-train", "farfield-pairs")
TEST_SETS_2D = ("nearfield-pairs",)
BIDIRECTIONAL_ENV = "fpb_env/FPBBridge2D-v0"
#: [deg] the bidirectional task's incidence angle: component a of each pair along the deck
BIDIRECTIONAL_INCIDENCE = (0.0,)
VALIDATION_SETS = ("farfield-val",)
TEST_SETS = ("paper", "nearfield")


def recentre_score(row: Mapping[str, float], ref: Mapping[str, Mapping[str, float]]) -> float:
    """The re-centring task's per-record score: :func:`record_score` plus
    ``residual_bearing_disp / (3 RESIDUAL_LIMIT)`` (``row``: raw criteria with the residual [m])."""
    return record_score(row, ref) + float(row[RESIDUAL_KEY]) / (3.0 * RESIDUAL_LIMIT)


def damage_terms(ductility: float, drift_ratio: float) -> float:
    """The yielding-pier task's damage terms ``(max(mu - 1, 0) / (mu_lim - 1) + theta_r /
    theta_r,lim) / 3`` [-] of the peak ductility ``mu`` [-] and the residual drift ratio [-]."""
    mu, drift = float(ductility), float(drift_ratio)
    if not (np.isfinite(mu) and np.isfinite(drift)):
        raise ValueError(f"the damage terms need a finite pier ductility and residual drift ratio (a bridge "
                         f"with pier hinges), got {mu!r} and {drift!r}")  # fmt: skip
    return (max(mu - 1.0, 0.0) / (DUCTILITY_LIMIT - 1.0) + drift / DRIFT_LIMIT) / 3.0


def yield_score(row: Mapping[str, float], ref: Mapping[str, Mapping[str, float]]) -> float:
    """The yielding-pier task's per-record score: :func:`record_score` plus :func:`damage_terms`
    of ``row["pier_ductility"]`` and ``row["residual_drift_ratio"]`` (``ref``: the hinged-pier
    bridge's references)."""
    return record_score(row, ref) + damage_terms(row[DUCTILITY_KEY], row[DRIFT_KEY])


@dataclass(frozen=True)
class Task:
    """One task of the suite.

    Attributes
    ----------
    env_id : str
        The registered id (its float64 return is minus ``score``).
    title : str
        One line.
    score : callable
        ``score(row, ref) -> float``: the per-record criterion [-] of the raw criteria ``row``
        (as the batched measures) against the record's references (``isolated``, ``hinged``).
    channel : {"device", "friction", "both", "devices"}
        The action channel the task's controllers drive (``"both"``: device and friction;
        ``"devices"``: the two devices of the bidirectional env).
    train, validation, test : tuple of str
        The record sets of each split (:data:`TRAIN_SETS` ...).
    criterion : str
        The criterion as a formula (docs).
    bridge : dict or None
        The env's ``bridge`` argument (its registration's), which the references are run on
        (:func:`fpb_env.benchmark.references`); None: the default bridge.
    incidence_deg : tuple of float
        The incidence angles [deg] of a bidirectional task's pairs (empty for the 1-D tasks).
    """

    env_id: str
    title: str
    score: Callable[[Mapping[str, float], Mapping[str, Mapping[str, float]]], float]
    channel: str
    train: tuple[str, ...] = TRAIN_SETS
    validation: tuple[str, ...] = VALIDATION_SETS
    test: tuple[str, ...] = TEST_SETS
    criterion: str = ""
    bridge: Any = None
    incidence_deg: tuple[float, ...] = ()

    @property
    def bidirectional(self) -> bool:
        """Whether the task runs on record pairs (the 2-D env)."""
        return bool(self.incidence_deg)


TASKS: dict[str, Task] = {
    DEVICE_ENV_V1: Task(DEVICE_ENV_V1, "abutment device, peak criterion", record_score, "device",
                        criterion="(J1/J1_iso + J3/J3_iso + J9/J9_hinged) / 3"),
    FRICTION_ENV_V1: Task(FRICTION_ENV_V1, "bearing friction, peak criterion", record_score, "friction",
                          criterion="(J1/J1_iso + J3/J3_iso) / 3 (no device: J9 = 0)"),
    RECENTRE_ENV: Task(RECENTRE_ENV, "re-centring with bearing friction", recentre_score, "friction",
                       criterion="(J1/J1_iso + J3/J3_iso + J9/J9_hinged + D_r/D_r,lim) / 3, "
                                 f"D_r,lim = {RESIDUAL_LIMIT:.4f} m"),
    YIELD_ENV: Task(YIELD_ENV, "abutment device, yielding non-ductile piers", yield_score, "device",
                    criterion="(J1/J1_iso + J3/J3_iso + J9/J9_hinged + max(mu - 1, 0)/(mu_lim - 1) "
                              f"+ theta_r/theta_r,lim) / 3, mu_lim = {DUCTILITY_LIMIT}, "
                              f"theta_r,lim = {DRIFT_LIMIT:.0%}", bridge=YIELD_BRIDGE),
    COMBINED_ENV_V1: Task(COMBINED_ENV_V1, "device and bearing friction, near-field pulses", record_score, "both",
                          train=PULSE_TRAIN_SETS, test=PULSE_TEST_SETS,
                          criterion="(J1/J1_iso + J3/J3_iso + J9/J9_hinged) / 3 on near-field pulses"),
    BIDIRECTIONAL_ENV: Task(BIDIRECTIONAL_ENV, "bidirectional: the two abutment devices, resultant peaks",
                            record_score, "devices", train=TRAIN_SETS_2D, validation=(), test=TEST_SETS_2D,
                            criterion="(VPR/VPR_iso + DBR/DBR_iso + FDR/FDR_hinged) / 3 on resultant peaks",
                            incidence_deg=BIDIRECTIONAL_INCIDENCE),
}  # fmt: skip


def task(env_id: str) -> Task:
    """The task of ``env_id``; ``ValueError`` naming the known ids otherwise."""
    try:
        return TASKS[env_id]
    except (KeyError, TypeError):
        raise ValueError(f"task must be one of {sorted(TASKS)}, got {env_id!r}") from None
