"""Reproduce Table II of Wang, Chung & Liao (1998): nine runs, ours beside the paper's.

    fpb-env reproduce table2 --out /tmp/repro
    fpb-env reproduce table2 --out /tmp/q --quick

(``python scripts/reproduce_table2.py ...`` is the same command.)

El Centro is applied as the paper applied it (its 0.02 s samples at 0.01 s, time factor 0.5)
for the 75-entry score, and also on its true time base (reported separately, not scored).
Writes ``table2.json`` and ``table2.md`` (``table2_quick.*`` with ``--quick``) in ``--out``;
refuses to overwrite existing files unless ``--overwrite``. The folders and --dt are checked
before anything runs.

The three records and the paper's Table II values ship with the package (fpb_env/data); with
``--records DIR``, a file of DIR replaces the shipped record of the same name (the others stay the
shipped ones). Relative paths are relative to the current directory, as for every command
(``models/`` included).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ..analysis import paper
from ._progress import progress_bar
from .outputs import UsageError, check_input_dir, check_input_file, check_output_dir, fail

QUICK_SECONDS = 10.0


def parse_args(argv=None) -> argparse.Namespace:
    """The options of ``fpb-env reproduce table2``."""
    ap = argparse.ArgumentParser(
        prog="fpb-env reproduce table2", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--records", type=Path, default=None, metavar="DIR",
        help="folder whose files replace the shipped records of the same name "
             "(default: the records shipped with the package)",
    )
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument(
        "--paper-table",
        type=Path,
        default=None,
        help="table2_paper.json (default: the paper's values shipped with the package)",
    )
    ap.add_argument(
        "--dt", type=float, default=0.01,
        help="time step [s] (the paper's 0.01); at least the smallest that fits simulate's memory budget",
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"only the first {QUICK_SECONDS:g} s of each record (NOT comparable)",
    )
    ap.add_argument("--overwrite", action="store_true", help="overwrite existing output files")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    """The command ``fpb-env reproduce table2``; returns the exit status."""
    args = parse_args(argv)
    stem = "table2_quick" if args.quick else "table2"
    outputs = [args.out / f"{stem}.json", args.out / f"{stem}.md"]
    try:
        check_output_dir(args.out, "--out")
        if args.records is not None:
            check_input_dir(args.records, "--records")
        table_path = check_input_file(args.paper_table or paper.paper_table_path(), "--paper-table")
        duration = QUICK_SECONDS if args.quick else None
        motions = paper.paper_records(args.records, paper.EL_CENTRO_TIME_FACTOR)
        true_ec = paper.paper_records(args.records, 1.0)["el_centro"]
        paper_t2 = paper.load_paper_table2(table_path)
        try:
            paper.check_dt(args.dt, {**motions, "el_centro (true time base)": true_ec}, duration)
        except ValueError as exc:
            raise UsageError(f"--dt {args.dt!r}: {exc}") from None
    except (UsageError, ValueError, OSError, KeyError) as exc:
        return fail(exc)
    existing = paper.check_writable(outputs, args.overwrite)
    if existing:
        print(
            "refusing to overwrite " + ", ".join(map(str, existing)) + " (use --overwrite)",
            file=sys.stderr,
        )
        return 2
    for key, gm in motions.items():
        print(f"record {key}: {gm.metadata.get('file', gm.name)}", file=sys.stderr)

    t0 = time.perf_counter()
    with progress_bar(4 * len(paper.CONFIGURATIONS), "Table II runs", "run") as bar:
        tick = lambda label: (bar.set_postfix_str(label), bar.update())  # noqa: E731
        ours = paper.table2(motions=motions, dt=args.dt, duration=duration, progress=tick)
        ours_true = paper.table2(
            motions={"el_centro": true_ec}, dt=args.dt, duration=duration, progress=tick
        )
    runtime = time.perf_counter() - t0

    cmp = paper.compare_table2(ours, paper_t2)
    cmp_true = paper.compare_table2(ours_true, paper_t2)
    reds = paper.reductions(ours, paper_t2)
    ratios = paper.text_ratios(ours, paper_t2)
    findings = paper.qualitative_findings(ours)
    findings_true = paper.qualitative_findings(ours_true)

    label = (
        (
            f"QUICK RUN: only the first {QUICK_SECONDS:g} s of each record. NOT comparable with "
            "Table II; use it as a smoke test only.\n\n"
        )
        if args.quick
        else ""
    )
    md = [
        "# Table II of Wang, Chung & Liao (1998), reproduced",
        "",
        label
        + f"Model: `fpb_env.paper_bridge()` defaults (identified model), dt = {args.dt:g} s, exact "
        "state space with the shear balance. Kobe (JMA N-S) and Mexico (SCT1 E-W) on their true "
        "time bases; El Centro (0.02 s samples) applied at 0.01 s (time factor 0.5), as the "
        "paper applied it. Ours vs the paper; ratio = ours / paper. V kN, M kN-m, D cm, AR kN.",
        "",
        paper.format_table2_markdown(ours, paper_t2, "Paper time base (scored)"),
        "## Score (El Centro at time factor 0.5, Kobe, Mexico)",
        "",
        paper.format_summary_markdown(cmp),
        "",
        "## Reductions quoted in the paper's text (hinged vs conventional)",
        "",
        paper.format_reductions_markdown(reds, ratios),
        "",
        "## Qualitative findings",
        "",
        paper.format_findings_markdown(findings),
        "",
        "## El Centro on its true time base (0.02 s samples at 0.02 s; not scored)",
        "",
        paper.format_table2_markdown(ours_true, paper_t2),
        paper.format_summary_markdown(cmp_true),
        "",
        paper.format_findings_markdown(findings_true),
        "",
        f"Runtime: {runtime:.1f} s for {4 * len(paper.CONFIGURATIONS)} runs.",
        "",
    ]
    text = "\n".join(md)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    record = {
        "quick": args.quick,
        "quick_seconds": QUICK_SECONDS if args.quick else None,
        "note": label.strip() or "full records",
        "dt_s": args.dt,
        "el_centro_time_factor": paper.EL_CENTRO_TIME_FACTOR,
        "records": {
            k: {"name": m.name, "file": m.metadata.get("file"), "dt_applied_s": m.dt, "duration_s": m.duration}
            for k, m in motions.items()
        },
        "paper_table": str(table_path),
        "ours": ours,
        "paper": paper_t2,
        "comparison": cmp,
        "reductions": reds,
        "text_ratios": ratios,
        "findings": findings,
        "el_centro_true_time_base": {
            "ours": ours_true,
            "comparison": cmp_true,
            "findings": findings_true,
        },
        "runtime_s": runtime,
    }
    outputs[0].write_text(json.dumps(paper.to_jsonable(record), indent=1) + "\n")
    outputs[1].write_text(text)
    print(f"wrote {outputs[0]} and {outputs[1]}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
