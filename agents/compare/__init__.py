"""``fpb-env compare``: every controller on the same test records and seeds, J1-J10, goal checks.

    fpb-env compare --records --fema nearfield --out /tmp/compare
    fpb-env compare                     # short run on built-in synthetic motions (< 1 min)
    fpb-env compare --headroom --task fpb_env/FPBBridgeRecentre-v0 --out headroom.json  # agents.headroom
    fpb-env compare --task fpb_env/FPBBridge2D-v0 --fema nearfield  # a task's comparison (agents.compare.task)
    fpb-env compare --task fpb_env/FPBBridgeYield-v0 --cache results/cache  # by its own criterion (task_run)

Controllers: the conventional bridge (a simulated baseline, no device), the isolated and hinged
bridges (device levels 0 and 1), a passive device at every constant level of
``passive.CONSTANT_LEVELS``, passive-low/high bearing friction, the semi-active laws of
:mod:`agents.semi_active`, and RL policies (``--rl PATH ...`` via ``agents.rl.load_policy``;
paths differing only by a ``seed<k>`` part are seeds of one agent, reported as the mean over
seeds with min/max/std). Each tuned controller's parameters and the best constant level are
chosen by :func:`agents.evaluation.tune` on the **training suite** (synthetic Clough-Penzien
motions + the FEMA P695 far-field set; never a test record), cached in ``tuned.json``
(reuse with ``--tuned FILE``). Test records: the paper's three (``fpb_env.analysis.paper.paper_records``:
El Centro at time factor 0.5, Kobe, Mexico; ``--records`` with no folder takes the ones shipped with
the package, ``--records DIR`` those of a folder holding all three), the FEMA P695 near-field set
(``--fema nearfield``) and the records of any other ``--records`` folder. With no ``--records`` and
no ``--fema``, the short run on synthetic motions. Relative paths, the default ``models/`` of the
RL runs included, are relative to the current directory.

Criteria: :mod:`fpb_env.analysis.metrics` (J1-J8 normalised by the conventional, ``_conv``, and by the
isolated bridge, ``_iso``; J9 abutment force / W; J10 device dissipation / input energy) and
the mean criterion ``score`` of :mod:`agents.evaluation`, ``(J1_iso + J3_iso + J9/J9_hinged)/3``.
Goals, checked for the best (lowest mean score) semi-active or RL controller over all test
records: pier shear <= the isolated bridge's on every record (J1_iso <= 1); DB <= 1/4 of the
isolated bridge's on every record (J3_iso <= 0.25); abutment force <= 1/2 of the hinged
bridge's on every record; mean score below the best constant level's; and the RL agent's mean
score <= the best classical semi-active controller's.

Outputs in ``--out``: ``summary.md``, ``per_record.csv``, ``summary.csv``, ``results.json``,
``tuned.json`` (unless ``--tuned``), ``criteria.png``, ``history_<record>.png``; existing files
are never overwritten without ``--overwrite``.

``--task ID`` runs a task's comparison (:mod:`~agents.compare.task`; the bidirectional task's:
:mod:`~agents.compare.main2d`, :mod:`~agents.compare.runs2d`; a task with its own criterion or
splits -- re-centring, yielding piers, near-field pulses --, ranked by that criterion:
:mod:`~agents.compare.task_run`, :mod:`~agents.compare.task_grids`).

Modules: :mod:`~agents.compare.runs` (controllers, record sets, tuning, evaluation),
:mod:`~agents.compare.goals`, :mod:`~agents.compare.report` (tables, CSV),
:mod:`~agents.compare.figures` and :mod:`~agents.compare.main` (the command).
"""

from .figures import figures, pareto
from .goals import goal_checks
from .main import main, parse
from .noncausal import noncausal
from .report import COLS, goals_text, stats_text, table_text
from .rl_runs import aggregate_rl, expand_paths, rl_runs
from .runs import (
    DEV,
    FRI,
    Spec,
    evaluate_all,
    histories,
    recording_of,
    specs,
    test_sets,
    training_suite,
    tune_all,
)
from .stats import cluster_bootstrap, paired, score_stats

__all__ = ["COLS", "DEV", "FRI", "Spec", "aggregate_rl", "cluster_bootstrap", "evaluate_all", "expand_paths",
           "figures", "goal_checks", "goals_text", "histories", "main", "noncausal", "paired", "pareto", "parse",
           "recording_of", "rl_runs", "score_stats", "specs", "stats_text", "table_text", "test_sets",
           "training_suite", "tune_all"]
