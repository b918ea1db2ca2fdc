"""Moved to :mod:`fpb_env.motion.synthetic`; this path stays (the same module object) until 1.0."""

import sys

from .motion import synthetic as _moved

sys.modules[__name__] = _moved
