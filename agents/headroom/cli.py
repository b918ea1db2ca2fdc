"""``fpb-env compare --headroom --task ID [--out FILE.json]``: the headroom table of a task.

Loads the task's training and test records (:mod:`fpb_env.benchmark.tasks`,
:func:`agents.headroom.load_split`), runs :func:`agents.headroom.headroom` with the grids of
:mod:`agents.headroom.grids` (a bidirectional task: :func:`agents.headroom.twod.headroom_2d`),
prints the table and writes the JSON result to ``--out``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from fpb_env.benchmark.cache import ResultCache
from fpb_env.benchmark.tasks import task as get_task
from fpb_env.commands.outputs import UsageError, check_output_dir, fail

from .grids import ORACLE_EXTRA, causal, load_split, passive
from .table import headroom, table_text


def run(args: Any) -> int:
    """The headroom run of the parsed ``fpb-env compare`` options (``--task``, ``--out``,
    ``--cache``, ``--no-cache``, ``--bootstrap``, ``--overwrite``); exit status 0 or 2."""
    try:
        if args.task is None:
            raise UsageError("--headroom needs --task ID")
        tk = get_task(args.task)
        out = None
        if args.out is not None:
            if not str(args.out).endswith(".json"):
                raise UsageError(f"--out with --headroom is a .json file, got {args.out!r}")
            out = Path(args.out)
            check_output_dir(out.parent if str(out.parent) else ".", "--out")
            if out.exists() and not args.overwrite:
                raise UsageError(f"{out} exists; use --overwrite")
        if not args.no_cache:
            check_output_dir(args.cache, "--cache")
        if not 1 <= args.bootstrap <= 100_000:
            raise UsageError(f"--bootstrap must be in [1, 100000], got {args.bootstrap!r}")
    except (UsageError, ValueError) as exc:
        return fail(exc)
    t0 = time.perf_counter()
    try:
        train, test = load_split(tk.train), load_split(tk.test)
    except (ValueError, ImportError, OSError) as exc:
        return fail(exc)
    cache = None if args.no_cache else ResultCache(args.cache)
    if tk.bidirectional:  # record pairs: the 2-D grids (agents.headroom.twod)
        from .twod import headroom_2d

        res = headroom_2d(tk, train, test, cache=cache, n_boot=args.bootstrap)
    else:
        res = headroom(tk, train, test, passive(tk.channel, tk.env_id), causal(tk.channel, tk.env_id),
                       oracle_extra=ORACLE_EXTRA[tk.channel], cache=cache, n_boot=args.bootstrap)
    res["seconds"]["total"] = time.perf_counter() - t0
    print(table_text(res))
    print("time per part [s]: " + "; ".join(f"{k} {v:.1f}" for k, v in res["seconds"].items()))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(res, indent=1, default=str))
        print(f"wrote {out}")
    return 0
