"""The ``fpb-env`` command line.

``fpb-env simulate``: one bridge configuration under a ground motion (the built-in synthetic
default, or a record file), printing the paper's peak table (kN, kN-m, cm).
``fpb-env compare``: every controller on the same records (see ``agents.compare``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .model.presets import CONFIGURATIONS, paper_bridge
from .sim.simulator import simulate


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
    if args.json:
        path = Path(args.json)
        if path.exists() and not args.overwrite:
            print(f"error: {path} exists (use --overwrite)", file=sys.stderr)
            return 2
        path.write_text(json.dumps({"record": gm.name, "dt": args.dt, "peaks": table}, indent=1))
    return 0


def cmd_compare(args) -> int:
    try:
        from agents.compare import main as compare_main
    except ImportError as exc:  # pragma: no cover - the agents package ships with fpb_env
        print(f"error: the comparison needs the 'agents' package and its extras: {exc}", file=sys.stderr)
        return 2
    return compare_main(args.rest)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["compare"]:  # its own parser takes every option (argparse REMAINDER cannot)
        return cmd_compare(argparse.Namespace(rest=argv[1:]))
    p = argparse.ArgumentParser(prog="fpb-env", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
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
    c = sub.add_parser("compare", help="compare every controller on the same records", add_help=False)
    c.add_argument("rest", nargs=argparse.REMAINDER)
    c.set_defaults(func=cmd_compare)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
