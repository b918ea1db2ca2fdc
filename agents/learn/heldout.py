"""The held-out evaluation of the learned laws on a task's test records (never used to train or
select them), against the train-tuned passive and the task's two ceilings.

:func:`heldout` runs, on the test records,

* the seeds' selected weights and the passive (``theta = 0``, the train-tuned passive level) in
  one batched call (with the accumulators: the deck acceleration J4 is a safety line);
* the passive ceiling (b) and the causal ceiling (c) of the headroom table, re-measured here: the
  best of the passive grid and of the causal grid of :mod:`agents.headroom.grids` on the test
  records themselves;

and reports per seed and for the seed mean (per record, the mean over the seeds): the mean
score, the spread over the seeds (min, max, std), the paired difference to the passive with its
95 % cluster-bootstrap interval (recordings as clusters, :mod:`agents.compare.stats`), the
fraction of the way from (b) to (c), ``(b - learned) / (b - c)``, and issue 22's safety lines:
the seed-mean ``J1 / J1_iso`` (peak pier shear over the isolated bridge's) at most 1.05 on every
record, and the mean ``J4 / J4_iso`` (peak deck acceleration) at most 1.25 x the passive's.

Units: scores and ratios [-].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, EpisodeSpec, run_batch
from fpb_env.benchmark.criterion import inverse
from fpb_env.benchmark.tasks import Task

from ..compare.runs import recording_of
from ..compare.stats import N_BOOT, cluster_bootstrap, paired
from ..headroom.grids import causal
from ..headroom.grids import passive as passive_grid
from .law import law_class


def _best_on(task: Task, test: Sequence, refs: Mapping, grid, runner: BatchRunner) -> tuple:
    """The grid's setting with the lowest mean score on ``test``, its per-record scores and its
    per-record ``J1 / J1_iso``."""
    best = None
    for c in grid:
        eps = run_batch(c.factory, test, params=c.params, runner=runner)
        sc = np.array([task.score(e.measures, refs[e.record]) for e in eps])
        if best is None or sc.mean() < best[1].mean():
            j1 = np.array([e.measures["J1"] * inverse(refs[e.record]["isolated"]["J1"]) for e in eps])
            best = (c.describe(), sc, j1)
    return best


def heldout(task: Task, test: Sequence, refs: Mapping, passive: float, thetas: Mapping[str, Sequence[float]],
            *, n_boot: int = N_BOOT, log=print) -> dict[str, Any]:  # fmt: skip
    """The held-out table (module doc); ``thetas``: ``{seed label: selected weights}``."""
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test) * (len(thetas) + 1)))
    law = law_class(task.channel)(runner.env.single_env, passive=passive)
    labels = ["passive", *thetas]
    vecs = [np.zeros(len(law.theta0)), *(np.asarray(t, dtype=float) for t in thetas.values())]
    specs = [EpisodeSpec(g, 0, None, v) for v in vecs for g in test]
    eps = runner.run(law, specs)
    res = {lab: measures(task, refs, eps[k * len(test):(k + 1) * len(test)]) for k, lab in enumerate(labels)}
    return table(task, test, refs, passive, res, n_boot=n_boot, log=log)


def measures(task: Task, refs: Mapping, eps: Sequence) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per episode: the task's score, ``J1 / J1_iso`` and ``J4 / J4_iso``."""
    sc = np.array([task.score(e.measures, refs[e.record]) for e in eps])
    j1 = np.array([e.measures["J1"] * inverse(refs[e.record]["isolated"]["J1"]) for e in eps])
    j4 = np.array([e.measures["J4"] * inverse(refs[e.record]["isolated"]["J4"]) for e in eps])
    return sc, j1, j4


def table(task: Task, test: Sequence, refs: Mapping, passive: float, res: Mapping[str, tuple], *,
          n_boot: int = N_BOOT, log=print) -> dict[str, Any]:  # fmt: skip
    """The held-out table (module doc) of measured rows ``res``: ``{"passive": (scores, J1/J1_iso,
    J4/J4_iso), seed label: (...), ...}`` per test record, in ``test``'s order; the passive and the
    causal ceilings are measured here."""
    names = [g.name for g in test]
    cluster = {g.name: recording_of(g) for g in test}
    score = {k: v[0] for k, v in res.items()}
    j1 = {k: v[1] for k, v in res.items()}
    j4 = {k: v[2] for k, v in res.items()}
    log(f"learned and passive on {len(test)} test records: "
        + ", ".join(f"{k} {v.mean():.4f}" for k, v in score.items()))
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test)), accumulate=False)
    b_label, b, b_j1 = _best_on(task, test, refs, passive_grid(task.channel, task.env_id), runner)
    c_label, c, c_j1 = _best_on(task, test, refs, causal(task.channel, task.env_id), runner)
    log(f"passive ceiling {b_label} {b.mean():.4f}; causal ceiling {c_label} {c.mean():.4f}")
    seeds = [k for k in res if k != "passive"]
    seed_mean = np.mean([score[s] for s in seeds], axis=0)
    keyed = {lab: {(n,): float(v) for n, v in zip(names, arr, strict=True)}
             for lab, arr in {**score, "seed mean": seed_mean, "b": b, "c": c}.items()}  # fmt: skip
    cl = {(n,): cluster[n] for n in names}
    clusters = [cluster[n] for n in names]

    def row(lab: str) -> dict[str, Any]:
        m = float(np.mean(list(keyed[lab].values())))
        return {"score": cluster_bootstrap(list(keyed[lab].values()), clusters, n_boot),
                "diff_passive": paired(keyed[lab], keyed["passive"], cl, n_boot),
                "fraction_b_to_c": (b.mean() - m) / (b.mean() - c.mean()) if b.mean() > c.mean() else float("nan")}

    per_seed = {s: row(s) for s in seeds}
    means = np.array([score[s].mean() for s in seeds])
    j1_seed_mean = np.mean([j1[s] for s in seeds], axis=0)
    j4_mean = float(np.mean([j4[s] for s in seeds]))
    safety = {"worst_record_seed_mean_J1_iso": float(j1_seed_mean.max()),
              "worst_record": names[int(np.argmax(j1_seed_mean))],
              "records_over_1.05": [n for n, v in zip(names, j1_seed_mean, strict=True) if v > 1.05],
              "passive_worst_J1_iso": float(j1["passive"].max()),
              "passive_records_over_1.05": int(np.sum(j1["passive"] > 1.05)),
              "causal_ceiling_worst_J1_iso": float(c_j1.max()),
              "causal_ceiling_records_over_1.05": int(np.sum(c_j1 > 1.05)),
              "passive_ceiling_records_over_1.05": int(np.sum(b_j1 > 1.05)),
              "mean_J4_iso": j4_mean, "passive_mean_J4_iso": float(j4["passive"].mean())}  # fmt: skip
    safety["J1_le_105_every_record"] = safety["worst_record_seed_mean_J1_iso"] <= 1.05
    safety["J4_le_125_passive"] = j4_mean <= 1.25 * safety["passive_mean_J4_iso"]
    sm = row("seed mean")
    return {"task": task.env_id, "n_test": len(test), "recordings": len(set(clusters)), "n_boot": int(n_boot),
            "passive_level": float(passive),
            "passive": {"score": cluster_bootstrap(score["passive"], clusters, n_boot)},
            "passive_ceiling": {"setting": b_label, "mean": float(b.mean())},
            "causal_ceiling": {"setting": c_label, "mean": float(c.mean())},
            "per_seed": per_seed, "seed_mean": sm,
            "spread": {"min": float(means.min()), "max": float(means.max()), "std": float(means.std(ddof=1))
                       if len(means) > 1 else 0.0},
            "safety": safety,
            "goals": {"diff_interval_below_0": sm["diff_passive"]["hi"] < 0.0,
                      "half_way_b_to_c": sm["fraction_b_to_c"] >= 0.5,
                      "safety": safety["J1_le_105_every_record"] and safety["J4_le_125_passive"]},
            "per_record": {lab: dict(zip(names, map(float, arr), strict=True)) for lab, arr in
                           {**score, "seed mean": seed_mean, "passive ceiling": b, "causal ceiling": c}.items()}}


def heldout_text(r: Mapping[str, Any]) -> str:
    """The held-out result as Markdown."""
    lines = [f"held-out evaluation of {r['task']} on {r['n_test']} test records ({r['recordings']} recordings), "
             f"{r['n_boot']} bootstrap draws", "",
             "| model | mean score [95 % CI] | paired diff to passive [95 % CI] | fraction (b) -> (c) |",
             "| --- | --- | --- | --- |"]
    p = r["passive"]["score"]
    lines.append(f"| passive {r['passive_level']} (train-tuned) | {p['mean']:.4f} [{p['lo']:.4f}, {p['hi']:.4f}] "
                 "| 0 | - |")
    for lab, s in [*r["per_seed"].items(), ("seed mean", r["seed_mean"])]:
        sc, d = s["score"], s["diff_passive"]
        lines.append(f"| {lab} | {sc['mean']:.4f} [{sc['lo']:.4f}, {sc['hi']:.4f}] | {d['mean']:+.4f} "
                     f"[{d['lo']:+.4f}, {d['hi']:+.4f}] | {s['fraction_b_to_c']:.2f} |")
    sp, sf = r["spread"], r["safety"]
    lines += ["", f"(b) passive ceiling {r['passive_ceiling']['setting']}: {r['passive_ceiling']['mean']:.4f}; "
              f"(c) causal ceiling {r['causal_ceiling']['setting']}: {r['causal_ceiling']['mean']:.4f}",
              f"spread of the seeds' means: min {sp['min']:.4f}, max {sp['max']:.4f}, std {sp['std']:.4f}",
              f"safety: worst record's seed-mean J1/J1_iso {sf['worst_record_seed_mean_J1_iso']:.4f} "
              f"({sf['worst_record']}; the passive's worst {sf['passive_worst_J1_iso']:.4f}), "
              f"records over 1.05: {len(sf['records_over_1.05'])} (the passive {sf['passive_records_over_1.05']}, "
              f"(b) {sf['passive_ceiling_records_over_1.05']}, (c) {sf['causal_ceiling_records_over_1.05']}, "
              f"its worst {sf['causal_ceiling_worst_J1_iso']:.4f}); mean J4/J4_iso {sf['mean_J4_iso']:.4f} "
              f"(passive {sf['passive_mean_J4_iso']:.4f}, limit x 1.25)",
              "goals: " + ", ".join(f"{k} {v}" for k, v in r["goals"].items())]
    return "\n".join(lines)
