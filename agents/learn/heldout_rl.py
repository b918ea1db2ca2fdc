"""The held-out evaluation of saved SB3 policies (``fpb-env train`` runs, e.g. the zero-head PPO
of ``agents/hyperparams/ppo_zero.yml``) on a task's test records, in the table of
:func:`agents.learn.heldout.heldout`: the same passive, ceilings, intervals and safety lines.

Each policy is loaded with :func:`fpb_env.benchmark.policy.load_policy` (its ``VecNormalize``
statistics and action map applied) and run, batched, on the task's env id with the evaluation's
settings (the references' window), as the residual laws are. ``python -m agents.learn
evaluate-rl --task ID --policies RUN/best_model/best_model.zip ... --passive LEVEL``.

Units: scores and ratios [-].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, run_batch
from fpb_env.benchmark.criterion import inverse
from fpb_env.benchmark.tasks import Task

from ..compare.runs import recording_of
from ..compare.stats import N_BOOT, cluster_bootstrap, paired
from ..headroom.grids import causal
from ..headroom.grids import passive as passive_grid
from ..passive import ConstantFriction, ConstantLevel
from .heldout import _best_on


def heldout_policies(task: Task, test: Sequence, refs: Mapping, passive: float, policies: Mapping[str, Any],
                     *, n_boot: int = N_BOOT, log=print) -> dict[str, Any]:  # fmt: skip
    """The held-out table of ``policies`` (``{seed label: controller}``) against the passive
    level ``passive`` of the task's channel, the two ceilings and the safety lines."""
    if task.channel not in ("friction", "device"):
        raise ValueError(f"task {task.env_id!r}: the policies' table is for a friction or device task")
    names = [g.name for g in test]
    clusters = [recording_of(g) for g in test]
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test)))
    const = ConstantFriction if task.channel == "friction" else ConstantLevel

    def measure(eps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sc = np.array([task.score(e.measures, refs[e.record]) for e in eps])
        j1 = np.array([e.measures["J1"] * inverse(refs[e.record]["isolated"]["J1"]) for e in eps])
        j4 = np.array([e.measures["J4"] * inverse(refs[e.record]["isolated"]["J4"]) for e in eps])
        return sc, j1, j4

    res = {"passive": measure(run_batch(const, test, params={"level": passive}, runner=runner))}
    for lab, pol in policies.items():
        res[lab] = measure(run_batch(pol, test, runner=runner))
    log("policies and passive on test: " + ", ".join(f"{k} {v[0].mean():.4f}" for k, v in res.items()))
    flat = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test)), accumulate=False)
    b_label, b, b_j1 = _best_on(task, test, refs, passive_grid(task.channel, task.env_id), flat)
    c_label, c, c_j1 = _best_on(task, test, refs, causal(task.channel, task.env_id), flat)
    seeds = list(policies)
    seed_mean = np.mean([res[s][0] for s in seeds], axis=0)
    keyed = {k: {(n,): float(v) for n, v in zip(names, arr, strict=True)}
             for k, arr in {**{k: v[0] for k, v in res.items()}, "seed mean": seed_mean}.items()}  # fmt: skip
    cl = {(n,): r for n, r in zip(names, clusters, strict=True)}

    def row(lab: str) -> dict[str, Any]:
        m = float(np.mean(list(keyed[lab].values())))
        return {"score": cluster_bootstrap(list(keyed[lab].values()), clusters, n_boot),
                "diff_passive": paired(keyed[lab], keyed["passive"], cl, n_boot),
                "fraction_b_to_c": (b.mean() - m) / (b.mean() - c.mean()) if b.mean() > c.mean() else float("nan")}

    j1_sm = np.mean([res[s][1] for s in seeds], axis=0)
    j4_mean = float(np.mean([res[s][2] for s in seeds]))
    means = np.array([res[s][0].mean() for s in seeds])
    safety = {"worst_record_seed_mean_J1_iso": float(j1_sm.max()), "worst_record": names[int(np.argmax(j1_sm))],
              "records_over_1.05": [n for n, v in zip(names, j1_sm, strict=True) if v > 1.05],
              "passive_worst_J1_iso": float(res["passive"][1].max()),
              "passive_records_over_1.05": int(np.sum(res["passive"][1] > 1.05)),
              "causal_ceiling_worst_J1_iso": float(c_j1.max()),
              "causal_ceiling_records_over_1.05": int(np.sum(c_j1 > 1.05)),
              "passive_ceiling_records_over_1.05": int(np.sum(b_j1 > 1.05)),
              "mean_J4_iso": j4_mean, "passive_mean_J4_iso": float(res["passive"][2].mean())}  # fmt: skip
    sm = row("seed mean")
    return {"task": task.env_id, "n_test": len(test), "recordings": len(set(clusters)), "n_boot": int(n_boot),
            "passive_level": float(passive),
            "passive": {"score": cluster_bootstrap(res["passive"][0], clusters, n_boot)},
            "passive_ceiling": {"setting": b_label, "mean": float(b.mean())},
            "causal_ceiling": {"setting": c_label, "mean": float(c.mean())},
            "per_seed": {s: row(s) for s in seeds}, "seed_mean": sm,
            "spread": {"min": float(means.min()), "max": float(means.max()),
                       "std": float(means.std(ddof=1)) if len(means) > 1 else 0.0},
            "safety": safety,
            "goals": {"diff_interval_below_0": sm["diff_passive"]["hi"] < 0.0,
                      "half_way_b_to_c": sm["fraction_b_to_c"] >= 0.5,
                      "safety": safety["worst_record_seed_mean_J1_iso"] <= 1.05
                      and j4_mean <= 1.25 * safety["passive_mean_J4_iso"]},
            "per_record": {k: dict(zip(names, map(float, arr), strict=True)) for k, arr in
                           {**{k: v[0] for k, v in res.items()}, "seed mean": seed_mean}.items()}}
