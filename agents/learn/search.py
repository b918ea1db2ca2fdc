"""Direct policy search with common random numbers: CMA-ES (pycma) over the weights of the
residual friction law (:mod:`agents.learn.law`), resumable, the model chosen on validation.

One generation is **one** batched call (:func:`evaluate`): every candidate of the population
and the distribution's mean on every training record, and the mean on every validation record,
all as rows of one :class:`~fpb_env.benchmark.batch.BatchRunner` (each row's weights come with
its episode's payload). Every candidate runs on the same deterministic episodes (common random
numbers), so the ranking's noise is the records', not the draws'. CMA-ES minimises the mean
training score of the task (:mod:`fpb_env.benchmark.tasks`).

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
from fpb_env.benchmark.tasks import Task
from fpb_env.model import _validate as check

from ..oracle.cmaes import CMA_HINT
from .law import FEATURES, ResidualFrictionLaw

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


def evaluate(runner: BatchRunner, law: ResidualFrictionLaw, task: Task, refs: dict,
             jobs: Sequence[tuple[np.ndarray, Sequence]]) -> list[np.ndarray]:  # fmt: skip
    """The task's per-record scores of each ``(theta, records)`` job, all in one batched call.

    Returns one array per job, in its records' order.
    """
    specs, where = [], []
    for j, (theta, records) in enumerate(jobs):
        for i, gm in enumerate(records):
            specs.append(EpisodeSpec(gm, 0, None, np.asarray(theta, dtype=float)))
            where.append((j, i))
    out = [np.full(len(recs), np.nan) for _, recs in jobs]
    for (j, i), ep in zip(where, runner.run(law, specs), strict=True):
        out[j][i] = float(task.score(ep.measures, refs[ep.record]))
    bad = [j for j, o in enumerate(out) if not np.all(np.isfinite(o))]
    if bad:
        raise RuntimeError(f"non-finite scores in jobs {bad}")
    return out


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
               popsize: int | None = None, log: Callable[[str], None] = print) -> dict:  # fmt: skip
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
    log : callable
        Progress lines.

    Returns
    -------
    dict
        The state: ``curve`` (one entry per generation: ``generation``, ``evaluations``,
        ``train_best``, ``train_median`` (population), ``train_mean`` and ``val_mean`` (the
        distribution's mean), ``sigma``), ``best`` (``generation``, ``theta``, ``val``,
        ``train``), ``passive``, ``seed``, ``es`` (pycma's strategy).
    """
    check.number("passive", passive, low=0.0, high=1.0)
    check.positive("sigma0", sigma0)
    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 0:
        raise ValueError(f"generations must be a non-negative integer, got {generations!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    law = ResidualFrictionLaw(runner.env.single_env, passive=passive)
    state = load_state(folder)
    if state is not None:
        same = {"task": task.env_id, "passive": float(passive), "seed": int(seed), "sigma0": float(sigma0),
                "train": [g.name for g in train], "val": [g.name for g in val]}  # fmt: skip
        diff = [k for k, v in same.items() if state["setup"][k] != v]
        if diff:
            raise ValueError(f"{folder / STATE} was made with other {diff}: use a new folder")
        log(f"resuming {folder} at generation {len(state['curve']) - 1}")
    else:
        zero = np.zeros(len(FEATURES))
        tr, va = evaluate(runner, law, task, refs, [(zero, train), (zero, val)])
        state = {"version": STATE_VERSION, "es": new_strategy(len(FEATURES), seed, sigma0, popsize),
                 "setup": {"task": task.env_id, "passive": float(passive), "seed": int(seed), "sigma0": float(sigma0),
                           "train": [g.name for g in train], "val": [g.name for g in val]},
                 "curve": [{"generation": 0, "evaluations": 0, "train_best": float(tr.mean()),
                            "train_median": float(tr.mean()), "train_mean": float(tr.mean()),
                            "val_mean": float(va.mean()), "sigma": float(sigma0)}],
                 "best": {"generation": 0, "theta": zero.tolist(), "val": float(va.mean()), "train": float(tr.mean())}}
        _dump(folder / STATE, state)
        log(f"generation 0 (the passive {passive}): train {tr.mean():.4f}, validation {va.mean():.4f}")
    es = state["es"]
    while len(state["curve"]) <= generations:
        X = np.array(es.ask(), dtype=float)
        mean = np.asarray(es.mean, dtype=float).copy()
        res = evaluate(runner, law, task, refs, [*((x, train) for x in X), (mean, train), (mean, val)])
        f = np.array([r.mean() for r in res[: len(X)]])
        es.tell(list(X), f.tolist())
        g = len(state["curve"])
        entry = {"generation": g, "evaluations": int(es.countevals), "train_best": float(f.min()),
                 "train_median": float(np.median(f)), "train_mean": float(res[-2].mean()),
                 "val_mean": float(res[-1].mean()), "sigma": float(es.sigma), "mean_theta": mean.tolist()}
        state["curve"].append(entry)
        # the mean scored is the one the population was drawn around (before this tell)
        if entry["val_mean"] < state["best"]["val"]:
            state["best"] = {"generation": g, "theta": mean.tolist(), "val": entry["val_mean"],
                             "train": entry["train_mean"]}
        _dump(folder / STATE, state)
        log(f"generation {g}: population best {f.min():.4f}, mean: train {entry['train_mean']:.4f}, "
            f"validation {entry['val_mean']:.4f}, sigma {es.sigma:.3f}; best validation so far "
            f"{state['best']['val']:.4f} (generation {state['best']['generation']})")
        if not math.isfinite(es.sigma):
            raise RuntimeError("CMA-ES step size is not finite")
    return state
