"""The bidirectional step with time-varying normal loads (vertical shaking), one bridge.

``biaxial_kernel._steps2d`` with the changes of the 1-D ``vertical_kernel`` (whose doc derives
them), from the same inlined parts (``_predict``, ``_velocity_part``, ``_update``, ``_balance``):

1. Per-step schedules ``Wk, mumax, mumin`` (the normal load N = W (1 + a_gz / g), clipped at 0,
   and the law's coefficients at N / A) drive the capacities ``c N mu(|v|)``; a coupled bearing's
   circle has the radius of its longitudinal entry.
2. K keeps ``W/R``; the rest of the pendulum force, ``h = -kappa u`` on each bearing column with
   ``kappa = (N/W - 1) W/R`` (both columns of a bearing: the restoring force ``(N/R) u`` is a
   vector along the bearing's displacement vector), is linear within the step and solved with the
   friction: ``P = (I + kappa U)^-1``, ``D' = D P``, ``v_hat' = v_hat - D' kappa u_hat``; the
   column forces are ``f + h = P (f - kappa u_hat)``.
3. ``D'`` changes every step: no all-stuck fast path (``solve_cone`` pivots and assumes no
   symmetry; ``kappa U`` is a tiny perturbation of the positive definite ``D``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .biaxial_kernel import STATE_LIMIT, History2D, StepModel2D, Work2D, _balance, _predict, _update, _velocity_part
from .vertical_kernel import _invert


@njit(cache=True, _nrt=False)
def run_vertical_2d(mdl, U, z, f_prev, h_prev, w_prev, status, v, lam, w, cap_mult, Wk, mumax, mumin, kap, hist, H,
                    work, Mw, P, Dp, uhat, tv, fc):  # fmt: skip
    """Advance one bridge ``w.shape[0]`` steps with the schedules ``Wk, mumax, mumin, kap``
    ``(m, q)`` (see the module doc); ``U = Cu B1`` ``(q, q)``; ``h_prev`` the pendulum part of the
    column forces (updated, with the state); ``H`` ``(m, q)`` receives it per step. Scratch:
    ``Mw, P, Dp`` ``(q, q)``, ``uhat, tv, fc`` ``(q,)``. Returns 0.0, or NaN if the state is out of
    range at the end."""
    m = StepModel2D(*mdl)
    h = History2D(*hist)
    wk = Work2D(*work)
    D, rate, partner = m.D, m.rate, m.partner
    f, vhat, cap, zhat = wk.f, wk.vhat, wk.cap, wk.zhat
    N = z.size
    q = f_prev.size
    n = N // 2
    wx0 = w_prev[0]
    wy0 = w_prev[1]
    for k in range(w.shape[0]):
        wx = w[k, 0]
        wy = w[k, 1]
        kp = kap[k]
        for i in range(q):
            fc[i] = f_prev[i] + h_prev[i]  # the column forces at the step start
        _predict(m, z, fc, wx0, wy0, wx, wy, zhat)
        _velocity_part(m, zhat, n, vhat)
        _velocity_part(m, zhat, 0, uhat)
        for i in range(q):  # P = (I + kappa U)^-1
            for j in range(q):
                Mw[i, j] = (1.0 if i == j else 0.0) + kp[i] * U[i, j]
        _invert(Mw, P, q)
        for i in range(q):
            for j in range(q):
                s = 0.0
                for a in range(q):
                    s += D[i, a] * P[a, j]
                Dp[i, j] = s
        for i in range(q):
            tv[i] = kp[i] * uhat[i]
        for i in range(q):
            s = 0.0
            for j in range(q):
                s += Dp[i, j] * tv[j]
            vhat[i] -= s
        wk.cm[0] = -1  # D' changes every step: no stuck-set cache
        n_it = _balance(Dp, cap_mult[k], Wk[k], mumax[k], mumin[k], rate, partner, status, vhat, f_prev, f, v, lam, cap,
                        wk)  # fmt: skip
        for i in range(q):  # the column forces f + h = P (f - kappa u_hat)
            s = 0.0
            for j in range(q):
                s += P[i, j] * (f[j] - tv[j])
            fc[i] = s
        _update(m, zhat, fc, z)
        for i in range(N):
            h.Z[k, i] = z[i]
        for i in range(q):
            f_prev[i] = f[i]
            h_prev[i] = fc[i] - f[i]
            h.F[k, i] = f[i]
            H[k, i] = h_prev[i]
            h.S[k, i] = status[i]
            h.V[k, i] = v[i]
        h.iters[k] = n_it
        wx0 = wx
        wy0 = wy
    w_prev[0] = wx0
    w_prev[1] = wy0
    bad = 0.0
    for i in range(N):
        bad += 0.0 if abs(z[i]) < STATE_LIMIT else 1.0
    for i in range(q):
        bad += 0.0 if abs(f_prev[i]) + abs(h_prev[i]) < STATE_LIMIT else 1.0
    return 0.0 if bad == 0.0 else np.nan
