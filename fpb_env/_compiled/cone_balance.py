"""The shear balance of the bidirectional model: box elements and coupled (circular) pairs.

The 2-D counterpart of ``shear_balance.solve_box`` (which it leaves untouched). At step k the
forces ``f`` [N] are unknown and the sliding velocities are linear in them, ``v = v_hat + D f``
(``D`` symmetric positive definite, block diagonal over the two directions). Two kinds of
element:

* a **scalar** element i (an abutment device, or a bearing axis of the uncoupled model):
  stuck (``v_i = 0``, ``|f_i| <= cap_i``) or sliding (``f_i = -cap_i sign(v_i)``), as in 1-D;
* a **pair** p = (i, j) (a friction pendulum bearing: its longitudinal and transverse columns,
  ``partner[i] = j``, ``partner[j] = i``, i < j), whose friction is a vector bounded by a circle:
  stuck (``v_p = 0``, ``|f_p| <= cap_p``) or sliding with the force against the sliding velocity,
  ``f_p = -cap_p v_p / |v_p|`` (Mosqueda, Whittaker & Fenves 2004; the yield surface of OpenSees'
  ``singleFPBearing``).

These are the optimality conditions of the convex problem ``min 1/2 f'Df + v_hat'f`` over the
boxes and the discs (a second-order-cone program), whose solution is unique. The solution here
is an active-set loop as in 1-D: with a guessed set of stuck elements, sliding scalars at
``+-cap`` and sliding pairs on their circles, the stuck forces and the sliding directions solve

    v_i = 0                     (stuck i)
    v_p + lam_p f_p = 0,        (sliding pair p: v_p antiparallel to f_p, lam_p = |v_p| / cap_p)
    (|f_p|^2 - cap_p^2) / (2 cap_p) = 0,

linear but for the pairs, solved by Newton's method (the Jacobian ``[[D + diag(lam), F],
[F'/cap, 0]]``, dense LU; converges quadratically from the previous step's direction). Then the
violators move as in 1-D: a stuck element whose force leaves its box or disc slides, a sliding
scalar whose velocity has turned sticks, a sliding pair with ``lam_p < 0`` (the friction would
push along the velocity) sticks. Without any sliding pair the system is linear and one solve is
exact, so a model with no transverse motion reproduces the 1-D solution to round-off. Units SI.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_PIVOTS = 200
BLOCK_PIVOTS = 8
NEWTON_ITERS = 40
NEWTON_TOL = 1e-13  # relative residual of the Newton solve


@njit(cache=True, inline="always")
def _lu_solve_dense(J, m, r, x, piv):  # pragma: no cover
    """Solve ``J[:m, :m] x = r`` by Gaussian elimination with partial pivoting (J and r are
    overwritten; m is tiny: a few bearings)."""
    for k in range(m):
        piv[k] = k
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
def _velocities(vhat, D, f, v):  # pragma: no cover
    q = vhat.size
    for i in range(q):
        s = vhat[i]
        for j in range(q):
            s += D[i, j] * f[j]
        v[i] = s


@njit(cache=True)
def solve_cone(vhat, D, cap, partner, status, f, v, lam, unk, slot, J, r, x, piv):
    """Exact stick/slip forces of one step with coupled pairs (see the module doc).

    ``status``: 0 stuck, +1/-1 a sliding scalar at ``+-cap``, 1 a sliding pair (both entries);
    the warm start, updated. ``f`` on entry holds the previous forces (the sliding pairs'
    starting directions), ``lam`` (q,) the pairs' multipliers (entry i of pair (i, j)), kept
    between steps. Scratch: ``unk`` (2q,) int64, ``slot`` (q,) int64, ``J`` (2q, 2q), ``r``,
    ``x`` (2q,), ``piv`` (2q,) int64. Returns the number of linear solves.
    """
    q = vhat.size
    scale = 1e-3
    for i in range(q):
        if abs(vhat[i]) > scale:
            scale = abs(vhat[i])
    eps_v = 1e-12 * scale
    solves = 0
    for it in range(MAX_PIVOTS):
        # 1. the fixed forces and the unknowns: stuck entries, sliding-pair entries, then one
        #    multiplier per sliding pair
        m = 0
        for i in range(q):
            slot[i] = -1
            if cap[i] <= 0.0:
                status[i] = 1
            j = partner[i]
            if status[i] == 0 or (j >= 0 and cap[i] > 0.0):
                slot[i] = m
                unk[m] = i
                m += 1
            else:
                f[i] = 0.0 if (j >= 0 or cap[i] <= 0.0) else status[i] * cap[i]
        n_f = m
        n_pairs = 0
        for i in range(q):
            j = partner[i]
            if j > i and status[i] != 0 and cap[i] > 0.0:
                # starting point on the circle: the previous direction (or the stuck force's)
                a = np.sqrt(f[i] * f[i] + f[j] * f[j])
                if a > 0.0:
                    f[i] *= cap[i] / a
                    f[j] *= cap[i] / a
                else:
                    f[i] = cap[i]
                    f[j] = 0.0
                if not lam[i] > 0.0:
                    lam[i] = 0.0
                unk[m] = -1 - i  # a multiplier: -1 - (the pair's first index)
                m += 1
                n_pairs += 1
        # 2. Newton on the stuck forces and the sliding pairs (one exact solve when linear)
        for _nt in range(NEWTON_ITERS if n_pairs > 0 else 1):
            _velocities(vhat, D, f, v)
            res = 0.0
            for a in range(n_f):
                i = unk[a]
                r[a] = -v[i]
                j = partner[i]
                if j >= 0 and status[i] != 0:
                    p = i if i < j else j
                    r[a] -= lam[p] * f[i]
                res = max(res, abs(r[a]))
            cres = 0.0
            for a in range(n_f, m):
                p = -1 - unk[a]
                j = partner[p]
                r[a] = -(f[p] * f[p] + f[j] * f[j] - cap[p] * cap[p]) / (2.0 * cap[p])
                cres = max(cres, abs(r[a]) / cap[p])
            if n_pairs > 0 and _nt > 0 and res <= NEWTON_TOL * scale and cres <= NEWTON_TOL:
                break
            for a in range(m):
                for b in range(m):
                    J[a, b] = 0.0
            for a in range(n_f):
                i = unk[a]
                for b in range(n_f):
                    J[a, b] = D[i, unk[b]]
            for a in range(n_f, m):
                p = -1 - unk[a]
                j = partner[p]
                ap, aj = slot[p], slot[j]
                J[ap, ap] += lam[p]
                J[aj, aj] += lam[p]
                J[ap, a] = f[p]
                J[aj, a] = f[j]
                J[a, ap] = f[p] / cap[p]
                J[a, aj] = f[j] / cap[p]
            _lu_solve_dense(J, m, r, x, piv)
            solves += 1
            for a in range(n_f):
                f[unk[a]] += x[a]
            for a in range(n_f, m):
                lam[-1 - unk[a]] += x[a]
        for i in range(q):  # back onto the circles exactly (Newton leaves round-off)
            j = partner[i]
            if j > i and status[i] != 0 and cap[i] > 0.0:
                a = np.sqrt(f[i] * f[i] + f[j] * f[j])
                if a > 0.0:
                    f[i] *= cap[i] / a
                    f[j] *= cap[i] / a
        _velocities(vhat, D, f, v)
        # 3. violations, as solve_box: block pivots first, then the least index only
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
                    bad = -lam[i] * cap[i] > eps_v
                else:
                    bad = status[i] * v[i] > eps_v
            if bad:
                if first < 0:
                    first = i
                if it < BLOCK_PIVOTS or i == first:
                    _flip(i, j, status, f, v, lam, cap)
        if first < 0:
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
            return solves
    return solves


@njit(cache=True, inline="always")
def _flip(i, j, status, f, v, lam, cap):  # pragma: no cover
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
