"""``fpb-env compare --task fpb_env/FPBBridge2D-v0``: the bidirectional task's comparison.

The same pipeline as the 1-D comparison (:mod:`agents.compare.main`: tune on the task's
training split, evaluate on its test split, the statistics of :mod:`~agents.compare.stats`, the
goals of :mod:`~agents.compare.goals`, the outputs of :mod:`~agents.compare.report`) on record
pairs: the controllers of :mod:`~agents.compare.runs2d`, batched through
:mod:`fpb_env.benchmark.batch2d`. Test pairs: the FEMA P695 near-field pairs (``--fema`` picks
the set or its pulse / no-pulse part), at the task's incidence angle; training pairs: the task's
(``--quick``: the synthetic pairs only, with the quick grids).

Options of the 1-D comparison that have no meaning here are refused by name before any work
(:data:`ONE_D_ONLY`): ``--records`` and ``--all-files`` (the 1-D records; the pairs come from
``--fema``), ``--rl`` and ``--rl-torch`` (no policy has been trained on the 2-D env),
``--n-synthetic`` and ``--full`` (the synthetic short run), ``--clairvoyant-budget`` (the 1-D
device oracle; the 2-D oracle is the per-pair best passive level).

Outputs in ``--out``: ``summary.md``, ``per_record.csv``, ``summary.csv``, ``results.json``,
``tuned.json`` (unless ``--tuned``) and ``criteria.png`` (unless ``--no-figures``).
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

from fpb_env.analysis.metrics import summarise
from fpb_env.commands.outputs import UsageError, fail

from .goals import goal_checks
from .report import goals_text, stats_text, table_text, write_outputs
from .runs2d import ORACLE_2D, oracle_rows, reference_rows, row_2d, runs_2d, specs_2d, tune_2d
from .stats import score_stats

#: (option, argparse dest, its default) of the 1-D comparison that a 2-D task refuses
ONE_D_ONLY = (("--records", "records", None), ("--all-files", "all_files", False), ("--rl", "rl", None),
              ("--rl-torch", "rl_torch", False), ("--n-synthetic", "n_synthetic", 3), ("--full", "full", False),
              ("--clairvoyant-budget", "clairvoyant_budget", None))  # fmt: skip
COLS_2D = ["J1_iso", "J3_iso", "J9", "J9_hinged", "score"]
CONV_COLS_2D = ["J1_conv"]
CRITERIA_2D = ("Criteria on resultant peaks (`fpb_env.benchmark.batch2d`): J1_iso = peak resultant pier shear / the "
               "isolated bridge's, J3_iso = peak resultant bearing sliding / the isolated bridge's, J9 = peak "
               "resultant device force / W, J9_hinged = over the hinged bridge's; score = (J1_iso + J3_iso + "
               "J9_hinged)/3 per pair, averaged.")  # fmt: skip
FEMA_SETS = {"nearfield": "", "nearfield_pulse": "p695_nearfield_pulse_",
             "nearfield_no_pulse": "p695_nearfield_no_pulse_"}


def refused(args: Any) -> str | None:
    """The first 1-D-only option given (:data:`ONE_D_ONLY`), or None."""
    for opt, dest, default in ONE_D_ONLY:
        if getattr(args, dest, default) != default:
            return opt
    return None


def test_pairs(tk: Any, fema: str | None) -> list[tuple[str, list]]:
    """``[(set name, pairs)]``: the task's test sets, or the near-field part ``fema`` names."""
    from ..headroom.grids import load_set

    if fema is None:
        return [(s, list(load_set(s))) for s in tk.test]
    prefix = FEMA_SETS[fema]
    return [(f"fema_{fema}_pairs", [p for p in load_set("nearfield-pairs") if p.name.startswith(prefix)])]


def _section(pga, test, set_of, args, runs, runner, best_constant, cache, incidence, timings, log) -> dict:
    from fpb_env.benchmark.batch2d import references_2d, specs_of

    lab = "unscaled" if pga is None else f"pga {pga:g} g"
    t0 = time.perf_counter()
    refs = references_2d(test, incidence, pga_g=pga, cache=cache)
    timings[f"references ({lab})"] = time.perf_counter() - t0
    log(f"[{lab}] references of {len(refs)} episodes in {timings[f'references ({lab})']:.1f} s")
    env = runner.env.single_env
    t0 = time.perf_counter()
    eps = runner.run_many([(factory(env, **params), specs_of(test, incidence, args.seeds, pga))
                           for _, _, factory, params in runs], refs)  # fmt: skip
    secs = time.perf_counter() - t0
    timings[f"controllers ({lab})"] = secs
    n_eps = sum(len(e) for e in eps)
    log(f"[{lab}] evaluated {len(runs)} controllers, {n_eps} episodes in {secs:.1f} s")
    keys = [(ep.record, set_of[ep.record], ep.seed) for ep in eps[0]] if eps else []
    rows = reference_rows(keys, refs, pga)
    for (name, group, _, _), es in zip(runs, eps, strict=True):
        rows += [row_2d(name, group, set_of[e.record], e, refs[e.record], secs / n_eps) for e in es]
    if not args.no_oracle:
        rows += oracle_rows(rows)
    order = list(dict.fromkeys(r["controller"] for r in rows))
    summ = {n: summarise([r for r in rows if r["controller"] == n]) for n in order}
    sets = dict.fromkeys(set_of.values())
    by_set = {s: {n: summarise([r for r in rows if r["controller"] == n and r["set"] == s]) for n in order}
              for s in sets}  # fmt: skip
    cluster = {r["record"]: r["record"].split("@")[0] for r in rows}  # one pair: one recording
    stats = score_stats(rows, best_constant, cluster, args.bootstrap)
    goals = goal_checks(rows, best_constant)
    return {"pga_g": pga, "label": lab, "rows": rows, "order": order, "summary": summ, "by_set": by_set,
            "stats": stats, "goals": goals, "rl_spread": {}, "front": None,
            "groups": {r["controller"]: r["group"] for r in rows}, "eval_seconds": {"controllers": secs}}  # fmt: skip


def run_2d(args: Any, tk: Any, argv: list[str], check_paths: Any) -> int:
    """The bidirectional comparison of task ``tk`` (module doc); ``check_paths(args, specs)``
    checks the paths and ``--tuned`` as the 1-D command's; exit status 0 or 2."""
    from fpb_env.benchmark.batch2d import MAX_ROWS_2D, BatchRunner2D, references_2d
    from fpb_env.benchmark.cache import ResultCache

    bad = refused(args)
    if bad:
        return fail(f"{bad} is not an option of the bidirectional task {tk.env_id!r} (its records are the FEMA "
                    f"P695 pairs of --fema; options of the 1-D comparison only: "
                    f"{', '.join(o for o, _, _ in ONE_D_ONLY)})")  # fmt: skip
    args.out = "results/compare" if args.out is None else args.out
    all_specs = specs_2d()
    try:
        out, tuned, files = check_paths(args, all_specs)
    except UsageError as exc:
        return fail(exc)
    files = [f for f in files if f != "pareto.png"]
    existing = [out / f for f in files if (out / f).exists()]
    if existing and not args.overwrite:
        print(f"error: {existing[0]} exists (and {len(existing) - 1} more); use --overwrite", file=sys.stderr)
        return 2
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    log = lambda s: print(s, flush=True)  # noqa: E731
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    incidence = tk.incidence_deg
    try:
        t0 = time.perf_counter()
        sets = test_pairs(tk, args.fema)
        timings["records"] = time.perf_counter() - t0
    except (ValueError, ImportError, OSError) as exc:
        return fail(exc)
    cache = None if args.no_cache else ResultCache(args.cache)
    test = [p for _, ps in sets for p in ps]
    set_of = {(p.name if th == 0.0 else f"{p.name}@{th:g}"): s for s, ps in sets for p in ps for th in incidence}
    n_eps = len(test) * len(incidence) * len(args.seeds) * (len(all_specs) - 1)
    runner = BatchRunner2D(None, min(MAX_ROWS_2D, max(1, n_eps)))
    t0 = time.perf_counter()
    if args.tuned:
        log(f"tuned parameters from {args.tuned}")
    else:
        from ..headroom.grids import load_set
        from .runs2d import synthetic_training_pairs

        train = synthetic_training_pairs(3) if args.quick else [p for s in tk.train for p in load_set(s)]
        log(f"tuning on {len(train)} training pairs at {list(incidence)} deg ({'quick' if args.quick else 'full'} "
            "grids, batched)")
        refs_train = references_2d(train, incidence, cache=cache, log=log)
        tuned = tune_2d(all_specs, train, incidence, args.quick, refs_train, runner, log)
    timings["tuning"] = t_tune = time.perf_counter() - t0
    runs, best_constant = runs_2d(all_specs, tuned)
    log(f"test: {len(test)} pairs ({', '.join(f'{s}: {len(r)}' for s, r in sets)}) at {list(incidence)} deg, "
        f"seeds {args.seeds}; {len(runs)} controllers + the reference bridges")
    sections = [_section(pga, test, set_of, args, runs, runner, best_constant, cache, incidence, timings, log)
                for pga in dict.fromkeys(args.pga_g)]  # fmt: skip
    if not args.no_figures:
        from .figures2d import criteria_figure

        t0 = time.perf_counter()
        criteria_figure(out / "criteria.png", sections[0]["summary"], sections[0]["order"], COLS_2D)
        timings["figures"] = time.perf_counter() - t0
    text = []
    for sec in sections:
        summ, order = sec["summary"], sec["order"]
        text += [f"## [{sec['label']}] {tk.env_id}: mean over {len(test)} pairs x {len(incidence)} angle(s) x "
                 f"{len(args.seeds)} seed(s) (resultant peaks; J1, J3 / isolated bridge; J9 F/W; J9_hinged F/F_hinged; "
                 f"score = (J1_iso + J3_iso + J9_hinged)/3; {ORACLE_2D} knows the record)",
                 table_text(summ, order, "mean", COLS_2D + CONV_COLS_2D), "", f"## [{sec['label']}] worst pair",
                 table_text(summ, order, "worst", COLS_2D), "",
                 f"## [{sec['label']}] mean score, 95 % interval resampling pairs, and the paired difference to the "
                 f"best constant ({best_constant})", stats_text(sec["stats"], order, best_constant), "",
                 goals_text(sec["goals"]), ""]  # fmt: skip
    runtime = time.perf_counter() - t_start
    timings["total"] = runtime
    text += [f"best constant level (training pairs): {best_constant}; runtime {runtime:.1f} s (tuning {t_tune:.1f} s)",
             "time per part [s]: " + "; ".join(f"{k} {v:.1f}" for k, v in timings.items())]
    print("\n".join(text))
    write_outputs(out, args, argv, sets, sections, tuned, best_constant, timings, t_tune, runtime, cols=COLS_2D,
                  conv_cols=CONV_COLS_2D, criteria_text=CRITERIA_2D,
                  results_extra={"task": tk.env_id, "incidence_deg": list(incidence),
                         "controllers": {n: {"group": g, "params": json.loads(json.dumps(p, default=str))}
                                         for n, g, _, p in runs}})  # fmt: skip
    written = [f for f in files if not (args.no_figures and f.endswith(".png"))]
    log(f"wrote {out}/ ({', '.join(written)})")
    return 0
