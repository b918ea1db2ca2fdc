"""The bidirectional step with pier-hinge holds: ``biaxial_kernel._steps2d`` with the stuck hinge
sliders held (the 2-D counterpart of ``held_core._steps_held``; :mod:`fpb_env._compiled.hinge_hold`
gives the equations of a hold).

Every 2-D entry point (``biaxial_kernel.run_steps_2d``, ``_chunk_2d``, ``run_batch_2d``) runs this
loop for the hold flag ``layout.HELD`` (a bridge with pier hinges) and today's ``_steps2d`` for
None, under an ``if held is None:`` that numba prunes by the argument's type (``kernel``'s reasons),
so the loop of a bridge without hinges is unchanged and as fast. The records are wider: the
:class:`HeldModel2D` (``StepModel2D`` and the holds), :class:`HeldHistory2D` (and the hold forces
``G``), :class:`HeldWork2D` (``Work2D`` ``q + h`` wide, and the solver's own status, velocities and
multipliers of the ``q + h`` unknowns).

The holds in the coupled balance. Hold j (hinge slider ``Hx[j]``) adds the unknown ``g_j`` and
the row ``du_j = du_hat_j + (Dx [f; g])_j`` (``du_hat = Cu (z_hat - z)``), ``Dx = [[D, Cv Bq],
[Cu B1, Cu Bq]]`` over the two directions (no x-y terms: each hold acts in its own direction's
state). ``cone_balance.solve_cone`` solves it as it is, with the hold rows as scalar elements of
capacity ``+inf`` while active (stuck from the start and never a violator: ``|g| > inf`` is
false, so always in the eliminated set S, an equality ``du_j = 0``) and capacity 0 while absent
(``g_j = 0``, never tested). A hold is active when its slider is stuck at the step start; a slider
that breaks away within the step (a box or a disc left) is released and the step solved again, as
in 1-D. A pier's circular hinge is a pair of sliders (``partner``), one 2-D element as a bearing;
each of its two sliders has its own hold. The velocity-dependent capacities are ``_balance``'s
(hinges have a constant capacity). ``z[k] = z_hat + B1 f + Bq g``; the all-stuck fast path is
``[f; g] = Kx [z_hat - z; z_hat]`` (``sim.hold.hold_gain`` of the combined ``Dx``), accepted when
every box and disc holds. Units SI (hinge forces in N m, their holds too).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .biaxial_kernel import _balance, _predict, _update, _velocity_part
from .layout import STATE_LIMIT

# called, not inlined: the held entry points (single, chunk, batch) then share one cached compile
# of the balance, where each inlined copy made its entry point's first compile about 140 s cold
_balance_call = njit(cache=True)(_balance.py_func)


class HeldModel2D(NamedTuple):
    """``StepModel2D`` (the same fields first, in its order) and the hinge holds."""

    linear: int
    A: np.ndarray
    a11: np.ndarray
    a12: np.ndarray
    a21: np.ndarray
    a22: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    E0x: np.ndarray
    E1x: np.ndarray
    E0y: np.ndarray
    E1y: np.ndarray
    Cv: np.ndarray
    D: np.ndarray
    K: np.ndarray
    W: np.ndarray
    mu_max: np.ndarray
    mu_min: np.ndarray
    rate: np.ndarray
    partner: np.ndarray
    lo: np.ndarray
    nd: np.ndarray
    Hx: np.ndarray  # (h,) int64: the friction index of each held hinge slider (x ones, then y)
    Bq: np.ndarray  # (h, 2n) the state response to each hold's bubble, transposed
    Cu: np.ndarray  # (h, n) each held slider's displacement from the displacement half of z
    Dx: np.ndarray  # (q + h, q + h) [v; du] = [v_hat; du_hat] + Dx [f; g]
    Kx: np.ndarray  # (q + h, 2n) [f; g] = Kx [z_hat - z; z_hat] all stuck and held (empty: no fast path)
    px: np.ndarray  # (q + h,) int64: partner, -1 for the holds


class HeldHistory2D(NamedTuple):
    """``History2D`` and the hold forces."""

    Z: np.ndarray
    F: np.ndarray
    S: np.ndarray
    V: np.ndarray
    iters: np.ndarray
    G: np.ndarray  # (m, h) the hold force g of each held slider [N m] (0 when not held)


class HeldWork2D(NamedTuple):
    """``Work2D`` ``q + h`` wide and the solver's state of the ``q + h`` unknowns."""

    f: np.ndarray
    vhat: np.ndarray
    cap: np.ndarray
    zhat: np.ndarray
    mask: np.ndarray
    cmask: np.ndarray
    cm: np.ndarray
    lu: np.ndarray
    piv: np.ndarray
    Sc: np.ndarray
    rhs: np.ndarray
    y: np.ndarray
    w: np.ndarray
    J: np.ndarray
    r: np.ndarray
    x: np.ndarray
    pl: np.ndarray
    ok: np.ndarray
    st: np.ndarray  # (q + h,) int8 status (holds: 0 while active)
    vv: np.ndarray  # (q + h,) velocities (holds: 0)
    ll: np.ndarray  # (q + h,) the sliding pairs' multipliers


def held_work_2d(q: int, h: int, n2: int, rows: int | None = None) -> HeldWork2D:
    """Scratch of ``_steps2d_held`` (``rows`` rows for the batch), the cache empty."""
    from .biaxial_kernel import work_2d

    lead = () if rows is None else (rows,)
    qh = q + h
    return HeldWork2D(*work_2d(qh, n2, rows), np.zeros((*lead, qh), dtype=np.int8), np.zeros((*lead, qh)),
                      np.zeros((*lead, qh)))  # fmt: skip


def held_history_2d(m: int, n2: int, q: int, h: int, rows: int | None = None) -> HeldHistory2D:
    """History buffers of ``m`` steps and ``h`` holds (``rows`` rows for the batch)."""
    from .biaxial_kernel import history_2d

    lead = () if rows is None else (rows,)
    return HeldHistory2D(*history_2d(m, n2, q, rows), np.zeros((*lead, m, h)))


@njit(inline="always")
def _steps2d_held(mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, hist, work):  # pragma: no cover
    """``_steps2d`` with the hinge holds (see the module doc); the same arguments, the records
    ``HeldModel2D``, ``HeldHistory2D`` and ``HeldWork2D``."""
    Dx, Kx, W, mu_max, mu_min, rate = mdl.Dx, mdl.Kx, mdl.W, mdl.mu_max, mdl.mu_min, mdl.rate
    partner, px, Hx, Bq, Cu = mdl.partner, mdl.px, mdl.Hx, mdl.Bq, mdl.Cu
    f, vhat, cap, zhat, st, vv, ll = work.f, work.vhat, work.cap, work.zhat, work.st, work.vv, work.ll
    Z, F, S, V, iters, G = hist.Z, hist.F, hist.S, hist.V, hist.iters, hist.G
    N = z.size
    q = W.size
    nh = Hx.size
    qh = q + nh
    n = N // 2
    fq, vq = f[:q], vhat[:q]
    wx0 = w_prev[0]
    wy0 = w_prev[1]
    for k in range(w.shape[0]):
        wx = w[k, 0]
        wy = w[k, 1]
        c = cap_mult[k]
        _predict(mdl, z, f_prev, wx0, wy0, wx, wy, zhat)
        n_it = 0
        stuck = Kx.shape[0] == qh
        for i in range(q if stuck else 0):
            stuck = status[i] == 0
            if not stuck:
                break
        if stuck:  # all stuck and held before: try all stuck now within every box and disc
            for i in range(qh):
                s = 0.0
                for r in range(n):
                    s += Kx[i, r] * (zhat[r] - z[r]) + Kx[i, n + r] * zhat[n + r]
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
            _velocity_part(mdl, zhat, n, vq)
            for j in range(nh):  # the held sliders' displacement over the step; held if stuck before
                s = 0.0
                for r in range(n):
                    s += Cu[j, r] * (zhat[r] - z[r])
                vhat[q + j] = s
                held = status[Hx[j]] == 0
                cap[q + j] = np.inf if held else 0.0
                st[q + j] = 0 if held else 1
                vv[q + j] = 0.0
                ll[q + j] = 0.0
            for i in range(q):
                st[i] = status[i]
                vv[i] = v[i]
                ll[i] = lam[i]
            for _rep in range(nh + 1):
                n_it += _balance_call(Dx, c, W, mu_max, mu_min, rate, px, st, vhat, f_prev, f, vv, ll, cap, work)
                released = False
                for j in range(nh):  # a held slider that broke away within the step: not held
                    if cap[q + j] > 0.0 and st[Hx[j]] != 0:
                        cap[q + j] = 0.0
                        released = True
                if not released:
                    break
            for i in range(q):
                status[i] = st[i]
                v[i] = vv[i]
                lam[i] = ll[i]
        _update(mdl, zhat, fq, z)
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


@njit(inline="always")
def run_held_2d(mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, hist, work):  # pragma: no cover
    """The body of ``run_steps_2d`` for a model with holds (the records as plain tuples)."""
    wk = HeldWork2D(*work)
    wk.cm[0] = -1  # the cache is the model's (as run_steps_2d)
    return _steps2d_held(HeldModel2D(*mdl), z, f_prev, w_prev, status, v, lam, w, cap_mult, HeldHistory2D(*hist), wk)


@njit(inline="always")
def chunk_held_2d(lo, hi, t, mdl, z, f_prev, w_prev, status, v, lam, w, cap_mult, iters, hist,
                  work):  # fmt: skip  # pragma: no cover
    """The body of ``_chunk_2d`` for a model with holds: bridges ``lo ... hi - 1`` on the rows ``t``."""
    m = HeldModel2D(*mdl)
    H = HeldHistory2D(*hist)
    h = HeldHistory2D(H.Z[t], H.F[t], H.S[t], H.V[t], H.iters[t], H.G[t])
    Wk = HeldWork2D(*work)
    wk = HeldWork2D(Wk.f[t], Wk.vhat[t], Wk.cap[t], Wk.zhat[t], Wk.mask[t], Wk.cmask[t], Wk.cm[t], Wk.lu[t],
                    Wk.piv[t], Wk.Sc[t], Wk.rhs[t], Wk.y[t], Wk.w[t], Wk.J[t], Wk.r[t], Wk.x[t], Wk.pl[t], Wk.ok[t],
                    Wk.st[t], Wk.vv[t], Wk.ll[t])  # fmt: skip
    wk.cm[0] = -1
    bad = 0
    for b in range(lo, hi):
        r = _steps2d_held(m, z[b], f_prev[b], w_prev[b], status[b], v[b], lam[b], w[b], cap_mult[b], h, wk)
        if r != r:
            bad += 1
            w_prev[b, 0] = np.nan
        total = 0
        for k in range(w.shape[1]):
            total += h.iters[k]
        iters[b] += total
    return bad
