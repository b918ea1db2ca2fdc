"""Moved to :mod:`fpb_env.motion.suites`; this path stays (the same module object) until 1.0."""

import sys

from .motion import suites as _moved

sys.modules[__name__] = _moved
