"""Learning on the control suite's tasks with room (issue 22, section 3).

* :mod:`~agents.learn.law` -- the residual friction law: the train-tuned passive plus a learned
  correction (``theta = 0`` is the passive);
* :mod:`~agents.learn.search` -- CMA-ES over its weights, one batched call per generation,
  selection on validation, resumable;
* :mod:`~agents.learn.heldout` -- the held-out evaluation on the task's test records;
* :mod:`~agents.learn.cli` -- ``python -m agents.learn search|evaluate``.
"""

from .law import FEATURES, ResidualFrictionLaw, load_law
from .search import evaluate, load_state, run_search

__all__ = ["FEATURES", "ResidualFrictionLaw", "load_law", "evaluate", "load_state", "run_search"]
