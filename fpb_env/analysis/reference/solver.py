"""The segment-by-segment integration of the event-driven reference (see
:mod:`fpb_env.analysis.reference`)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import eigh

from .core import _as_vector, _Model, _Segment
from .resolve import _resolve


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
