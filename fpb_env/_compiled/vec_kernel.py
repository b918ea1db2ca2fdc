"""The compiled step of N bridges of one model: ``vec_step``, the core of the vector env.

One call does a whole control step of every bridge, in parallel over the bridges (numba
``prange``): the action mapping (``env_kernels._prepare``), the exact shear-balance steps
(``kernel._steps``, the core of ``kernel.run_steps``), the observation, reward terms and
running peaks (``env_kernels._measure``, the single env's own), termination and truncation. Each
bridge gets bit for bit the floating-point values of the single env (the same functions on
the same states); ``tests/test_vector_env.py`` checks it. No episode histories are kept.

Speed. A call of a compiled function costs two atomic reference-count updates per array
argument (and per array view made); that dominated the vector step (and makes threads contend
for the shared arrays' counters). So ``_chunk``, the step of a chunk of bridges, is compiled
without reference counting (``_nrt=False``: it allocates nothing; the arrays belong to the
caller), and what it calls is inlined into it (``inline="always"``: ``_one``, the step of one
bridge, ``_steps``, ``_measure`` and, from their own Python source, ``env_kernels._prepare``,
``shear_balance.solve_box``), their arguments grouped in tuples (CPython
passes a call of more than 30 arguments as ``*args``, which numba cannot inline). ``_chunk``
itself is not inlined into ``vec_step``: numba 0.68 drops a statement when it does. A call
passes the tuples by value (about 100 ns), hence one call per chunk, not per bridge: 1.3x
faster at N = 256. The bridges are split into one chunk per row of the work arrays (``prange``
over the chunks), so each thread has its own work arrays, which stay in cache; the rows are
``THREAD_STRIDE`` apart, so no two threads write to one cache line. (Not
``numba.get_thread_id()`` for the row: cached, it fails to link when reloaded, numba 0.68.)
Both functions are cached. ``shear_balance._paper_step`` allocates and sets ``_nrt=True``
itself: a callee inherits ``_nrt=False`` from its caller otherwise.

Numba's cache keys a function by its own file only, and these inline code from
``kernel.py``, ``shear_balance.py`` and ``env_kernels.py``: ``fpb_env._compiled._guard`` drops the
package's cache files on import when any compiled source changed.

Units: SI (forces N, displacements m, ag m/s^2); see ``env_kernels._post`` for ``out``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .env_kernels import _measure, _prepare
from .kernel import _steps

THREAD_STRIDE = 128  # row spacing of the per-thread work arrays: no false sharing
N_OUT = 11  # entries of a step's ``out`` row, as in ``env_kernels._post``
#: rows of ``vec_step``'s ``info`` matrix: the per-step ``info`` keys of ``FPBBridgeEnv``
INFO_KEYS = ("time", "reward_shear", "reward_disp", "reward_force", "reward_action",
             "reward_termination", "pier_shear_kN", "deck_disp_cm", "device_force_kN",
             "abutment_force_kN", "max_sliding_cm")  # fmt: skip


# the same functions (their Python source), inlined where they are called
_prepare_i = njit(inline="always")(_prepare.py_func)


@njit(inline="always")
def _one(b, t, active, actions, ctl, mats, prog, st, res, work, prm, max_steps):  # pragma: no cover
    """One control step of bridge ``b`` (see ``vec_step``); returns 1 if its episode ended."""
    reward, term, trunc, done, info = res
    if not active[b]:
        for i in range(info.shape[0]):
            info[i, b] = 0.0
        reward[b] = 0.0
        term[b] = False
        trunc[b] = False
        return 0
    ctrl, lo, hi, decay, max_step = ctl
    (a_prev, level, z, f, w_prev, status, v, ag, k, n_ctrl, lu, piv, cmask, cm, obs, peak, nbuf,
     nptr) = st  # fmt: skip
    w_cap, w_Zk, w_Zp, w_F, w_S, w_V, w_its, w_y, w_out, w_q, w_n, w_b = work
    ob = w_out[t]
    cb = w_cap[t]
    _prepare_i(actions[b], a_prev[b], level[b], ctrl, lo, hi, decay, max_step, cb, ob)
    sub = cb.shape[0]
    off = k[b] * sub
    agb = ag[b]
    wt = w_q[t]
    w_prev[b] = _steps(mats, z[b], f[b], w_prev[b], status[b], v[b], agb[off + 1 : off + 1 + sub],
                       cb, w_Zk[t], w_F[t], w_S[t], w_V[t], w_its[t], lu[b], piv[b], cmask[b],
                       cm[b], (wt[0], wt[1], wt[2], w_n[t], w_b[t], wt[3], wt[4]))  # fmt: skip
    _measure(prog, w_Zk[t], w_Zp[t], w_F[t], w_V[t], w_S[t], cb, agb, off, a_prev[b],
                    w_y[t], obs[b], ob, peak[b])  # fmt: skip
    if prm[3] > 0.0:  # observation noise: the next row of this bridge's block
        row = nptr[b]
        for i in range(nbuf.shape[2]):
            obs[b, i] += prm[3] * nbuf[b, row, i]
        nptr[b] = row + 1
    kb = k[b] + 1
    k[b] = kb
    te = ob[4] > prm[0]
    tr = kb >= n_ctrl[b] and not te
    if kb >= max_steps:  # the registration's TimeLimit safety cap
        tr = True
    r_term = -prm[1] if te else 0.0
    reward[b] = ob[10] + r_term
    term[b] = te
    trunc[b] = tr
    info[0, b] = kb * prm[2]
    for i in range(4):
        info[1 + i, b] = ob[6 + i]
        info[6 + i, b] = ob[i]
    info[5, b] = r_term
    info[10, b] = ob[4] * 100.0
    if te or tr:
        done[b] = True
        return 1
    return 0


@njit(cache=True, _nrt=False)
def _chunk(lo, hi, t, active, actions, ctl, mats, prog, st, res, work, prm, max_steps):  # pragma: no cover
    """Bridges ``lo ... hi - 1`` with the work row ``t``: one call per chunk, not per bridge
    (a call passes the argument tuples by value: ~100 ns a bridge); returns the episodes ended."""
    ended = 0
    for b in range(lo, hi):
        ended += _one(b, t, active, actions, ctl, mats, prog, st, res, work, prm, max_steps)
    return ended


@njit(cache=True, parallel=True)
def vec_step(parallel, active, actions, ctl, mats, prog, st, res, work, prm,
             max_steps):  # fmt: skip  # pragma: no cover
    """One control step of every bridge ``b`` with ``active[b]`` (inactive ones get zero
    ``info``, reward and flags), over numba threads if ``parallel``.

    ``actions`` (N, n_act); ``ctl = (ctrl, lo, hi, decay, max_step)`` the action map;
    ``mats`` the stepper's matrices and friction law (``Stepper._mats``, ``_law``, ``_code``);
    ``prog`` from ``env_kernels.measure_program``; per bridge ``st = (a_prev, level, z, f, w_prev, status,
    v, ag, k, n_ctrl, lu, piv, cmask, cm, obs, peak, nbuf, nptr)``: actuator state, stepper
    state and LU cache, ag on the dt grid (entry 0 at t = 0), control-step counter and episode
    length, the float32 observation, the running peaks, and the standard normal noise drawn
    ahead (row ``nbuf[b, nptr[b]]``, times ``prm[3]``, is added to the first ``nbuf.shape[2]``
    entries, the sensors); results ``res = (reward, term, trunc, done, info)`` (``done[b]`` set
    when the episode ends, column ``b`` of ``info`` the rows ``INFO_KEYS``); per-thread work
    arrays ``work = (cap, Zk, Zp, Fs, Ss, Vs, its, y, out, wq, wn, wb)`` (row ``t`` for the
    chunk ``t / THREAD_STRIDE``; ``_chunk`` gets ``t``); ``prm =
    (displacement capacity [m], termination penalty, control_dt [s], noise std)``;
    ``max_steps`` the TimeLimit cap.

    Returns the number of episodes that ended, or -1, stepping nothing, if an entry of
    ``actions`` is not finite.
    """
    nb = active.size
    for b in range(nb):
        for i in range(actions.shape[1]):
            if not np.isfinite(actions[b, i]):
                return -1
    ended = 0
    if parallel:  # one chunk of bridges per row of the work arrays
        n_chunks = work[0].shape[0] // THREAD_STRIDE
        for c in prange(n_chunks):
            ended += _chunk(c * nb // n_chunks, (c + 1) * nb // n_chunks, c * THREAD_STRIDE, active,
                            actions, ctl, mats, prog, st, res, work, prm, max_steps)  # fmt: skip
    else:  # no thread hand-off for a few bridges
        ended = _chunk(0, nb, 0, active, actions, ctl, mats, prog, st, res, work, prm, max_steps)
    return ended
