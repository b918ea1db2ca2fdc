"""Moved to :mod:`fpb_env.analysis.paper`; this path stays (the same module object) until 1.0."""

import sys

from .analysis import paper as _moved

sys.modules[__name__] = _moved
