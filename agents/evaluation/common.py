"""Moved to :mod:`fpb_env.benchmark.settings`; this path stays (the same module object)."""

import sys

from fpb_env.benchmark import settings as _moved

sys.modules[__name__] = _moved
