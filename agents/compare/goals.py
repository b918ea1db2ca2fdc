"""The goals of ``fpb-env compare``, checked for every semi-active or RL candidate (see :mod:`agents.compare`)."""

from __future__ import annotations

import math

import numpy as np


def goal_checks(rows: list[dict], best_constant: str) -> dict:
    """The goals for the best semi-active/RL controller (and each candidate) over all rows."""
    by = {}
    for r in rows:
        by.setdefault(r["controller"], []).append(r)
    hinged_j9 = {(r["record"], r["seed"]): r["J9"] for r in by.get("hinged", [])}
    mean = {n: float(np.mean([r["score"] for r in rs])) for n, rs in by.items()}
    cands = [n for n, rs in by.items() if rs[0]["group"] in ("semi-active", "rl")]
    classical = [n for n in cands if by[n][0]["group"] == "semi-active"]
    best_classical = min(classical, key=mean.get) if classical else None
    table = {}
    for n in cands:
        rs = by[n]
        f_ratio = max(r["J9"] / hinged_j9[(r["record"], r["seed"])] if hinged_j9.get(
            (r["record"], r["seed"]), 0) > 0 else 0.0 for r in rs)  # fmt: skip
        g = {
            "worst_J1_iso": max(r["J1_iso"] for r in rs),
            "worst_J3_iso": max(r["J3_iso"] for r in rs),
            "worst_force_over_hinged": f_ratio, "mean_score": mean[n],
        }
        g["shear_le_isolated_every_record"] = g["worst_J1_iso"] <= 1.0
        g["db_le_quarter_isolated_every_record"] = g["worst_J3_iso"] <= 0.25
        g["force_le_half_hinged_every_record"] = f_ratio <= 0.5
        g["better_than_best_constant"] = mean[n] < mean.get(best_constant, math.inf)
        if by[n][0]["group"] == "rl" and best_classical is not None:
            g["rl_ge_best_semi_active"] = mean[n] <= mean[best_classical]
        if by[n][0]["group"] == "rl":  # issue 11's goals (rows: the seed means per record)
            g.update(_rl_goals(n, by, mean, classical, best_constant))
        table[n] = g
    best = min(cands, key=mean.get) if cands else None
    rl = [n for n in cands if by[n][0]["group"] == "rl"]
    return {"best": best, "best_classical": best_classical, "best_constant": best_constant,
            "best_constant_score": mean.get(best_constant), "candidates": table,
            "rl_evaluated": bool(rl)}  # fmt: skip


def _rl_goals(n: str, by: dict, mean: dict, classical: list[str], best_constant: str) -> dict:
    """An RL agent against the best constant, every classical law, the oracle constant (the
    stretch line best - (best - oracle) / 3), the safety line (seed-mean J1_iso <= 1.05 on every
    record) and the acceleration line (mean J4_iso <= 1.25 x the best constant's)."""
    rs = by[n]
    c = mean.get(best_constant, math.inf)
    out = {"rl_le_best_constant": mean[n] <= c,
           "rl_le_every_classical": all(mean[n] <= mean[k] for k in classical),
           "rl_worst_J1_iso": max(r["J1_iso"] for r in rs),
           "rl_mean_J4_iso": float(np.mean([r.get("J4_iso", math.nan) for r in rs]))}  # fmt: skip
    out["rl_J1_iso_le_105_every_record"] = out["rl_worst_J1_iso"] <= 1.05
    if best_constant in by:
        j4c = float(np.mean([r.get("J4_iso", math.nan) for r in by[best_constant]]))
        out["best_constant_mean_J4_iso"] = j4c
        out["rl_J4_iso_le_125_best_constant"] = out["rl_mean_J4_iso"] <= 1.25 * j4c
    oracle = next((k for k in by if k.startswith("oracle_constant")), None)
    if oracle is not None and math.isfinite(c):
        line = c - (c - mean[oracle]) / 3.0
        out["stretch_line"] = line
        out["rl_le_stretch"] = mean[n] <= line
    return out
