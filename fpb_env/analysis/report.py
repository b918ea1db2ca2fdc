"""Formatting of the reproduction: Markdown tables of Table II, the score, the reductions and the
findings; the JSON conversion and the overwrite check the commands use.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .table2 import CONFIG_TITLES, CONFIGURATIONS, QUANTITIES, RECORD_TITLES, UNITS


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
