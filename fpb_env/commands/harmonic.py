"""Figs 3-8 of ``fpb-env reproduce figures``: the harmonic verification on the isolated bridge.

Ground acceleration U sin(Omega t), Coulomb mu = 0.10 or Mokha mu_max = 0.10, mu_min = 0.072,
a = 20 s/m; sliding normalised by U/Omega^2 and friction by mu W_i (see
:mod:`fpb_env.commands.figures`).
"""

from __future__ import annotations

import numpy as np

import fpb_env
from fpb_env import CoulombFriction, MokhaFriction
from fpb_env.model.presets import GRAVITY
from fpb_env.motion.synthetic import harmonic

from ._plotting import _plt, _save

MU = 0.10
MOKHA = MokhaFriction(mu_max=0.10, mu_min=0.072, rate=20.0)
DTS = (0.02, 0.01, 0.005, 0.002)
DT_FIGS = {6: 1.0, 7: 3.0, 8: 5.0}  # figure -> Omega / omega_1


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
