"""The instantaneous friction problem at an event (step 2 of the event logic in
:mod:`fpb_env.analysis.reference`)."""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import lsq_linear

from .core import _Model


def _resolve(model: _Model, t, y, stuck, sgn, zero, pref):
    """Solve the instantaneous friction problem for the zero-velocity set ``zero``.

    ``pref[j]`` maps a status in {0 (stuck), +1, -1} to a preference rank (lower is preferred),
    used only to break ties between assignments feasible within ``force_tol``.
    Returns (new stuck mask, new signs, projected state).
    """
    n = model.n
    Z = np.flatnonzero(zero)
    y = y.copy()
    stuck = stuck.copy()
    sgn = sgn.copy()
    if Z.size == 0:
        return stuck, sgn, y
    BZ = model.B[:, Z]
    A = BZ.T @ model.MiB[:, Z]
    A_pinv = np.linalg.pinv(A)
    # 1. impulse projection: B_Z^T q' = 0
    qd = y[n:]
    qd = qd - model.MiB[:, Z] @ (A_pinv @ (BZ.T @ qd))
    y[n:] = qd
    # 2. exact instantaneous problem a_Z = A f_Z + b, |f| <= c
    others = np.flatnonzero(~zero & ~stuck & model.active)
    qdd0, _ = model.base_accel(t, y, others, sgn[others].astype(float))
    b = BZ.T @ qdd0
    c = model.cap0[Z]
    fs = model.fscale[Z]
    diagA = np.diag(A).copy()
    tol = model.force_tol
    k = Z.size

    def evaluate(assign):
        assign = np.asarray(assign)
        st = assign == 0
        f = np.where(st, 0.0, -assign * c)
        if np.any(st):
            idx = np.flatnonzero(st)
            sl = np.flatnonzero(~st)
            rhs = -(b[idx] + A[np.ix_(idx, sl)] @ f[sl])
            f[idx] = np.linalg.pinv(A[np.ix_(idx, idx)]) @ rhs
        acc = A @ f + b
        viol_stick = np.where(st, np.maximum(0.0, np.abs(f) - c) / fs, 0.0)
        viol_slide = np.where(~st, np.maximum(0.0, -assign * acc) / diagA / fs, 0.0)
        return float(np.max(viol_stick + viol_slide)), f

    best = None
    if k <= 6:
        for assign in itertools.product((0, 1, -1), repeat=k):
            viol, _ = evaluate(assign)
            rank = sum(pref[Z[i]][assign[i]] for i in range(k))
            key = (0 if viol <= tol else 1, rank if viol <= tol else 0, viol)
            if best is None or key < best[0]:
                best = (key, assign)
        assign = np.asarray(best[1])
    else:
        # box QP min 1/2 f^T A f + b^T f = 1/2 |R f + R^-T b|^2 + const with A = R^T R
        w, V = np.linalg.eigh(A)
        w = np.maximum(w, 0.0)
        R = np.sqrt(w)[:, None] * V.T
        winv = np.where(w > w.max() * 1e-14, 1.0 / np.where(w > 0, w, 1.0), 0.0)
        rhs = -np.sqrt(w) * winv * (V.T @ b)
        f = lsq_linear(R, rhs, bounds=(-c, c), method="bvls", tol=1e-15).x
        acc = A @ f + b
        assign = np.zeros(k, dtype=int)
        for i in range(k):
            if abs(f[i]) < c[i] * (1.0 - tol):
                continue  # interior: stuck
            s_i = -int(np.sign(f[i]))
            if abs(acc[i]) / diagA[i] <= tol * fs[i]:  # degenerate: use the preference
                pr = pref[Z[i]]
                assign[i] = s_i if pr[s_i] < pr[0] else 0
            else:
                assign[i] = s_i
    for i, j in enumerate(Z):
        if assign[i] == 0:
            stuck[j] = True
            sgn[j] = 0
        else:
            stuck[j] = False
            sgn[j] = int(assign[i])
    return stuck, sgn, y
