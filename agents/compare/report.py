"""The text, Markdown and CSV output of ``fpb-env compare``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from fpb_env.analysis.metrics import RAW
from fpb_env.analysis.paper import to_jsonable

COLS = [f"{k}_iso" for k in RAW] + ["J9", "J10", "score"]
#: the yielding piers' criteria and the residuals (issue 20), shown when a controller has a value
NEW_COLS = ["pier_ductility", "curvature_ductility", "hinge_dissipation", "residual_pier_drift",
            "residual_bearing_disp"]


def _fmt(v: float) -> str:
    return "inf" if v == math.inf else f"{v:.3f}" if abs(v) < 100 else f"{v:.3g}"


def _fmt_small(v: float) -> str:
    """As ``_fmt``, with 3 significant digits below 0.01 (residuals of millimetres, in m)."""
    return f"{v:.2e}" if math.isfinite(v) and 0.0 < abs(v) < 0.01 else _fmt(v)


def new_cols(summ: dict, order: list[str]) -> list[str]:
    """The :data:`NEW_COLS` that some controller's mean has as a finite number."""
    return [c for c in NEW_COLS
            if any(math.isfinite(summ[n]["mean"].get(c, math.nan)) for n in order if summ[n].get("n"))]  # fmt: skip


def new_table_text(summ: dict, order: list[str], stat: str, md: bool = False) -> str:
    """The table of the present :data:`NEW_COLS` (pier ductility [-], the hinges' dissipation /
    input energy [-], residual pier drift and bearing displacement [m]); empty if none."""
    cols = new_cols(summ, order)
    return table_text(summ, order, stat, cols, md=md, fmt=_fmt_small) if cols else ""


def table_text(summ: dict, order: list[str], stat: str, cols=COLS, md: bool = False, fmt=_fmt) -> str:
    """A fixed-width (or Markdown) table of ``stat`` ("mean"/"worst") per controller."""
    head = ["controller", *cols]
    w = max([34, *(len(n) + 1 for n in order)])  # the name column fits the longest name
    widths = [max(9, len(c) + 1) for c in cols]  # 9 for the J columns, as before
    lines = []
    if md:
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    else:
        lines.append(f"{head[0]:<{w}}" + "".join(f"{c:>{cw}}" for c, cw in zip(cols, widths, strict=True)))
    for n in order:
        s = summ[n][stat]
        vals = [fmt(s.get(c, float("nan"))) for c in cols]
        lines.append("| " + " | ".join([n, *vals]) + " |" if md
                     else f"{n:<{w}}" + "".join(f"{v:>{cw}}" for v, cw in zip(vals, widths, strict=True)))  # fmt: skip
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
             f"{goals['best_constant_score']:.4f}): {ok(g['better_than_best_constant'])} "
             "(point estimates; see the paired interval above)"]  # fmt: skip
    if goals["rl_evaluated"]:
        rl = {n: v for n, v in goals["candidates"].items() if "rl_ge_best_semi_active" in v}
        for n, v in rl.items():
            lines.append(f"  {n} >= best semi-active ({goals['best_classical']}): "
                         f"{ok(v['rl_ge_best_semi_active'])} (score {v['mean_score']:.4f})")
            if "rl_le_best_constant" in v:
                lines.append(f"    seed mean <= best constant: {ok(v['rl_le_best_constant'])}; <= every "
                             f"classical law: {ok(v['rl_le_every_classical'])}")
                if "rl_le_stretch" in v:
                    lines.append(f"    stretch (<= {v['stretch_line']:.4f}, a third of the way to the "
                                 f"oracle constant): {ok(v['rl_le_stretch'])}")
                lines.append(f"    seed-mean J1_iso <= 1.05 on every record: "
                             f"{ok(v['rl_J1_iso_le_105_every_record'])} (worst {v['rl_worst_J1_iso']:.3f})")
                if "rl_J4_iso_le_125_best_constant" in v:
                    lines.append(f"    mean J4_iso <= 1.25 x the best constant's: "
                                 f"{ok(v['rl_J4_iso_le_125_best_constant'])} ({v['rl_mean_J4_iso']:.3f} "
                                 f"vs {v['best_constant_mean_J4_iso']:.3f})")
    else:
        lines.append("  RL at least as good as the best semi-active: NOT EVALUATED (no RL policy)")
    return "\n".join(lines)


def stats_text(stats: dict, order: list[str], best_constant: str, md: bool = False) -> str:
    """The mean score with its 95 % cluster-bootstrap interval and the paired difference to the
    best constant with its interval, per controller."""
    head = ["controller", "score", "95% CI", f"- {best_constant}", "95% CI", "recordings"]
    lines = (["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] if md
             else [f"{head[0]:<34}{head[1]:>9}{head[2]:>18}{head[3]:>22}{head[4]:>20}{head[5]:>11}"])  # fmt: skip
    for n in order:
        if n not in stats:
            continue
        s, d = stats[n]["score"], stats[n]["diff_best_constant"]
        ci = f"[{s['lo']:.4f}, {s['hi']:.4f}]"
        dd = dci = ""
        if d is not None and n != best_constant:
            dd, dci = f"{d['mean']:+.4f}", f"[{d['lo']:+.4f}, {d['hi']:+.4f}]"
        vals = [f"{s['mean']:.4f}", ci, dd, dci, str(s["clusters"])]
        lines.append("| " + " | ".join([n, *vals]) + " |" if md
                     else f"{n:<34}{vals[0]:>9}{vals[1]:>18}{vals[2]:>22}{vals[3]:>20}{vals[4]:>11}")  # fmt: skip
    return "\n".join(lines)


def _write_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(rows)


CRITERIA_TEXT = ("Criteria: see `fpb_env.analysis.metrics`; score = (J1_iso + J3_iso + J9/J9_hinged)/3 per record, "
                 "averaged.")  # fmt: skip


def write_outputs(out: Path, args, argv, sets, sections, tuned, best_constant, timings, t_tune, runtime, *,
                  cols: list[str] | None = None, conv_cols: list[str] | None = None,
                  criteria_text: str = CRITERIA_TEXT, results_extra: dict | None = None) -> None:  # fmt: skip
    """``summary.md``, ``per_record.csv``, ``summary.csv``, ``results.json`` (the first section's
    keys as before, every intensity under ``by_pga``) and ``tuned.json`` (unless ``--tuned``).
    ``cols`` / ``conv_cols`` / ``criteria_text``: the tables' columns and the criterion's line
    (default the 1-D comparison's); ``results_extra`` more keys of ``results.json``."""
    out.mkdir(parents=True, exist_ok=True)
    cols = COLS if cols is None else cols
    conv_cols = [f"{k}_conv" for k in RAW] if conv_cols is None else conv_cols
    md = ["# Controller comparison", "", f"Test sets: {', '.join(f'{s} ({len(r)})' for s, r in sets)}; "
          f"seeds {args.seeds}; intensities {[s['label'] for s in sections]}.", "",
          f"{criteria_text} Rows marked (non-causal) know the record in advance: bounds, not controllers. Intervals: "
          "95 % percentile bootstrap resampling recordings (the a/b components of a FEMA P695 recording "
          "together).", ""]  # fmt: skip
    for sec in sections:
        lab, summ, by_set, order = sec["label"], sec["summary"], sec["by_set"], sec["order"]
        md += [f"# {lab}", "", f"## mean score and paired difference to {best_constant} ({lab})", "",
               stats_text(sec["stats"], order, best_constant, md=True), ""]  # fmt: skip
        for s_name, sm in [("all test records", summ)] + [(s, by_set[s]) for s, _ in sets]:
            for stat in ("mean", "worst"):
                md += [f"## {stat}, {s_name} (normalised by the isolated bridge; {lab})", "",
                       table_text(sm, order, stat, cols, md=True), ""]
            md += [f"## mean, {s_name} (normalised by the conventional bridge; {lab})", "",
                   table_text(sm, order, "mean", conv_cols, md=True), ""]  # fmt: skip
            extra = new_table_text(sm, order, "mean", md=True)
            if extra:
                md += [f"## mean, {s_name}: pier ductility, hinge dissipation, residuals [m] ({lab})", "", extra, ""]
        md += [f"## Goals ({lab})", "", "```", goals_text(sec["goals"]), "```", ""]
    md += ["## Tuned parameters", "", "```json", json.dumps({k: {"params": v["params"], "train_score": v.get("score")}
                                                            for k, v in tuned.items()}, indent=1), "```", "",
           "## Time per part [s]", "", "```", json.dumps({k: round(v, 2) for k, v in timings.items()}, indent=1),
           "```", ""]  # fmt: skip
    (out / "summary.md").write_text("\n".join(md))
    rows = [r for sec in sections for r in sec["rows"]]
    _write_csv(out / "per_record.csv", rows)
    summary_rows = []
    for sec in sections:
        for n in sec["order"]:
            st = sec["stats"].get(n, {})
            ci = st.get("score") or {}
            d = st.get("diff_best_constant") or {}
            for stat in ("mean", "worst"):
                extra = {"score_ci_lo": ci.get("lo"), "score_ci_hi": ci.get("hi"), "diff_best_constant": d.get("mean"),
                         "diff_ci_lo": d.get("lo"), "diff_ci_hi": d.get("hi")} if stat == "mean" else {}  # fmt: skip
                summary_rows.append({"controller": n, "stat": stat, "pga_g": sec["pga_g"], **sec["summary"][n][stat],
                                     **extra})  # fmt: skip
    _write_csv(out / "summary.csv", summary_rows)
    if not args.tuned:
        (out / "tuned.json").write_text(json.dumps(to_jsonable(tuned), indent=1))
    keep = ("summary", "by_set", "stats", "goals", "rl_spread", "front", "eval_seconds")
    main = sections[0]
    res = {"argv": argv, "sets": {s: [g.name for g in r] for s, r in sets}, "tuned": tuned,
           "best_constant": best_constant, **{k: main[k] for k in keep}, "pga_g": main["pga_g"],
           "tune_seconds": t_tune, "runtime_seconds": runtime, "timings": timings, "rows": main["rows"],
           "by_pga": {sec["label"]: {k: sec[k] for k in (*keep, "pga_g")} for sec in sections},
           **(results_extra or {})}  # fmt: skip
    (out / "results.json").write_text(json.dumps(to_jsonable(res), indent=1))
