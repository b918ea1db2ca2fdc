"""The clairvoyant schedule: ``K`` equal time segments of device level per record, optimised
knowing the whole record (non-causal), under the v1 actuator lag.

Per record, a CMA-ES (:mod:`agents.oracle.cmaes`) on the log-levels ``y`` (level =
``exp(y)``, ``y`` in ``[ln LEVEL_MIN, 0]``: levels from 1e-4 to 1; a candidate outside is
evaluated at its bounded point and ranked with a quadratic penalty) starts at the record's
oracle constant (all segments equal) with step ``sigma0`` in ``y`` (0.5: about +-50 % of a
level). Every population of every record goes into one batched stream
(:func:`~agents.oracle.search.run_searches`); at most ``budget`` evaluations per record. The
best schedule seen is kept, and the oracle constant when nothing beats it, so the clairvoyant is
never worse than the oracle constant on its record.

Units: levels [-]; ``pga_g`` [g].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fpb_env import GroundMotion

from ..evaluation import DEVICE_ENV_V1, MAX_ROWS, BatchRunner, ResultCache
from .cmaes import CMAES
from .schedule import LevelSchedule
from .search import cached, full_rows, run_searches, settings_key

SEGMENTS = 10
BUDGET = 1000  # evaluations per record (the issue allows up to 2000)
SIGMA0 = 0.5  # initial step in ln(level)
LEVEL_MIN = 1e-4
PENALTY = 1e-2  # per unit^2 of ln(level) outside the bounds (ranking only)
CLAIRVOYANT_VERSION = 2  # 2: pycma (a cached result of the hand-written CMA-ES is not reused)


def cma_search(level0: float, score0: float, K: int, budget: int, sigma0: float, rng: np.random.Generator,
               popsize: int | None = None):  # fmt: skip
    """The search of one record (a generator for :func:`~agents.oracle.search.run_searches`)."""
    lo, hi = math.log(LEVEL_MIN), 0.0
    es = CMAES(np.full(K, min(max(math.log(max(level0, LEVEL_MIN)), lo), hi)), sigma0, rng, popsize)
    best = {"score": float(score0), "levels": [float(level0)] * K, "improved": False}
    history = []
    while es.evaluations + es.lam <= budget:
        Y = es.ask()
        Yc = np.clip(Y, lo, hi)
        L = np.exp(Yc)
        L[Yc >= hi] = 1.0
        eps = yield [list(row) for row in L]
        f = np.array([e.score for e in eps])
        es.tell(Y, f + PENALTY * np.sum((Y - Yc) ** 2, axis=1))
        i = int(np.argmin(f))
        if f[i] < best["score"]:
            best = {"score": float(f[i]), "levels": L[i].tolist(), "improved": True}
        history.append(best["score"])
        if es.sigma * float(np.max(es.D)) < 1e-4:  # converged: steps below 0.01 % of a level
            break
    return {**best, "evaluations": es.evaluations, "history": history}


def clairvoyant_schedule(records: Sequence[GroundMotion], refs: Mapping[str, Any],
                         oracle: Mapping[str, Mapping[str, Any]], *, env_id: str = DEVICE_ENV_V1,
                         env_kwargs: Mapping[str, Any] | None = None, pga_g: float | None = None,
                         seed: int | None = 0, segments: int = SEGMENTS, budget: int = BUDGET,
                         sigma0: float = SIGMA0, popsize: int | None = None, search_seed: int = 0,
                         cache: ResultCache | None = None, n_rows: int = MAX_ROWS) -> dict[str, dict]:  # fmt: skip
    """The clairvoyant schedule of every record.

    Parameters
    ----------
    records : sequence of GroundMotion
        The records.
    refs : dict
        Their :func:`agents.evaluation.references` at ``pga_g``.
    oracle : dict
        Their :func:`~agents.oracle.oracle_constant` results (the same settings): the start.
    env_id, env_kwargs, pga_g, seed
        As :func:`~agents.oracle.oracle_constant`.
    segments : int
        K, the equal time segments of the episode window (record + tail).
    budget : int
        Evaluations per record (whole populations only).
    sigma0 : float
        Initial CMA-ES step in ln(level).
    popsize : int, optional
        CMA-ES lambda (default ``4 + floor(3 ln K)``).
    search_seed : int
        Seeds each record's CMA-ES (with the record's digest).
    cache : ResultCache, optional
        Per record results.
    n_rows : int
        Rows of the vector env.

    Returns
    -------
    dict
        ``{record: {"levels", "score", "improved", "evaluations", "history", "row"}}``: the K
        levels [-], the score, whether it beats the oracle constant, the evaluations, the best
        score after each generation, and the full row of the schedule.
    """
    K = int(segments)
    if K < 1 or int(budget) < 1 or not float(sigma0) > 0.0:
        raise ValueError(f"need segments >= 1, budget >= 1, sigma0 > 0; got {segments!r}, {budget!r}, {sigma0!r}")
    base = settings_key(env_id, env_kwargs, pga_g, seed)

    def key_of(gm, digest):
        o = oracle[gm.name]
        return {"record": digest, **base, "K": K, "budget": int(budget), "sigma0": float(sigma0),
                "popsize": popsize, "search_seed": int(search_seed), "start": [o["level"], o["score"]],
                "version": CLAIRVOYANT_VERSION}  # fmt: skip

    missing = [gm.name for gm in records if gm.name not in oracle]
    if missing:
        raise ValueError(f"no oracle constant for records {missing}")
    out, todo, keys = cached(cache, "clairvoyant", records, key_of)
    if todo:
        lam = int(popsize or 4 + int(3 * math.log(K)))
        # with the accumulators although the search reads the peaks only: the same peaks and scores, and one
        # compiled vector kernel (the measured one, which the evaluation uses) instead of two on a cold cache
        runner = BatchRunner(env_id, env_kwargs, min(n_rows, len(todo) * lam), accumulate=True)
        ctrl = LevelSchedule(runner.env.single_env, levels=[0.0] * K)
        searches = {}
        for gm in todo:
            o = oracle[gm.name]
            rng = np.random.default_rng([int(search_seed), int(keys[gm.name]["record"][:12], 16)])
            searches[gm.name] = (gm, cma_search(o["level"], o["score"], K, int(budget), float(sigma0), rng,
                                                popsize))  # fmt: skip
        res = run_searches(runner, ctrl, searches, refs, seed=seed, pga_g=pga_g)
        better = {n: r["levels"] for n, r in res.items() if r["improved"]}
        rows = full_rows(todo, better, refs, env_id=env_id, env_kwargs=env_kwargs, pga_g=pga_g, seed=seed,
                         K=K, n_rows=n_rows)  # fmt: skip
        for gm in todo:
            r = res[gm.name]
            r["row"] = rows.get(gm.name) or oracle[gm.name]["row"]
            out[gm.name] = r
            if cache is not None:
                cache.put("clairvoyant", keys[gm.name], r)
    return out
