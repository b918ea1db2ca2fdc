"""The reductions and qualitative findings that the paper's text quotes, checked on our Table II.

Reductions are hinged against conventional, in per cent; a finding is a dict
``{"text", "holds", "verdict", "detail"}`` (see :func:`qualitative_findings`).
"""

from __future__ import annotations

import numpy as np

from .table2 import RECORD_TITLES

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
