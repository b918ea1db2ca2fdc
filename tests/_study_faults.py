"""A controller whose first construction in a worker kills that process (a worker that dies
mid-task), for the Ray executor's retry test; later constructions, and those in the driver (the
study's validation builds each controller once there), are the constant level."""

from __future__ import annotations

import os
import time
from pathlib import Path

from agents.passive import ConstantLevel


class DieOnce(ConstantLevel):
    """ConstantLevel, but the first build outside the process ``driver`` (no ``marker`` file yet)
    creates ``marker`` and exits."""

    def __init__(self, env=None, level: float = 0.1, marker: str = "", driver: int = 0, **layout):
        if marker and os.getpid() != driver and not Path(marker).exists():
            Path(marker).write_text(str(os.getpid()))
            os._exit(1)  # the worker dies: no exception, no cleanup
        super().__init__(env, level, **layout)


class SlowConstant(ConstantLevel):
    """ConstantLevel that takes ``delay`` seconds to build (once per task): a study of these is
    still running seconds after its first progress line, however fast the machine and its cache."""

    def __init__(self, env=None, level: float = 0.0, delay: float = 0.0, **layout):
        time.sleep(delay)
        super().__init__(env, level, **layout)
