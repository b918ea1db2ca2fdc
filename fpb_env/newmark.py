"""Moved to :mod:`fpb_env.sim.newmark`; this path stays (the same module object) until 1.0."""

import sys

from .sim import newmark as _moved

sys.modules[__name__] = _moved
