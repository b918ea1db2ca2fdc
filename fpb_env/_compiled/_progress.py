"""Progress of a cold compilation on stderr: which kernels compile, and the seconds so far.

A cold start compiles for tens of seconds in which nothing else happens. ``CompileProgress``
listens to numba's ``numba:compile`` events for the functions of one folder (the others,
numba's own overloads, only count towards the time of the kernel that needs them) and

* at the end of each outermost compilation prints ``<label>: compiled <kernel> in <s> s``;
* while one runs, a daemon thread prints ``<label>: compiling <kernel> [<- caller ...]
  (<s> s so far)`` every ``interval`` seconds (5 s), so stderr is never silent for longer.

A warm cache compiles nothing, so it fires no event and prints nothing. Numba compiles under
one lock per process, so one compilation stack is active at a time; the thread only reads it.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

INTERVAL = 5.0  # [s] between two "compiling ..." lines of one compilation (the brief: <= 10 s)


class CompileProgress:
    """The progress lines of the compilations of the functions ``owns`` accepts.

    Parameters
    ----------
    label : str
        Prefix of every line (``"fpb_env"``).
    owns : callable
        ``owns(py_file) -> bool``: True for the source files whose functions are reported.
    stream : file, optional
        Where the lines go (default ``sys.stderr`` at the time of writing).
    interval : float
        Seconds [s] between two lines while one compilation runs.
    clock : callable
        The time source [s] (tests pass a fake one).
    """

    def __init__(self, label: str, owns: Callable[[str], bool], stream: TextIO | None = None,
                 interval: float = INTERVAL, clock: Callable[[], float] = time.perf_counter) -> None:  # fmt: skip
        self.label = label
        self.owns = owns
        self.stream = stream
        self.interval = float(interval)
        self.clock = clock
        self.stack: list[tuple[str, float]] = []  # (kernel name, start time) of the owned compiles
        self.total = 0.0  # [s] of outermost compilations so far
        self.compiled: list[tuple[str, float]] = []  # (kernel, seconds) of each outermost one
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None

    # --- the events -------------------------------------------------------------------------
    def kernel_name(self, dispatcher) -> str | None:
        """``module.function`` of an owned dispatcher, None for anyone else's."""
        func = getattr(dispatcher, "py_func", None)
        code = getattr(func, "__code__", None)
        if code is None or not self.owns(code.co_filename):
            return None
        module = getattr(func, "__module__", "") or ""
        return f"{module.rsplit('.', 1)[-1]}.{func.__name__}"

    def start(self, name: str) -> None:
        """An owned compilation of ``name`` starts."""
        with self._lock:
            self.stack.append((name, self.clock()))
        if self._thread is None and self.interval > 0:
            self._thread = threading.Thread(target=self._tick, name=f"{self.label}-compile-progress", daemon=True)
            self._thread.start()
        self._wake.set()

    def end(self, name: str) -> None:
        """An owned compilation of ``name`` ends (successfully or not)."""
        with self._lock:
            for i in range(len(self.stack) - 1, -1, -1):
                if self.stack[i][0] == name:
                    _, t0 = self.stack.pop(i)
                    break
            else:
                return
            outermost = not self.stack
            dt = self.clock() - t0
            if outermost:
                self.total += dt
                self.compiled.append((name, dt))
        if outermost:
            self._write(f"{self.label}: compiled {name} in {dt:.1f} s ({len(self.compiled)} kernel(s), "
                        f"{self.total:.0f} s so far)")  # fmt: skip

    # --- the lines --------------------------------------------------------------------------
    def status(self) -> str | None:
        """The line for the compilation running now, or None when none runs."""
        with self._lock:
            if not self.stack:
                return None
            names = [n for n, _ in reversed(self.stack)]
            t_out = self.stack[0][1]
        elapsed = self.total + self.clock() - t_out
        chain = names[0] + (f" (for {' <- '.join(names[1:])})" if len(names) > 1 else "")
        return f"{self.label}: compiling {chain} ... {elapsed:.0f} s so far"

    def _write(self, line: str) -> None:
        stream = self.stream if self.stream is not None else sys.stderr
        try:
            print(line, file=stream, flush=True)
        except (OSError, ValueError):  # a closed stream at exit: progress is not worth a crash
            pass

    def _tick(self) -> None:
        while True:
            self._wake.wait()  # sleeps while nothing compiles
            self._wake.clear()
            while True:
                time.sleep(self.interval)
                line = self.status()
                if line is None:
                    break
                self._write(line)


def listener(progress: CompileProgress):
    """A numba event listener that drives ``progress`` from the ``numba:compile`` events."""
    from numba.core import event

    class CompileEvents(event.Listener):
        def on_start(self, ev):
            name = progress.kernel_name(ev.data.get("dispatcher") if isinstance(ev.data, dict) else None)
            if name is not None:
                progress.start(name)

        def on_end(self, ev):
            name = progress.kernel_name(ev.data.get("dispatcher") if isinstance(ev.data, dict) else None)
            if name is not None:
                progress.end(name)

    return CompileEvents()
