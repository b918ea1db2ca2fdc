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
