"""The compiled step of N bridges of one model: ``vec_step``, the core of the vector env.

One call does a whole control step of every bridge, in parallel over the bridges (numba
``prange``): the action mapping (``_kernels._prepare``), the exact shear-balance steps
(``_steps``: the loop of ``kernel.run_steps``), the modal-to-physical map and the observation,
reward terms and running peaks (``_measure_sparse``: ``_kernels._measure`` by fewer
operations), termination and truncation. Each bridge gets bit for bit the floating-point
values of the single env (leaving out exact-zero products changes no sum);
``tests/test_vector_env.py`` checks it. No episode histories are kept.

Speed. A call of a compiled function costs two atomic reference-count updates per array
argument (and per array view made), and ``kernel.run_steps`` makes several such calls per
step; that dominated the vector step (and makes threads contend for the shared arrays'
counters). So ``_one``, the step of one bridge, is compiled without reference counting
(``_nrt=False``: it allocates nothing; the arrays belong to the caller), and what it calls is
inlined into it (``inline="always"``: ``_steps``, ``_measure_sparse`` and, from their own
Python source, ``_kernels._prepare``, ``shear_balance.solve_box`` and ``_capacity``), their
arguments grouped in tuples (CPython passes a call of more than 30 arguments as ``*args``,
which numba cannot inline). ``_one`` itself is not inlined into ``vec_step``: numba 0.68 drops
a statement when it does. The bridges are split into one chunk per row of the work arrays
(``prange`` over the chunks), so each thread has its own work arrays, which stay in cache; the
rows are ``THREAD_STRIDE`` apart, so no two threads write to one cache line. About 2x faster
than plain calls. (Not ``numba.get_thread_id()`` for the row: cached, it fails to link when
reloaded, numba 0.68.) Both functions are cached. The solver's allocating functions
(``shear_balance._lu_factor``, ``_paper_step``) set ``_nrt=True`` themselves: a callee
inherits ``_nrt=False`` from its caller otherwise.

Units: SI (forces N, displacements m, ag m/s^2); see ``_kernels._post`` for ``out``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..kernel import _steps
from ._kernels import _prepare

THREAD_STRIDE = 128  # row spacing of the per-thread work arrays: no false sharing
N_OUT = 11  # entries of a step's ``out`` row, as in ``_kernels._post``
#: rows of ``vec_step``'s ``info`` matrix: the per-step ``info`` keys of ``FPBBridgeEnv``
INFO_KEYS = ("time", "reward_shear", "reward_disp", "reward_force", "reward_action",
             "reward_termination", "pier_shear_kN", "deck_disp_cm", "device_force_kN",
             "abutment_force_kN", "max_sliding_cm")  # fmt: skip


# the same functions (their Python source), inlined where they are called
_prepare_i = njit(inline="always")(_prepare.py_func)


@njit(inline="always")
def _measure_sparse(prog, zk, Zs, Fs, Vs, Ss, cap, ag, off, a_prev, y, obs, out,
                    peak):  # fmt: skip  # pragma: no cover
    """``_measure`` from the stepper's (modal) states ``zk``: the same values by fewer
    operations. Row ``i`` of the physical map ``T`` is summed over columns ``tlo[i]`` to
    ``thi[i]`` only (its nonzero span), the output rows ``outputs[prow]`` and ``lin`` over their
    nonzeros (CSR), the other terms in the same order; leaving out exact-zero products changes
    no sum. Only the physical entries read are formed: the displacements ``dsel`` every
    substep, the velocities ``vsel`` at the last one (``convert`` False: ``zk`` is physical and
    is read directly). ``prog`` is ``sparse_program``'s tuple."""
    (convert, dsel, vsel, T, tlo, thi, optr, ocol, oval, lptr, lcol, lval, lag, law, ip, fp,
     okind, oidx, oscale) = prog  # fmt: skip
    sub = cap.shape[0]
    n2 = zk.shape[1]
    n_piers, n_ar, dev = ip[0], ip[1], ip[2]
    n_pr = optr.size - 1
    n_lin = lptr.size - 1
    Z = Zs if convert else zk
    shear = 0.0
    disp = 0.0
    fdev = 0.0
    fab = 0.0
    slide = 0.0
    for k in range(sub):
        if convert:
            for ii in range(dsel.size):
                i = dsel[ii]
                acc = 0.0
                for j in range(tlo[i], thi[i]):
                    acc += T[i, j] * zk[k, j]
                Zs[k, i] = acc
        for i in range(n_pr):
            acc = 0.0
            for p in range(optr[i], optr[i + 1]):
                acc += oval[p] * Z[k, ocol[p]]
            y[i] = acc
        for i in range(n_piers):
            vp = abs(y[i])
            mp = abs(y[n_piers + i])
            dp = y[2 * n_piers + i]
            db = y[3 * n_piers + i]
            sl = abs(db - dp)
            shear = max(shear, vp)
            disp = max(disp, abs(db))
            slide = max(slide, sl)
            peak[i] = max(peak[i], vp)
            peak[n_piers + i] = max(peak[n_piers + i], mp)
            peak[2 * n_piers + i] = max(peak[2 * n_piers + i], abs(dp))
            peak[3 * n_piers + i] = max(peak[3 * n_piers + i], abs(db))
            peak[4 * n_piers + i] = max(peak[4 * n_piers + i], sl)
        for i in range(n_ar):
            fa = abs(y[4 * n_piers + i])
            fab = max(fab, fa)
            peak[5 * n_piers] = max(peak[5 * n_piers], fa)
        if dev >= 0:
            fd = abs(Fs[k, dev])
            fdev = max(fdev, fd)
            peak[5 * n_piers + 1] = max(peak[5 * n_piers + 1], fd)
    last = sub - 1
    if convert:
        for ii in range(vsel.size):
            i = vsel[ii]
            acc = 0.0
            for j in range(tlo[i], thi[i]):
                acc += T[i, j] * zk[last, j]
            Zs[last, i] = acc
    for i in range(n_lin):
        acc = lag[i] * ag[off + sub]
        for p in range(lptr[i], lptr[i + 1]):
            j = lcol[p]
            if j < n2:
                acc += lval[p] * Z[last, j]
            else:
                acc += lval[p] * Fs[last, j - n2]
        y[n_pr + i] = acc
    for i in range(obs.size):
        kind = okind[i]
        j = oidx[i]
        if kind == 0:
            val = y[n_pr + j]
        elif kind == 1:
            val = Vs[last, j]
        elif kind == 2:
            mu = law[1, j] - (law[1, j] - law[2, j]) * np.exp(-law[3, j] * abs(Vs[last, j]))
            c = cap[last, j] * law[0, j] * mu
            val = Fs[last, j] / c if c > 0.0 else 0.0
        elif kind == 3:
            val = 1.0 if Ss[last, j] == 0 else 0.0
        elif kind == 4:
            val = Fs[last, j]
        elif kind == 5:
            val = ag[off + sub]
        else:
            val = a_prev[j]
        obs[i] = val * oscale[i]
    out[0] = shear / 1000.0
    out[1] = disp * 100.0
    out[2] = fdev / 1000.0
    out[3] = fab / 1000.0
    out[4] = slide
    out[6] = -fp[0] * shear / fp[4]
    out[7] = -fp[1] * disp / fp[5]
    out[8] = -fp[2] * fdev / fp[6]
    out[9] = -fp[3] * out[5]
    out[10] = out[6] + out[7] + out[8] + out[9]


@njit(cache=True, _nrt=False)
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
    _measure_sparse(prog, w_Zk[t], w_Zp[t], w_F[t], w_V[t], w_S[t], cb, agb, off, a_prev[b],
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


@njit(cache=True, parallel=True)
def vec_step(parallel, active, actions, ctl, mats, prog, st, res, work, prm,
             max_steps):  # fmt: skip  # pragma: no cover
    """One control step of every bridge ``b`` with ``active[b]`` (inactive ones get zero
    ``info``, reward and flags), over numba threads if ``parallel``.

    ``actions`` (N, n_act); ``ctl = (ctrl, lo, hi, decay, max_step)`` the action map;
    ``mats`` the stepper's matrices and friction law (``Stepper._mats``, ``_law``, ``_code``);
    ``prog`` from ``sparse_program``; per bridge ``st = (a_prev, level, z, f, w_prev, status,
    v, ag, k, n_ctrl, lu, piv, cmask, cm, obs, peak, nbuf, nptr)``: actuator state, stepper
    state and LU cache, ag on the dt grid (entry 0 at t = 0), control-step counter and episode
    length, the float32 observation, the running peaks, and the standard normal noise drawn
    ahead (row ``nbuf[b, nptr[b]]``, times ``prm[3]``, is added to the first ``nbuf.shape[2]``
    entries, the sensors); results ``res = (reward, term, trunc, done, info)`` (``done[b]`` set
    when the episode ends, column ``b`` of ``info`` the rows ``INFO_KEYS``); per-thread work
    arrays ``work = (cap, Zk, Zp, Fs, Ss, Vs, its, y, out, wq, wn, wb)`` (row ``t`` for the
    chunk ``t / THREAD_STRIDE``; ``_one`` gets ``t``); ``prm =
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
            for b in range(c * nb // n_chunks, (c + 1) * nb // n_chunks):
                ended += _one(b, c * THREAD_STRIDE, active, actions, ctl, mats, prog, st, res,
                              work, prm, max_steps)  # fmt: skip
    else:  # no thread hand-off for a few bridges
        for b in range(nb):
            ended += _one(b, 0, active, actions, ctl, mats, prog, st, res, work, prm, max_steps)
    return ended


def _csr(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row pointers, column indices (ascending) and values of the nonzeros of ``M``."""
    cols = [np.flatnonzero(row) for row in M]
    ptr = np.zeros(len(cols) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([c.size for c in cols])
    col = np.concatenate(cols).astype(np.int64) if cols else np.zeros(0, dtype=np.int64)
    val = np.concatenate([row[c] for row, c in zip(M, cols, strict=True)]) if cols else np.zeros(0)
    return ptr, col, val


def sparse_program(env) -> tuple:
    """The observation program ``prog`` of ``vec_step`` for an ``FPBBridgeEnv``: the
    stepper's modal-to-physical map (``convert``, ``T`` and its nonzero spans), the physical
    entries read (``dsel``, ``vsel``), the output rows ``outputs[prow]`` and the obs map
    ``lin`` in CSR form with ``lin``'s ground-acceleration column ``lag``, then the env's
    ``law, ip, fp, okind, oidx, oscale``."""
    to_phys, outputs, prow, lin = env.stepper._to_phys, env._outputs, env._prow, env._lin
    n_dof, q = env.model.n_dof, env.model.n_friction
    n, n2 = n_dof, 2 * n_dof
    O = np.ascontiguousarray(outputs[prow][:, :n])
    L = np.ascontiguousarray(lin[:, : n2 + q])
    optr, ocol, oval = _csr(O)
    lptr, lcol, lval = _csr(L)
    used_d = np.union1d(ocol, lcol[lcol < n])
    used_v = lcol[(lcol >= n) & (lcol < n2)]
    convert = to_phys is not None
    T = np.ascontiguousarray(np.eye(n2) if to_phys is None else to_phys)
    nz = [np.flatnonzero(row) for row in T]
    tlo = np.array([c[0] if c.size else 0 for c in nz], dtype=np.int64)
    thi = np.array([c[-1] + 1 if c.size else 0 for c in nz], dtype=np.int64)
    return (convert, used_d.astype(np.int64), np.unique(used_v).astype(np.int64), T, tlo, thi,
            optr, ocol, oval, lptr, lcol, lval, np.ascontiguousarray(lin[:, n2 + q]), env._law,
            env._ip, env._fp, env._okind, env._oidx, env._oscale)  # fmt: skip
