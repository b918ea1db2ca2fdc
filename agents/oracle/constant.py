"""The per-record oracle constant: the best constant device level for each record, chosen
knowing the record (non-causal).

Every level of a grid (0, 0.01, ..., 1: 101 levels) on every record, all in batched runs,
then a golden-section refinement on the bracket of the grid's best level (its two grid
neighbours), per record. The best level seen is kept (the grid's on a tie), so the oracle is
never worse than any level of the grid on its record, in particular the best global constant.
The searches run with the J accumulators although the score needs the peaks only (the
measured vector kernel is the evaluation's too: one compilation on a cold cache, not two); the
chosen levels are then re-run for the full rows.

Units: levels [-]; ``pga_g`` [g].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fpb_env import GroundMotion

from ..evaluation import DEVICE_ENV_V1, MAX_ROWS, BatchRunner, ResultCache
from .schedule import LevelSchedule
from .search import cached, full_rows, run_searches, settings_key

GRID = tuple(k / 100 for k in range(101))  # [-]; k / 100 is the double of the literal 0.0k
TOLERANCE = 1e-4  # [-] golden-section bracket width
ORACLE_VERSION = 1  # bump when the search changes (cache key)
_INVPHI = (math.sqrt(5.0) - 1.0) / 2.0


def golden_search(grid: Sequence[float], tol: float = TOLERANCE):
    """The search of one record (a generator for :func:`~agents.oracle.search.run_searches`):
    the grid, then golden-section steps in the best grid level's bracket."""
    grid = [float(x) for x in grid]
    eps = yield [[x] for x in grid]
    scores = [e.score for e in eps]
    i = int(np.argmin(scores))
    best = [scores[i], grid[i]]
    n = len(grid)

    def seen(x, f):
        if f < best[0]:
            best[:] = [f, x]

    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    x1, x2 = b - _INVPHI * (b - a), a + _INVPHI * (b - a)
    e1, e2 = yield [[x1], [x2]]
    f1, f2 = e1.score, e2.score
    seen(x1, f1)
    seen(x2, f2)
    n += 2
    while b - a > tol:
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - _INVPHI * (b - a)
            (e,) = yield [[x1]]
            f1 = e.score
            seen(x1, f1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + _INVPHI * (b - a)
            (e,) = yield [[x2]]
            f2 = e.score
            seen(x2, f2)
        n += 1
    crit = {k: [e.criteria.get(k, float("nan")) for e in eps] for k in ("J1_iso", "J3_iso")}
    return {"level": best[1], "score": best[0], "evaluations": n,
            "grid": {"levels": grid, "score": scores, **crit, "J9": [e.measures["J9"] for e in eps]}}  # fmt: skip


def oracle_constant(records: Sequence[GroundMotion], refs: Mapping[str, Any], *, env_id: str = DEVICE_ENV_V1,
                    env_kwargs: Mapping[str, Any] | None = None, pga_g: float | None = None,
                    seed: int | None = 0, grid: Sequence[float] = GRID, tol: float = TOLERANCE,
                    cache: ResultCache | None = None, n_rows: int = MAX_ROWS) -> dict[str, dict]:  # fmt: skip
    """The oracle constant level of every record.

    Parameters
    ----------
    records : sequence of GroundMotion
        The records (keyed by name).
    refs : dict
        Their :func:`agents.evaluation.references` at ``pga_g``.
    env_id, env_kwargs
        The env (default ``FPBBridge-v1``: the lag of the semi-active device included).
    pga_g : float, optional
        Scale every record to this PGA [g].
    seed : int or None
        The env reset seed.
    grid : sequence of float
        The levels [-] tried on every record.
    tol : float
        Width [-] at which the golden-section refinement stops.
    cache : ResultCache, optional
        Per record results (keyed by the record's digest and every setting).
    n_rows : int
        Rows of the vector env.

    Returns
    -------
    dict
        ``{record: {"level", "score", "evaluations", "row", "grid"}}``: the best level [-], its
        score, the episodes it took, its full row (``BatchEpisode.row()``) and the grid's scores,
        J1_iso, J3_iso and J9 per level.
    """
    grid = [float(x) for x in grid]
    if not grid or not all(0.0 <= x <= 1.0 for x in grid):
        raise ValueError(f"grid must be levels in [0, 1], got {grid!r}")
    if not float(tol) > 0.0:
        raise ValueError(f"tol must be positive, got {tol!r}")
    base = settings_key(env_id, env_kwargs, pga_g, seed)

    def key_of(gm, digest):
        return {"record": digest, **base, "grid": grid, "tol": float(tol), "version": ORACLE_VERSION}

    out, todo, keys = cached(cache, "oracle_constant", records, key_of)
    if todo:
        # with the accumulators although the search reads the peaks only: the same peaks and scores, and one
        # compiled vector kernel (the measured one, which the evaluation uses) instead of two on a cold cache
        runner = BatchRunner(env_id, env_kwargs, min(n_rows, len(todo) * len(grid)), accumulate=True)
        ctrl = LevelSchedule(runner.env.single_env, levels=[0.0])
        res = run_searches(runner, ctrl, {gm.name: (gm, golden_search(grid, tol)) for gm in todo}, refs,
                           seed=seed, pga_g=pga_g)  # fmt: skip
        rows = full_rows(todo, {n: [r["level"]] for n, r in res.items()}, refs, env_id=env_id,
                         env_kwargs=env_kwargs, pga_g=pga_g, seed=seed, K=1, n_rows=n_rows)  # fmt: skip
        for gm in todo:
            r = {**res[gm.name], "row": rows[gm.name]}
            out[gm.name] = r
            if cache is not None:
                cache.put("oracle_constant", keys[gm.name], r)
    return out
