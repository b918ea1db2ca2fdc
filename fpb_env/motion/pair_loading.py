"""Loading record pairs: two horizontal component files (and a vertical), a folder of them, and
both components of each FEMA P695 recording.

Units as in :mod:`fpb_env.motion.ground_motion`: accelerations [m/s^2], dt [s], azimuths [deg,
clockwise from north]. Each file is read by :func:`~fpb_env.motion.records.load_record` (PEER
``.AT2``, single or two columns, ``records.json`` beside them), so its units are converted as
there; the pair is built by :meth:`GroundMotionPair.from_motions` (a dt or length mismatch
refused by name, or resampled / padded with a warning: ``resample=True`` / ``pad=True``).

How :func:`load_pairs` pairs the files of a folder: the stem of a horizontal component ends with
a component code (case-insensitive), the rest of the stem (without trailing ``-``, ``_``, ``.``)
names the recording, and the two files of one recording with codes of one family make a pair,
in the order below (h1 first):

* a sensor azimuth of 3 digits (``..._000`` / ``..._090``, ``I-ELC180`` / ``I-ELC270``): the
  smaller first; the azimuths go to ``metadata["azimuths_deg"]``;
* a compass code after a separator: ``-N`` / ``-E`` (also ``S``, ``W``, ``NS``, ``EW``): N or S
  first, azimuths 0, 90, 180, 270;
* ``FN`` / ``FP`` (fault normal first), ``H1`` / ``H2`` (and the channel codes ``HN1`` / ``HN2``,
  ``HNN`` / ``HNE``, ``HLN`` / ``HLE``), ``-L`` / ``-T`` (longitudinal first);
* ``a`` / ``b`` after a digit (the FEMA P695 names of :mod:`fpb_env.motion.suites`:
  ``p695_farfield_01a``).

The vertical of a recording is found as :mod:`fpb_env.motion.triplets` finds it (``-UP``,
``-DWN``, ``-V``, ...; a ``DWN`` file negated to positive up). A horizontal file without a
recognised code, or without its partner, is refused naming the file.

Handedness: :class:`~fpb_env.motion.pairs.GroundMotionPair` takes h2 90 deg counter-clockwise from
h1. Sensor azimuths grow clockwise, so h2 at azimuth ``h1 - 90`` (``MUL009`` / ``MUL279``) follows
that convention and h2 at ``h1 + 90`` (``000`` / ``090``, ``N`` / ``E``) is its mirror image;
``metadata["h2_counterclockwise"]`` says which, where the azimuths are known.
"""

from __future__ import annotations

import functools
import re
import warnings
from pathlib import Path
from typing import Any

from ..model import _validate as check
from ._component_codes import CODES_HINT as _CODES_HINT
from ._component_codes import component_code
from .ground_motion import GroundMotion
from .pairs import GroundMotionPair
from .records import load_record, records_json_entry
from .suites import FEMA_P695_SETS, load_fema_p695
from .triplets import _DOWN_CODES, _VERTICAL, _record_files, find_vertical, is_vertical_file

__all__ = ["component_code", "load_fema_p695_pairs", "load_pair", "load_pairs"]

def _azimuth_metadata(az1: float | None, az2: float | None, where: str, warn: bool) -> dict[str, Any]:
    if az1 is None or az2 is None:
        return {}
    diff = (az2 - az1) % 360.0
    if warn and diff not in (90.0, 270.0):
        warnings.warn(f"{where}: the components' azimuths {az1:g} and {az2:g} deg are not at right angles: the "
                      "rotation to an incidence angle assumes orthogonal components", UserWarning, stacklevel=3)
    return {"azimuths_deg": (az1, az2), "h2_counterclockwise": diff == 270.0}


def _vertical_motion(path: Path, sign: int | None, max_bytes: int | None) -> GroundMotion:
    v = load_record(path, **({} if max_bytes is None else {"max_bytes": max_bytes}))
    code = _VERTICAL.search(path.stem)
    s = sign if sign is not None else (-1 if code and code.group(1).upper() in _DOWN_CODES else 1)
    return v if s == 1 else GroundMotion(-v.acceleration, v.dt, v.name, v.metadata)


def load_pair(path_h1: str | Path, path_h2: str | Path, path_v: str | Path | None = None, *, resample: bool = False,
              pad: bool = False, vertical_sign: int | None = None, max_bytes: int | None = None,
              name: str | None = None) -> GroundMotionPair:  # fmt: skip
    """Load a pair from two horizontal component files (and a vertical one).

    Parameters
    ----------
    path_h1, path_h2 : str or Path
        The horizontal component files, h1 and h2 (None refused by name; a missing file raises
        ``FileNotFoundError`` naming it).
    path_v : str or Path, optional
        The vertical component file (positive up; a ``DWN``/``DN``/``DOWN`` file is negated).
    resample, pad : bool
        As in :meth:`GroundMotionPair.from_motions` (a dt or length mismatch refused, or resampled
        / padded with a warning).
    vertical_sign : {1, -1}, optional
        Sign applied to the vertical file's values (default from its name).
    max_bytes : int, optional
        The largest file accepted [bytes] (``load_record``'s limit).
    name : str, optional
        The pair's name (default: the common start of the two record names).

    Returns
    -------
    GroundMotionPair
        ``metadata``: h1's, plus ``components``, ``files`` and, where the file names give them,
        ``azimuths_deg`` and ``h2_counterclockwise``.
    """
    for key, p in (("path_h1", path_h1), ("path_h2", path_h2)):
        if p is None:
            raise ValueError(f"{key} is missing (None): a pair needs both horizontal component files")
        if is_vertical_file(p):
            raise ValueError(f"{key}: {Path(p).name} is named as a vertical component; give it as path_v")
    p1, p2 = Path(path_h1), Path(path_h2)
    if p1.resolve() == p2.resolve():
        raise ValueError(f"path_h1 and path_h2 are the same file: {p1}")
    if vertical_sign is not None and (not check.is_number(vertical_sign) or vertical_sign not in (1, -1)):
        raise ValueError(f"vertical_sign must be 1 or -1 (or None: from the file name), "
                         f"got {check.show(vertical_sign)}")
    kwargs = {} if max_bytes is None else {"max_bytes": max_bytes}
    a, b = load_record(p1, **kwargs), load_record(p2, **kwargs)
    v = None if path_v is None else _vertical_motion(Path(path_v), vertical_sign, max_bytes)
    pair = GroundMotionPair.from_motions(a, b, v, resample=resample, pad=pad, name=name)
    c1, c2 = component_code(p1), component_code(p2)
    meta = {**pair.metadata, "files": (str(p1), str(p2))}
    if path_v is not None:
        meta["vertical_file"] = str(path_v)
    if c1 and c2 and c1[1] == c2[1]:
        meta.update(_azimuth_metadata(c1[3], c2[3], f"{p1.name} and {p2.name}", warn=True))
    return GroundMotionPair(pair.h1, pair.h2, pair.dt, pair.name, meta, pair.vertical)


def load_pairs(folder: str | Path, *, vertical: bool = True, **kwargs: Any) -> tuple[GroundMotionPair, ...]:
    """Every recording of a folder as a pair, the files paired by their names (module docstring).

    Parameters
    ----------
    folder : str or Path
        A folder of component files of one or several recordings.
    vertical : bool
        Attach the vertical component found beside each pair (True), or load horizontals only.
    **kwargs
        ``resample``, ``pad``, ``vertical_sign``, ``max_bytes``: as in :func:`load_pair`.

    Returns
    -------
    tuple of GroundMotionPair
        In the order of the h1 file names, each named after its recording (the stem without the
        code). A horizontal without a code or without its partner is refused, naming the file.
    """
    d = Path(folder)
    if not d.is_dir():
        raise FileNotFoundError(f"no such folder: {d}")
    check.boolean("vertical", vertical)
    files = _record_files(d)
    names = {p.name for p in files}
    groups: dict[tuple[str, str], list[tuple[int, Path]]] = {}
    for p in files:
        entry = records_json_entry(p)
        if is_vertical_file(p) or (entry and entry.get("original_file") == p.name and entry.get("file") in names):
            continue  # a vertical, or a record loaded from its records.json "file"
        code = component_code(p)
        if code is None:
            raise ValueError(f"{p}: cannot tell which horizontal component this file is: name the two components "
                             f"{_CODES_HINT}")  # fmt: skip
        groups.setdefault((code[0].lower(), code[1]), []).append((code[2], p))
    if not groups:
        raise ValueError(f"{d}: no horizontal component files")
    pairs = []
    for (_, family), members in sorted(groups.items(), key=lambda kv: sorted(p.name for _, p in kv[1])[0]):
        members.sort(key=lambda m: (m[0], m[1].name))
        if len(members) == 1:
            p = members[0][1]
            raise ValueError(f"{p}: its second horizontal component is missing from {d} (a {family} code: "
                             f"{_CODES_HINT})")  # fmt: skip
        if len(members) > 2 or members[0][0] == members[1][0]:
            raise ValueError(f"{d}: {[p.name for _, p in members]} are {len(members)} files of one recording; a "
                             "pair is two horizontal components: use load_pair(path_h1, path_h2)")  # fmt: skip
        (_, p1), (_, p2) = members
        v = None
        if vertical:
            v1, v2 = find_vertical(p1), find_vertical(p2)
            if v1 != v2:
                raise ValueError(f"{p1.name} and {p2.name} have different verticals beside them ({v1}, {v2}); use "
                                 "load_pair(path_h1, path_h2, path_v)")  # fmt: skip
            v = v1
        pairs.append(load_pair(p1, p2, v, name=component_code(p1)[0], **kwargs))
    return tuple(pairs)


def load_fema_p695_pairs(set_name: str = "farfield") -> tuple[GroundMotionPair, ...]:
    """Both horizontal components of each FEMA P695 recording, as pairs (the ``fema-p695`` extra).

    Parameters
    ----------
    set_name : {"farfield", "nearfield", "nearfield_pulse", "nearfield_no_pulse"}
        As :func:`~fpb_env.motion.suites.load_fema_p695` (whose cached records this reuses).

    Returns
    -------
    tuple of GroundMotionPair
        One per recording, named ``p695_<subset>_<ID:02d>``, h1 the component ``a`` and h2 ``b``,
        unscaled [m/s^2], no vertical. ``metadata``: the set's (event, station, RSN, the P695
        ``normalization_factor``, ...) plus ``components`` (the two record names),
        ``component_names`` and ``azimuths_deg`` / ``h2_counterclockwise`` where the component
        names end in an azimuth. A recording whose components differ in length (far-field 15:
        2676 and 2300 samples) has the shorter padded with zeros, with a warning (once per
        process) and ``metadata["padded_samples"]``. Cached per process.
    """
    if set_name not in FEMA_P695_SETS:
        raise ValueError(f"set_name must be one of {sorted(FEMA_P695_SETS)}, got {check.show(set_name)}")
    return _fema_pairs_cached(set_name)


@functools.cache
def _fema_pairs_cached(set_name: str) -> tuple[GroundMotionPair, ...]:
    by_recording: dict[str, dict[str, GroundMotion]] = {}
    for r in load_fema_p695(set_name, ("a", "b")):
        by_recording.setdefault(r.name[:-1], {})[r.metadata["component"]] = r
    pairs = []
    for name, comps in by_recording.items():
        a, b = comps["a"], comps["b"]
        pair = GroundMotionPair.from_motions(a, b, pad=True, name=name)
        meta = {k: v for k, v in pair.metadata.items() if k not in ("component", "component_name")}
        cn = (a.metadata["component_name"], b.metadata["component_name"])
        meta["component_names"] = cn
        az = [re.search(r"(?<!\d)(\d{3})$", c) for c in cn]
        if all(az):
            meta.update(_azimuth_metadata(float(az[0].group(1)), float(az[1].group(1)), name, warn=False))
        pairs.append(GroundMotionPair(pair.h1, pair.h2, pair.dt, name, meta))
    return tuple(pairs)
