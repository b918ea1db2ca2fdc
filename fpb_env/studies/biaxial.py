"""Studies of the bidirectional bridge under record pairs: a ladder on RotD50 Sa(T) and an
incidence-angle sweep.

* :func:`rotd50_ladder` scales each pair (both components by one factor) so that its RotD50
  spectral acceleration at the period T is each level of the ladder (Boore 2010,
  :mod:`fpb_env.motion.rotd`), and runs :func:`fpb_env.biaxial.simulate_2d` on it.
* :func:`incidence_sweep` runs one pair at each incidence angle (the angle from the bridge's
  longitudinal axis x to the record's first component, counter-clockwise seen from above:
  :meth:`fpb_env.motion.pairs.GroundMotionPair.components`).

Each returns a pandas DataFrame (the ``[studies]`` extra), one row per run: the run's inputs and
``BiaxialResult.peaks()`` (the resultant peaks ``DBR{i}``, ``DPR{i}``, ``VPR{i}``, ``MPR{i}``,
``DDR`` and each direction's 1-D peaks suffixed ``_x`` / ``_y``, in the paper's units: cm, kN,
kN m). Rows are in the order of the inputs whatever the number of workers, and equal bit for
bit across worker counts (each run is one deterministic simulation).

Workers: ``workers=1`` runs in this process; more run the simulations in a pool of forked
processes (as :class:`fpb_env.studies.executors.LocalExecutor`: they exit when this process dies,
:func:`~fpb_env.studies.executors.exit_with_parent`), after the first run here so that the
compiled kernels are loaded before the fork. Units: SI inside; ``*_g`` [g], ``*_s`` [s],
``*_deg`` [deg].
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model import _validate as check
from ..motion.pairs import GroundMotionPair
from ..units import STANDARD_GRAVITY

__all__ = ["incidence_sweep", "rotd50_ladder"]

_MODEL: Any = None  # the assembled bridge, set in each pool worker before the fork


def _pairs(pairs: Any) -> tuple[GroundMotionPair, ...]:
    """``pairs`` as a non-empty tuple of GroundMotionPair with unique names (refused by name)."""
    if isinstance(pairs, GroundMotionPair):
        pairs = (pairs,)
    if isinstance(pairs, str | bytes) or not isinstance(pairs, Sequence):
        raise TypeError(f"pairs must be a GroundMotionPair or a sequence of them, got {type(pairs).__name__}")
    out = tuple(pairs)
    if not out:
        raise ValueError("pairs must hold at least one GroundMotionPair, got an empty sequence")
    for i, p in enumerate(out):
        if not isinstance(p, GroundMotionPair):
            raise TypeError(f"pairs[{i}] must be a GroundMotionPair, got {type(p).__name__}")
    names = [p.name for p in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"pairs: duplicate pair names {dup}")
    return out


def _values(name: str, values: Any, *, positive: bool) -> tuple[float, ...]:
    """A non-empty sequence of finite numbers (each > 0 if ``positive``), each checked by name."""
    if check.is_number(values):
        values = (values,)
    if isinstance(values, str | bytes) or not hasattr(values, "__len__") or len(values) == 0:
        raise ValueError(f"{name} must be a non-empty sequence of numbers, got {check.show(values)}")
    items = list(values.tolist() if isinstance(values, np.ndarray) else values)
    if positive:
        return tuple(check.positive(f"{name}[{i}]", v) for i, v in enumerate(items))
    return tuple(check.number(f"{name}[{i}]", v) for i, v in enumerate(items))


def _workers(workers: Any) -> int:
    if workers is None:
        return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return check.integer("workers", workers)


def _simulate(job: tuple[GroundMotionPair, float, float, bool]) -> dict[str, float]:
    from ..biaxial import simulate_2d

    pair, dt, incidence_deg, vertical = job
    return simulate_2d(_MODEL, pair, dt, incidence_deg=incidence_deg, vertical=vertical).peaks()


def _pool_init(model: Any, driver_pid: int) -> None:
    import signal

    from .executors import exit_with_parent

    global _MODEL
    _MODEL = model
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's
    exit_with_parent(driver_pid)


def _run_all(bridge: Any, jobs: list[tuple], workers: int) -> list[dict[str, float]]:
    """The peaks of every job, in order: the first here (it loads the kernels), the rest in a
    pool of ``workers`` forked processes (or here with one)."""
    global _MODEL
    from ..biaxial import as_biaxial_model

    model = as_biaxial_model(bridge)
    previous, _MODEL = _MODEL, model
    try:
        first = [_simulate(jobs[0])]
        rest = jobs[1:]
        n = min(workers, len(rest))
        if n <= 1:
            return first + [_simulate(j) for j in rest]
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
        pool = ProcessPoolExecutor(n, mp_context=mp.get_context(method), initializer=_pool_init,
                                   initargs=(model, os.getpid()))  # fmt: skip
        try:
            out = first + list(pool.map(_simulate, rest))
        except BaseException:  # Ctrl-C or a failed run: the running ones are not waited for
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                proc.terminate()
            pool.shutdown(wait=False)
            raise
        pool.shutdown(wait=True)
        return out
    finally:
        _MODEL = previous


def _pandas() -> Any:
    """The pandas module (the ``[studies]`` extra), checked before any work."""
    try:
        import pandas as pd
    except ImportError as exc:
        raise ImportError('the biaxial studies return pandas DataFrames: pip install "fpb_env[studies]"') from exc
    return pd


def rotd50_ladder(bridge: Any, pairs: Any, period: float, levels_g: Any, dt: float = 0.005, *,
                  incidence_deg: float = 0.0, damping: float = 0.05, vertical: bool = True,
                  workers: int | None = 1):  # fmt: skip
    """Each pair scaled to each RotD50 Sa(T) level and run on the bidirectional bridge.

    Parameters
    ----------
    bridge : BiaxialBridgeSpec or BiaxialModel
        The bridge (e.g. ``fpb_env.biaxial.biaxial_paper_bridge("isolated")``); assembled once.
    pairs : GroundMotionPair or sequence of GroundMotionPair
        The records (unique names), e.g. :func:`fpb_env.motion.load_fema_p695_pairs`.
    period : float
        The period T of the intensity measure [s] (>= 0; 0: the RotD50 PGA).
    levels_g : float or sequence of float
        RotD50 Sa(T) of each stripe [g], > 0.
    dt : float
        Time step [s].
    incidence_deg : float
        Incidence angle of every run [deg].
    damping : float
        Damping ratio of the intensity measure's oscillator [-].
    vertical : bool
        Passed to ``simulate_2d`` (a pair with a vertical component is refused unless False).
    workers : int or None
        Processes running the simulations (1: this one; None: the cores this process may use).

    Returns
    -------
    pandas.DataFrame
        One row per (pair, level), pairs outermost: ``record``, ``level_g`` (the target RotD50
        Sa(T) [g]), ``period_s``, ``rotd50_unscaled_g`` (the pair's own [g]), ``scale_factor``,
        ``incidence_deg``, ``dt``, then the peaks.
    """
    pd = _pandas()
    recs = _pairs(pairs)
    p = check.non_negative("period", period)
    levels = _values("levels_g", levels_g, positive=True)
    dt = check.positive("dt", dt)
    theta = check.number("incidence_deg", incidence_deg)
    vertical = check.boolean("vertical", vertical)
    n_workers = _workers(workers)
    rows, jobs = [], []
    for pair in recs:
        sa = float(pair.rotd50([p], damping)[0])
        if sa <= 0.0:
            raise ValueError(f"pair {pair.name!r} has RotD50 Sa({p:g} s) = 0: it cannot be scaled to a level")
        for level in levels:
            factor = level * STANDARD_GRAVITY / sa
            rows.append({"record": pair.name, "level_g": level, "period_s": p,
                         "rotd50_unscaled_g": sa / STANDARD_GRAVITY, "scale_factor": factor,
                         "incidence_deg": theta, "dt": dt})  # fmt: skip
            jobs.append((pair.scaled(factor), dt, theta, vertical))
    for row, peaks in zip(rows, _run_all(bridge, jobs, n_workers), strict=True):
        row.update(peaks)
    return pd.DataFrame(rows)


def incidence_sweep(bridge: Any, pair: GroundMotionPair, angles_deg: Any, dt: float = 0.005, *,
                    vertical: bool = True, workers: int | None = 1):  # fmt: skip
    """One pair at each incidence angle on the bidirectional bridge.

    Parameters
    ----------
    bridge : BiaxialBridgeSpec or BiaxialModel
        The bridge; assembled once.
    pair : GroundMotionPair
        The record (as given: scale it first, e.g. ``pair.scaled_to_rotd50(T, sa_g)``).
    angles_deg : float or sequence of float
        Incidence angles [deg] (finite; e.g. ``range(0, 180, 15)``: theta + 180 deg is the record
        reversed in sign, which gives the same peaks on a symmetric bridge starting at rest).
    dt : float
        Time step [s].
    vertical : bool
        Passed to ``simulate_2d``.
    workers : int or None
        Processes running the simulations (1: this one; None: the cores this process may use).

    Returns
    -------
    pandas.DataFrame
        One row per angle, in the given order: ``record``, ``incidence_deg``, ``dt``, then the peaks.
    """
    pd = _pandas()
    if not isinstance(pair, GroundMotionPair):
        raise TypeError(f"pair must be a GroundMotionPair, got {type(pair).__name__}")
    angles = _values("angles_deg", angles_deg, positive=False)
    dt = check.positive("dt", dt)
    vertical = check.boolean("vertical", vertical)
    n_workers = _workers(workers)
    rows = [{"record": pair.name, "incidence_deg": a, "dt": dt} for a in angles]
    jobs = [(pair, dt, a, vertical) for a in angles]
    for row, peaks in zip(rows, _run_all(bridge, jobs, n_workers), strict=True):
        row.update(peaks)
    return pd.DataFrame(rows)
