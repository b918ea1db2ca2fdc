"""The non-causal references of ``fpb-env compare``: the per-record oracle constant and the
clairvoyant schedule (:mod:`agents.oracle`) on the test records, as rows beside the
controllers (group ``non-causal``: never goal candidates), and the constant-level front of the
Pareto figure (the oracle's grid, every level's mean over the test records).

Units: levels [-]; ``pga_g`` [g].
"""

from __future__ import annotations

import time

import numpy as np

from ..oracle import clairvoyant_schedule, oracle_constant
from .runs import DEV

ORACLE = "oracle_constant (non-causal)"
CLAIRVOYANT = "clairvoyant (non-causal)"


def noncausal(records, set_of, seeds, pga_g, refs, *, budget: int, cache=None, log=print) -> tuple[list, dict, dict]:
    """``(rows, front, seconds)``: the rows of both references (seed ``seeds[0]``, repeated for
    every seed: they do not depend on it without observation noise), the constant-level front
    ``{"levels", "J1_iso", "J3_iso", "J9", "score"}`` (means over the records) and the time of
    each part [s] (``budget`` 0: no clairvoyant)."""
    seed = seeds[0]
    t0 = time.perf_counter()
    orc = oracle_constant(records, refs, env_id=DEV, pga_g=pga_g, seed=seed, cache=cache)
    seconds = {"oracle_constant": time.perf_counter() - t0}
    log(f"oracle constant on {len(records)} records in {seconds['oracle_constant']:.1f} s")
    clair = {}
    if budget > 0:
        t0 = time.perf_counter()
        clair = clairvoyant_schedule(records, refs, orc, env_id=DEV, pga_g=pga_g, seed=seed, budget=budget,
                                     cache=cache)  # fmt: skip
        seconds["clairvoyant"] = time.perf_counter() - t0
        log(f"clairvoyant schedule on {len(records)} records in {seconds['clairvoyant']:.1f} s "
            f"(budget {budget} per record)")
    rows = []
    def levels(r):
        return {"levels": " ".join(f"{x:.4g}" for x in r["levels"])}

    for name, res, extra in ((ORACLE, orc, lambda r: {"level": r["level"]}), (CLAIRVOYANT, clair, levels)):
        for s in seeds:
            for gm in records:
                if gm.name not in res:
                    continue
                r = res[gm.name]
                rows.append({**r["row"], "controller": name, "group": "non-causal", "record": gm.name,
                             "set": set_of[gm.name], "seed": s, "pga_g": pga_g, **extra(r),
                             "evaluations": r["evaluations"], "seconds": float("nan")})  # fmt: skip
    grids = [orc[gm.name]["grid"] for gm in records]
    front = {"levels": grids[0]["levels"]}
    for k in ("J1_iso", "J3_iso", "J9", "score"):
        front[k] = np.mean([g[k] for g in grids], axis=0).tolist()
    return rows, front, seconds
