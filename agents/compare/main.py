"""The ``fpb-env compare`` command: parse, check the paths, tune, evaluate, write (see :mod:`agents.compare`)."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from fpb_env.analysis.metrics import summarise
from fpb_env.commands._help import plain_text
from fpb_env.commands.outputs import UsageError, check_input_dir, check_output_dir, fail

from ..evaluation import ResultCache, references
from ..passive import ConstantLevel
from .figures import figures, pareto
from .goals import goal_checks
from .noncausal import noncausal
from .report import goals_text, new_table_text, stats_text, table_text, write_outputs
from .rl_runs import aggregate_rl, rl_runs
from .runs import (
    DEV,
    conventional_rows,
    evaluate_all,
    histories,
    recording_of,
    specs,
    test_sets,
    training_suite,
    tune_all,
)
from .stats import N_BOOT, score_stats

CLAIRVOYANT_BUDGET = 1000  # evaluations per record (full runs)
MAX_PGA_G = 10.0  # [g] over twice the largest PGA recorded: a larger --pga-g is a typo
# past these a value is a typo, not a run (its time or memory would be out of reach)
MAX_BUDGET, MAX_BOOTSTRAP, MAX_SYNTHETIC = 100_000, 100_000, 1000
QUICK_BUDGET = 100  # quick runs (the synthetic default)


def _pga(text: str) -> float | None:
    if text.lower() in ("unscaled", "none"):
        return None
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a PGA in g or 'unscaled', got {text!r}") from None
    if not 0.0 < x <= MAX_PGA_G:  # NaN too; 1e308 g overflowed the scaled record
        raise argparse.ArgumentTypeError(f"a PGA must be in (0, {MAX_PGA_G:g}] g, got {text!r}")
    return x


def parse(argv):
    """The options of ``fpb-env compare`` (a leading ``--`` is dropped)."""
    p = argparse.ArgumentParser(prog="fpb-env compare", description=plain_text(__doc__),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--records", nargs="*", default=None, metavar="DIR",
                   help="record folder(s); with no folder, the paper's three records shipped with the package")
    p.add_argument("--all-files", action="store_true",
                   help="with the paper's folder, also its other record files")
    p.add_argument("--fema", choices=("nearfield", "nearfield_pulse", "nearfield_no_pulse"))
    p.add_argument("--out", default=None, help="output folder (default results/compare); with --headroom a .json file")
    p.add_argument("--rl", nargs="+", default=None,
                   help="RL model paths or folders of seed runs (paths differing by seed<k> are one agent)")
    p.add_argument("--rl-torch", action="store_true",
                   help="RL actions by SB3's predict (default: the same MLP in numpy, agents.fast_policy)")
    p.add_argument("--tuned", default=None, help="tuned parameters JSON to reuse")
    p.add_argument("--quick", action="store_true", help="small grids, synthetic training")
    p.add_argument("--full", action="store_true", help="full grids even on synthetic tests")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="env reset seeds")
    p.add_argument("--pga-g", type=_pga, nargs="+", default=[None], metavar="G",
                   help="intensities: each scales every test record to G [g] ('unscaled': as recorded); "
                        "the first gives the goals and figures")
    p.add_argument("--n-synthetic", type=int, default=3, help="synthetic test motions")
    p.add_argument("--cache", default="results/cache", help="folder of cached references and oracles")
    p.add_argument("--no-cache", action="store_true", help="compute everything, store nothing")
    p.add_argument("--no-oracle", action="store_true", help="skip the non-causal references")
    p.add_argument("--clairvoyant-budget", type=int, default=None,
                   help=f"evaluations per record ({CLAIRVOYANT_BUDGET}; quick {QUICK_BUDGET}; 0 none)")
    p.add_argument("--bootstrap", type=int, default=N_BOOT, help="bootstrap draws of the intervals")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--headroom", action="store_true",
                   help="print the headroom table of --task (agents.headroom): passive tuned on training, "
                        "passive and causal ceilings, oracle")
    p.add_argument("--task", default=None,
                   help="a task id of fpb_env.benchmark.tasks: its whole comparison (its env, criterion and "
                        "splits), or with --headroom its headroom table")
    argv = list(argv)
    return p.parse_args(argv[1:] if argv[:1] == ["--"] else argv)  # `fpb-env compare -- ...`


def _check_paths(args, all_specs=None) -> tuple[Path, dict | None, list[str]]:
    """``(out, tuned parameters or None, output file names)``; raises :class:`UsageError`
    (``all_specs``: the controllers ``--tuned`` may name; default :func:`specs`)."""
    out = check_output_dir(args.out, "--out")
    for d in args.records or []:
        check_input_dir(d, "--records")
    if not args.no_cache:
        check_output_dir(args.cache, "--cache")
    if args.clairvoyant_budget is not None and not 0 <= args.clairvoyant_budget <= MAX_BUDGET:
        raise UsageError(f"--clairvoyant-budget must be in [0, {MAX_BUDGET}], got {args.clairvoyant_budget!r}")
    if not 1 <= args.bootstrap <= MAX_BOOTSTRAP:
        raise UsageError(f"--bootstrap must be in [1, {MAX_BOOTSTRAP}], got {args.bootstrap!r}")
    bad = [s for s in args.seeds if not 0 <= s < 2**32]
    if bad:
        raise UsageError(f"--seeds are env reset seeds in [0, 2**32), got {bad[0]!r}")
    if not 1 <= args.n_synthetic <= MAX_SYNTHETIC:
        raise UsageError(f"--n-synthetic must be in [1, {MAX_SYNTHETIC}], got {args.n_synthetic!r}")
    tuned = None
    if args.tuned:
        from .task import read_tuned

        tuned = read_tuned(args.tuned)
        check_tuned(tuned, args.tuned, all_specs)
    for p in args.rl or []:
        path = Path(p)
        if not (path.exists() or path.with_suffix(".zip").is_file()):
            raise UsageError(f"--rl {p!r} does not exist")
    files = ["summary.md", "per_record.csv", "summary.csv", "results.json", "criteria.png", "pareto.png"]
    files += [] if args.tuned else ["tuned.json"]
    return out, tuned, files


def check_tuned(tuned: dict, path: str, all_specs=None) -> None:
    """``tuned`` has the shape of the ``tuned.json`` that ``fpb-env compare`` writes: each key a
    tuned controller, each value ``{"params": {name: value}}`` with the controller's tuned
    parameter names and numbers (or strings) like those of its grid; raises :class:`UsageError`."""
    grids = {sp.name: sp.grid for sp in (specs() if all_specs is None else all_specs) if sp.grid}
    for name, entry in tuned.items():
        where = f"--tuned {path!r}: {name!r}"
        if name not in grids:
            raise UsageError(f"{where} is not a tuned controller; known: {sorted(grids)}")
        params = entry.get("params") if isinstance(entry, dict) else None
        if not isinstance(params, dict):
            raise UsageError(f"{where} must be an object with a \"params\" object, got {entry!r}")
        for key, value in params.items():
            if key not in grids[name]:
                raise UsageError(f"{where} has no parameter {key!r}; its parameters: {sorted(grids[name])}")
            kind = str if isinstance(grids[name][key][0], str) else float
            ok = isinstance(value, str) if kind is str else (
                isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value))
            if not ok:
                raise UsageError(f"{where}: {key} must be a {'string' if kind is str else 'finite number'}, "
                                 f"got {value!r}")  # fmt: skip


def _label(pga) -> str:
    return "unscaled" if pga is None else f"pga {pga:g} g"


def _runs(all_specs, tuned) -> tuple[list, str]:
    """The classical runs with their tuned parameters, and the best constant's name."""
    runs, best_constant = [], "isolated"
    level = tuned.get("constant", {}).get("params", {}).get("level")
    for sp in all_specs:
        if sp.name == "constant":  # tuned only: the swept levels are run under their names
            continue
        params = {**sp.params, **tuned.get(sp.name, {}).get("params", {})}
        runs.append((sp.name, sp.group, sp.env_id, sp.factory, params, None))
        if sp.factory is ConstantLevel and params["level"] == level:
            best_constant = sp.name
    if level is not None and best_constant == "isolated" and level != 0.0:
        best_constant = f"constant_{level:g}"  # a level outside the sweep (from --tuned)
        runs.insert(2, (best_constant, "passive", DEV, ConstantLevel, {"level": level}, None))
    return runs, best_constant


def _section(pga, records, sets, set_of, cluster, args, runs, rlr, groups, best_constant, cache, quick,
             timings, log) -> dict:  # fmt: skip
    """Every controller at one intensity: rows, summaries, intervals, goals."""
    lab = _label(pga)
    t0 = time.perf_counter()
    refs = references(records, pga_g=pga, cache=cache)
    timings[f"references ({lab})"] = time.perf_counter() - t0
    log(f"[{lab}] references of {len(records)} records in {timings[f'references ({lab})']:.1f} s")
    rows, times = evaluate_all(runs, records, set_of, args.seeds, pga, refs, log)
    timings[f"classical controllers ({lab})"] = sum(times.values())
    rl_rows, rl_times = evaluate_all(rlr, records, set_of, args.seeds, pga, refs, log) if rlr else ([], {})
    timings[f"RL policies ({lab})"] = sum(rl_times.values())
    rows = conventional_rows(records, set_of, args.seeds, pga, refs) + rows + rl_rows
    agg, spread = aggregate_rl(rows, groups)
    rows += agg
    front = None
    if not args.no_oracle:
        budget = args.clairvoyant_budget
        budget = (QUICK_BUDGET if quick else CLAIRVOYANT_BUDGET) if budget is None else budget
        nc_rows, front, secs = noncausal(records, set_of, args.seeds, pga, refs, budget=budget, cache=cache,
                                         log=log)  # fmt: skip
        rows += nc_rows
        timings.update({f"{k} ({lab})": v for k, v in secs.items()})
    t0 = time.perf_counter()
    order = list(dict.fromkeys(r["controller"] for r in rows))
    summ = {n: summarise([r for r in rows if r["controller"] == n]) for n in order}
    by_set = {s: {n: summarise([r for r in rows if r["controller"] == n and r["set"] == s])
                  for n in order} for s, _ in sets}  # fmt: skip
    stats = score_stats(rows, best_constant, cluster, args.bootstrap)
    goals = goal_checks([r for r in rows if r["group"] != "rl-seed"], best_constant)
    timings[f"statistics ({lab})"] = time.perf_counter() - t0
    groups_of = {r["controller"]: r["group"] for r in rows}
    return {"pga_g": pga, "label": lab, "rows": rows, "order": order, "summary": summ, "by_set": by_set,
            "stats": stats, "goals": goals, "rl_spread": spread, "front": front, "groups": groups_of,
            "eval_seconds": {**times, **rl_times}}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; returns the exit status (0, or 2 on refusal/bad input)."""
    args = parse(sys.argv[1:] if argv is None else argv)
    if args.headroom:
        from ..headroom.cli import run

        return run(args)
    task = None
    if args.task is not None:
        from .task import configure_1d, own_comparison

        try:
            task = configure_1d(args)
        except ValueError as exc:
            return fail(exc)
        if task.bidirectional:
            from .main2d import run_2d

            return run_2d(args, task, list(sys.argv[1:] if argv is None else argv), _check_paths)
        if own_comparison(task):  # its own criterion or splits: agents.compare.task_run
            from .task_run import run_task

            return run_task(args, task, list(sys.argv[1:] if argv is None else argv))
    args.out = "results/compare" if args.out is None else args.out
    try:  # one BLAS thread: many small products, on machines shared with training runs
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    log = lambda s: print(s, flush=True)  # noqa: E731
    t_start = time.perf_counter()
    try:  # every path the user gave, checked before anything runs
        out, tuned, files = _check_paths(args, getattr(args, "task_specs", None))
    except UsageError as exc:
        return fail(exc)
    existing = [out / f for f in files if (out / f).exists()] + (
        sorted(out.glob("history_*.png")) if out.is_dir() else [])
    if existing and not args.overwrite:
        print(f"error: {existing[0]} exists (and {len(existing) - 1} more); use --overwrite",
              file=sys.stderr)
        return 2
    timings: dict[str, float] = {}
    from fpb_env._compiled import warmup

    warmup.start(["measured"])  # cold cache: its largest kernel compiles on the other core meanwhile
    try:
        t0 = time.perf_counter()
        sets = test_sets(args, log)
        timings["records"] = time.perf_counter() - t0
        # explicit --rl paths must load (an error, not a warning); ./models runs may be skipped
        paths = args.rl or ([str(p.parent) for p in sorted(Path("models").rglob("model.zip"))]
                            if Path("models").is_dir() else [])  # final models of ./models runs
        t0 = time.perf_counter()
        rlr, groups = rl_runs(paths, log, strict=bool(args.rl), fast=not args.rl_torch) if paths else ([], {})
        timings["RL loading"] = time.perf_counter() - t0
        if "torch" in sys.modules:  # one intra-op thread: 2 ms a batched predict instead of 55 (2 loaded cores)
            sys.modules["torch"].set_num_threads(1)
    except (ValueError, ImportError, OSError) as exc:  # UsageError is a ValueError
        return fail(exc)
    cache = None if args.no_cache else ResultCache(args.cache)
    synthetic = [s for s, _ in sets] == ["synthetic"]
    quick = args.quick or (synthetic and not args.full)
    all_specs = specs() if task is None else args.task_specs
    t0 = time.perf_counter()
    if args.tuned:
        log(f"tuned parameters from {args.tuned}")
        missing = sorted({sp.name for sp in all_specs if sp.grid} - set(tuned))
        if missing:
            log(f"note: --tuned {args.tuned} has no parameters for {missing}: they run with their defaults")
    else:
        train = training_suite(quick, log=log)
        log(f"tuning on {len(train)} training records ({'quick' if quick else 'full'} grids, batched)")
        tuned = tune_all(all_specs, train, quick, log, cache=cache)
    timings["tuning"] = t_tune = time.perf_counter() - t0
    runs, best_constant = _runs(all_specs, tuned)
    records = [g for _, rs in sets for g in rs]
    set_of = {g.name: s for s, rs in sets for g in rs}
    cluster = {g.name: recording_of(g) for g in records}
    log(f"test: {len(records)} records ({', '.join(f'{s}: {len(r)}' for s, r in sets)}; "
        f"{len(set(cluster.values()))} recordings), seeds {args.seeds}, intensities "
        f"{[_label(p) for p in args.pga_g]}; {len(runs) + len(rlr)} controllers")
    sections = [_section(pga, records, sets, set_of, cluster, args, runs, rlr, groups, best_constant, cache,
                         quick, timings, log) for pga in dict.fromkeys(args.pga_g)]  # fmt: skip
    main_sec = sections[0]
    traces = {}
    if not args.no_figures:
        t0 = time.perf_counter()
        out.mkdir(parents=True, exist_ok=True)
        summ = main_sec["summary"]
        sa = [n for n in main_sec["order"] if summ[n]["n"] and main_sec["groups"][n] in ("semi-active", "rl")]
        best_sa = sorted(sa, key=lambda n: summ[n]["mean"]["score"])[:2]
        show = list(dict.fromkeys(["isolated", "hinged", best_constant, *best_sa]))
        plot = [g for s, rs in sets if s in ("paper", "synthetic") for g in rs][:3]
        shown = [r for r in runs + rlr if r[0] in show or r[0] == "isolated"]
        traces = histories(shown, plot, args.seeds[0], main_sec["pga_g"], log)
        figures(out, summ, main_sec["order"], traces, show)
        pareto(out / "pareto.png", [(s["label"], s["summary"], s["order"], s["front"], s["groups"])
                                    for s in sections])  # fmt: skip
        timings["figures"] = time.perf_counter() - t0
    # --- print and write
    text = []
    for sec in sections:
        summ, order = sec["summary"], sec["order"]
        text += [f"## [{sec['label']}] mean over {len(records)} test records x {len(args.seeds)} seed(s) "
                 "(J1-J8 / isolated bridge; J9 F/W; J10 E_dev/E_in; score = (J1+J3+J9/J9_hinged)/3; "
                 "non-causal rows know the record in advance)",
                 table_text(summ, order, "mean"), "", f"## [{sec['label']}] worst record",
                 table_text(summ, order, "worst"), "",
                 *_new_criteria(sec["label"], summ, order),
                 f"## [{sec['label']}] mean score, 95 % interval resampling recordings, and the paired "
                 f"difference to the best constant ({best_constant})",
                 stats_text(sec["stats"], order, best_constant), "", goals_text(sec["goals"])]  # fmt: skip
        if sec["rl_spread"]:
            text += ["", "RL over seeds (mean score): " + "; ".join(
                f"{k}: {v['mean']:.4f} +- {v['std']:.4f} [{v['min']:.4f}, {v['max']:.4f}], "
                f"{v['seeds']} seeds{' (fewer than 5!)' if v['seeds'] < 5 else ''}"
                for k, v in sec["rl_spread"].items())]  # fmt: skip
        text.append("")
    runtime = time.perf_counter() - t_start
    timings["total"] = runtime
    eval_total = sum(sum(s["eval_seconds"].values()) for s in sections)
    text += [f"best constant level (training suite): {best_constant}; runtime {runtime:.1f} s"
             f" (tuning {t_tune:.1f} s, evaluation {eval_total:.1f} s)",
             "time per part [s]: " + "; ".join(f"{k} {v:.1f}" for k, v in timings.items())]
    print("\n".join(text))
    write_outputs(out, args, argv, sets, sections, tuned, best_constant, timings, t_tune, runtime)
    written = [f for f in files if not (args.no_figures and f.endswith(".png"))]
    log(f"wrote {out}/ ({', '.join(written)}{'' if args.no_figures else ', history_*.png'})")
    return 0


def _new_criteria(label: str, summ: dict, order: list[str]) -> list[str]:
    """The yielding piers' criteria and the residuals, where some controller has them."""
    extra = new_table_text(summ, order, "worst")
    return [f"## [{label}] worst record: pier ductility, hinge dissipation / E_in, residual pier drift and "
            "bearing displacement [m] (at the window's end)", extra, ""] if extra else []


if __name__ == "__main__":
    sys.exit(main())
