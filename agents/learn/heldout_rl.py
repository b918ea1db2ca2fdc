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

from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, run_batch
from fpb_env.benchmark.tasks import Task

from ..compare.stats import N_BOOT
from ..passive import ConstantFriction, ConstantLevel
from .heldout import measures, table


def heldout_policies(task: Task, test: Sequence, refs: Mapping, passive: float, policies: Mapping[str, Any],
                     *, n_boot: int = N_BOOT, log=print) -> dict[str, Any]:  # fmt: skip
    """The held-out table (:func:`agents.learn.heldout.table`) of ``policies`` (``{seed label:
    controller}``) against the passive level ``passive`` of the task's channel."""
    if task.channel not in ("friction", "device"):
        raise ValueError(f"task {task.env_id!r}: the policies' table is for a friction or device task")
    runner = BatchRunner(task.env_id, None, min(MAX_ROWS, len(test)))
    const = ConstantFriction if task.channel == "friction" else ConstantLevel
    res = {"passive": measures(task, refs, run_batch(const, test, params={"level": passive}, runner=runner))}
    for lab, pol in policies.items():
        res[lab] = measures(task, refs, run_batch(pol, test, runner=runner))
    return table(task, test, refs, passive, res, n_boot=n_boot, log=log)
