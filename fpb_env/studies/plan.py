"""A study's plan: its records, their scale factors, its hash and its chunks of work.

Runs are enumerated variant-major, then controller, seed, stripe and record; run ``index`` is
that position, and the table's order. The reference bridges (isolated and hinged, device
levels 0 and 1 of ``FPBBridge-v0`` without lag) run once per variant x stripe x record, and
the conventional bridge once per variant x record, unscaled: it is linear (no friction
element), so its J1-J8 at a stripe are the unscaled ones times the scale factor.

A :class:`Task` is one chunk: runs of one (variant, controller), or reference runs of one
variant, about ``Study.chunk_steps`` bridge-steps (the dt steps summed over the runs, records
plus tail). Executors run tasks; the store saves each task's rows under ``task_id``.

Units: durations [s]; intensities [g].
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from ..benchmark.settings import TAIL_DURATION
from .intensity import scale_factors
from .records import StudyRecord, load_records
from .spec import Study

__all__ = ["FORMAT_VERSION", "Plan", "Task", "plan", "study_hash"]

#: bump when the rows a task computes change (part of the hash: old chunks are then not reused)
FORMAT_VERSION = 1
DEFAULT_DT = 0.005  # [s] the envs' simulation step
DEFAULT_TAIL = TAIL_DURATION  # [s] the evaluation's free-vibration tail


@dataclass(frozen=True)
class Task:
    """One chunk of work.

    Attributes
    ----------
    task_id : str
        ``run-v<variant>-c<controller>-<k>`` or ``ref-v<variant>-<k>`` (zero-padded).
    kind : {"run", "ref"}
        Controller runs, or the reference bridges.
    variant : int
        Index into ``Study.variants``.
    controller : int
        Index into ``Study.controllers`` (-1 for references).
    items : tuple
        ``run``: ``(index, seed, stripe, record)``; ``ref``: ``(stripe, record)`` (indices
        into the ladder and the records).
    steps : int
        Bridge-steps of the chunk (estimated from the records' lengths).
    """

    task_id: str
    kind: str
    variant: int
    controller: int
    items: tuple[tuple[int, ...], ...]
    steps: int


def _digest(gm: Any) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(gm.acceleration, dtype="<f8").tobytes())
    h.update(repr(float(gm.dt)).encode())
    return h.hexdigest()[:20]


@dataclass(frozen=True, eq=False)
class Plan:
    """The resolved study (see the module doc)."""

    study: Study
    records: tuple[StudyRecord, ...]
    factors: np.ndarray  # (n_records, n_stripes) [-]
    tasks: tuple[Task, ...]
    n_runs: int

    @cached_property
    def digests(self) -> tuple[str, ...]:
        """SHA-256 (20 hex) of each record's samples and step."""
        return tuple(_digest(r.ground_motion) for r in self.records)

    @cached_property
    def study_hash(self) -> str:
        """SHA-256 (hex) of the study's canonical JSON with the records' digests."""
        data = {"study": self.study.to_dict(), "format": FORMAT_VERSION,
                "records": [[r.ground_motion.name, r.recording, d] for r, d in zip(self.records, self.digests,
                                                                                   strict=True)]}  # fmt: skip
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()


def _chunks(items: list[tuple[int, ...]], cost: list[int], budget: int) -> list[list[int]]:
    """Consecutive groups of ``items`` of at most ``budget`` total cost (at least one each)."""
    out: list[list[int]] = []
    cur: list[int] = []
    total = 0
    for i, c in enumerate(cost):
        if cur and total + c > budget:
            out.append(cur)
            cur, total = [], 0
        cur.append(i)
        total += c
    if cur:
        out.append(cur)
    return out


def plan(study: Study, records: list[StudyRecord] | None = None) -> Plan:
    """The plan of ``study`` (its records loaded unless given)."""
    recs = tuple(records if records is not None else load_records(study.records))
    factors = scale_factors([r.ground_motion for r in recs], study.ladder)
    dt = float(study.env_kwargs.get("dt", DEFAULT_DT))
    tail = float(study.env_kwargs.get("tail_duration", DEFAULT_TAIL))
    rec_steps = [int(math.ceil((r.ground_motion.duration + tail) / dt)) for r in recs]
    n_rec, n_str = factors.shape
    tasks: list[Task] = []
    index = 0
    width = 4
    for vi in range(len(study.variants)):
        ref_items = [(s, r) for s in range(n_str) for r in range(n_rec)]
        # two reference bridges per item
        for k, grp in enumerate(_chunks(ref_items, [2 * rec_steps[r] for _, r in ref_items], study.chunk_steps)):
            tasks.append(Task(f"ref-v{vi}-{k:0{width}d}", "ref", vi, -1, tuple(ref_items[i] for i in grp),
                              sum(2 * rec_steps[ref_items[i][1]] for i in grp)))  # fmt: skip
        for ci in range(len(study.controllers)):
            items = []
            for seed in study.seeds:
                for s in range(n_str):
                    for r in range(n_rec):
                        items.append((index, seed, s, r))
                        index += 1
            for k, grp in enumerate(_chunks(items, [rec_steps[it[3]] for it in items], study.chunk_steps)):
                tasks.append(Task(f"run-v{vi}-c{ci}-{k:0{width}d}", "run", vi, ci, tuple(items[i] for i in grp),
                                  sum(rec_steps[items[i][3]] for i in grp)))  # fmt: skip
    return Plan(study, recs, factors, tuple(tasks), index)


def study_hash(study: Study, records: list[StudyRecord] | None = None) -> str:
    """SHA-256 (hex) of the study's canonical JSON and its records' digests."""
    return plan(study, records).study_hash
