"""Direct policy search with common random numbers: CMA-ES (pycma) over the weights of the
residual law of the task's channel (:func:`agents.learn.law.law_class`: the residual friction
law, :mod:`agents.learn.law`, or the residual device law, :mod:`agents.learn.device_law`),
resumable, the model chosen on validation.

One generation is **one** batched call (:func:`evaluate`): every candidate of the population
and the distribution's mean on every training record, and the mean on every validation record,
all as rows of one :class:`~fpb_env.benchmark.batch.BatchRunner` (each row's weights come with
its episode's payload). Every candidate runs on the same deterministic episodes (common random
numbers), so the ranking's noise is the records', not the draws'. CMA-ES minimises the mean
training score of the task (:mod:`fpb_env.benchmark.tasks`).

Safety-aware search (off by default): with ``shear_limit`` and ``shear_weight`` W, CMA-ES
minimises instead the mean training score plus the pier-shear penalty of
:func:`shear_penalty`, ``W * mean(max(J1 / J1_iso - limit, 0))`` over the training records
(issue 22's safety line: the peak pier shear at most ``limit`` x the isolated bridge's), and the
model is the mean with the lowest **penalised** validation score (the validation score and the
validation penalty are both kept in the curve).

Selection: generation 0 is the passive itself (``theta = 0``, scored on training and
validation); after each generation the distribution's mean is scored on validation, and the
model is the lowest validation score seen (the passive unless a mean beats it). The test
records are never seen here.

Resume: after each generation the whole state -- pycma's ``CMAEvolutionStrategy`` with its
random generator, the curve and the selection -- is pickled to ``state.pkl`` in the run folder
(written atomically); :func:`run_search` on the same folder continues from it, and the result
equals an uninterrupted run (``tests/test_learn.py``).

Units: scores [-]; levels and weights [-].
"""

from __future__ import annotations

import math
import os
import pickle
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fpb_env.benchmark.batch import BatchRunner, EpisodeSpec
from fpb_env.benchmark.criterion import inverse
from fpb_env.benchmark.tasks import Task
from fpb_env.model import _validate as check

from ..oracle.cmaes import CMA_HINT
from .law import law_class

STATE = "state.pkl"
STATE_VERSION = 1


class _Randn:
    """pycma's ``randn`` option from a ``numpy.random.Generator`` (a class, not a lambda, so the
    strategy pickles with its generator's state)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def new_strategy(n: int, seed: int, sigma0: float, popsize: int | None) -> Any:
    """A pycma ``CMAEvolutionStrategy`` at ``theta = 0`` drawing from ``default_rng(seed)``."""
    try:
        import cma
    except ImportError as exc:
        raise ImportError(f"the policy search needs pycma: {CMA_HINT}") from exc
    opts = {"randn": _Randn(np.random.default_rng(seed)), "seed": float("nan"),  # NaN: no global seeding
            "verbose": -9, "verb_log": 0, "verb_disp": 0}  # fmt: skip
    if popsize is not None:
        opts["popsize"] = int(popsize)
    return cma.CMAEvolutionStrategy(np.zeros(n), float(sigma0), opts)


def shear_penalty(j1_iso: np.ndarray, limit: float, weight: float) -> float:
    """The pier-shear penalty ``weight * mean(max(j1_iso - limit, 0))`` [-].

    Parameters
    ----------
    j1_iso : array
        Per record, the peak pier shear over the isolated bridge's, ``J1 / J1_iso`` [-].
    limit : float
        The safety line on ``J1 / J1_iso`` [-] (issue 22: 1.05).
    weight : float
        The penalty's weight W [-].
    """
    return float(weight) * float(np.mean(np.maximum(np.asarray(j1_iso, dtype=float) - float(limit), 0.0)))


def evaluate(runner: BatchRunner, law: Any, task: Task, refs: dict,
             jobs: Sequence[tuple[np.ndarray, Sequence]], *, with_j1: bool = False) -> list:  # fmt: skip
    """The task's per-record scores of each ``(theta, records)`` job, all in one batched call.

    Returns one array per job, in its records' order; with ``with_j1``, one ``(scores,
    J1 / J1_iso)`` pair of arrays per job instead.
    """
    specs, where = [], []
    for j, (theta, records) in enumerate(jobs):
        for i, gm in enumerate(records):
            specs.append(EpisodeSpec(gm, 0, None, np.asarray(theta, dtype=float)))
            where.append((j, i))
    out = [np.full(len(recs), np.nan) for _, recs in jobs]
    j1 = [np.full(len(recs), np.nan) for _, recs in jobs]
    for (j, i), ep in zip(where, runner.run(law, specs), strict=True):
        out[j][i] = float(task.score(ep.measures, refs[ep.record]))
        j1[j][i] = float(ep.measures["J1"]) * inverse(refs[ep.record]["isolated"]["J1"])
    bad = [j for j, o in enumerate(out) if not np.all(np.isfinite(o))]
    if bad:
        raise RuntimeError(f"non-finite scores in jobs {bad}")
    return [*zip(out, j1, strict=True)] if with_j1 else out


def _dump(path: Path, state: dict) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(state, fh)
    os.replace(tmp, path)  # a run killed mid-write keeps the previous generation's state


def load_state(folder: str | Path) -> dict | None:
    """The checkpoint of a run folder (None if it has none)."""
    path = Path(folder) / STATE
    if not path.is_file():
        return None
    with open(path, "rb") as fh:
        state = pickle.load(fh)
    if state.get("version") != STATE_VERSION:
        raise ValueError(f"{path} is a checkpoint of version {state.get('version')!r}, not {STATE_VERSION}")
    return state


def run_search(task: Task, train: Sequence, val: Sequence, refs: dict, *, passive: float, seed: int,
               generations: int, folder: str | Path, runner: BatchRunner, sigma0: float = 0.2,
               popsize: int | None = None, shear_limit: float | None = None, shear_weight: float = 0.0,
               log: Callable[[str], None] = print) -> dict:  # fmt: skip
    """Run (or resume) a CMA-ES search to ``generations`` generations (module doc).

    Parameters
    ----------
    task : Task
        The task (its ``score``).
    train, val : sequence of GroundMotion
        The training and the validation records.
    refs : dict
        The records' references (:func:`~fpb_env.benchmark.reference_bridges.references`).
    passive : float
        The train-tuned passive level [-] (``theta = 0``).
    seed : int
        The search's seed (its random generator).
    generations : int
        Generations in all (a resumed run goes on to this many).
    folder : path
        The run folder (``state.pkl``).
    runner : BatchRunner
        The vector env (rows: ``popsize + 1`` x training records + validation records at best).
    sigma0 : float
        The initial step size of the weights.
    popsize : int, optional
        lambda (pycma's default ``4 + floor(3 ln 7)`` = 9 otherwise).
    shear_limit : float, optional
        The safety line on ``J1 / J1_iso`` [-] (e.g. 1.05); with it, the safety-aware search
        (module doc). None (the default): the plain search.
    shear_weight : float
        The penalty's weight W [-] (positive with ``shear_limit``; 0 without).
    log : callable
        Progress lines.

    Returns
    -------
    dict
        The state: ``curve`` (one entry per generation: ``generation``, ``evaluations``,
        ``train_best``, ``train_median`` (population), ``train_mean`` and ``val_mean`` (the
        distribution's mean), ``sigma``), ``best`` (``generation``, ``theta``, ``val``,
        ``train``), ``passive``, ``seed``, ``es`` (pycma's strategy). The safety-aware search adds
        to each curve entry ``train_penalty`` and ``val_penalty`` (the mean's) and
        ``val_objective`` (``val_mean + val_penalty``, what selection minimises; ``best["val"]``
        is it, ``best["val_score"]`` and ``best["val_penalty"]`` its parts).
    """
    check.number("passive", passive, low=0.0, high=1.0)
    check.positive("sigma0", sigma0)
    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 0:
        raise ValueError(f"generations must be a non-negative integer, got {generations!r}")
    safe = shear_limit is not None
    if safe:
        check.positive("shear_limit", shear_limit)
        check.positive("shear_weight", shear_weight)
    elif shear_weight != 0.0:
        raise ValueError(f"shear_weight needs a shear_limit, got shear_weight={shear_weight!r} and no limit")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    law = law_class(task.channel)(runner.env.single_env, passive=passive)
    n_feat = len(law.features_names)
    setup = {"task": task.env_id, "passive": float(passive), "seed": int(seed), "sigma0": float(sigma0),
             "train": [g.name for g in train], "val": [g.name for g in val]}  # fmt: skip
    if task.channel != "friction":  # only then: the friction searches' checkpoints resume as before
        setup["channel"] = task.channel
    if safe:  # only then: the plain search's checkpoints keep their setup and resume as before
        setup |= {"shear_limit": float(shear_limit), "shear_weight": float(shear_weight)}

    def pen(j1: np.ndarray) -> float:
        return shear_penalty(j1, shear_limit, shear_weight) if safe else 0.0

    state = load_state(folder)
    if state is not None:
        diff = [k for k in {**setup, **state["setup"]} if state["setup"].get(k) != setup.get(k)]
        if diff:
            raise ValueError(f"{folder / STATE} was made with other {diff}: use a new folder")
        log(f"resuming {folder} at generation {len(state['curve']) - 1}")
    else:
        zero = np.zeros(n_feat)
        (tr, tr_j1), (va, va_j1) = evaluate(runner, law, task, refs, [(zero, train), (zero, val)], with_j1=True)
        c0 = {"generation": 0, "evaluations": 0, "train_best": float(tr.mean() + pen(tr_j1)),
              "train_median": float(tr.mean() + pen(tr_j1)), "train_mean": float(tr.mean()),
              "val_mean": float(va.mean()), "sigma": float(sigma0)}
        best = {"generation": 0, "theta": zero.tolist(), "val": float(va.mean()), "train": float(tr.mean())}
        if safe:
            c0 |= {"train_penalty": pen(tr_j1), "val_penalty": pen(va_j1), "val_objective": va.mean() + pen(va_j1)}
            best |= {"val": c0["val_objective"], "val_score": float(va.mean()), "val_penalty": pen(va_j1)}
        state = {"version": STATE_VERSION, "es": new_strategy(n_feat, seed, sigma0, popsize),
                 "setup": setup, "curve": [c0], "best": best}
        _dump(folder / STATE, state)
        log(f"generation 0 (the passive {passive}): train {tr.mean():.4f}, validation {va.mean():.4f}"
            + (f", validation shear penalty {pen(va_j1):.4f}" if safe else ""))
    es = state["es"]
    while len(state["curve"]) <= generations:
        X = np.array(es.ask(), dtype=float)
        # the law's weights of the search's coordinates (the identity for the friction law; the
        # device law's bounds by reflection), the population's and the mean's
        mean = law.theta_map(np.asarray(es.mean, dtype=float).copy())
        res = evaluate(runner, law, task, refs, [*((law.theta_map(x), train) for x in X), (mean, train), (mean, val)],
                       with_j1=True)  # fmt: skip
        # the objective: the mean training score (plus the shear penalty in the safety-aware search)
        f = np.array([sc.mean() + pen(j1) for sc, j1 in res[: len(X)]])
        es.tell(list(X), f.tolist())
        g = len(state["curve"])
        (tr, tr_j1), (va, va_j1) = res[-2], res[-1]
        entry = {"generation": g, "evaluations": int(es.countevals), "train_best": float(f.min()),
                 "train_median": float(np.median(f)), "train_mean": float(tr.mean()),
                 "val_mean": float(va.mean()), "sigma": float(es.sigma), "mean_theta": mean.tolist()}
        if safe:
            entry |= {"train_penalty": pen(tr_j1), "val_penalty": pen(va_j1),
                      "val_objective": float(va.mean() + pen(va_j1))}
        state["curve"].append(entry)
        # the mean scored is the one the population was drawn around (before this tell)
        key = "val_objective" if safe else "val_mean"
        if entry[key] < state["best"]["val"]:
            state["best"] = {"generation": g, "theta": mean.tolist(), "val": entry[key], "train": entry["train_mean"]}
            if safe:
                state["best"] |= {"val_score": entry["val_mean"], "val_penalty": entry["val_penalty"]}
        _dump(folder / STATE, state)
        log(f"generation {g}: population best {f.min():.4f}, mean: train {entry['train_mean']:.4f}, "
            f"validation {entry['val_mean']:.4f}"
            + (f" (shear penalty {entry['val_penalty']:.4f})" if safe else "")
            + f", sigma {es.sigma:.3f}; best validation so far "
            f"{state['best']['val']:.4f} (generation {state['best']['generation']})")
        if not math.isfinite(es.sigma):
            raise RuntimeError("CMA-ES step size is not finite")
    return state
