"""``fpb-env compare --task ID`` for a 1-D task with its own criterion or splits: the re-centring
task (``fpb_env/FPBBridgeRecentre-v0``), the yielding piers (``fpb_env/FPBBridgeYield-v0``) and
the near-field pulses (``fpb_env/FPBBridgeCombined-v1``).

The whole comparison of the task, by its own criterion (``task.score``) on its own env id and
splits (:mod:`fpb_env.benchmark.tasks`; the records through :func:`agents.headroom.grids.load_set`):

* the controllers of :func:`agents.compare.task_grids.task_controllers` (the passive settings and
  the classical and structured semi-active laws of the task's channel), each with a grid tuned on
  the task's training split by ``task.score`` (the lowest mean wins), then run on the test split
  (:func:`fpb_env.benchmark.batch.run_batch` on the task's env id: the yielding-pier task on its
  hinged bridge);
* the references, the isolated and the hinged bridges (``references(..., bridge=task.bridge)``,
  cached in ``--cache``), as rows scored by the same criterion;
* the learned models of the task, if present: the CMA-ES run folders
  ``models/cmaes*_<env name>_seed<k>/`` (loaded by :func:`agents.learn.law.load_law`; a folder
  whose law cannot be loaded is skipped with a note), each agent's seeds averaged per record;
* the table: each controller's mean test score with its 95 % cluster-bootstrap interval
  (recordings as clusters, :func:`agents.compare.runs.recording_of`), the paired difference to
  ``constant`` (the best passive setting of the grid on training) with its interval, the worst
  record, and the means of the criterion's terms (``J1/J1_iso`` ...; the residual bearing
  displacement, the ductility and the residual drift where the task has them).

Options with no meaning here are refused by name before any work (:data:`REFUSED`). Outputs in
``--out`` (default ``results/compare``; existing files only with ``--overwrite``):
``summary.md``, ``per_record.csv``, ``summary.csv``, ``results.json``, ``tuned.json`` (unless
``--tuned``) and ``criteria.png`` (unless ``--no-figures``). ``--quick``: the 3 quick synthetic
training motions and at most two points per grid (a smoke run).
"""

from __future__ import annotations

import json
import math
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from fpb_env.analysis.metrics import normalise, summarise
from fpb_env.benchmark.criterion import record_score
from fpb_env.benchmark.tasks import DRIFT_LIMIT, DUCTILITY_LIMIT, RESIDUAL_LIMIT, recentre_score, yield_score
from fpb_env.commands.outputs import UsageError, check_output_dir, fail

from .report import _write_csv
from .runs import recording_of, row_of
from .stats import score_stats
from .task import read_tuned
from .task_grids import TaskCtl, describe, point_json, task_controllers

#: (option, argparse dest, its default) that a task's own comparison refuses
REFUSED = (("--records", "records", None), ("--all-files", "all_files", False), ("--rl", "rl", None),
           ("--rl-torch", "rl_torch", False), ("--n-synthetic", "n_synthetic", 3), ("--full", "full", False),
           ("--clairvoyant-budget", "clairvoyant_budget", None), ("--no-oracle", "no_oracle", False),
           ("--pga-g", "pga_g", [None]))  # fmt: skip
WHY = {"--records": "the task fixes its test records", "--all-files": "the task fixes its test records",
       "--rl": "no RL policy is trained on it; its learned models are read from ./models",
       "--rl-torch": "no RL policy is trained on it", "--n-synthetic": "the task fixes its test records",
       "--full": "the task's grids are fixed (--quick for a smoke run)",
       "--clairvoyant-budget": "no non-causal rows here (its oracle: --headroom)",
       "--no-oracle": "no non-causal rows here (its oracle: --headroom)",
       "--pga-g": "the task's records run as recorded"}  # fmt: skip
BEST = "constant"  # the best passive setting of the grid on training: the paired differences' base
FILES = ["summary.md", "per_record.csv", "summary.csv", "results.json", "tuned.json", "criteria.png"]


def check_args(args: Any, tk: Any) -> None:
    """Refuse the options that have no meaning for task ``tk`` (:class:`UsageError`)."""
    for opt, dest, default in REFUSED:
        if getattr(args, dest, default) != default:
            raise UsageError(f"{opt} is not an option of the task {tk.env_id!r} ({WHY[opt]}; refused: "
                             f"{', '.join(o for o, _, _ in REFUSED)})")  # fmt: skip
    if args.fema is not None and "nearfield" not in tk.test:
        raise UsageError(f"--fema {args.fema}: the task {tk.env_id!r} fixes its test split {list(tk.test)}")
    if not 1 <= args.bootstrap <= 100_000:
        raise UsageError(f"--bootstrap must be in [1, 100000], got {args.bootstrap!r}")
    bad = [s for s in args.seeds if not 0 <= s < 2**32]
    if bad:
        raise UsageError(f"--seeds are env reset seeds in [0, 2**32), got {bad[0]!r}")


def check_tuned(tuned: Any, path: str, ctls: list[TaskCtl]) -> None:
    """``tuned`` is a ``tuned.json`` of this task: each key a tuned controller, each ``params`` a
    point of its grid; raises :class:`UsageError`."""
    if not isinstance(tuned, dict):
        raise UsageError(f"--tuned {path!r} is not a tuned-parameters JSON (not an object)")
    grids = {c.name: [point_json(p) for p in c.points] for c in ctls if c.tuned}
    for name, entry in tuned.items():
        if name not in grids:
            raise UsageError(f"--tuned {path!r}: {name!r} is not a tuned controller of this task; "
                             f"known: {sorted(grids)}")
        params = entry.get("params") if isinstance(entry, dict) else None
        if params not in grids[name]:
            raise UsageError(f"--tuned {path!r}: {name!r} params {params!r} are not a point of its grid")


def train_records(tk: Any, quick: bool) -> list:
    """The task's training records (``quick``: the 3 quick synthetic motions)."""
    if quick:
        from .runs import training_suite

        return training_suite(quick=True, fema=False)
    from ..headroom.grids import load_split

    return load_split(tk.train)


def test_sets(tk: Any, fema: str | None) -> list[tuple[str, list]]:
    """``[(set name, records)]`` of the task's test split (``fema`` replaces the near-field set by its part)."""
    from ..headroom.grids import load_set

    names = [fema if (s == "nearfield" and fema) else s for s in tk.test]
    return [(s, list(load_set(s))) for s in names]


def learned_folders(tk: Any, root: Path | str = "models") -> list[Path]:
    """The task's CMA-ES run folders ``<root>/cmaes*_<env name>_seed<k>/`` holding a ``config.json``."""
    name = tk.env_id.split("/")[-1]
    return sorted(p.parent for p in Path(root).glob(f"cmaes*_{name}_seed*/config.json"))


def terms_of(tk: Any, m: dict, ref: dict) -> dict[str, float]:
    """The parts of the task's score of the raw criteria ``m`` (their sum / 3 is the score)."""
    iso, fh = ref["isolated"], ref["hinged"]["J9"]
    t = {"J1/J1_iso": m["J1"] / iso["J1"], "J3/J3_iso": m["J3"] / iso["J3"],
         "J9/J9_hinged": (m["J9"] / fh if fh > 0 else math.inf) if m["J9"] > 0 else 0.0}  # fmt: skip
    if tk.score is recentre_score:
        dr = float(m["residual_bearing_disp"])
        t.update({"D_r [mm]": 1e3 * dr, "D_r/D_r,lim": dr / RESIDUAL_LIMIT})
    elif tk.score is yield_score:
        mu, dr = float(m["pier_ductility"]), float(m["residual_drift_ratio"])
        t.update({"mu": mu, "(mu-1)+/(mu_lim-1)": max(mu - 1.0, 0.0) / (DUCTILITY_LIMIT - 1.0),
                  "theta_r [%]": 100.0 * dr, "theta_r/theta_r,lim": dr / DRIFT_LIMIT})  # fmt: skip
    return t


def _row(tk, name, group, setting, set_name, rec, seed, m, ref, base: dict) -> dict:
    return {**base, "controller": name, "group": group, "setting": setting, "record": rec, "set": set_name,
            "seed": seed, "score": float(tk.score(m, ref)), "score_v1": float(record_score(m, ref)),
            **terms_of(tk, m, ref)}  # fmt: skip


def reference_rows(tk, records, set_of, seeds, refs) -> list[dict]:
    """The isolated (device level 0) and the hinged (1) bridges' rows, from the references."""
    out = []
    for name, setting in (("isolated", "device level 0"), ("hinged", "device level 1")):
        for seed in seeds:
            for gm in records:
                ref = refs[gm.name]
                m = ref[name]
                base = {**normalise(m, None, ref["isolated"]), "pga_g": None, "seconds": math.nan}
                out.append(_row(tk, name, "reference", setting, set_of[gm.name], gm.name, seed, m, ref, base))
    return out


def episode_rows(tk, name, group, setting, eps, set_of, refs, seconds) -> list[dict]:
    """Rows of batched episodes, scored by the task's criterion."""
    return [_row(tk, name, group, setting, set_of[ep.record], ep.record, ep.seed, ep.measures, refs[ep.record],
                 row_of(name, group, set_of[ep.record], ep, seconds / max(len(eps), 1))) for ep in eps]  # fmt: skip


def tune(tk, ctls, train, refs, runner, log) -> dict:
    """``{name: {"params", "setting", "score", "grid", "seconds"}}``: each tuned controller's best
    point on ``train`` by the mean of ``task.score`` (ties: the first point)."""
    from fpb_env.benchmark.batch import run_batch

    out = {}
    for c in ctls:
        if not c.tuned:
            continue
        t0 = time.perf_counter()
        table = []
        for p in c.points:
            eps = run_batch(c.factory, train, params=p, refs=refs, runner=runner)
            table.append(float(np.mean([tk.score(e.measures, refs[e.record]) for e in eps])))
        k = int(np.argmin(table))
        out[c.name] = {"params": point_json(c.points[k]), "setting": describe(c, c.points[k]), "score": table[k],
                       "seconds": time.perf_counter() - t0,
                       "grid": [{"params": point_json(p), "score": s} for p, s in zip(c.points, table, strict=True)]}
        log(f"tuned {c.name:<22} {out[c.name]['setting']:<70} train {table[k]:.4f} "
            f"({out[c.name]['seconds']:.1f} s, {len(table)} points)")
    return out


def _chosen(c: TaskCtl, tuned: dict) -> dict:
    if not c.tuned or c.name not in tuned:
        return c.points[0]
    return next(p for p in c.points if point_json(p) == tuned[c.name]["params"])


def learned_rows(tk, test, set_of, seeds, refs, runner, log, root="models") -> tuple[list[dict], dict]:
    """Rows of the task's learned laws (module doc): each seed's (group ``learned-seed``) and each
    agent's per-record seed mean (``learned:<agent>``, group ``learned``); and the seeds' spread."""
    from fpb_env.benchmark.batch import run_batch

    from .rl_runs import aggregate_rl

    rows, groups = [], {}
    env_name = tk.env_id.split("/")[-1]
    for folder in learned_folders(tk, root):
        try:
            from ..learn.law import load_law

            law = load_law(folder, runner.env.single_env)
        except Exception as exc:  # noqa: BLE001  (a folder of another law: skipped, with a note)
            log(f"note: {folder} skipped: its law cannot be loaded ({type(exc).__name__}: {exc})")
            continue
        agent = re.sub(rf"_{re.escape(env_name)}_seed\d+$", "", folder.name)
        name = f"learned:{agent}:{folder.name.rsplit('_', 1)[-1]}"
        t0 = time.perf_counter()
        eps = run_batch(law, test, seeds=seeds, refs=refs, runner=runner)
        rows += episode_rows(tk, name, "learned-seed", str(folder), eps, set_of, refs, time.perf_counter() - t0)
        groups.setdefault(agent, []).append(name)
        log(f"evaluated {name:<40} {len(eps)} episodes in {time.perf_counter() - t0:.1f} s")
    agg, spread = aggregate_rl(rows, groups)
    for r in agg:
        r.update(controller=r["controller"].replace("rl:", "learned:", 1), group="learned",
                 setting=f"seed mean of {len(groups[r['controller'][3:]])} runs")
    return rows + agg, {k.replace("rl:", "learned:", 1): v for k, v in spread.items()}


def table_text(tk, stats, summ, worst, order, terms, md_title="") -> str:
    """The comparison as Markdown: mean score [95 % CI], paired difference to ``constant``, the
    worst record, the terms' means."""
    head = ["controller", "group", "setting", "mean score [95 % CI]", f"- {BEST} [95 % CI]", "worst record",
            *terms]  # fmt: skip
    lines = [md_title, "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)] if md_title else [
        "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for n in order:
        s, d = stats[n]["score"], stats[n]["diff_best_constant"]
        diff = f"{d['mean']:+.4f} [{d['lo']:+.4f}, {d['hi']:+.4f}]" if d is not None and n != BEST else "-"
        w = worst[n]
        vals = [n, summ[n]["group"], summ[n]["setting"], f"{s['mean']:.4f} [{s['lo']:.4f}, {s['hi']:.4f}]", diff,
                f"{w[1]:.4f} ({w[0]})", *(f"{summ[n]['mean'].get(k, math.nan):.4g}" for k in terms)]  # fmt: skip
        lines.append("| " + " | ".join(vals) + " |")
    return "\n".join(lines)


def _check(args, tk, ctls) -> tuple[Path, dict | None, list[str]]:
    check_args(args, tk)
    out = check_output_dir(args.out, "--out")
    if not args.no_cache:
        check_output_dir(args.cache, "--cache")
    tuned = None
    if args.tuned:
        tuned = read_tuned(args.tuned)
        check_tuned(tuned, args.tuned, ctls)
    files = [f for f in FILES
             if not (args.tuned and f == "tuned.json") and not (args.no_figures and f.endswith(".png"))]
    existing = [out / f for f in files if (out / f).exists()]
    if existing and not args.overwrite:
        raise UsageError(f"{existing[0]} exists (and {len(existing) - 1} more); use --overwrite")
    return out, tuned, files


def run_task(args: Any, tk: Any, argv: list[str]) -> int:
    """The comparison of task ``tk`` (module doc) from the parsed ``fpb-env compare`` options;
    exit status 0, or 2 on bad input (before any work)."""
    from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner, run_batch
    from fpb_env.benchmark.cache import ResultCache
    from fpb_env.benchmark.reference_bridges import references

    args.out = "results/compare" if args.out is None else args.out
    ctls = task_controllers(tk, args.quick)
    try:
        out, tuned_in, files = _check(args, tk, ctls)
    except (UsageError, ValueError) as exc:
        return fail(exc)
    try:  # one BLAS thread: many small products, on machines shared with training runs
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass
    log = lambda s: print(s, flush=True)  # noqa: E731
    t_start, timings = time.perf_counter(), {}
    try:
        t0 = time.perf_counter()
        train = [] if tuned_in is not None else train_records(tk, args.quick)
        sets = test_sets(tk, args.fema)
        timings["records"] = time.perf_counter() - t0
    except (ValueError, ImportError, OSError) as exc:
        return fail(exc)
    test = [g for _, rs in sets for g in rs]
    set_of = {g.name: s for s, rs in sets for g in rs}
    cluster = {g.name: recording_of(g) for g in test}
    cache = None if args.no_cache else ResultCache(args.cache)
    t0 = time.perf_counter()
    refs = references([*train, *test], conventional=False, cache=cache, bridge=tk.bridge)
    timings["references"] = time.perf_counter() - t0
    log(f"{tk.env_id}: score = {tk.criterion}")
    log(f"references of {len(refs)} records in {timings['references']:.1f} s")
    t0 = time.perf_counter()
    if tuned_in is not None:
        log(f"tuned parameters from {args.tuned}")
        tuned = tuned_in
    else:
        log(f"tuning on {len(train)} training records ({', '.join(tk.train) if not args.quick else 'quick synthetic'};"
            f" {sum(len(c.points) for c in ctls if c.tuned)} grid points, batched)")
        tuned = tune(tk, ctls, train, refs, BatchRunner(tk.env_id, None, min(MAX_ROWS, len(train))), log)
    timings["tuning"] = time.perf_counter() - t0
    log(f"test: {len(test)} records ({', '.join(f'{s}: {len(r)}' for s, r in sets)}; "
        f"{len(set(cluster.values()))} recordings), seeds {args.seeds}; {len(ctls)} controllers + the references")
    runner = BatchRunner(tk.env_id, None, min(MAX_ROWS, len(test) * len(args.seeds)))
    rows = reference_rows(tk, test, set_of, args.seeds, refs)
    t0 = time.perf_counter()
    for c in ctls:
        p, t1 = _chosen(c, tuned), time.perf_counter()
        eps = run_batch(c.factory, test, params=p, seeds=args.seeds, refs=refs, runner=runner)
        rows += episode_rows(tk, c.name, c.group, describe(c, p), eps, set_of, refs, time.perf_counter() - t1)
        log(f"evaluated {c.name:<28} {len(eps)} episodes in {time.perf_counter() - t1:.1f} s")
    timings["test evaluation"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    more, spread = learned_rows(tk, test, set_of, args.seeds, refs, runner, log)
    rows += more
    timings["learned models"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    shown = [r for r in rows if r["group"] != "learned-seed"]
    order = list(dict.fromkeys(r["controller"] for r in shown))
    stats = score_stats(shown, BEST, cluster, args.bootstrap)
    summ, worst = {}, {}
    for n in order:
        rs = [r for r in shown if r["controller"] == n]
        summ[n] = {**summarise(rs), "group": rs[0]["group"], "setting": rs[0]["setting"]}
        w = max(rs, key=lambda r: r["score"])
        worst[n] = (w["record"], float(w["score"]))
    terms = list(terms_of(tk, refs[test[0].name]["isolated"], refs[test[0].name]))
    by_set = {s: {n: float(np.mean([r["score"] for r in shown if r["controller"] == n and r["set"] == s]))
                  for n in order} for s, _ in sets}  # fmt: skip
    timings["statistics"] = time.perf_counter() - t0
    if not args.no_figures:
        from .figures2d import criteria_figure

        t0 = time.perf_counter()
        ratio = [k for k in terms if "/" in k]
        criteria_figure(out / "criteria.png", summ, order, [*ratio, "score"],
                        title=f"{tk.env_id}: mean over the test records (bars), worst record (ticks)")
        timings["figures"] = time.perf_counter() - t0
    best = {g: min((n for n in order if summ[n]["group"] == g), key=lambda n: stats[n]["score"]["mean"], default=None)
            for g in ("semi-active", "learned")}  # fmt: skip
    timings["total"] = time.perf_counter() - t_start
    title = (f"## {tk.env_id}: mean over {len(test)} test records x {len(args.seeds)} seed(s), "
             f"{len(set(cluster.values()))} recordings; score = {tk.criterion}; "
             + (f"tuned parameters from {args.tuned}" if args.tuned else f"tuned on {len(train)} training records")
             + " by this score; 95 % intervals resampling recordings; paired differences to "
             f"{BEST} ({summ[BEST]['setting']}, the best passive setting on training)")  # fmt: skip
    text = [table_text(tk, stats, summ, worst, order, terms, title), ""]
    for label, n in (("best passive (training-tuned)", BEST), ("best semi-active", best["semi-active"]),
                     ("best learned", best["learned"])):
        if n is None:
            continue
        sc, d = stats[n]["score"], stats[n]["diff_best_constant"]
        diff = f"; paired to {BEST} {d['mean']:+.4f} [{d['lo']:+.4f}, {d['hi']:+.4f}]" if n != BEST else ""
        text.append(f"{label}: {n} ({summ[n]['setting']}) {sc['mean']:.4f} [{sc['lo']:.4f}, {sc['hi']:.4f}]{diff}")
    for k, v in spread.items():
        text.append(f"{k} over seeds (mean score): {v['mean']:.4f} +- {v['std']:.4f} [{v['min']:.4f}, "
                    f"{v['max']:.4f}], {v['seeds']} seeds")
    text.append("mean score per test set: " + "; ".join(
        f"{s}: " + ", ".join(f"{n} {v:.4f}" for n, v in d.items() if n in (BEST, *best.values(), "isolated"))
        for s, d in by_set.items()))  # fmt: skip
    text.append(f"runtime {timings['total']:.1f} s; time per part [s]: "
                + "; ".join(f"{k} {v:.1f}" for k, v in timings.items()))
    print("\n".join(text))
    _write(out, args, argv, tk, sets, rows, order, summ, stats, worst, terms, tuned, spread, timings, text)
    log(f"wrote {out}/ ({', '.join(files)})")
    return 0


def _write(out, args, argv, tk, sets, rows, order, summ, stats, worst, terms, tuned, spread, timings, text) -> None:
    from fpb_env.analysis.paper import to_jsonable

    out.mkdir(parents=True, exist_ok=True)
    md = [f"# Comparison of the task {tk.env_id}", "", f"Command: `fpb-env compare {' '.join(argv)}`", "",
          f"Test sets: {', '.join(f'{s} ({len(r)})' for s, r in sets)}; seeds {args.seeds}.", "", *text, "",
          "## Tuned parameters (training split, the task's criterion)", "", "```json",
          json.dumps({k: {"params": v["params"], "train_score": v.get("score")} for k, v in tuned.items()}, indent=1),
          "```", ""]  # fmt: skip
    (out / "summary.md").write_text("\n".join(md))
    _write_csv(out / "per_record.csv", rows)
    srows = []
    for n in order:
        s, d = stats[n]["score"], stats[n]["diff_best_constant"] or {}
        srows.append({"controller": n, "group": summ[n]["group"], "setting": summ[n]["setting"], "score": s["mean"],
                      "score_ci_lo": s["lo"], "score_ci_hi": s["hi"], "diff_constant": d.get("mean"),
                      "diff_ci_lo": d.get("lo"), "diff_ci_hi": d.get("hi"), "worst_record": worst[n][0],
                      "worst_score": worst[n][1], **{k: summ[n]["mean"].get(k) for k in terms}})  # fmt: skip
    _write_csv(out / "summary.csv", srows)
    if not args.tuned:
        (out / "tuned.json").write_text(json.dumps(to_jsonable(tuned), indent=1))
    res = {"task": tk.env_id, "criterion": tk.criterion, "argv": argv,
           "sets": {s: [g.name for g in r] for s, r in sets},
           "best_passive": BEST, "tuned": tuned, "summary": summ, "stats": stats,
           "worst": {n: {"record": w[0], "score": w[1]} for n, w in worst.items()}, "learned_spread": spread,
           "timings": timings, "rows": rows}  # fmt: skip
    (out / "results.json").write_text(json.dumps(to_jsonable(res), indent=1, default=str))
