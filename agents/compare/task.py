"""``fpb-env compare --task ID``: a task's whole comparison (:mod:`fpb_env.benchmark.tasks`).

A 1-D task runs the 1-D comparison itself (:mod:`agents.compare.main`) with what the task fixes:

* its env: only the controllers of the task's env id (:func:`task_specs`; the isolated and the
  hinged bridges are kept as references), so ``--task fpb_env/FPBBridge-v1`` runs the device
  controllers and ``--task fpb_env/FPBBridgeFriction-v1`` the friction ones;
* its splits: tuning on the task's training sets (the synthetic Clough-Penzien motions and the
  FEMA P695 far-field set: the comparison's training suite) and the test sets (the paper's
  three records, ``--records`` with no folder, and the near-field set, ``--fema nearfield``;
  ``--fema`` may pick its pulse / no-pulse part);
* its criterion: the v1 criterion, the one the 1-D comparison computes.

The non-causal references of the 1-D comparison are the abutment device's
(:mod:`agents.compare.noncausal`): run for the device task only.

A task with another criterion or other splits (:func:`own_comparison`: the re-centring task, the
yielding piers, the near-field pulses) runs its own comparison, :mod:`agents.compare.task_run`:
its controllers tuned on its training split by its own criterion and ranked by it. A
bidirectional task runs :mod:`agents.compare.main2d`.
"""

from __future__ import annotations

from typing import Any

from fpb_env.benchmark.criterion import record_score
from fpb_env.benchmark.settings import DEVICE_ENV_V1
from fpb_env.benchmark.tasks import TEST_SETS, TRAIN_SETS, Task
from fpb_env.benchmark.tasks import task as get_task
from fpb_env.commands.outputs import UsageError

from .runs import Spec, specs

REFERENCE_RUNS = ("isolated", "hinged")


def task_specs(tk: Task) -> list[Spec]:
    """The comparison's controllers on the task's env id, and the isolated and hinged bridges."""
    return [sp for sp in specs() if sp.env_id == tk.env_id or sp.name in REFERENCE_RUNS]


def own_comparison(tk: Task) -> bool:
    """Whether the 1-D task ``tk`` runs its own comparison (:mod:`agents.compare.task_run`): its
    criterion is not v1's, or its record splits are not the 1-D comparison's."""
    return not tk.bidirectional and (tk.score is not record_score or tuple(tk.train) != TRAIN_SETS
                                     or tuple(tk.test) != TEST_SETS)  # fmt: skip


def configure_1d(args: Any) -> Task:
    """The task of ``args.task``; for a task of the 1-D comparison, ``args`` set to its comparison
    (module doc: ``records``, ``fema``, ``no_oracle`` and ``task_specs``); a bidirectional task or
    one of :func:`own_comparison` is returned as it is. Raises ``ValueError`` (the unknown id,
    ``--records``)."""
    tk = get_task(args.task)
    if tk.bidirectional or own_comparison(tk):
        return tk
    if args.records is not None or args.all_files:
        raise UsageError("--records: --task fixes its test records (the paper's three and the FEMA P695 "
                         "near-field set; --fema picks the near-field set's part)")  # fmt: skip
    args.records = []  # the paper's three records, shipped with the package
    args.fema = args.fema or "nearfield"
    if tk.env_id != DEVICE_ENV_V1:
        args.no_oracle = True  # the non-causal references are the device's
    args.task_specs = task_specs(tk)
    return tk


def read_tuned(arg: str) -> dict:
    """The ``--tuned`` file's parameters (a JSON object); ``UsageError`` naming the flag otherwise."""
    import json

    from fpb_env.commands.outputs import check_input_file

    path = check_input_file(arg, "--tuned")
    try:
        tuned = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"--tuned {arg!r} is not a tuned-parameters JSON: {exc}") from exc
    if not isinstance(tuned, dict):
        raise UsageError(f"--tuned {arg!r} is not a tuned-parameters JSON (not an object)")
    return tuned

