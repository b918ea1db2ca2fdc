"""Reproduce Figures 3-20 of Wang, Chung & Liao (1998) as PNGs, plus the study tables.

    fpb-env reproduce figures --out /tmp/repro
    fpb-env reproduce figures --out /tmp/q --quick

(``python scripts/reproduce_figures.py ...`` is the same command.)

* Figs 3-8: harmonic verification on the isolated bridge, ground acceleration U sin(Omega t),
  Coulomb mu = 0.10 or Mokha mu_max = 0.10, mu_min = 0.072, a = 20 s/m, bearing loads W/2
  (the paper gives none), omega_1 the first mode of the isolated bridge (pendulum springs in K).
  Sliding normalised by the peak ground displacement U/Omega^2, friction by mu W_i. Figs 3, 4,
  6-8 are drawn at the caption's U/(mu g) = 1 (``figNN.png``) and at 1.5 (``figNN_U1.5.png``),
  because at 1 the bearings barely slide at Omega/omega_1 = 0.6; Fig 5 is at 1.5 (its caption).
* Figs 9-14: pier base shear / W (W = 7700 kN), El Centro applied as in the paper (time x 0.5).
* Figs 15-17: hinge made flexible, gamma = 1, 2, 5, 10, inf, normalised by gamma = inf.
* Figs 18-20: deck weight x beta = 1 ... 3, normalised by beta = 1, bearing loads scaled with
  the mass and held, side by side.

Writes the PNGs, ``harmonic.json``, ``studies.json`` and ``studies.md`` in ``--out`` (names
with ``_quick`` under ``--quick``); refuses to overwrite existing files unless ``--overwrite``.

The three records ship with the package (fpb_env/data/records); with ``--records DIR``, a file of
DIR replaces the shipped record of the same name. Relative paths are relative to the current
directory, as for every command (``models/`` included).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from fpb_env.analysis import paper

from ._plotting import _plt, _save
from ._progress import progress_bar
from .harmonic import harmonic_figures, harmonic_lines
from .outputs import UsageError, check_input_dir, check_output_dir, fail

QUICK_SECONDS = 10.0
SHEAR_FIGS = {
    9: ("el_centro", "isolated", "conventional"),
    10: ("el_centro", "hinged", "isolated"),
    11: ("kobe", "isolated", "conventional"),
    12: ("kobe", "hinged", "isolated"),
    13: ("mexico", "isolated", "conventional"),
    14: ("mexico", "hinged", "isolated"),
}
GAMMA_FIGS = {15: "el_centro", 16: "kobe", 17: "mexico"}  # the captions' order
BETA_FIGS = {18: "el_centro", 19: "kobe", 20: "mexico"}


def shear_figures(out, sfx, runs, quick, bar) -> None:
    """Figs 9-14: pier base shear / W of two configurations per record."""
    plt = _plt()
    for num, (rec, a_cfg, b_cfg) in SHEAR_FIGS.items():
        fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for i, ax in enumerate(axs):
            for cfg, style in (
                (b_cfg, dict(lw=0.7, color="0.6")),
                (a_cfg, dict(lw=0.9, color="C0")),
            ):
                r = runs[rec][cfg]
                ax.plot(
                    r.time,
                    r.pier_base_shear[:, i] / paper.W_PAPER,
                    label=paper.CONFIG_TITLES[cfg],
                    **style,
                )
            ax.set(ylabel=f"pier {i + 1} base shear / W")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="upper right")
        axs[-1].set(xlabel="time t (s)")
        what = (
            "Shear force of the piers"
            if b_cfg == "conventional"
            else "Effects of constraint on shear force of the piers"
        )
        note = (
            " - record applied at 0.01 s (time x 0.5), as in the paper"
            if rec == "el_centro"
            else ""
        )
        fig.suptitle(
            f"Figure {num}. {what} ({paper.RECORD_TITLES[rec]})\nW = 7700 kN{note}", fontsize=10
        )
        _save(fig, out / f"fig{num:02d}{sfx}.png", quick)
        bar.update()


STUDY_STYLES = {"VP1": "o-", "VP2": "s-", "DB1": "^--", "DB2": "v--", "AR": "x:"}


def _study_axes(ax, x_labels, study):
    """Normalised peaks against the study parameter (AR = (EA/L1) DB1 may hide DB1)."""
    x = np.arange(len(x_labels))
    for q in paper.STUDY_QUANTITIES:
        ax.plot(x, study["normalised"][q], STUDY_STYLES[q], label=q, ms=6, mfc="none")
    ax.set_xticks(x, x_labels)
    ax.axhline(1.0, color="k", lw=0.6)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def study_figures(out, sfx, motions, duration, quick, bar) -> dict:
    """Figs 15-20: the gamma and beta studies; returns them."""
    plt = _plt()
    tick = lambda _label: bar.update()  # noqa: E731
    gam, bet = {}, {}
    for num, rec in GAMMA_FIGS.items():
        s = gam[rec] = paper.abutment_flexibility_study(
            motions[rec], duration=duration, progress=tick
        )
        fig, ax = plt.subplots(figsize=(7, 4.5))
        _study_axes(ax, ["∞" if math.isinf(g) else f"{g:g}" for g in s["gamma"]], s)
        ax.set(
            xlabel=r"abutment-to-pier stiffness ratio $\gamma$",
            ylabel=r"response / response($\gamma = \infty$)",
        )
        fig.suptitle(
            f"Figure {num}. Effects of abutment flexibility ({paper.RECORD_TITLES[rec]})",
            fontsize=10,
        )
        _save(fig, out / f"fig{num:02d}{sfx}.png", quick)
    for num, rec in BETA_FIGS.items():
        bet[rec] = {
            k: paper.weight_study(
                motions[rec], scale_bearing_loads=sc, duration=duration, progress=tick
            )
            for k, sc in (("loads_scaled", True), ("loads_held", False))
        }
        fig, axs = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
        for ax, (k, s) in zip(axs, bet[rec].items(), strict=True):
            _study_axes(ax, [f"{b:g}" for b in s["beta"]], s)
            ax.set(
                xlabel=r"weight ratio $\beta$",
                title=f"bearing loads {'scaled with the mass' if k == 'loads_scaled' else 'held'}",
            )
        axs[0].set(ylabel=r"response / response($\beta = 1$)")
        fig.suptitle(
            f"Figure {num}. Effects of bridge weight ({paper.RECORD_TITLES[rec]})", fontsize=10
        )
        _save(fig, out / f"fig{num:02d}{sfx}.png", quick)
    return {"gamma": gam, "beta": bet}


def studies_markdown(st: dict, findings: list[dict], harm: list[str], label: str) -> str:
    """The ``studies.md`` text: findings, study tables and the harmonic checks."""
    md = ["# Figures 3-20 of Wang, Chung & Liao (1998): study numbers", "", label]
    md += ["## Findings (Figs 15-20)", "", paper.format_findings_markdown(findings), ""]
    md += ["## Harmonic verification (Figs 3-8)", "", *harm, ""]
    for rec, s in st["gamma"].items():
        title = f"Abutment flexibility, {paper.RECORD_TITLES[rec]} (hinged; ratio to gamma = inf)"
        md.append(paper.format_study_markdown(s, "gamma", title))
    for rec, both in st["beta"].items():
        for reading, s in both.items():
            title = (
                f"Bridge weight, {paper.RECORD_TITLES[rec]}, bearing {reading.replace('_', ' ')}"
                " (hinged; ratio to beta = 1)"
            )
            md.append(paper.format_study_markdown(s, "beta", title))
    md.append("Units: VP, AR kN; DB cm. El Centro applied at 0.01 s (time x 0.5), as in the paper.")
    return "\n".join(md) + "\n"


def output_files(out: Path, sfx: str) -> list[Path]:
    """Every file a run writes (checked before anything runs)."""
    names = [f"fig{n:02d}{sfx}.png" for n in range(3, 21)]
    names += [f"fig{n:02d}_U1.5{sfx}.png" for n in (3, 4, 6, 7, 8)]
    names += [f"harmonic{sfx}.json", f"studies{sfx}.json", f"studies{sfx}.md"]
    return [out / n for n in names]


def main(argv=None) -> int:
    """The command ``fpb-env reproduce figures``; returns the exit status."""
    fmt = argparse.RawDescriptionHelpFormatter
    ap = argparse.ArgumentParser(prog="fpb-env reproduce figures", description=__doc__, formatter_class=fmt)
    ap.add_argument("--records", type=Path, default=None, metavar="DIR",
                    help="folder whose files replace the shipped records of the same name "
                         "(default: the records shipped with the package)")
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument(
        "--quick", action="store_true", help="short records and few cycles (NOT comparable)"
    )
    ap.add_argument("--overwrite", action="store_true", help="overwrite existing output files")
    args = ap.parse_args(argv)
    sfx = "_quick" if args.quick else ""
    outputs = output_files(args.out, sfx)
    try:
        check_output_dir(args.out, "--out")
        if args.records is not None:
            check_input_dir(args.records, "--records")
        motions = paper.paper_records(args.records)
    except (UsageError, ValueError, OSError) as exc:
        return fail(exc)
    existing = paper.check_writable(outputs, args.overwrite)
    if existing:
        names = ", ".join(str(p) for p in existing[:3]) + (", ..." if len(existing) > 3 else "")
        print(
            f"refusing to overwrite {len(existing)} file(s): {names} (use --overwrite)",
            file=sys.stderr,
        )
        return 2
    duration = QUICK_SECONDS if args.quick else None
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        _plt()
    except ImportError as exc:
        return fail(f"the figures need matplotlib (pip install -e '.[plot]'): {exc}")
    t0 = time.perf_counter()
    n_steps = 11 + 9 + len(SHEAR_FIGS) + 3 * len(paper.GAMMAS) + 6 * len(paper.BETAS)
    with progress_bar(n_steps, "figures", "step") as bar:
        harm = harmonic_figures(args.out, sfx, args.quick, bar)
        tick = lambda _label: bar.update()  # noqa: E731
        runs = paper.run_configurations(motions, duration=duration, progress=tick)
        shear_figures(args.out, sfx, runs, args.quick, bar)
        st = study_figures(args.out, sfx, motions, duration, args.quick, bar)
    runtime = time.perf_counter() - t0
    label = (
        f"QUICK RUN: only the first {QUICK_SECONDS:g} s of each record and a few harmonic cycles. "
        "NOT comparable with the paper.\n"
        if args.quick
        else ""
    )
    findings = paper.study_findings(st["gamma"], st["beta"])
    harm_text = harmonic_lines(harm)
    md = studies_markdown(st, findings, harm_text, label) + f"\nRuntime: {runtime:.1f} s\n"
    print(label + paper.format_findings_markdown(findings) + "\n" + "\n".join(harm_text))
    print(f"runtime {runtime:.1f} s")
    dump = lambda obj: json.dumps(paper.to_jsonable(obj), indent=1) + "\n"  # noqa: E731
    (args.out / f"harmonic{sfx}.json").write_text(dump({"quick": args.quick, **harm}))
    note = label.strip() or "full records"
    studies = {"quick": args.quick, "note": note, **st, "findings": findings, "runtime_s": runtime}
    (args.out / f"studies{sfx}.json").write_text(dump(studies))
    (args.out / f"studies{sfx}.md").write_text(md)
    print(f"wrote {len(outputs)} files in {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
