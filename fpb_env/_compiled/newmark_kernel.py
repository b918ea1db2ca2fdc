"""Compiled core of the regularised Newmark baseline (:mod:`fpb_env.sim.newmark`): the friction
regularisations, the Newton residual and the time loop. Units SI; see the baseline's module doc."""

from __future__ import annotations

import numpy as np
from numba import njit

ELASTOPLASTIC, TANH = 0, 1
REGULARISATIONS = {"elastoplastic": ELASTOPLASTIC, "tanh": TANH}


@njit(cache=True)
def _friction(mode, s, v, s_n, f_n, W, mu_max, mu_min, rate, k0, v_eps, f, dfds, dfdv):
    """Regularised friction forces ``f`` and their derivatives by slip ``s`` and velocity ``v``."""
    for j in range(W.size):
        dmu = (mu_max[j] - mu_min[j]) * np.exp(-rate[j] * abs(v[j]))
        cap = W[j] * (mu_max[j] - dmu)
        dcap = W[j] * rate[j] * dmu * np.sign(v[j])  # d cap / d v
        if mode == ELASTOPLASTIC:
            f_tr = f_n[j] - k0[j] * (s[j] - s_n[j])
            if abs(f_tr) <= cap:  # elastic
                f[j] = f_tr
                dfds[j] = -k0[j]
                dfdv[j] = 0.0
            else:  # plastic: return to the yield surface
                sg = np.sign(f_tr)
                f[j] = sg * cap
                dfds[j] = 0.0
                dfdv[j] = sg * dcap
        else:
            th = np.tanh(v[j] / v_eps)
            f[j] = -cap * th
            dfds[j] = 0.0
            dfdv[j] = -dcap * th - cap * (1.0 - th * th) / v_eps


@njit(cache=True)
def _matvec(A, x, out):
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        out[i] = acc


@njit(cache=True)
def _solve(A, b, x):
    """``x = A^-1 b`` by Gaussian elimination with partial pivoting (``A``, ``b`` overwritten).

    A plain loop: small systems, and much quicker to compile than ``np.linalg.solve``."""
    n = b.size
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            fac = A[r, c] / A[c, c]
            if fac != 0.0:
                for j in range(c, n):
                    A[r, j] -= fac * A[c, j]
                b[r] -= fac * b[c]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]


@njit(cache=True)
def _residual(u, ag, state, mats, law, mode, a0, a1, v_eps, work, R):
    """Newmark velocity and acceleration of the trial ``u`` and the residual ``R`` of eq. 8,
    ``E ag + B f - M q'' - C q' - K q``; returns ``|R|``. The friction forces and their
    derivatives are left in ``work``."""
    u_n, qd_n, qdd_n, f_n, s_n = state
    M, C, K, B, BT, E = mats
    W, mu_max, mu_min, rate, k0 = law
    qd, qdd, s, v, f, dfds, dfdv, tmp = work
    n = u.size
    for i in range(n):
        du = u[i] - u_n[i]
        qd[i] = a1 * du - qd_n[i]
        qdd[i] = a0 * du - 2.0 * a1 * qd_n[i] - qdd_n[i]
    _matvec(BT, u, s)
    _matvec(BT, qd, v)
    _friction(mode, s, v, s_n, f_n, W, mu_max, mu_min, rate, k0, v_eps, f, dfds, dfdv)
    _matvec(B, f, R)
    for i in range(n):
        R[i] += E[i] * ag
    for A, x in ((M, qdd), (C, qd), (K, u)):
        _matvec(A, x, tmp)
        for i in range(n):
            R[i] -= tmp[i]
    return np.sqrt(np.sum(R * R))


@njit(cache=True)
def _run(mats, law, mode, ag, dt, v_eps, tol, f_ref, max_iter, qdd0, Q, QD, F, iters, converged):
    """Average-acceleration Newmark with Newton (and backtracking on |R|) in every step.

    Converged when the last Newton correction is below ``tol`` max(|q|, 1 mm) or the residual
    below ``tol f_ref``."""
    M, C, K, B, BT, E = mats
    n, q = M.shape[0], B.shape[1]
    a0 = 4.0 / (dt * dt)
    a1 = 2.0 / dt
    K_lin = a0 * M + a1 * C + K
    u_n, qd_n, qdd_n = Q[0].copy(), QD[0].copy(), qdd0.copy()
    f_n, s_n = np.zeros(q), np.empty(q)
    _matvec(BT, u_n, s_n)
    state = (u_n, qd_n, qdd_n, f_n, s_n)
    work = (np.empty(n), np.empty(n), np.empty(q), np.empty(q), np.empty(q), np.empty(q),
            np.empty(q), np.empty(n))  # fmt: skip
    qd, qdd, s, v, f, dfds, dfdv, _ = work
    u, u_try, R, R_try = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    du, rhs, J = np.empty(n), np.empty(n), np.empty((n, n))
    for k in range(ag.size - 1):
        w = ag[k + 1]
        u[:] = u_n
        r_norm = _residual(u, w, state, mats, law, mode, a0, a1, v_eps, work, R)
        it = 0
        ok = False
        while it < max_iter:
            it += 1
            # tangent: K_lin - B diag(df/ds + a1 df/dv) B^T
            for i in range(n):
                for j in range(n):
                    acc = K_lin[i, j]
                    for e in range(q):
                        acc -= B[i, e] * (dfds[e] + a1 * dfdv[e]) * B[j, e]
                    J[i, j] = acc
            rhs[:] = R
            _solve(J, rhs, du)
            lam = 1.0
            for _ in range(30):  # backtracking: the first step length that lowers |R|
                for i in range(n):
                    u_try[i] = u[i] + lam * du[i]
                rn = _residual(u_try, w, state, mats, law, mode, a0, a1, v_eps, work, R_try)
                if rn < r_norm or lam < 1e-6:
                    break
                lam *= 0.5
            u[:] = u_try
            R[:] = R_try
            r_norm = rn
            step = lam * np.max(np.abs(du))
            if step <= tol * max(np.max(np.abs(u)), 1e-3) or r_norm <= tol * f_ref:
                ok = True
                break
        # commit: qd, qdd, s, f are those of the accepted u
        u_n[:] = u
        qd_n[:] = qd
        qdd_n[:] = qdd
        f_n[:] = f
        s_n[:] = s
        Q[k + 1] = u
        QD[k + 1] = qd
        F[k + 1] = f
        iters[k + 1] = it
        converged[k + 1] = ok
