"""Moved to :mod:`fpb_env.benchmark.single`; this path stays (the same module object)."""

import sys

from fpb_env.benchmark import single as _moved

sys.modules[__name__] = _moved
