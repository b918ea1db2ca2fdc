"""``python -m agents.learn search|evaluate``: the CMA-ES policy search on a task and its held-out
evaluation.

The law is the task's channel's residual law (:func:`agents.learn.law.law_class`): the residual
friction law on the friction tasks (``fpb_env/FPBBridgeFriction-v1``,
``fpb_env/FPBBridgeRecentre-v0``), the residual device law on the yielding-pier task
(``fpb_env/FPBBridgeYield-v0``). The passive level it starts from is the best of the headroom
table's passive grid of the task (:func:`agents.headroom.grids.passive`) on the training records.

``search --task ID --seeds 0 1 2 3 4 --generations G [--folder models]`` tunes the passive
level on the training records (the friction grid of :mod:`agents.headroom.grids`), then runs
(or resumes) one search per seed in ``FOLDER/cmaes_<env>_seed<k>/`` (``state.pkl``, the
checkpoint; ``config.json``, the command, the settings, the selected weights and the learning
curve). Re-running the same command resumes every seed from its checkpoint; a larger
``--generations`` goes on from there.

``search ... --shear-limit 1.05 --shear-weight W --prefix cmaes-safe``: the safety-aware search
(:mod:`agents.learn.search`: the mean training score plus ``W * mean(max(J1 / J1_iso - 1.05,
0))``, the selection on the same penalised validation score), in
``FOLDER/cmaes-safe_<env>_seed<k>/``. Without ``--shear-limit`` the search is the plain one.

``evaluate --task ID --seeds ... [--folder models] [--prefix P] [--out FILE.json [--overwrite]]`` scores the selected
models on the task's test records (:mod:`agents.learn.heldout`).

``evaluate-rl --task ID --policies P [P ...] --passive LEVEL [--out FILE.json]`` puts saved SB3
policies (``fpb-env train`` runs, one per seed, e.g. ``RUN/best_model/best_model.zip``) in the
same held-out table against ``ConstantFriction`` / ``ConstantLevel`` at ``LEVEL``
(:mod:`agents.learn.heldout_rl`).

Records: training = the task's synthetic training motions and the FEMA P695 far-field
**training** part (``farfield_split()[0]``); validation = ``farfield_split()[1]`` (the task's
validation set); test = the task's test sets. Unscaled, reset seed 0.

``--train-scales 1 2`` adds a copy of every training and validation record at twice its
amplitude (``<name>@x2``): the test records (near-field, PGA up to 1.4 g) are stronger than the
training ones (up to 0.8 g), and a law learns how the level should grow with the intensity only
from records that span it. The passive level it starts from, and that the held-out evaluation
compares with, is tuned on the same amplified training records.

Errors: one ``error: ...`` line on stderr and exit status 2, before any work.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from fpb_env.benchmark.tasks import task as get_task

from .law import law_class, law_name

PREFIX = "cmaes"


def _fail(msg: str) -> int:
    print(f"error: {msg}", file=sys.stderr)
    return 2


def run_dir(folder: str | Path, env_id: str, seed: int, prefix: str = PREFIX) -> Path:
    """``folder/<prefix>_<env name>_seed<k>`` (prefix ``cmaes`` by default)."""
    return Path(folder) / f"{prefix}_{env_id.split('/')[-1]}_seed{seed}"


def splits(tk) -> tuple[list, list, list]:
    """(train, validation, test) records of a task (module doc)."""
    from fpb_env.motion.suites import farfield_split

    from ..headroom.grids import load_set, load_split

    val = load_split(tk.validation)
    train = [*load_set("synthetic-train"), *farfield_split()[0]] if "farfield" in tk.train else load_split(tk.train)
    vnames = {g.name for g in val}
    train = [g for g in train if g.name not in vnames]  # validation never trains
    return train, val, load_split(tk.test)


def amplified(records, factors) -> list:
    """Each record at each amplitude factor (issue 22's training-data augmentation): the factor 1
    is the record itself, any other one a copy scaled by it and named ``<name>@x<factor>``."""
    import dataclasses

    out = []
    for f in factors:
        out += [g if f == 1.0 else dataclasses.replace(g.scaled(f), name=f"{g.name}@x{f:g}") for g in records]
    return out


def tune_passive(tk, train, refs, log=print) -> tuple[float, list]:
    """The best level of the passive grid on the training records, and the grid's means."""
    from fpb_env.benchmark.batch import BatchRunner, run_batch

    from ..headroom.grids import passive

    runner = BatchRunner(tk.env_id, None, len(train), accumulate=False)
    means = []
    for c in passive(tk.channel, tk.env_id):  # the headroom table's passive grid, the task's levels in
        eps = run_batch(c.factory, train, params=c.params, runner=runner)
        means.append((c.params["level"], float(np.mean([tk.score(e.measures, refs[e.record]) for e in eps]))))
    best = min(means, key=lambda m: m[1])
    log("passive grid on training: " + ", ".join(f"{lv:g} {m:.4f}" for lv, m in means) + f"; best {best[0]:g}")
    return float(best[0]), means


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m agents.learn", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    for name in ("search", "evaluate"):
        s = sub.add_parser(name)
        s.add_argument("--task", required=True, 
                       help="a task id of fpb_env.benchmark.tasks (a 1-D friction task or the yielding-pier task)")
        s.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
        s.add_argument("--folder", default="models", help="parent of the run folders")
        s.add_argument("--cache", default="results/cache", help="folder of cached references")
        s.add_argument("--prefix", default=PREFIX, help="run folders' name prefix (<prefix>_<env>_seed<k>)")
    s = sub.choices["search"]
    s.add_argument("--generations", type=int, default=60)
    s.add_argument("--popsize", type=int, default=10)
    s.add_argument("--sigma0", type=float, default=0.2)
    s.add_argument("--shear-limit", type=float, default=None,
                   help="safety-aware search: penalise J1/J1_iso above this (e.g. 1.05); off by default")
    s.add_argument("--shear-weight", type=float, default=None, help="the penalty's weight W (with --shear-limit)")
    s.add_argument("--train-scales", type=float, nargs="+", default=[1.0], metavar="F",
                   help="the training and validation records at each amplitude factor F (default 1: as they are); "
                        "the passive level is tuned on the same amplified records; the test records are never scaled")
    e = sub.choices["evaluate"]
    e.add_argument("--out", default=None, help="write the result as JSON here")
    e.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    e.add_argument("--bootstrap", type=int, default=2000)
    r = sub.add_parser("evaluate-rl", help="saved SB3 policies (fpb-env train runs) on the task's test records")
    r.add_argument("--task", required=True)
    r.add_argument("--policies", nargs="+", required=True, help="model files or run folders, one per seed")
    r.add_argument("--passive", type=float, required=True, help="the passive level the policies are compared with")
    r.add_argument("--cache", default="results/cache")
    r.add_argument("--out", default=None)
    r.add_argument("--overwrite", action="store_true")
    r.add_argument("--bootstrap", type=int, default=2000)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit status 0 or 2."""
    args = _parser().parse_args(argv)
    try:
        tk = get_task(args.task)
    except ValueError as exc:
        return _fail(str(exc))
    if args.cmd == "evaluate-rl":
        return _evaluate_rl(tk, args)
    if tk.channel not in ("friction", "device") or tk.bidirectional:
        return _fail(f"--task must be a 1-D friction or device task (the residual laws drive the bearing friction "
                     f"or the abutment device), got {args.task!r} (channel {tk.channel!r})")
    if tk.channel == "device" and not tk.bridge:
        return _fail(f"--task {args.task!r}: the residual device law needs a bridge with pier hinges (its "
                     "features include the observed pier ductility): the yielding-pier task fpb_env/FPBBridgeYield-v0")
    if any(s < 0 for s in args.seeds) or len(set(args.seeds)) != len(args.seeds):
        return _fail(f"--seeds must be distinct non-negative integers, got {args.seeds}")
    if not args.prefix or any(c in args.prefix for c in "/\\") or args.prefix != args.prefix.strip():
        return _fail(f"--prefix must be a non-empty folder-name prefix without slashes, got {args.prefix!r}")
    if args.cmd == "search":
        lim, w = args.shear_limit, args.shear_weight
        if lim is not None and not (np.isfinite(lim) and lim > 0):
            return _fail(f"--shear-limit must be a positive number (J1/J1_iso), got {lim}")
        if (lim is None) != (w is None):
            return _fail(f"--shear-limit and --shear-weight go together, got --shear-limit {lim} --shear-weight {w}")
        if w is not None and not (np.isfinite(w) and w > 0):
            return _fail(f"--shear-weight must be a positive number, got {w}")
        if args.generations < 0:
            return _fail(f"--generations must be >= 0, got {args.generations}")
        sc = args.train_scales
        if not all(np.isfinite(f) and 0 < f <= 10 for f in sc) or len(set(sc)) != len(sc):
            return _fail(f"--train-scales must be distinct factors in (0, 10], got {sc}")
        if args.popsize < 2:
            return _fail(f"--popsize must be >= 2, got {args.popsize}")
        if not args.sigma0 > 0 or not np.isfinite(args.sigma0):
            return _fail(f"--sigma0 must be a positive number, got {args.sigma0}")
    else:
        if not 1 <= args.bootstrap <= 100_000:
            return _fail(f"--bootstrap must be in [1, 100000], got {args.bootstrap}")
        missing = [str(run_dir(args.folder, tk.env_id, s, args.prefix)) for s in args.seeds
                   if not (run_dir(args.folder, tk.env_id, s, args.prefix) / "config.json").is_file()]  # fmt: skip
        if missing:
            return _fail(f"no config.json in {missing}: run search first")
        if args.out is not None and not args.out.endswith(".json"):
            return _fail(f"--out is a .json file, got {args.out!r}")
        if args.out is not None and Path(args.out).exists() and not args.overwrite:
            return _fail(f"{args.out} exists; use --overwrite")
    return _search(tk, args) if args.cmd == "search" else _evaluate(tk, args)


def _refs(tk, records, cache):
    from fpb_env.benchmark.cache import ResultCache
    from fpb_env.benchmark.reference_bridges import references

    # the task's own bridge (the yielding task's hinged piers): its references are that bridge's
    return references(records, conventional=False, cache=ResultCache(cache), bridge=tk.bridge)


def _search(tk, args) -> int:
    from fpb_env.benchmark.batch import MAX_ROWS, BatchRunner

    from .search import run_search

    train, val, _ = splits(tk)
    train, val = amplified(train, args.train_scales), amplified(val, args.train_scales)
    refs = _refs(tk, [*train, *val], args.cache)
    passive, grid = tune_passive(tk, train, refs)
    runner = BatchRunner(tk.env_id, None, min(MAX_ROWS, (args.popsize + 1) * len(train) + len(val)), accumulate=False)
    command = ["python", "-m", "agents.learn", "search", "--task", tk.env_id, "--seeds", *map(str, args.seeds),
               "--generations", str(args.generations), "--popsize", str(args.popsize), "--sigma0", str(args.sigma0),
               "--folder", str(args.folder)]  # fmt: skip
    safe = {} if args.shear_limit is None else {"shear_limit": args.shear_limit, "shear_weight": args.shear_weight}
    if safe:
        command += ["--shear-limit", str(args.shear_limit), "--shear-weight", str(args.shear_weight)]
    if args.train_scales != [1.0]:
        command += ["--train-scales", *map(str, args.train_scales)]
    if args.prefix != PREFIX:
        command += ["--prefix", args.prefix]
    for seed in args.seeds:
        d = run_dir(args.folder, tk.env_id, seed, args.prefix)
        t0 = time.perf_counter()
        st = run_search(tk, train, val, refs, passive=passive, seed=seed, generations=args.generations, folder=d,
                        runner=runner, sigma0=args.sigma0, popsize=args.popsize, **safe)
        cfg = {"command": command, "algo": "cmaes", "task": tk.env_id, "seed": seed, "passive_level": passive,
               "passive_grid_train": grid, "features": list(law_class(tk.channel).features_names),
               "law": law_name(law_class(tk.channel)),
               "popsize": args.popsize, "sigma0": args.sigma0, "generations": len(st["curve"]) - 1,
               "n_train": len(train), "n_val": len(val), "selected": st["best"], "curve": st["curve"],
               "seconds_last_call": time.perf_counter() - t0, "train_scales": args.train_scales, **safe}  # fmt: skip
        (d / "config.json").write_text(json.dumps(cfg, indent=1))
        b, c0 = st["best"], st["curve"][0]
        msg = (f"validation {b['val_score']:.4f} + shear penalty {b['val_penalty']:.4f} (passive "
               f"{c0['val_mean']:.4f} + {c0['val_penalty']:.4f})" if safe else
               f"validation {b['val']:.4f} (passive {c0['val_mean']:.4f})")  # fmt: skip
        print(f"seed {seed}: selected generation {b['generation']}, {msg}; wrote {d / 'config.json'}")
    return 0


def _evaluate(tk, args) -> int:
    from .heldout import heldout, heldout_text

    cfgs = {f"seed{s}": json.loads((run_dir(args.folder, tk.env_id, s, args.prefix) / "config.json").read_text())
            for s in args.seeds}
    levels = {c["passive_level"] for c in cfgs.values()}
    if len(levels) != 1:
        return _fail(f"the seeds' passive levels differ: {sorted(levels)}")
    _, _, test = splits(tk)
    refs = _refs(tk, test, args.cache)
    res = heldout(tk, test, refs, levels.pop(), {k: c["selected"]["theta"] for k, c in cfgs.items()},
                  n_boot=args.bootstrap)
    print(heldout_text(res))
    return _write(args.out, res)


def _evaluate_rl(tk, args) -> int:
    from fpb_env.benchmark.policy import load_policy

    from .heldout import heldout_text
    from .heldout_rl import heldout_policies

    if tk.channel not in ("friction", "device") or tk.bidirectional:
        return _fail(f"--task must be a 1-D friction or device task, got {args.task!r}")
    if not (np.isfinite(args.passive) and 0.0 <= args.passive <= 1.0):
        return _fail(f"--passive must be a level in [0, 1], got {args.passive}")
    missing = [p for p in args.policies if not Path(p).exists()]
    if missing:
        return _fail(f"--policies: no such file or folder {missing}")
    if args.out is not None and Path(args.out).exists() and not args.overwrite:
        return _fail(f"{args.out} exists; use --overwrite")
    pols = {}
    for k, p in enumerate(args.policies):
        try:
            pols[f"seed{k}"] = load_policy(p)
        except (OSError, ValueError) as exc:
            return _fail(f"--policies {p!r} cannot be loaded: {exc}")
    _, _, test = splits(tk)
    refs = _refs(tk, test, args.cache)
    res = heldout_policies(tk, test, refs, args.passive, pols, n_boot=args.bootstrap)
    res["policies"] = list(args.policies)
    print(heldout_text(res))
    return _write(args.out, res)


def _write(out: str | None, res: dict) -> int:
    """Write a held-out result as JSON to ``out`` (if given; checked before any work); exit status 0."""
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(json.dumps(res, indent=1, default=float))
        print(f"wrote {out}")
    return 0
