"""The stepping core of a model with hinge holds: ``kernel._steps_plain`` with the stuck hinge
sliders held (:mod:`fpb_env._compiled.hinge_hold` gives the equations).

Every entry point runs this loop for the hold flag ``layout.HELD`` (a ``StepModel`` with holds,
``Hx`` not empty: the exact method on a bridge with pier hinges; see ``kernel`` above
``run_steps``), so the loop of a bridge without hinges is today's, unchanged and as fast. The
differences from ``_steps_plain``, step by step:

1. The exact method only (a ``Stepper`` with ``method="paper"`` has no holds).
2. The fast path of a step that starts all stuck: ``[f; g] = K [z_hat - z; z_hat]`` with
   ``K = -Dx^-1 [[0, Cv], [Cu, 0]]`` (``sim.hold.hold_gain``; ``(q + h, 2n)``), accepted when
   every friction force is within its capacity, as ``_steps_plain``'s.
3. Otherwise the held sliders' displacement increments ``Cu (z_hat - z)`` join ``v_hat``, the
   sliders stuck at the step start are held (``cap[q + j] > 0``), ``hinge_hold.solve_box_hold``
   solves the step with ``Dx``, with the same Newton step on the velocity-dependent capacities,
   and a slider that broke away within the step is released and the step solved again.
4. ``z[k] = z_hat + B1 f + Bq g``; the holds ``g`` go to ``History.G``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .hinge_hold import solve_box_hold
from .layout import MODAL, STATE_LIMIT
from .shear_balance import MU_ITERS, MU_TOL

_hold_i = njit(inline="always")(solve_box_hold.py_func)


@njit(inline="always")
def _steps_held(mdl, z, f_prev, w_prev, status, v, w, cap_mult, hist, cache, work):  # pragma: no cover
    """``kernel._steps_plain`` with the hinge holds (see the module doc); the same arguments."""
    linear, A, a11, a12, a21, a22 = mdl.linear, mdl.A, mdl.a11, mdl.a12, mdl.a21, mdl.a22
    B0, B1, E0, E1, Cv, D, K = mdl.B0, mdl.B1, mdl.E0, mdl.E1, mdl.Cv, mdl.D, mdl.K
    W, mu_max, mu_min, rate = mdl.W, mdl.mu_max, mdl.mu_min, mdl.rate
    Hx, Bq, Cu, Dx = mdl.Hx, mdl.Bq, mdl.Cu, mdl.Dx
    f, vhat, cap, zhat, mask, rhs, sol = work.f, work.vhat, work.cap, work.zhat, work.mask, work.rhs, work.sol
    lu, piv, cache_mask, cache_m = cache.lu, cache.piv, cache.mask, cache.m
    Z, F, S, V, iters, G = hist.Z, hist.F, hist.S, hist.V, hist.iters, hist.G
    N = z.size
    q = W.size
    n = N // 2
    nh = Hx.size
    qx = q + nh
    fast = K.shape[0] == qx
    for k in range(w.size):
        wk = w[k]
        c = cap_mult[k]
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
        for j in range(q):  # B0 and B1 are stored transposed: contiguous inner loops
            fj = f_prev[j]
            for i in range(N):
                zhat[i] += B0[j, i] * fj
        n_it = 0
        stuck = fast
        for i in range(q if stuck else 0):
            stuck = status[i] == 0
            if not stuck:
                break
        if stuck:  # all stuck and held before: try all stuck now
            for i in range(qx):
                s = 0.0
                for r in range(n):
                    s += K[i, r] * (zhat[r] - z[r]) + K[i, n + r] * zhat[n + r]
                f[i] = s
                if i < q:
                    cap_i = c[i] * W[i] * mu_min[i]
                    if not (cap_i > 0.0 and abs(s) <= cap_i * (1.0 + 1e-12)):  # as solve_box
                        stuck = False
                        break
            if stuck:
                for i in range(q):
                    v[i] = 0.0
                n_it = 1
        if not stuck:
            for i in range(q):  # Cv holds only the velocity columns (v = B' q_dot)
                s = 0.0
                for j in range(n):
                    s += Cv[i, j] * zhat[n + j]
                vhat[i] = s
            for j in range(nh):  # the held sliders' displacement over the step; held if stuck before
                s = 0.0
                for r in range(n):
                    s += Cu[j, r] * (zhat[r] - z[r])
                vhat[q + j] = s
                cap[q + j] = 1.0 if status[Hx[j]] == 0 else 0.0
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
                    cap[i] = c[i] * W[i] * mu_min[i]  # mu(0): no exp for a stuck element
                else:
                    cap[i] = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * np.exp(-rate[i] * abs(v[i])))
            for _rep in range(nh + 1):
                for _ in range(MU_ITERS):
                    n_it += _hold_i(q, vhat, Dx, cap, status, f, v, lu, piv, cache_mask, cache_m, mask, rhs,
                                    sol) + 1  # fmt: skip
                    change = 0.0
                    for i in range(q):  # kernel._steps_plain's Newton step on cap - c W mu(|v(cap)|)
                        if status[i] != 0 and rate[i] > 0.0 and mu_max[i] != mu_min[i]:
                            e = np.exp(-rate[i] * abs(v[i]))
                            g = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * e)
                            rho = c[i] * W[i] * (mu_max[i] - mu_min[i]) * rate[i] * e * max(D[i, i], 0.0)
                            cnew = (g + rho * cap[i]) / (1.0 + rho)
                            change = max(change, abs(cnew - cap[i]) / max(cap[i], 1e-300))
                            cap[i] = cnew
                        elif status[i] == 0:
                            cap[i] = c[i] * W[i] * mu_min[i]
                    if change <= MU_TOL:
                        break
                released = False
                for j in range(nh):  # a held slider that broke away within the step: not held
                    if cap[q + j] > 0.0 and status[Hx[j]] != 0:
                        cap[q + j] = 0.0
                        released = True
                if not released:
                    break
        for i in range(N):
            z[i] = zhat[i]
        for j in range(q):
            fj = f[j]
            for i in range(N):
                z[i] += B1[j, i] * fj
        for j in range(nh):
            gj = f[q + j]
            for i in range(N):
                z[i] += Bq[j, i] * gj
            G[k, j] = gj
        for i in range(N):
            Z[k, i] = z[i]
        for i in range(q):
            f_prev[i] = f[i]
            F[k, i] = f[i]
            S[k, i] = status[i]
            V[k, i] = v[i]
        iters[k] = n_it
        w_prev = wk
    bad = 0.0  # as _steps_plain: one test per call
    for i in range(N):
        bad += 0.0 if abs(z[i]) < STATE_LIMIT else 1.0
    for i in range(q):
        bad += 0.0 if abs(f_prev[i]) < STATE_LIMIT else 1.0
    return w_prev if bad == 0.0 else np.nan
