"""Checks of a command's inputs and output paths, made before any computation.

Each check raises :class:`UsageError` (a ``ValueError``) whose message names the option and
quotes the value, e.g. ``--out '/data/run.txt/x': '/data/run.txt' is not a folder``; the commands
print it as one line on stderr (``error: ...``) and exit with status 2, as argparse does.
Nothing a user gave is overwritten: existing output files are refused unless ``--overwrite``.
"""

from __future__ import annotations

import os
import re
import shlex
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path


class UsageError(ValueError):
    """A command-line value that cannot work (the message names the option and the value)."""


def _writable_base(path: Path, option: str, shown: Path) -> None:
    """The nearest existing ancestor of ``path`` (itself included) is a writable folder."""
    base = path
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise UsageError(f"{option} {str(shown)!r}: {str(base)!r} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {str(shown)!r}: {str(base)!r} is not writable")
    try:  # permissions can say yes where writing fails (a read-only file system, /proc, root)
        with tempfile.TemporaryFile(dir=base):
            pass
    except OSError as exc:
        raise UsageError(f"{option} {str(shown)!r}: {str(base)!r} is not writable ({exc.strerror})") from exc


def check_output_dir(path: str | Path, option: str = "--out") -> Path:
    """``path`` is, or can be created as, a writable folder; returns it as a ``Path``.

    Raises
    ------
    UsageError
        If ``path`` is an existing file, lies under a file, or under a folder without write
        permission.
    """
    p = Path(path)
    if str(path) == "":
        raise UsageError(f"{option} '': an empty path")
    if p.exists() and not p.is_dir():
        raise UsageError(f"{option} {str(p)!r} is a file, not a folder")
    _writable_base(p.absolute(), option, p)
    return p


def check_output_file(path: str | Path, option: str, overwrite: bool = False) -> Path:
    """``path`` can be written as a file (its folder created if needed); returns it.

    Raises
    ------
    UsageError
        If ``path`` is a folder, cannot be created, or exists and ``overwrite`` is false.
    """
    p = Path(path)
    if str(path) == "" or p.is_dir():
        raise UsageError(f"{option} {str(p)!r} is a folder, not a file")
    _writable_base(p.absolute().parent, option, p)
    if p.exists() and not overwrite:
        raise UsageError(f"{option} {str(p)!r} exists (use --overwrite)")
    return p


def existing(paths: Iterable[Path]) -> list[Path]:
    """The paths of ``paths`` that exist."""
    return [p for p in paths if p.exists()]


def check_input_dir(path: str | Path, option: str) -> Path:
    """``path`` is an existing folder."""
    p = Path(path)
    if not p.is_dir():
        what = "is not a folder" if p.exists() else "does not exist"
        raise UsageError(f"{option} {str(p)!r} {what}")
    return p


def check_input_file(path: str | Path, option: str) -> Path:
    """``path`` is an existing file."""
    p = Path(path)
    if not p.is_file():
        what = "is a folder, not a file" if p.is_dir() else "does not exist"
        raise UsageError(f"{option} {str(p)!r} {what}")
    return p


_NUMPY_REPR = re.compile(r"\bnp\.(?:float|int|uint|bool_|str_)\w*\(([^()]*)\)")


def plain(text: str) -> str:
    """``text`` on one line, numpy scalar reprs (``np.float64(0.015)``) shown as their value."""
    return _NUMPY_REPR.sub(r"\1", " ".join(str(text).split()))


def check_executor(args) -> None:
    """``--address`` only with ``--executor ray``; ``--max-retries`` (where the command has it) >= 0."""
    if args.address is not None and args.executor != "ray":
        raise UsageError(f"--address {args.address!r} is for --executor ray, not --executor {args.executor}")
    retries = getattr(args, "max_retries", 0)
    if retries < 0:
        raise UsageError(f"--max-retries must be >= 0, got {retries}")


def fail(exc: BaseException | str) -> int:
    """Print ``error: <exc>`` as one line on stderr; returns the exit status 2."""
    text = plain(str(exc)) or type(exc).__name__
    print(f"error: {text}", file=sys.stderr)
    return 2


def interrupted(command: str, argv: Iterable[str] | None, out: Path | str | None = None) -> int:
    """After Ctrl-C: print ``interrupted; rerun to resume: <the command>`` (and the folder that
    holds the finished work) on stderr; returns the exit status 130 (128 + SIGINT)."""
    args = sys.argv[1:] if argv is None else list(argv)
    where = f" (finished tasks are kept in {str(out)!r})" if out is not None else ""
    print(f"interrupted; rerun to resume: {shlex.join([*command.split(), *args])}{where}", file=sys.stderr)
    return 130
