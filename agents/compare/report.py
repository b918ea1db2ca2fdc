"""The text, Markdown and CSV output of ``fpb-env compare``."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from fpb_env.analysis.metrics import RAW

COLS = [f"{k}_iso" for k in RAW] + ["J9", "J10", "score"]


def _fmt(v: float) -> str:
    return "inf" if v == math.inf else f"{v:.3f}" if abs(v) < 100 else f"{v:.3g}"


def table_text(summ: dict, order: list[str], stat: str, cols=COLS, md: bool = False) -> str:
    """A fixed-width (or Markdown) table of ``stat`` ("mean"/"worst") per controller."""
    head = ["controller", *cols]
    lines = []
    if md:
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    else:
        lines.append(f"{head[0]:<34}" + "".join(f"{c:>9}" for c in cols))
    for n in order:
        s = summ[n][stat]
        vals = [_fmt(s.get(c, float("nan"))) for c in cols]
        lines.append("| " + " | ".join([n, *vals]) + " |" if md
                     else f"{n:<34}" + "".join(f"{v:>9}" for v in vals))  # fmt: skip
    return "\n".join(lines)


def goals_text(goals: dict) -> str:
    """Human-readable goal checks for the best controller."""
    b = goals["best"]
    if b is None:
        return "goals: no semi-active or RL controller evaluated"
    g = goals["candidates"][b]
    ok = lambda x: "MET" if x else "NOT met"  # noqa: E731
    lines = [f"best controller (lowest mean score over all test records): {b} "
             f"(score {g['mean_score']:.4f})",
             f"  pier shear <= isolated on every record:   {ok(g['shear_le_isolated_every_record'])}"
             f"  (worst J1_iso {g['worst_J1_iso']:.3f})",
             f"  DB <= 1/4 isolated on every record:       {ok(g['db_le_quarter_isolated_every_record'])}"
             f"  (worst J3_iso {g['worst_J3_iso']:.3f})",
             f"  abutment force <= 1/2 hinged every record: {ok(g['force_le_half_hinged_every_record'])}"
             f"  (worst F/F_hinged {g['worst_force_over_hinged']:.3f})",
             f"  better than the best constant level ({goals['best_constant']}, score "
             f"{goals['best_constant_score']:.4f}): {ok(g['better_than_best_constant'])}"]  # fmt: skip
    if goals["rl_evaluated"]:
        rl = {n: v for n, v in goals["candidates"].items() if "rl_ge_best_semi_active" in v}
        for n, v in rl.items():
            lines.append(f"  {n} >= best semi-active ({goals['best_classical']}): "
                         f"{ok(v['rl_ge_best_semi_active'])} (score {v['mean_score']:.4f})")
    else:
        lines.append("  RL at least as good as the best semi-active: NOT EVALUATED (no RL policy)")
    return "\n".join(lines)


def _write_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)
