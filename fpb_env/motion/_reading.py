"""Reading record files of any size: the size check first, progress for big files, streamed values.

A record file is checked against a size limit before it is read (``DEFAULT_MAX_FILE_BYTES``,
1 GiB, about 60 million samples of a one-value-per-line file; ``max_bytes=`` raises it), so that
a wrong file ends in a ``ValueError`` naming the file, its size and the keyword, not in minutes of
silent parsing. Files over ``PROGRESS_BYTES`` (32 MiB) report their progress on stderr.

The values of a one-value-per-line file are streamed: numpy's C parser reads them a block of
lines at a time after the ``#`` header lines, so the memory is that of the float64 result plus a
block, not of a list of Python lines and floats (a 270 MB file took 6 GB and 39 s that way).
Any block the fast parser cannot take (a ``#`` or blank line, a second value, a word, a
non-finite value) sends the file to the line-by-line parser of :mod:`fpb_env.motion.records`,
which reads it as before and names the line of an error.
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..sim.limits import format_bytes

DEFAULT_MAX_FILE_BYTES = 2**30  # [bytes]
PROGRESS_BYTES = 32 * 2**20  # [bytes]: bigger files report their progress on stderr
_REPORT_EVERY = 5.0  # [s] between progress lines
_CHUNK_BYTES = 2**24  # [bytes] parsed at a time


def check_file(path: Path, max_bytes: int | None) -> int:
    """The size of the record file ``path`` [bytes], refused when missing, empty or over the limit.

    Parameters
    ----------
    path : Path
        The file.
    max_bytes : int, optional
        The largest size accepted [bytes] (None: ``DEFAULT_MAX_FILE_BYTES``, 1 GiB).

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        An empty file, a file over the limit, or a ``max_bytes`` that is not a positive integer.
    """
    if max_bytes is None:
        limit = DEFAULT_MAX_FILE_BYTES
    elif isinstance(max_bytes, bool) or not isinstance(max_bytes, int | np.integer) or max_bytes < 1:
        raise ValueError(f"max_bytes must be a positive integer number of bytes, got {max_bytes!r}")
    else:
        limit = int(max_bytes)
    if not path.is_file():
        raise FileNotFoundError(f"no such record file: {path}")
    size = path.stat().st_size
    if size == 0:
        raise ValueError(f"{path}: the file is empty")
    if size > limit:
        raise ValueError(
            f"{path}: the file is {format_bytes(size)}, over the limit of {format_bytes(limit)} for a record "
            f"file; pass max_bytes={size} (or more) to load it"
        )
    return size


class _Progress:
    """Lines ``loading <file>: 40 % of 257 MiB, 3.1 s`` on stderr, at most every 5 s, for a big file."""

    def __init__(self, path: Path, size: int, enabled: bool | None):
        self.on = size > PROGRESS_BYTES if enabled is None else bool(enabled)
        self.path, self.size, self.t0 = path, size, time.perf_counter()
        self.last = self.t0
        if self.on:
            print(f"loading {path} ({format_bytes(size)}) ...", file=sys.stderr, flush=True)

    def update(self, done: int) -> None:
        now = time.perf_counter()
        if self.on and now - self.last >= _REPORT_EVERY:
            self.last = now
            print(f"loading {self.path}: {100 * done / self.size:.0f} % of {format_bytes(self.size)}, "
                  f"{now - self.t0:.1f} s", file=sys.stderr, flush=True)  # fmt: skip

    def done(self, n_values: int) -> None:
        if self.on:
            print(f"loaded {self.path}: {n_values} values in {time.perf_counter() - self.t0:.1f} s",
                  file=sys.stderr, flush=True)  # fmt: skip


def _fast_values(data: bytes) -> np.ndarray | None:
    """The values of whole lines ``data``, one a line, by numpy's C parser; None where it cannot say
    (a ``#``, a blank line, two values on a line, a word, a non-finite value)."""
    # every line must hold something: numpy reads a block of blank lines as -1.0, and a blank line
    # would hide a line of two values from the count below (the line-by-line parser skips them)
    squeezed = data.translate(None, b" \t\r\f\v")
    if (b"#" in squeezed or b"\n\n" in squeezed or squeezed.startswith(b"\n") or not squeezed
            or (squeezed.endswith(b"\n") and not data.endswith(b"\n"))):  # fmt: skip
        return None
    n_lines = data.count(b"\n") + (not data.endswith(b"\n"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)  # numpy's "could not be read to its end"
            values = np.fromstring(data, dtype=np.float64, sep=" ")
    except (ValueError, DeprecationWarning):
        return None
    if values.size != n_lines or not np.isfinite(values).all():
        return None
    return values


def read_single_column(path: Path, size: int, progress: bool | None,
                       slow: Callable[[Path], tuple[np.ndarray, list[tuple[int, str]], Exception | None]]
                       ) -> tuple[np.ndarray, list[tuple[int, str]], Exception | None]:  # fmt: skip
    """The values, the ``#`` lines and the first error of a one-value-per-line file.

    The leading ``#`` and blank lines are the header; the rest is parsed in blocks of whole lines
    (``_CHUNK_BYTES``) by numpy's C parser, so that the memory is the result's and a block's.

    Parameters
    ----------
    path : Path
        The file (already checked by :func:`check_file`).
    size : int
        Its size [bytes], for the progress lines.
    progress : bool, optional
        Report progress on stderr (None: for files over ``PROGRESS_BYTES``).
    slow : callable
        The line-by-line parser, ``slow(path) -> (values, numbered comment lines, first error or None)``,
        used when the fast one meets a line it cannot take; it names the line of the error.

    Returns
    -------
    (ndarray, list of (int, str), Exception or None)
        The values as written (float64, before any unit conversion), the ``#`` lines with their
        line numbers, and the error to raise once the header is checked (None: the values are good).
    """
    bar = _Progress(path, size, progress)
    comments: list[tuple[int, str]] = []
    parts: list[np.ndarray] = []
    with open(path, "rb") as fh:
        pos = 0
        for lineno, line in enumerate(iter(fh.readline, b""), start=1):
            text = line.strip()
            if text and not text.startswith(b"#"):
                break
            pos += len(line)
            if text:
                comments.append((lineno, line.decode("utf-8", "replace").rstrip("\r\n")))
        fh.seek(pos)
        rest = b""
        while True:
            block = fh.read(_CHUNK_BYTES)
            data, rest = rest + block, b""
            if block:  # keep the last, partial line for the next block
                cut = data.rfind(b"\n") + 1
                data, rest = data[:cut], data[cut:]
            values = _fast_values(data) if data else np.zeros(0)
            if values is None:
                values, comments, error = slow(path)
                bar.done(values.size)
                return values, comments, error
            parts.append(values)
            bar.update(fh.tell())
            if not block:
                break
    values = np.concatenate(parts) if len(parts) > 1 else parts[0]
    bar.done(values.size)
    return values, comments, None
