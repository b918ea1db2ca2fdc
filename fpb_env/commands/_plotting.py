"""Plotting helpers of ``fpb-env reproduce figures``: matplotlib (Agg) imported on first use, and saving."""

from __future__ import annotations

from pathlib import Path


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
