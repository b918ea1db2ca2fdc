"""Table II of Wang, Chung & Liao (1998): the paper's records, the nine runs and the comparison.

Units: SI inside; the tables use the paper's units (``SimulationResult.peaks()``): V [kN],
M [kN-m], D [cm], AR [kN]. Table keys: record (``el_centro``, ``kobe``, ``mexico``), then
configuration (``conventional``, ``isolated``, ``hinged``), then quantity (``VP1`` ... ``AR``).

El Centro: the paper's column is reproduced only with the 0.02 s samples applied at 0.01 s
(``el_centro_time_factor=0.5``, the record compressed 2x in time; see docs/paper.md).
Kobe and Mexico are used on their true time bases.

The records and the paper's Table II values ship with the package (``fpb_env/data/records`` and
``fpb_env/data/paper/table2_paper.json``); a records folder replaces the shipped records of the
same name (:func:`fpb_env.motion.shipped.paper_record_path`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..model.assembly import assemble
from ..model.presets import W_SUPERSTRUCTURE, paper_bridge
from ..motion.ground_motion import GroundMotion
from ..motion.records import load_record
from ..motion.shipped import PAPER_RECORD_FILES, paper_data_dir, paper_record_path
from ..sim.limits import format_bytes, max_bytes
from ..sim.simulator import bytes_per_step, simulate

RECORD_TITLES = {"el_centro": "El Centro", "kobe": "Kobe", "mexico": "Mexico"}
CONFIGURATIONS = ("conventional", "isolated", "hinged")
CONFIG_TITLES = {
    "conventional": "Conventional",
    "isolated": "Isolated w/o constraint",
    "hinged": "Isolated w/ constraint",
}
QUANTITIES = ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "AR")
UNITS = {"VP": "kN", "MP": "kN-m", "DP": "cm", "DB": "cm", "AR": "kN"}
EL_CENTRO_TIME_FACTOR = 0.5
W_PAPER = W_SUPERSTRUCTURE  # [N], the paper's W = 7700 kN (normalises the pier shears)
Progress = Callable[[str], None] | None


def paper_records(
    records_dir: str | Path | None = None, el_centro_time_factor: float = EL_CENTRO_TIME_FACTOR
) -> dict[str, GroundMotion]:
    """The paper's three records, on the paper's time bases.

    Parameters
    ----------
    records_dir : str or Path, optional
        A folder whose files replace the shipped records of the same name (None: the shipped
        records, ``fpb_env/data/records``).
    el_centro_time_factor : float
        El Centro's time is scaled by it (0.5: the paper's use; 1.0: the true time base) [-];
        Kobe and Mexico are unscaled on their own time bases.

    Returns
    -------
    dict
        ``{"el_centro", "kobe", "mexico"}`` -> ``GroundMotion`` [m/s^2]; ``metadata["file"]`` says
        which file each came from.
    """
    out = {}
    for key in PAPER_RECORD_FILES:
        gm = load_record(paper_record_path(key, records_dir))
        if key == "el_centro" and el_centro_time_factor != 1.0:
            gm = gm.time_scaled(el_centro_time_factor)
        out[key] = gm
    return out


def paper_table_path(records_dir: str | Path | None = None) -> Path:
    """The paper's Table II values: the shipped ``fpb_env/data/paper/table2_paper.json``.

    ``records_dir`` (kept for the old callers) gives the old location instead,
    ``<records_dir>/../paper/table2_paper.json``.
    """
    if records_dir is None:
        return paper_data_dir() / "paper" / "table2_paper.json"
    return Path(records_dir).resolve().parent / "paper" / "table2_paper.json"


def load_paper_table2(path: str | Path | None = None) -> dict:
    """The paper's Table II, ``{record: {configuration: {quantity: value}}}`` (V kN, M kN-m, D cm, AR kN).

    ``path``: a ``table2_paper.json`` (default: the shipped one, transcribed from Wang, Chung &
    Liao 1998, Table II); its ``_comment``, ``_citation`` and ``_source`` keys are dropped.
    """
    data = json.loads(Path(paper_table_path() if path is None else path).read_text())
    return {
        r: {c: {q: float(v) for q, v in cols.items()} for c, cols in cfg.items()}
        for r, cfg in data.items()
        if not r.startswith("_")
    }


def check_dt(dt: Any, motions: dict[str, GroundMotion], duration: float | None = None,
             configurations: Iterable[str] = CONFIGURATIONS) -> float:  # fmt: skip
    """``dt`` as a float if every run of ``motions`` x ``configurations`` can use it, else ValueError.

    The lower bound is the memory budget of :func:`~fpb_env.sim.simulator.simulate`
    (:func:`fpb_env.sim.limits.max_bytes`, 4 GiB unless ``FPB_ENV_MAX_BYTES`` says otherwise):
    below it the longest run's histories would not fit, so the message gives the smallest dt that
    fits. Checked before any run, so that a command refuses before any work.

    Parameters
    ----------
    dt : float
        Time step [s].
    motions : dict
        The records to run (``GroundMotion``).
    duration : float, optional
        Cap of each run [s] (None: the whole record).
    configurations : iterable of str
        The bridges run on each record.

    Returns
    -------
    float
        ``dt`` [s].
    """
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not math.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    dt = float(dt)
    # the per-step bytes of simulate's buffers (sim.simulator.simulate): its stepper's and its
    # result's histories, and the time and ground-acceleration arrays
    per_step = 0
    for cfg in configurations:
        model = assemble(paper_bridge(cfg))
        per_step = max(per_step, 2 * bytes_per_step(2 * model.n_dof, model.n_friction) + 8 * (3 + model.n_friction))
    key, gm = max(motions.items(), key=lambda kv: kv[1].duration)
    T = gm.duration if duration is None else min(float(duration), gm.duration)
    limit = max_bytes()
    min_dt = T * per_step / limit
    if dt < min_dt:
        raise ValueError(
            f"dt must be at least {min_dt:.3g} s, got {dt!r}: below it the longest run ({key}, {T:g} s) "
            f"would need {format_bytes(T / dt * per_step)} of histories, over simulate's memory budget of "
            f"{format_bytes(limit)} (raise it with FPB_ENV_MAX_BYTES, e.g. FPB_ENV_MAX_BYTES=16G)"
        )
    shortest = min(gm.duration if duration is None else min(float(duration), gm.duration) for gm in motions.values())
    if dt >= shortest:
        raise ValueError(f"dt must be shorter than the shortest run ({shortest:g} s), got {dt!r}")
    return dt


def table_entries(result) -> dict[str, float]:
    """The nine Table II quantities of one ``SimulationResult``."""
    pk = result.peaks()
    return {q: pk[q] for q in QUANTITIES}


def run_configurations(
    motions: dict[str, GroundMotion],
    dt: float = 0.01,
    duration: float | None = None,
    configurations: Iterable[str] = CONFIGURATIONS,
    progress: Progress = None,
    **overrides: Any,
) -> dict[str, dict[str, Any]]:
    """Simulate every record x configuration; ``{record: {configuration: SimulationResult}}``.

    ``duration`` [s] caps each run (None: the whole record). ``overrides`` go to
    ``paper_bridge``. ``progress(label)`` is called after each run.
    """
    out: dict[str, dict[str, Any]] = {}
    configurations = tuple(configurations)
    for rec, gm in motions.items():
        out[rec] = {}
        T = gm.duration if duration is None else min(float(duration), gm.duration)
        for cfg in configurations:
            out[rec][cfg] = simulate(paper_bridge(cfg, **overrides), gm, dt=dt, duration=T)
            if progress:
                progress(f"{rec}/{cfg}")
    return out


def table2(
    records_dir: str | Path | None = None,
    dt: float = 0.01,
    *,
    motions: dict[str, GroundMotion] | None = None,
    el_centro_time_factor: float = EL_CENTRO_TIME_FACTOR,
    duration: float | None = None,
    progress: Progress = None,
    **overrides: Any,
) -> dict[str, dict[str, dict[str, float]]]:
    """Our Table II: ``{record: {configuration: {quantity: value}}}`` in the paper's units.

    The records are ``motions``, else :func:`paper_records` of ``records_dir`` (None: the
    shipped records).
    """
    if motions is None:
        motions = paper_records(records_dir, el_centro_time_factor)
    runs = run_configurations(motions, dt, duration, CONFIGURATIONS, progress, **overrides)
    return {r: {c: table_entries(res) for c, res in cfg.items()} for r, cfg in runs.items()}


def compare_table2(
    ours: dict, paper: dict, tolerances: Iterable[float] = (0.03, 0.06, 0.10)
) -> dict:
    """Our entries beside the paper's, over the records present in ``ours``.

    Returns a dict: ``entries`` (record, configuration, quantity, ours, paper, ratio) for the
    nonzero paper entries, ``zero_entries`` (paper value 0, with ours), ``n_nonzero``,
    ``rms_log_error`` (rms of log(ours/paper)), ``within`` (``{"3%": count, ...}``),
    ``max_abs_deviation`` and ``off`` (entries off by more than the first tolerance, worst first).
    """
    tol = tuple(tolerances)
    entries, zeros = [], []
    for rec in ours:
        for cfg in CONFIGURATIONS:
            for q in QUANTITIES:
                p, o = paper[rec][cfg][q], ours[rec][cfg][q]
                row = {"record": rec, "configuration": cfg, "quantity": q, "ours": o, "paper": p}
                if p == 0:
                    zeros.append(row)
                else:
                    entries.append({**row, "ratio": o / p})
    logs = np.log([e["ratio"] for e in entries]) if entries else np.zeros(0)
    dev = np.abs(np.array([e["ratio"] for e in entries]) - 1.0)
    off = sorted(
        (e for e, d in zip(entries, dev, strict=True) if d > tol[0]),
        key=lambda e: -abs(e["ratio"] - 1.0),
    )
    return {
        "entries": entries,
        "zero_entries": zeros,
        "zero_entries_all_zero": all(abs(z["ours"]) < 1e-9 for z in zeros),
        "n_nonzero": len(entries),
        "rms_log_error": float(np.sqrt(np.mean(logs**2))) if entries else float("nan"),
        "within": {f"{100 * t:g}%": int(np.sum(dev <= t)) for t in tol},
        "max_abs_deviation": float(dev.max()) if entries else float("nan"),
        "off": off,
        "tolerances": tol,
    }
