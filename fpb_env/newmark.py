"""Conventional Newmark integration with regularised friction: the baseline for accuracy vs cost.

The same ``StructuralModel`` as ``simulate`` (``M q'' + C q' + K q = B f + E ag``, friction force
``f_j`` on the deck along +x, sliding velocity ``v = B^T q'``), integrated with the average-
acceleration Newmark rule (gamma = 1/2, beta = 1/4) at a constant step, with Newton iterations in
every step and no subdivision. The set-valued stick/slip law is replaced by a single-valued one:

``"elastoplastic"``
    A stiff elastic-perfectly-plastic (bilinear) element in series with the slider, the usual
    model of commercial codes (OpenSees' ``flatSliderBearing``): initial stiffness
    ``k0 = mu_min W / yield_disp`` (constant), yield force ``cap(v) = W mu(|v|)`` (Mokha law),
    return mapping on the trial force ``f_tr = f_n - k0 (s - s_n)`` with ``s = B^T q``.
    Consistent tangent: ``-k0`` elastic, ``sign(f_tr) dcap/dv`` plastic.
``"tanh"``
    Smoothed Coulomb/Mokha: ``f = -cap(v) tanh(v / v_eps)``.

Both only approach the exact stick/slip model as ``yield_disp`` (or ``v_eps``) and dt tend to zero;
``fpb_env.simulate`` solves the stick/slip problem exactly at every step. Units SI; peaks in the
paper's Table II units (kN, kN-m, cm), with the keys of ``SimulationResult.peaks()``.

Initial conditions as in ``simulate``: at rest, friction forces zero.
"""

from __future__ import annotations

import time as _time

import numpy as np
from numba import njit

from .assembly import StructuralModel
from .ground_motion import GroundMotion
from .units import CM, KN

ELASTOPLASTIC, TANH = 0, 1
REGULARISATIONS = {"elastoplastic": ELASTOPLASTIC, "tanh": TANH}


@njit(cache=True)
def _friction(mode, s, v, s_n, f_n, W, mu_max, mu_min, rate, k0, v_eps, f, dfds, dfdv):
    """Regularised friction forces ``f`` and their derivatives by slip ``s`` and velocity ``v``."""
    for j in range(W.size):
        dmu = (mu_max[j] - mu_min[j]) * np.exp(-rate[j] * abs(v[j]))
        cap = W[j] * (mu_max[j] - dmu)
        dcap = W[j] * rate[j] * dmu * np.sign(v[j])  # d cap / d v
        if mode == ELASTOPLASTIC:
            f_tr = f_n[j] - k0[j] * (s[j] - s_n[j])
            if abs(f_tr) <= cap:  # elastic
                f[j] = f_tr
                dfds[j] = -k0[j]
                dfdv[j] = 0.0
            else:  # plastic: return to the yield surface
                sg = np.sign(f_tr)
                f[j] = sg * cap
                dfds[j] = 0.0
                dfdv[j] = sg * dcap
        else:
            th = np.tanh(v[j] / v_eps)
            f[j] = -cap * th
            dfds[j] = 0.0
            dfdv[j] = -dcap * th - cap * (1.0 - th * th) / v_eps


@njit(cache=True)
def _matvec(A, x, out):
    for i in range(A.shape[0]):
        acc = 0.0
        for j in range(A.shape[1]):
            acc += A[i, j] * x[j]
        out[i] = acc


@njit(cache=True)
def _solve(A, b, x):
    """``x = A^-1 b`` by Gaussian elimination with partial pivoting (``A``, ``b`` overwritten).

    A plain loop: small systems, and much quicker to compile than ``np.linalg.solve``."""
    n = b.size
    for c in range(n):
        p = c
        for r in range(c + 1, n):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for j in range(n):
                A[c, j], A[p, j] = A[p, j], A[c, j]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            fac = A[r, c] / A[c, c]
            if fac != 0.0:
                for j in range(c, n):
                    A[r, j] -= fac * A[c, j]
                b[r] -= fac * b[c]
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]


@njit(cache=True)
def _residual(u, ag, state, mats, law, mode, a0, a1, v_eps, work, R):
    """Newmark velocity and acceleration of the trial ``u`` and the residual ``R`` of eq. 8,
    ``E ag + B f - M q'' - C q' - K q``; returns ``|R|``. The friction forces and their
    derivatives are left in ``work``."""
    u_n, qd_n, qdd_n, f_n, s_n = state
    M, C, K, B, BT, E = mats
    W, mu_max, mu_min, rate, k0 = law
    qd, qdd, s, v, f, dfds, dfdv, tmp = work
    n = u.size
    for i in range(n):
        du = u[i] - u_n[i]
        qd[i] = a1 * du - qd_n[i]
        qdd[i] = a0 * du - 2.0 * a1 * qd_n[i] - qdd_n[i]
    _matvec(BT, u, s)
    _matvec(BT, qd, v)
    _friction(mode, s, v, s_n, f_n, W, mu_max, mu_min, rate, k0, v_eps, f, dfds, dfdv)
    _matvec(B, f, R)
    for i in range(n):
        R[i] += E[i] * ag
    for A, x in ((M, qdd), (C, qd), (K, u)):
        _matvec(A, x, tmp)
        for i in range(n):
            R[i] -= tmp[i]
    return np.sqrt(np.sum(R * R))


@njit(cache=True)
def _run(mats, law, mode, ag, dt, v_eps, tol, f_ref, max_iter, qdd0, Q, QD, F, iters, converged):
    """Average-acceleration Newmark with Newton (and backtracking on |R|) in every step.

    Converged when the last Newton correction is below ``tol`` max(|q|, 1 mm) or the residual
    below ``tol f_ref``."""
    M, C, K, B, BT, E = mats
    n, q = M.shape[0], B.shape[1]
    a0 = 4.0 / (dt * dt)
    a1 = 2.0 / dt
    K_lin = a0 * M + a1 * C + K
    u_n, qd_n, qdd_n = Q[0].copy(), QD[0].copy(), qdd0.copy()
    f_n, s_n = np.zeros(q), np.empty(q)
    _matvec(BT, u_n, s_n)
    state = (u_n, qd_n, qdd_n, f_n, s_n)
    work = (np.empty(n), np.empty(n), np.empty(q), np.empty(q), np.empty(q), np.empty(q),
            np.empty(q), np.empty(n))  # fmt: skip
    qd, qdd, s, v, f, dfds, dfdv, _ = work
    u, u_try, R, R_try = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    du, rhs, J = np.empty(n), np.empty(n), np.empty((n, n))
    for k in range(ag.size - 1):
        w = ag[k + 1]
        u[:] = u_n
        r_norm = _residual(u, w, state, mats, law, mode, a0, a1, v_eps, work, R)
        it = 0
        ok = False
        while it < max_iter:
            it += 1
            # tangent: K_lin - B diag(df/ds + a1 df/dv) B^T
            for i in range(n):
                for j in range(n):
                    acc = K_lin[i, j]
                    for e in range(q):
                        acc -= B[i, e] * (dfds[e] + a1 * dfdv[e]) * B[j, e]
                    J[i, j] = acc
            rhs[:] = R
            _solve(J, rhs, du)
            lam = 1.0
            for _ in range(30):  # backtracking: the first step length that lowers |R|
                for i in range(n):
                    u_try[i] = u[i] + lam * du[i]
                rn = _residual(u_try, w, state, mats, law, mode, a0, a1, v_eps, work, R_try)
                if rn < r_norm or lam < 1e-6:
                    break
                lam *= 0.5
            u[:] = u_try
            R[:] = R_try
            r_norm = rn
            step = lam * np.max(np.abs(du))
            if step <= tol * max(np.max(np.abs(u)), 1e-3) or r_norm <= tol * f_ref:
                ok = True
                break
        # commit: qd, qdd, s, f are those of the accepted u
        u_n[:] = u
        qd_n[:] = qd
        qdd_n[:] = qdd
        f_n[:] = f
        s_n[:] = s
        Q[k + 1] = u
        QD[k + 1] = qd
        F[k + 1] = f
        iters[k + 1] = it
        converged[k + 1] = ok


def peaks_from_response(
    model: StructuralModel, q: np.ndarray, f: np.ndarray | None = None
) -> dict[str, float]:
    """Peak absolute responses of a displacement history ``q`` (n_t, n_dof) in the units and with
    the keys of ``SimulationResult.peaks()`` (VP kN, MP kN-m, DP/DB/S cm, AR kN, FD kN)."""
    Y = np.asarray(q) @ model.outputs.T
    col = {lab: Y[:, i] for i, lab in enumerate(model.output_labels)}
    pk = lambda a: float(np.max(np.abs(a)))  # noqa: E731
    n = sum(1 for lab in model.output_labels if lab.startswith("DP"))
    out: dict[str, float] = {}
    for i in range(1, n + 1):
        out[f"VP{i}"] = pk(col[f"VP{i}"]) / KN
    for i in range(1, n + 1):
        out[f"MP{i}"] = pk(col[f"MP{i}"]) / KN
    for i in range(1, n + 1):
        out[f"DP{i}"] = pk(col[f"DP{i}"]) / CM
    for i in range(1, n + 1):
        out[f"DB{i}"] = pk(col[f"DB{i}"]) / CM
    ar = [lab for lab in model.output_labels if lab.startswith(("AR_", "deck_end_force_"))]
    if ar:
        stack = np.column_stack([col[lab] for lab in ar])
        out["AR"] = pk(stack[np.arange(stack.shape[0]), np.argmax(np.abs(stack), axis=1)]) / KN
    else:
        out["AR"] = 0.0
    for i in range(1, n + 1):
        out[f"S{i}"] = pk(col[f"DB{i}"] - col[f"DP{i}"]) / CM
    if model.device_index is not None and f is not None:
        out["FD"] = pk(np.asarray(f)[:, model.device_index]) / KN
    return out


def simulate_newmark(
    model,
    ground_motion: GroundMotion,
    dt: float,
    regularisation: str = "elastoplastic",
    yield_disp: float = 1e-4,
    v_eps: float = 1e-3,
    *,
    duration: float | None = None,
    tol: float = 1e-10,
    max_iter: int = 50,
) -> dict:
    """Simulate with average-acceleration Newmark and a regularised friction law.

    Parameters
    ----------
    model : StructuralModel or BridgeSpec
        The bridge (a spec is assembled).
    ground_motion : GroundMotion
        Ground acceleration [m/s^2], sampled at ``t_k = k dt`` by linear interpolation (as in
        ``simulate``).
    dt : float
        Constant time step [s].
    regularisation : {"elastoplastic", "tanh"}
        Friction law (see the module docstring).
    yield_disp : float
        Elastic slip at breakaway [m] of the elastoplastic element: ``k0 = mu_min W / yield_disp``.
    v_eps : float
        Velocity scale [m/s] of the tanh law.
    duration : float, optional
        Simulated time [s]; the record's duration by default.
    tol : float
        Newton tolerance on the displacement increment, relative to max(|q|, 1 mm).
    max_iter : int
        Newton iterations per step at most (a step that does not converge is kept and counted).

    Returns
    -------
    dict
        ``time`` (n_t,) [s], ``ag`` [m/s^2], ``q``, ``qd`` (n_t, n_dof) [m, m/s], ``f``
        (n_t, n_friction) friction forces on the deck [N], ``iterations`` (n_t,) Newton
        iterations per step, ``not_converged`` (number of steps that hit ``max_iter``),
        ``peaks`` (Table II keys and units), ``wall_time`` [s] and the settings.
    """
    from .simulator import as_model

    t_start = _time.perf_counter()
    m = as_model(model)
    if regularisation not in REGULARISATIONS:
        raise ValueError(
            f"regularisation must be one of {sorted(REGULARISATIONS)}, got {regularisation!r}"
        )
    if not isinstance(ground_motion, GroundMotion):
        raise TypeError(f"ground_motion must be a GroundMotion, got {type(ground_motion).__name__}")
    dt = float(dt)
    if not np.isfinite(dt) or dt <= 0:
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    if not yield_disp > 0 or not v_eps > 0:
        raise ValueError("yield_disp and v_eps must be positive")
    T = ground_motion.duration if duration is None else float(duration)
    n_steps = int(np.floor(T / dt + 1e-9))
    t = np.arange(n_steps + 1) * dt
    ag = np.ascontiguousarray(ground_motion.sample(t))
    fr = m.friction
    W = np.array([e.normal_load for e in fr], dtype=float)
    mu_max = np.array([e.mu_max for e in fr], dtype=float)
    mu_min = np.array([e.mu_min for e in fr], dtype=float)
    rate = np.array([e.rate for e in fr], dtype=float)
    k0 = W * mu_min / yield_disp
    n, q = m.n_dof, m.n_friction
    Q = np.zeros((n_steps + 1, n))
    QD = np.zeros((n_steps + 1, n))
    F = np.zeros((n_steps + 1, q))
    iters = np.zeros(n_steps + 1, dtype=np.int64)
    conv = np.ones(n_steps + 1, dtype=np.bool_)
    c = np.ascontiguousarray
    B = c(m.friction_location.reshape(n, q), dtype=float)
    E = c(m.ground_load, dtype=float)
    qdd0 = np.linalg.solve(m.mass, E * ag[0])  # at rest, friction forces zero
    mats = (c(m.mass), c(m.damping), c(m.stiffness), B, c(B.T), E)
    law = (W, mu_max, mu_min, rate, k0)
    f_ref = float(np.linalg.norm(E) * np.abs(ag).max() + (W * mu_max).sum())  # [N]
    _run(mats, law, REGULARISATIONS[regularisation], ag, dt, float(v_eps), float(tol), f_ref,
         int(max_iter), qdd0, Q, QD, F, iters, conv)  # fmt: skip
    peaks = peaks_from_response(m, Q, F)
    return {
        "time": t,
        "ag": ag,
        "q": Q,
        "qd": QD,
        "f": F,
        "iterations": iters,
        "not_converged": int((~conv).sum()),
        "peaks": peaks,
        "wall_time": _time.perf_counter() - t_start,
        "dt": dt,
        "regularisation": regularisation,
        "yield_disp": float(yield_disp),
        "v_eps": float(v_eps),
        "k0": k0,
    }
