"""Compiled reference runs of the benchmark reward: the peaks of R constant-capacity runs at once.

Each run r is one bridge (the ``StepModel`` ``mdl``) from rest, with ag ``w[r, 0 ... n[r]]``
(``w[r, 0]`` at t = 0, the step ends after it) and the constant capacity multipliers
``cap[r]``; it keeps no history, only three running peaks over the steps:

* ``out[r, 0]``: max over steps and piers of |VP| [N];
* ``out[r, 1]``: max over steps and piers of |DB| [m];
* ``out[r, 2]``: max over steps of |F| of the friction element ``device`` (0 without one) [N].

VP and DB are the output rows ``rows`` (``(n_dof, 2 n_piers)``: the VP rows, then the DB
rows, already in the stepper's own coordinates, so ``y = z[:n_dof] @ rows``). The runs are
split into ``n_chunks`` contiguous chunks run on threads; chunk ``c`` uses row
``c * CHUNK_STRIDE`` of the per-chunk scratch (state, capacity block, LU cache, ``History``
block and ``SolverWork``), so nothing is allocated per run. The stepping is ``kernel._steps_plain``
(or ``held_core._steps_held`` for a model with hinge holds), the one core of the simulator, the
batch and the envs. A run whose state leaves the range
gets ``out[r] = NaN`` (the caller raises).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

from .held_core import _steps_held
from .kernel import CHUNK_STRIDE, _steps_plain, cache_row, hist_row, work_row
from .layout import History, SolverCache, SolverWork, StepModel


@njit(cache=True, _nrt=False, nogil=True)
def _ref_chunk(lo, hi, t, mdl, held, w, n, cap, rows, n_piers, device, out, z, f, status, v,
               capb, cache, hist, work):  # fmt: skip  # pragma: no cover
    """Runs ``lo ... hi - 1`` of ``reference_peaks`` with the scratch rows ``t``."""
    m = StepModel(*mdl)
    c = cache_row(SolverCache(*cache), t)
    h = hist_row(History(*hist), t)
    wk = work_row(SolverWork(*work), t)
    zt, ft, st, vt, cb = z[t], f[t], status[t], v[t], capb[t]
    Z, F = h.Z, h.F
    block = Z.shape[0]
    nd, p = rows.shape[0], n_piers
    q = ft.size
    for r in range(lo, hi):
        for i in range(zt.size):
            zt[i] = 0.0
        for i in range(q):
            ft[i] = 0.0
            st[i] = 0
            vt[i] = 0.0
        c.lu[:] = 0.0  # as layout.clear_cache: a new run starts with no factorisation
        c.piv[:] = 0
        c.mask[:] = False
        c.m[0] = -1
        for k in range(block):
            for i in range(q):
                cb[k, i] = cap[r, i]
        w_prev = w[r, 0]
        vp = 0.0
        db = 0.0
        fd = 0.0
        k0 = 0
        while k0 < n[r]:
            kk = min(block, n[r] - k0)
            wk0 = w[r, k0 + 1 : k0 + 1 + kk]
            if held is None:  # pruned by the type of held (kernel: one loop per entry point)
                w_prev = _steps_plain(m, zt, ft, w_prev, st, vt, wk0, cb[:kk], h, c, wk)
            else:
                w_prev = _steps_held(m, zt, ft, w_prev, st, vt, wk0, cb[:kk], h, c, wk)
            if w_prev != w_prev:  # NaN: out of range
                break
            for k in range(kk):
                for j in range(2 * p):  # y_j = z[:nd] . rows[:, j]
                    s = 0.0
                    for i in range(nd):
                        s += Z[k, i] * rows[i, j]
                    if j < p:
                        vp = max(vp, abs(s))
                    else:
                        db = max(db, abs(s))
                if device >= 0:
                    fd = max(fd, abs(F[k, device]))
            k0 += kk
        if w_prev != w_prev:
            out[r, 0] = np.nan
            out[r, 1] = np.nan
            out[r, 2] = np.nan
        else:
            out[r, 0] = vp
            out[r, 1] = db
            out[r, 2] = fd
    return 0


def reference_peaks(mdl, held, w, n, cap, rows, n_piers, device, out, n_chunks, z, f, status, v,
                    capb, cache, hist, work):  # fmt: skip
    """The peaks ``out`` (R, 3) of R constant-capacity runs (see the module doc).

    ``mdl`` the ``StepModel``, ``held`` its hold flag (``layout.hold_flag``); ``w`` (R, >=
    max(n) + 1) ag [m/s^2]; ``n`` (R,) int64 steps per run; ``cap`` (R, q) multipliers; ``rows``
    (n_dof, 2 n_piers); ``device`` the friction element of the device force (-1: none);
    per-chunk scratch ``z`` (rows, 2n), ``f``, ``status`` (int8), ``v``, ``capb`` (rows, block,
    q), ``cache`` (``SolverCache`` rows), ``hist`` (``History`` rows of ``block`` steps) and
    ``work`` (``SolverWork`` rows), the records as plain tuples. The ``n_chunks`` chunks run on
    Python threads (``_ref_chunk`` releases the GIL): a reference run is a whole record, so a
    thread's start-up is nothing beside it, and a ``prange`` wrapper cost 10-30 s of compilation
    on a cold cache.
    """
    R = w.shape[0]
    n_chunks = max(1, min(int(n_chunks), R))
    args = (mdl, held, w, n, cap, rows, int(n_piers), int(device), out, z, f, status, v, capb, cache, hist, work)
    bounds = [(c * R // n_chunks, (c + 1) * R // n_chunks, c * CHUNK_STRIDE) for c in range(n_chunks)]
    if n_chunks == 1:
        _ref_chunk(*bounds[0], *args)
        return 0
    with ThreadPoolExecutor(max_workers=n_chunks) as pool:
        for fut in [pool.submit(_ref_chunk, *b, *args) for b in bounds]:
            fut.result()  # re-raises a chunk's exception
    return 0
