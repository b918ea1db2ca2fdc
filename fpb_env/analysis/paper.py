"""Reproduction of Wang, Chung & Liao (1998): the paper's records, Table II and its studies.

Shared by ``scripts/reproduce_table2.py``, ``scripts/reproduce_figures.py`` and the tests.
Imports only numpy and the library at import time (no plotting, no progress bars).

Units: SI inside; the tables use the paper's units (``SimulationResult.peaks()``): V [kN],
M [kN-m], D [cm], AR [kN]. Table keys: record (``el_centro``, ``kobe``, ``mexico``), then
configuration (``conventional``, ``isolated``, ``hinged``), then quantity (``VP1`` ... ``AR``).

El Centro: the paper's column is reproduced only with the 0.02 s samples applied at 0.01 s
(``el_centro_time_factor=0.5``, the record compressed 2x in time; see shared/paper/README.md).
Kobe and Mexico are used on their true time bases.
"""

from __future__ import annotations

import json
import math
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
GAMMAS = (1.0, 2.0, 5.0, 10.0, math.inf)
BETAS = (1.0, 1.5, 2.0, 2.5, 3.0)
STUDY_QUANTITIES = ("VP1", "VP2", "DB1", "DB2", "AR")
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


# --- the reductions and findings the paper's text quotes -----------------------------------
REDUCTIONS = (
    ("el_centro", "pier 1 shear (VP1)", ("VP1",), 95.0),
    ("el_centro", "pier 2 shear (VP2)", ("VP2",), 91.0),
    ("el_centro", "pier base moments (MP1, MP2 mean)", ("MP1", "MP2"), 94.0),
    (
        "kobe",
        "all responses (VP, MP, DP, DB mean)",
        ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2"),
        99.0,
    ),
    ("mexico", "pier shears and moments (VP, MP mean)", ("VP1", "VP2", "MP1", "MP2"), 96.0),
)


def _reduction(table: dict, rec: str, qs: tuple[str, ...]) -> tuple[float, list[float]]:
    each = [100.0 * (1.0 - table[rec]["hinged"][q] / table[rec]["conventional"][q]) for q in qs]
    return float(np.mean(each)), each


def reductions(ours: dict, paper: dict) -> list[dict]:
    """Hinged vs conventional reductions [%] the paper's text quotes: ours, the paper's table's,
    and the text's round number, for the records present in ``ours``."""
    out = []
    for rec, what, qs, text in REDUCTIONS:
        if rec not in ours:
            continue
        o, o_each = _reduction(ours, rec, qs)
        p, _ = _reduction(paper, rec, qs)
        out.append(
            {
                "record": rec,
                "what": what,
                "quantities": list(qs),
                "ours_pct": o,
                "ours_each_pct": o_each,
                "paper_table_pct": p,
                "paper_text_pct": text,
            }
        )
    return out


def text_ratios(ours: dict, paper: dict) -> list[dict]:
    """Other ratios the text quotes: Kobe ~5x El Centro (conventional peaks), Mexico isolated
    about twice the conventional pier shear."""
    out = []
    if "kobe" in ours and "el_centro" in ours:
        f = lambda t: t["kobe"]["conventional"]["VP1"] / t["el_centro"]["conventional"]["VP1"]  # noqa: E731
        out.append(
            {
                "what": "Kobe / El Centro conventional VP1 (text: about 5 times)",
                "ours": f(ours),
                "paper_table": f(paper),
                "paper_text": 5.0,
            }
        )
    if "mexico" in ours:
        f = lambda t: t["mexico"]["isolated"]["VP1"] / t["mexico"]["conventional"]["VP1"]  # noqa: E731
        out.append(
            {
                "what": "Mexico isolated / conventional VP1 (text: twice as much)",
                "ours": f(ours),
                "paper_table": f(paper),
                "paper_text": 2.0,
            }
        )
    return out


def _finding(text: str, holds: bool, detail: str) -> dict:
    return {
        "finding": text,
        "holds": bool(holds),
        "verdict": "holds" if holds else "does not hold",
        "detail": detail,
    }


def qualitative_findings(table: dict) -> list[dict]:
    """The paper's qualitative findings checked on ``table`` (records present only)."""
    out = []
    for rec in ("el_centro", "kobe", "mexico"):
        if rec not in table:
            continue
        c, i = table[rec]["conventional"], table[rec]["isolated"]
        ratio = max(i["VP1"], i["VP2"]) / max(c["VP1"], c["VP2"])
        detail = (
            f"{RECORD_TITLES[rec]}: VP conventional {c['VP1']:.0f}/{c['VP2']:.0f} kN, "
            f"isolated {i['VP1']:.0f}/{i['VP2']:.0f} kN (ratio {ratio:.3f})"
        )
        if rec == "mexico":
            holds = min(i["VP1"], i["VP2"]) > max(c["VP1"], c["VP2"])
            out.append(_finding("isolation amplifies pier shear for Mexico", holds, detail))
        else:
            holds = max(i["VP1"], i["VP2"]) < min(c["VP1"], c["VP2"])
            out.append(
                _finding(f"isolation cuts pier shear for {RECORD_TITLES[rec]}", holds, detail)
            )
    recs = [r for r in ("el_centro", "kobe", "mexico") if r in table]
    h = {r: table[r]["hinged"] for r in recs}
    detail = "; ".join(
        f"{RECORD_TITLES[r]} DB1 {h[r]['DB1']:.3f} cm, DB2 {h[r]['DB2']:.3f} cm" for r in recs
    )
    holds = all(max(h[r]["DB1"], h[r]["DB2"]) < 1.0 for r in recs)
    out.append(_finding("the hinge cuts bearing displacement to under 1 cm", holds, detail))
    detail = "; ".join(
        f"{RECORD_TITLES[r]} VP1 {h[r]['VP1']:.0f} kN < VP2 {h[r]['VP2']:.0f} kN "
        f"({h[r]['VP1'] / h[r]['VP2']:.3f})"
        for r in recs
    )
    holds = all(h[r]["VP1"] < h[r]["VP2"] for r in recs)
    out.append(_finding("pier 1 takes less shear than pier 2 with the hinge", holds, detail))
    return out


# --- the abutment-flexibility (gamma) and bridge-weight (beta) studies ----------------------
def _study(motion, label, values, make, dt, duration, progress) -> dict:
    T = motion.duration if duration is None else min(float(duration), motion.duration)
    peaks = []
    for v in values:
        pk = simulate(make(v), motion, dt=dt, duration=T).peaks()
        peaks.append({q: pk[q] for q in (*STUDY_QUANTITIES, "S1", "S2")})
        if progress:
            progress(f"{motion.name} {label}={v:g}")
    return {label: [float(v) for v in values], "peaks": peaks}


def abutment_flexibility_study(
    motion: GroundMotion,
    gammas=GAMMAS,
    dt: float = 0.01,
    duration: float | None = None,
    progress: Progress = None,
) -> dict:
    """Hinged bridge with the hinge made flexible (gamma x 3EI/h^3 of the pier): peaks per gamma
    and ``normalised`` (each quantity over its gamma = inf value; inf must be among ``gammas``)."""

    def make(g):
        return paper_bridge("hinged", **({} if math.isinf(g) else {"abutment_stiffness_ratio": g}))

    out = _study(motion, "gamma", gammas, make, dt, duration, progress)
    ref = out["peaks"][[math.isinf(g) for g in out["gamma"]].index(True)]
    out["normalised"] = {q: [p[q] / ref[q] for p in out["peaks"]] for q in STUDY_QUANTITIES}
    return out


def weight_study(
    motion: GroundMotion,
    betas=BETAS,
    scale_bearing_loads: bool = True,
    dt: float = 0.01,
    duration: float | None = None,
    progress: Progress = None,
) -> dict:
    """Hinged bridge with the deck mass x beta, bearing loads scaled with it or held: peaks per
    beta and ``normalised`` (over the beta = 1 values; 1 must be among ``betas``)."""

    def make(b):
        return paper_bridge("hinged", weight_ratio=b, scale_bearing_loads=scale_bearing_loads)

    out = _study(motion, "beta", betas, make, dt, duration, progress)
    out["scale_bearing_loads"] = bool(scale_bearing_loads)
    ref = out["peaks"][list(out["beta"]).index(1.0)]
    out["normalised"] = {q: [p[q] / ref[q] for p in out["peaks"]] for q in STUDY_QUANTITIES}
    return out


def deck_displacement_grows(study: dict) -> dict:
    """Does DB1/DB2 grow as gamma falls? ``monotone``: non-decreasing along gamma = inf ... 1;
    ``overall``: DB at the smallest gamma above DB at gamma = inf."""
    order = np.argsort(study["gamma"])[::-1]  # inf first
    res = {}
    for q in ("DB1", "DB2"):
        seq = np.array(study["normalised"][q])[order]
        res[q] = {
            "normalised_inf_to_smallest": seq.tolist(),
            "monotone": bool(np.all(np.diff(seq) >= -1e-9)),
            "overall": bool(seq[-1] > seq[0]),
        }
    res["monotone"] = res["DB1"]["monotone"] and res["DB2"]["monotone"]
    res["overall"] = res["DB1"]["overall"] and res["DB2"]["overall"]
    return res


def _seq(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


def study_findings(gamma: dict, beta: dict, near: float = 0.2) -> list[dict]:
    """The paper's claims on Figures 15-20 checked on our studies.

    ``gamma``: ``{record: abutment_flexibility_study}``; ``beta``: ``{record: {"loads_scaled":
    weight_study, "loads_held": weight_study}}``. Pier shears are "near 1" when every
    VP/VP(beta=1) is within a factor ``1 + near``.
    """
    out = []
    for rec, s in gamma.items():
        g = deck_displacement_grows(s)
        mono = "monotone" if g["monotone"] else "not monotone"
        out.append(_finding(
            f"deck displacement grows as gamma falls ({RECORD_TITLES[rec]})", g["overall"],
            f"{mono}; DB1/DB1(inf) at gamma = inf, 10, 5, 2, 1: "
            f"{_seq(g['DB1']['normalised_inf_to_smallest'])}; DB2: "
            f"{_seq(g['DB2']['normalised_inf_to_smallest'])}"))  # fmt: skip
    if "kobe" in gamma:
        k = gamma["kobe"]
        db = max(k["peaks"][k["gamma"].index(1.0)][q] for q in ("DB1", "DB2"))
        out.append(_finding("Kobe, gamma = 1: deck displacement below 12 cm (paper)", db < 12.0,
                            f"max DB {db:.2f} cm"))  # fmt: skip
    ar = {r: s["normalised"]["AR"][s["gamma"].index(1.0)] for r, s in gamma.items()}
    if len(ar) == 3:
        ok = ar["el_centro"] < 1 and ar["mexico"] < 1 and ar["kobe"] >= 1
        out.append(_finding("AR falls as the abutment softens, except Kobe (paper)", ok,
                            "AR(1)/AR(inf): " + ", ".join(f"{RECORD_TITLES[r]} {v:.2f}"
                                                         for r, v in ar.items())))  # fmt: skip
    worst = {}
    for reading in ("loads_scaled", "loads_held"):
        vp = [v for r in beta.values() for q in ("VP1", "VP2") for v in r[reading]["normalised"][q]]
        grow = [
            r[reading]["normalised"][q][-1] for r in beta.values() for q in ("DB1", "DB2", "AR")
        ]
        worst[reading] = max(abs(math.log(v)) for v in vp)
        ok = worst[reading] <= math.log(1.0 + near) and min(grow) > 1.0
        out.append(_finding(
            f"beta study, bearing {reading.replace('_', ' ')}: pier shears stay near 1 (within "
            f"{100 * near:.0f} %) while AR and DB grow (paper)", ok,
            f"VP/VP(1) from {min(vp):.2f} to {max(vp):.2f}; DB, AR at beta = {BETAS[-1]:g}: "
            f"{min(grow):.2f} to {max(grow):.2f}"))  # fmt: skip
    if worst:
        best = min(worst, key=worst.get)
        out.append({"finding": "beta study: the reading closer to the paper", "holds": True,
                    "verdict": best, "detail": f"largest |log VP/VP(1)|: scaled "
                    f"{worst['loads_scaled']:.2f}, held {worst['loads_held']:.2f}"})  # fmt: skip
    return out


def _num(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"


def format_study_markdown(study: dict, key: str, title: str) -> str:
    """One study as a Markdown table: peak (ratio to the reference case) per quantity."""
    head = f"| {key} | " + " | ".join(STUDY_QUANTITIES) + " |"
    lines = [f"### {title}", "", head, "|---:|" + "---:|" * len(STUDY_QUANTITIES)]
    for i, v in enumerate(study[key]):
        cells = [f"{_num(study['peaks'][i][q])} ({study['normalised'][q][i]:.2f})"
                 for q in STUDY_QUANTITIES]  # fmt: skip
        lines.append(f"| {'inf' if math.isinf(v) else f'{v:g}'} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# --- formatting ---------------------------------------------------------------------------
def _fmt(q: str, v: float, paper: bool = False) -> str:
    if q[:2] in ("DP", "DB"):
        return f"{v:.2f}" if paper else f"{v:.3f}"
    return f"{v:.0f}"


def format_table2_markdown(ours: dict, paper: dict, title: str = "") -> str:
    """Markdown: per record, each quantity with ours / paper / ratio for the three columns."""
    lines = [f"### {title}", ""] if title else []
    head = (
        "| quantity | "
        + " | ".join(f"{CONFIG_TITLES[c]} ours | paper | ratio" for c in CONFIGURATIONS)
        + " |"
    )
    for rec in ours:
        lines += [
            f"**{RECORD_TITLES.get(rec, rec)}**",
            "",
            head,
            "|---|" + "---:|" * (3 * len(CONFIGURATIONS)),
        ]
        for q in QUANTITIES:
            cells = [f"{q} ({UNITS[q[:2]]})"]
            for c in CONFIGURATIONS:
                o, p = ours[rec][c][q], paper[rec][c][q]
                ratio = f"{o / p:.3f}" if p else ("0 = 0" if abs(o) < 1e-9 else "-")
                cells += [_fmt(q, o), _fmt(q, p, True), ratio]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def format_summary_markdown(cmp: dict) -> str:
    """The score lines and the entries off by more than the first tolerance."""
    within = ", ".join(f"{n} within {k}" for k, n in cmp["within"].items())
    lines = [
        f"- rms log error: {cmp['rms_log_error']:.4f} over {cmp['n_nonzero']} nonzero entries",
        f"- {within} (of {cmp['n_nonzero']}); largest deviation "
        f"{100 * cmp['max_abs_deviation']:.1f} %",
        f"- zero entries (AR without a hinge): {len(cmp['zero_entries'])}, ours all zero: "
        f"{'yes' if cmp['zero_entries_all_zero'] else 'no'}",
    ]
    t = 100 * cmp["tolerances"][0]
    if cmp["off"]:
        lines.append(f"- entries off by more than {t:g} %:")
        for e in cmp["off"]:
            lines.append(
                f"  - {RECORD_TITLES[e['record']]} {e['configuration']} {e['quantity']}: "
                f"ours {_fmt(e['quantity'], e['ours'])} vs paper "
                f"{_fmt(e['quantity'], e['paper'], True)} "
                f"({100 * (e['ratio'] - 1):+.1f} %)"
            )
    else:
        lines.append(f"- no entry off by more than {t:g} %")
    return "\n".join(lines)


def format_findings_markdown(findings: list[dict]) -> str:
    """One bullet per finding: the verdict and the numbers."""
    return "\n".join(f"- {f['finding']}: **{f['verdict']}** ({f['detail']})" for f in findings)


def format_reductions_markdown(reds: list[dict], ratios: list[dict] = ()) -> str:
    """Table of the reductions (ours, paper's table, paper's text) and the quoted ratios."""
    lines = [
        "| record | hinged vs conventional reduction of | ours | paper's table | paper's text |",
        "|---|---|---:|---:|---:|",
    ]
    for r in reds:
        each = ", ".join(
            f"{q} {v:.1f}" for q, v in zip(r["quantities"], r["ours_each_pct"], strict=True)
        )
        lines.append(
            f"| {RECORD_TITLES[r['record']]} | {r['what']} | {r['ours_pct']:.1f} % "
            f"({each}) | {r['paper_table_pct']:.1f} % | {r['paper_text_pct']:.0f} % |"
        )
    if ratios:
        lines += [
            "",
            "| ratio quoted in the text | ours | paper's table | paper's text |",
            "|---|---:|---:|---:|",
        ]
        lines += [
            f"| {r['what']} | {r['ours']:.2f} | {r['paper_table']:.2f} | {r['paper_text']:g} |"
            for r in ratios
        ]
    return "\n".join(lines)


def check_writable(paths: Iterable[Path], overwrite: bool) -> list[Path]:
    """The paths that already exist (empty if ``overwrite``): a script refuses to run if any."""
    return [] if overwrite else [p for p in paths if Path(p).exists()]


def to_jsonable(obj: Any) -> Any:
    """Floats with inf/nan as strings, numpy scalars/arrays as lists, tuples as lists."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj
