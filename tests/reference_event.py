"""Independent event-driven reference solver for linear structures with friction elements.

This module is a test oracle. It deliberately does not import ``fpb_env``: it uses only numpy and
scipy, and it integrates the equations of motion with an adaptive high-order Runge-Kutta method
(``scipy.integrate.solve_ivp``), locating every stick/slip transition as a root of an event
function instead of stepping over it with a fixed time step.

Model (SI units: m, s, kg, N)
-----------------------------
    M q'' + C q' + K q = B f + e ag(t)

* ``q`` (n,): displacements relative to the ground [m]; ``M``, ``C``, ``K`` (n, n) symmetric,
  ``M`` positive definite.
* ``B`` (n, m): friction location matrix. Element ``j`` slides with the relative velocity
  ``v_j = (B^T q')_j`` [m/s], and its friction force ``f_j`` [N] enters the equation through column
  ``j`` of ``B``. By the principle of virtual work the same column maps velocities to ``v`` and
  the force ``f_j`` to nodal loads, so ``f . v`` is the power of the friction forces (never
  positive).
* ``e`` (n,): ground-load vector, e.g. ``-M r`` [kg]; ``ag(t)`` a callable [m/s^2].
* Capacity law (Mokha, Constantinou & Reinhorn 1990; Coulomb when ``mu_max == mu_min``)::

      cap_j(v) = W_j (mu_max_j - (mu_max_j - mu_min_j) exp(-a_j |v|))        [N]

  with ``W_j`` the normal load [N] and ``a_j`` the rate [s/m]. Breakaway (stick limit) is
  ``cap_j(0) = mu_min_j W_j``.

Sign conventions
----------------
* A sliding element (``v_j != 0``, or ``v_j = 0`` at an instant of a sliding phase with sign
  ``s_j``) carries ``f_j = -s_j cap_j(v_j)``: it opposes its own sliding velocity. Within one
  integration segment the sliding sign ``s_j`` of each element is fixed.
* A stuck element has ``v_j = 0`` and ``|f_j| <= cap_j(0)``. With the stuck set ``S`` the
  constraint ``B_S^T q' = 0`` holds, and the stuck forces ``f_S`` are the Lagrange multipliers
  that keep ``B_S^T q'' = 0``. At every right-hand-side evaluation::

      r      = e ag(t) - C q' - K q + B_L f_L          (L: sliding elements)
      (B_S^T M^-1 B_S) f_S = -B_S^T M^-1 r
      q''    = M^-1 (r + B_S f_S)

  (a pseudo-inverse is used if stuck columns of ``B`` are linearly dependent; the split of the
  stuck force between such elements is then the minimum-norm one, the motion is unaffected).
  Since f_S is linear in (ag, q, q', f_L), its matrices are formed once per segment. The
  constraint is a linear invariant of this ODE, which Runge-Kutta methods conserve to rounding,
  so a stuck element does not drift.
* A stuck element breaks away in the direction its multiplier pushes: ``s_j = -sign(f_j)``.

Event logic
-----------
The state ``[q, q']`` is integrated segment by segment; in a segment the stuck set and the
sliding signs are fixed. Each element has one terminal event function:

* sliding element: ``g = s_j v_j`` with direction -1 (its velocity reaches zero);
* stuck element: ``g = cap_j(0) (1 + 2 tol) - |f_j|`` with direction -1 (the multiplier reaches
  the breakaway capacity). ``tol = force_tol`` (default 1e-9): the event is placed a relative
  ``2 tol`` beyond the capacity so that, after the event, the stuck state is *strictly* infeasible
  and the released element *strictly* accelerates in its sliding direction (this is the only
  offset used; it changes forces by a relative 2e-9).

At an event time the new state is resolved for the set ``Z`` of elements with zero velocity
(the stuck ones, the one whose event fired, and any sliding element with ``|v| <= v_tol``):

1. the velocity is projected (``M``-orthogonally, i.e. by an impulse through ``B_Z``) onto
   ``B_Z^T q' = 0``, which makes those velocities exactly zero (the change is at the level of the
   event-location accuracy);
2. the instantaneous friction problem is solved exactly. With ``A = B_Z^T M^-1 B_Z`` and
   ``b = B_Z^T M^-1 r`` (forces of elements outside ``Z`` included), the accelerations are
   ``a_Z = A f_Z + b``; each element of ``Z`` must be either stuck (``a_j = 0``, ``|f_j| <= c_j``),
   or sliding forward (``f_j = -c_j``, ``a_j >= 0``), or backward (``f_j = c_j``, ``a_j <= 0``),
   with ``c_j = cap_j(0)``. This is the KKT system of the box-constrained QP
   ``min 1/2 f^T A f + b^T f, |f_j| <= c_j``; ``A`` is positive definite when the columns of
   ``B_Z`` are independent, and the solution is then unique.
   For ``|Z| <= 6`` all ``3^|Z|`` assignments are tested (relative tolerance ``force_tol``);
   larger sets use scipy's bounded least squares (BVLS) on the same QP. This is the "stick all
   with v = 0, release the over-capacity ones" rule done consistently when several elements change
   at once.
3. Exact ties (an element exactly at capacity with zero acceleration) are broken by the event
   that fired: an element whose breakaway fired prefers sliding; an element whose velocity
   reached zero prefers sticking (then reversing); others prefer their current state.

The next segment starts from the event state with the new status, at the event time; no time
offset is used. Because of (1) and the margin in the breakaway event, a new sliding element starts
with ``s_j v_j = 0`` and ``s_j a_j > 0`` and a new stuck element with ``|f_j| < c_j (1 + 2 tol)``,
so no event re-triggers at the restart. A run of more than ``50 (m + 1)`` consecutive events without
progress in time raises ``RuntimeError``; so does a sliding element found moving against its sign
at a segment end (which would mean a missed zero crossing: reduce ``max_step``).

At ``t = 0`` elements with ``|v_j| <= v_tol`` are resolved as above (from rest they are stuck
unless their multiplier exceeds ``cap_j(0)``); the others slide with ``s_j = sign(v_j)``.

``ag`` is called at scalar times. A piecewise-linear record has kinks in ``q'''`` at its samples;
the adaptive step handles them, but passing the sample times as ``t_breaks`` makes the solver
stop and restart there (about 3x cheaper and more accurate). ``piecewise_linear(t, a)`` builds
a fast scalar interpolant that carries its sample times, used as ``t_breaks`` automatically.

Output is sampled on ``t_eval`` from each segment's dense output; a sample at an event time
belongs to the segment starting there (post-event status and forces).
"""

from __future__ import annotations

import bisect
import itertools

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import cho_factor, cho_solve, eigh
from scipy.optimize import lsq_linear

__all__ = ["simulate_event_driven", "peak_abs", "capacity", "piecewise_linear"]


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


def _default_max_step(M, K):
    w2 = eigh(K, M, eigvals_only=True)
    w_max = float(np.sqrt(max(np.max(w2), 0.0)))
    if w_max <= 0.0:
        return np.inf
    return 2.0 * np.pi / w_max / 10.0


def simulate_event_driven(
    M,
    C,
    K,
    B,
    e,
    ag,
    t_end,
    W,
    mu_max,
    mu_min,
    a,
    *,
    q0=None,
    v0=None,
    t_eval=None,
    rtol=1e-10,
    atol=1e-12,
    max_step=None,
    method="DOP853",
    t_breaks=None,
    v_tol=1e-10,
    force_tol=1e-9,
    max_events=1_000_000,
) -> dict:
    """Event-driven solution of ``M q'' + C q' + K q = B f + e ag(t)`` with friction elements.

    Parameters
    ----------
    M, C, K : (n, n) array_like
        Mass [kg], damping [N s/m] and stiffness [N/m] matrices (symmetric, M positive definite).
    B : (n, m) array_like
        Friction location matrix: ``v = B^T q'`` are the sliding velocities [m/s].
    e : (n,) array_like
        Ground-load vector [kg] (e.g. ``-M r``).
    ag : callable
        Ground acceleration ``ag(t)`` [m/s^2] at a scalar time [s].
    t_end : float
        End time [s]; the run starts at t = 0.
    W, mu_max, mu_min, a : float or (m,) array_like
        Normal loads [N], friction coefficients [-] and Mokha rate [s/m] per element.
        Elements with ``W mu_max = 0`` are frictionless; otherwise ``mu_min > 0`` is required.
    q0, v0 : (n,) array_like, optional
        Initial displacement [m] and velocity [m/s] (default zero).
    t_eval : (k,) array_like, optional
        Output times in [0, t_end] (default: 1001 equally spaced points).
    rtol, atol : float
        Tolerances of ``solve_ivp`` on the state ``[q, q']``.
    max_step : float, optional
        Largest solver step [s] (default: a tenth of the shortest natural period of (K, M)),
        which guards against missing a pair of close events inside one step.
    method : str
        ``solve_ivp`` method with dense output ("DOP853", "Radau", "RK45", ...).
    t_breaks : array_like, optional
        Times [s] where ``ag`` is not smooth (e.g. record samples); the solver restarts there.
        Default: ``ag.t_breaks`` if present (see ``piecewise_linear``), else none.
    v_tol : float
        Velocity [m/s] below which a sliding element is treated as at zero velocity at an event.
    force_tol : float
        Relative tolerance of the stick/slip decisions and the breakaway event margin.
    max_events : int
        Safety limit on the number of transitions.

    Returns
    -------
    dict with
        ``t`` (k,) [s], ``q`` (k, n) [m], ``qd`` (k, n) [m/s], ``f`` (k, m) friction forces [N],
        ``stuck`` (k, m) bool, ``events`` list of ``(time, element, kind)`` with kind ``"stick"``
        (sliding -> stuck), ``"slip"`` (stuck -> sliding, breakaway) or ``"reverse"`` (velocity
        through zero without sticking), ``event_q`` and ``event_qd`` (len(events), n) the
        (post-event) state at each listed event, ``n_segments`` and ``nfev``.
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    K = np.atleast_2d(np.asarray(K, dtype=float))
    B = np.asarray(B, dtype=float)
    n = M.shape[0]
    if B.ndim == 1:
        B = B.reshape(n, -1)
    m = B.shape[1]
    e = np.asarray(e, dtype=float).reshape(n)
    for name, X in (("M", M), ("C", C), ("K", K)):
        if X.shape != (n, n):
            raise ValueError(f"{name} must be ({n}, {n}), got {X.shape}")
        if not np.allclose(X, X.T, rtol=1e-12, atol=1e-12 * max(np.abs(X).max(), 1e-300)):
            raise ValueError(f"{name} must be symmetric")
    if B.shape[0] != n:
        raise ValueError(f"B must have {n} rows, got {B.shape}")
    W = _as_vector("W", W, m)
    mu_max = _as_vector("mu_max", mu_max, m)
    mu_min = _as_vector("mu_min", mu_min, m)
    a = _as_vector("a", a, m)
    if np.any(W < 0) or np.any(mu_min < 0) or np.any(mu_max < mu_min) or np.any(a < 0):
        raise ValueError("need W >= 0, 0 <= mu_min <= mu_max and a >= 0")
    active = W * mu_max > 0
    if np.any(active & (W * mu_min <= 0)):
        raise ValueError("an element with friction needs a positive breakaway capacity W mu_min")
    t_end = float(t_end)
    if not t_end > 0:
        raise ValueError("t_end must be positive")
    if t_eval is None:
        t_eval = np.linspace(0.0, t_end, 1001)
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0):
        raise ValueError("t_eval must be a sorted 1-D array")
    if t_eval.size and (t_eval[0] < 0 or t_eval[-1] > t_end):
        raise ValueError("t_eval must lie in [0, t_end]")
    if max_step is None:
        max_step = _default_max_step(M, K)
    breaks = np.array([], dtype=float)
    if t_breaks is None:
        t_breaks = getattr(ag, "t_breaks", None)
    if t_breaks is not None:
        breaks = np.unique(np.asarray(t_breaks, dtype=float))
        breaks = breaks[(breaks > 0) & (breaks < t_end)]
    breaks = np.append(breaks, t_end)

    model = _Model(M, C, K, B, e, ag, W, mu_max, mu_min, a, force_tol)
    y = np.zeros(2 * n)
    if q0 is not None:
        y[:n] = np.asarray(q0, dtype=float).reshape(n)
    if v0 is not None:
        y[n:] = np.asarray(v0, dtype=float).reshape(n)

    # initial status
    v = B.T @ y[n:]
    zero = active & (np.abs(v) <= v_tol)
    stuck = np.zeros(m, dtype=bool)
    sgn = np.where(zero | ~active, 0, np.sign(v)).astype(int)
    pref = [{0: 0, 1: 1, -1: 1} for _ in range(m)]
    stuck, sgn, y = _resolve(model, 0.0, y, stuck, sgn, zero, pref)

    k = t_eval.size
    out_q = np.full((k, n), np.nan)
    out_qd = np.full((k, n), np.nan)
    out_f = np.full((k, m), np.nan)
    out_stuck = np.zeros((k, m), dtype=bool)
    events: list[tuple[float, int, str]] = []
    event_y: list[np.ndarray] = []
    t = 0.0
    n_segments = 0
    nfev = 0
    stall = 0
    stall_limit = 50 * (m + 1)
    ib = 0
    while True:
        while breaks[ib] <= t and ib < breaks.size - 1:
            ib += 1
        t_bound = float(breaks[ib])
        seg = _Segment(model, stuck, sgn)
        sol = solve_ivp(
            seg.rhs,
            (t, t_bound),
            y,
            method=method,
            events=seg.events,
            dense_output=True,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
        )
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        n_segments += 1
        nfev += sol.nfev
        te = float(sol.t[-1])
        ye = sol.y[:, -1].copy()
        last = sol.status == 0 and t_bound >= t_end
        # sample the output
        if last:
            mask = (t_eval >= t) & (t_eval <= te)
        else:
            mask = (t_eval >= t) & (t_eval < te)
        idx = np.flatnonzero(mask)
        if idx.size:
            Y = sol.sol(t_eval[idx]) if te > t else np.repeat(y[:, None], idx.size, axis=1)
            out_q[idx] = Y[:n].T
            out_qd[idx] = Y[n:].T
            out_f[idx] = seg.forces_batch(t_eval[idx], Y).T
            out_stuck[idx] = seg.stuck
        # consistency check at the segment end
        v_end = B.T @ ye[n:]
        L = seg.L
        if L.size and np.any(seg.sL * v_end[L] < -max(1e3 * v_tol, 1e-6 * np.abs(v_end).max())):
            raise RuntimeError(
                f"sliding element moving against its sign at t = {te}: missed zero crossing "
                "(reduce max_step)"
            )
        if last:
            break
        if sol.status == 0:
            # solver break (kink of ag): same status, continue
            t, y = te, ye
            continue
        # an event fired
        fired = np.zeros(m, dtype=bool)
        for ev_i, j in enumerate(seg.event_elem):
            te_j = sol.t_events[ev_i]
            if te_j.size and abs(te_j[-1] - te) <= 4.0 * np.finfo(float).eps * max(1.0, te):
                fired[j] = True
        zero = active & (stuck | fired | (np.abs(v_end) <= v_tol))
        pref = []
        for j in range(m):
            if stuck[j] and fired[j]:
                pref.append({0: 1, 1: 0, -1: 0})
            elif stuck[j]:
                pref.append({0: 0, 1: 1, -1: 1})
            elif fired[j]:
                s = int(sgn[j])
                pref.append({0: 0, -s: 1, s: 2})
            else:
                s = int(sgn[j]) if sgn[j] != 0 else 1
                pref.append({s: 0, 0: 1, -s: 2})
        new_stuck, new_sgn, ye = _resolve(model, te, ye, stuck, sgn, zero, pref)
        for j in range(m):
            kind = None
            if stuck[j] and not new_stuck[j]:
                kind = "slip"
            elif not stuck[j] and new_stuck[j]:
                kind = "stick"
            elif not stuck[j] and new_sgn[j] != sgn[j] and sgn[j] != 0:
                kind = "reverse"
            if kind is not None:
                events.append((te, j, kind))
                event_y.append(ye.copy())
        if len(events) > max_events:
            raise RuntimeError(f"more than max_events = {max_events} transitions")
        if te <= t:
            stall += 1
            if stall > stall_limit:
                raise RuntimeError(f"event loop without progress at t = {te}")
        else:
            stall = 0
        stuck, sgn = new_stuck, new_sgn
        t, y = te, ye
        if t >= t_end:
            # event exactly at the end time: fill remaining samples with the post-event state
            idx = np.flatnonzero(np.isnan(out_q[:, 0]) & (t_eval >= t))
            if idx.size:
                seg = _Segment(model, stuck, sgn)
                _, fi = seg.accel(t, y)
                out_q[idx] = y[:n]
                out_qd[idx] = y[n:]
                out_f[idx] = fi
                out_stuck[idx] = stuck
            break

    if np.isnan(out_q).any():
        raise RuntimeError("internal error: some output samples were not filled")
    return {
        "t": t_eval,
        "q": out_q,
        "qd": out_qd,
        "f": out_f,
        "stuck": out_stuck,
        "events": events,
        "event_q": np.array([y_[:n] for y_ in event_y]).reshape(-1, n),
        "event_qd": np.array([y_[n:] for y_ in event_y]).reshape(-1, n),
        "n_segments": n_segments,
        "nfev": nfev,
    }
