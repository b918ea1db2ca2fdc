"""A progress bar for the long commands: tqdm when it is installed, otherwise a silent stand-in."""

from __future__ import annotations

from typing import Any


class _Silent:
    """The part of tqdm's interface the commands use, doing nothing."""

    def __enter__(self) -> _Silent:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def update(self, n: int = 1) -> None:
        """Advance the bar (nothing to show)."""

    def set_postfix_str(self, s: str = "") -> None:
        """Label the bar (nothing to show)."""


def progress_bar(total: int, desc: str, unit: str) -> Any:
    """``tqdm(total=..., desc=..., unit=...)``, or a silent stand-in without tqdm."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _Silent()
    return tqdm(total=total, desc=desc, unit=unit)


class Heartbeat:
    """Print a line at least every ``every`` seconds while a long step runs: ``say(line)``
    prints and restarts the clock; a daemon thread prints ``label`` with the seconds elapsed
    when nothing was said for ``every`` seconds (a phase with few, long tasks never goes silent).

    Parameters
    ----------
    label : str
        What is running, e.g. ``"fragility-short: 3/5 tasks"`` (:meth:`set` changes it).
    every : float
        The longest silence [s].
    log : callable
        Prints one line (default ``print`` with flush).
    """

    def __init__(self, label: str, every: float = 10.0, log: Any = None) -> None:
        import threading

        self.label, self.every = label, float(every)
        self._log = log or (lambda s: print(s, flush=True))
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._t0 = self._last = _now()
        self._thread = threading.Thread(target=self._beat, name="heartbeat", daemon=True)

    def __enter__(self) -> Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def set(self, label: str) -> None:
        """What the next heartbeat names."""
        self.label = label

    def say(self, line: str) -> None:
        """Print ``line`` now (the silence restarts)."""
        with self._lock:
            self._log(line)
            self._last = _now()

    def _beat(self) -> None:
        while not self._stop.wait(max(0.05, self.every - (_now() - self._last))):
            with self._lock:
                if _now() - self._last >= self.every:
                    self._log(f"  ... {self.label}, {_now() - self._t0:.0f} s")
                    self._last = _now()


def _now() -> float:
    import time

    return time.monotonic()
