"""The shear balance of the bidirectional model: box elements and coupled (circular) pairs.

The 2-D counterpart of ``shear_balance.solve_box`` (which it leaves untouched). At step k the
forces ``f`` [N] are unknown and the sliding velocities are linear in them, ``v = v_hat + D f``
(``D`` positive definite, block diagonal over the two directions). Two kinds of element:

* a **scalar** element i (an abutment device, or a bearing axis of the uncoupled model):
  stuck (``v_i = 0``, ``|f_i| <= cap_i``) or sliding (``f_i = -cap_i sign(v_i)``), as in 1-D;
* a **pair** p = (i, j) (a friction pendulum bearing: its longitudinal and transverse columns,
  ``partner[i] = j``, ``partner[j] = i``, i < j), whose friction is a vector bounded by a circle:
  stuck (``v_p = 0``, ``|f_p| <= cap_p``) or sliding with the force against the sliding velocity,
  ``f_p = -cap_p v_p / |v_p|`` (Mosqueda, Whittaker & Fenves 2004; the yield surface of OpenSees'
  ``singleFPBearing``).

These are the optimality conditions of the convex problem ``min 1/2 f'Df + v_hat'f`` over the
boxes and the discs (a second-order-cone program), whose solution is unique. The solution here
is an active-set loop as in 1-D. With a guessed stuck set S (the rest R: sliding scalars at
``+-cap``, sliding pairs on their circles) the stuck forces are eliminated,

    f_S = -D_SS^-1 (v_hat_S + D_SR f_R),   v_R = w_R + Sc f_R,
    w_R = v_hat_R - D_RS D_SS^-1 v_hat_S,  Sc = D_RR - D_RS D_SS^-1 D_SR (the Schur complement),

with the LU of ``D_SS`` and ``Sc`` cached while the stuck set holds (across steps too: the 1-D
cache idea; ``cm[0] = -1`` invalidates it, as a caller whose ``D`` changes must). Each sliding
pair p then has one unknown, the angle ``phi_p`` of its force ``f_p = cap_p u_p``,
``u_p = (cos phi_p, sin phi_p)``, and the residual ``t_p . v_p`` (``t_p`` the unit tangent): the
velocity along the circle must vanish. Newton's method on the |L| angles (|L| <= the number of
bearings) with the Jacobian ``cap_q t_p' Sc_pq t_q + delta_pq max(-u_p . v_p, 0)``, the gradient
and (clipped) Hessian of the energy on the circles, positive definite, so each step descends;
quadratic from the previous step's direction. A step of exactly zero leaves ``u_p`` exactly as it
was, so a model with no transverse motion keeps its forces on the x axis and reproduces the 1-D
solution to round-off. Then the violators move as in 1-D: a stuck element whose force leaves its
box or disc slides, a sliding scalar whose velocity has turned sticks, a sliding pair whose
velocity runs along its force (``u_p . v_p > 0``: the friction would push) sticks. Units SI.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .shear_balance import _lu_factor, _lu_solve

MAX_PIVOTS = 200
BLOCK_PIVOTS = 8
NEWTON_ITERS = 40
NEWTON_TOL = 1e-13  # tangential velocity, relative to the step's velocity scale
MAX_TURN = 1.0  # [rad] the largest Newton step of an angle (a trust region far from the root)
DONE_TURN = 1e-9  # [rad] a Newton step this small ends the iteration (quadratic: the next is ~1e-18)


@njit(cache=True, inline="always")
def _dense_solve(J, m, r, x):  # pragma: no cover
    """Solve ``J[:m, :m] x = r`` by Gaussian elimination with partial pivoting (J and r are
    overwritten; m is tiny: the sliding bearings)."""
    for k in range(m):
        p = k
        big = abs(J[k, k])
        for a in range(k + 1, m):
            if abs(J[a, k]) > big:
                big = abs(J[a, k])
                p = a
        if p != k:
            for c in range(m):
                t = J[k, c]
                J[k, c] = J[p, c]
                J[p, c] = t
            t = r[k]
            r[k] = r[p]
            r[p] = t
        if J[k, k] == 0.0:
            J[k, k] = 1e-300
        for a in range(k + 1, m):
            g = J[a, k] / J[k, k]
            if g != 0.0:
                for c in range(k + 1, m):
                    J[a, c] -= g * J[k, c]
                r[a] -= g * r[k]
    for k in range(m - 1, -1, -1):
        s = r[k]
        for c in range(k + 1, m):
            s -= J[k, c] * x[c]
        x[k] = s / J[k, k]


@njit(cache=True, inline="always")
def _schur(D, mask, cm, lu, piv, Sc, rhs, y):  # pragma: no cover
    """Factor ``D_SS`` (S = ``mask``) into ``lu, piv`` and form ``Sc = D_RR - D_RS D_SS^-1 D_SR``
    (by element index, rows and columns of R only); ``cm[0] = |S|``."""
    q = D.shape[0]
    m = _lu_factor(D, mask, lu, piv)
    cm[0] = m
    for j in range(q):
        if mask[j]:
            continue
        for a in range(m):
            rhs[a] = D[piv[a], j]
        _lu_solve(lu, piv, m, q, rhs, y)  # D_SS^-1 D_Sj
        for i in range(q):
            if mask[i]:
                continue
            s = D[i, j]
            for a in range(m):
                s -= D[i, piv[a]] * y[a]
            Sc[i, j] = s


@njit(cache=True, inline="always")
def _sliding_velocity(Sc, mask, w, f, i):  # pragma: no cover
    s = w[i]
    for k in range(mask.size):
        if not mask[k]:
            s += Sc[i, k] * f[k]
    return s


@njit(cache=True)
def solve_cone(vhat, D, cap, partner, status, f, v, lam, mask, cmask, cm, lu, piv, Sc, rhs, y, w, J, r, x, pl,
               newton_max, ok):
    """Exact stick/slip forces of one step with coupled pairs (see the module doc).

    ``status``: 0 stuck, +1/-1 a sliding scalar at ``+-cap``, 1 a sliding pair (both entries);
    the warm start, updated. ``f`` on entry holds the previous forces (the sliding pairs'
    starting directions); ``lam`` (q,) receives each sliding pair's ``|v_p| / cap_p`` (entry i of
    pair (i, j)). The cache of the stuck set: ``cmask`` (q,) bool, ``cm`` (1,) int64 (-1: empty),
    ``lu`` (q, q), ``piv`` (2q,) int64, ``Sc`` (q, q). Scratch: ``mask`` (q,) bool, ``rhs``, ``y``,
    ``w``, ``r``, ``x`` (q,), ``J`` (q, q), ``pl`` (q,) int64. At most ``newton_max`` Newton steps
    per active set; ``ok[0]`` ends 1 if the last set's angles converged, else 0 (an inexact solve:
    ``_balance``'s early capacity rounds). Returns the number of linear solves.
    """
    q = vhat.size
    scale = 1e-3
    for i in range(q):
        if abs(vhat[i]) > scale:
            scale = abs(vhat[i])
    eps_v = 1e-12 * scale
    tol = NEWTON_TOL * scale
    solves = 0
    for it in range(MAX_PIVOTS):
        # 1. the stuck set, the fixed forces, the sliding pairs' starting points on their circles
        n_l = 0
        for i in range(q):
            if cap[i] <= 0.0:
                status[i] = 1
            mask[i] = status[i] == 0
            j = partner[i]
            if mask[i]:
                continue
            if j < 0 or cap[i] <= 0.0:
                f[i] = 0.0 if (j >= 0 or cap[i] <= 0.0) else status[i] * cap[i]
            elif j > i:
                a = np.sqrt(f[i] * f[i] + f[j] * f[j])  # the previous direction (or the stuck force's)
                if a > 0.0:
                    f[i] *= cap[i] / a
                    f[j] *= cap[i] / a
                else:
                    f[i] = cap[i]
                    f[j] = 0.0
                pl[n_l] = i
                n_l += 1
        # 2. D_SS's LU and the Schur complement, reused while the stuck set holds
        same = cm[0] >= 0
        for i in range(q if same else 0):
            if cmask[i] != mask[i]:
                same = False
                break
        if not same:
            _schur(D, mask, cm, lu, piv, Sc, rhs, y)
            for i in range(q):
                cmask[i] = mask[i]
        m = cm[0]
        for a in range(m):
            rhs[a] = vhat[piv[a]]
        _lu_solve(lu, piv, m, q, rhs, y)  # D_SS^-1 v_hat_S
        solves += 1
        for i in range(q):
            if not mask[i]:
                s = vhat[i]
                for a in range(m):
                    s -= D[i, piv[a]] * y[a]
                w[i] = s
        # 3. Newton on the sliding pairs' angles
        ok[0] = 0 if n_l > 0 else 1
        for _nt in range(newton_max if n_l > 0 else 0):
            res = 0.0
            for a in range(n_l):
                i = pl[a]
                j = partner[i]
                vi = _sliding_velocity(Sc, mask, w, f, i)
                vj = _sliding_velocity(Sc, mask, w, f, j)
                v[i] = vi
                v[j] = vj
                r[a] = -(f[i] * vj - f[j] * vi) / cap[i]  # -t . v, t = (-u_y, u_x)
                res = max(res, abs(r[a]))
            if res <= tol:
                ok[0] = 1
                break
            for a in range(n_l):
                i = pl[a]
                ti, tj = -f[partner[i]] / cap[i], f[i] / cap[i]
                for b in range(n_l):
                    k = pl[b]
                    l = partner[k]
                    tk, tl = -f[l] / cap[k], f[k] / cap[k]
                    j = partner[i]
                    J[a, b] = cap[k] * (ti * (Sc[i, k] * tk + Sc[i, l] * tl) + tj * (Sc[j, k] * tk + Sc[j, l] * tl))
                j = partner[i]
                J[a, a] += max(-(f[i] * v[i] + f[j] * v[j]) / cap[i], 0.0)
            _dense_solve(J, n_l, r, x)
            solves += 1
            big = 0.0
            for a in range(n_l):
                big = max(big, abs(x[a]))
            shrink = MAX_TURN / big if big > MAX_TURN else 1.0
            for a in range(n_l):
                i = pl[a]
                j = partner[i]
                d = x[a] * shrink
                if d != 0.0:
                    c, s = np.cos(d), np.sin(d)
                    fi, fj = f[i], f[j]
                    f[i] = c * fi - s * fj
                    f[j] = s * fi + c * fj
            if big <= DONE_TURN:
                ok[0] = 1
                break
        for a in range(n_l):  # back onto the circles exactly (the rotations leave round-off)
            i = pl[a]
            j = partner[i]
            s = np.sqrt(f[i] * f[i] + f[j] * f[j])
            f[i] *= cap[i] / s
            f[j] *= cap[i] / s
        # 4. the stuck forces and the sliding velocities
        for a in range(m):
            i = piv[a]
            s = -vhat[i]
            for j in range(q):
                if not mask[j]:
                    s -= D[i, j] * f[j]
            rhs[a] = s
        _lu_solve(lu, piv, m, q, rhs, y)
        for a in range(m):
            f[piv[a]] = y[a]
        for i in range(q):
            v[i] = 0.0 if mask[i] else _sliding_velocity(Sc, mask, w, f, i)
        # 5. violations, as solve_box: block pivots first, then the least index only
        first = -1
        for i in range(q):
            j = partner[i]
            if j >= 0 and j < i:
                continue  # a pair is tested once, at its first index
            bad = False
            if status[i] == 0:
                if j >= 0:
                    bad = f[i] * f[i] + f[j] * f[j] > (cap[i] * (1.0 + 1e-12)) ** 2
                else:
                    bad = abs(f[i]) > cap[i] * (1.0 + 1e-12)
            elif cap[i] > 0.0:
                if j >= 0:
                    lam[i] = -(f[i] * v[i] + f[j] * v[j]) / (cap[i] * cap[i])
                    bad = -lam[i] * cap[i] > eps_v
                else:
                    bad = status[i] * v[i] > eps_v
            if bad:
                if first < 0:
                    first = i
                if it < BLOCK_PIVOTS or i == first:
                    _flip(i, j, status, f, lam)
        if first < 0:
            return solves
    return solves


@njit(cache=True, inline="always")
def _flip(i, j, status, f, lam):  # pragma: no cover
    """Move element i (and its partner j >= 0) between stuck and sliding."""
    if status[i] == 0:
        status[i] = 1 if (j >= 0 or f[i] > 0.0) else -1
        if j >= 0:
            status[j] = 1
            lam[i] = 0.0
    else:
        status[i] = 0
        if j >= 0:
            status[j] = 0
