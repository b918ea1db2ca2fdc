"""Moved to :mod:`fpb_env.motion.records`; this path stays (the same module object) until 1.0."""

import sys

from .motion import records as _moved

sys.modules[__name__] = _moved
