"""The headroom of a task: four numbers on its test records, with cluster-bootstrap intervals.

For a task (:mod:`fpb_env.benchmark.tasks`), :func:`headroom` measures on the held-out test
records, each row with its 95 % interval resampling recordings (``agents.compare.stats``):

(a) ``passive (train-tuned)`` -- the best passive setting of the passive grid on the training
    records, scored on the test records;
(b) ``passive ceiling`` -- the best passive setting of the grid on the test records themselves;
(c) ``causal ceiling`` -- the best structured causal law (:mod:`agents.headroom.laws` and
    :class:`agents.adaptive.IntensityRatchet`, the grids of :mod:`agents.headroom.grids`) on
    the test records themselves;
(d) ``oracle (non-causal)`` -- each record's best passive setting: of the grid, and on a task
    scored by the v1 criterion with the device (``fine_oracle``), also of issue 11's oracle
    constant (:func:`agents.oracle.oracle_constant`: 101 levels and a golden-section
    refinement per record, cached), whichever is lower on the record.

Every row has its paired difference to (a) on the same records; (c) - (b) too. The task **has
room** when (c) < (b) and the paired interval of (c) - (b) lies below 0. The passive grid is
run once on the training and the test records together (one batched run per setting); each
causal law once on the test records. The references are cached in a ``ResultCache``.

Units: scores [-]; levels [-].
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, run_batch
from fpb_env.benchmark.criterion import inverse, record_score
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.tasks import Task

from ..compare.runs import recording_of
from ..compare.stats import N_BOOT, cluster_bootstrap, paired
from ..oracle import oracle_constant
from .grids import Candidate

ROWS = ("passive (train-tuned)", "passive ceiling", "causal ceiling", "oracle (non-causal)")


def _scores(task: Task, eps, refs, terms: dict) -> dict[str, float]:
    """Per record: the task's score; ``terms`` gets the score's parts (J1 / J1_iso, J3 / J3_iso,
    J9 / J9_hinged, the residual bearing displacement [m])."""
    for ep in eps:
        ref, m = refs[ep.record], ep.measures
        fh = ref["hinged"]["J9"] if m["J9"] > 0 else math.nan  # read only where the device carries force
        terms[ep.record] = {"J1/J1_iso": m["J1"] * inverse(ref["isolated"]["J1"]),
                            "J3/J3_iso": m["J3"] * inverse(ref["isolated"]["J3"]),
                            "J9/J9_hinged": (m["J9"] / fh if fh > 0 else math.inf) if m["J9"] > 0 else 0.0,
                            "residual_bearing_disp_m": m.get("residual_bearing_disp", float("nan"))}
        if task.bridge is not None and math.isfinite(m.get("pier_ductility", math.nan)):  # yielding piers
            terms[ep.record].update({"pier_ductility": m["pier_ductility"],
                                     "residual_drift_%": 100.0 * m["residual_drift_ratio"]})
    return {ep.record: float(task.score(ep.measures, refs[ep.record])) for ep in eps}


def headroom(task: Task, train: Sequence, test: Sequence, passive: Sequence[Candidate],
             causal: Sequence[Candidate], *, cache: Any = None, n_boot: int = N_BOOT,
             oracle_extra: Sequence[Candidate] = (), fine_oracle: bool = True,
             log: Callable[[str], None] = print) -> dict[str, Any]:  # fmt: skip
    """The headroom table of ``task`` (module doc).

    Parameters
    ----------
    task : Task
        The task (its env id and score).
    train, test : sequence of GroundMotion
        The training and the test records (distinct names).
    passive, causal : sequence of Candidate
        The passive settings and the causal laws to tune over.
    cache : ResultCache, optional
        Cache of the references.
    n_boot : int
        Bootstrap draws.
    oracle_extra : sequence of Candidate
        More passive settings for the oracle only (run on the test records).
    fine_oracle : bool
        On a device task scored by the v1 criterion, refine the oracle by
        :func:`agents.oracle.oracle_constant` (module doc); ignored on other tasks.
    log : callable
        Progress lines.

    Returns
    -------
    dict
        ``rows`` (name -> ``{"setting", "score": {mean, lo, hi, ...}, "diff_train_passive"}``),
        ``causal_minus_passive_ceiling`` (paired interval), ``has_room``, ``per_record``
        (row -> record -> score), the grids' means (``passive_grid``, ``causal_grid``),
        ``seconds`` per part and the record counts.
    """
    if not passive or not causal:
        raise ValueError("the passive and the causal grids must not be empty")
    clash = {g.name for g in train} & {g.name for g in test}
    if clash:
        raise ValueError(f"training and test records share names {sorted(clash)[:3]}")
    secs: dict[str, float] = {}
    t0 = time.perf_counter()
    refs = references([*train, *test], conventional=False, cache=cache, bridge=task.bridge)
    secs["references"] = time.perf_counter() - t0
    log(f"references of {len(train) + len(test)} records in {secs['references']:.1f} s")
    test_names = [g.name for g in test]
    cluster = {g.name: recording_of(g) for g in test}

    t0 = time.perf_counter()
    both = [*train, *test]
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(both)))
    pas: list[tuple[Candidate, float, dict[str, float]]] = []  # (setting, train mean, test scores)
    terms: dict[str, dict] = {}  # setting -> record -> the score's parts
    for c in passive:
        terms[c.label] = {}
        sc = _scores(task, run_batch(c.factory, both, params=c.params, runner=runner), refs, terms[c.label])
        train_mean = float(np.mean([sc[g.name] for g in train])) if train else float("nan")
        pas.append((c, train_mean, {n: sc[n] for n in test_names}))
        log(f"  passive {c.label}: train {train_mean:.4f}, test {np.mean(list(pas[-1][2].values())):.4f}")
    secs["passive grid"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test)))
    cau: list[tuple[Candidate, dict[str, float]]] = []
    for c in causal:
        terms[c.label] = {}
        cau.append((c, _scores(task, run_batch(c.factory, test, params=c.params, runner=runner), refs,
                               terms[c.label])))
        log(f"  causal {c.label}: test {np.mean(list(cau[-1][1].values())):.4f}")
    secs["causal grid"] = time.perf_counter() - t0

    def mean(d):
        return float(np.mean([d[n] for n in test_names]))

    a = min(pas, key=lambda r: r[1]) if train else None
    b = min(pas, key=lambda r: mean(r[2]))
    c = min(cau, key=lambda r: mean(r[1]))
    oracle_choice = {n: min(pas, key=lambda r: r[2][n])[0].label for n in test_names}
    which = "each record's best setting of the passive grid"
    oracle = {n: min(r[2][n] for r in pas) for n in test_names}
    t0 = time.perf_counter()
    for extra in oracle_extra:  # finer passive settings, for the oracle only
        sc = _scores(task, run_batch(extra.factory, test, params=extra.params, runner=runner), refs, {})
        for n in test_names:
            if sc[n] < oracle[n]:
                oracle[n], oracle_choice[n] = sc[n], extra.label
    if oracle_extra:
        secs["oracle settings"] = time.perf_counter() - t0
        which = f"each record's best setting of the passive grid and {len(oracle_extra)} more"
    if fine_oracle and task.channel == "device" and task.score is record_score:
        t0 = time.perf_counter()
        orc = oracle_constant(test, refs, env_id=task.env_id, cache=cache)
        secs["oracle constant"] = time.perf_counter() - t0
        for n in test_names:
            if orc[n]["score"] < oracle[n]:
                oracle[n], oracle_choice[n] = float(orc[n]["score"]), f"level={orc[n]['level']:.4f}"
        which = "each record's best constant level (oracle_constant: 101 levels + golden section; and the grid)"
    per = {ROWS[1]: b[2], ROWS[2]: c[1], ROWS[3]: oracle}
    settings = {ROWS[1]: b[0].describe(), ROWS[2]: c[0].describe(), ROWS[3]: which}
    if a is not None:
        per = {ROWS[0]: a[2], **per}
        settings = {ROWS[0]: a[0].describe(), **settings}
    keys = {n: (n,) for n in test_names}
    cl = {(n,): cluster[n] for n in test_names}

    def keyed(d):
        return {keys[n]: v for n, v in d.items()}

    rows = {}
    for name, d in per.items():
        label = {ROWS[0]: a[0].label if a else None, ROWS[1]: b[0].label, ROWS[2]: c[0].label}.get(name)
        parts = {k: float(np.mean([terms[label][n][k] for n in test_names])) for k in terms[label][test_names[0]]} \
            if label else None
        rows[name] = {"setting": settings[name], "terms": parts,
                      "score": cluster_bootstrap([d[n] for n in test_names], [cluster[n] for n in test_names], n_boot),
                      "diff_train_passive": paired(keyed(d), keyed(per[ROWS[0]]), cl, n_boot) if a else None}
    gap = paired(keyed(per[ROWS[2]]), keyed(per[ROWS[1]]), cl, n_boot)
    return {
        "task": task.env_id, "criterion": task.criterion, "rows": rows,
        "causal_minus_passive_ceiling": gap, "has_room": bool(gap["mean"] < 0.0 and gap["hi"] < 0.0),
        "per_record": per, "oracle_settings": oracle_choice,
        "passive_grid": [{"setting": r[0].describe(), "train": r[1], "test": mean(r[2])} for r in pas],
        "causal_grid": [{"setting": r[0].describe(), "test": mean(r[1])} for r in cau],
        "n_train": len(train), "n_test": len(test), "recordings": len(set(cluster.values())),
        "n_boot": int(n_boot), "seconds": secs,
    }  # fmt: skip


def table_text(result: Mapping[str, Any]) -> str:
    """The headroom table as Markdown (mean, 95 % interval, paired difference to (a))."""
    lines = [f"headroom of {result['task']} on {result['n_test']} test records ({result['recordings']} recordings; "
             f"tuned on {result['n_train']} training records); score = {result['criterion']}", "",
             "| row | setting | mean score [95 % CI] | paired diff to (a) [95 % CI] |", "| --- | --- | --- | --- |"]
    for name, r in result["rows"].items():
        s, d = r["score"], r["diff_train_passive"]
        diff = f"{d['mean']:+.4f} [{d['lo']:+.4f}, {d['hi']:+.4f}]" if d else "-"
        lines.append(f"| {name} | {r['setting']} | {s['mean']:.4f} [{s['lo']:.4f}, {s['hi']:.4f}] | {diff} |")
    lines += ["", "means of the score's parts on the test records:"]
    for name, r in result["rows"].items():
        if r.get("terms"):
            lines.append(f"  {name}: " + ", ".join(f"{k} {v:.4f}" for k, v in r["terms"].items()))
    g = result["causal_minus_passive_ceiling"]
    lines += ["", f"causal ceiling - passive ceiling: {g['mean']:+.4f} [{g['lo']:+.4f}, {g['hi']:+.4f}] "
              f"(paired, {result['n_boot']} draws): {'HAS ROOM' if result['has_room'] else 'no measured causal room'}"]
    return "\n".join(lines)
