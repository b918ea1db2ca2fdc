"""Non-causal references: what a controller could reach if it knew the record in advance.

* :func:`oracle_constant` -- the best constant device level of each record (grid 0..1 step
  0.01, then a golden-section refinement; :mod:`~agents.oracle.constant`);
* :func:`clairvoyant_schedule` -- ``K`` = 10 equal time segments of level per record,
  optimised by CMA-ES from the oracle constant (:mod:`~agents.oracle.clairvoyant`);
* :class:`LevelSchedule` -- the time-indexed levels as a controller that runs through
  :func:`agents.evaluation.run_batch` (:mod:`~agents.oracle.schedule`);
* :func:`run_searches` -- many per-record searches in one batched stream
  (:mod:`~agents.oracle.search`); :class:`CMAES` (:mod:`~agents.oracle.cmaes`).

Both references are bounds, not controllers: no causal law can know the record's future. The
comparison prints them beside the controllers, marked non-causal. Results can be cached on disk
(:class:`agents.evaluation.ResultCache`), keyed by the record's digest and every setting.
"""

from .clairvoyant import BUDGET, SEGMENTS, clairvoyant_schedule
from .cmaes import CMAES
from .constant import GRID, oracle_constant
from .schedule import LevelSchedule
from .search import run_searches

__all__ = ["BUDGET", "CMAES", "GRID", "SEGMENTS", "LevelSchedule", "clairvoyant_schedule", "oracle_constant",
           "run_searches"]
