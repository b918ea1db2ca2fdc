"""Moved to :mod:`fpb_env.benchmark.batch`; this path stays (the same module object)."""

import sys

from fpb_env.benchmark import batch as _moved

sys.modules[__name__] = _moved
