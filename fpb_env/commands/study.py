"""``fpb-env study``: run a study described in a JSON file, locally or on a Ray cluster.

    fpb-env study --example > study.json                 # a small study to start from
    fpb-env study study.json --out results/my-study      # resumes if interrupted
    fpb-env study study.json --out results/my-study --executor ray --address auto

The file holds :meth:`fpb_env.studies.Study.to_dict`'s keys (``records``, ``ladder``,
``controllers``, optionally ``variants``, ``env_id``, ``seeds``, ``env_kwargs``, ``name``,
``chunk_steps``). The table goes to ``<out>/results.parquet`` (``--csv``: ``results.csv``);
another study already in ``--out`` is refused unless ``--overwrite``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ._help import plain_text
from .outputs import UsageError, check_executor, check_input_file, check_output_dir, fail, interrupted

EXAMPLE = {
    "name": "example",
    "env_id": "fpb_env/FPBBridge-v1",
    "records": {"source": "synthetic", "n": 10, "seed": 0, "duration_s": 20.0, "site": "firm"},
    "ladder": {"values_g": [0.2, 0.4, 0.6, 0.8], "im": "pga"},
    "variants": [{"name": "paper", "bridge": None},
                 {"name": "soft_abutment", "bridge": {"abutment_stiffness_ratio": 0.5}}],
    "controllers": [
        {"name": "isolated", "controller": "fpb_env.benchmark.passive:ConstantLevel", "params": {"level": 0.0}},
        {"name": "constant_0.1", "controller": "fpb_env.benchmark.passive:ConstantLevel", "params": {"level": 0.1}},
        {"name": "lyapunov", "controller": "agents.semi_active:LyapunovBangBang", "params": {"high": 0.2}},
    ],
    "seeds": [0],
}


def parse_args(argv=None) -> argparse.Namespace:
    """The options of ``fpb-env study``."""
    ap = argparse.ArgumentParser(prog="fpb-env study", description=plain_text(__doc__),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("spec", nargs="?", default=None, help="the study JSON")
    ap.add_argument("--example", action="store_true", help="print an example study JSON and stop")
    ap.add_argument("--out", type=Path, default=None, help="the study folder (required to run)")
    ap.add_argument("--executor", default="local", choices=("local", "ray"))
    ap.add_argument("--address", default=None, help="Ray cluster: auto or ray://host:10001 (default: local Ray)")
    ap.add_argument("--max-retries", type=int, default=3, help="retries of a Ray task whose worker dies")
    ap.add_argument("--csv", action="store_true", help="write results.csv instead of Parquet")
    ap.add_argument("--overwrite", action="store_true", help="replace another study in --out")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    """The command ``fpb-env study``; returns the exit status."""
    args = parse_args(argv)
    if args.example:
        print(json.dumps(EXAMPLE, indent=1))
        return 0
    try:
        if args.spec is None or args.out is None:
            raise UsageError("give the study JSON and --out DIR (or --example)")
        spec = check_input_file(args.spec, "spec")
        check_executor(args)
        out = check_output_dir(args.out)
        from ..studies import Study, run

        study = Study.from_json(spec)

        def progress(info):
            print(f"  {info['done']}/{info['total']} tasks ({info['task_id']}, {info['seconds']:.1f} s)", flush=True)

        df = run(study, args.executor, out=out, overwrite=args.overwrite, address=args.address,
                 max_retries=args.max_retries, fmt="csv" if args.csv else "parquet", progress=progress)  # fmt: skip
    except (UsageError, ValueError, TypeError, OSError, ImportError) as exc:
        return fail(exc)
    except KeyboardInterrupt:  # the chunks done so far are on disk: the same command resumes
        return interrupted("fpb-env study", argv, args.out)
    t = df.attrs["timing"]
    print(f"{len(df)} runs, study {df.attrs['study_hash'][:16]}: {t['tasks_run']} tasks run, {t['tasks_loaded']} "
          f"loaded; simulate {t['simulate_s']:.1f} s, table {t['table_s']:.2f} s -> {out}")  # fmt: skip
    cols = [c for c in ("score", "J1_iso", "J3_iso", "J9") if c in df]
    print(df.groupby(["variant", "controller"])[cols].mean().to_string(float_format=lambda x: f"{x:.4f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
