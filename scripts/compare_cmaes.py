"""pycma against the hand-written CMA-ES it replaced, on the clairvoyant search of ``fpb-env compare``.

    python scripts/compare_cmaes.py --budget 100 1000 --search-seeds 0 1 2 [--records DIR] [--out f.json]

Both run the same search (:func:`agents.oracle.clairvoyant_schedule`: K = 10 log-levels per
record, the bounds' penalty, whole populations within the budget, the same start and sigma0)
on the same records (the three synthetic motions ``fpb-env compare`` tests on by default, and
the paper's three records when ``--records`` holds them), the same budgets and search seeds,
with no result cache. The table gives, per record and optimizer, the mean, best and worst score
reached over the seeds (lower is better) and the wall time of each whole search (all records);
``--out`` writes every value as JSON. The hand-written version is kept here, as it was in
``agents/oracle/cmaes.py``, only as the baseline of this comparison.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np


class HandCMAES:
    """The hand-written CMA-ES (Hansen 2016, ``purecma``'s updates) that ``agents.oracle`` used."""

    def __init__(self, x0, sigma0: float, rng: np.random.Generator, popsize: int | None = None) -> None:
        self.mean = np.asarray(x0, dtype=float).copy()
        N = self.N = self.mean.size
        self.sigma = float(sigma0)
        self.rng = rng
        lam = self.lam = int(popsize or 4 + int(3 * math.log(N)))
        mu = self.mu = lam // 2
        w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        self.w = w / w.sum()
        self.mueff = 1.0 / float(np.sum(self.w**2))
        me = self.mueff
        self.cc = (4 + me / N) / (N + 4 + 2 * me / N)
        self.cs = (me + 2) / (N + me + 5)
        self.c1 = 2 / ((N + 1.3) ** 2 + me)
        self.cmu = min(1 - self.c1, 2 * (me - 2 + 1 / me) / ((N + 2) ** 2 + me))
        self.damps = 1 + 2 * max(0.0, math.sqrt((me - 1) / (N + 1)) - 1) + self.cs
        self.chiN = math.sqrt(N) * (1 - 1 / (4 * N) + 1 / (21 * N**2))
        self.pc, self.ps = np.zeros(N), np.zeros(N)
        self.C, self.B, self.D = np.eye(N), np.eye(N), np.ones(N)
        self.evaluations = 0
        self._since_eig = 0

    def ask(self) -> np.ndarray:
        """``lambda`` candidates ``(lambda, N)``."""
        z = self.rng.standard_normal((self.lam, self.N))
        return self.mean + self.sigma * (z * self.D) @ self.B.T

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Update from the candidates ``X`` (as asked) and their values ``f`` (lower is better)."""
        X, f = np.asarray(X, dtype=float), np.asarray(f, dtype=float)
        N, mu = self.N, self.mu
        self.evaluations += len(f)
        idx = np.argsort(f, kind="stable")[:mu]
        old = self.mean
        self.mean = self.w @ X[idx]
        y = (self.mean - old) / self.sigma
        inv_sqrt = self.B @ np.diag(1.0 / self.D) @ self.B.T
        self.ps = (1 - self.cs) * self.ps + math.sqrt(self.cs * (2 - self.cs) * self.mueff) * (inv_sqrt @ y)
        gen = self.evaluations / self.lam
        hsig = float(np.linalg.norm(self.ps) / math.sqrt(1 - (1 - self.cs) ** (2 * gen)) / self.chiN
                     < 1.4 + 2 / (N + 1))  # fmt: skip
        self.pc = (1 - self.cc) * self.pc + hsig * math.sqrt(self.cc * (2 - self.cc) * self.mueff) * y
        art = (X[idx] - old) / self.sigma
        self.C = ((1 - self.c1 - self.cmu) * self.C
                  + self.c1 * (np.outer(self.pc, self.pc) + (1 - hsig) * self.cc * (2 - self.cc) * self.C)
                  + self.cmu * (art.T * self.w) @ art)  # fmt: skip
        self.sigma *= math.exp((self.cs / self.damps) * (np.linalg.norm(self.ps) / self.chiN - 1))
        self._since_eig += 1
        if self._since_eig >= max(1, int(1 / (10 * N * (self.c1 + self.cmu)))):
            self._since_eig = 0
            self.C = np.triu(self.C) + np.triu(self.C, 1).T
            d2, self.B = np.linalg.eigh(self.C)
            self.D = np.sqrt(np.maximum(d2, 1e-300))


def record_sets(records_dir: str | None) -> list[tuple[str, list]]:
    """``[(set, records)]``: ``fpb-env compare``'s default synthetic motions, and the paper's."""
    from fpb_env.analysis.table2 import paper_records
    from fpb_env.motion.synthetic import default_motion

    sets = [("synthetic", [default_motion(s) for s in range(3)])]
    if records_dir is not None:
        sets.append(("paper", list(paper_records(records_dir).values())))
    return sets


def measure(records, budgets, seeds, log=print) -> list[dict]:
    """One row per (optimizer, budget, search seed): its wall time and every record's score."""
    from agents.evaluation import DEVICE_ENV_V1, references
    from agents.oracle import clairvoyant, clairvoyant_schedule, cmaes, oracle_constant

    refs = references(records)
    orc = oracle_constant(records, refs, env_id=DEVICE_ENV_V1, seed=0)
    rows = []
    for budget in budgets:
        for name, cls in (("hand-written", HandCMAES), ("pycma", cmaes.CMAES)):
            for s in seeds:
                clairvoyant.CMAES = cls  # the one name the search takes its optimizer from
                try:
                    t0 = time.perf_counter()
                    res = clairvoyant_schedule(records, refs, orc, env_id=DEVICE_ENV_V1, seed=0, budget=budget,
                                               search_seed=s)  # fmt: skip
                    wall = time.perf_counter() - t0
                finally:
                    clairvoyant.CMAES = cmaes.CMAES
                rows.append({"optimizer": name, "budget": budget, "search_seed": s, "seconds": wall,
                             "scores": {n: r["score"] for n, r in res.items()},
                             "evaluations": {n: r["evaluations"] for n, r in res.items()},
                             "oracle_constant": {n: orc[n]["score"] for n in res}})  # fmt: skip
                log(f"  {name:12s} budget {budget:5d} seed {s}: {wall:6.1f} s, mean score "
                    f"{np.mean(list(rows[-1]['scores'].values())):.5f}")  # fmt: skip
    return rows


def table(rows: list[dict], set_name: str) -> str:
    """Markdown: per budget, record and optimizer, the scores over the seeds and the mean wall time."""
    out = [f"### {set_name}", "", "| budget | record | oracle constant | optimizer | mean score | best | worst "
           "| mean wall time of the search [s] |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for budget in dict.fromkeys(r["budget"] for r in rows):
        names = list(rows[0]["scores"])
        for rec in [*names, "mean"]:
            for opt in ("hand-written", "pycma"):
                sel = [r for r in rows if r["budget"] == budget and r["optimizer"] == opt]
                vals = [np.mean(list(r["scores"].values())) if rec == "mean" else r["scores"][rec] for r in sel]
                base = np.mean(list(sel[0]["oracle_constant"].values())) if rec == "mean" else \
                    sel[0]["oracle_constant"][rec]  # fmt: skip
                wall = f"{np.mean([r['seconds'] for r in sel]):.1f}" if rec == "mean" else ""
                out.append(f"| {budget} | {rec} | {base:.5f} | {opt} | {np.mean(vals):.5f} | {min(vals):.5f} "
                           f"| {max(vals):.5f} | {wall} |")  # fmt: skip
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """The command (see the module's docstring); 0 on success."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--budget", type=int, nargs="+", default=[100, 1000], help="evaluations per record")
    p.add_argument("--search-seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--records", default=None, help="a folder with the paper's three records (optional)")
    p.add_argument("--out", default=None, help="write every measured value to this JSON file")
    args = p.parse_args(argv)
    if any(b < 1 for b in args.budget):
        p.error(f"--budget must be positive integers, got {args.budget}")
    if args.records is not None and not Path(args.records).is_dir():
        p.error(f"--records {args.records!r} is not a folder")
    result = {}
    for set_name, records in record_sets(args.records):
        print(f"{set_name}: {[g.name for g in records]}", flush=True)
        result[set_name] = measure(records, args.budget, args.search_seeds)
        print(table(result[set_name], set_name), flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
