"""The figures of ``fpb-env compare`` (matplotlib, imported when they are drawn)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fpb_env.analysis.metrics import NAMES, RAW


def figures(out: Path, summ: dict, order: list[str], traces: dict, show: list[str]) -> list[Path]:
    """``criteria.png`` (bars of the mean, ticks at the worst) and ``history_<record>.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    keys = [f"{k}_iso" for k in RAW] + ["J9", "J10"]
    fig, axes = plt.subplots(2, 5, figsize=(20, 0.25 * len(order) + 5), sharey=True)
    y = np.arange(len(order))
    for ax, k in zip(axes.ravel(), keys, strict=True):
        m = np.array([summ[n]["mean"].get(k, np.nan) for n in order])
        w = np.array([summ[n]["worst"].get(k, np.nan) for n in order])
        top = 3.0 if k.endswith("_iso") else max(1e-3, 1.05 * np.nanmax(w))
        ax.barh(y, np.minimum(m, top), color="tab:blue")
        ax.plot(np.minimum(w, top), y, "k|", ms=8)
        for yi in np.nonzero(m > top)[0]:  # clipped bars (the conventional bridge) get a label
            ax.text(0.97 * top, yi, f"{m[yi]:.3g}", ha="right", va="center", fontsize=6,
                    color="w")
        if k.endswith("_iso"):
            ax.axvline(1.0, color="0.5", lw=0.8, ls="--")
        ax.set_xlim(0.0, top)
        ax.set_title(f"{k}: {NAMES[k.split('_')[0]]}", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0, 0].set_yticks(y, order, fontsize=7)
    axes[0, 0].invert_yaxis()
    fig.suptitle("mean over test records (bars), worst record (ticks); J1-J8 / isolated")
    fig.tight_layout()
    paths.append(out / "criteria.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    for rec, tr in traces.items():
        fig, ax = plt.subplots(1, 3, figsize=(16, 4.2))
        for i, n in enumerate(s for s in show if s in tr):
            d, c = tr[n], f"C{i}"
            ax[0].plot(d["t"], d["VP"] / 1e3, lw=0.8, color=c, label=n)
            ax[1].plot(d["t"], d["DB"] * 100, lw=0.8, color=c, label=n)
            if np.any(d["FD"]):
                ax[2].plot(d["U"] * 100, d["FD"] / 1e3, lw=0.7, color=c, label=n)
        for a, (xl, yl) in zip(ax, (("t [s]", "pier base shear [kN]"), ("t [s]", "DB1 [cm]"),
                                    ("device displacement [cm]", "device force [kN]")),
                               strict=True):  # fmt: skip
            a.set_xlabel(xl)
            a.set_ylabel(yl)
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=7)
        ax[2].set_title("device hysteresis", fontsize=9)
        fig.suptitle(rec)
        fig.tight_layout()
        paths.append(out / f"history_{rec}.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths


def pareto(path: Path, sections: list[tuple[str, dict, list[str], dict | None, dict]]) -> Path:
    """``pareto.png``: mean J1_iso and mean J3_iso against mean J9 over the test records, one row
    of two panels per intensity. ``sections``: ``(title, summary, order, front, groups)`` with
    the constant-level front of the oracle grid (a curve; None: none) and every controller a
    point (non-causal ones hollow; an RL agent as its seeds' mean; not the conventional bridge)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(sections), 2, figsize=(13, 5.2 * len(sections)), squeeze=False)
    for (title, summ, order, front, groups), row in zip(sections, axes, strict=True):
        for ax, key in zip(row, ("J1_iso", "J3_iso"), strict=True):
            if front is not None:
                ax.plot(front["J9"], front[key], "-", color="0.6", lw=1.2, label="constant level 0..1")
                for lv, x, y in zip(front["levels"], front["J9"], front[key], strict=True):
                    if round(lv * 100) in (1, 2, 5, 10, 20, 50, 100):
                        ax.annotate(f"{lv:g}", (x, y), fontsize=6, color="0.4", xytext=(2, 2),
                                    textcoords="offset points")  # fmt: skip
            shown = [n for n in order if groups.get(n) not in ("rl-seed", "baseline")]  # agents, not seeds
            colors = plt.get_cmap("tab20")(np.linspace(0.0, 1.0, max(len(shown), 2)))
            marker = {"passive": "o", "semi-active": "D", "rl": "s", "non-causal": "o"}
            for c, n in zip(colors, shown, strict=True):
                m = summ[n]["mean"]
                if key not in m or "J9" not in m or not np.isfinite(m[key]) or m[key] > 3.0:
                    continue
                hollow = groups.get(n) == "non-causal"
                ax.plot(m["J9"], m[key], marker.get(groups.get(n), "o"), ms=7 if hollow else 6,
                        mfc="none" if hollow else c, mec=c, mew=1.5 if hollow else 1.0, label=n)  # fmt: skip
            ax.set_xlabel("J9: peak abutment force / W (mean)")
            ax.set_ylabel(f"{key} (mean)")
            ax.set_title(f"{title}: {key} against J9", fontsize=9)
            ax.grid(alpha=0.3)
        row[1].legend(fontsize=6, loc="upper right", ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
