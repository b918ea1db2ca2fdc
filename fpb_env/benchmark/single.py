"""The single-env path: one ``gymnasium.make`` env, one episode at a time, full histories.

Every run goes through ``gymnasium.make(env_id, ground_motions=<the records>, pga_range_g=None,
tail_duration=..., displacement_capacity=inf)`` and ``reset(options={"ground_motion": gm,
"pga_g": pga_g})``: the record itself (``pga_g=None``, unscaled) or scaled to ``pga_g`` [g].
The displacement capacity is lifted so that every controller is judged on the whole record
(``max_sliding_m`` reports how far the bearings went; the env's default capacity is 0.6 m). A run
returns ``env.unwrapped.episode_result()``, a full :class:`fpb_env.SimulationResult`: the
reference path of :func:`fpb_env.benchmark.batch.run_batch` (which keeps no histories) and the one to
use for histories (figures).

Units: SI; ``pga_g`` [g]; ``tail_duration`` [s].
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from ..motion.ground_motion import GroundMotion
from ..sim.results import SimulationResult
from .settings import DEVICE_ENV, EVAL_KWARGS, unique

Factory = Callable[..., Any]


def make_env(records: Sequence[GroundMotion], env_id: str = DEVICE_ENV,
             env_kwargs: Mapping[str, Any] | None = None) -> gym.Env:  # fmt: skip
    """``gymnasium.make`` with the records as the suite, unscaled, and the evaluation defaults."""
    kw = {**EVAL_KWARGS, **dict(env_kwargs or {})}
    kw["ground_motions"] = unique(records)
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
