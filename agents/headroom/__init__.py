"""The headroom of a task (issue 22): how far a causal law tuned on the test records gets below the
best passive setting, beside the training-tuned passive and the non-causal oracle.

* :mod:`~agents.headroom.laws` -- the structured causal laws (ratchets, state feedback, release
  after the strong shaking);
* :mod:`~agents.headroom.grids` -- the passive and causal grids and the tasks' record sets;
* :mod:`~agents.headroom.table` -- :func:`headroom`, the four rows with their intervals;
* :mod:`~agents.headroom.twod` -- the same table on record pairs (the bidirectional task);
* :mod:`~agents.headroom.cli` -- ``fpb-env compare --headroom --task ID``.
"""

from .grids import PASSIVE, Candidate, causal, load_split, passive
from .laws import DeviceLaw, FrictionLaw, PairLaw, StructuredLaw
from .table import ROWS, headroom, table_text

__all__ = ["PASSIVE", "ROWS", "Candidate", "DeviceLaw", "FrictionLaw", "PairLaw", "StructuredLaw", "causal", "headroom",
           "load_split", "passive", "table_text"]
