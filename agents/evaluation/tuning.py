"""Grid-search tuning of a controller's parameters on training records (the mean criterion),
batched: each grid point is one :func:`fpb_env.benchmark.run_batch` over all the training
episodes, in one vector env kept for the whole grid.

Units: ``pga_g`` [g].
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fpb_env import GroundMotion
from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, run_batch
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.settings import DEVICE_ENV

Factory = Callable[..., Any]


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
         progress: Callable[[str], None] | None = None,
         n_envs: int = MAX_ROWS) -> TuneResult:  # fmt: skip
    """Grid search of a controller's parameters on the training records (mean criterion).

    Parameters
    ----------
    controller_factory : callable
        ``controller_factory(env, **params)`` -> controller (predicting in batch).
    grid : dict of lists or list of dicts
        The parameter values: the Cartesian product of a dict, or the listed points.
    env_kwargs : dict or None
        Env arguments (e.g. ``{"observation": "full"}``) over the registration's and the
        evaluation defaults.
    train_records : sequence of GroundMotion
        The training suite; never the test records.
    env_id : str
        The env id (e.g. ``fpb_env/FPBBridge-v1``).
    refs : dict, optional
        :func:`fpb_env.benchmark.references` of ``train_records`` (computed if None).
    pga_g : float, optional
        Scale every record to this PGA [g].
    seeds : sequence of int or None
        Env reset seeds.
    progress : callable, optional
        Called with a line per grid point.
    n_envs : int
        Largest number of rows stepped together.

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
    n = len(train_records) * len(seeds)
    if n == 0:
        raise ValueError("no training records")
    runner = BatchRunner(env_id, env_kwargs, min(int(n_envs), n))
    table: list[tuple[dict, float]] = []
    for p in points:
        eps = run_batch(controller_factory, train_records, params=p, seeds=seeds, pga_g=pga_g,
                        refs=refs, runner=runner)  # fmt: skip
        table.append((p, float(np.mean([e.score for e in eps]))))
        if progress is not None:
            progress(f"  {getattr(controller_factory, '__name__', 'controller')} {p}: {table[-1][1]:.4f}")
    best, score = min(table, key=lambda ps: ps[1])
    return TuneResult(best, score, table, time.perf_counter() - t0)
