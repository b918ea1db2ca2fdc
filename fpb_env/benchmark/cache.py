"""A small on-disk cache of JSON results keyed by record digests and settings.

Each entry is one file ``<folder>/<kind>-<digest>.json`` holding ``{"key": ..., "value": ...}``;
the digest is the SHA-256 of the canonical JSON of the key (the kind, the record's digest, every
setting that changes the result, and a version of the algorithm). A file is written once, by a
hard link from a temporary file, so an existing file is never replaced: a file at an entry's path
whose key differs (or that is not a cache entry) raises ``FileExistsError`` naming it.

Units: none (the values are what the callers store).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..motion.ground_motion import GroundMotion


def record_digest(gm: GroundMotion) -> str:
    """SHA-256 (hex, 20 characters) of a record's samples [m/s^2] and step [s] (not its name)."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(gm.acceleration, dtype="<f8").tobytes())
    h.update(repr(float(gm.dt)).encode())
    return h.hexdigest()[:20]


def _canonical(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _canonical(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, list | tuple):
        return [_canonical(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return repr(obj)
    return obj


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays as Python numbers and lists (NaN and inf kept as
    JSON's ``NaN``/``Infinity``)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


class ResultCache:
    """JSON results on disk, one file per key (see the module doc).

    Parameters
    ----------
    folder : str or Path
        The cache folder (created on the first write).
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise ValueError(f"cache folder {str(self.folder)!r} is not a folder")

    def path(self, kind: str, key: dict[str, Any]) -> Path:
        """The file of ``key`` (``kind`` a short name: letters, digits, ``_``)."""
        if not kind or not all(c.isalnum() or c == "_" for c in kind):
            raise ValueError(f"kind must be letters, digits and '_', got {kind!r}")
        text = json.dumps(_canonical({"kind": kind, **key}), sort_keys=True)
        return self.folder / f"{kind}-{hashlib.sha256(text.encode()).hexdigest()[:24]}.json"

    def get(self, kind: str, key: dict[str, Any]) -> Any | None:
        """The cached value of ``key``, or None; a foreign file at its path raises."""
        p = self.path(kind, key)
        if not p.is_file():
            return None
        entry = self._read(p)
        if entry.get("key") != _canonical({"kind": kind, **key}):
            raise FileExistsError(f"{p} exists but is not the cache entry of this key; move it away")
        return entry["value"]

    def put(self, kind: str, key: dict[str, Any], value: Any) -> Path:
        """Store ``value`` under ``key`` (never replacing a file: an existing entry of the same
        key is kept, any other file raises ``FileExistsError``); returns the file."""
        p = self.path(kind, key)
        canon = _canonical({"kind": kind, **key})
        if p.exists():
            if self._read(p).get("key") != canon:
                raise FileExistsError(f"{p} exists but is not the cache entry of this key; move it away")
            return p
        self.folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=".tmp-", suffix=".json")
        try:
            with os.fdopen(fd, "w") as fh:
                json.dump({"key": canon, "value": jsonable(value)}, fh)
            try:
                os.link(tmp, p)  # fails if p appeared meanwhile: never overwrites
            except FileExistsError:
                if self._read(p).get("key") != canon:
                    raise
        finally:
            os.unlink(tmp)
        return p

    @staticmethod
    def _read(p: Path) -> dict:
        try:
            entry = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise FileExistsError(f"{p} exists but is not a cache entry ({exc}); move it away") from None
        if not isinstance(entry, dict) or "key" not in entry or "value" not in entry:
            raise FileExistsError(f"{p} exists but is not a cache entry; move it away")
        return entry
