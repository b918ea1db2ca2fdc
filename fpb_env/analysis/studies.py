"""The paper's parameter studies: abutment flexibility (gamma, Figs 15-17) and bridge weight (beta,
Figs 18-20), normalised by gamma = inf and beta = 1; their findings and Markdown tables.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.presets import paper_bridge
from ..motion.ground_motion import GroundMotion
from ..sim.simulator import simulate
from .findings import _finding
from .table2 import RECORD_TITLES, Progress

GAMMAS = (1.0, 2.0, 5.0, 10.0, math.inf)
BETAS = (1.0, 1.5, 2.0, 2.5, 3.0)
STUDY_QUANTITIES = ("VP1", "VP2", "DB1", "DB2", "AR")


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
