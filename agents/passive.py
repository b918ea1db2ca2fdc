"""Passive baselines: constant device levels, constant bearing friction, the conventional bridge.

The controllers and the conventional bridge moved to the library, :mod:`fpb_env.benchmark.passive`
(the benchmark's references are constant levels); they stay importable here. What stays is the
comparison's sweep of constant levels, :data:`CONSTANT_LEVELS`.

Levels are normalised [-].
"""

from fpb_env.benchmark.passive import (
    ConstantFriction,
    ConstantLevel,
    conventional_result,
    friction_high,
    friction_low,
    hinged,
    isolated,
)

__all__ = ["CONSTANT_LEVELS", "ConstantFriction", "ConstantLevel", "conventional_result", "friction_high",
           "friction_low", "hinged", "isolated"]

#: constant device levels swept by the comparison (fractions of the 15.4 MN capacity)
CONSTANT_LEVELS = (0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
