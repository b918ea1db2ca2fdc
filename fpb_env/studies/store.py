"""A study's folder: its spec, its chunks and its table, so that a rerun resumes.

Layout of ``out``::

    study.json                    {"study_hash": ..., "study": Study.to_dict(), "records": [...]}
    chunks/<hash[:16]>/<task_id>.json   the rows of one task (written once, atomically)
    results.parquet (or .csv)     the table, written when every task is done

    .lock                         held (flock) by the process running the study

A folder that holds another study (another hash) is refused, naming both hashes, unless
``overwrite`` is given (then that study's chunks, spec and table are deleted first). A folder
with other files and no ``study.json`` is refused always. A folder in use by another process
(its ``.lock`` held) is refused, naming that process, until :meth:`StudyStore.close` or the
holder's exit: two runs never write the same chunks and table. A chunk file is written to a
temporary name and linked into place, so an interrupted write leaves no partial chunk, and a
chunk is never replaced; a chunk that is not valid JSON, or not of a task's shape, is refused
with its path ("move it away"). Floats are JSON numbers (``repr``: exact), NaN and inf as
JSON's ``NaN``/``Infinity``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["StudyBusyError", "StudyExistsError", "StudyStore"]

RESULTS = ("results.parquet", "results.csv")
LOCK = ".lock"
# the keys of a task's rows (fpb_env.studies.work.run_task): a "run" task's, a "ref" task's
ROW_KEYS = (("index", "measures", "peaks", "max_sliding_m", "steps", "duration_s"),
            ("stripe", "record", "isolated", "hinged"))  # fmt: skip


class StudyExistsError(FileExistsError):
    """The output folder holds another study (or a file that is not the study's)."""


class StudyBusyError(OSError):
    """Another process runs a study in the output folder."""


class StudyStore:
    """The folder ``out`` of the study with hash ``study_hash`` (see the module doc).

    Parameters
    ----------
    out : str or Path
        The folder (created if missing).
    study_hash : str
        The study's hash.
    manifest : dict
        What ``study.json`` holds besides the hash.
    overwrite : bool
        Replace another study in ``out``.
    """

    def __init__(self, out: str | os.PathLike, study_hash: str, manifest: dict[str, Any],
                 overwrite: bool = False) -> None:  # fmt: skip
        self.out = Path(out)
        self.study_hash = study_hash
        self._lock_fd: int | None = None
        if self.out.exists() and not self.out.is_dir():
            raise NotADirectoryError(f"out {str(self.out)!r} is a file, not a folder")
        spec = self.out / "study.json"
        old = self._check_folder(spec, overwrite)  # before the lock: a refused folder gets no .lock
        self._lock()
        try:
            old = self._check_folder(spec, overwrite)  # again: another process may have written it
            if old is not None and old != study_hash:
                self._delete(str(old))
            self.chunks = self.out / "chunks" / study_hash[:16]
            self.chunks.mkdir(parents=True, exist_ok=True)
            if not spec.is_file():
                self._write_once(spec, {"study_hash": study_hash, **manifest})
        except BaseException:
            self.close()
            raise

    def _check_folder(self, spec: Path, overwrite: bool) -> str | None:
        """The hash of the study in ``out`` (None: none); refuses another one without
        ``overwrite`` and a folder of other files."""
        if spec.is_file():
            old = self._read(spec).get("study_hash")
            if old != self.study_hash and not overwrite:
                raise StudyExistsError(
                    f"{self.out} holds study {str(old)[:16]}, not this study {self.study_hash[:16]}: "
                    "pass overwrite=True (--overwrite) to delete it, or give another folder")
            return str(old)
        if self.out.is_dir() and any(p.name != LOCK for p in self.out.iterdir()):
            raise StudyExistsError(f"{self.out} is not empty and holds no study.json: give an empty or new folder")
        return None

    def _lock(self) -> None:
        """Hold ``out/.lock`` (``flock``, released at :meth:`close` or this process's exit), or
        refuse, naming the process that holds it."""
        try:
            import fcntl
        except ImportError:  # no flock (Windows): no lock
            return
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / LOCK
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise StudyBusyError(f"{self.out} is in use by another run (process {holder} holds {path}): wait for "
                                 "it to end, or give another folder") from None  # fmt: skip
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._lock_fd = fd

    def close(self) -> None:
        """Release the folder's lock (another process may then run a study in it)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def __enter__(self) -> StudyStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    def _delete(self, old_hash: str) -> None:
        shutil.rmtree(self.out / "chunks", ignore_errors=True)
        for name in (*RESULTS, "study.json"):
            (self.out / name).unlink(missing_ok=True)

    @staticmethod
    def _read(p: Path, what: str = "a study file") -> dict[str, Any]:
        try:
            data = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise StudyExistsError(f"{p} is not {what} ({exc}); move it away") from None
        if not isinstance(data, dict):
            raise StudyExistsError(f"{p} is not {what} (not a JSON object); move it away")
        return data

    def _write_once(self, p: Path, data: Any) -> None:
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=".tmp-", suffix=".json")
        try:
            with os.fdopen(fd, "w") as fh:
                json.dump(data, fh, allow_nan=True)
            try:
                os.link(tmp, p)  # never replaces an existing file
            except FileExistsError:
                pass  # the same task finished twice (a retried task): keep the first
        finally:
            os.unlink(tmp)

    def _chunk(self, task_id: str) -> Path:
        return self.chunks / f"{task_id}.json"

    def done(self) -> set[str]:
        """The task ids whose rows are on disk."""
        return {p.stem for p in self.chunks.glob("*.json")}

    def load(self, task_id: str) -> dict[str, Any]:
        """A saved task result (``{"task_id", "rows", "seconds"}``).

        Raises
        ------
        StudyExistsError
            If the chunk is not valid JSON or not of that shape (each row with the keys of a
            :data:`ROW_KEYS` kind), naming its path: move it away and rerun to recompute it.
        """
        p = self._chunk(task_id)
        data = self._read(p, "a chunk of this study")
        rows, secs = data.get("rows"), data.get("seconds")
        problem = None
        if data.get("task_id") != task_id:
            problem = f"its task_id is {data.get('task_id')!r}, not {task_id!r}"
        elif not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            problem = "its rows are not a list of objects"
        elif isinstance(secs, bool) or not isinstance(secs, int | float):
            problem = f"its seconds are {secs!r}, not a number"
        else:
            bad = [r for r in rows if not any(all(k in r for k in keys) for keys in ROW_KEYS)]
            if bad:
                problem = f"a row lacks the keys of a task's rows: {sorted(bad[0])}"
        if problem:
            raise StudyExistsError(f"{p} is not a chunk of this study ({problem}); move it away")
        return data

    def save(self, result: dict[str, Any]) -> None:
        """Save a task result (once)."""
        self._write_once(self._chunk(result["task_id"]), result)

    def results_path(self, fmt: str = "parquet") -> Path:
        """Where the table goes."""
        return self.out / f"results.{fmt}"
