"""The model of the 2-D event-driven reference: elements, the per-segment right-hand sides and
events, and the instantaneous friction problem at an event (see
:mod:`fpb_env.analysis.reference.biaxial` for the model, the event logic and its justification).

An *element* is a tuple of columns of B: one column (a scalar friction element, as in the 1-D
reference) or two (a 2-D bearing, columns ``(jx, jy)``). All its forces, velocities and capacities
are handled as vectors of its columns, so the same code serves both kinds.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import brentq


class _Model2D:
    """Constant matrices, the element table and the time-dependent capacity."""

    def __init__(self, M, C, K, B, E, ags, elements, W, mu_max, mu_min, a, K_pend, sz, vertical,
                 force_tol, v_eps):  # fmt: skip
        self.n = M.shape[0]
        self.m = B.shape[1]
        Minv = cho_solve(cho_factor(M), np.eye(self.n))
        self.B = B
        self.MiB = Minv @ B
        self.MiE = Minv @ E  # (n, d): q''_0 = MiE ag(t) - ...
        self.MiKC = np.hstack([Minv @ K, Minv @ C])
        self.MiKv = Minv @ K_pend  # the pendulum springs scaled by a_gz / g (vertical path)
        self.ags = ags
        self.sz = sz  # callable a_gz(t) / g, or None
        self.elements = [np.asarray(c, dtype=int) for c in elements]
        self.ne = len(self.elements)
        first = [int(c[0]) for c in self.elements]
        self.W = W[first]
        self.mu_max = mu_max[first]
        self.dmu = mu_max[first] - mu_min[first]
        self.a = a[first]
        self.mu_min = mu_min[first]
        self.vertical = vertical  # (ne,) bool: capacity scaled by N(t) / W
        self.active = self.W * self.mu_max > 0.0
        self.force_tol = force_tol
        self.v_eps = v_eps
        self.v_fast = np.zeros(self.ne)  # set by the driver: the pairs' slow/fast speed threshold [m/s]
        self.v_small = np.zeros(self.ne)  # set by the driver: a slow pair's stop speed [m/s]
        self.v_reg = np.zeros(self.ne)  # set by the driver: a slow pair's regularisation speed [m/s]
        self.fscale = np.where(self.W * self.mu_min > 0, self.W * self.mu_min, 1.0)

    def ag(self, t) -> np.ndarray:
        return np.array([f(t) for f in self.ags], dtype=float)

    def s_of(self, t) -> float:
        return 0.0 if self.sz is None else float(self.sz(t))

    def nfac(self, t) -> np.ndarray:
        """N(t) / W per element (1 for the elements that do not follow the vertical input)."""
        return 1.0 + self.s_of(t) * self.vertical

    def cap0(self, t) -> np.ndarray:
        """Breakaway capacity N(t) mu_min per element [N]."""
        return self.nfac(t) * self.W * self.mu_min

    def qdd0(self, t, y) -> np.ndarray:
        """Acceleration without any friction force."""
        n = self.n
        return self.MiE @ self.ag(t) - self.MiKC @ y - self.s_of(t) * (self.MiKv @ y[:n])


def _slide_force(v, d0, W, mu_max, dmu, a, nf, v_eps, reg=0.0) -> np.ndarray:
    """Friction force of a sliding element with velocity ``v`` (its columns) and anchor ``d0``.

    ``sigma = sign(v . d0) |v|`` and ``u = v / sigma``: in a segment (where ``v . d0 > |v| / 2``)
    this is ``|v|`` and the velocity direction; past a stop inside a solver step it is the smooth
    continuation through v = 0 (the force keeps its direction), as the fixed sign of the 1-D
    reference. At ``|v| <= v_eps`` (a start from rest) the direction is the anchor's.
    With ``reg > 0`` (a slow pair, see "Stiffness near rest") ``u = v / sqrt(|v|^2 + reg^2)``.
    """
    nv = float(np.sqrt(v @ v))
    if reg > 0.0:
        return -nf * W * (mu_max - dmu * np.exp(-a * nv)) * v / np.sqrt(nv * nv + reg * reg)
    if nv <= v_eps:
        u, sigma = d0, 0.0
    else:
        sigma = nv if v @ d0 >= 0.0 else -nv
        u = v / sigma
    return -nf * W * (mu_max - dmu * np.exp(-a * sigma)) * u


def _positions(model: _Model2D, elems) -> tuple[np.ndarray, dict]:
    """The columns of the elements ``elems`` concatenated, and each element's slice in them."""
    pos, k = {}, 0
    for e in elems:
        w = model.elements[e].size
        pos[e] = slice(k, k + w)
        k += w
    cols = np.concatenate([model.elements[e] for e in elems]) if elems else np.zeros(0, int)
    return cols, pos


def _sliding_forces(model: _Model2D, t, v, elems, pos, anchor, slow=()) -> np.ndarray:
    """Forces on the columns of the sliding elements ``elems`` given their velocities ``v``."""
    nf = model.nfac(t)
    f = np.empty(v.size)
    for e in elems:
        sl = pos[e]
        f[sl] = _slide_force(v[sl], anchor[e], model.W[e], model.mu_max[e], model.dmu[e], model.a[e], nf[e],
                             model.v_eps, model.v_reg[e] if e in slow else 0.0)  # fmt: skip
    return f


def _slow_pairs(model: _Model2D, y, elems) -> list:
    """The pairs among the sliding ``elems`` in the slow regime at the state ``y``."""
    n = model.n
    out = []
    for e in elems:
        if model.elements[e].size == 2:
            v = model.B[:, model.elements[e]].T @ y[n:]
            if float(np.sqrt(v @ v)) < 0.75 * model.v_fast[e]:  # between the two switch levels
                out.append(e)
    return out


class _Segment2D:
    """Right-hand side, forces and events for a fixed stuck set and sliding anchors.

    Stuck multipliers eliminated once per segment as in the 1-D reference:
    ``f_S = -G q''_0`` with ``G = A_S^+ B_S^T``, ``q'' = P q''_0``, ``P = I - M^-1 B_S G``.
    """

    def __init__(self, model: _Model2D, stuck: np.ndarray, anchor: list, y=None):
        mdl = model
        self.model = mdl
        self.n = n = mdl.n
        self.stuck = stuck.copy()
        self.anchor = [None if d is None else np.array(d, dtype=float) for d in anchor]
        self.S = [e for e in range(mdl.ne) if stuck[e]]
        self.L = [e for e in range(mdl.ne) if not stuck[e] and mdl.active[e]]
        self.cS, self.posS = _positions(mdl, self.S)
        self.cL, self.posL = _positions(mdl, self.L)
        self.BL_T = mdl.B[:, self.cL].T.copy()
        MiB_L = mdl.MiB[:, self.cL]
        if self.S:
            BS_T = mdl.B[:, self.cS].T
            G = np.linalg.pinv(BS_T @ mdl.MiB[:, self.cS]) @ BS_T
            P = np.eye(n) - mdl.MiB[:, self.cS] @ G
            self.fS_e, self.fS_y, self.fS_v, self.fS_L = -G @ mdl.MiE, G @ mdl.MiKC, G @ mdl.MiKv, -G @ MiB_L
        else:
            P = np.eye(n)
        self.Pe, self.PKC, self.PKv, self.PBL = P @ mdl.MiE, P @ mdl.MiKC, P @ mdl.MiKv, P @ MiB_L
        self._key = None
        self._fS = None
        # speed regime of each sliding pair (see "Stiffness near rest"): a slow one makes the
        # segment stiff and has no cone event; a switch event ends the segment when a pair changes
        # regime, and a slow pair whose speed falls to v_small is a stop
        self.slow = [] if y is None else _slow_pairs(mdl, y, self.L)
        self.event_elem = [e for e in range(mdl.ne) if mdl.active[e] and e not in self.slow]
        self.events = [self._make_event(e) for e in self.event_elem]
        self.owner = [(e, "main") for e in self.event_elem]  # (element, kind) of each event
        for e in self.L:
            if mdl.elements[e].size == 2 and y is not None:
                slow = e in self.slow
                self.events.append(self._make_switch(e, slow, mdl.v_fast[e] * (1.0 if slow else 0.5)))
                self.owner.append((e, "switch"))
                if slow:
                    self.events.append(self._make_switch(e, False, mdl.v_small[e]))
                    self.owner.append((e, "stop"))
        self.stiff = bool(self.slow)

    def _fL(self, t, yv) -> np.ndarray:
        return _sliding_forces(self.model, t, self.BL_T @ yv, self.L, self.posL, self.anchor, self.slow)

    def rhs(self, t, y):
        n = self.n
        mdl = self.model
        qdd = self.Pe @ mdl.ag(t) - self.PKC @ y
        if mdl.sz is not None:
            qdd -= mdl.s_of(t) * (self.PKv @ y[:n])
        if self.L:
            qdd += self.PBL @ self._fL(t, y[n:])
        return np.concatenate((y[n:], qdd))

    def stuck_forces(self, t, y) -> np.ndarray:
        """Multipliers f_S (the columns cS) at (t, y); single-entry cache shared by the events."""
        key = (t, y.tobytes())
        if key != self._key:
            mdl = self.model
            fS = self.fS_e @ mdl.ag(t) + self.fS_y @ y
            if mdl.sz is not None:
                fS += mdl.s_of(t) * (self.fS_v @ y[: self.n])
            if self.L:
                fS += self.fS_L @ self._fL(t, y[self.n :])
            self._key, self._fS = key, fS
        return self._fS

    def forces(self, t, y) -> np.ndarray:
        """Friction forces (m,) on every column at (t, y)."""
        f = np.zeros(self.model.m)
        if self.L:
            f[self.cL] = self._fL(t, y[self.n :])
        if self.S:
            f[self.cS] = self.stuck_forces(t, y)
        return f

    def _make_event(self, e):
        mdl = self.model
        n = mdl.n
        if self.stuck[e]:
            sl = self.posS[e]
            factor = 1.0 + 2.0 * mdl.force_tol

            def event(t, y):
                fe = self.stuck_forces(t, y)[sl]
                return mdl.cap0(t)[e] * factor - float(np.sqrt(fe @ fe))

        elif mdl.elements[e].size == 1:
            col = mdl.B[:, mdl.elements[e][0]].copy()
            s = float(self.anchor[e][0])

            def event(t, y):
                return s * (col @ y[n:])

        else:
            BT = mdl.B[:, mdl.elements[e]].T.copy()
            d0 = self.anchor[e]

            def event(t, y):
                # zero at a stop (through v = 0) and when the velocity has turned 60 degrees from the
                # anchor (then only re-anchored), so that v . d0 > 0 inside every segment
                v = BT @ y[n:]
                return float(v @ d0) - 0.5 * float(np.sqrt(v @ v))

        event.terminal = True
        event.direction = -1.0
        return event

    def _make_switch(self, e, up: bool, level: float):
        BT = self.model.B[:, self.model.elements[e]].T.copy()
        n = self.n

        def switch(t, y):
            v = BT @ y[n:]
            return float(np.sqrt(v @ v)) - level

        switch.terminal = True
        switch.direction = 1.0 if up else -1.0
        return switch


def _disc_min(H, g, c) -> np.ndarray:
    """Minimise 1/2 f^T H f + g^T f over |f| <= c (H symmetric positive semi-definite, 1x1 or 2x2)."""
    k = g.size
    if c <= 0.0:
        return np.zeros(k)
    if k == 1:
        h = H[0, 0]
        if h <= 0.0:
            return np.array([-c * np.sign(g[0])])
        return np.array([min(max(-g[0] / h, -c), c)])
    w, V = np.linalg.eigh(H)
    gam = V.T @ g
    if w[0] > 1e-14 * max(w[1], 1e-300):
        f = -V @ (gam / w)
        if float(np.sqrt(f @ f)) <= c:
            return f
    ng = float(np.sqrt(g @ g))
    if ng == 0.0:
        return np.zeros(k)
    # on the circle: f(lam) = -(H + lam I)^-1 g with |f(lam)| = c, lam > 0 (decreasing in lam)

    def phi(lam):
        return 1.0 / float(np.sqrt(np.sum((gam / (w + lam)) ** 2))) - 1.0 / c

    lo = max(-w[0], 0.0) + 1e-300
    hi = ng / c + 1e-300
    if phi(lo) >= 0.0:
        lam = lo
    else:
        lam = brentq(phi, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return -V @ (gam / (w + lam))


def _resolve2d(model: _Model2D, t, y, stuck, anchor, zero, pref):
    """Solve the instantaneous friction problem for the zero-velocity elements ``zero``.

    The accelerations of the elements Z are ``a = A f + b`` (``A = B_Z^T M^-1 B_Z``, b with every
    other force); each must be stuck (``a_e = 0``, ``|f_e| <= c_e``) or sliding from rest with
    ``f_e = -c_e a_e / |a_e|``. This is the KKT system of the convex program
    ``min 1/2 f^T A f + b^T f`` with ``|f_e| <= c_e`` (a box for a scalar element, a disc for a
    pair), solved by block Gauss-Seidel with each block's exact minimiser (:func:`_disc_min`).
    ``pref[e]`` is ``"stick"`` or ``"slide"``: the choice at an exact tie (at capacity, zero
    acceleration). Returns (new stuck mask, new anchors, projected state).
    """
    n = model.n
    Z = [e for e in range(model.ne) if zero[e]]
    y = y.copy()
    stuck = stuck.copy()
    anchor = list(anchor)
    if not Z:
        return stuck, anchor, y
    cols = [model.elements[e] for e in Z]
    cZ = np.concatenate(cols)
    BZ = model.B[:, cZ]
    MiBZ = model.MiB[:, cZ]
    A = BZ.T @ MiBZ
    # 1. impulse projection: B_Z^T q' = 0
    y[n:] -= MiBZ @ (np.linalg.pinv(A) @ (BZ.T @ y[n:]))
    # 2. the forces of the other (sliding) elements at this instant, then the cone program
    others = [e for e in range(model.ne) if not zero[e] and not stuck[e] and model.active[e]]
    cO, posO = _positions(model, others)
    qdd0 = model.qdd0(t, y)
    if others:
        vO = model.B[:, cO].T @ y[n:]
        slow = _slow_pairs(model, y, others)
        qdd0 = qdd0 + model.MiB[:, cO] @ _sliding_forces(model, t, vO, others, posO, anchor, slow)
    b = BZ.T @ qdd0
    c = model.cap0(t)[Z]
    _, posZ = _positions(model, Z)
    blocks = [posZ[e] for e in Z]
    f = np.zeros(cZ.size)
    scale = max(float(np.max(c)), 1e-300)
    for _sweep in range(20000):
        change = 0.0
        for i, sl in enumerate(blocks):
            H = A[sl, sl]
            g = b[sl] + A[sl] @ f - H @ f[sl]
            new = _disc_min(H, g, c[i])
            change = max(change, float(np.max(np.abs(new - f[sl]))))
            f[sl] = new
        if len(blocks) == 1 or change <= 1e-15 * scale:
            break
    acc = A @ f + b
    tol = model.force_tol
    for i, e in enumerate(Z):
        sl = blocks[i]
        fe, ae = f[sl], acc[sl]
        fn = float(np.sqrt(fe @ fe))
        an = float(np.sqrt(ae @ ae))
        ascale = float(np.max(np.diag(A)[sl])) * model.fscale[e]
        if fn < c[i] * (1.0 - tol) or fn == 0.0:
            slide = False
        elif an > tol * ascale:
            slide = True
        else:
            slide = pref[e] == "slide"
        stuck[e] = not slide
        anchor[e] = -fe / fn if slide else None
    return stuck, anchor, y
