"""The pier-hinge holds of the bidirectional stepper: the ``HeldModel2D`` of both directions.

Each direction's 1-D ``Stepper`` builds its own holds (:mod:`fpb_env.sim.hold`: ``Hx``, ``Bq``,
``Cu``, ``Dx``); :func:`held_model_2d` lays them side by side in the combined state ``z = [eta_x;
eta_y; eta_x'; eta_y']`` and unknowns ``[f_x; f_y; g_x; g_y]`` of
:mod:`fpb_env._compiled.biaxial_held`, whose module doc gives the step. Units SI; coordinates the
steppers' own (modal or physical).
"""

from __future__ import annotations

import numpy as np

from .._compiled.biaxial_held import HeldModel2D
from ..sim.hold import hold_gain


def held_model_2d(record, sx, sy, ix: np.ndarray, iy: np.ndarray) -> HeldModel2D:
    """The ``HeldModel2D`` of the ``StepModel2D`` ``record`` with the holds of the 1-D steppers
    ``sx``, ``sy`` (``ix``, ``iy``: their states' entries in the combined one).

    The combined ``Dx`` is block diagonal over the directions (a hold acts in its own direction's
    state only), with the unknowns ordered ``[f_x; f_y; g_x; g_y]``; ``Hx`` indexes the combined
    friction elements (a y slider's index is ``q_x`` plus its own); the fast path's gain ``Kx`` is
    :func:`fpb_env.sim.hold.hold_gain` of the combined matrices (empty when ``Dx`` is
    ill-conditioned)."""
    mx, my = sx.step_model, sy.step_model
    qx, qy = mx.W.size, my.W.size
    hx, hy = sx.holds, sy.holds
    q, h = qx + qy, hx + hy
    nx, ny = mx.a11.size, my.a11.size
    n = nx + ny
    # each 1-D Dx is ordered [f; g]: its unknowns' places in the combined [f_x; f_y; g_x; g_y]
    at_x = np.concatenate([np.arange(qx), q + np.arange(hx)])
    at_y = np.concatenate([qx + np.arange(qy), q + hx + np.arange(hy)])
    Dx = np.zeros((q + h, q + h))
    Dx[np.ix_(at_x, at_x)] = mx.Dx  # D itself for a direction without holds (layout.step_model)
    Dx[np.ix_(at_y, at_y)] = my.Dx
    Hx = np.concatenate([mx.Hx, qx + my.Hx]).astype(np.int64)
    Bq = np.zeros((h, 2 * n))
    Cu = np.zeros((h, n))
    if hx:
        Bq[:hx][:, ix] = mx.Bq
        Cu[:hx, :nx] = mx.Cu
    if hy:
        Bq[hx:][:, iy] = my.Bq
        Cu[hx:, nx:] = my.Cu
    Kx = hold_gain(Dx, record.Cv, Cu)
    px = np.concatenate([record.partner, np.full(h, -1, dtype=np.int64)])
    fields = record._asdict()
    return HeldModel2D(**fields, Hx=Hx, Bq=np.ascontiguousarray(Bq), Cu=np.ascontiguousarray(Cu),
                       Dx=np.ascontiguousarray(Dx), Kx=np.ascontiguousarray(Kx), px=px)  # fmt: skip
