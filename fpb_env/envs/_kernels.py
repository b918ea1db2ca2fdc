"""Compiled (numba) kernels of the single env: action mapping, observation, reward, peaks.

``_prepare`` maps an action to the capacity multipliers of the substeps (clip, actuator lag,
rate limit); ``_post`` copies a control step into the episode buffers (``_record``) and computes
the observation, the reward terms and the running peaks (``_measure``); both are inlined into
``_post`` (one compiled function, as before the split). ``FPBBridgeEnv`` calls
them around ``Stepper.advance``; the vector env's ``_vec_kernel.vec_step`` inlines
``_prepare`` and does what ``_measure`` does by fewer operations.

Units: SI (forces N, displacements m, ag m/s^2); ``out`` reports kN and cm as documented in
``_post``. State ``z = [q; q_dot]`` physical.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _prepare(action, a_prev, level, ctrl, lo, hi, decay, max_step, cap, out):  # pragma: no cover
    """Clip ``action``, run the actuators over the substeps and fill ``cap`` (substeps, q).

    Returns False, changing nothing, if an entry of ``action`` is not finite.
    """
    n_act = action.size
    for i in range(n_act):
        if not np.isfinite(action[i]):
            return False
    change = 0.0
    for i in range(n_act):
        a = min(1.0, max(-1.0, action[i]))
        change += abs(a - a_prev[i])
        a_prev[i] = a
    out[5] = 0.5 * change / n_act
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
def _measure(Zs, Fs, Vs, Ss, cap, ag, off, outputs, prow, lin, law, ip, fp, okind, oidx, oscale,
             a_prev, y, obs, out, peak):  # fmt: skip  # pragma: no cover
    """Observation, reward terms and running peaks of one control step (see ``_post``).

    Reads the physical displacements ``Zs[k, :n]`` of every substep and the full state of the
    last one only.
    """
    sub = cap.shape[0]
    n2 = Zs.shape[1]
    n = n2 // 2
    q = Fs.shape[1]
    n_piers, n_ar, dev = ip[0], ip[1], ip[2]
    n_pr = prow.size
    n_lin = lin.shape[0]
    shear = 0.0
    disp = 0.0
    fdev = 0.0
    fab = 0.0
    slide = 0.0
    for k in range(sub):
        for i in range(n_pr):
            row = prow[i]
            s = 0.0
            for j in range(n):
                s += outputs[row, j] * Zs[k, j]
            y[i] = s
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
    for i in range(n_lin):
        s = lin[i, n2 + q] * ag[off + sub]
        for j in range(n2):
            s += lin[i, j] * Zs[last, j]
        for j in range(q):
            s += lin[i, n2 + j] * Fs[last, j]
        y[n_pr + i] = s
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


@njit(cache=True)
def _post(Zs, Fs, Vs, Ss, its, cap, ag, off, X, S, It, outputs, prow, lin, law, ip, fp,
          okind, oidx, oscale, a_prev, y, obs, out, peak):  # fmt: skip  # pragma: no cover
    """Copy one control step into the episode buffers; observation, reward terms, peaks.

    Every substep evaluates the rows ``prow`` of ``outputs`` (VP, MP, DP, DB of each pier, then
    the abutment-force rows) on ``q`` and updates the running episode peaks ``peak`` (|VP|,
    |MP|, |DP|, |DB|, |DB - DP| per pier, |AR|, |FD|: the quantities of
    ``SimulationResult.peaks``). ``out``: 0 max pier shear [kN], 1 max DB [cm], 2 max |device
    force| [kN], 3 max |abutment force| [kN], 4 max |DB - DP| [m] of the step, 5 action change
    (from ``_prepare``), 6-9 signed reward terms (shear, disp, force, action), 10 their sum.
    """
    _record(Zs, Fs, Vs, Ss, its, cap, off, X, S, It)
    _measure(Zs, Fs, Vs, Ss, cap, ag, off, outputs, prow, lin, law, ip, fp, okind, oidx, oscale,
             a_prev, y, obs, out, peak)  # fmt: skip
