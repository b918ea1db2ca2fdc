"""Moved to :mod:`fpb_env.benchmark.cache`; this path stays (the same module object)."""

import sys

from fpb_env.benchmark import cache as _moved

sys.modules[__name__] = _moved
