"""Event-driven reference for linear structures with scalar and 2-D (bidirectional) friction elements.

The 2-D extension of :func:`fpb_env.analysis.reference.simulate_event_driven`, in its style and
rules (numpy and scipy only; ``solve_ivp`` with terminal events at every stick/slip transition).

Model (SI units: m, s, kg, N)
-----------------------------
    M q'' + C q' + (K + s(t) K_p) q = B f + E ag(t)

* ``q`` (n,) displacements relative to the ground [m]; ``M, C, K`` (n, n) symmetric.
* ``E`` (n, d) ground-load columns [kg] (e.g. ``e_x``, ``e_y``), ``ag(t)`` (d,) their ground
  accelerations [m/s^2] (one callable each).
* ``B`` (n, m): friction columns, ``v = B^T q'`` [m/s]. An *element* is one column (scalar, as
  in the 1-D reference) or a *pair* ``(jx, jy)`` of columns: a 2-D bearing with force vector
  ``f_p = (f_jx, f_jy)`` and velocity ``v_p = (v_jx, v_jy)``.
* Capacity of element p: ``cap_p(|v_p|, t) = N_p(t) (mu_max - (mu_max - mu_min) exp(-a |v_p|))``
  with ``N_p = W_p (1 + a_gz(t) / g)`` for the elements that follow the vertical input
  (``vertical_elements``) and ``N_p = W_p`` otherwise. A pair reads W, mu and a from column jx.
* Vertical input: the pendulum stiffness ``k_j = N_j / R_j`` of a bearing varies with N. ``K``
  holds the static ``W_j / R_j``; the rest is ``s(t) K_p`` with ``s = a_gz / g`` and
  ``K_p = sum_j k_j b_j b_j^T`` (``pendulum`` gives ``k_j = W_j / R_j`` per column, both columns of a
  pair). ``N_p > 0`` is required (uplift is outside this reference).

Friction law of a pair (the FPB's circular yield surface): ``|f_p| <= cap_p``; stuck (``v_p = 0``)
while the force needed to hold it stays inside the circle; sliding with ``f_p = -cap_p v_p / |v_p|``.

Stuck phase
-----------
As in 1-D: with the stuck elements' columns ``S``, ``B_S^T q' = 0`` and the multipliers
``f_S = -(B_S^T M^-1 B_S)^+ B_S^T q''_0`` (``q''_0`` the acceleration without them); a pair's
multiplier is its 2-vector. Breakaway event: ``cap_p(0, t) (1 + 2 tol) - |f_p| = 0``, a smooth
function crossing zero, with the 1-D reference's margin.

Sliding phase and the slide -> stick event
------------------------------------------
In 2-D the velocity does not pass through zero with a sign change that one component could
detect: it turns, and it may come to rest from any direction. Each sliding pair carries an
*anchor* direction ``d0`` (its velocity direction at the segment start) and the segment's
force is written with ``sigma = sign(v . d0) |v|`` and ``u = v / sigma``::

    f_p = -N (mu_max - (mu_max - mu_min) exp(-a sigma)) u,      g_p = v . d0 - |v| / 2

``g_p`` (direction -1, terminal) reaches zero in two ways:

* the velocity has turned 60 degrees from the anchor (``|v|`` not small): nothing changes
  physically; the segment restarts with ``d0`` = the current direction (a *re-anchor*). So
  inside every segment ``v . d0 >= |v| / 2 > 0``, where ``sigma = |v|``, ``u = v / |v|`` and the
  right-hand side is smooth;
* the velocity comes to rest (a *stop*). Near a stop ``v(t) ~ (t* - t) w`` and the direction
  converges (the driving force b wins the turn: ``psi' = -|b| sin(psi) / |v|``), so the
  stop is approached inside the 60-degree cone. Past ``t*`` (inside a solver step that straddles
  it) ``v . d0 < 0``, so ``sigma = -|v|`` and ``u`` keeps the direction it had: the right-hand side
  is the smooth continuation through v = 0, exactly as the fixed sign ``s`` of the 1-D reference
  (which this reduces to: a scalar element's event is ``s v``). ``g_p`` then changes sign at
  ``t*`` and the root is located to the dense output's accuracy.

A fired pair is a stop if ``|v_p| <= max(v_tol, v_stop_rel * max|v_p|)`` over the segment, and
a re-anchor otherwise (a stop misread as a re-anchor costs one more event, not accuracy: the
next segment reaches zero at once). A sliding pair at rest at a segment start (a start from rest
after breakaway) uses ``u = d0`` while ``|v| <= v_eps``.

Stiffness near rest
-------------------
A sliding pair's direction obeys ``psi' = -|b| sin(psi) / |v|``: it relaxes at the rate
``|b| / |v|``, which is unbounded as the pair starts from rest (after a breakaway the net force
exceeds the capacity by only the event margin; with a velocity-strengthening law it then creeps)
or comes to rest. An explicit method must take steps below ``|v| / |b|`` there, or it amplifies
rounding in the direction; an implicit one cannot step onto the singular point v = 0 either. So a
sliding pair is *slow* while ``|v| < v_fast = 0.1 lambda_max(B_p^T M^-1 B_p) cap_p(0) h``
(h = ``max_step``: the speed at which that rate is 10 / h). A segment with a slow pair is
integrated with ``stiff_method`` (Radau: L-stable, and its dense output passes through the step
ends, which the event location needs; LSODA's does not), other segments with ``method``. A slow
pair has no cone event; its direction is ``u = v / sqrt(|v|^2 + v_reg^2)`` (smooth, so the implicit
method sees a smooth Jacobian), and it is a stop when its speed falls to
``v_small = v_small_rel v_fast`` (then resolved as any stop: projected to rest, stuck or released).
These are the reference's only approximations beyond the solver tolerances: a velocity jump of
at most ``v_small`` at a 2-D stop (1e-6 v_fast, about 1e-8 m/s for the cases in the tests), and a
slow pair's force shortened by ``(v_reg / |v|)^2 / 2`` (``v_reg = 1e-3 v_small``): negligible except
in the creep of a velocity-strengthening law just after a breakaway (``|v| ~ 1e-10`` m/s, where
it reaches ~1e-4 of the force; displacements stay within ~1e-7 of the exact 1-D stops). A smaller
``v_reg`` makes the Radau Newton iteration fail. Switch events (``|v| = v_fast`` going up in a
stiff segment, ``v_fast / 2`` going down in an explicit one; a restart classifies at
``0.75 v_fast``) end a segment when a pair changes regime; nothing changes physically.

Events
------
At an event the zero-velocity set Z (the stuck elements, the fired stops and any sliding element
with ``|v| <= v_tol``) is resolved as in 1-D: the velocity is projected (an impulse through
``B_Z``) onto ``B_Z^T q' = 0``, then the instantaneous problem ``a = A f + b``, each element of Z
stuck (``a_p = 0, |f_p| <= c_p``) or sliding from rest (``f_p = -c_p a_p / |a_p|``), is solved as
the convex program ``min 1/2 f^T A f + b^T f, |f_p| <= c_p`` (boxes and discs; block
Gauss-Seidel with exact block minimisers). A released pair's anchor is ``-f_p / |f_p|`` (its
acceleration's direction). Exact ties are broken as in 1-D (a fired breakaway prefers sliding,
a fired stop prefers sticking).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .biaxial_core import _Model2D, _resolve2d, _Segment2D
from .core import _as_vector
from .solver import _default_max_step


def _elements_of(pairs, m: int) -> list[tuple[int, ...]]:
    used: set[int] = set()
    firsts = {}
    for p in pairs:
        if len(p) != 2:
            raise ValueError(f"pairs must hold (jx, jy) column pairs, got {p!r}")
        jx, jy = (int(p[0]), int(p[1]))
        if not (0 <= jx < m and 0 <= jy < m) or jx == jy or jx in used or jy in used:
            raise ValueError(f"pairs must be distinct columns of B in [0, {m}), got {tuple(pairs)!r}")
        used |= {jx, jy}
        firsts[jx] = (jx, jy)
    out = []
    for j in range(m):
        if j in firsts:
            out.append(firsts[j])
        elif j not in used:
            out.append((j,))
    return out


def _callables(name, ag, d):
    if callable(ag):
        ag = [ag]
    ag = list(ag)
    if len(ag) != d or not all(callable(f) for f in ag):
        raise ValueError(f"{name} must be {d} callable(s) (one per column of E), got {len(ag)}")
    return ag


def simulate_biaxial(
    M, C, K, B, E, ag, t_end, W, mu_max, mu_min, a, pairs=(), *,
    pendulum=None, agz=None, gravity=9.80665, vertical_elements=None,
    q0=None, v0=None, t_eval=None, rtol=1e-10, atol=1e-12, max_step=None, method="DOP853",
    t_breaks=None, v_tol=1e-10, v_stop_rel=1e-8, force_tol=1e-9, max_events=1_000_000, stiff_method="Radau",
    v_small_rel=1e-6,
) -> dict:  # fmt: skip
    """Event-driven solution of ``M q'' + C q' + (K + s K_p) q = B f + E ag(t)`` with 2-D friction.

    Parameters
    ----------
    M, C, K : (n, n) array_like
        Mass [kg], damping [N s/m] and stiffness [N/m] matrices (symmetric, M positive definite).
    B : (n, m) array_like
        Friction columns: ``v = B^T q'`` [m/s].
    E : (n,) or (n, d) array_like
        Ground-load columns [kg] (e.g. ``-M r_x``, ``-M r_y``).
    ag : callable or sequence of d callables
        Ground accelerations [m/s^2] at a scalar time [s], one per column of E.
    t_end : float
        End time [s]; the run starts at t = 0.
    W, mu_max, mu_min, a : float or (m,) array_like
        Normal loads [N], friction coefficients [-] and Mokha rate [s/m] per column (a pair's are
        column jx's, and column jy must carry the same values).
    pairs : sequence of (jx, jy)
        The 2-D elements (columns coupled by a circular friction law).
    pendulum : float or (m,) array_like, optional
        Static pendulum stiffness ``W / R`` [N/m] per column (0: none); used with ``agz`` only.
    agz : callable, optional
        Vertical ground acceleration [m/s^2, positive up]; ``N = W (1 + agz / gravity) > 0``.
    gravity : float
        g [m/s^2] of ``N``.
    vertical_elements : (m,) array_like of bool, optional
        Columns whose normal load follows ``agz`` (default: the pairs' columns and the columns with
        a pendulum stiffness).
    q0, v0, t_eval, rtol, atol, max_step, method, t_breaks, v_tol, force_tol, max_events
        As :func:`fpb_env.analysis.reference.simulate_event_driven`; ``t_breaks`` defaults to the
        union of the callables' ``t_breaks``.
    v_stop_rel : float
        Relative speed below which a fired pair is a stop (see the module notes).
    v_small_rel : float
        A slow pair whose speed falls to ``v_small = v_small_rel v_fast`` is a stop (see
        "Stiffness near rest").
    stiff_method : str
        ``solve_ivp`` method of the segments in which a pair slides slowly (see "Stiffness near
        rest"; "LSODA", "Radau" or "BDF").

    Returns
    -------
    dict with ``t`` (k,) [s], ``q``, ``qd`` (k, n), ``f`` (k, m) [N] (a pair's components in its
    two columns), ``stuck`` (k, m) bool, ``normal_factor`` (k,) ``N / W`` of the vertical elements,
    ``events`` list of ``(time, column, kind)`` (kind ``"stick"``, ``"slip"``, ``"reverse"``; a pair
    is named by its column jx), ``event_q``, ``event_qd``, ``n_segments``, ``n_reanchors``, ``nfev``.
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    n = M.shape[0]
    C = np.atleast_2d(np.asarray(C, dtype=float))
    K = np.atleast_2d(np.asarray(K, dtype=float))
    B = np.asarray(B, dtype=float).reshape(n, -1)
    m = B.shape[1]
    E = np.asarray(E, dtype=float).reshape(n, -1)
    d = E.shape[1]
    for name, X in (("M", M), ("C", C), ("K", K)):
        if X.shape != (n, n):
            raise ValueError(f"{name} must be ({n}, {n}), got {X.shape}")
        if not np.allclose(X, X.T, rtol=1e-12, atol=1e-12 * max(np.abs(X).max(), 1e-300)):
            raise ValueError(f"{name} must be symmetric")
    ags = _callables("ag", ag, d)
    W, mu_max = _as_vector("W", W, m), _as_vector("mu_max", mu_max, m)
    mu_min, a = _as_vector("mu_min", mu_min, m), _as_vector("a", a, m)
    if np.any(W < 0) or np.any(mu_min < 0) or np.any(mu_max < mu_min) or np.any(a < 0):
        raise ValueError("need W >= 0, 0 <= mu_min <= mu_max and a >= 0")
    if np.any((W * mu_max > 0) & (W * mu_min <= 0)):
        raise ValueError("an element with friction needs a positive breakaway capacity W mu_min")
    elements = _elements_of(pairs, m)
    for el in elements:
        if len(el) == 2:
            jx, jy = el
            if any(x[jx] != x[jy] for x in (W, mu_max, mu_min, a)):
                raise ValueError(f"pair {el}: columns {jx} and {jy} must have the same W, mu_max, mu_min, a")
    t_end = float(t_end)
    if not t_end > 0:
        raise ValueError(f"t_end must be positive, got {t_end}")
    t_eval = np.linspace(0.0, t_end, 1001) if t_eval is None else np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0) or (t_eval.size and (t_eval[0] < 0 or t_eval[-1] > t_end)):
        raise ValueError("t_eval must be a sorted 1-D array in [0, t_end]")
    kp = _as_vector("pendulum", 0.0 if pendulum is None else pendulum, m)
    if np.any(kp < 0):
        raise ValueError("pendulum stiffnesses must be >= 0")
    paired = np.zeros(m, bool)
    for el in elements:
        if len(el) == 2:
            paired[list(el)] = True
    vert_cols = (paired | (kp > 0)) if vertical_elements is None else np.broadcast_to(
        np.asarray(vertical_elements, dtype=bool), (m,))
    sz = None
    all_fns = list(ags)
    if agz is not None:
        if not callable(agz):
            raise ValueError("agz must be a callable a_gz(t) [m/s^2]")
        gravity = float(gravity)
        if not gravity > 0:
            raise ValueError(f"gravity must be positive, got {gravity}")

        def sz(t, _f=agz, _g=gravity):
            return _f(t) / _g

        probe = np.concatenate([t_eval, np.asarray(getattr(agz, "t_breaks", []), dtype=float)])
        if np.any(np.array([sz(float(t)) for t in probe]) <= -1.0):
            raise ValueError("agz: the normal load W (1 + agz / g) must stay positive (uplift is not modelled)")
        all_fns.append(agz)
    K_pend = (B * (kp * vert_cols)) @ B.T
    vertical = np.array([bool(vert_cols[el[0]]) for el in elements])
    if max_step is None:
        max_step = _default_max_step(M, K)
    if t_breaks is None:
        t_breaks = np.concatenate([np.asarray(getattr(f, "t_breaks", []), dtype=float) for f in all_fns])
    breaks = np.unique(np.asarray(t_breaks, dtype=float))
    breaks = np.append(breaks[(breaks > 0) & (breaks < t_end)], t_end)

    v_eps = 1e-3 * v_tol
    model = _Model2D(M, C, K, B, E, ags, elements, W, mu_max, mu_min, a, K_pend, sz, vertical,
                     force_tol, v_eps)  # fmt: skip
    h_ref = min(max_step, t_end / 10.0)
    for e, el in enumerate(model.elements):
        if el.size == 2:
            lam = float(np.linalg.eigvalsh(B[:, el].T @ model.MiB[:, el])[-1])
            model.v_fast[e] = 0.1 * lam * model.cap0(0.0)[e] * h_ref
            model.v_small[e] = v_small_rel * model.v_fast[e]
            model.v_reg[e] = 1e-3 * model.v_small[e]
    ne = model.ne
    y = np.zeros(2 * n)
    if q0 is not None:
        y[:n] = np.asarray(q0, dtype=float).reshape(n)
    if v0 is not None:
        y[n:] = np.asarray(v0, dtype=float).reshape(n)

    def vel(e, yy):
        return B[:, model.elements[e]].T @ yy[n:]

    stuck = np.zeros(ne, dtype=bool)
    anchor: list = [None] * ne
    zero = np.zeros(ne, dtype=bool)
    for e in range(ne):
        v = vel(e, y)
        nv = float(np.sqrt(v @ v))
        if model.active[e] and nv <= v_tol:
            zero[e] = True
        elif model.active[e]:
            anchor[e] = v / nv
    stuck, anchor, y = _resolve2d(model, 0.0, y, stuck, anchor, zero, ["stick"] * ne)

    k = t_eval.size
    out_q, out_qd = np.full((k, n), np.nan), np.full((k, n), np.nan)
    out_f = np.full((k, m), np.nan)
    out_stuck = np.zeros((k, m), dtype=bool)
    events: list[tuple[float, int, str]] = []
    event_y: list[np.ndarray] = []
    t, n_segments, n_reanchors, nfev, stall, ib = 0.0, 0, 0, 0, 0, 0
    stall_limit = 50 * (ne + 1)

    def stuck_cols(st):
        mask = np.zeros(m, dtype=bool)
        for e in range(ne):
            if st[e]:
                mask[model.elements[e]] = True
        return mask

    def sample(seg, idx, Y):
        out_q[idx] = Y[:n].T
        out_qd[idx] = Y[n:].T
        out_f[idx] = np.array([seg.forces(float(ti), Y[:, i]) for i, ti in enumerate(t_eval[idx])])
        out_stuck[idx] = stuck_cols(seg.stuck)

    while True:
        while breaks[ib] <= t and ib < breaks.size - 1:
            ib += 1
        t_bound = float(breaks[ib])
        seg = _Segment2D(model, stuck, anchor, y)
        sol = solve_ivp(seg.rhs, (t, t_bound), y, method=stiff_method if seg.stiff else method, events=seg.events,
                        dense_output=True,
                        rtol=rtol, atol=atol, max_step=max_step)  # fmt: skip
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        n_segments += 1
        nfev += sol.nfev
        te = float(sol.t[-1])
        ye = sol.y[:, -1].copy()
        last = sol.status == 0 and t_bound >= t_end
        mask = (t_eval >= t) & ((t_eval <= te) if last else (t_eval < te))
        idx = np.flatnonzero(mask)
        if idx.size:
            Y = sol.sol(t_eval[idx]) if te > t else np.repeat(y[:, None], idx.size, axis=1)
            sample(seg, idx, Y)
        fired = np.zeros(ne, dtype=bool)
        at_floor = np.zeros(ne, dtype=bool)
        if sol.status == 1:
            for ev_i, (e, kind) in enumerate(seg.owner):
                te_j = sol.t_events[ev_i]
                if kind != "switch" and te_j.size and abs(te_j[-1] - te) <= 4.0 * np.finfo(float).eps * max(1.0, te):
                    fired[e] = True
                    at_floor[e] |= kind == "stop"
        # consistency: every sliding element still inside its cone (else a missed event)
        for e in seg.L:
            if e in seg.slow:
                continue
            v = vel(e, ye)
            g = float(v @ anchor[e]) - (0.5 * float(np.sqrt(v @ v)) if v.size == 2 else 0.0)
            vs = np.abs(B.T @ ye[n:]).max()
            if not fired[e] and g < -max(1e3 * v_tol, 1e-6 * vs):
                raise RuntimeError(f"sliding element {model.elements[e]} left its cone at t = {te}: missed "
                                   "event (reduce max_step)")  # fmt: skip
        if last:
            break
        if sol.status == 0 or not fired.any():
            # a break of ag, or a pair changed speed regime: same status, a fresh anchor
            for e in seg.L:
                v = vel(e, ye)
                nv = float(np.sqrt(v @ v))
                if v.size == 2 and nv > 0 and (anchor[e] is None or float(v @ anchor[e]) < 0.9 * nv):
                    anchor[e] = v / nv
            stall = stall + 1 if te <= t else 0
            if stall > stall_limit:
                raise RuntimeError(f"event loop without progress at t = {te}")
            t, y = te, ye
            continue
        # an event fired: stops join Z, re-anchors only turn the anchor
        zero = np.zeros(ne, dtype=bool)
        new_anchor = list(anchor)
        vpeak = np.abs(B.T @ sol.y[n:]).max(axis=1) if sol.y.shape[1] else np.zeros(m)
        for e in range(ne):
            if not model.active[e]:
                continue
            v = vel(e, ye)
            nv = float(np.sqrt(v @ v))
            if stuck[e] or nv <= v_tol:
                zero[e] = True
            elif fired[e]:
                if v.size == 1 or at_floor[e] or nv <= max(v_tol, v_stop_rel * float(vpeak[model.elements[e]].max())):
                    zero[e] = True
                else:
                    new_anchor[e] = v / nv
                    n_reanchors += 1
        pref = ["slide" if (stuck[e] and fired[e]) or (not stuck[e] and not fired[e]) else "stick"
                for e in range(ne)]  # fmt: skip
        new_stuck, new_anchor, ye = _resolve2d(model, te, ye, stuck, new_anchor, zero, pref)
        for e in range(ne):
            kind = None
            if stuck[e] and not new_stuck[e]:
                kind = "slip"
            elif not stuck[e] and new_stuck[e]:
                kind = "stick"
            elif not stuck[e] and zero[e] and model.active[e]:
                kind = "reverse"
            if kind is not None:
                events.append((te, int(model.elements[e][0]), kind))
                event_y.append(ye.copy())
        if len(events) > max_events:
            raise RuntimeError(f"more than max_events = {max_events} transitions")
        stall = stall + 1 if te <= t else 0
        if stall > stall_limit:
            raise RuntimeError(f"event loop without progress at t = {te}")
        stuck, anchor, t, y = new_stuck, new_anchor, te, ye
        if t >= t_end:
            idx = np.flatnonzero(np.isnan(out_q[:, 0]) & (t_eval >= t))
            if idx.size:
                sample(_Segment2D(model, stuck, anchor), idx, np.repeat(y[:, None], idx.size, axis=1))
            break

    if np.isnan(out_q).any():
        raise RuntimeError("internal error: some output samples were not filled")
    nfac = np.array([1.0 + (0.0 if sz is None else sz(float(ti))) for ti in t_eval])
    return {
        "t": t_eval, "q": out_q, "qd": out_qd, "f": out_f, "stuck": out_stuck, "normal_factor": nfac,
        "events": events,
        "event_q": np.array([y_[:n] for y_ in event_y]).reshape(-1, n),
        "event_qd": np.array([y_[n:] for y_ in event_y]).reshape(-1, n),
        "n_segments": n_segments, "n_reanchors": n_reanchors, "nfev": nfev,
    }  # fmt: skip
