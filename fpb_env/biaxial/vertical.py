"""The vertical path of ``simulate_2d``: normal loads that follow the vertical shaking.

As the 1-D vertical path (:mod:`fpb_env.sim.vertical`, whose schedules it uses for each
direction's model): ``N_i(t) = W_i (1 + a_gz(t) / g)`` clipped at 0 for every bearing, no
overturning term; the friction circle of bearing i has the radius ``c N_i mu(|v|, N_i / A)``
and its restoring force is ``(N_i / R_i) u_i`` along its displacement vector ``u_i`` (both
components). The compiled step is :func:`fpb_env._compiled.biaxial_vertical.run_vertical_2d`.
Units: SI; ``a_gz`` positive up [m/s^2].
"""

from __future__ import annotations

import numpy as np

from .._compiled.biaxial_vertical import run_vertical_2d
from .._compiled.layout import plain
from ..sim.vertical import VerticalRun, schedules


def run_vertical(stepper, av: np.ndarray, ag: np.ndarray, cap: np.ndarray,
                 pendulum_stiffness=None) -> tuple[VerticalRun, VerticalRun]:  # fmt: skip
    """Step a reset ``Stepper2D`` over the grid of ``ag`` ``(n_steps + 1, 2)`` with ``a_gz`` on
    it ``av`` ``(n_steps + 1,)`` and the multipliers ``cap`` ``(n_steps, q)``; the histories are
    left in the stepper (``Z, F, S, V, iters``). Returns each direction's ``VerticalRun``
    (normal forces, coefficients, kappa and the pendulum part ``h`` of the column forces);
    ``pendulum_stiffness``: ``W / R`` per element in the stepper's order, for models without a
    spec (``fpb_env.sim.vertical.pendulum_stiffness_of``)."""
    lay = stepper.layout
    if lay.holds:  # the vertical step (biaxial_vertical) has no hinge holds
        raise ValueError("pier hinges are not supported on the 2-D vertical path in this version (run_vertical): "
                         f"the model has {lay.holds} hinge slider(s); run without the vertical component")  # fmt: skip
    model = stepper.model
    dt = stepper.dt
    qx = model.x.n_friction
    kx = ky = None
    if pendulum_stiffness is not None:
        k = np.asarray(pendulum_stiffness, dtype=float).reshape(-1) if np.size(pendulum_stiffness) else None
        if k is None or k.size != model.n_friction:
            raise ValueError(f"pendulum_stiffness must have one value per friction element ({model.n_friction}: "
                             f"x first, then y), got {np.size(pendulum_stiffness)}")  # fmt: skip
        kx, ky = k[:qx], k[qx:]
    sx, sy = schedules(model.x, av, dt, kx), schedules(model.y, av, dt, ky)
    both = {k: np.ascontiguousarray(np.hstack([getattr(sx, k), getattr(sy, k)])[1:])
            for k in ("normal_force", "mu_max", "mu_min", "kappa")}  # fmt: skip
    rec = lay.record
    n, q = lay.n, lay.q
    U = np.ascontiguousarray(rec.Cv @ rec.B1[:, :n].T)  # column displacements per unit column force
    m = ag.shape[0] - 1
    if m > stepper.Z.shape[0]:
        stepper._alloc(m)
    H = np.zeros((m, q))
    h_prev = np.zeros(q)  # at rest: u = 0, so h = -kappa u = 0
    scratch = (np.zeros((q, q)), np.zeros((q, q)), np.zeros((q, q)), np.zeros(q), np.zeros(q), np.zeros(q))
    r = run_vertical_2d(lay.plain, U, stepper._z, stepper._f, h_prev, stepper._w, stepper._status, stepper._v,
                        stepper._lam, np.ascontiguousarray(ag[1:]), cap, both["normal_force"], both["mu_max"],
                        both["mu_min"], both["kappa"], plain(stepper._hist), H, plain(stepper._work),
                        *scratch)  # fmt: skip
    if r != 0.0:
        raise ValueError("the state is not finite or out of range on the vertical path: the ground acceleration "
                         "or the capacities are out of range")  # fmt: skip
    stepper.step_count += m
    out = []
    for s, cols in ((sx, slice(0, qx)), (sy, slice(qx, q))):
        Hd = np.vstack([np.zeros((1, cols.stop - cols.start)), H[:, cols]])
        out.append(VerticalRun(s.normal_force, s.mu_max, s.mu_min, s.kappa, Hd, s.uplift))
    return out[0], out[1]


__all__ = ["run_vertical"]
