"""``run(study)``: the study's table, computed by an executor, saved chunk by chunk, resumed.

Order of work: :func:`validate` (every check that needs no simulation: the env id, the
controllers, the records and their scaling), the plan and the store, a warm-up of the numba
cache in the driver (:func:`warm_kernels`: one tiny batch, so that workers load compiled code
instead of compiling it), then every task not on disk, each saved as it completes, then the
table.

Timings (``df.attrs["timing"]``): ``init_s`` (the executor's start: Ray's ``ray.init`` and its
workers' warm-up, the local pool's start), ``warm_s`` (the driver's warm-up),
``simulate_s`` (the executor's wall time for the tasks run now), ``table_s`` (building the
table), ``tasks_run`` / ``tasks_loaded``, ``bridge_steps`` (of the tasks run now).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium

from .controllers import check_controller
from .executors import make_executor
from .plan import Plan, plan
from .records import load_records
from .spec import Study
from .store import StudyStore
from .table import build_table
from .validate import check_study
from .work import Context

__all__ = ["run", "validate"]


def validate(study: Study) -> Plan:
    """Refuse a bad study by name before any work starts; return its plan.

    Checks: the env id is registered; every controller's module and class import (a policy's
    path exists and was trained on the study's env id); the records load; each can be scaled
    (a finite, positive IM). The spec itself checked the ladder (not empty, positive) and the
    names.
    """
    check_study(study)  # env id, env arguments, variants, controllers, size (studies.validate)
    try:
        gymnasium.spec(study.env_id)
    except gymnasium.error.Error as exc:
        raise ValueError(f"env_id {study.env_id!r} is not a registered id ({exc})") from None
    for c in study.controllers:
        check_controller(c, study.env_id)
    return plan(study, load_records(study.records))


def warm_kernels(env_id: str, gm: Any) -> None:
    """Compile (or load from the cache) the kernels a study's tasks use, in this process: a
    short batch of ``env_id`` and of the references' env on the start of the record ``gm``."""
    from ..benchmark.batch import run_batch
    from ..benchmark.passive import ConstantLevel
    from ..motion.ground_motion import GroundMotion

    short = GroundMotion(gm.acceleration[: max(2, int(0.2 / gm.dt))], gm.dt, "warm-up")
    kw = {"tail_duration": 0.1}
    run_batch(ConstantLevel, [short], env_id="fpb_env/FPBBridge-v0", env_kwargs=kw, params={"level": 0.0})
    try:
        run_batch(ConstantLevel, [short], env_id=env_id, env_kwargs={**kw, "reward": "dense"},
                  params={"level": 0.0})  # fmt: skip
    except (ValueError, TypeError):
        pass  # an env without an abutment device: its controllers compile it in the first task


def run(study: Study, executor: Any = "local", *, out: str | Path | None = None, overwrite: bool = False,
        address: str | None = None, max_retries: int = 3, fmt: str = "parquet",
        progress: Callable[[dict[str, Any]], None] | None = None) -> Any:  # fmt: skip
    """Run ``study`` and return its table (a pandas DataFrame, one row per run; see
    :mod:`fpb_env.studies.table` for the columns).

    Parameters
    ----------
    study : Study
        The grid.
    executor : {"local", "ray"} or executor
        Where the tasks run (:mod:`fpb_env.studies.executors`).
    out : str or Path, optional
        The study folder: chunks are saved there as they complete, and a rerun of the same
        study resumes from them; the table is written as ``results.<fmt>``. None: in memory.
    overwrite : bool
        Replace another study (another hash) in ``out``; without it that is refused.
    address : str, optional
        The Ray cluster (``"auto"``, ``"ray://host:10001"``); None: a local Ray.
    max_retries : int
        Retries of a Ray task whose worker dies.
    fmt : {"parquet", "csv"}
        The table's file format.
    progress : callable, optional
        Called with ``{"task_id", "done", "total", "seconds"}`` after each task.
    """
    import pandas  # noqa: F401  (the [studies] extra: fail before any work)

    if fmt not in ("parquet", "csv"):
        raise ValueError(f"fmt must be 'parquet' or 'csv', got {fmt!r}")
    p = validate(study)
    ex = make_executor(executor, address, max_retries)
    store = None
    try:  # the store holds the folder's lock until the table is written, or the run fails
        if out is not None:
            recs = [[r.ground_motion.name, r.recording, d] for r, d in zip(p.records, p.digests, strict=True)]
            manifest = {"study": study.to_dict(), "records": recs}
            store = StudyStore(out, p.study_hash, manifest, overwrite=overwrite)
        results: dict[str, dict[str, Any]] = {}
        if store is not None:
            for tid in store.done() & {t.task_id for t in p.tasks}:
                results[tid] = store.load(tid)
        # longest first (references also run the conventional bridge): the last tasks to finish are short
        todo = sorted((t for t in p.tasks if t.task_id not in results),
                      key=lambda t: -t.steps * (1.3 if t.kind == "ref" else 1.0))  # fmt: skip
        timing: dict[str, Any] = {"tasks_loaded": len(results), "tasks_run": len(todo), "init_s": 0.0,
                                  "warm_s": 0.0, "simulate_s": 0.0,
                                  "bridge_steps": sum(t.steps for t in todo)}  # fmt: skip
        if todo:
            t0 = time.perf_counter()
            warm_kernels(study.env_id, p.records[0].ground_motion)
            timing["warm_s"] = time.perf_counter() - t0
            ctx = Context(study, tuple(r.ground_motion for r in p.records), p.factors)
            t0 = time.perf_counter()
            try:
                it = ex.map(todo, ctx)
                first = True
                for res in it:
                    if first:  # Ray's start is inside the first map step: not simulation time
                        timing["init_s"] = getattr(ex, "init_seconds", 0.0)
                        first = False
                    results[res["task_id"]] = res
                    if store is not None:
                        store.save(res)
                    if progress is not None:
                        progress({"task_id": res["task_id"], "done": len(results), "total": len(p.tasks),
                                  "seconds": res["seconds"]})  # fmt: skip
            finally:
                ex.close()
            timing["simulate_s"] = time.perf_counter() - t0 - timing["init_s"]
        t0 = time.perf_counter()
        df = build_table(p, results)
        timing["table_s"] = time.perf_counter() - t0
        if store is not None:
            path = store.results_path(fmt)
            tmp = path.with_name(f".{path.name}.tmp")
            df.to_parquet(tmp, index=False) if fmt == "parquet" else df.to_csv(tmp, index=False)
            tmp.replace(path)  # the table of this study's hash: rewritten from the same chunks
        df.attrs["timing"] = timing
        df.attrs["study_hash"] = p.study_hash
        return df
    finally:
        if store is not None:
            store.close()
