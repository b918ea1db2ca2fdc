"""rgb_array rendering of :class:`fpb_env.envs.FPBBridgeEnv` (matplotlib, imported lazily).

One frame: the elevation with the deformed shape (horizontal displacements exaggerated
``EXAGGERATION`` times), the bearing hysteresis so far (sliding [cm] against bearing shear [kN])
and the pier-shear history [kN]. The env keeps the figure between frames (``fig`` in, out).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from ..units import CM, KN

if TYPE_CHECKING:  # pragma: no cover
    from .bridge_env import FPBBridgeEnv

EXAGGERATION = 20.0  # [-] horizontal displacement magnification in the elevation


def _render_frame(env: FPBBridgeEnv, X: np.ndarray, bearings: list[int],
                  fig_art: tuple | None) -> tuple[np.ndarray, tuple]:  # fmt: skip
    """Draw the episode so far, ``X`` its rows of the env's buffer ``[z, f, v, cap]`` (at least
    one), ``bearings`` the friction indices of the bearings, with matplotlib (Agg, imported
    lazily); returns the frame and ``(figure, artists)`` for the next call."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover
        raise gym.error.DependencyNotInstalled(
            'render needs matplotlib: pip install "fpb_env[plot]"'
        ) from exc
    m = env.model
    spec = m.spec
    n, q = m.n_dof, m.n_friction
    n_piers = spec.n_piers
    rows = X.shape[0]
    # einsum, not BLAS: no thread start-up (and spinning threads) per frame
    Y = np.einsum("tj,oj->to", X[:, :n], m.outputs)
    col = {lab: i for i, lab in enumerate(m.output_labels)}
    t = np.arange(rows) * env.sim_dt
    if fig_art is None:
        fig = Figure(figsize=(6.4, 4.8), dpi=100)
        FigureCanvasAgg(fig)
        gs = fig.add_gridspec(2, 2, height_ratios=(1.0, 1.2), hspace=0.45, wspace=0.35)
        ax_el = fig.add_subplot(gs[0, :])
        ax_hy = fig.add_subplot(gs[1, 0])
        ax_vp = fig.add_subplot(gs[1, 1])
        L = spec.length
        h = max(spec.pier_heights) if n_piers else 0.1 * L
        ax_el.set_xlim(-0.1 * L, 1.1 * L)
        ax_el.set_ylim(-0.15 * h, 1.6 * h)
        ax_el.set_aspect("auto")
        ax_el.set_title(f"elevation (displacements x{EXAGGERATION:g})", fontsize=9)
        ax_el.axhline(0.0, color="0.5", lw=1)
        xs = np.concatenate([[0.0], np.cumsum(spec.spans)])
        art = {"deck": ax_el.plot(xs, np.full(xs.size, h), "k-", lw=3)[0], "xs": xs, "h": h}
        art["piers"] = [
            ax_el.plot([x, x], [0, h], "-", color="tab:blue", lw=4)[0] for x in xs[1:-1]
        ]
        art["brg"] = ax_el.plot(xs[1:-1], np.full(n_piers, h), "s", color="tab:orange", ms=6)[0]
        art["dev"] = ax_el.plot([0.0], [h], "D", color="tab:red", ms=8)[0]
        ax_el.plot([xs[0], xs[-1]], [h - 0.05 * h] * 2, "^", color="0.3", ms=9)
        art["text"] = ax_el.text(0.01, 0.95, "", transform=ax_el.transAxes, va="top", fontsize=8)
        ax_hy.set_title("bearing hysteresis", fontsize=9)
        ax_hy.set_xlabel("sliding [cm]", fontsize=8)
        ax_hy.set_ylabel("bearing shear [kN]", fontsize=8)
        art["hy"] = [ax_hy.plot([], [], lw=0.8)[0] for _ in bearings]
        ax_vp.set_title("pier base shear", fontsize=9)
        ax_vp.set_xlabel("time [s]", fontsize=8)
        ax_vp.set_ylabel("VP [kN]", fontsize=8)
        art["vp"] = [ax_vp.plot([], [], lw=0.8)[0] for _ in range(n_piers)]
        for ax in (ax_hy, ax_vp):
            ax.tick_params(labelsize=7)
        ax_el.tick_params(labelsize=7)
        art["axes"] = (ax_hy, ax_vp)
        fig_art = (fig, art)
    fig, art = fig_art
    xs, h = art["xs"], art["h"]
    deck = np.interp(
        xs, [xs[0], xs[-1]], [Y[-1, col["deck_end_left"]], Y[-1, col["deck_end_right"]]]
    )
    for i in range(n_piers):
        deck[i + 1] = Y[-1, col[f"DB{i + 1}"]]
    art["deck"].set_data(xs + EXAGGERATION * deck, np.full(xs.size, h))
    tops = []
    for i, line in enumerate(art["piers"]):
        top = xs[i + 1] + EXAGGERATION * Y[-1, col[f"DP{i + 1}"]]
        tops.append(top)
        line.set_data([xs[i + 1], top], [0.0, h])
    art["brg"].set_data(tops, np.full(n_piers, h))
    if m.device_index is not None:
        level = X[-1, 2 * n + 2 * q + m.device_index]
        art["dev"].set_data([xs[0] + EXAGGERATION * deck[0]], [h])
        art["dev"].set_alpha(0.25 + 0.75 * min(1.0, max(0.0, float(level))))
    else:
        art["dev"].set_visible(False)
    art["text"].set_text(
        f"t = {t[-1]:.2f} s   {env.ground_motion.name if env.ground_motion else ''}"
    )
    B = m.friction_location
    for b, j in enumerate(bearings):
        u = np.einsum("tj,j->t", X[:, :n], B[:, j])
        R = spec.bearings[m.bearing_of_pier.index(j)].radius
        force = X[:, 2 * n + j] - (m.friction[j].normal_load / R) * u
        art["hy"][b].set_data(u / CM, force / KN)
    for i, line in enumerate(art["vp"]):
        line.set_data(t, Y[:, col[f"VP{i + 1}"]] / KN)
    for ax in art["axes"]:
        ax.relim()
        ax.autoscale_view()
    fig.canvas.draw()
    return np.array(fig.canvas.buffer_rgba())[..., :3].copy(), fig_art
