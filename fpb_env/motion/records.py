"""Reading and writing recorded ground motions.

Every loader returns a :class:`~fpb_env.motion.ground_motion.GroundMotion` in SI units: acceleration
[m/s^2] with its first sample at t = 0, dt [s]. File units are converted on input
(1 g = 9.80665 m/s^2 = 980.665 gal) and kept in ``metadata["units"]``; the sign is the file's.

Formats:

* PEER ``.AT2`` (:func:`load_at2`): 4 header lines, line 4 ``NPTS=  4000, DT= .01000 SEC`` (1999
  database) or ``NPTS=   5372, DT=   .0100 SEC,`` (NGA-West2, possibly followed by more text);
  then the values in g, any number per line.
* Single column (:func:`load_single_column`): ``#`` header lines (``# dt: 0.02``,
  ``# units: g (...)``, ``# npts: 2688``, ``# name: ...``), then one value per line.
* Two columns (:func:`load_two_column`): time [s] and acceleration, whitespace or comma separated.

Every loader checks the file's size first: over ``DEFAULT_MAX_FILE_BYTES`` (1 GiB) it is refused
unless ``max_bytes=`` allows it; files over 32 MiB report their progress on stderr. The values of
a single-column file are streamed (memory: the float64 result, not a list of lines).

A ``records.json`` next to a file (key ``records``: entries with ``file``, ``original_file``,
``dt``, ``units``, ``name``, ...) supplies dt/units and descriptive metadata. Malformed input
raises ``ValueError`` naming the file and, where there is one, the line; nothing is guessed.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from array import array
from pathlib import Path
from typing import Any

import numpy as np

from ..model._validate import positive
from ..units import STANDARD_GRAVITY
from ._reading import DEFAULT_MAX_FILE_BYTES, check_file, read_single_column
from .ground_motion import GroundMotion

__all__ = [
    "DEFAULT_MAX_FILE_BYTES",
    "load_at2",
    "load_record",
    "load_single_column",
    "load_two_column",
    "records_json_entry",
    "save_single_column",
    "unit_factor",
]

_UNIT_ALIASES = {
    "g": ("g", STANDARD_GRAVITY),
    "m/s^2": ("m/s^2", 1.0),
    "m/s2": ("m/s^2", 1.0),
    "m/s/s": ("m/s^2", 1.0),
    "m/s**2": ("m/s^2", 1.0),
    "cm/s^2": ("cm/s^2", 0.01),
    "cm/s2": ("cm/s^2", 0.01),
    "cm/s/s": ("cm/s^2", 0.01),
    "cm/s**2": ("cm/s^2", 0.01),
    "gal": ("cm/s^2", 0.01),
}
# keys of a records.json entry that describe the file rather than the record
_JSON_FILE_KEYS = ("file", "original_file", "dt", "units", "npts")
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)")
_NGA_LINE4 = re.compile(r"NPTS\s*=\s*(\d+)\s*,?\s*DT\s*=\s*([-+]?[0-9.]+(?:[eE][-+]?\d+)?)", re.I)
_OLD_LINE4 = re.compile(r"^\s*(\d+)\s+([-+]?[0-9.]+(?:[eE][-+]?\d+)?)\s+NPTS\s*,\s*DT", re.I)


def unit_factor(units: str) -> tuple[str, float]:
    """Canonical name and factor to m/s^2 of an acceleration unit.

    Parameters
    ----------
    units : str
        ``"g"``, ``"m/s^2"`` (``"m/s2"``, ``"m/s/s"``), ``"cm/s^2"`` (``"cm/s2"``, ``"gal"``);
        case-insensitive, ``sec`` accepted for ``s``.

    Returns
    -------
    (str, float)
        Canonical unit name and the factor [m/s^2 per unit].
    """
    key = re.sub(r"\s+", "", str(units).lower()).replace("sec", "s")
    if key not in _UNIT_ALIASES:
        raise ValueError(
            f"unknown acceleration units {units!r}; use one of g, m/s^2, m/s2, m/s/s, "
            "cm/s^2, cm/s2, cm/s/s, gal"
        )
    return _UNIT_ALIASES[key]


def _where(path: Path, line: int | None = None) -> str:
    return f"{path}, line {line}" if line is not None else str(path)


def _read_lines(path: Path, max_bytes: int | None = None) -> list[str]:
    check_file(path, max_bytes)
    text = path.read_text(encoding="utf-8", errors="replace")
    if not text.strip():
        raise ValueError(f"{path}: the file is empty")
    return text.splitlines()


def _parse_value(token: str, path: Path, line: int) -> float:
    try:
        v = float(token)
    except ValueError:
        raise ValueError(f"{_where(path, line)}: cannot read a number from {token!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{_where(path, line)}: non-finite value {token!r}")
    return v


def _parse_dt(text: str, path: Path, line: int | None) -> float:
    m = _NUMBER.match(str(text))
    dt = float(m.group(1)) if m else float("nan")
    if not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"{_where(path, line)}: dt must be a positive number, got {text!r}")
    return dt


def _header_units(text: str) -> str:
    """``"g (acceleration; ...)"`` -> ``"g"``: the text before any bracket or semicolon."""
    return re.split(r"[(;,]", str(text), maxsplit=1)[0].strip()


def records_json_entry(path: str | Path) -> dict[str, Any] | None:
    """The ``records.json`` entry (next to ``path``) whose ``file`` or ``original_file`` it is.

    Returns ``None`` when there is no ``records.json`` or no entry for the file.
    """
    path = Path(path)
    jpath = path.parent / "records.json"
    if not jpath.is_file():
        return None
    try:
        data = json.loads(jpath.read_text(encoding="utf-8"))
        entries = data["records"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ValueError(f"{jpath}: not a records.json with a 'records' list ({exc})") from exc
    for entry in entries:
        if isinstance(entry, dict) and path.name in (entry.get("file"), entry.get("original_file")):
            return dict(entry)
    return None


def _json_metadata(entry: dict[str, Any] | None) -> dict[str, Any]:
    if not entry:
        return {}
    meta = {k: v for k, v in entry.items() if k not in _JSON_FILE_KEYS}
    if entry.get("original_file"):
        meta["original_file"] = entry["original_file"]
    return meta


def _agree(what: str, path: Path, sources: dict[str, Any], same) -> Any:
    """The single value of ``what`` given by ``sources`` (all must agree), else ValueError."""
    given = {k: v for k, v in sources.items() if v is not None}
    if not given:
        raise ValueError(
            f"{path}: no {what} given; pass {what}=..., add a '# {what}: ...' header line, "
            f"or an entry with '{what}' in records.json next to the file"
        )
    first_key, first = next(iter(given.items()))
    for k, v in given.items():
        if not same(first, v):
            raise ValueError(f"{path}: conflicting {what}: {first_key} says {first!r}, {k} {v!r}")
    return first


def _parse_header(lines: list[str], path: Path, numbers: list[int] | None = None
                  ) -> tuple[dict[str, tuple[str, int]], list[str]]:  # fmt: skip
    """``# key: value`` lines -> {key: (value, line number)} and the raw header lines.

    ``numbers``: the line numbers of ``lines`` when they are not the whole file from line 1.
    """
    header: dict[str, tuple[str, int]] = {}
    raw: list[str] = []
    for i, line in zip(numbers or range(1, len(lines) + 1), lines, strict=True):
        s = line.strip()
        if not s.startswith("#"):
            continue
        raw.append(line)
        body = s.lstrip("#").strip()
        m = re.match(r"^([A-Za-z_][\w ]*?)\s*[:=]\s*(.*)$", body)
        if m:
            header.setdefault(m.group(1).strip().lower(), (m.group(2).strip(), i))
    return header, raw


def load_single_column(
    path: str | Path, dt: float | None = None, units: str | None = None, *,
    max_bytes: int | None = None, progress: bool | None = None,
) -> GroundMotion:
    """Load a one-value-per-line record with ``#`` header lines.

    Parameters
    ----------
    path : str or Path
        The file.
    dt : float, optional
        Sample interval [s]; else from the ``# dt:`` header line or ``records.json``.
    units : str, optional
        Units of the values (see :func:`unit_factor`); else from the ``# units:`` header line
        or ``records.json``.
    max_bytes : int, optional
        The largest file accepted [bytes] (None: ``DEFAULT_MAX_FILE_BYTES``, 1 GiB).
    progress : bool, optional
        Report progress on stderr (None: for files over 32 MiB).

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2]; ``metadata`` has ``file``, ``units``, ``original_dt``,
        ``header_lines``, ``header`` and the ``records.json`` descriptive fields.

    Raises
    ------
    ValueError
        Missing or conflicting dt/units, unknown units, a line with other than one value,
        a non-finite value, an empty file, a file over ``max_bytes``, or a count differing from
        the ``npts`` given.
    """
    path = Path(path)
    size = check_file(path, max_bytes)
    data, comments, value_error = read_single_column(path, size, progress, _single_column_slow)
    if not comments and data.size == 0 and value_error is None:
        raise ValueError(f"{path}: the file is empty")
    header, raw = _parse_header([c for _, c in comments], path, [i for i, _ in comments])
    entry = records_json_entry(path)
    entry = entry if entry and entry.get("file") == path.name else None
    jname = path.parent / "records.json"

    hdt = header.get("dt") or header.get("dt_s")
    jdt = entry.get("dt") if entry else None
    dt_val = _agree(
        "dt",
        path,
        {
            "the dt argument": None if dt is None else positive("dt", dt),  # a bool or a string is refused
            f"the header (line {hdt[1]})" if hdt else "header": (
                _parse_dt(hdt[0], path, hdt[1]) if hdt else None
            ),
            str(jname): None if jdt is None else _parse_dt(str(jdt), jname, None),
        },
        lambda a, b: math.isclose(a, b, rel_tol=1e-9),
    )
    hu = header.get("units") or header.get("unit")
    sources = {
        "the units argument": units,
        f"the header (line {hu[1]})" if hu else "header": _header_units(hu[0]) if hu else None,
        str(jname): entry.get("units") if entry else None,
    }
    for where, u in sources.items():
        if u is not None:
            try:
                unit_factor(u)
            except ValueError as exc:
                raise ValueError(f"{path}: {where}: {exc}") from None
    unit_val = _agree("units", path, sources, lambda a, b: unit_factor(a) == unit_factor(b))
    unit_name, factor = unit_factor(unit_val)

    if value_error is not None:
        raise value_error
    values = data
    if not values.size:
        raise ValueError(f"{path}: no data values after the header")
    if len(values) < 2:
        raise ValueError(f"{path}: only {len(values)} value; a record needs at least 2")
    hn = header.get("npts")
    if hn is not None:
        if not re.fullmatch(r"\d+", hn[0].split()[0] if hn[0] else ""):
            raise ValueError(f"{_where(path, hn[1])}: npts must be an integer, got {hn[0]!r}")
        if int(hn[0].split()[0]) != len(values):
            raise ValueError(
                f"{_where(path, hn[1])}: header says npts={hn[0]} but the file has "
                f"{len(values)} values"
            )
    if entry and "npts" in entry and int(entry["npts"]) != len(values):
        raise ValueError(
            f"{path}: records.json says npts={entry['npts']} but the file has {len(values)} values"
        )
    name = header["name"][0] if "name" in header else (entry or {}).get("name", path.stem)
    meta = {
        **_json_metadata(entry),
        "file": str(path),
        "format": "single_column",
        "units": unit_name,
        "original_dt": dt_val,
        "original_npts": len(values),
        "header_lines": raw,
        "header": {k: v for k, (v, _) in header.items()},
    }
    return GroundMotion(values * factor, dt_val, name, meta)


def _single_column_slow(path: Path) -> tuple[np.ndarray, list[tuple[int, str]], Exception | None]:
    """Line by line: the values, the ``#`` lines (numbered) and the first error (naming its line), streamed."""
    values = array("d")  # 8 bytes a value
    comments: list[tuple[int, str]] = []
    error: Exception | None = None
    with open(path, encoding="utf-8", errors="replace") as fh:
        for i, line in enumerate(fh, start=1):
            s = line.strip()
            if s.startswith("#"):
                comments.append((i, line.rstrip("\r\n")))
                continue
            if not s or error is not None:
                continue
            tokens = s.split()
            try:
                if len(tokens) != 1:
                    raise ValueError(
                        f"{_where(path, i)}: expected one value per line, found {len(tokens)} "
                        f"({s[:60]!r}); for time/acceleration columns use load_two_column"
                    )
                values.append(_parse_value(tokens[0], path, i))
            except ValueError as exc:
                error = exc
    return np.frombuffer(values, dtype=np.float64).copy(), comments, error


def load_at2(path: str | Path, *, max_bytes: int | None = None) -> GroundMotion:
    """Load a PEER ``.AT2`` acceleration file (1999 database or NGA-West2 header).

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int, optional
        The largest file accepted [bytes] (None: ``DEFAULT_MAX_FILE_BYTES``, 1 GiB).

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2]; ``metadata`` has ``file``, ``units`` (``"g"``), ``original_dt``,
        ``original_npts``, ``header_lines``, ``format`` and any ``records.json`` descriptive fields.

    Raises
    ------
    ValueError
        A header without units/NPTS/DT, a non-acceleration file, a bad value or a count
        differing from NPTS.
    """
    path = Path(path)
    lines = _read_lines(path, max_bytes)
    if len(lines) < 5:
        raise ValueError(f"{path}: a PEER AT2 file needs 4 header lines and data")
    if "ACCELERATION" not in lines[2].upper():
        raise ValueError(f"{_where(path, 3)}: not an acceleration record: {lines[2].strip()!r}")
    mu = re.search(r"UNITS\s+OF\s+([A-Za-z/^*0-9]+)", lines[2], re.I)
    if not mu:
        raise ValueError(f"{_where(path, 3)}: cannot find 'UNITS OF ...' in {lines[2].strip()!r}")
    try:
        unit_name, factor = unit_factor(mu.group(1).rstrip("."))
    except ValueError as exc:
        raise ValueError(f"{_where(path, 3)}: {exc}") from None
    m = _NGA_LINE4.search(lines[3])
    fmt = "peer_at2"
    if not m:
        m = _OLD_LINE4.search(lines[3])
        fmt = "peer_at2_npts_dt_columns"
    if not m:
        raise ValueError(f"{_where(path, 4)}: cannot find NPTS and DT in {lines[3].strip()!r}")
    npts = int(m.group(1))
    dt = _parse_dt(m.group(2), path, 4)
    values: list[float] = []
    for i, line in enumerate(lines[4:], start=5):
        values.extend(_parse_value(tok, path, i) for tok in line.split())
    if len(values) != npts:
        raise ValueError(f"{_where(path, 4)}: NPTS={npts} but the file has {len(values)} values")
    if npts < 2:
        raise ValueError(f"{path}: only {npts} value(s); a record needs at least 2")
    entry = records_json_entry(path)
    name = (entry or {}).get("name", path.stem)
    meta = {
        **_json_metadata(entry),
        "file": str(path),
        "format": fmt,
        "units": unit_name,
        "original_dt": dt,
        "original_npts": npts,
        "header_lines": lines[:4],
    }
    return GroundMotion(np.asarray(values) * factor, dt, name, meta)


def _split_row(s: str) -> list[str]:
    return [t for t in re.split(r"[,;\s]+", s.strip()) if t]


def _is_names_row(tokens: list[str]) -> bool:
    """True for a column-name row: no token reads as a number (``nan`` does)."""
    for tok in tokens:
        try:
            float(tok)
        except ValueError:
            continue
        return False
    return True


def load_two_column(path: str | Path, units: str = "g", *, max_bytes: int | None = None) -> GroundMotion:
    """Load a time [s] / acceleration two-column file (whitespace or comma separated).

    ``#`` lines are comments (a ``# units:`` line must agree with ``units``); one non-numeric
    column-name row may precede the data. The time column must be increasing and uniform
    (relative tolerance 1e-6 on the step). The first time may be nonzero: it is kept as
    ``metadata["t0"]`` [s] and the returned record starts at t = 0.

    Parameters
    ----------
    path : str or Path
        The file.
    units : str
        Units of the acceleration column (see :func:`unit_factor`), default g.
    max_bytes : int, optional
        The largest file accepted [bytes] (None: ``DEFAULT_MAX_FILE_BYTES``, 1 GiB).

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2] with dt [s] from the time column.
    """
    path = Path(path)
    lines = _read_lines(path, max_bytes)
    header, raw = _parse_header(lines, path)
    unit_name, factor = unit_factor(units)
    if "units" in header:
        hu, hline = header["units"]
        try:
            same = unit_factor(_header_units(hu))[0] == unit_name
        except ValueError as exc:
            raise ValueError(f"{_where(path, hline)}: {exc}") from None
        if not same:
            raise ValueError(f"{_where(path, hline)}: header units {hu!r} != units={units!r}")
    times: list[float] = []
    accs: list[float] = []
    line_of: list[int] = []
    columns = None
    for i, line in enumerate(lines, start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        tokens = _split_row(s)
        if not times and columns is None and _is_names_row(tokens):
            columns = tokens
            continue
        if len(tokens) != 2:
            raise ValueError(f"{_where(path, i)}: expected 2 columns, found {len(tokens)}")
        times.append(_parse_value(tokens[0], path, i))
        accs.append(_parse_value(tokens[1], path, i))
        line_of.append(i)
    if len(times) < 2:
        raise ValueError(f"{path}: needs at least 2 data rows, found {len(times)}")
    t = np.asarray(times)
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        raise ValueError(f"{_where(path, line_of[k])}: time {t[k]!r} does not increase")
    bad = np.abs(steps - steps[0]) > 1e-6 * steps[0]
    if bad.any():
        k = int(np.flatnonzero(bad)[0]) + 1
        raise ValueError(
            f"{_where(path, line_of[k])}: non-uniform time column: step {float(steps[k - 1])!r} s "
            f"to t={float(t[k])!r} differs from the first step {float(steps[0])!r} s"
        )
    dt = float((t[-1] - t[0]) / (t.size - 1))
    if "dt" in header:
        hdt = _parse_dt(header["dt"][0], path, header["dt"][1])
        if not math.isclose(hdt, dt, rel_tol=1e-6):
            raise ValueError(f"{_where(path, header['dt'][1])}: dt {hdt} != time-column step {dt}")
    entry = records_json_entry(path)
    meta = {
        **_json_metadata(entry),
        "file": str(path),
        "format": "two_column",
        "units": unit_name,
        "original_dt": float(dt),
        "t0": float(t[0]),
        "original_npts": int(t.size),
        "header_lines": raw,
        "columns": columns,
    }
    name = header["name"][0] if "name" in header else (entry or {}).get("name", path.stem)
    return GroundMotion(np.asarray(accs) * factor, float(dt), name, meta)


def load_record(path: str | Path, **kwargs: Any) -> GroundMotion:
    """Load a record, choosing the loader from the extension and content.

    ``.AT2`` (or a file whose first line starts with ``PEER``) -> :func:`load_at2`; otherwise the
    first data row decides: one value -> :func:`load_single_column`, two ->
    :func:`load_two_column`. ``kwargs`` go to that loader (``max_bytes``, the size limit [bytes],
    to every one; ``progress`` to the single-column one). The size is checked before anything is
    read, and only the lines up to the first data row are read to choose.
    """
    path = Path(path)
    check_file(path, kwargs.get("max_bytes"))
    with open(path, encoding="utf-8", errors="replace") as fh:  # only as far as the first data row
        first = fh.readline()
        if path.suffix.lower() == ".at2" or first.lstrip().upper().startswith("PEER"):
            fh.close()
            return load_at2(path, **kwargs)
        seen = False
        for i, line in enumerate(itertools.chain([first], fh), start=1):
            s = line.strip()
            seen = seen or bool(s)
            if not s or s.startswith("#"):
                continue
            tokens = _split_row(s)
            if _is_names_row(tokens):
                continue  # a column-name row
            if len(tokens) in (1, 2):
                break
            raise ValueError(f"{_where(path, i)}: {len(tokens)} columns; expected 1 or 2")
        else:
            raise ValueError(f"{path}: no data values" if seen else f"{path}: the file is empty")
    if len(tokens) == 1:
        return load_single_column(path, **kwargs)
    kwargs.pop("progress", None)  # read whole, no progress
    return load_two_column(path, **kwargs)


def save_single_column(
    gm: GroundMotion, path: str | Path, units: str = "g", overwrite: bool = False
) -> Path:
    """Write ``gm`` as a single-column file readable by :func:`load_single_column`.

    Parameters
    ----------
    gm : GroundMotion
        The record.
    path : str or Path
        Destination.
    units : str
        Units to write the values in (see :func:`unit_factor`), default g.
    overwrite : bool
        Replace an existing file; otherwise ``FileExistsError``.

    Returns
    -------
    Path
        The path written. Values use 17 significant digits, so loading reproduces the record
        (exactly in m/s^2, to rounding in other units).
    """
    path = Path(path)
    unit_name, factor = unit_factor(units)
    name = " ".join(str(gm.name).split())
    head = [
        f"# name: {name}",
        f"# units: {unit_name} (acceleration; one value per line after this header; "
        "first value at t = 0)",
        f"# dt: {gm.dt!r}",
        f"# npts: {gm.n_samples}",
        f"# duration_s: {gm.duration:.6f}",
        f"# pga_g: {gm.pga_g:.6f}",
        "# written_by: fpb_env.motion.records.save_single_column",
    ]
    body = "\n".join(f"{v:.17g}" for v in gm.acceleration / factor)
    with open(path, "w" if overwrite else "x", encoding="utf-8") as fh:
        fh.write("\n".join(head) + "\n" + body + "\n")
    return path
