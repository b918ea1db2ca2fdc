"""The compiled stepping core of the bidirectional bridge: one bridge, or N at once.

The 2-D counterpart of ``kernel._steps`` (which it leaves untouched: the 1-D paths stay
bit-identical). The two directions' linear structures are uncoupled, so the state is the two
1-D steppers' states side by side, ``z = [eta_x; eta_y; eta_x'; eta_y']`` in their own (modal or
physical) coordinates; only the friction couples them, through ``cone_balance.solve_cone``.

One step (eq. 15 with two ground components): ``z_hat = A z + B0 f[k-1] + E0x agx[k-1] +
E1x agx[k] + E0y agy[k-1] + E1y agy[k]``; ``v_hat = Cv z_hat``; the shear balance gives ``f[k]``
from ``v = v_hat + D f``; ``z[k] = z_hat + B1 f[k]``. The friction elements are the longitudinal
model's, then the transverse model's; ``partner`` pairs a bearing's two columns (-1: a scalar
element). A step that starts all stuck first tries to end so (``f = K z_hat`` within every box
and disc), as in 1-D. The capacity of a pair is ``c_i W_i mu(|v_p|)`` with the multiplier and the
law of its first (longitudinal) index and ``|v_p|`` the resultant sliding speed.

Storage as ``kernel``: ``B0``, ``B1`` transposed ``(q, 2n)``; ``Cv`` and ``K`` by the velocity
columns ``(q, n)``. Units SI.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .cone_balance import NEWTON_ITERS, solve_cone
from .layout import MODAL, STATE_LIMIT
from .shear_balance import MU_ITERS, MU_TOL

_solve_cone_i = njit(inline="always")(solve_cone.py_func)
INEXACT_ABOVE = 1e-6  # a relative change of the capacities above which the angles' solve may be inexact


class StepModel2D(NamedTuple):
    """The constant model of ``_steps2d``."""

    linear: int  # layout.FULL or layout.MODAL
    A: np.ndarray  # (2n, 2n) (FULL)
    a11: np.ndarray  # (n,) the four diagonals (MODAL)
    a12: np.ndarray
    a21: np.ndarray
    a22: np.ndarray
    B0: np.ndarray  # (q, 2n) transposed
    B1: np.ndarray  # (q, 2n) transposed
    E0x: np.ndarray  # (2n,) longitudinal ground input at the step start
    E1x: np.ndarray
    E0y: np.ndarray  # (2n,) transverse
    E1y: np.ndarray
    Cv: np.ndarray  # (q, n)
    D: np.ndarray  # (q, q)
    K: np.ndarray  # (q, n) stick gain (empty: no fast path)
    W: np.ndarray  # (q,) normal loads [N]
    mu_max: np.ndarray
    mu_min: np.ndarray
    rate: np.ndarray  # [s/m]
    partner: np.ndarray  # (q,) int64, -1 for a scalar element
    # the direction block of element j: its columns of B0, B1 are nonzero only at the entries
    # lo[j] ... lo[j] + nd[j] - 1 of each half of the state, its rows of Cv and K there too. The
    # step's loops run over whole rows all the same: contiguous full-length loops (as kernel's)
    # were 1.8x faster than the block loops on the all-stuck steps of the device bridge.
    lo: np.ndarray  # (q,) int64: 0 (longitudinal) or n_x (transverse)
    nd: np.ndarray  # (q,) int64: n_x or n_y


class Work2D(NamedTuple):
    """Scratch of one step and the stuck set's cache (one row per thread in the batch)."""

    f: np.ndarray  # (q,)
    vhat: np.ndarray  # (q,)
    cap: np.ndarray  # (q,)
    zhat: np.ndarray  # (2n,)
    mask: np.ndarray  # (q,) bool
    cmask: np.ndarray  # (q,) bool: the cached stuck set
    cm: np.ndarray  # (1,) int64: its size, -1 when the cache is empty
    lu: np.ndarray  # (q, q) the LU of D_SS
    piv: np.ndarray  # (2q,) int64
    Sc: np.ndarray  # (q, q) the Schur complement over the rest
    rhs: np.ndarray  # (q,)
    y: np.ndarray  # (q,)
    w: np.ndarray  # (q,)
    J: np.ndarray  # (q, q)
    r: np.ndarray  # (q,)
    x: np.ndarray  # (q,)
    pl: np.ndarray  # (q,) int64
    ok: np.ndarray  # (1,) int64


class History2D(NamedTuple):
    """Per-step outputs: states (stepper coordinates), forces, status, velocities, solves."""

    Z: np.ndarray  # (m, 2n)
    F: np.ndarray  # (m, q)
    S: np.ndarray  # (m, q) int8
    V: np.ndarray  # (m, q)
    iters: np.ndarray  # (m,) int32


def work_2d(q: int, n2: int, rows: int | None = None) -> Work2D:
    """Scratch of ``_steps2d`` (``rows`` rows for the batch), the cache empty."""
    lead = () if rows is None else (rows,)
    qq = max(q, 1)

    def z(*shape, dtype=np.float64):
        return np.zeros((*lead, *shape), dtype=dtype)

    return Work2D(z(q), z(q), z(q), z(n2), z(qq, dtype=np.bool_), z(qq, dtype=np.bool_),
                  np.full((*lead, 1), -1, dtype=np.int64), z(qq, qq), z(2 * qq, dtype=np.int64), z(qq, qq), z(qq),
                  z(qq), z(qq), z(qq, qq), z(qq), z(qq), z(qq, dtype=np.int64), z(1, dtype=np.int64))  # fmt: skip


def history_2d(m: int, n2: int, q: int, rows: int | None = None) -> History2D:
    """History buffers of ``m`` steps (``rows`` rows for the batch)."""
    lead = () if rows is None else (rows,)
    return History2D(np.zeros((*lead, m, n2)), np.zeros((*lead, m, q)), np.zeros((*lead, m, q), dtype=np.int8),
                     np.zeros((*lead, m, q)), np.zeros((*lead, m), dtype=np.int32))  # fmt: skip


@njit(inline="always")
def _capacities(c, W, mu_max, mu_min, rate, partner, status, v, cap):  # pragma: no cover
    """``cap = c W mu(|v|)`` (``mu(0)`` when stuck); a pair's from its first index and the
    resultant speed, written to both entries."""
    q = W.size
    for i in range(q):
        j = partner[i]
        if j >= 0 and j < i:
            continue
        if status[i] == 0:
            cap[i] = c[i] * W[i] * mu_min[i]
        else:
            s = abs(v[i]) if j < 0 else np.sqrt(v[i] * v[i] + v[j] * v[j])
            cap[i] = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * np.exp(-rate[i] * s))
        if j >= 0:
            cap[j] = cap[i]


@njit(inline="always")
def _predict(mdl, z, fcol, wx0, wy0, wx, wy, zhat):  # pragma: no cover
    """``z_hat = A z + B0 fcol + E0x wx0 + E1x wx + E0y wy0 + E1y wy`` (eq. 15 without the
    step's own forces; ``fcol`` the column forces at the step start)."""
    N = z.size
    n = N // 2
    A, a11, a12, a21, a22, B0 = mdl.A, mdl.a11, mdl.a12, mdl.a21, mdl.a22, mdl.B0
    E0x, E1x, E0y, E1y = mdl.E0x, mdl.E1x, mdl.E0y, mdl.E1y
    if mdl.linear == MODAL:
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
        zhat[i] += E0x[i] * wx0 + E1x[i] * wx + E0y[i] * wy0 + E1y[i] * wy
    for j in range(fcol.size):  # B0 is stored transposed: contiguous inner loops
        fj = fcol[j]
        for i in range(N):
            zhat[i] += B0[j, i] * fj


@njit(inline="always")
def _velocity_part(mdl, zhat, offset, out):  # pragma: no cover
    """``out = Cv zhat[offset:offset + n]``: the columns' velocities (``offset = n``) or, with
    the same rows, their displacements (``offset = 0``)."""
    Cv = mdl.Cv
    for i in range(out.size):
        s = 0.0
        for j in range(Cv.shape[1]):
            s += Cv[i, j] * zhat[offset + j]
        out[i] = s


@njit(inline="always")
def _update(mdl, zhat, fcol, z):  # pragma: no cover
    """``z = z_hat + B1 fcol`` (eq. 15's end-of-step forces)."""
    N = z.size
    B1 = mdl.B1
    for i in range(N):
        z[i] = zhat[i]
    for j in range(fcol.size):
        fj = fcol[j]
        for i in range(N):
            z[i] += B1[j, i] * fj


@njit(inline="always")
def _balance(D, c, W, mu_max, mu_min, rate, partner, status, vhat, f_prev, f, v, lam, cap, work):  # pragma: no cover
    """The shear balance of one step: ``solve_cone`` with the velocity-dependent capacities
    ``c W mu(|v|)`` iterated to ``MU_TOL`` (each update the 1-D kernel's Newton step, and its
    convergence test, with the last round's sliding directions solved exactly: the rounds whose
    capacities still move by more than ``INEXACT_ABOVE`` take one Newton step of the angles). ``f``
    ends with the forces, ``v`` the sliding velocities; ``work`` holds the stuck set's cache between
    steps (``solve_cone``). Returns the solver count."""
    q = W.size
    n_it = 0
    _capacities(c, W, mu_max, mu_min, rate, partner, status, v, cap)
    for i in range(q):
        f[i] = f_prev[i]  # the sliding pairs' starting directions (then the last iterate's)
    newton = NEWTON_ITERS
    for _ in range(MU_ITERS):
        n_it += _solve_cone_i(vhat, D, cap, partner, status, f, v, lam, work.mask, work.cmask, work.cm,
                              work.lu, work.piv, work.Sc, work.rhs, work.y, work.w, work.J, work.r, work.x,
                              work.pl, newton, work.ok) + 1  # fmt: skip
        change = 0.0
        for i in range(q):
            j = partner[i]
            if j >= 0 and j < i:
                continue
            if status[i] != 0 and rate[i] > 0.0 and mu_max[i] != mu_min[i]:
                # the 1-D kernel's Newton step on cap = g(|v(cap)|) with the element's slope
                s = abs(v[i]) if j < 0 else np.sqrt(v[i] * v[i] + v[j] * v[j])
                # a pair's slope along its force: f' D f / |f|^2 (D has no x-y terms)
                dii = D[i, i]
                if j >= 0:
                    ff = f[i] * f[i] + f[j] * f[j]
                    dii = (f[i] * f[i] * D[i, i] + f[j] * f[j] * D[j, j]) / ff if ff > 0.0 else D[i, i]
                e = np.exp(-rate[i] * s)
                g = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * e)
                rho = c[i] * W[i] * (mu_max[i] - mu_min[i]) * rate[i] * e * max(dii, 0.0)
                cnew = (g + rho * cap[i]) / (1.0 + rho)
                change = max(change, abs(cnew - cap[i]) / max(cap[i], 1e-300))
                cap[i] = cnew
            elif status[i] == 0:
                cap[i] = c[i] * W[i] * mu_min[i]
            if j >= 0:
                cap[j] = cap[i]
        if change <= MU_TOL and work.ok[0] == 1:
            break
        # while the capacities still move, one Newton step of the angles per round (they follow the
        # capacities); converged again once the capacities nearly are, so the last round is exact
        newton = 1 if change > INEXACT_ABOVE else NEWTON_ITERS
    return n_it


@njit(inline="always")
def _steps2d(mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, hist, work):  # pragma: no cover
    """``w.shape[0]`` steps of one bridge from ``z, f_prev, status, v, lam`` (updated in place);
    ``w[k] = (agx, agy)`` at the end of step k, ``w_prev`` (2,) at the start (updated);
    ``cap_mult[k]`` the multipliers. Rows of ``hist`` receive the outputs. Returns 0.0, or NaN if
    the state is out of range at the end (not finite, or beyond ``STATE_LIMIT``)."""
    D, K = mdl.D, mdl.K
    W, mu_max, mu_min, rate, partner = mdl.W, mdl.mu_max, mdl.mu_min, mdl.rate, mdl.partner
    f, vhat, cap, zhat = work.f, work.vhat, work.cap, work.zhat
    Z, F, S, V, iters = hist.Z, hist.F, hist.S, hist.V, hist.iters
    N = z.size
    q = W.size
    n = N // 2
    wx0 = w_prev[0]
    wy0 = w_prev[1]
    for k in range(w.shape[0]):
        wx = w[k, 0]
        wy = w[k, 1]
        c = cap_mult[k]
        _predict(mdl, z, f_prev, wx0, wy0, wx, wy, zhat)
        n_it = 0
        stuck = K.shape[0] == q and q > 0
        for i in range(q if stuck else 0):
            stuck = status[i] == 0
            if not stuck:
                break
        if stuck:  # all stuck before: try all stuck now, f = K z_hat within every box and disc
            for i in range(q):
                s = 0.0
                for j in range(n):
                    s += K[i, j] * zhat[n + j]
                f[i] = s
            for i in range(q):
                j = partner[i]
                if j >= 0 and j < i:
                    continue
                ci = c[i] * W[i] * mu_min[i]
                a = abs(f[i]) if j < 0 else np.sqrt(f[i] * f[i] + f[j] * f[j])
                if not (ci > 0.0 and a <= ci * (1.0 + 1e-12)):
                    stuck = False
                    break
            if stuck:
                for i in range(q):
                    v[i] = 0.0
                n_it = 1
        if not stuck:
            _velocity_part(mdl, zhat, n, vhat)
            n_it = _balance(D, c, W, mu_max, mu_min, rate, partner, status, vhat, f_prev, f, v, lam, cap, work)
        _update(mdl, zhat, f, z)
        for i in range(N):
            Z[k, i] = z[i]
        for i in range(q):
            f_prev[i] = f[i]
            F[k, i] = f[i]
            S[k, i] = status[i]
            V[k, i] = v[i]
        iters[k] = n_it
        wx0 = wx
        wy0 = wy
    w_prev[0] = wx0
    w_prev[1] = wy0
    bad = 0.0
    for i in range(N):
        bad += 0.0 if abs(z[i]) < STATE_LIMIT else 1.0
    for i in range(q):
        bad += 0.0 if abs(f_prev[i]) < STATE_LIMIT else 1.0
    return 0.0 if bad == 0.0 else np.nan


@njit(cache=True, _nrt=False)
def run_steps_2d(mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, hist, work):  # fmt: skip
    """Advance one bridge ``w.shape[0]`` steps (see ``_steps2d``); the records as plain tuples.
    Returns 0.0, or NaN if the state is out of range at the end."""
    wk = Work2D(*work)
    wk.cm[0] = -1  # the cache is the model's: a new call may follow another kernel's use of the rows
    return _steps2d(StepModel2D(*mdl), z, f_prev, w_prev, status, v, lam, w, cap_mult, History2D(*hist), wk)


@njit(cache=True, _nrt=False)
def _chunk_2d(lo, hi, t, mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, iters, hist,
              work):  # fmt: skip  # pragma: no cover
    m = StepModel2D(*mdl)
    H = History2D(*hist)
    h = History2D(H.Z[t], H.F[t], H.S[t], H.V[t], H.iters[t])
    Wk = Work2D(*work)
    wk = Work2D(Wk.f[t], Wk.vhat[t], Wk.cap[t], Wk.zhat[t], Wk.mask[t], Wk.cmask[t], Wk.cm[t], Wk.lu[t], Wk.piv[t],
                Wk.Sc[t], Wk.rhs[t], Wk.y[t], Wk.w[t], Wk.J[t], Wk.r[t], Wk.x[t], Wk.pl[t], Wk.ok[t])  # fmt: skip
    wk.cm[0] = -1
    bad = 0
    for b in range(lo, hi):
        r = _steps2d(m, z[b], f_prev[b], w_prev[b], status[b], v[b], lam[b], w[b], cap_mult[b], h, wk)
        if r != r:
            bad += 1
            w_prev[b, 0] = np.nan
        total = 0
        for k in range(w.shape[1]):
            total += h.iters[k]
        iters[b] += total
    return bad


#: spacing of the per-chunk work rows of ``run_batch_2d`` (no two threads share a cache line)
CHUNK_STRIDE = 16


@njit(cache=True, parallel=True)
def run_batch_2d(mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, iters, n_chunks, hist, work):  # fmt: skip
    """Advance N bridges of one model ``w.shape[1]`` steps each, in parallel over bridges
    (``w`` (N, m, 2), ``cap_mult`` (N, m, q); the per-bridge state arrays (N, ...) updated in
    place; ``w_prev[b, 0]`` NaN if bridge b's state is out of range). Chunk ``c`` uses row
    ``c * CHUNK_STRIDE`` of ``hist`` and ``work``. Returns the number of bridges out of range."""
    nb = z.shape[0]
    bad = 0
    for c in prange(n_chunks):
        bad += _chunk_2d(c * nb // n_chunks, (c + 1) * nb // n_chunks, c * CHUNK_STRIDE, mdl, z, f_prev, w_prev,
                         status, v, lam, w, cap_mult, iters, hist, work)  # fmt: skip
    return bad
