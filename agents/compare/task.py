"""``fpb-env compare --task ID``: a task's whole comparison (:mod:`fpb_env.benchmark.tasks`).

A 1-D task runs the 1-D comparison itself (:mod:`agents.compare.main`) with what the task fixes:

* its env: only the controllers of the task's env id (:func:`task_specs`; the isolated and the
  hinged bridges are kept as references), so ``--task fpb_env/FPBBridge-v1`` runs the device
  controllers and ``--task fpb_env/FPBBridgeFriction-v1`` the friction ones;
* its splits: tuning on the task's training sets (the synthetic Clough-Penzien motions and the
  FEMA P695 far-field set: the comparison's training suite) and the test sets (the paper's
  three records, ``--records`` with no folder, and the near-field set, ``--fema nearfield``;
  ``--fema`` may pick its pulse / no-pulse part);
* its criterion: the v1 criterion, the one the 1-D comparison computes. A task with another
  criterion (re-centring: the residual term) is refused by name, pointing to ``--headroom``,
  rather than ranked by a criterion that is not its own.

The non-causal references of the 1-D comparison are the abutment device's
(:mod:`agents.compare.noncausal`): run for the device task only.

A bidirectional task runs :mod:`agents.compare.main2d`.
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


def configure_1d(args: Any) -> Task:
    """The task of ``args.task``; for a 1-D task, ``args`` set to its comparison (module doc:
    ``records``, ``fema``, ``no_oracle`` and ``task_specs``). Raises ``ValueError`` (the
    unknown id, a criterion the 1-D comparison does not compute, ``--records``)."""
    tk = get_task(args.task)
    if tk.bidirectional:
        return tk
    if tk.score is not record_score:
        raise UsageError(f"--task {tk.env_id!r}: its criterion ({tk.criterion}) is not the v1 criterion that the "
                         "1-D comparison ranks by; its headroom table: fpb-env compare --headroom --task "
                         f"{tk.env_id}")  # fmt: skip
    if tuple(tk.train) != TRAIN_SETS or tuple(tk.test) != TEST_SETS:
        raise UsageError(f"--task {tk.env_id!r}: its record sets (train {tk.train}, test {tk.test}) are not the "
                         "1-D comparison's; its headroom table: --headroom")  # fmt: skip
    if args.records is not None or args.all_files:
        raise UsageError("--records: --task fixes its test records (the paper's three and the FEMA P695 "
                         "near-field set; --fema picks the near-field set's part)")  # fmt: skip
    args.records = []  # the paper's three records, shipped with the package
    args.fema = args.fema or "nearfield"
    if tk.env_id != DEVICE_ENV_V1:
        args.no_oracle = True  # the non-causal references are the device's
    args.task_specs = task_specs(tk)
    return tk
