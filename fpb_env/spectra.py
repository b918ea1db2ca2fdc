"""Moved to :mod:`fpb_env.motion.spectra`; this path stays (the same module object) until 1.0."""

import sys

from .motion import spectra as _moved

sys.modules[__name__] = _moved
