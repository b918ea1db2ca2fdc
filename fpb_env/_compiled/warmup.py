"""Compile a kernel in a second process while this one compiles others (a cold cache only).

Numba compiles on one thread per process, under one lock. On a cold cache a command that needs
several large independent kernels (``fpb-env compare``: the simulator's ``run_steps`` for the
energy check of every model, then the measured vector kernel, the largest) can have the second
compiled by a child process on another core meanwhile: :func:`start` spawns it, and
:func:`wait`, called just before the kernel is first needed, waits for the child (saying so on
stderr every ``_progress.INTERVAL`` seconds), after which numba loads the kernel from the cache
the child filled. If the child fails, or was never started, the caller simply compiles the
kernel itself. The child exits when its parent does.

A kernel is warmed up only when the cache folder is usable and holds no index for it yet, so a
warm cache starts nothing. Kernels (``KERNELS``):

``measured``  ``vec_kernel.vec_step_measured_serial``, for ``FPBBridge-v1``'s argument types
              (the batched evaluation's ``MeasuredVectorEnv`` stepping on the calling thread).
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import time

from ._progress import INTERVAL

#: warm-up name -> (the kernel's file stem and name, as in numba's cache index file names)
KERNELS = {"measured": ("vec_kernel", "vec_step_measured_serial")}
_children: dict[str, subprocess.Popen] = {}

CHILD = """
import os, sys, threading, time
parent = int(sys.argv[2])

def watch():  # exit with the parent: a warm-up is worth nothing once it has gone
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(0)

threading.Thread(target=watch, daemon=True).start()
from fpb_env._compiled.warmup import compile_kernel
compile_kernel(sys.argv[1])
"""


def cached(name: str) -> bool:
    """True if the cache folder already holds an index of kernel ``name`` (or has no folder)."""
    from . import CACHE

    folder = CACHE.folder
    if folder is None:
        return True  # nothing to share between processes
    stem, func = KERNELS[name]
    return any(folder.glob(f"{stem}.{func}-*.nbi"))


def start(names) -> list[str]:
    """Spawn one child per kernel of ``names`` not cached yet; returns the names started."""
    started = []
    for name in names:
        if name not in KERNELS:
            raise ValueError(f"warm-up kernel must be one of {sorted(KERNELS)}, got {name!r}")
        if name in _children or cached(name):
            continue
        try:
            _children[name] = subprocess.Popen([sys.executable, "-c", CHILD, name, str(os.getpid())],
                                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL)  # fmt: skip
        except OSError:
            continue  # no second process: the caller compiles it itself
        started.append(name)
    return started


def wait(name: str, stream=None) -> bool:
    """Wait for the warm-up child of ``name`` if one runs; True if it compiled the kernel."""
    child = _children.pop(name, None)
    if child is None:
        return False
    from . import CACHE

    stem, func = KERNELS[name]
    t0 = last = time.perf_counter()
    while child.poll() is None:
        time.sleep(0.1)
        now = time.perf_counter()
        if now - last >= INTERVAL:
            last = now
            line = (f"{CACHE.label}: waiting for {stem}.{func}, compiling in process {child.pid} ... "
                    f"{now - t0:.0f} s so far")  # fmt: skip
            print(line, file=stream if stream is not None else sys.stderr, flush=True)
    return child.returncode == 0


def compile_kernel(name: str) -> None:
    """Compile kernel ``name`` in this process (the child's work; see ``KERNELS``)."""
    if name != "measured":
        raise ValueError(f"warm-up kernel must be one of {sorted(KERNELS)}, got {name!r}")
    import gymnasium

    from ..envs.measured import MeasuredVectorEnv
    from ..sim import checks

    # The argument types do not depend on the bridge; the energy check of the env's model would
    # compile run_steps here too, which the parent compiles anyway.
    checks._state.running = True
    env = MeasuredVectorEnv(1, accumulate=True, **gymnasium.spec("fpb_env/FPBBridge-v1").kwargs)
    env._entry(False)


def running() -> list[str]:
    """The names of the warm-ups whose child still runs."""
    return [n for n, c in _children.items() if c.poll() is None]


def _reap() -> None:  # pragma: no cover  (at exit: no zombie, no orphan)
    for c in _children.values():
        if c.poll() is None:
            c.kill()


atexit.register(_reap)
