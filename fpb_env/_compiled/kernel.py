"""Compiled stepping loops over eq. 15 with the shear balance: one bridge, or N at once.

State ordering: ``z = [q; q_dot]`` (``linear="full"``) or modal ``z = [eta; eta_dot]`` with
``q = Phi eta`` (``linear="modal"``). With classical damping (``Phi' C Phi`` diagonal: stiffness-
proportional, Rayleigh or modal damping) the modal form is exact and ``A = exp(A* dt)`` is
2x2-block diagonal, so the linear part costs O(n) per step instead of O(n^2); its four diagonals
``a11, a12, a21, a22`` are passed instead of the full matrix.

One step: ``z_hat = A z + B0 f[k-1] + E0 ag[k-1] + E1 ag[k]``; ``v_hat = Cv z_hat``; the shear
balance gives ``f[k]`` from ``v = v_hat + D f``; ``z[k] = z_hat + B1 f[k]``.

Storage (the ``StepModel`` of ``layout``, built by ``Stepper``): ``B0`` and ``B1`` are passed
transposed, ``(q, 2n)``, so their products are contiguous sweeps; ``Cv`` only by its velocity
columns, ``(q, n)`` (``v = B' q_dot`` never reads a displacement).

A step that starts with every element stuck first tries to end so: ``f = K z_hat`` with
``K = -D^-1 Cv`` (``Stepper``: ``v = v_hat + D f = 0``), accepted when every ``|f_i|`` is within
its capacity (the test of ``solve_box``); otherwise the active-set solve runs as usual. ``K`` is
empty (no fast path) when ``D`` is ill-conditioned.

With the velocity-dependent law the capacities of the sliding elements solve
``cap = c W mu(|v(cap)|)``; each update is a Newton step on it with the element's own slope
(``d|v_i|/d cap_i = -D_ii``), which needs about half the solves of plain substitution.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .held_core import _steps_held
from .layout import FULL, MODAL, STATE_LIMIT, History, SolverCache, SolverWork, StepModel  # noqa: F401  (FULL, MODAL)
from .shear_balance import EXACT, MU_ITERS, MU_TOL, _paper_step, solve_box

# solve_box inlined into the core (the same source)
_solve_box_i = njit(inline="always")(solve_box.py_func)


# Inlined into every entry point (run_steps, _batch_chunk, ref_kernel._ref_chunk and the vector
# env's chunks), although each then compiles it again: compiled once and called instead, the
# single-bridge core ran up to 1.8x slower (fpb-env bench --quick, section 1a: the full and the
# paper paths; 12 % on the isolated modal exact one).
@njit(inline="always")
def _steps_plain(mdl, z, f_prev, w_prev, status, v, w, cap_mult, hist, cache, work):  # pragma: no cover
    """The stepping core (see the module doc): ``w.size`` steps of one bridge with the
    ``StepModel`` ``mdl`` from the state ``z, f_prev, status, v`` (updated in place), into the
    rows of the ``History`` ``hist``, with the ``SolverCache`` ``cache`` and the ``SolverWork``
    ``work`` (one bridge's rows); inlined into ``run_steps``, ``run_batch`` and the vector env's
    kernel, so all share these operations. Returns the last ag, or NaN if the state is out of
    range at the end (not finite, or beyond ``STATE_LIMIT``; the callers raise)."""
    linear, A, a11, a12, a21, a22 = mdl.linear, mdl.A, mdl.a11, mdl.a12, mdl.a21, mdl.a22
    B0, B1, E0, E1, Cv, D, K = mdl.B0, mdl.B1, mdl.E0, mdl.E1, mdl.Cv, mdl.D, mdl.K
    W, mu_max, mu_min, rate, method = mdl.W, mdl.mu_max, mdl.mu_min, mdl.rate, mdl.method
    f, vhat, cap, zhat, mask, rhs, sol = work.f, work.vhat, work.cap, work.zhat, work.mask, work.rhs, work.sol
    lu, piv, cache_mask, cache_m = cache.lu, cache.piv, cache.mask, cache.m
    Z, F, S, V, iters = hist.Z, hist.F, hist.S, hist.V, hist.iters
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
            zhat[i] += E0[i] * w_prev + E1[i] * wk
        for j in range(q):  # B0 and B1 are stored transposed: contiguous inner loops
            fj = f_prev[j]
            for i in range(N):
                zhat[i] += B0[j, i] * fj
        n_it = 0
        stuck = method == EXACT and K.shape[0] == q and q > 0
        for i in range(q if stuck else 0):
            stuck = status[i] == 0
            if not stuck:
                break
        if stuck:  # all stuck before: try all stuck now, f = -D^-1 v_hat = K z_hat (no v_hat)
            for i in range(q):
                s = 0.0
                for j in range(n):
                    s += K[i, j] * zhat[n + j]
                f[i] = s
                cap_i = c[i] * W[i] * mu_min[i]
                if not (cap_i > 0.0 and abs(s) <= cap_i * (1.0 + 1e-12)):  # as solve_box
                    stuck = False
                    break
            if stuck:
                for i in range(q):
                    v[i] = 0.0
                n_it = 1
        for i in range(0 if stuck else q):  # Cv holds only the velocity columns (v = B' q_dot)
            s = 0.0
            for j in range(n):
                s += Cv[i, j] * zhat[n + j]
            vhat[i] = s
        if stuck:
            pass
        elif method == EXACT:
            for i in range(q):
                if status[i] == 0:
                    v[i] = 0.0
                    cap[i] = c[i] * W[i] * mu_min[i]  # mu(0): no exp for a stuck element
                else:
                    cap[i] = c[i] * W[i] * (mu_max[i] - (mu_max[i] - mu_min[i]) * np.exp(-rate[i] * abs(v[i])))
            for _ in range(MU_ITERS):
                n_it += _solve_box_i(vhat, D, cap, status, f, v, lu, piv, cache_mask, cache_m, mask, rhs,
                                  sol) + 1  # fmt: skip
                change = 0.0
                for i in range(q):
                    if status[i] != 0 and rate[i] > 0.0 and mu_max[i] != mu_min[i]:
                        # cap = g(|v(cap)|) with g = c W mu: a Newton step on cap - g, with
                        # d|v_i|/dcap_i = -D_ii (sliding opposes v), i.e. g' = -rho below; the
                        # plain substitution cap <- g converges only by the factor rho (~0.1).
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
        else:
            n_it = _paper_step(vhat, D, c, W, mu_max, mu_min, rate, f_prev, f, v, status)
        for i in range(N):
            z[i] = zhat[i]
        for j in range(q):
            fj = f[j]
            for i in range(N):
                z[i] += B1[j, i] * fj
        for i in range(N):
            Z[k, i] = z[i]
        for i in range(q):
            f_prev[i] = f[i]
            F[k, i] = f[i]
            S[k, i] = status[i]
            V[k, i] = v[i]
        iters[k] = n_it
        w_prev = wk
    bad = 0.0  # one test per call; a NaN fails every comparison, so it counts as out of range
    for i in range(N):
        bad += 0.0 if abs(z[i]) < STATE_LIMIT else 1.0
    for i in range(q):
        bad += 0.0 if abs(f_prev[i]) < STATE_LIMIT else 1.0
    return w_prev if bad == 0.0 else np.nan

# The loop of a model with hinge holds is ``held_core._steps_held``: two loops, not one with a
# branch inside, which cost every bridge without hinges 40-50 % of its speed (measured,
# scripts/bench_simulator.py). Each entry point takes the model's hold flag ``held``
# (``layout.hold_flag``: None, or ``layout.HELD``, typed ``none`` or ``Literal[bool](True)``) and
# calls the loop under an ``if held is None:`` of its own body: numba prunes that branch by the
# argument's type before it inlines anything, so an entry point inlines, types and compiles only
# the loop its model needs (both in every entry point had made the first call on an empty cache
# 2-3x slower, issue 20). Not behind one inlined dispatcher: that would still inline both loops
# into it and prune only afterwards, and numba's inliner copies a callee's IR once per block,
# which was most of the untyped passes' time (cProfile of run_steps' untyped pipeline).


#: spacing of the per-chunk work rows of ``run_batch`` (no two threads write to one cache line)
CHUNK_STRIDE = 16


@njit(inline="always")
def work_row(work, t):  # pragma: no cover
    """Row ``t`` of the ``SolverWork`` rows ``work`` (views: nothing is allocated)."""
    return SolverWork(work.f[t], work.vhat[t], work.cap[t], work.zhat[t], work.mask[t],
                      work.rhs[t], work.sol[t])  # fmt: skip


@njit(inline="always")
def cache_row(cache, b):  # pragma: no cover
    """Row ``b`` of the ``SolverCache`` rows ``cache`` (views)."""
    return SolverCache(cache.lu[b], cache.piv[b], cache.mask[b], cache.m[b])


@njit(inline="always")
def hist_row(hist, t):  # pragma: no cover
    """Row ``t`` of the ``History`` rows ``hist`` (views)."""
    return History(hist.Z[t], hist.F[t], hist.S[t], hist.V[t], hist.iters[t], hist.G[t])


# Both entry points run the core without reference counting (``_nrt=False``; the arrays are the
# caller's and nothing is allocated): with it, every array access through the inlined core's
# tuples cost atomic count updates, 2.5-3x the step itself (single bridge, isolated, Kobe).
# They take the records as plain tuples (``layout.plain``) and name them again inside
# (``StepModel(*mdl)``: free): numba's dispatcher types a plain tuple in C, a NamedTuple in
# Python, about 1.5 us more per record and call.
@njit(cache=True, _nrt=False)
def run_steps(mdl, held, z, f_prev, w_prev, status, v, w, cap_mult, hist, cache, work):  # fmt: skip
    """Advance one bridge ``w.size`` steps from ``z`` (updated in place with ``f_prev``,
    ``status`` and the sliding velocities ``v``).

    ``mdl`` is the ``StepModel``, ``held`` its hold flag (``layout.hold_flag``); ``w[k]`` is ag at
    the end of step k, ``cap_mult[k]`` the multipliers; the rows of the ``History`` ``hist`` receive
    the states, forces, status, sliding velocities and solver counts; ``cache`` is the bridge's
    ``SolverCache``, ``work`` its ``SolverWork`` (the records as plain tuples). Returns the last ag
    (the next call's ``w_prev``), or NaN if the state is out of range at the end.
    """
    m, h, c, wk = StepModel(*mdl), History(*hist), SolverCache(*cache), SolverWork(*work)
    if held is None:  # pruned by the type of held (see above)
        return _steps_plain(m, z, f_prev, w_prev, status, v, w, cap_mult, h, c, wk)
    return _steps_held(m, z, f_prev, w_prev, status, v, w, cap_mult, h, c, wk)


@njit(cache=True, _nrt=False)
def _batch_chunk(lo, hi, t, mdl, held, z, f_prev, w_prev, status, v, w, cap_mult, iters, cache,
                 hist, work):  # fmt: skip  # pragma: no cover
    """Bridges ``lo ... hi - 1`` of ``run_batch`` with the work rows ``t``."""
    m = StepModel(*mdl)
    c = SolverCache(*cache)
    h = hist_row(History(*hist), t)
    wk = work_row(SolverWork(*work), t)
    its = h.iters
    bad = 0
    for b in range(lo, hi):
        if held is None:  # pruned by the type of held (see above)
            wb = _steps_plain(m, z[b], f_prev[b], w_prev[b], status[b], v[b], w[b], cap_mult[b], h,
                              cache_row(c, b), wk)  # fmt: skip
        else:
            wb = _steps_held(m, z[b], f_prev[b], w_prev[b], status[b], v[b], w[b], cap_mult[b], h,
                             cache_row(c, b), wk)  # fmt: skip
        w_prev[b] = wb
        if wb != wb:  # NaN: out of range
            bad += 1
        total = 0
        for k in range(w.shape[1]):
            total += its[k]
        iters[b] += total
    return bad


@njit(cache=True, parallel=True)
def run_batch(mdl, held, z, f_prev, w_prev, status, v, w, cap_mult, iters, cache, n_chunks, hist,
              work):  # fmt: skip
    """Advance N bridges of one model ``w.shape[1]`` steps each, in parallel over bridges.

    ``held`` is the model's hold flag (``layout.hold_flag``). Per bridge b: state ``z[b]``,
    ``f_prev[b]``, ``w_prev[b]`` (NaN if its state is out of range at the end), ``status[b]``,
    ``v[b]`` (updated in place), ag ``w[b, k]``, multipliers ``cap_mult[b, k]``, LU cache row ``b``
    of ``cache``; ``iters[b]`` sums the solver counts. The bridges are split into ``n_chunks``
    contiguous chunks (one per thread), chunk ``c`` using row ``c * CHUNK_STRIDE`` of the
    ``History`` rows ``hist`` (each ``(rows, >= w.shape[1], ...)``) and of the ``SolverWork`` rows
    ``work``. Only the final state is kept. The records (``StepModel``, ``SolverCache``,
    ``History``, ``SolverWork``) as plain tuples. Returns the number of bridges whose state is out
    of range.
    """
    nb = z.shape[0]
    bad = 0
    for c in prange(n_chunks):
        bad += _batch_chunk(c * nb // n_chunks, (c + 1) * nb // n_chunks, c * CHUNK_STRIDE, mdl, held, z,
                            f_prev, w_prev, status, v, w, cap_mult, iters, cache, hist, work)  # fmt: skip
    return bad
