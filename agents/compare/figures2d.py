"""The figure of the bidirectional comparison (matplotlib, imported when it is drawn)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def criteria_figure(path: Path, summ: dict, order: list[str], cols: list[str], title: str | None = None) -> Path:
    """``criteria.png``: per column of ``cols``, bars of each controller's mean and ticks at its
    worst pair (the ratios [-]; a dashed line at 1 for the ratios to a reference bridge);
    ``title`` replaces the bidirectional comparison's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cols), figsize=(4 * len(cols), 0.3 * len(order) + 2), sharey=True)
    y = np.arange(len(order))
    for ax, k in zip(np.atleast_1d(axes), cols, strict=True):
        m = np.array([summ[n]["mean"].get(k, np.nan) for n in order])
        w = np.array([summ[n]["worst"].get(k, np.nan) for n in order])
        top = 3.0 if k not in ("J9",) else max(1e-3, 1.05 * float(np.nanmax(w)))
        ax.barh(y, np.minimum(m, top), color="tab:blue")
        ax.plot(np.minimum(w, top), y, "k|", ms=8)
        if k != "J9":
            ax.axvline(1.0, color="0.5", lw=0.8, ls="--")
        ax.set_xlim(0.0, top)
        ax.set_title(k, fontsize=9)
        ax.tick_params(labelsize=7)
    first = np.atleast_1d(axes)[0]
    first.set_yticks(y, order, fontsize=7)
    first.invert_yaxis()
    fig.suptitle(title or "bidirectional bridge: mean over the test pairs (bars), worst pair (ticks); resultant peaks")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
