"""The ``fpb-env`` command line.

``fpb-env simulate``: one bridge configuration under a ground motion (the built-in synthetic
default, or a record file), printing the paper's peak table (kN, kN-m, cm).
``fpb-env compare``: every controller on the same records (:mod:`agents.compare`).
``fpb-env train``: an SB3 agent, rl-baselines3-zoo flags (:mod:`agents.train`; the ``[rl]`` extra).
``fpb-env reproduce table2|figures``: the paper's Table II or Figures 3-20
(:mod:`fpb_env.commands.table2`, :mod:`fpb_env.commands.figures`).
``fpb-env bench``: speed, accuracy against the event-driven reference, OpenSees, env and viaduct
scaling (:mod:`fpb_env.bench`).
``fpb-env study``: a study JSON (:mod:`fpb_env.studies`), locally or on Ray (``--executor ray``).
``fpb-env fragility``: multiple-stripe analysis and fragility curves (:mod:`fpb_env.commands.fragility`).

``fpb-env <command> --help`` lists each command's options. Every command checks its paths before
it computes: an unusable value is one ``error: ...`` line on stderr and exit status 2, and an
existing output is never overwritten without ``--overwrite`` (``train`` picks a new run folder).
The commands' modules, and with them SB3, torch and matplotlib, are imported only when run.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

from .commands._help import plain_text
from .commands.outputs import UsageError, check_input_file, check_output_file, fail
from .model.presets import CONFIGURATIONS, paper_bridge

# command -> (module, what it needs if the import fails); each module has main(argv)
COMMANDS = {
    "compare": ("agents.compare", "the 'agents' package"),
    "train": ("agents.train", "the [rl] extra: pip install torch==2.13.0 && pip install -e '.[rl]'"),
    "bench": ("fpb_env.bench", "fpb_env.bench"),
    "study": ("fpb_env.commands.study", "fpb_env.studies"),
    "fragility": ("fpb_env.commands.fragility", "fpb_env.studies"),
    "reproduce table2": ("fpb_env.commands.table2", "fpb_env.commands"),
    "reproduce figures": ("fpb_env.commands.figures", "fpb_env.commands"),
}


def _motion(args):
    from .motion.synthetic import default_motion

    if args.record:
        from .motion.records import load_record

        gm = load_record(args.record)
    else:
        gm = default_motion(args.seed)
    if args.pga_g is not None:
        gm = gm.scaled_to_pga(args.pga_g)
    return gm


def cmd_simulate(args) -> int:
    """``fpb-env simulate``: print (and with ``--json`` write) the peak table."""
    from .sim.simulator import simulate

    path = check_output_file(args.json, "--json", args.overwrite) if args.json else None
    if args.record:
        check_input_file(args.record, "--record")
    gm = _motion(args)
    configs = CONFIGURATIONS[:3] if args.config == "all" else (args.config,)
    table = {}
    for c in configs:
        res = simulate(paper_bridge(c), gm, dt=args.dt, method=args.method)
        table[c] = res.peaks()
    keys = list(next(iter(table.values())))
    print(f"record {gm.name!r}: PGA {gm.pga_g:.3f} g, {gm.duration:.1f} s; dt {args.dt} s, method {args.method}")
    print(f"{'':>6}" + "".join(f"{c:>14}" for c in table))
    for k in keys:
        print(f"{k:>6}" + "".join(f"{table[c].get(k, 0.0):>14.4g}" for c in table))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"record": gm.name, "dt": args.dt, "peaks": table}, indent=1))
    return 0


def run_command(name: str, argv: list[str]) -> int:
    """Import the module of command ``name`` and run its ``main(argv)``; the exit status."""
    module, needs = COMMANDS[name]
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        return fail(f"fpb-env {name} needs {needs}: {exc}")
    rc = mod.main(argv)
    return rc if isinstance(rc, int) else 0


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="fpb-env", description=plain_text(__doc__),
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--version", action="version", version=f"fpb-env {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("simulate", help="simulate the paper's bridge under a ground motion")
    s.add_argument("--config", default="all", choices=("all", *CONFIGURATIONS[:3]))
    s.add_argument("--record", default=None, help="a record file (.AT2, one value per line, time/acc)")
    s.add_argument("--pga-g", type=float, default=None, help="scale the record to this PGA [g]")
    s.add_argument("--seed", type=int, default=0, help="seed of the built-in synthetic motion")
    s.add_argument("--dt", type=float, default=0.01, help="time step [s]")
    s.add_argument("--method", default="exact", choices=("exact", "paper"))
    s.add_argument("--json", default=None, help="also write the table here")
    s.add_argument("--overwrite", action="store_true")
    s.set_defaults(func=cmd_simulate)
    # the others parse their own options (argparse REMAINDER cannot take every option): listed here
    # for --help only, dispatched in main() before this parser runs
    sub.add_parser("compare", help="compare every controller on the same records", add_help=False)
    sub.add_parser("train", help="train an SB3 agent (the [rl] extra)", add_help=False)
    r = sub.add_parser("reproduce", help="reproduce the paper's Table II or Figures 3-20")
    r.add_argument("what", choices=("table2", "figures"), help="then its own options (--help)")
    sub.add_parser("bench", help="benchmarks: speed, accuracy, OpenSees, env, viaduct", add_help=False)
    sub.add_parser("study", help="run a study JSON (MSA/IDA grid), locally or on Ray", add_help=False)
    sub.add_parser("fragility", help="MSA and lognormal fragility curves (the [studies] extra)", add_help=False)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run ``fpb-env`` with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    head = " ".join(argv[:2]) if argv[:1] == ["reproduce"] else " ".join(argv[:1])
    if head in COMMANDS:
        return run_command(head, argv[len(head.split()):])
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except (UsageError, ValueError, TypeError, OSError) as exc:
        return fail(exc)


if __name__ == "__main__":
    sys.exit(main())
