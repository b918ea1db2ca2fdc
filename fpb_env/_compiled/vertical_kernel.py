"""The stepping core with time-varying normal loads (vertical ground shaking), one bridge.

A copy of ``kernel._steps_plain`` with three changes (the horizontal kernels stay untouched, so a run
without vertical input is bit-identical to before and as fast):

1. Per-step schedules: the normal load ``Wk[k, i]`` [N] and the friction coefficients
   ``mumax[k, i], mumin[k, i]`` of element i at the end of step k (the capacity is
   ``c N mu(|v|)``; ``N = 0`` while a bearing is uplifted: zero capacity).
2. The time-varying part of the pendulum force. K holds ``W/R``; the extra force on friction
   column j is ``h_j = -kappa_j u_j`` with ``kappa_j = (N_j / W_j - 1) W_j / R_j`` (``kap[k, j]``,
   0 for devices and hinges) and ``u = B' q`` the column's displacement. ``f + h`` is the total
   force on the column, linear within the step like the friction force (eq. 15's load
   assumption): ``z_hat = A z + B0 (f_prev + h_prev) + E0 ag_prev + E1 ag_k``; with
   ``u_hat = Cu z_hat`` and ``U = Cu B1`` (``Cu`` is ``Cv`` applied to the displacement half of
   the state: the same columns of B), the end-of-step ``h`` solves
   ``(I + kappa U) h = -kappa (u_hat + U f)``. Substituted into ``v = v_hat + D (f + h)``:
   ``v = v_hat' + D' f`` with ``D' = D (I + kappa U)^-1`` and ``v_hat' = v_hat - D' kappa u_hat``.
   Then ``z_k = z_hat + B1 (f + h)``.
3. ``D'`` changes every step, so the shear balance's LU cache is cleared every step and the
   all-stuck fast path (constant ``K = -D^-1 Cv``) is not used. ``D'`` is not symmetric, but
   ``kappa U ~ omega_p^2 dt^2 / 6`` (about 1e-5 on the paper's bridge at dt = 0.01 s) is a tiny
   perturbation of the P-matrix ``D``, which keeps the active-set solution unique; ``solve_box``
   uses partial pivoting and assumes no symmetry. The velocity-dependent capacities are updated
   by the same Newton step as ``kernel`` with the slope ``D'_ii`` and the step's coefficients.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .hinge_hold import solve_box_hold
from .kernel import STATE_LIMIT
from .layout import MODAL, History, SolverCache, SolverWork, StepModel
from .shear_balance import EXACT, MU_ITERS, MU_TOL, _paper_step, solve_box

_solve_box_i = njit(inline="always")(solve_box.py_func)
_hold_i = njit(inline="always")(solve_box_hold.py_func)


@njit(inline="always")
def _invert(M, Minv, q):  # pragma: no cover
    """``Minv = M^-1`` by Gauss-Jordan with partial pivoting (``M`` is overwritten; q is tiny)."""
    for i in range(q):
        for j in range(q):
            Minv[i, j] = 1.0 if i == j else 0.0
    for k in range(q):
        p = k
        big = abs(M[k, k])
        for r in range(k + 1, q):
            if abs(M[r, k]) > big:
                big = abs(M[r, k])
                p = r
        if p != k:
            for c in range(q):
                t = M[k, c]
                M[k, c] = M[p, c]
                M[p, c] = t
                t = Minv[k, c]
                Minv[k, c] = Minv[p, c]
                Minv[p, c] = t
        d = M[k, k]
        for c in range(q):
            M[k, c] /= d
            Minv[k, c] /= d
        for r in range(q):
            if r != k and M[r, k] != 0.0:
                s = M[r, k]
                for c in range(q):
                    M[r, c] -= s * M[k, c]
                    Minv[r, c] -= s * Minv[k, c]


@njit(cache=True, _nrt=False)
def run_vertical_steps(model, U, z, f_prev, h_prev, w_prev, status, v, w, cap_mult, Wk, mumax, mumin, kap,
                       history, H, solver_cache, solver_work, Mw, Minv, Dp, uhat, tv):  # fmt: skip
    """Advance one bridge ``w.size`` steps with time-varying normal loads (see the module doc).

    ``model`` is the ``StepModel`` (its constant ``W``, ``mu_max``, ``mu_min`` and ``K`` are not
    used), ``U`` the ``(q, q)`` matrix ``Cu B1``; ``z, f_prev, h_prev, status, v`` the state
    (updated in place); ``w[k]`` ag and ``cap_mult[k]`` the multipliers at the end of step k;
    ``Wk, mumax, mumin, kap`` the ``(w.size, q)`` schedules; the ``History`` ``history`` and
    ``H`` (``(w.size, q)``, the extra pendulum forces h [N]) receive the results; ``solver_cache``
    and ``solver_work`` as in ``kernel.run_steps``; ``Mw, Minv, Dp`` ``(q, q)`` and ``uhat, tv`` ``(q,)``
    scratch (the records as plain tuples). Returns the last ag, or NaN if the state is out of range at the end.
    """
    mdl = StepModel(*model)
    hist = History(*history)
    cache = SolverCache(*solver_cache)
    work = SolverWork(*solver_work)
    linear, A, a11, a12, a21, a22 = mdl.linear, mdl.A, mdl.a11, mdl.a12, mdl.a21, mdl.a22
    B0, B1, E0, E1, Cv = mdl.B0, mdl.B1, mdl.E0, mdl.E1, mdl.Cv
    Hx, Bq, Cu, Dx = mdl.Hx, mdl.Bq, mdl.Cu, mdl.Dx
    rate, method = mdl.rate, mdl.method
    f, vhat, cap, zhat, mask, rhs, sol = work.f, work.vhat, work.cap, work.zhat, work.mask, work.rhs, work.sol
    lu, piv, cache_mask, cache_m = cache.lu, cache.piv, cache.mask, cache.m
    Z, F, S, V, iters, G = hist.Z, hist.F, hist.S, hist.V, hist.iters, hist.G
    N = z.size
    q = f_prev.size
    n = N // 2
    nh = Hx.size  # hinge holds (hinge_hold): unknowns [f; g], Y = Dx[:, :q], Yq = Dx[:, q:]
    qx = q + nh
    for k in range(w.size):
        wk = w[k]
        c = cap_mult[k]
        Wn = Wk[k]
        mx = mumax[k]
        mn = mumin[k]
        kp = kap[k]
        if linear == MODAL:
            for i in range(n):
                zhat[i] = a11[i] * z[i] + a12[i] * z[n + i]
                zhat[n + i] = a21[i] * z[i] + a22[i] * z[n + i]
        else:
            for i in range(N):
                s = 0.0
                for j in range(N):
                    s += A[i, j] * z[j]
                zhat[i] = s
        for i in range(N):
            zhat[i] += E0[i] * w_prev + E1[i] * wk
        for j in range(q):  # the total column force of the step start: friction + pendulum part
            fj = f_prev[j] + h_prev[j]
            for i in range(N):
                zhat[i] += B0[j, i] * fj
        for i in range(q):  # v_hat from the velocity half, u_hat from the displacement half
            s = 0.0
            s2 = 0.0
            for j in range(n):
                s += Cv[i, j] * zhat[n + j]
                s2 += Cv[i, j] * zhat[j]
            vhat[i] = s
            uhat[i] = s2
        for j in range(nh):  # the held sliders' displacement over the step (hinge_hold)
            s = 0.0
            for r in range(n):
                s += Cu[j, r] * (zhat[r] - z[r])
            vhat[q + j] = s
            cap[q + j] = 1.0 if status[Hx[j]] == 0 else 0.0
        for i in range(q):  # M = I + kappa U, D' = D M^-1, v_hat' = v_hat - D' kappa u_hat
            for j in range(q):
                Mw[i, j] = (1.0 if i == j else 0.0) + kp[i] * U[i, j]
        _invert(Mw, Minv, q)
        for i in range(qx):  # with holds, D' = [Y M^-1, Yq - Y M^-1 kappa Uq] (Y = [D; P])
            for j in range(q):
                s = 0.0
                for m in range(q):
                    s += Dx[i, m] * Minv[m, j]  # Dx is D without holds (layout.step_model)
                Dp[i, j] = s
        for i in range(qx):
            for j in range(nh):
                s = Dx[i, q + j]
                for m in range(q):
                    s -= Dp[i, m] * kp[m] * U[m, q + j]
                Dp[i, q + j] = s
        for i in range(q):
            tv[i] = kp[i] * uhat[i]
        for i in range(qx):
            s = 0.0
            for j in range(q):
                s += Dp[i, j] * tv[j]
            vhat[i] -= s
        cache_m[0] = -1  # D' is new: no factorisation of the last step applies
        n_it = 0
        if method == EXACT:
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
                    cap[i] = c[i] * Wn[i] * mn[i]
                else:
                    cap[i] = c[i] * Wn[i] * (mx[i] - (mx[i] - mn[i]) * np.exp(-rate[i] * abs(v[i])))
            for _rep in range(nh + 1):
                for _ in range(MU_ITERS):
                    if nh == 0:
                        n_it += _solve_box_i(vhat, Dp, cap, status, f, v, lu, piv, cache_mask, cache_m, mask,
                                             rhs, sol) + 1  # fmt: skip
                    else:
                        n_it += _hold_i(q, vhat, Dp, cap, status, f, v, lu, piv, cache_mask, cache_m, mask,
                                        rhs, sol) + 1  # fmt: skip
                    change = 0.0
                    for i in range(q):
                        if status[i] != 0 and rate[i] > 0.0 and mx[i] != mn[i]:
                            # kernel._steps_plain' Newton step on cap - c N mu(|v(cap)|), slope D'_ii
                            e = np.exp(-rate[i] * abs(v[i]))
                            g = c[i] * Wn[i] * (mx[i] - (mx[i] - mn[i]) * e)
                            rho = c[i] * Wn[i] * (mx[i] - mn[i]) * rate[i] * e * max(Dp[i, i], 0.0)
                            cnew = (g + rho * cap[i]) / (1.0 + rho)
                            change = max(change, abs(cnew - cap[i]) / max(cap[i], 1e-300))
                            cap[i] = cnew
                        elif status[i] == 0:
                            cap[i] = c[i] * Wn[i] * mn[i]
                    if change <= MU_TOL:
                        break
                released = False
                for j in range(nh):  # a held slider that broke away within the step: not held
                    if cap[q + j] > 0.0 and status[Hx[j]] != 0:
                        cap[q + j] = 0.0
                        released = True
                if not released:
                    break
        else:
            n_it = _paper_step(vhat, Dp, c, Wn, mx, mn, rate, f_prev, f, v, status)
        for i in range(q):  # r = kappa (u_hat + U f + Uq g); h = -M^-1 r
            s = uhat[i]
            for j in range(q):
                s += U[i, j] * f[j]
            for j in range(nh if method == EXACT else 0):
                s += U[i, q + j] * f[q + j]
            tv[i] = kp[i] * s
        for i in range(q):
            s = 0.0
            for j in range(q):
                s -= Minv[i, j] * tv[j]
            h_prev[i] = s
        for i in range(N):
            z[i] = zhat[i]
        for j in range(q):
            fj = f[j] + h_prev[j]
            for i in range(N):
                z[i] += B1[j, i] * fj
        for j in range(nh if method == EXACT else 0):
            gj = f[q + j]
            for i in range(N):
                z[i] += Bq[j, i] * gj
            G[k, j] = gj
        for i in range(N):
            Z[k, i] = z[i]
        for i in range(q):
            f_prev[i] = f[i]
            F[k, i] = f[i]
            H[k, i] = h_prev[i]
            S[k, i] = status[i]
            V[k, i] = v[i]
        iters[k] = n_it
        w_prev = wk
    bad = 0.0
    for i in range(N):
        bad += 0.0 if abs(z[i]) < STATE_LIMIT else 1.0
    for i in range(q):
        bad += 0.0 if abs(f_prev[i]) < STATE_LIMIT and abs(h_prev[i]) < STATE_LIMIT else 1.0
    return w_prev if bad == 0.0 else np.nan
