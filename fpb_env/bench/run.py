"""The ``fpb-env bench`` command: the sections in order, one JSON (see :mod:`fpb_env.bench`)."""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from fpb_env._threads import openmp_wait_defaults
from fpb_env.commands.outputs import UsageError, check_input_dir, check_output_file, fail

from .accuracy import bench_accuracy
from .biaxial import bench_biaxial
from .cold import DEFAULT_ROWS, ROWS, bench_cold, check_source, default_source, parse_rows
from .common import DEFAULT_RECORDS, jsonable, machine_info, records, truncate
from .env import bench_vector_env
from .features import bench_features
from .opensees import bench_opensees
from .speed import bench_batch, bench_single, bench_vertical
from .viaduct import bench_viaduct


def main(argv=None) -> dict | int:
    """Run the sections; returns the results (a dict), or the exit status 2 for unusable paths."""
    from fpb_env import bench

    p = argparse.ArgumentParser(prog="fpb-env bench", description=bench.__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--quick", action="store_true", help="seconds-long run (smoke test)")
    p.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    p.add_argument("--overwrite", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--records", type=Path, default=DEFAULT_RECORDS,
                   help="folder whose files replace the shipped records of the same name (default: the shipped ones)")
    p.add_argument("--repeat", type=int, default=None, help="timing repeats (best of); 5, or 2 with --quick")
    p.add_argument("--ref-cache", type=Path, default=None, help="JSON cache of reference peaks (section 2)")
    p.add_argument(
        "--skip",
        default="",
        help="comma-separated sections to skip: single,batch,biaxial,accuracy,opensees,opensees-nonlinear,env,"
        "viaduct",
    )
    p.add_argument("--cold", action="store_true",
                   help="only the cold-start table: each row in a fresh process on an empty numba cache")
    p.add_argument("--cold-rows", default=",".join(DEFAULT_ROWS),
                   help=f"with --cold: comma-separated rows among {','.join(ROWS)} (default: all but tests)")
    p.add_argument("--source", type=Path, default=None,
                   help="with --cold: the checkout to measure (default: $FPB_ENV_COLD_SOURCE, else this one)")
    p.add_argument("--no-warm", action="store_true", help="with --cold: skip the warm rerun of each row")
    a = p.parse_args(argv)
    try:  # before anything runs
        if a.out is not None:
            check_output_file(a.out, "--out", a.overwrite)
        if a.cold:
            try:
                cold = parse_rows(a.cold_rows), check_source(a.source or default_source())
            except ValueError as exc:
                raise UsageError(str(exc)) from None
        if a.ref_cache is not None and not a.ref_cache.is_file():
            check_output_file(a.ref_cache, "--ref-cache")  # a cache: reused and updated if it exists
        if not a.cold:
            check_input_dir(a.records, "--records")
    except UsageError as exc:
        return fail(exc)
    if a.cold:
        return _cold(a, *cold)
    openmp_wait_defaults()  # before numba's first parallel launch (see fpb_env._threads)
    quick = a.quick
    repeat = a.repeat or (2 if quick else 5)
    skip = {s.strip() for s in a.skip.split(",") if s.strip()}
    t_start = time.perf_counter()
    info = machine_info()
    print(
        f"fpb_env {info['fpb_env']} | {info['platform']} | python {info['python']} | numpy "
        f"{info['numpy']} | "
        f"numba {info['numba']} ({info['numba_threads']} threads) | {info['cpu_count']} cores | "
        "load average "
        f"{info['loadavg_start'][0]:.2f} (shared machine: timings are best of {repeat}) | "
        f"{'quick' if quick else 'full'} run"
    )
    recs = records(quick, a.records)
    kobe = recs["kobe"]
    kobe_short = truncate(kobe, 15.0) if quick else kobe
    out: dict = {"machine": info, "quick": quick, "repeat": repeat}

    if "single" not in skip:
        out["single"] = bench_single(kobe_short, 0.005, repeat)
        out["single_vertical"] = bench_vertical(kobe_short, 0.005, repeat)
        out["single_features"] = bench_features(kobe_short, 0.005, repeat)
    if "batch" not in skip:
        sizes = (1, 16, 256, 1024)
        out["batch"] = bench_batch(
            kobe, 0.005, sizes, 5e4 if quick else 4e6, repeat, max_steps=10_000 if quick else 50_000
        )
        r256 = max((r for r in out["batch"] if r["N"] == 256), key=lambda r: r["bridge_steps_per_s"])
        out["batch_goal_5M_at_256"] = r256["bridge_steps_per_s"] >= 5e6
        print(
            f"    goal >= 5,000,000 bridge-steps/s at N = 256: "
            f"{'met' if out['batch_goal_5M_at_256'] else 'NOT met'} (best "
            f"{r256['bridge_steps_per_s']:,.0f}, "
            f"{r256['threads']} thread(s))"
        )
    if "biaxial" not in skip:
        out["biaxial"] = bench_biaxial(kobe_short, 0.005, repeat, quick=quick, target=5e4 if quick else 2e5,
                                       max_steps=10_000 if quick else 50_000)  # fmt: skip
    refs = {}
    if "accuracy" not in skip:
        if quick:
            cases = [("isolated", "kobe", truncate(kobe, 15.0))]
        else:
            cases = [(c, name, gm) for c in ("isolated", "hinged") for name, gm in recs.items()]
        out["accuracy"] = bench_accuracy(cases, quick, max(1, repeat // 2), a.ref_cache)
        refs = out["accuracy"]["references"]
    if "opensees" not in skip:
        out["opensees"] = bench_opensees(kobe_short, 0.005, 1 if quick else 3, refs, quick=quick,
                                         nonlinear="opensees-nonlinear" not in skip)  # fmt: skip
    if "env" not in skip:
        out["env"] = bench_vector_env((1, 16) if quick else (1, 16, 256, 1024), quick, repeat)
        if "skipped" in out["env"]:
            print(f"\n[4] env steps per second: skipped: {out['env']['skipped']}")
    if "viaduct" not in skip:
        spans = (3, 10, 30) if quick else (3, 10, 20, 30)
        out["viaduct"] = bench_viaduct(truncate(kobe, 5.0 if quick else 20.0), 0.005, spans, repeat)
    info["loadavg_end"] = list(os.getloadavg())
    out["total_wall_s"] = time.perf_counter() - t_start
    print(f"\ntotal {out['total_wall_s']:.1f} s; load average at the end {info['loadavg_end'][0]:.2f}")
    if a.out is not None:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps(jsonable(out), indent=1))
        print(f"wrote {a.out}")
    return out


def _cold(a, rows: list[str], source: Path) -> dict:
    """The ``--cold`` run: the table, then the JSON (machine info, the rows)."""
    info = machine_info()
    print(f"fpb_env {info['fpb_env']} | {info['cpu_count']} cores | load average {info['loadavg_start'][0]:.2f}")
    t0 = time.perf_counter()
    out = {"machine": info, "cold": bench_cold(rows, source, warm=not a.no_warm)}
    info["loadavg_end"] = list(os.getloadavg())
    out["total_wall_s"] = time.perf_counter() - t0
    if a.out is not None:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps(jsonable(out), indent=1))
        print(f"wrote {a.out}")
    return out
