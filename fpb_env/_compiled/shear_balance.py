"""The shear-balance stick/slip solution at a constant step (the paper's eqs. 16-21, Steps 1-7).

This is the only place stick/slip logic lives; bearings and abutment devices go through it alike.

At step k the friction forces ``f[k]`` [N] are unknown. From eq. 15 the sliding velocities at t_k
are linear in them: ``v = v_hat + D f`` with ``v_hat = Cv (A z + B0 f[k-1] + E0 ag[k-1] + E1 ag[k])``
and ``D = Cv B1`` (``Cv`` picks ``v = B^T q_dot``). Each element ``i`` must be either stuck
(``v_i = 0``, ``|f_i| <= cap_i``) or sliding (``f_i = -cap_i sign(v_i)``), the paper's eqs. 6-7
and 16, with ``cap_i = c_i mu_i(|v_i|) W_i`` (``c_i`` the capacity multiplier of the step).

``method="exact"`` (code 0) solves this complementarity problem directly. ``D`` is symmetric
(the velocity impulse response of the self-adjoint structure is symmetric), and the conditions
are the optimality conditions of ``min 1/2 f'Df + v_hat'f`` over the box ``|f_i| <= cap_i``; an
active-set loop (stuck set solved by one small linear solve, violators moved between stuck and
sliding, block pivots first and least-index single pivots after ``BLOCK_PIVOTS`` rounds, which
is finite for a P-matrix) ends at the unique solution. The factorisation of ``D_SS`` is reused
while the stuck set is unchanged. With the velocity-dependent law ``mu(|v|)`` is iterated to
``MU_TOL`` (relative change of the capacities).

``method="paper"`` (code 1) follows Steps 1-7 literally: start from ``f[k-1]`` and
``f[k-1] + delta`` (delta = 1e-3 of the capacity), update every unfixed force by the secant of
eq. 19 until ``|v_i| < eps`` (Step 4), then fix the over-sheared forces at capacity with the sign
of their stick force (Step 6) and repeat the secant for the rest until no new force exceeds its
capacity. ``G_i(F)`` of eq. 17 is evaluated as ``v_hat + D F``, which is eq. 15 substituted
exactly. Choices the paper leaves open: a degenerate secant (zero change) falls back to the slope
``D_ii``; a fixed force is not released within the step (the next step starts again from all
stuck, Step 1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

EXACT, PAPER = 0, 1
BLOCK_PIVOTS = 8
MAX_PIVOTS = 200
MU_TOL = 1e-10
MU_ITERS = 50
SECANT_ITERS = 100


@njit(cache=True)
def _lu_factor(D, mask, lu, piv):
    """LU (partial pivoting) of D restricted to ``mask``, packed in lu[:m, :m]; returns m.
    ``piv[:m]`` receives the indices of the masked rows, ``piv[q:q + m]`` the row permutation
    (allocation-free: the vector env's kernel runs without reference counting)."""
    q = D.shape[0]
    m = 0
    for i in range(q):
        if mask[i]:
            piv[m] = i
            m += 1
    for a in range(m):
        for b in range(m):
            lu[a, b] = D[piv[a], piv[b]]
    for k in range(m):
        piv[q + k] = k
    for k in range(m):
        p = k
        big = abs(lu[k, k])
        for r in range(k + 1, m):
            if abs(lu[r, k]) > big:
                big = abs(lu[r, k])
                p = r
        if p != k:
            for c in range(m):
                t = lu[k, c]
                lu[k, c] = lu[p, c]
                lu[p, c] = t
            t2 = piv[q + k]
            piv[q + k] = piv[q + p]
            piv[q + p] = t2
        if lu[k, k] == 0.0:
            lu[k, k] = 1e-300
        for r in range(k + 1, m):
            lu[r, k] /= lu[k, k]
            for c in range(k + 1, m):
                lu[r, c] -= lu[r, k] * lu[k, c]
    return m


@njit(cache=True, inline="always")
def _lu_solve(lu, piv, m, q, rhs, y):
    """Solve with the packed LU; rhs and the solution y indexed 0..m-1."""
    for k in range(m):
        y[k] = rhs[piv[q + k]]
    for k in range(m):
        s = y[k]
        for c in range(k):
            s -= lu[k, c] * y[c]
        y[k] = s
    for k in range(m - 1, -1, -1):
        s = y[k]
        for c in range(k + 1, m):
            s -= lu[k, c] * y[c]
        y[k] = s / lu[k, k]


@njit(cache=True)
def solve_box(vhat, D, cap, status, f, v, lu, piv, cache_mask, cache_m, mask, rhs, sol):
    """Exact stick/slip forces for one step (see module doc). ``status``: 0 stuck, +1/-1 sliding
    with ``f = +cap`` / ``-cap``; it is the warm start and is updated. Returns the pivot count."""
    q = vhat.size
    scale = 1e-3
    for i in range(q):
        if abs(vhat[i]) > scale:
            scale = abs(vhat[i])
    eps_v = 1e-12 * scale
    for it in range(MAX_PIVOTS):
        m = 0
        for i in range(q):
            if cap[i] <= 0.0:
                status[i] = 1
            mask[i] = status[i] == 0
            if mask[i]:
                m += 1
            else:
                f[i] = status[i] * cap[i]
        if m > 0:
            same = cache_m[0] >= 0
            if same:
                for i in range(q):
                    if cache_mask[i] != mask[i]:
                        same = False
                        break
            if not same:
                cache_m[0] = _lu_factor(D, mask, lu, piv)
                for i in range(q):
                    cache_mask[i] = mask[i]
            for a in range(m):
                i = piv[a]
                s = -vhat[i]
                for j in range(q):
                    if not mask[j]:
                        s -= D[i, j] * f[j]
                rhs[a] = s
            # rhs is in the index order piv[0..m-1]; _lu_solve permutes it internally
            _lu_solve(lu, piv, m, q, rhs, sol)
            for a in range(m):
                f[piv[a]] = sol[a]
        for i in range(q):
            s = vhat[i]
            for j in range(q):
                s += D[i, j] * f[j]
            v[i] = s
        # violations
        n_bad = 0
        first = -1
        for i in range(q):
            bad = False
            if status[i] == 0:
                bad = abs(f[i]) > cap[i] * (1.0 + 1e-12)
            elif cap[i] > 0.0:
                bad = status[i] * v[i] > eps_v
            if bad:
                n_bad += 1
                if first < 0:
                    first = i
        if n_bad == 0:
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
            return it
        for i in range(q):
            if it >= BLOCK_PIVOTS and i != first:
                continue
            if status[i] == 0:
                if abs(f[i]) > cap[i] * (1.0 + 1e-12):
                    status[i] = 1 if f[i] > 0.0 else -1
            elif cap[i] > 0.0 and status[i] * v[i] > eps_v:
                status[i] = 0
    return MAX_PIVOTS


@njit(cache=True)
def _capacity(c, W, mu_max, mu_min, rate, v, out):
    for i in range(W.size):
        out[i] = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * np.exp(-rate[i] * abs(v[i])))


@njit(cache=True, _nrt=True)  # allocates, as _lu_factor
def _paper_step(vhat, D, c, W, mu_max, mu_min, rate, f_prev, f, v, status):
    """Steps 1-7 of the paper for one step; returns the number of secant iterations."""
    q = vhat.size
    cap = np.empty(q)
    zero = np.zeros(q)
    _capacity(c, W, mu_max, mu_min, rate, zero, cap)
    fixed = np.zeros(q, dtype=np.bool_)
    F0 = f_prev.copy()
    F1 = np.empty(q)
    G0 = np.empty(q)
    G1 = np.empty(q)
    total = 0
    for _outer in range(q + MU_ITERS):
        # Steps 1-5: secant (eq. 19) on the unfixed forces from F0 and a perturbed F1.
        for i in range(q):
            if fixed[i]:
                F0[i] = status[i] * cap[i]
                F1[i] = F0[i]
            else:
                F1[i] = F0[i] + 1e-3 * max(cap[i], 1.0)
        for i in range(q):
            s0 = vhat[i]
            s1 = vhat[i]
            for j in range(q):
                s0 += D[i, j] * F0[j]
                s1 += D[i, j] * F1[j]
            G0[i] = s0
            G1[i] = s1
        scale = 1e-3
        for i in range(q):
            scale = max(scale, abs(vhat[i]))
        for _it in range(SECANT_ITERS):
            total += 1
            done = True
            for i in range(q):
                if not fixed[i] and abs(G1[i]) > 1e-12 * scale:
                    done = False
            if done:
                break
            for i in range(q):
                if fixed[i]:
                    continue
                dG = G1[i] - G0[i]
                dF = F1[i] - F0[i]
                slope = dG / dF if dF != 0.0 and dG != 0.0 else D[i, i]
                F0[i] = F1[i]
                F1[i] = F1[i] - G1[i] / slope
            for i in range(q):
                G0[i] = G1[i]
                s = vhat[i]
                for j in range(q):
                    s += D[i, j] * F1[j]
                G1[i] = s
        # Step 6: over-sheared forces go to capacity with the sign of their stick force.
        new_fixed = False
        for i in range(q):
            if not fixed[i] and abs(F1[i]) > cap[i] * (1.0 + 1e-12):
                fixed[i] = True
                status[i] = 1 if F1[i] > 0.0 else -1
                new_fixed = True
        # Velocity-dependent capacity of the sliding forces, evaluated at their velocity.
        old = cap.copy()
        for i in range(q):
            v[i] = G1[i] if fixed[i] else 0.0
        _capacity(c, W, mu_max, mu_min, rate, v, cap)
        change = 0.0
        for i in range(q):
            if fixed[i]:
                change = max(change, abs(cap[i] - old[i]) / max(old[i], 1e-300))
        for i in range(q):
            F0[i] = F1[i]
        if not new_fixed and change <= MU_TOL:
            break
    for i in range(q):
        if fixed[i]:
            f[i] = status[i] * cap[i]
        else:
            f[i] = F1[i]
            status[i] = 0
    for i in range(q):
        s = vhat[i]
        for j in range(q):
            s += D[i, j] * f[j]
        v[i] = s if fixed[i] else 0.0
    return total
