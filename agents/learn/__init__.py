"""Learning on the control suite's tasks with room (issue 22, section 3).

* :mod:`~agents.learn.law` -- the residual friction law: the train-tuned passive plus a learned
  correction (``theta = 0`` is the passive); :func:`~agents.learn.law.law_class` picks a
  task channel's law;
* :mod:`~agents.learn.device_law` -- the residual device law, its twin on the abutment device
  (the yielding-pier task);
* :mod:`~agents.learn.search` -- CMA-ES over its weights, one batched call per generation,
  selection on validation, resumable;
* :mod:`~agents.learn.heldout` -- the held-out evaluation on the task's test records;
* :mod:`~agents.learn.cli` -- ``python -m agents.learn search|evaluate``.
"""

from .device_law import DEVICE_FEATURES, ResidualDeviceLaw
from .law import FEATURES, ResidualFrictionLaw, law_class, load_law
from .search import evaluate, load_state, run_search

__all__ = ["FEATURES", "DEVICE_FEATURES", "ResidualFrictionLaw", "ResidualDeviceLaw", "law_class", "load_law",
           "evaluate", "load_state", "run_search"]
