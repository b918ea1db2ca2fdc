"""Table II of Wang, Chung & Liao (1998): the paper's records, the nine runs and the comparison.

Units: SI inside; the tables use the paper's units (``SimulationResult.peaks()``): V [kN],
M [kN-m], D [cm], AR [kN]. Table keys: record (``el_centro``, ``kobe``, ``mexico``), then
configuration (``conventional``, ``isolated``, ``hinged``), then quantity (``VP1`` ... ``AR``).

El Centro: the paper's column is reproduced only with the 0.02 s samples applied at 0.01 s
(``el_centro_time_factor=0.5``, the record compressed 2x in time; see shared/paper/README.md).
Kobe and Mexico are used on their true time bases.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..model.presets import W_SUPERSTRUCTURE, paper_bridge
from ..motion.ground_motion import GroundMotion
from ..motion.records import load_record
from ..sim.simulator import simulate

PAPER_RECORD_FILES = {
    "el_centro": "elcentro_1940_ns.txt",
    "kobe": "kobe_1995_jma_ns.txt",
    "mexico": "mexico_1985_sct1_ew.txt",
}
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
    records_dir: str | Path, el_centro_time_factor: float = EL_CENTRO_TIME_FACTOR
) -> dict[str, GroundMotion]:
    """The paper's three records from a records folder, on the paper's time bases.

    El Centro is applied with its time scaled by ``el_centro_time_factor`` (0.5: the paper's
    use; 1.0: the true time base); Kobe and Mexico unscaled on their own time bases.
    """
    folder = Path(records_dir)
    out = {}
    for key, fname in PAPER_RECORD_FILES.items():
        path = folder / fname
        if not path.exists():
            raise FileNotFoundError(f"paper record {key!r} not found: {path}")
        gm = load_record(path)
        if key == "el_centro" and el_centro_time_factor != 1.0:
            gm = gm.time_scaled(el_centro_time_factor)
        out[key] = gm
    return out


def paper_table_path(records_dir: str | Path) -> Path:
    """Default location of Table II: ``<records_dir>/../paper/table2_paper.json``."""
    return Path(records_dir).resolve().parent / "paper" / "table2_paper.json"


def load_paper_table2(path: str | Path) -> dict:
    """The paper's Table II from ``table2_paper.json`` (``_comment`` keys dropped)."""
    data = json.loads(Path(path).read_text())
    return {
        r: {c: {q: float(v) for q, v in cols.items()} for c, cols in cfg.items()}
        for r, cfg in data.items()
        if not r.startswith("_")
    }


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

    The records come from ``records_dir`` (via :func:`paper_records`) or ``motions``.
    """
    if motions is None:
        if records_dir is None:
            raise ValueError("give records_dir or motions")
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
