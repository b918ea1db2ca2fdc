"""Compiled (numba) kernels of the envs: action mapping, observation, reward, peaks.

``_prepare`` maps an action to the capacity multipliers of the substeps (clip, actuator lag,
rate limit; the ``layout.ActionMap``); ``_measure`` computes the observation and the running
peaks of a control step from the stepper's own (modal) states, by the ``layout.MeasureProgram``
of ``measure_program``; ``_reward_terms`` is the one place the reward terms are computed,
``_finish`` the one place of the episode end, the reward and the step info, ``add_noise`` of the
observation noise. ``_post`` also copies the step into the episode buffers (``_record``).
``FPBBridgeEnv`` calls ``_prepare`` and ``_post`` around ``Stepper.advance``; the vector env's
``vec_kernel.vec_step`` inlines ``_prepare``, ``_measure`` and ``_finish``, so both envs compute
the same values by the same operations. The slots of ``out``, the observation kinds, the peak
blocks and the info rows are the named constants of ``layout``.

Units: SI (forces N, displacements m, ag m/s^2); ``out`` reports kN and cm as documented in
``_post``. Recorded states ``z = [q; q_dot]`` physical.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .layout import (
    INFO_RAW,
    INFO_SLIDING,
    INFO_TERMINATION,
    INFO_TERMS,
    INFO_TIME,
    N_TERMS,
    OBS_ACT,
    OBS_AG,
    OBS_FORCE,
    OBS_LIN,
    OBS_PEAK,
    OBS_RATIO,
    OBS_STUCK,
    OBS_VEL,
    OUT_ABUTMENT,
    OUT_ACTION_CHANGE,
    OUT_DISP,
    OUT_FORCE,
    OUT_REWARD,
    OUT_SHEAR,
    OUT_SLIDING,
    OUT_TERMS,
    PEAK_AR_BLOCK,
    PEAK_DB,
    PEAK_DP,
    PEAK_FD_OFFSET,
    PEAK_MP,
    PEAK_REF_OFFSET,
    PEAK_SLIDING,
    PEAK_VP,
    TERM_ACTION,
    TERM_DISP,
    TERM_FORCE,
    TERM_SHEAR,
    ActionMap,
    EpisodeParams,
    MeasureProgram,
)
from .linalg import _mul


@njit(cache=True)
def _prepare(action, a_prev, level, amap, cap, out):  # pragma: no cover
    """Clip ``action``, run the actuators of the ``ActionMap`` ``amap`` over the substeps and
    fill ``cap`` (substeps, q); ``out[OUT_ACTION_CHANGE]`` gets the action change.

    Returns False, changing nothing, if an entry of ``action`` is not finite.
    """
    am = ActionMap(*amap)  # the record, from itself or from its plain tuple
    ctrl, lo, hi, decay, max_step = am.ctrl, am.lo, am.hi, am.decay, am.max_step
    n_act = action.size
    for i in range(n_act):
        if not np.isfinite(action[i]):
            return False
    change = 0.0
    for i in range(n_act):
        a = min(1.0, max(-1.0, action[i]))
        change += abs(a - a_prev[i])
        a_prev[i] = a
    out[OUT_ACTION_CHANGE] = 0.5 * change / n_act
    sub, q = cap.shape
    for j in range(q):
        c = ctrl[j]
        if c < 0:
            for k in range(sub):
                cap[k, j] = lo[j]
            continue
        target = 0.5 * (a_prev[c] + 1.0)
        s = level[j]
        for k in range(sub):
            s_new = target + (s - target) * decay  # exact first-order lag over one substep
            if s_new - s > max_step:
                s_new = s + max_step
            elif s - s_new > max_step:
                s_new = s - max_step
            s = s_new
            cap[k, j] = lo[j] + s * (hi[j] - lo[j])
        level[j] = s
    return True


@njit(inline="always")
def _record(Zs, Fs, Vs, Ss, its, cap, off, X, S, It):  # pragma: no cover
    """Copy the substeps of one control step into rows ``off + 1 ...`` of the episode buffers
    ``X = [z, f, v, cap]``, ``S`` (status) and ``It`` (solver counts)."""
    sub = cap.shape[0]
    n2 = Zs.shape[1]
    q = Fs.shape[1]
    for k in range(sub):
        r = off + 1 + k
        for j in range(n2):
            X[r, j] = Zs[k, j]
        for j in range(q):
            X[r, n2 + j] = Fs[k, j]
            X[r, n2 + q + j] = Vs[k, j]
            X[r, n2 + 2 * q + j] = cap[k, j]
            S[r, j] = Ss[k, j]
        It[r - 1] = its[k]
    if off == 0:
        for j in range(q):
            X[0, n2 + 2 * q + j] = cap[0, j]


@njit(inline="always")
def _rows4(M4, z, off, n, sel, dst):  # pragma: no cover
    """``dst[sel[i]] = sum_j M[i, j] z[off + j]`` with ``M`` in blocks of four rows (``M4[b, j, r]``
    is row ``4 b + r``; padding past ``sel.size``): four independent sums in registers, each in
    ascending j from 0.0."""
    m = sel.size
    for blk in range(M4.shape[0]):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for j in range(n):
            zj = z[off + j]
            a0 += M4[blk, j, 0] * zj
            a1 += M4[blk, j, 1] * zj
            a2 += M4[blk, j, 2] * zj
            a3 += M4[blk, j, 3] * zj
        r = 4 * blk
        dst[sel[r]] = a0
        if r + 1 < m:
            dst[sel[r + 1]] = a1
        if r + 2 < m:
            dst[sel[r + 2]] = a2
        if r + 3 < m:
            dst[sel[r + 3]] = a3


@njit(inline="always")
def _measure(prog, zk, Zs, Fs, Vs, Ss, cap, ag, off, a_prev, y, obs, out, peak):  # pragma: no cover
    """Observation, raw step maxima, reward terms and running peaks of one control step (see
    ``_post``), from the stepper's own states ``zk`` (modal, or physical when ``prog.convert``
    is False).

    Every substep: the output rows ``y[:n_pr] = Om zk[k, :n]`` (``Om = outputs[prow] T``, the
    rows mapped to the stepper's coordinates), four rows at a time in registers (``Om4``:
    independent sums, not one latency-bound chain per row; each still adds its products in
    ascending column order from 0.0). The last substep: the physical entries that
    ``lin`` reads, displacements ``dsel`` and velocities ``vsel``, into ``Zs[last]`` from the
    rows ``T[dsel, :n]`` and ``T[vsel, n:]`` of the map ``T`` (``Td``, ``Tv``: blocks of four rows,
    the same sums), then ``lin`` over its nonzeros (CSR). ``prog`` is the ``MeasureProgram`` of
    ``measure_program``; the single env and the vector env both run this function.
    """
    pg = MeasureProgram(*prog)  # the record, from itself or from its plain tuple
    orow, lptr, lcol, lval, okind, oidx, oscale, law = (pg.orow, pg.lptr, pg.lcol, pg.lval, pg.okind,
                                                        pg.oidx, pg.oscale, pg.law)  # fmt: skip
    n_pr = orow.size
    sub = cap.shape[0]
    n2 = zk.shape[1]
    n = n2 // 2
    n_piers, n_ar, dev = pg.n_piers, pg.n_abutment, pg.device
    i_ar = PEAK_AR_BLOCK * n_piers
    i_fd = i_ar + PEAK_FD_OFFSET
    n_lin = lptr.size - 1
    shear = 0.0
    disp = 0.0
    fdev = 0.0
    fab = 0.0
    slide = 0.0
    m_vp0, m_db0 = _max2(peak, n_piers)
    m_f0 = peak[i_fd]
    for k in range(sub):
        _rows4(pg.Om4, zk[k], 0, n, orow, y)
        for i in range(n_piers):  # y holds VP, MP, DP, DB of each pier, then the AR rows
            vp = abs(y[i])
            mp = abs(y[n_piers + i])
            dp = y[2 * n_piers + i]
            db = y[3 * n_piers + i]
            sl = abs(db - dp)
            shear = max(shear, vp)
            disp = max(disp, abs(db))
            slide = max(slide, sl)
            peak[PEAK_VP * n_piers + i] = max(peak[PEAK_VP * n_piers + i], vp)
            peak[PEAK_MP * n_piers + i] = max(peak[PEAK_MP * n_piers + i], mp)
            peak[PEAK_DP * n_piers + i] = max(peak[PEAK_DP * n_piers + i], abs(dp))
            peak[PEAK_DB * n_piers + i] = max(peak[PEAK_DB * n_piers + i], abs(db))
            peak[PEAK_SLIDING * n_piers + i] = max(peak[PEAK_SLIDING * n_piers + i], sl)
        for i in range(n_ar):
            fa = abs(y[4 * n_piers + i])
            fab = max(fab, fa)
            peak[i_ar] = max(peak[i_ar], fa)
        if dev >= 0:
            fd = abs(Fs[k, dev])
            fdev = max(fdev, fd)
            peak[i_fd] = max(peak[i_fd], fd)
    last = sub - 1
    Z = Zs if pg.convert else zk
    if pg.convert:
        _rows4(pg.Td, zk[last], 0, n, pg.dsel, Zs[last])
        _rows4(pg.Tv, zk[last], n, n, pg.vsel, Zs[last])
    for i in range(n_lin):
        acc = pg.lag[i] * ag[off + sub]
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
        if kind == OBS_LIN:
            val = y[n_pr + j]
        elif kind == OBS_VEL:
            val = Vs[last, j]
        elif kind == OBS_RATIO:
            vj = Vs[last, j]
            # mu(|v|); mu(0) = mu_min without the exponential (a stuck element)
            mu = law[2, j] if vj == 0.0 else law[1, j] - (law[1, j] - law[2, j]) * np.exp(-law[3, j] * abs(vj))
            c = cap[last, j] * law[0, j] * mu
            val = Fs[last, j] / c if c > 0.0 else 0.0
        elif kind == OBS_STUCK:
            val = 1.0 if Ss[last, j] == 0 else 0.0
        elif kind == OBS_FORCE:
            val = Fs[last, j]
        elif kind == OBS_AG:
            val = ag[off + sub]
        elif kind == OBS_ACT:
            val = a_prev[j]
        elif kind == OBS_PEAK:
            val = peak[i_ar + j - PEAK_AR_BLOCK]
            if j < PEAK_AR_BLOCK:
                val = 0.0
                for p in range(n_piers):
                    val = max(val, peak[j * n_piers + p])
        else:  # OBS_CAP
            val = cap[last, j]
        obs[i] = val * oscale[i]
    out[OUT_SHEAR] = shear / 1000.0
    out[OUT_DISP] = disp * 100.0
    out[OUT_FORCE] = fdev / 1000.0
    out[OUT_ABUTMENT] = fab / 1000.0
    out[OUT_SLIDING] = slide
    m_vp, m_db = _max2(peak, n_piers)
    _reward_terms(pg, shear, disp, fdev, m_vp - m_vp0, m_db - m_db0, peak[i_fd] - m_f0,
                  peak, i_ar + PEAK_REF_OFFSET, out)  # fmt: skip


@njit(inline="always")
def _max2(peak, n_piers):  # pragma: no cover
    """The running maxima over piers of |VP| and |DB| (blocks ``PEAK_VP``, ``PEAK_DB``)."""
    m_vp = 0.0
    m_db = 0.0
    for i in range(n_piers):
        m_vp = max(m_vp, peak[PEAK_VP * n_piers + i])
        m_db = max(m_db, peak[PEAK_DB * n_piers + i])
    return m_vp, m_db


@njit(inline="always")
def _reward_terms(prog, shear, disp, fdev, d_vp, d_db, d_f, peak, i_ref, out):  # pragma: no cover
    """The signed reward terms ``out[OUT_TERMS + TERM_*]`` and their sum ``out[OUT_REWARD]``:
    the one place the reward is computed.

    Dense: from the step maxima (SI) and the action change. Benchmark (``prog.benchmark``):
    ``-d x inv / 3`` of the increments ``d_vp``, ``d_db``, ``d_f`` of the running peaks
    (max over piers of |VP|, of |DB|, and |F_device|) times the episode's inverse references
    ``1 / VP_iso, 1 / DB_iso, 1 / F_hinged`` at ``peak[i_ref + TERM_*]`` (0: no term); no action
    term. The episode's return then telescopes to minus the mean criterion.
    """
    if prog.benchmark:
        out[OUT_TERMS + TERM_SHEAR] = -(d_vp * peak[i_ref + TERM_SHEAR]) / 3.0
        out[OUT_TERMS + TERM_DISP] = -(d_db * peak[i_ref + TERM_DISP]) / 3.0
        out[OUT_TERMS + TERM_FORCE] = -(d_f * peak[i_ref + TERM_FORCE]) / 3.0
        out[OUT_TERMS + TERM_ACTION] = 0.0
    else:
        w, s = prog.weights, prog.scales
        out[OUT_TERMS + TERM_SHEAR] = -w[TERM_SHEAR] * shear / s[TERM_SHEAR]
        out[OUT_TERMS + TERM_DISP] = -w[TERM_DISP] * disp / s[TERM_DISP]
        out[OUT_TERMS + TERM_FORCE] = -w[TERM_FORCE] * fdev / s[TERM_FORCE]
        out[OUT_TERMS + TERM_ACTION] = -w[TERM_ACTION] * out[OUT_ACTION_CHANGE]
    total = out[OUT_TERMS]
    for t in range(1, N_TERMS):  # in term order, as the sum was always formed
        total = total + out[OUT_TERMS + t]
    out[OUT_REWARD] = total


@njit(inline="always")
def _finish(out, kb, n_ctrl, params, info):  # pragma: no cover
    """Episode end, reward and step info of control step ``kb`` (1-based) of ``n_ctrl``, with
    the ``EpisodeParams`` ``params``; ``info`` (``N_INFO``, a column of the vector env's matrix)
    gets the rows ``INFO_*``. Returns (reward, terminated, truncated)."""
    ep = EpisodeParams(*params)  # the record, from itself or from its plain tuple
    te_cap = out[OUT_SLIDING] > ep.displacement_capacity
    # the benchmark reward: the end of the window ends the criterion (terminated, no bootstrap)
    te = te_cap or (ep.window_terminates and kb >= n_ctrl)
    tr = kb >= n_ctrl and not te
    if kb >= ep.max_steps:  # the registration's TimeLimit safety cap (vector env)
        tr = True
    r_term = -ep.termination_penalty if te_cap else 0.0
    info[INFO_TIME] = kb * ep.control_dt
    for t in range(N_TERMS):
        info[INFO_TERMS + t] = out[OUT_TERMS + t]
    info[INFO_TERMINATION] = r_term
    for i in range(OUT_ABUTMENT + 1):
        info[INFO_RAW + i] = out[i]
    info[INFO_SLIDING] = out[OUT_SLIDING] * 100.0
    return out[OUT_REWARD] + r_term, te, tr


@njit(cache=True, inline="always")
def add_noise(obs, std, draws):  # pragma: no cover
    """``obs[:draws.size] += std * draws``: the observation noise of a step or a reset (standard
    normal ``draws`` of the sensor entries; float32 ``obs``)."""
    for i in range(draws.size):
        obs[i] += std * draws[i]


@njit(cache=True)
def _post(Zp, zk, Zs, Fs, Vs, Ss, its, cap, ag, off, X, S, It, prog, a_prev, y, obs, out, peak,
          draws, kb, n_ctrl, ep, info):  # fmt: skip  # pragma: no cover
    """Copy one control step into the episode buffers; observation, reward terms, peaks, the
    noise ``draws`` (``add_noise``) and the episode end (``_finish``): returns (reward,
    terminated, truncated), ``info`` gets the step info rows. ``prog`` and ``ep`` (the
    ``EpisodeParams``) as plain tuples (``layout.plain``: a faster call).

    ``Zp`` the physical states of the substeps (recorded), ``zk`` the stepper's own (measured,
    ``Zs`` a work block of their shape). Every substep evaluates the rows ``prow`` of
    ``outputs`` (VP, MP, DP, DB of each pier, then the abutment-force rows) and updates the
    running episode peaks ``peak`` (|VP|, |MP|, |DP|, |DB|, |DB - DP| per pier, |AR|, |FD|: the
    quantities of ``SimulationResult.peaks``, blocks ``PEAK_*``). ``out``: the slots
    ``OUT_*`` of ``layout`` (step maxima in kN, cm and m, the action change, the signed reward
    terms and their sum).
    """
    _record(Zp, Fs, Vs, Ss, its, cap, off, X, S, It)
    _measure(prog, zk, Zs, Fs, Vs, Ss, cap, ag, off, a_prev, y, obs, out, peak)
    add_noise(obs, EpisodeParams(*ep).noise_std, draws)
    return _finish(out, kb, n_ctrl, ep, info)


def _csr(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row pointers, column indices (ascending) and values of the nonzeros of ``M``."""
    cols = [np.flatnonzero(row) for row in M]
    ptr = np.zeros(len(cols) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([c.size for c in cols])
    col = np.concatenate(cols).astype(np.int64) if cols else np.zeros(0, dtype=np.int64)
    val = np.concatenate([row[c] for row, c in zip(M, cols, strict=True)]) if cols else np.zeros(0)
    return ptr, col, val


def measure_program(to_phys, outputs, prow, lin, law, ip, weights, scales, okind, oidx, oscale,
                    n_dof: int, q: int, benchmark: bool = False) -> MeasureProgram:  # fmt: skip
    """The ``MeasureProgram`` of ``_measure``: ``convert`` (the stepper is modal: ``to_phys`` is
    its map ``T = kron(I2, Phi)``, else None), ``Om4`` (the rows ``outputs[prow]`` in the
    stepper's coordinates, in blocks of four rows: ``Om4[b, j, r]`` is row ``4 b + r``, column
    ``j``; zero padding) with the entries ``orow = 0 ... n_pr - 1`` of ``y`` they fill, the
    physical entries ``lin`` reads (``dsel``, ``vsel``) with their blocks ``Td``, ``Tv`` of ``T``,
    ``lin`` in CSR form with its ground-acceleration column ``lag``, then ``law``, ``ip = (n_piers,
    n_abutment_rows, device or -1)``, the reward ``weights`` (``TERM_*``) and ``scales``, and
    the entries ``okind`` (``OBS_*``), ``oidx``, ``oscale``, and ``benchmark`` (the reward of
    ``_reward_terms``). ``_measure``'s ``y`` needs
    ``prow.size + lin.shape[0]`` entries."""
    n, n2 = n_dof, 2 * n_dof
    convert = to_phys is not None
    T = np.eye(n2) if to_phys is None else np.asarray(to_phys, dtype=float)
    if np.any(T[:n, n:]) or np.any(T[n:, :n]):  # positions from positions only
        raise ValueError("the stepper's modal-to-physical map must be block diagonal")
    O = np.ascontiguousarray(outputs[prow][:, :n], dtype=float)
    n_pr = O.shape[0]
    Omt = np.zeros((n, n_pr))
    _mul(np.ascontiguousarray(T[:n, :n].T), np.ascontiguousarray(O.T), Omt)  # (O T[:n, :n])'
    Om4 = _blocks4(Omt.T)
    L = np.ascontiguousarray(lin[:, : n2 + q])
    lptr, lcol, lval = _csr(L)
    dsel = np.unique(lcol[lcol < n]).astype(np.int64)
    vsel = np.unique(lcol[(lcol >= n) & (lcol < n2)]).astype(np.int64)
    Td = _blocks4(T[dsel, :n])
    Tv = _blocks4(T[vsel, n:])
    c = np.ascontiguousarray
    return MeasureProgram(
        convert=convert, Om4=Om4, orow=np.arange(n_pr), dsel=dsel, vsel=vsel, Td=Td, Tv=Tv,
        lptr=lptr, lcol=lcol, lval=lval, lag=c(lin[:, n2 + q]), law=c(law, dtype=float),
        n_piers=int(ip[0]), n_abutment=int(ip[1]), device=int(ip[2]),
        weights=c(weights, dtype=float), scales=c(scales, dtype=float),
        okind=c(okind, dtype=np.int64), oidx=c(oidx, dtype=np.int64), oscale=c(oscale, dtype=float),
        benchmark=bool(benchmark),
    )  # fmt: skip


def _blocks4(M: np.ndarray) -> np.ndarray:
    """``M`` (rows, n) in blocks of four rows, ``(ceil(rows / 4), n, 4)``, zero padded."""
    out = np.zeros(((M.shape[0] + 3) // 4, M.shape[1], 4))
    for i in range(M.shape[0]):
        out[i // 4, :, i % 4] = M[i]
    return out
