"""Reproduce Figures 3-20 of Wang, Chung & Liao (1998) as PNGs, plus the study tables.

    fpb-env reproduce figures --records ../shared/records --out /tmp/repro
    fpb-env reproduce figures --records ../shared/records --out /tmp/q --quick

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
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import CoulombFriction, MokhaFriction
from fpb_env.analysis import paper
from fpb_env.model.presets import GRAVITY
from fpb_env.motion.synthetic import harmonic

from ._progress import progress_bar
from .outputs import UsageError, check_input_dir, check_output_dir, fail

QUICK_SECONDS = 10.0
MU = 0.10
MOKHA = MokhaFriction(mu_max=0.10, mu_min=0.072, rate=20.0)
DTS = (0.02, 0.01, 0.005, 0.002)
DT_FIGS = {6: 1.0, 7: 3.0, 8: 5.0}  # figure -> Omega / omega_1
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


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path, quick: bool) -> None:
    """Save and close; quick runs are stamped, drawn at low resolution and not tight-laid-out."""
    if quick:
        fig.text(
            0.5,
            0.005,
            "QUICK RUN (short records/cycles): not comparable with the paper",
            ha="center",
            va="bottom",
            color="red",
            fontsize=8,
        )
        fig.subplots_adjust(left=0.1, right=0.97, bottom=0.12, top=0.86, hspace=0.5, wspace=0.25)
    else:
        fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=50 if quick else 110)
    _plt().close(fig)


# --- harmonic verification (Figs 3-8) ------------------------------------------------------
def _harmonic_run(friction, ratio_omega, u_ratio, dt, cycles):
    bridge = fpb_env.paper_bridge("isolated", friction=friction)
    w1 = float(fpb_env.modal_analysis(fpb_env.assemble(bridge)).omega[0])
    om, U = ratio_omega * w1, u_ratio * MU * GRAVITY
    gm = harmonic(
        U, om, cycles * 2 * np.pi / om, dt, name=f"U sin(Omega t), Omega/omega1={ratio_omega:g}"
    )
    res = fpb_env.simulate(bridge, gm, dt=dt)
    W = res.model.friction[0].normal_load
    u = res.bearing_sliding[:, 0] / (U / om**2)
    F = res.friction_force[:, 0] / (MU * W)
    info = {
        "omega_1_rad_s": w1,
        "Omega_rad_s": om,
        "U_m_s2": U,
        "U_over_mu_g": u_ratio,
        "dt_s": dt,
        "cycles": cycles,
        "bearing_load_N": W,
        "peak_sliding_over_U_Omega2": float(np.abs(u).max()),
        "fraction_of_steps_sliding": float(np.mean(res.status[:, 0] != 0)),
    }
    return res, u, F, info


def fig_bearing(path, title, runs, quick):
    """(a) normalised bearing displacement, (b) friction hysteresis, one curve per run."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for label, (res, u, F, _) in runs.items():
        a.plot(res.time, u, lw=0.9, label=label)
        b.plot(u, F, lw=0.9, label=label)
    a.set(
        xlabel="time t (s)",
        ylabel=r"bearing sliding $u\,/\,(U/\Omega^2)$",
        title="(a) Bearing displacement",
    )
    b.set(
        xlabel=r"$u\,/\,(U/\Omega^2)$", ylabel=r"$F\,/\,\mu W$", title="(b) Hysteresis of friction"
    )
    for ax in (a, b):
        ax.grid(alpha=0.3)
        if len(runs) > 1:
            ax.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    _save(fig, path, quick)


def fig5(path, res, u, F, info, quick) -> dict:
    """Resonance: (a) displacement, (b) Fourier spectrum of the deck acceleration, (c) F/mu W."""
    plt = _plt()
    acc = res.deck_acceleration[:, 0]
    n = acc.size
    spec = 2.0 * np.abs(np.fft.rfft(acc)) / n / info["U_m_s2"]
    ratio = np.fft.rfftfreq(n, res.dt) * 2 * np.pi / info["Omega_rad_s"]
    harm = {}
    for k in range(1, 9):
        sel = np.abs(ratio - k) < 0.25
        harm[str(k)] = float(spec[sel].max())
    fig, axs = plt.subplots(3, 1, figsize=(8, 9))
    axs[0].plot(res.time, u, lw=0.9)
    axs[0].set(
        xlabel="time t (s)", ylabel=r"$u\,/\,(U/\Omega^2)$", title="(a) Bearing displacement"
    )
    axs[1].plot(ratio, spec, lw=0.9)
    axs[1].set(
        xlim=(0, 10),
        xlabel=r"$\omega/\Omega$",
        ylabel=r"$|\ddot u|\,/\,U$",
        title="(b) Fourier spectrum of bridge acceleration",
    )
    axs[2].plot(res.time, F, lw=0.9)
    axs[2].set(xlabel="time t (s)", ylabel=r"$F\,/\,\mu W$", title="(c) History of friction force")
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(
        r"Figure 5. $\Omega/\omega_1 = 1.0$; $U/\mu g = 1.5$; Coulomb's model", fontsize=10
    )
    _save(fig, path, quick)
    per = int(round(2 * np.pi / info["Omega_rad_s"] / res.dt))
    first, last = np.abs(u[per : 2 * per]).max(), np.abs(u[-per:]).max()
    odd_peaks = all(harm[str(k)] > max(harm[str(k - 1)], harm[str(k + 1)]) for k in (3, 5, 7))
    return {
        **info,
        "harmonic_amplitudes_over_U": harm,
        "odd_harmonics_are_peaks": bool(odd_peaks),
        "peak_sliding_cycle_2": float(first),
        "peak_sliding_last_cycle": float(last),
        "diverges": bool(last > 1.5 * first),
    }


def harmonic_figures(out, sfx, quick, bar) -> dict:
    """Figs 3-8 (harmonic verification); returns their measured values."""
    cyc = 3 if quick else 10
    summary = {
        "note": "Figs 3, 4, 6-8 drawn at U/(mu g) = 1 (the captions) and 1.5 (files *_U1.5)",
        "runs": {},
    }
    for u_ratio, tag in ((1.0, ""), (1.5, "_U1.5")):
        for num, fr, name in (
            (3, CoulombFriction(MU), "Coulomb's model"),
            (4, MOKHA, "Mokha's model"),
        ):
            r = _harmonic_run(fr, 0.6, u_ratio, 0.01, cyc)
            summary["runs"][f"fig{num:02d}{tag}"] = r[3]
            title = (
                f"Figure {num}. Bearing displacement and hysteresis of friction "
                rf"($\Omega/\omega_1 = 0.6$; $U/\mu g = {u_ratio:g}$; {name}; $\Delta t$ = 0.01 s)"
            )
            fig_bearing(out / f"fig{num:02d}{tag}{sfx}.png", title, {name: r}, quick)
            bar.update()
        for num, rw in DT_FIGS.items():
            runs = {
                rf"$\Delta t$ = {dt:g} s": _harmonic_run(CoulombFriction(MU), rw, u_ratio, dt, cyc)
                for dt in DTS
            }
            ref = runs[rf"$\Delta t$ = {DTS[-1]:g} s"][1]
            conv = {}
            for dt, (_, u, _, info) in zip(DTS, runs.values(), strict=True):
                step = int(round(0.02 / dt))
                ref_s = ref[:: int(round(0.02 / DTS[-1]))]
                m = min(ref_s.size, u[::step].size)
                conv[f"{dt:g}"] = {
                    **info,
                    "max_diff_vs_dt_0.002_over_peak": float(
                        np.abs(u[::step][:m] - ref_s[:m]).max() / np.abs(ref).max()
                    ),
                }
            summary["runs"][f"fig{num:02d}{tag}"] = conv
            title = (
                f"Figure {num}. Bearing displacement and hysteresis of friction "
                rf"($\Omega/\omega_1 = {rw:g}$; $U/\mu g = {u_ratio:g}$; Coulomb's model)"
            )
            fig_bearing(out / f"fig{num:02d}{tag}{sfx}.png", title, runs, quick)
            bar.update()
    res, u, F, info = _harmonic_run(CoulombFriction(MU), 1.0, 1.5, 0.01, 5 if quick else 20)
    summary["runs"]["fig05"] = fig5(out / f"fig05{sfx}.png", res, u, F, info, quick)
    bar.update()
    return summary


# --- earthquake figures (Figs 9-20) --------------------------------------------------------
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


def harmonic_lines(harm: dict) -> list[str]:
    """What the harmonic runs show: how much the bearings slide, Fig 5's spectrum, dt effects."""
    r = harm["runs"]
    lines = [
        f"- {k}: peak sliding / (U/Omega^2) = {v['peak_sliding_over_U_Omega2']:.3f}, sliding "
        f"{100 * v['fraction_of_steps_sliding']:.0f} % of steps (U/(mu g) = {v['U_over_mu_g']:g})"
        for k, v in r.items()
        if "U_m_s2" in v
    ]
    f5 = r["fig05"]
    amps = ", ".join(f"{v:.3f}" for v in f5["harmonic_amplitudes_over_U"].values())
    verdict = lambda ok: "holds" if ok else "does not hold"  # noqa: E731
    lines.append(
        f"- fig05: spectrum peaks at odd omega/Omega = 3, 5, 7: "
        f"{verdict(f5['odd_harmonics_are_peaks'])} (|a|/U at omega/Omega = 1..8: {amps}); "
        f"response diverges: {verdict(f5['diverges'])} (peak sliding / (U/Omega^2), cycle 2: "
        f"{f5['peak_sliding_cycle_2']:.2f}, last cycle: {f5['peak_sliding_last_cycle']:.2f})"
    )
    for k in (f"fig0{n}{t}" for t in ("", "_U1.5") for n in (6, 7, 8)):
        diffs = ", ".join(
            f"dt {dt}: {v['max_diff_vs_dt_0.002_over_peak']:.4f}" for dt, v in r[k].items()
        )
        lines.append(f"- {k}: max |u(dt) - u(dt = 0.002)| / peak |u|: {diffs}")
    return lines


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
    ap.add_argument("--records", type=Path, default=Path("../shared/records"), help="records")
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
        check_input_dir(args.records, "--records")
    except UsageError as exc:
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
    motions = paper.paper_records(args.records)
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
