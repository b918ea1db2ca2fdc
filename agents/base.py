"""Moved to :mod:`fpb_env.benchmark.controller` (the library's references are controllers of this
base class); this path stays (the same module object) for the classical laws and their users."""

import sys

from fpb_env.benchmark import controller as _moved

sys.modules[__name__] = _moved
