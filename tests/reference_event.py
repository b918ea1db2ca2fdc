"""Moved to :mod:`fpb_env.analysis.reference` (the independent event-driven reference solver).

This path stays for the tests' imports (``from reference_event import ...`` and
``from tests.reference_event import ...``).
"""

from fpb_env.analysis.reference import capacity, peak_abs, piecewise_linear, simulate_event_driven

__all__ = ["simulate_event_driven", "peak_abs", "capacity", "piecewise_linear"]
