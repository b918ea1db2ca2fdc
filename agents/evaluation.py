"""Running controllers through the env on fixed records, the reference bridges, and tuning.

Every run goes through ``gymnasium.make(env_id, ground_motions=<the records>, pga_range_g=None,
tail_duration=..., displacement_capacity=inf)`` and ``reset(options={"ground_motion": gm,
"pga_g": pga_g})``: the record itself (``pga_g=None``, unscaled) or scaled to ``pga_g`` [g]
(the PGA-scaled variant). The displacement capacity is lifted so that every controller is
judged on the whole record (``max_sliding_m`` reports how far the bearings went; the env's
default capacity is 0.6 m). A run returns ``env.unwrapped.episode_result()``, a full
:class:`fpb_env.SimulationResult`.

**Mean criterion** (the single number the tuning minimises and the comparison ranks by), per
record, then averaged over records:

    score = (J1_iso + J3_iso + J9 / J9_hinged) / 3

the peak pier shear and peak deck displacement relative to the isolated bridge, and the peak
abutment force relative to the hinged bridge (device level 1) on the same record. The isolated
bridge scores 2/3 (1, 1, 0); the hinged bridge about (0.2 + 0.01 + 1) / 3. Lower is better.

Units: SI; ``pga_g`` [g]; ``tail_duration`` [s].
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import fpb_env  # noqa: F401  (registers the env ids)
from fpb_env import GroundMotion, SimulationResult
from fpb_env.analysis.metrics import response_measures

from .passive import ConstantLevel, conventional_result

DEVICE_ENV = "fpb_env/FPBBridge-v0"
FRICTION_ENV = "fpb_env/FPBBridgeFriction-v0"
TAIL_DURATION = 5.0  # [s] free vibration after each record
EVAL_KWARGS: dict[str, Any] = {"tail_duration": TAIL_DURATION, "displacement_capacity": math.inf}
Factory = Callable[..., Any]
_TIMING = ("tail_duration", "dt", "control_dt", "method", "displacement_capacity")


def _unique(records: Iterable[GroundMotion]) -> list[GroundMotion]:
    seen: dict[str, GroundMotion] = {}
    for gm in records:
        seen.setdefault(gm.name, gm)
    return list(seen.values())


def make_env(records: Sequence[GroundMotion], env_id: str = DEVICE_ENV,
             env_kwargs: Mapping[str, Any] | None = None) -> gym.Env:  # fmt: skip
    """``gymnasium.make`` with the records as the suite, unscaled, and the evaluation defaults."""
    kw = {**EVAL_KWARGS, **dict(env_kwargs or {})}
    kw["ground_motions"] = _unique(records)
    kw["pga_range_g"] = None
    return gym.make(env_id, **kw)


def run_episode(env: gym.Env, controller: Any, gm: GroundMotion, pga_g: float | None = None,
                seed: int | None = None) -> tuple[SimulationResult, dict]:  # fmt: skip
    """One episode of ``controller`` (anything with SB3's ``predict``) on ``gm``.

    Returns the episode's ``SimulationResult`` and a dict with ``return``, ``steps``,
    ``terminated``, ``max_sliding_m``, ``ground_motion`` (the record as applied) and the
    wall time ``seconds``.
    """
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=seed, options={"ground_motion": gm, "pga_g": pga_g})
    if hasattr(controller, "reset"):
        controller.reset()
    ret, steps, max_slide = 0.0, 0, 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = controller.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        ret += float(reward)
        steps += 1
        max_slide = max(max_slide, info["max_sliding_cm"] / 100.0)
    u = env.unwrapped
    res = u.episode_result()
    return res, {"return": ret, "steps": steps, "terminated": bool(terminated),
                 "max_sliding_m": max_slide, "ground_motion": u.ground_motion,
                 "seconds": time.perf_counter() - t0}  # fmt: skip


@dataclass
class Episode:
    """One run: the record, the seed, the result and the episode summary ``info``."""

    record: str
    seed: int | None
    result: SimulationResult
    info: dict = field(default_factory=dict)


def iter_episodes(controller_factory: Factory, records: Sequence[GroundMotion], *,
                  env_id: str = DEVICE_ENV, env_kwargs: Mapping[str, Any] | None = None,
                  seeds: Sequence[int | None] = (0,), pga_g: float | None = None,
                  params: Mapping[str, Any] | None = None) -> Iterator[Episode]:  # fmt: skip
    """Yield one :class:`Episode` per (seed, record); ``controller_factory(env, **params)``.

    A generator, so that a long comparison can reduce each result and drop it.
    """
    env = make_env(records, env_id, env_kwargs)
    try:
        ctrl = controller_factory(env, **dict(params or {}))
        for seed in seeds:
            for gm in records:
                res, info = run_episode(env, ctrl, gm, pga_g, seed)
                yield Episode(gm.name, seed, res, info)
    finally:
        env.close()


def run_records(controller_factory: Factory, records: Sequence[GroundMotion],
                **kwargs: Any) -> list[Episode]:  # fmt: skip
    """All the episodes of :func:`iter_episodes` as a list (results kept in memory)."""
    return list(iter_episodes(controller_factory, records, **kwargs))


def references(records: Sequence[GroundMotion], *, env_kwargs: Mapping[str, Any] | None = None,
               pga_g: float | None = None, conventional: bool = True,
               seed: int | None = 0) -> dict[str, dict[str, dict]]:  # fmt: skip
    """Raw criteria (``metrics.response_measures``, no energy) of the reference bridges.

    Returns ``{record: {"isolated": ..., "hinged": ..., "conventional": ...}}``: the isolated and
    hinged bridges as device levels 0 and 1 of ``FPBBridge-v0``, and the conventional bridge by
    :func:`fpb_env.simulate` on the same record as applied and the same window. Only the
    timing entries of ``env_kwargs`` (tail, steps, method, capacity) are used.
    """
    kw = {k: v for k, v in dict(env_kwargs or {}).items() if k in _TIMING}
    out: dict[str, dict[str, dict]] = {gm.name: {} for gm in records}
    for name, level in (("isolated", 0.0), ("hinged", 1.0)):
        for ep in iter_episodes(ConstantLevel, records, env_kwargs=kw, seeds=(seed,),
                                pga_g=pga_g, params={"level": level}):  # fmt: skip
            out[ep.record][name] = response_measures(ep.result, energy=False)
            if conventional and name == "isolated":
                res = ep.result
                conv = conventional_result(ep.info["ground_motion"], res.dt,
                                           duration=res.time[-1])  # fmt: skip
                out[ep.record]["conventional"] = response_measures(conv, energy=False)
    return out


def record_score(row: Mapping[str, float], ref: Mapping[str, Mapping[str, float]]) -> float:
    """The per-record mean criterion of raw criteria ``row`` against the record's references."""
    iso = ref["isolated"]
    j1 = row["J1"] / iso["J1"] if iso["J1"] > 0 else 0.0
    j3 = row["J3"] / iso["J3"] if iso["J3"] > 0 else 0.0
    j9 = 0.0  # no abutment force: no need of the hinged reference
    if row["J9"] > 0.0:
        hin = ref["hinged"]["J9"]
        j9 = row["J9"] / hin if hin > 0 else math.inf
    return (j1 + j3 + j9) / 3.0


def _grid(grid: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]]) -> list[dict]:
    if isinstance(grid, Mapping):
        keys = list(grid)
        return [dict(zip(keys, vals, strict=True)) for vals in itertools.product(*grid.values())]
    return [dict(g) for g in grid]


@dataclass
class TuneResult:
    """Outcome of :func:`tune`: the best parameters, their score and every grid point's."""

    best: dict
    score: float
    table: list[tuple[dict, float]]
    seconds: float


def tune(controller_factory: Factory, grid: Mapping[str, Sequence[Any]] | Sequence[Mapping],
         env_kwargs: Mapping[str, Any] | None, train_records: Sequence[GroundMotion], *,
         env_id: str = DEVICE_ENV, refs: Mapping[str, Any] | None = None,
         pga_g: float | None = None, seeds: Sequence[int | None] = (0,),
         progress: Callable[[str], None] | None = None) -> TuneResult:  # fmt: skip
    """Grid search of a controller's parameters on the training records (mean criterion).

    Parameters
    ----------
    controller_factory : callable
        ``controller_factory(env, **params)`` -> controller.
    grid : dict of lists or list of dicts
        The parameter values: the Cartesian product of a dict, or the listed points.
    env_kwargs : dict or None
        Env arguments (e.g. ``{"observation": "full"}``); the records, ``pga_range_g=None`` and
        the evaluation defaults are added.
    train_records : sequence of GroundMotion
        The training suite; never the test records.
    env_id : str
        The env id.
    refs : dict, optional
        :func:`references` of ``train_records`` (computed if None).

    Returns
    -------
    TuneResult
        The lowest mean criterion wins; ties go to the first grid point.
    """
    t0 = time.perf_counter()
    if refs is None:
        refs = references(train_records, env_kwargs=env_kwargs, pga_g=pga_g, conventional=False)
    points = _grid(grid)
    if not points:
        raise ValueError("the grid is empty")
    env = make_env(train_records, env_id, env_kwargs)
    table: list[tuple[dict, float]] = []
    try:
        for p in points:
            ctrl = controller_factory(env, **p)
            scores = []
            for seed in seeds:
                for gm in train_records:
                    res, _ = run_episode(env, ctrl, gm, pga_g, seed)
                    scores.append(record_score(response_measures(res, energy=False),
                                               refs[gm.name]))  # fmt: skip
            table.append((p, float(np.mean(scores))))
            if progress is not None:
                progress(f"  {getattr(controller_factory, '__name__', 'controller')} {p}: "
                         f"{table[-1][1]:.4f}")  # fmt: skip
    finally:
        env.close()
    best, score = min(table, key=lambda ps: ps[1])
    return TuneResult(best, score, table, time.perf_counter() - t0)
