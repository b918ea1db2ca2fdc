"""Benchmark: simulated steps per second of the exact stepping core.

The paper's bridge under the 50 s Kobe record at dt = 0.005 s (10,000 steps), each configuration
and shear-balance method, with the paper mesh (one element per member) and with four elements
per member. The Kobe record is the one shipped with the package (``fpb_env.load_paper_record``).

    python scripts/bench_simulator.py [--repeat 7] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import GroundMotion, Stepper, paper_bridge, simulate


def kobe() -> GroundMotion:
    """The Kobe record (JMA N-S), shipped with the package."""
    return fpb_env.load_paper_record("kobe")


def bench(bridge, gm: GroundMotion, dt: float, method: str, repeat: int) -> dict:
    """Best-of-``repeat`` timings of ``simulate`` and of the stepping core on ``gm``."""
    stepper = Stepper(bridge, dt, method, max_block=1)
    n = int(round(gm.duration / dt))
    ag = np.ascontiguousarray(gm.sample(np.arange(1, n + 1) * dt))
    cap = np.ones((n, stepper.model.n_friction))
    stepper.reset(0.0)
    stepper.advance(ag, cap)  # compile / warm up
    best = np.inf
    for _ in range(repeat):
        stepper.reset(0.0)
        t0 = time.perf_counter()
        stepper.advance(ag, cap)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    simulate(bridge, gm, dt=dt, method=method)
    full = time.perf_counter() - t0
    return {"n_dof": stepper.model.n_dof, "n_friction": stepper.model.n_friction, "steps": n,
            "core_s": best, "steps_per_s": n / best, "simulate_s": full,
            "solver_iterations_mean": float(stepper.iters[:n].mean())}  # fmt: skip


def main() -> None:
    """Run the benchmark and print (and with ``--json`` write) the results."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--dt", type=float, default=0.005)
    p.add_argument("--json", type=Path, default=None)
    a = p.parse_args()
    gm = kobe()
    rows = []
    print(f"fpb_env {fpb_env.__version__}, {platform.processor() or platform.machine()}, "
          f"python {platform.python_version()}, record {gm.name} {gm.duration:.1f} s, dt {a.dt} s")  # fmt: skip
    print(f"{'mesh':>6} {'configuration':>13} {'method':>6} {'n_dof':>5} {'steps/s':>12} "
          f"{'ms/record':>9} {'simulate() ms':>13} {'iters':>5}")  # fmt: skip
    for mesh in (1, 4):
        for config in ("conventional", "isolated", "hinged"):
            for method in ("exact", "paper"):
                b = paper_bridge(config, elements_per_span=mesh, elements_per_pier=mesh)
                r = bench(b, gm, a.dt, method, a.repeat) | {"mesh": mesh, "configuration": config, "method": method}
                rows.append(r)
                print(f"{mesh:>6} {config:>13} {method:>6} {r['n_dof']:>5} {r['steps_per_s']:>12,.0f} "
                      f"{1e3 * r['core_s']:>9.2f} {1e3 * r['simulate_s']:>13.1f} "
                      f"{r['solver_iterations_mean']:>5.2f}")  # fmt: skip
    if a.json:
        a.json.write_text(json.dumps({"machine": platform.platform(), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
