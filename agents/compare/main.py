"""The ``fpb-env compare`` command: parse, check the paths, tune, evaluate, write (see :mod:`agents.compare`)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from fpb_env.analysis.metrics import RAW, summarise
from fpb_env.analysis.paper import to_jsonable
from fpb_env.commands.outputs import UsageError, check_input_dir, check_input_file, check_output_dir, fail

from ..passive import ConstantLevel
from .figures import figures
from .goals import goal_checks
from .report import _write_csv, goals_text, table_text
from .runs import DEV, aggregate_rl, evaluate_all, rl_runs, specs, test_sets, training_suite, tune_all


def parse(argv):
    """The options of ``fpb-env compare`` (a leading ``--`` is dropped)."""
    p = argparse.ArgumentParser(prog="fpb-env compare", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--records", nargs="+", default=None, help="record folder(s)")
    p.add_argument("--all-files", action="store_true",
                   help="with the paper's folder, also its other record files")
    p.add_argument("--fema", choices=("nearfield", "nearfield_pulse", "nearfield_no_pulse"))
    p.add_argument("--out", default="results/compare", help="output folder")
    p.add_argument("--rl", nargs="+", default=None, help="RL model paths (seeds of an agent)")
    p.add_argument("--tuned", default=None, help="tuned parameters JSON to reuse")
    p.add_argument("--quick", action="store_true", help="small grids, synthetic training")
    p.add_argument("--full", action="store_true", help="full grids even on synthetic tests")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="env reset seeds")
    p.add_argument("--pga-g", type=float, default=None, help="scale every test record [g]")
    p.add_argument("--n-synthetic", type=int, default=3, help="synthetic test motions")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--overwrite", action="store_true")
    argv = list(argv)
    return p.parse_args(argv[1:] if argv[:1] == ["--"] else argv)  # `fpb-env compare -- ...`


def _check_paths(args) -> tuple[Path, dict | None, list[str]]:
    """``(out, tuned parameters or None, output file names)``; raises :class:`UsageError`."""
    out = check_output_dir(args.out, "--out")
    for d in args.records or []:
        check_input_dir(d, "--records")
    tuned = None
    if args.tuned:
        path = check_input_file(args.tuned, "--tuned")
        try:
            tuned = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise UsageError(f"--tuned {args.tuned!r} is not a tuned-parameters JSON: {exc}") from exc
        if not isinstance(tuned, dict):
            raise UsageError(f"--tuned {args.tuned!r} is not a tuned-parameters JSON (not an object)")
    for p in args.rl or []:
        path = Path(p)
        if not (path.exists() or path.with_suffix(".zip").is_file()):
            raise UsageError(f"--rl {p!r} does not exist")
    files = ["summary.md", "per_record.csv", "summary.csv", "results.json", "criteria.png"]
    files += [] if args.tuned else ["tuned.json"]
    return out, tuned, files


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; returns the exit status (0, or 2 on refusal/bad input)."""
    args = parse(sys.argv[1:] if argv is None else argv)
    try:  # one BLAS thread: many small products, on machines shared with training runs
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    log = lambda s: print(s, flush=True)  # noqa: E731
    t_start = time.perf_counter()
    try:  # every path the user gave, checked before anything runs
        out, tuned, files = _check_paths(args)
    except UsageError as exc:
        return fail(exc)
    existing = [out / f for f in files if (out / f).exists()] + (
        sorted(out.glob("history_*.png")) if out.is_dir() else [])
    if existing and not args.overwrite:
        print(f"error: {existing[0]} exists (and {len(existing) - 1} more); use --overwrite",
              file=sys.stderr)
        return 2
    try:
        sets = test_sets(args, log)
        # explicit --rl paths must load (an error, not a warning); ./models runs may be skipped
        paths = args.rl or ([str(p.parent) for p in sorted(Path("models").rglob("model.zip"))]
                            if Path("models").is_dir() else [])  # final models of ./models runs
        rlr, groups = rl_runs(paths, log, strict=bool(args.rl)) if paths else ([], {})
    except (ValueError, ImportError, OSError) as exc:  # UsageError is a ValueError
        return fail(exc)
    synthetic = [s for s, _ in sets] == ["synthetic"]
    quick = args.quick or (synthetic and not args.full)
    all_specs = specs()
    if args.tuned:
        log(f"tuned parameters from {args.tuned}")
    t_tune = time.perf_counter()
    if not args.tuned:
        train = training_suite(quick, log=log)
        log(f"tuning on {len(train)} training records ({'quick' if quick else 'full'} grids)")
        tuned = tune_all(all_specs, train, quick, log)
    t_tune = time.perf_counter() - t_tune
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
    records = [g for _, rs in sets for g in rs]
    log(f"test: {len(records)} records ({', '.join(f'{s}: {len(r)}' for s, r in sets)}), "
        f"seeds {args.seeds}, pga_g {args.pga_g}; {len(runs) + len(rlr)} controllers")
    plot = [g.name for s, rs in sets if s in ("paper", "synthetic") for g in rs][:3]
    rows, times, traces = evaluate_all(runs + rlr, sets, args.seeds, args.pga_g, plot, log)
    agg, spread = aggregate_rl(rows, groups)
    rows += agg
    order = list(dict.fromkeys(r["controller"] for r in rows))
    summ = {n: summarise([r for r in rows if r["controller"] == n]) for n in order}
    by_set = {s: {n: summarise([r for r in rows if r["controller"] == n and r["set"] == s])
                  for n in order} for s, _ in sets}  # fmt: skip
    goals = goal_checks([r for r in rows if r["group"] != "rl-seed"], best_constant)
    runtime = time.perf_counter() - t_start
    # --- print and write
    text = [f"## mean over {len(records)} test records x {len(args.seeds)} seed(s) "
            "(J1-J8 / isolated bridge; J9 F/W; J10 E_dev/E_in; score = (J1+J3+J9/J9_hinged)/3)",
            table_text(summ, order, "mean"), "", "## worst record", table_text(summ, order, "worst"),
            "", goals_text(goals)]  # fmt: skip
    if spread:
        text += ["", "RL over seeds (mean score): " + "; ".join(
            f"{k}: {v['mean']:.4f} +- {v['std']:.4f} [{v['min']:.4f}, {v['max']:.4f}], "
            f"{v['seeds']} seeds{' (fewer than 5!)' if v['seeds'] < 5 else ''}"
            for k, v in spread.items())]  # fmt: skip
    text += ["", f"best constant level (training suite): {best_constant}; runtime {runtime:.1f} s"
             f" (tuning {t_tune:.1f} s, evaluation {sum(times.values()):.1f} s)"]
    print("\n".join(text))
    out.mkdir(parents=True, exist_ok=True)
    conv_cols = [f"{k}_conv" for k in RAW]
    md = ["# Controller comparison", "", f"Test sets: {', '.join(f'{s} ({len(r)})' for s, r in sets)}; "
          f"seeds {args.seeds}; PGA scaling {args.pga_g}.", "", "Criteria: see `fpb_env.analysis.metrics`;"
          " score = (J1_iso + J3_iso + J9/J9_hinged)/3 per record, averaged.", ""]  # fmt: skip
    for s_name, sm in [("all test records", summ)] + [(s, by_set[s]) for s, _ in sets]:
        for stat in ("mean", "worst"):
            md += [f"## {stat}, {s_name} (normalised by the isolated bridge)", "",
                   table_text(sm, order, stat, md=True), ""]
        md += [f"## mean, {s_name} (normalised by the conventional bridge)", "",
               table_text(sm, order, "mean", conv_cols, md=True), ""]  # fmt: skip
    md += ["## Goals", "", "```", goals_text(goals), "```", "", "## Tuned parameters", "",
           "```json", json.dumps({k: {"params": v["params"], "train_score": v["score"]}
                                  for k, v in tuned.items()}, indent=1), "```", ""]  # fmt: skip
    (out / "summary.md").write_text("\n".join(md))
    _write_csv(out / "per_record.csv", rows)
    _write_csv(out / "summary.csv", [{"controller": n, "stat": st, **summ[n][st]}
                                     for n in order for st in ("mean", "worst")])  # fmt: skip
    if not args.tuned:
        (out / "tuned.json").write_text(json.dumps(to_jsonable(tuned), indent=1))
    res = {"argv": argv, "sets": {s: [g.name for g in r] for s, r in sets}, "tuned": tuned,
           "best_constant": best_constant, "summary": summ, "by_set": by_set, "goals": goals,
           "rl_spread": spread, "eval_seconds": times, "tune_seconds": t_tune,
           "runtime_seconds": runtime, "rows": rows}
    (out / "results.json").write_text(json.dumps(to_jsonable(res), indent=1))
    if not args.no_figures:
        sa = [n for n in order if summ[n]["n"] and rows[[r["controller"] for r in rows]
              .index(n)]["group"] in ("semi-active", "rl")]  # fmt: skip
        best_sa = sorted(sa, key=lambda n: summ[n]["mean"]["score"])[:2]
        show = ["isolated", "hinged", best_constant, *best_sa]
        figures(out, summ, order, traces, list(dict.fromkeys(show)))
    written = [f for f in files if not (args.no_figures and f.endswith(".png"))]
    log(f"wrote {out}/ ({', '.join(written)}{'' if args.no_figures else ', history_*.png'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
