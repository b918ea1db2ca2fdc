"""Moved to :mod:`fpb_env.benchmark.fast_policy`; this path stays (the same module object)."""

import sys

from fpb_env.benchmark import fast_policy as _moved

sys.modules[__name__] = _moved
