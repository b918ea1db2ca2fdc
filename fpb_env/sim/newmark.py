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

from .._compiled.newmark_kernel import REGULARISATIONS, _run
from ..model import _validate as check
from ..model._validate import show as _show
from ..model.assembly import StructuralModel
from ..motion.ground_motion import GroundMotion
from ..units import CM, KN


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
            f"regularisation must be one of {sorted(REGULARISATIONS)}, got {_show(regularisation)}"
        )
    if not isinstance(ground_motion, GroundMotion):
        raise TypeError(f"ground_motion must be a GroundMotion, got {type(ground_motion).__name__}")
    dt = check.positive("dt", dt)
    yield_disp, v_eps = check.positive("yield_disp", yield_disp), check.positive("v_eps", v_eps)
    tol = check.positive("tol", tol)
    max_iter = check.integer("max_iter", max_iter, low=1)
    T = ground_motion.duration if duration is None else check.positive("duration", duration)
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
