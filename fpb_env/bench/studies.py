"""Benchmark of the study executors (:mod:`fpb_env.studies`): throughput, Ray against local, the
near-field MSA, and the numbers of a scaling model.

    python scripts/bench_studies.py                    # all sections
    python scripts/bench_studies.py --quick            # a small study (smoke test; no figure)
    python scripts/bench_studies.py --skip ray,msa

Sections:

1. **local**: a synthetic study of >= 2,000 controller runs (100 records x 10 PGA stripes x 2
   controllers, 20 s + 5 s tail each; plus the 2,000 reference runs), on every core. Bridge-steps
   count every simulated dt step, the references' included. Printed: the simulation (scaling,
   stepping, in-kernel reduction to J's) and the table building separately, the driver's own
   time (validate, plan, warm-up) and the bridge-steps/s.
2. **ray**: the same study on a local Ray of the same CPUs: ``ray.init`` reported separately,
   the ratio to the local executor's rate, and the per-chunk overhead: (CPUs x wall - sum of the
   tasks' own seconds) / tasks.
3. **msa**: the FEMA P695 near-field set (56 components) x 10 Sa(1.80 s) stripes x 4 controllers
   (isolated, hinged, constant 0.1, intensity ratchet), local; the wall time of ``run``.

The scaling model printed at the end: T(N nodes of c CPUs) = T_serial + (W + n_tasks x o) /
(N c), with T_serial the driver's time (validate, plan, warm-up, table), W the sum of the tasks'
seconds and o the per-chunk overhead. Figures from a shared machine mean little: run it on a
quiet one (the load average is printed).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path
from typing import Any

__all__ = ["main"]


def _study(n_records: int, n_stripes: int, duration_s: float, name: str, chunk_steps: int | None = None):
    from ..studies import ControllerSpec, Ladder, Records, Study

    ctl = (ControllerSpec("constant_0.1", "fpb_env.benchmark.passive:ConstantLevel", {"level": 0.1}),
           ControllerSpec("lyapunov", "agents.semi_active:LyapunovBangBang", {"high": 0.2}))  # fmt: skip
    kw = {} if chunk_steps is None else {"chunk_steps": chunk_steps}
    return Study(Records("synthetic", n=n_records, duration_s=duration_s), Ladder.linspace(0.1, 1.0, n_stripes),
                 ctl, name=name, **kw)  # fmt: skip


def _timed_run(study, executor) -> dict[str, Any]:
    from ..studies import run

    per_task: list[float] = []
    t0 = time.perf_counter()
    df = run(study, executor, progress=lambda info: per_task.append(info["seconds"]))
    wall = time.perf_counter() - t0
    t = dict(df.attrs["timing"])
    t.update(wall_s=wall, runs=len(df), tasks=len(per_task), task_seconds=sum(per_task),
             rate=t["bridge_steps"] / t["simulate_s"], driver_s=wall - t["simulate_s"] - t["init_s"])  # fmt: skip
    return t


def _line(name: str, t: dict[str, Any]) -> str:
    return (f"{name:<6} {t['runs']:>6} runs {t['tasks']:>4} tasks  {t['bridge_steps'] / 1e6:>7.1f} M steps  "
            f"simulate {t['simulate_s']:>6.2f} s = {t['rate'] / 1e6:>5.2f} M/s  table {t['table_s']:>5.2f} s  "
            f"driver {t['driver_s']:>5.2f} s  init {t['init_s']:>5.2f} s")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit status."""
    ap = argparse.ArgumentParser(prog="bench_studies", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--quick", action="store_true", help="a small study (smoke test)")
    ap.add_argument("--skip", default="", help="comma-separated sections: local, ray, msa")
    ap.add_argument("--cpus", type=int, default=None, help="CPUs (default: this process's)")
    ap.add_argument("--chunk-steps", type=int, default=None, help="bridge-steps per chunk (default: the Study's)")
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON")
    args = ap.parse_args(argv)
    from ..studies.executors import LocalExecutor, RayExecutor

    skip = {s for s in args.skip.split(",") if s}
    cpus = args.cpus or len(os.sched_getaffinity(0))
    print(f"load average {os.getloadavg()[0]:.2f}, {cpus} CPUs")
    study = _study(6, 3, 5.0, "bench-quick") if args.quick else _study(100, 10, 20.0, "bench", args.chunk_steps)
    out: dict[str, Any] = {"cpus": cpus, "load_average": os.getloadavg()[0]}
    if "local" not in skip or "ray" not in skip:
        _timed_run(_study(2, 1, 2.0, "bench-warm"), LocalExecutor(workers=1))  # compile or load the kernels
    if "local" not in skip:
        out["local"] = t = _timed_run(study, LocalExecutor(workers=cpus))
        print(_line("local", t))
    if "ray" not in skip:
        ex = RayExecutor(num_cpus=cpus)
        out["ray"] = t = _timed_run(study, ex)
        t["overhead_per_task_s"] = (cpus * t["simulate_s"] - t["task_seconds"]) / max(1, t["tasks"])
        print(_line("ray", t) + f"  overhead/chunk {t['overhead_per_task_s']:.3f} s")
        if "local" in out:
            print(f"ray / local rate: {t['rate'] / out['local']['rate']:.2f}")
    if "msa" not in skip and not args.quick:
        from ..commands.fragility import BASE, TUNED
        from ..studies import ControllerSpec, Ladder, Records, Study

        ctl = tuple(ControllerSpec(n, c, p) for n, (c, p) in {**BASE, **TUNED}.items())
        msa = Study(Records("fema-p695", set="nearfield"), Ladder.linspace(0.1, 1.0, 10, im="sa"), ctl,
                    name="bench-msa")  # fmt: skip
        out["msa"] = t = _timed_run(msa, LocalExecutor(workers=cpus))
        print(_line("msa", t) + f"  wall {t['wall_s']:.1f} s")
    base = out.get("ray") or out.get("local")
    if base:
        serial = base["driver_s"] + base["table_s"]
        o = base.get("overhead_per_task_s", 0.0)
        print(f"scaling model: T(N nodes x c CPUs) = {serial:.2f} s + ({base['task_seconds']:.1f} s + "
              f"{base['tasks']} x {o:.3f} s) / (N c); serial fraction on {cpus} CPUs: "
              f"{serial / base['wall_s']:.3f}")  # fmt: skip
    if args.out:
        args.out.write_text(json.dumps(out, indent=1, default=float))
    return 0
