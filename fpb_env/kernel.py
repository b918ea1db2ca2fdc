"""Compiled stepping loops over eq. 15 with the shear balance: one bridge, or N at once.

State ordering: ``z = [q; q_dot]`` (``linear="full"``) or modal ``z = [eta; eta_dot]`` with
``q = Phi eta`` (``linear="modal"``). With classical damping (``Phi' C Phi`` diagonal: stiffness-
proportional, Rayleigh or modal damping) the modal form is exact and ``A = exp(A* dt)`` is
2x2-block diagonal, so the linear part costs O(n) per step instead of O(n^2); its four diagonals
``a11, a12, a21, a22`` are passed instead of the full matrix.

One step: ``z_hat = A z + B0 f[k-1] + E0 ag[k-1] + E1 ag[k]``; ``v_hat = Cv z_hat``; the shear
balance gives ``f[k]`` from ``v = v_hat + D f``; ``z[k] = z_hat + B1 f[k]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .shear_balance import EXACT, MU_ITERS, MU_TOL, _capacity, _paper_step, solve_box

FULL, MODAL = 0, 1


# solve_box and _capacity inlined into the core (the same source)
_solve_box_i = njit(inline="always")(solve_box.py_func)
_capacity_i = njit(inline="always")(_capacity.py_func)


@njit(inline="always")
def _steps(mats, z, f_prev, w_prev, status, v, w, cap_mult, Z, F, S, V, iters, lu, piv,
           cache_mask, cache_m, work):  # fmt: skip  # pragma: no cover
    """The stepping core (see the module doc): ``w.size`` steps of one bridge with the model
    ``mats`` and the work arrays ``work = (f, vhat, cap, zhat, mask, rhs, sol)``; inlined into
    ``run_steps``, ``run_batch`` and the vector env's kernel, so all share these operations."""
    linear, A, a11, a12, a21, a22, B0, B1, E0, E1, Cv, D, W, mu_max, mu_min, rate, method = mats
    f, vhat, cap, zhat, mask, rhs, sol = work
    N = z.size
    q = W.size
    n = N // 2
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
            s = zhat[i] + E0[i] * w_prev + E1[i] * wk
            for j in range(q):
                s += B0[i, j] * f_prev[j]
            zhat[i] = s
        for i in range(q):
            s = 0.0
            for j in range(N):
                s += Cv[i, j] * zhat[j]
            vhat[i] = s
        n_it = 0
        if method == EXACT:
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
            _capacity_i(c, W, mu_max, mu_min, rate, v, cap)
            for _ in range(MU_ITERS):
                n_it += _solve_box_i(vhat, D, cap, status, f, v, lu, piv, cache_mask, cache_m, mask, rhs,
                                  sol) + 1  # fmt: skip
                change = 0.0
                for i in range(q):
                    if status[i] != 0 and rate[i] > 0.0 and mu_max[i] != mu_min[i]:
                        cnew = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i])
                                              * np.exp(-rate[i] * abs(v[i])))  # fmt: skip
                        change = max(change, abs(cnew - cap[i]) / max(cap[i], 1e-300))
                        cap[i] = cnew
                    elif status[i] == 0:
                        cap[i] = c[i] * W[i] * mu_min[i]
                if change <= MU_TOL:
                    break
        else:
            n_it = _paper_step(vhat, D, c, W, mu_max, mu_min, rate, f_prev, f, v, status)
        for i in range(N):
            s = zhat[i]
            for j in range(q):
                s += B1[i, j] * f[j]
            z[i] = s
            Z[k, i] = s
        for i in range(q):
            f_prev[i] = f[i]
            F[k, i] = f[i]
            S[k, i] = status[i]
            V[k, i] = v[i]
        iters[k] = n_it
        w_prev = wk
    return w_prev

@njit(cache=True)
def run_steps(linear, A, a11, a12, a21, a22, B0, B1, E0, E1, Cv, D, W, mu_max, mu_min, rate, method,
              z, f_prev, w_prev, status, v, w, cap_mult, Z, F, S, V, iters, lu, piv, cache_mask, cache_m):
    """Advance one bridge ``w.size`` steps from ``z`` (updated in place with ``f_prev``,
    ``status`` and the sliding velocities ``v``).

    ``w[k]`` is ag at the end of step k, ``cap_mult[k]`` the multipliers; the rows of ``Z, F, S,
    V, iters`` receive the state, forces, status, sliding velocities and solver counts. Returns
    the last ag (the next call's ``w_prev``).
    """
    q = W.size
    N = z.size
    work = (np.empty(q), np.empty(q), np.empty(q), np.empty(N), np.empty(q, dtype=np.bool_),
            np.empty(q), np.empty(q))  # fmt: skip
    mats = (linear, A, a11, a12, a21, a22, B0, B1, E0, E1, Cv, D, W, mu_max, mu_min, rate, method)
    return _steps(mats, z, f_prev, w_prev, status, v, w, cap_mult, Z, F, S, V, iters, lu, piv,
                  cache_mask, cache_m, work)


@njit(cache=True, parallel=True)
def run_batch(linear, A, a11, a12, a21, a22, B0, B1, E0, E1, Cv, D, W, mu_max, mu_min, rate, method,
              z, f_prev, w_prev, status, v, w, cap_mult, iters, lu, piv, cache_mask, cache_m):
    """Advance N bridges of one model ``w.shape[1]`` steps each, in parallel over bridges.

    Per bridge b: state ``z[b]``, ``f_prev[b]``, ``w_prev[b]``, ``status[b]``, ``v[b]`` (updated in
    place), ag ``w[b, k]``, multipliers ``cap_mult[b, k]``; ``iters[b]`` sums the solver counts.
    Only the final state is kept (the caller reads its outputs from ``z``, ``f_prev``).
    """
    nb = z.shape[0]
    q = W.size
    N = z.shape[1]
    m = w.shape[1]
    for b in prange(nb):
        Z = np.empty((m, N))
        F = np.empty((m, q))
        S = np.empty((m, q), dtype=np.int8)
        V = np.empty((m, q))
        it = np.empty(m, dtype=np.int32)
        w_prev[b] = run_steps(linear, A, a11, a12, a21, a22, B0, B1, E0, E1, Cv, D, W, mu_max,
                              mu_min, rate, method, z[b], f_prev[b], w_prev[b], status[b], v[b],
                              w[b], cap_mult[b], Z, F, S, V, it, lu[b], piv[b], cache_mask[b],
                              cache_m[b])
        iters[b] += it.sum()
