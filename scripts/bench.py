"""Benchmarks of fpb_env: speed, accuracy vs cost, OpenSees side by side, env and viaduct scaling.

Sections (each prints a table; ``--out`` writes everything as JSON):

1. Simulated steps per second of one bridge (each configuration, shear-balance method and linear
   path, paper mesh) and bridge-steps per second of ``fpb_env.sim.batch.BatchStepper`` for
   N = 1, 16, 256, 1024 bridges, 4 steps per call.
2. Accuracy against cost: the peak error (max over the Table II keys of |ours/ref - 1|) against the
   independent event-driven reference (``tests/reference_event.py``) for dt = 0.02 ... 0.001 s, for
   our exact method and for the regularised Newmark baseline (``fpb_env.sim.newmark``) at the same dt,
   with the wall time of each run.
3. OpenSees (openseespy, optional: ``pip install "openseespy>=3.7.1.2,<3.8"``) on the same
   bridge, record and dt: wall-time ratio and peak differences, plus checks of its mass matrix,
   periods, UniformExcitation and bearing load. Modelling choices (``scripts/opensees_model.py``): the
   ground motion as nodal loads ``E ag(t)`` (our free-DOF ``-M_ff r_f ag``; openseespy 3.7.1's
   UniformExcitation applies twice the inertia load of elements with ``-mass``, consistent or
   lumped, measured here as a factor 2.00 against the complete ``-M r ag``); damping
   ``rayleigh 0 0 beta 0`` (initial stiffness) on the beams and the pendulum spring (zeroLength
   ``-doRayleigh 1``) but not on the flatSliderBearing, whose stiff elastic branch would otherwise
   become a dashpot ``beta kInit`` in parallel with the slider; the normal load N = W_i applied
   on a slider node, not from self-weight.
4. Env steps per second for N = 1, 16, 256, 1024 through ``gymnasium.make_vec`` (the native
   vector env) and through the SB3 adapter (``scripts/bench_vec_env.py``'s timings).
5. Viaduct scaling: step cost against n_dof and the number of bearings q, modal and full paths.

Wall-clock timings are best of ``--repeat`` runs; the machine (2 cores) may be shared, so the load
average is recorded. Run from the repository root:

    python scripts/bench.py [--quick] [--out bench.json] [--repeat 5] [--ref-cache refs.json]
        [--skip opensees,viaduct,...]

``--quick`` (seconds, for the smoke test): short records, Kobe isolated only over the first 15 s
in section 2, fewer sizes. The records are read from ../shared/records (the paper's Kobe JMA N-S,
El Centro N-S applied at 0.01 s as the paper did, Mexico SCT1 E-W).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import BridgeSpec, GroundMotion, Stepper, paper_bridge, simulate
from fpb_env.motion.records import load_record
from fpb_env.sim.batch import BatchStepper
from fpb_env.sim.newmark import peaks_from_response, simulate_newmark

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the sibling scripts below
from opensees_model import (  # noqa: E402  (section 3's OpenSees model, optional openseespy)
    OPENSEES_YIELD_DISP,
    import_opensees,
    opensees_checks,
    opensees_run,
)

ROOT = Path(__file__).resolve().parents[1]
RECORDS = ROOT.parent / "shared" / "records"
sys.path.insert(0, str(ROOT / "tests"))

TABLE2_KEYS = ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "AR")
DTS = (0.02, 0.01, 0.005, 0.002, 0.001)
NEWMARK_VARIANTS = (  # (label, regularisation, keyword arguments)
    ("NM-ep 1e-4", "elastoplastic", {"yield_disp": 1e-4}),
    ("NM-ep 1e-5", "elastoplastic", {"yield_disp": 1e-5}),
    ("NM-tanh 1e-3", "tanh", {"v_eps": 1e-3}),
)


# ------------------------------------------------------------------------------------------------
# helpers
# ------------------------------------------------------------------------------------------------
def best_of(fn, repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls of ``fn()``."""
    best = np.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def records(quick: bool) -> dict[str, GroundMotion]:
    """The paper's records as used in Table II (El Centro's 0.02 s samples applied at 0.01 s)."""
    kobe = load_record(RECORDS / "kobe_1995_jma_ns.txt")
    out = {"kobe": kobe}
    if not quick:
        ec = load_record(RECORDS / "elcentro_1940_ns.txt")
        out["el_centro_as_paper"] = GroundMotion(ec.acceleration, 0.01, "elcentro_1940_ns@0.01s")
        out["mexico"] = load_record(RECORDS / "mexico_1985_sct1_ew.txt")
    return out


def truncate(gm: GroundMotion, duration: float) -> GroundMotion:
    """The first ``duration`` seconds of a record."""
    n = int(round(duration / gm.dt)) + 1
    return GroundMotion(gm.acceleration[:n], gm.dt, f"{gm.name}[0:{duration:g}s]")


def peak_error(pk: dict, ref: dict) -> tuple[float, str]:
    """max over the Table II keys (nonzero in ``ref``) of |pk/ref - 1|, and the worst key."""
    errs = {k: abs(pk[k] / ref[k] - 1.0) for k in TABLE2_KEYS if ref.get(k, 0.0) > 0.0}
    worst = max(errs, key=errs.get)
    return errs[worst], worst


def jsonable(x):
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    if isinstance(x, float | np.floating):
        x = float(x)
        return x if np.isfinite(x) else str(x)
    return x


def machine_info() -> dict:
    import numba

    info = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "numba_threads": numba.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "loadavg_start": list(os.getloadavg()),
        "fpb_env": fpb_env.__version__,
    }
    try:
        from importlib.metadata import version

        info["openseespy"] = version("openseespy")
    except Exception:  # noqa: BLE001
        info["openseespy"] = None
    return info


# ------------------------------------------------------------------------------------------------
# 1. steps per second
# ------------------------------------------------------------------------------------------------
def bench_single(gm: GroundMotion, dt: float, repeat: int) -> list[dict]:
    rows = []
    n = int(np.floor(gm.duration / dt + 1e-9))
    ag = np.ascontiguousarray(gm.sample(np.arange(1, n + 1) * dt))
    print(f"\n[1a] single bridge, {gm.name} {gm.duration:.1f} s at dt = {dt} s ({n} steps), best of {repeat}")
    print(
        f"{'configuration':>13} {'method':>6} {'linear':>6} {'n_dof':>5} {'q':>2} {'steps/s':>12} "
        f"{'us/step':>8} {'core ms':>8} {'simulate() ms':>13} {'iters':>5} {'slip %':>6}"
    )
    for config in ("conventional", "isolated", "hinged"):
        spec = paper_bridge(config)
        model = fpb_env.assemble(spec)
        for method in ("exact", "paper"):
            for linear in ("modal", "full"):
                st = Stepper(model, dt, method, max_block=n, linear=linear)
                cap = np.ones((n, model.n_friction))

                def run(st=st, cap=cap):
                    st.reset(0.0)
                    st.advance(ag, cap)

                run()  # compile / warm up
                core = best_of(run, repeat)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    sim = best_of(
                        lambda s=spec, m=method, li=linear: simulate(s, gm, dt, m, linear=li),
                        max(1, repeat // 2),
                    )
                r = {
                    "configuration": config,
                    "method": method,
                    "linear": linear,
                    "n_dof": model.n_dof,
                    "n_friction": model.n_friction,
                    "steps": n,
                    "core_s": core,
                    "steps_per_s": n / core,
                    "us_per_step": 1e6 * core / n,
                    "simulate_s": sim,
                    "solver_iterations_mean": float(st.iters[:n].mean()),
                    "sliding_fraction": float((st.S[:n] != 0).mean()) if model.n_friction else 0.0,
                }
                rows.append(r)
                print(
                    f"{config:>13} {method:>6} {linear:>6} {model.n_dof:>5} {model.n_friction:>2} "
                    f"{r['steps_per_s']:>12,.0f} {r['us_per_step']:>8.3f} {1e3 * core:>8.2f} "
                    f"{1e3 * sim:>13.2f} {r['solver_iterations_mean']:>5.2f} "
                    f"{100 * r['sliding_fraction']:>6.1f}"
                )
    return rows


def simulate_breakdown(spec, gm: GroundMotion, dt: float, repeat: int) -> dict:
    """Where the time of one ``simulate()`` call goes (the same steps as ``simulate``)."""
    from fpb_env.sim.results import SimulationResult
    from fpb_env.sim.simulator import capacity_schedule, check_time_step

    parts = {"assemble": [], "check_time_step": [], "Stepper()": [], "advance": [], "results": []}
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        model = fpb_env.assemble(spec)
        t1 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_time_step(model, dt)
        t2 = time.perf_counter()
        st = Stepper(model, dt, "exact", max_block=1)
        t3 = time.perf_counter()
        n = int(np.floor(gm.duration / dt + 1e-9))
        t = np.arange(n + 1) * dt
        ag = gm.sample(t)
        cap = capacity_schedule(None, n, model.n_friction)
        st.reset(ag[0])
        st.advance(np.ascontiguousarray(ag[1:]), cap)
        t4 = time.perf_counter()
        q = model.n_friction
        Z = np.vstack([np.zeros((1, 2 * model.n_dof)), st.Z[:n]])
        F = np.vstack([np.zeros((1, q)), st.F[:n]])
        S = np.vstack([np.zeros((1, q), dtype=np.int8), st.S[:n]])
        V = np.vstack([np.zeros((1, q)), st.V[:n]])
        SimulationResult.build(st, t, ag, Z, F, S, V, np.vstack([cap[:1], cap]), gm.name).peaks()
        t5 = time.perf_counter()
        for k, a, b in zip(parts, (t0, t1, t2, t3, t4), (t1, t2, t3, t4, t5), strict=True):
            parts[k].append(b - a)
    return {k: float(min(v)) for k, v in parts.items()}


def bench_batch(
    gm: GroundMotion,
    dt: float,
    sizes,
    target: float,
    repeat: int,
    m: int = 4,
    max_steps: int = 50_000,
) -> list[dict]:
    import numba

    spec = paper_bridge("isolated")
    threads_default = numba.get_num_threads()
    thread_counts = sorted({1, threads_default})
    print(
        f"\n[1b] BatchStepper, isolated bridge, {m} steps per advance() call, dt = {dt} s, "
        f"{gm.name} scaled 0.5-1.5x with random offsets per bridge, best of {repeat}; numba "
        "threads "
        f"{thread_counts} (prange over bridges)"
    )
    print(f"{'N':>5} {'threads':>7} {'steps/bridge':>12} {'bridge-steps/s':>15} {'us/call':>9} {'ns/bridge-step':>15}")
    rows = []
    rng = np.random.default_rng(0)
    n_rec = int(np.floor(gm.duration / dt))
    base = gm.sample(np.arange(n_rec) * dt)
    for N, threads in [(N, th) for N in sizes for th in thread_counts]:
        steps = int(np.clip(target / N, 400, max_steps)) // m * m
        calls = steps // m
        scale = rng.uniform(0.5, 1.5, N)
        offset = rng.integers(0, max(1, n_rec - steps), N)
        idx = (offset[:, None] + np.arange(steps)[None, :]) % n_rec
        ag_all = scale[:, None] * base[idx]  # (N, steps)
        blocks = np.ascontiguousarray(ag_all.reshape(N, calls, m).transpose(1, 0, 2))  # (calls, N, m)
        bs = BatchStepper(spec, dt, N)
        cap = np.ones((N, m, bs.model.n_friction))

        def run(bs=bs, blocks=blocks, cap=cap):
            bs.reset()
            for k in range(blocks.shape[0]):
                bs.advance(blocks[k], cap)

        numba.set_num_threads(threads)
        try:
            bs.advance(blocks[0], cap)  # compile / warm up
            t = best_of(run, repeat)
        finally:
            numba.set_num_threads(threads_default)
        r = {
            "N": N,
            "threads": threads,
            "m": m,
            "steps_per_bridge": steps,
            "calls": calls,
            "time_s": t,
            "bridge_steps_per_s": N * steps / t,
            "us_per_call": 1e6 * t / calls,
        }
        rows.append(r)
        print(
            f"{N:>5} {threads:>7} {steps:>12} {r['bridge_steps_per_s']:>15,.0f} "
            f"{r['us_per_call']:>9.2f} "
            f"{1e9 / r['bridge_steps_per_s']:>15.1f}"
        )
    return rows


# ------------------------------------------------------------------------------------------------
# 2. accuracy against cost
# ------------------------------------------------------------------------------------------------
def reference_peaks(model, gm: GroundMotion, T: float, quick: bool) -> dict:
    """Peaks of the event-driven reference (adaptive DOP853 with every stick/slip event located),
    and the same reference read only at the step times of each dt of ``DTS`` (what a stepping
    method that reports its step-end states can at best see: separates the sampling of the peak
    from the integration error).

    Settings (checked: on Kobe isolated, 15 s, rtol 1e-10 with the default max_step gives the same
    peaks to 5 digits): full rtol 1e-9, max_step 5 ms, output every 0.5 ms; quick rtol 1e-7,
    max_step 10 ms, output every 1 ms.
    """
    from reference_event import simulate_event_driven

    rtol, atol, max_step, d_out = (1e-7, 1e-10, 0.01, 1e-3) if quick else (1e-9, 1e-12, 0.005, 5e-4)
    fr = model.friction
    t_rec, a_rec = gm.time, gm.acceleration

    def ag(t):
        return float(np.interp(t, t_rec, a_rec, left=0.0, right=0.0))

    n_out = int(np.floor(T / d_out + 1e-9))
    t_eval = np.arange(n_out + 1) * d_out
    t0 = time.perf_counter()
    r = simulate_event_driven(
        model.mass,
        model.damping,
        model.stiffness,
        model.friction_location,
        model.ground_load,
        ag,
        T,
        [e.normal_load for e in fr],
        [e.mu_max for e in fr],
        [e.mu_min for e in fr],
        [e.rate for e in fr],
        t_eval=t_eval,
        t_breaks=t_rec[(t_rec > 0) & (t_rec < T)],
        rtol=rtol,
        atol=atol,
        max_step=max_step,
    )
    wall = time.perf_counter() - t0
    on_grid = {}  # the reference's peaks read only at the step times k dt of each dt of the grid
    for dt in DTS:
        stride = int(round(dt / d_out))
        if abs(stride * d_out - dt) < 1e-12:
            on_grid[str(dt)] = peaks_from_response(model, r["q"][::stride])
    return {
        "peaks": peaks_from_response(model, r["q"]),
        "peaks_on_step_grid": on_grid,
        "wall_s": wall,
        "events": len(r["events"]),
        "nfev": int(r["nfev"]),
        "rtol": rtol,
        "max_step": max_step,
        "output_dt": d_out,
    }


def bench_accuracy(cases, quick: bool, repeat: int, cache_path: Path | None) -> dict:
    cache = {}
    if cache_path is not None and cache_path.exists():
        cache = json.loads(cache_path.read_text())
    print(
        "\n[2] accuracy against cost: peak error = max over Table II keys |x/ref - 1| [%] against "
        "the "
        "event-driven reference; wall time per run [ms]"
    )
    labels = ["ours (exact)"] + [v[0] for v in NEWMARK_VARIANTS]
    grid_head = f" {'ours/grid %':>11} {'ref@grid %':>10} {'in-step %':>9}"
    head = f"{'case':>26} {'dt':>6} " + " ".join(f"{lab + ' %':>14} {'ms':>7}" for lab in labels)
    out = {"rows": [], "references": {}, "summary": []}
    warm = truncate(cases[0][2], 1.0)
    for _, reg, kw in NEWMARK_VARIANTS:  # compile before timing
        simulate_newmark(paper_bridge("isolated"), warm, 0.01, reg, **kw)
    rows_by_case: dict[str, list] = {}
    for config, rec_name, gm in cases:
        model = fpb_env.assemble(paper_bridge(config))
        T = gm.duration
        key = f"{config}/{gm.name}/{'quick' if quick else 'full'}/v2"
        if key not in cache:
            print(f"    reference {config} {gm.name} ({T:.1f} s) ...", flush=True)
            cache[key] = reference_peaks(model, gm, T, quick)
            if cache_path is not None:
                cache_path.write_text(json.dumps(jsonable(cache), indent=1))
        ref = cache[key]
        out["references"][key] = ref
        print(f"    reference {config} {gm.name}: {ref['wall_s']:.1f} s wall, {ref['events']} events")
        rows_by_case[key] = []
        for dt in DTS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = simulate(model, gm, dt)
                wall = best_of(lambda m=model, g=gm, dt=dt: simulate(m, g, dt), repeat)
            e, worst = peak_error(res.peaks(), ref["peaks"])
            grid = ref["peaks_on_step_grid"][str(dt)]
            row = {
                "configuration": config,
                "record": rec_name,
                "dt": dt,
                "ours": {"error": e, "worst_key": worst, "wall_s": wall, "peaks": res.peaks()},
                # ours against the reference read at the same step times (integration error only)
                "ours_vs_reference_on_step_grid": peak_error(res.peaks(), grid)[0],
                # what reading the exact solution at the step times alone costs (peak sampling)
                "reference_on_step_grid_error": peak_error(grid, ref["peaks"])[0],
                # our peaks over the trajectory inside the steps too (peaks(within_steps=True))
                "ours_in_step": dict(zip(("error", "worst_key"),
                                         peak_error(res.peaks(within_steps=True), ref["peaks"]), strict=True)),
            }  # fmt: skip
            for lab, reg, kw in NEWMARK_VARIANTS:
                r = simulate_newmark(model, gm, dt, reg, **kw)
                e_nm, worst_nm = peak_error(r["peaks"], ref["peaks"])
                row[lab] = {
                    "error": e_nm,
                    "worst_key": worst_nm,
                    "wall_s": r["wall_time"],
                    "not_converged": r["not_converged"],
                    "mean_iterations": float(r["iterations"][1:].mean()),
                    "peaks": r["peaks"],
                }
            out["rows"].append(row)
            rows_by_case[key].append(row)
    print(head + grid_head)
    for rows in rows_by_case.values():
        for row in rows:
            cells = " ".join(
                f"{100 * row[lab]['error']:>14.3f} {1e3 * row[lab]['wall_s']:>7.1f}"
                for lab in ["ours"] + [v[0] for v in NEWMARK_VARIANTS]
            )
            name = f"{row['configuration']}/{row['record']}"
            grid = (
                f" {100 * row['ours_vs_reference_on_step_grid']:>11.3f}"
                f" {100 * row['reference_on_step_grid_error']:>10.3f}"
                f" {100 * row['ours_in_step']['error']:>9.3f}"
            )
            print(f"{name:>26} {row['dt']:>6} {cells}{grid}")
    # summary: goals and the step Newmark needs for our error
    print(
        "    ours/grid: ours against the reference read at the same step times (integration error);"
        " ref@grid: the reference read at the step times against its continuous peaks (sampling);"
        " in-step: our peaks also over the trajectory inside every step (peaks(within_steps=True))"
    )
    print(
        "\n[2] summary: our error at dt = 0.01 (goal <= 2 %) and 0.005 (goal <= 1 %); the largest"
        " dt of the grid from which on (down to 0.001) each method stays within the target error,"
        " and its wall time [ms]"
    )
    methods = ["ours"] + [v[0] for v in NEWMARK_VARIANTS]
    print(
        f"{'case':>26} {'ours@0.01 %':>11} {'ours@0.005 %':>12} {'target':>12} " + " ".join(f"{m:>20}" for m in methods)
    )
    for key, rows in rows_by_case.items():
        by_dt = {r["dt"]: r for r in rows}
        e01, e005 = by_dt[0.01]["ours"]["error"], by_dt[0.005]["ours"]["error"]
        summ = {
            "case": key,
            "ours_error_at_0.01": e01,
            "ours_error_at_0.005": e005,
            "goal_2pct_at_0.01": e01 <= 0.02,
            "goal_1pct_at_0.005": e005 <= 0.01,
            "ours_in_step_error_at_0.01": by_dt[0.01]["ours_in_step"]["error"],
            "ours_in_step_error_at_0.005": by_dt[0.005]["ours_in_step"]["error"],
            "ours_wall_s_at_0.01": by_dt[0.01]["ours"]["wall_s"],
            "dt_needed": {},
        }
        name = key.split("/")[0] + "/" + key.split("/")[1]
        for target_name, target in (("ours@0.01", e01), ("2 %", 0.02), ("1 %", 0.01)):
            cells, need = [], {}
            for m in methods:
                dt_ok = None
                for dt in sorted(by_dt):  # from the finest: the dt grid where m stays within
                    if by_dt[dt][m]["error"] <= target * (1 + 1e-9):
                        dt_ok = dt
                    else:
                        break
                need[m] = None if dt_ok is None else {"dt": dt_ok, "wall_s": by_dt[dt_ok][m]["wall_s"]}
                cells.append(
                    f"{'< 0.001':>20}" if dt_ok is None else f"{dt_ok:>9} ({1e3 * by_dt[dt_ok][m]['wall_s']:>7.1f})"
                )
            summ["dt_needed"][target_name] = need
            label = f"{target_name} {100 * target:.2f}%" if target_name == "ours@0.01" else target_name
            first = f"{name:>26} {100 * e01:>11.3f} {100 * e005:>12.3f}"
            print(f"{first if target_name == 'ours@0.01' else '':>51} {label:>12} " + " ".join(
                f"{c:>20}" for c in cells))  # fmt: skip
        out["summary"].append(summ)
    print("    peaks over the steps' own trajectory too (in-step): error at dt = 0.01 / 0.005 [%]")
    for summ in out["summary"]:
        name = summ["case"].split("/")[0] + "/" + summ["case"].split("/")[1]
        print(f"{name:>26} {100 * summ['ours_in_step_error_at_0.01']:>11.3f} "
              f"{100 * summ['ours_in_step_error_at_0.005']:>12.3f}")  # fmt: skip
    return out


# ------------------------------------------------------------------------------------------------
# 3. OpenSees
# ------------------------------------------------------------------------------------------------
def bench_opensees(gm: GroundMotion, dt: float, repeat: int, refs: dict) -> dict:
    try:
        ops = import_opensees()
    except ImportError as exc:
        print(f"\n[3] OpenSees: skipped ({exc})")
        return {"skipped": str(exc)}
    from importlib.metadata import version

    ver = version("openseespy")
    log = Path(tempfile.mkdtemp(prefix="fpb_os_log_")) / "opensees.log"
    ops.logFile(str(log), "-noEcho")  # OpenSees' console messages go to the log, not the tables
    print(
        f"\n[3] OpenSees {ops.version()} (openseespy {ver}) vs ours, {gm.name} {gm.duration:.1f} "
        "s, "
        f"dt = {dt} s; flatSliderBearing kInit = mu_min W / {OPENSEES_YIELD_DISP:g} m; best of "
        f"{repeat}"
    )
    checks = opensees_checks(ops, gm)
    for c in ("isolated", "hinged"):
        ch = checks[c]
        print(
            f"    {c}: M max rel diff {ch['mass_max_rel_diff']:.2e}; periods max rel diff "
            f"{ch['periods_max_rel_diff']:.2e} (T1 {ch['periods_opensees'][0]:.4f} s)"
        )
    ue = checks["uniform_excitation"]
    print(
        "    UniformExcitation / ours(complete -M r ag) = "
        f"{ue['uniform_vs_ours_complete_load']:.4f}; "
        f"/ ours(free -M_ff r_f ag) = {ue['uniform_vs_ours_free_load']:.4f}; nodal loads E ag / "
        "ours = "
        f"{ue['nodal_free_vs_ours_free_load']:.4f}"
    )
    out = {
        "openseespy": ver,
        "opensees": ops.version(),
        "checks": checks,
        "runs": {},
        "yield_disp": OPENSEES_YIELD_DISP,
    }
    keys = [k for k in TABLE2_KEYS]
    for config in ("isolated", "hinged"):
        spec = paper_bridge(config)
        model = fpb_env.assemble(spec)
        n = int(np.floor(gm.duration / dt + 1e-9))
        st = Stepper(model, dt, max_block=n)
        ag = np.ascontiguousarray(gm.sample(np.arange(1, n + 1) * dt))
        cap = np.ones((n, model.n_friction))

        def core(st=st, ag=ag, cap=cap):
            st.reset(0.0)
            st.advance(ag, cap)

        core()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours = simulate(spec, gm, dt)
            # interleaved: each OpenSees run is followed by ours, so both are timed over the same
            # stretch of a shared machine; best of each
            runs, sim_t, core_t, parts_t = [], [], [], []
            for _ in range(max(1, repeat)):
                runs.append(opensees_run(ops, spec, gm, dt))
                sim_t.append(best_of(lambda spec=spec: simulate(spec, gm, dt), 3))
                core_t.append(best_of(core, 3))
                parts_t.append(simulate_breakdown(spec, gm, dt, 3))
        r = min(runs, key=lambda x: x["whole_s"])
        r["core_s"] = min(x["core_s"] for x in runs)
        sim_s, core_s = min(sim_t), min(core_t)
        parts = {k: min(p[k] for p in parts_t) for k in parts_t[0]}
        nm = simulate_newmark(model, gm, dt, "elastoplastic", yield_disp=OPENSEES_YIELD_DISP)
        pk_ours, pk_os = ours.peaks(), r["peaks"]
        ref_key = next((k for k in refs if k.startswith(f"{config}/{gm.name}/")), None)
        ref = refs[ref_key]["peaks"] if ref_key else None
        diff = {k: pk_os[k] / pk_ours[k] - 1 for k in keys if pk_ours[k] > 0}
        out["runs"][config] = {
            "opensees": r,
            "ours_simulate_s": sim_s,
            "ours_core_s": core_s,
            "ratio_whole": r["whole_s"] / sim_s,
            "ratio_core": r["core_s"] / core_s,
            "peaks_ours": pk_ours,
            "peaks_opensees": pk_os,
            "rel_diff": diff,
            "max_abs_rel_diff": max(abs(v) for v in diff.values()),
            "peaks_newmark_same_k0": nm["peaks"],
            "peaks_reference": ref,
            "ours_simulate_breakdown_s": parts,
        }
        o = out["runs"][config]
        print(
            f"\n    {config}: OpenSees whole {r['whole_s']:.3f} s, analyze {r['core_s']:.3f} s "
            f"({r['fallback_steps']} fallback steps{', FAILED' if r['failed'] else ''}; bearing N "
            f"{r['normal_force_min'] / 1e3:.1f}-{r['normal_force_max'] / 1e3:.1f} kN); ours "
            "simulate() "
            f"{1e3 * sim_s:.2f} ms, core {1e3 * core_s:.2f} ms; ratio whole "
            f"{o['ratio_whole']:.0f}x, "
            f"core {o['ratio_core']:.0f}x"
        )
        print(
            "    ours simulate() breakdown [ms]: "
            + ", ".join(f"{k} {1e3 * v:.2f}" for k, v in parts.items())
            + f" (OpenSees analyze / ours (Stepper() + advance) = "
            f"{r['core_s'] / (parts['Stepper()'] + parts['advance']):.0f}x)"
        )
        print(
            f"    {'key':>4} {'ours':>10} {'OpenSees':>10} {'OS/ours-1 %':>11} {'NM same k0':>10}"
            + (f" {'reference':>10} {'ours/ref-1 %':>12} {'OS/ref-1 %':>10}" if ref else "")
        )
        for k in keys:
            if pk_ours[k] <= 0:
                continue
            line = f"    {k:>4} {pk_ours[k]:>10.4g} {pk_os[k]:>10.4g} {100 * diff[k]:>11.3f} {nm['peaks'][k]:>10.4g}"
            if ref:
                line += (
                    f" {ref[k]:>10.4g} {100 * (pk_ours[k] / ref[k] - 1):>12.3f} {100 * (pk_os[k] / ref[k] - 1):>10.3f}"
                )
            print(line)
    text = log.read_text(errors="replace") if log.exists() else ""
    out["opensees_log_failed_steps"] = text.count("analyze failed")
    out["opensees_log"] = str(log)
    print(
        f"    OpenSees log {log}: {out['opensees_log_failed_steps']} 'analyze failed' messages "
        "(Newton steps retried with the fallback algorithms)"
    )
    return out


# ------------------------------------------------------------------------------------------------
# 4. vector env
# ------------------------------------------------------------------------------------------------
def bench_vector_env(sizes, quick: bool, repeat: int) -> dict:
    """Env steps per second through ``gymnasium.make_vec(..., vectorization_mode=
    "vector_entry_point")`` (``FPBBridgeVectorEnv``) and through the SB3 adapter (with and
    without the per-step infos), as ``scripts/bench_vec_env.py`` times them: default env
    arguments (control_dt 0.02 s, dt 0.005 s: 4 exact steps per env step), random actions, the
    reset outside the timed windows (a window with an episode end includes its autoresets);
    plus, for make_vec, one whole episode of every sub-env and the step that resets them all.
    Any failure is reported as ``{"skipped": reason}``."""
    try:
        import bench_vec_env as bv  # a sibling script (its folder is on sys.path, see the imports)
    except ImportError as exc:
        return {"skipped": f"scripts/bench_vec_env.py not importable: {exc}"}
    print(f"\n[4] vector env through make_vec and the SB3 adapter, random actions, best of {repeat}")
    print(f"{'front end':32s} {'N':>5s} {'us/step':>9s} {'env-steps/s':>12s} {'bridge-steps/s':>15s}")
    rows = []
    kwargs = {"control_dt": 0.02, "dt": 0.005}
    try:
        for N in sizes:
            steps = int(np.clip((2e3 if quick else 1e5) / N, 20, 200))
            runs = [bv.bench_gymnasium(N, steps, repeat, not quick, kwargs)]
            if not quick:
                runs += [bv.bench_sb3(N, steps, repeat, kwargs, step_info=si) for si in (True, False)]
            for r in runs:
                rows.append(r)
                print(f"{r['front_end']:32s} {N:5d} {r['us_per_vector_step']:9.1f} "
                      f"{r['env_steps_per_s']:12,.0f} {r['bridge_steps_per_s']:15,.0f}")  # fmt: skip
                if "episode_bridge_steps_per_s" in r:
                    print(f"{'  whole episode incl. resets':32s} {N:5d} {'':9s} {'':12s} "
                          f"{r['episode_bridge_steps_per_s']:15,.0f}")  # fmt: skip
    except Exception as exc:  # noqa: BLE001  (an optional front end may be missing)
        return {"skipped": f"vector env benchmark failed: {type(exc).__name__}: {exc}", "rows": rows}
    at256 = [r["bridge_steps_per_s"] for r in rows if r["num_envs"] == 256 and "make_vec" in r["front_end"]]
    if at256:
        ok = at256[0] >= 5e6
        print(f"    goal >= 5,000,000 bridge-steps/s at N = 256 through make_vec: "
              f"{'met' if ok else 'NOT met'} ({at256[0]:,.0f})")  # fmt: skip
    return {"rows": rows}


# ------------------------------------------------------------------------------------------------
# 5. viaduct scaling
# ------------------------------------------------------------------------------------------------
def viaduct(n_spans: int) -> BridgeSpec:
    """An n-span viaduct with one FPB per pier (as ``tests/test_assembly.py::_viaduct``)."""
    from fpb_env import Bearing
    from fpb_env.model.presets import DECK, PIER

    base = paper_bridge("isolated")
    return BridgeSpec(
        spans=(30.0,) * n_spans,
        deck=DECK,
        pier_heights=tuple(6.0 + 0.5 * i for i in range(n_spans - 1)),
        pier=PIER,
        bearings=tuple(Bearing("fpb", 0.8 + 0.1 * i, base.bearings[0].friction) for i in range(n_spans - 1)),
        damping=base.damping,
    )


def bench_viaduct(gm: GroundMotion, dt: float, spans, repeat: int) -> dict:
    print(f"\n[5] viaduct scaling: {gm.name} {gm.duration:.1f} s, dt = {dt} s, exact method, best of {repeat}")
    print(f"{'spans':>5} {'n_dof':>5} {'q':>3} {'linear':>6} {'us/step':>9} {'ns/(n q)':>9} {'slip %':>7}")
    n = int(np.floor(gm.duration / dt + 1e-9))
    ag = np.ascontiguousarray(gm.sample(np.arange(1, n + 1) * dt))
    rows = []
    for s in spans:
        model = fpb_env.assemble(viaduct(s))
        for linear in ("modal", "full"):
            st = Stepper(model, dt, max_block=n, linear=linear)
            cap = np.ones((n, model.n_friction))

            def run(st=st, cap=cap):
                st.reset(0.0)
                st.advance(ag, cap)

            run()
            t = best_of(run, repeat)
            slip = float((st.S[:n] != 0).mean())
            r = {
                "spans": s,
                "n_dof": model.n_dof,
                "q": model.n_friction,
                "linear": linear,
                "us_per_step": 1e6 * t / n,
                "sliding_fraction": slip,
            }
            r["ns_per_nq"] = 1e3 * r["us_per_step"] / (model.n_dof * model.n_friction)
            rows.append(r)
            print(
                f"{s:>5} {model.n_dof:>5} {model.n_friction:>3} {linear:>6} "
                f"{r['us_per_step']:>9.3f} "
                f"{r['ns_per_nq']:>9.3f} {100 * slip:>7.1f}"
            )
    fits = {}
    for linear in ("modal", "full"):
        rr = [r for r in rows if r["linear"] == linear]
        x_n = np.log([r["n_dof"] for r in rr])
        x_nq = np.log([r["n_dof"] * r["q"] for r in rr])
        y = np.log([r["us_per_step"] for r in rr])
        p_n = float(np.polyfit(x_n, y, 1)[0])
        p_nq = float(np.polyfit(x_nq, y, 1)[0])
        # local exponent between the two largest viaducts (the asymptotic regime)
        p_top = float((y[-1] - y[-2]) / (x_nq[-1] - x_nq[-2]))
        fits[linear] = {
            "exponent_vs_n_dof": p_n,
            "exponent_vs_n_q": p_nq,
            "exponent_vs_n_q_largest_pair": p_top,
            "goal_no_worse_than_n_q": max(p_nq, p_top) <= 1.1,  # 10 % slack for timing noise
        }
        print(
            f"    {linear}: cost ~ n_dof^{p_n:.2f}; ~ (n_dof q)^{p_nq:.2f} over all sizes, "
            f"(n_dof q)^{p_top:.2f} between the two largest (goal: exponent <= 1 in n_dof q)"
        )
    return {"rows": rows, "fits": fits}


# ------------------------------------------------------------------------------------------------
def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="seconds-long run (smoke test)")
    p.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    p.add_argument("--repeat", type=int, default=None, help="timing repeats (best of); 5, or 2 with --quick")
    p.add_argument("--ref-cache", type=Path, default=None, help="JSON cache of reference peaks (section 2)")
    p.add_argument(
        "--skip",
        default="",
        help="comma-separated sections to skip: single,batch,accuracy,opensees,env,viaduct",
    )
    a = p.parse_args(argv)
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
    recs = records(quick)
    kobe = recs["kobe"]
    kobe_short = truncate(kobe, 15.0) if quick else kobe
    out: dict = {"machine": info, "quick": quick, "repeat": repeat}

    if "single" not in skip:
        out["single"] = bench_single(kobe_short, 0.005, repeat)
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
    refs = {}
    if "accuracy" not in skip:
        if quick:
            cases = [("isolated", "kobe", truncate(kobe, 15.0))]
        else:
            cases = [(c, name, gm) for c in ("isolated", "hinged") for name, gm in recs.items()]
        out["accuracy"] = bench_accuracy(cases, quick, max(1, repeat // 2), a.ref_cache)
        refs = out["accuracy"]["references"]
    if "opensees" not in skip:
        out["opensees"] = bench_opensees(kobe_short, 0.005, 1 if quick else 3, refs)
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


if __name__ == "__main__":
    main()
