"""The model of the event-driven reference: record interpolant, capacity law, constant matrices and
the per-segment right-hand sides and events (see :mod:`fpb_env.analysis.reference`)."""

from __future__ import annotations

import bisect

import numpy as np
from scipy.linalg import cho_factor, cho_solve


def peak_abs(x) -> np.ndarray | float:
    """Peak absolute value over time (axis 0) of a history ``x`` (k,) or (k, ...)."""
    x = np.asarray(x, dtype=float)
    return np.max(np.abs(x), axis=0)


def piecewise_linear(t_rec, a_rec):
    """Fast scalar piecewise-linear interpolant of a record (held constant outside it).

    Returns a callable ``ag(t)`` [m/s^2] with attribute ``t_breaks`` (the sample times), which
    ``simulate_event_driven`` uses as ``t_breaks`` when none is given. Equal to ``np.interp``
    (to rounding) at a fraction of its per-call cost for scalar ``t``.
    """
    tr = np.asarray(t_rec, dtype=float)
    ar = np.asarray(a_rec, dtype=float)
    if tr.ndim != 1 or tr.shape != ar.shape or tr.size < 2 or np.any(np.diff(tr) <= 0):
        raise ValueError("t_rec must be increasing and a_rec of the same length (>= 2)")
    tl = tr.tolist()
    al = ar.tolist()
    slope = (np.diff(ar) / np.diff(tr)).tolist()
    t_first, t_last, a_first, a_last = tl[0], tl[-1], al[0], al[-1]
    nseg = len(tl) - 1

    def ag(t):
        t = float(t)
        if t <= t_first:
            return a_first
        if t >= t_last:
            return a_last
        i = min(bisect.bisect_right(tl, t) - 1, nseg - 1)
        return al[i] + slope[i] * (t - tl[i])

    ag.t_breaks = tr.copy()
    return ag


def capacity(v, W, mu_max, mu_min, a) -> np.ndarray:
    """Friction capacity ``W (mu_max - (mu_max - mu_min) exp(-a |v|))`` [N]."""
    v = np.asarray(v, dtype=float)
    return W * (mu_max - (mu_max - mu_min) * np.exp(-a * np.abs(v)))


def _as_vector(name: str, x, m: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(x, dtype=float), (m,)).copy()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


class _Model:
    """Constant matrices and the per-status right-hand sides."""

    def __init__(self, M, C, K, B, e, ag, W, mu_max, mu_min, a, force_tol):
        self.n = M.shape[0]
        self.m = B.shape[1]
        cf = cho_factor(M)
        self.Minv = cho_solve(cf, np.eye(self.n))
        self.B = B
        self.MiB = self.Minv @ B
        self.Mie = self.Minv @ e
        self.MiKC = np.hstack([self.Minv @ K, self.Minv @ C])  # qdd0 = Mie ag - MiKC @ [q, qd]
        self.ag = ag
        self.W, self.mu_max, self.mu_min, self.a = W, mu_max, mu_min, a
        self.dmu_W = W * (mu_max - mu_min)
        self.cap0 = W * mu_min
        self.active = (W * mu_max) > 0.0  # elements with zero capacity are frictionless
        self.force_tol = force_tol
        self.fscale = np.where(self.cap0 > 0, self.cap0, 1.0)

    def cap(self, v, idx):
        return self.W[idx] * self.mu_max[idx] - self.dmu_W[idx] * np.exp(-self.a[idx] * np.abs(v))

    def base_accel(self, t, y, L, sL):
        """Acceleration with f_S = 0 and the sliding forces of the elements L (signs sL)."""
        n = self.n
        qdd0 = self.Mie * self.ag(t) - self.MiKC @ y
        fL = np.zeros(0)
        if L.size:
            vL = self.B[:, L].T @ y[n:]
            fL = -sL * self.cap(vL, L)
            qdd0 = qdd0 + self.MiB[:, L] @ fL
        return qdd0, fL


class _Segment:
    """Right-hand side, forces and events for a fixed stuck set and sliding signs.

    With the stuck set S the Lagrange multipliers are eliminated once per segment:
    f_S = -A_S^-1 B_S^T q''_0 with A_S = B_S^T M^-1 B_S and q''_0 the acceleration without f_S,
    so q'' = P q''_0 with the projector P = I - M^-1 B_S A_S^-1 B_S^T. Both are linear in
    (ag, y, f_L), and their matrices are precomputed here.
    """

    def __init__(self, model: _Model, stuck: np.ndarray, sgn: np.ndarray):
        self.model = model
        self.stuck = stuck.copy()
        self.sgn = sgn.copy()
        mdl = model
        n = mdl.n
        self.n = n
        self.S = np.flatnonzero(stuck)
        self.L = np.flatnonzero(~stuck & mdl.active)
        self.sL = sgn[self.L].astype(float)
        L, S = self.L, self.S
        self.nL = L.size
        self.BL_T = mdl.B[:, L].T.copy()
        self.sWmax_L = self.sL * mdl.W[L] * mdl.mu_max[L]
        self.sdW_L = self.sL * mdl.dmu_W[L]
        self.a_L = mdl.a[L].copy()
        MiB_L = mdl.MiB[:, L]
        if S.size:
            BS_T = mdl.B[:, S].T
            A_inv = np.linalg.pinv(BS_T @ mdl.MiB[:, S])
            G = A_inv @ BS_T  # f_S = -G q''_0
            P = np.eye(n) - mdl.MiB[:, S] @ G
            self.fS_e = -G @ mdl.Mie
            self.fS_y = G @ mdl.MiKC
            self.fS_L = -G @ MiB_L
        else:
            P = np.eye(n)
        self.Pe = P @ mdl.Mie
        self.PKC = P @ mdl.MiKC
        self.PBL = P @ MiB_L
        self._key = None
        self._fS = None
        self.event_elem = [j for j in range(mdl.m) if mdl.active[j]]
        self.pos_in_S = {int(j): i for i, j in enumerate(S)}
        self.events = [self._make_event(j) for j in self.event_elem]

    def _fL(self, yv):
        vL = self.BL_T @ yv
        return self.sdW_L * np.exp(-self.a_L * np.abs(vL)) - self.sWmax_L

    def rhs(self, t, y):
        ag = self.model.ag(t)
        qdd = self.Pe * ag - self.PKC @ y
        if self.nL:
            qdd += self.PBL @ self._fL(y[self.n :])
        return np.concatenate((y[self.n :], qdd))

    def stuck_forces(self, t, y):
        """Multipliers f_S at (t, y); single-entry cache (the event functions share it)."""
        key = (t, y.tobytes())
        if key != self._key:
            fS = self.fS_e * self.model.ag(t) + self.fS_y @ y
            if self.nL:
                fS += self.fS_L @ self._fL(y[self.n :])
            self._key, self._fS = key, fS
        return self._fS

    def accel(self, t, y):
        """Return (q'', f) at (t, y)."""
        f = np.zeros(self.model.m)
        if self.nL:
            f[self.L] = self._fL(y[self.n :])
        if self.S.size:
            f[self.S] = self.stuck_forces(t, y)
        return self.rhs(t, y)[self.n :], f

    def forces_batch(self, ts, Y):
        """Friction forces (m, k) at the times ts (k,) and states Y (2n, k)."""
        mdl = self.model
        f = np.zeros((mdl.m, ts.size))
        if self.nL:
            VL = self.BL_T @ Y[self.n :]
            fL = self.sdW_L[:, None] * np.exp(-self.a_L[:, None] * np.abs(VL))
            fL -= self.sWmax_L[:, None]
            f[self.L] = fL
        if self.S.size:
            agv = np.array([mdl.ag(float(t)) for t in ts], dtype=float)
            fS = self.fS_e[:, None] * agv[None, :] + self.fS_y @ Y
            if self.nL:
                fS += self.fS_L @ fL
            f[self.S] = fS
        return f

    def _make_event(self, j):
        mdl = self.model
        n = mdl.n
        if self.stuck[j]:
            limit = mdl.cap0[j] * (1.0 + 2.0 * mdl.force_tol)

            i = self.pos_in_S[j]

            def event(t, y):
                return limit - abs(self.stuck_forces(t, y)[i])
        else:
            col = mdl.B[:, j].copy()
            s = float(self.sgn[j])

            def event(t, y):
                return s * (col @ y[n:])

        event.terminal = True
        event.direction = -1.0
        return event
