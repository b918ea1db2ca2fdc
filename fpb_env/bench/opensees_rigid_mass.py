"""OpenSees 3-D: a rigid mass on one ``singleFPBearing`` (the simplest case of the bidirectional side by side).

A mass m on a ``singleFPBearing`` whose concave dish (node 1) is fixed; the mass node 2 has the
mass m in X and Y, none in Z, and its rotations fixed (the element's P-Delta moment goes into
them). The normal force is the load -W (W = m g) in a static step, then -W a_gz(t)/g during the
transient (a_gz positive up): N(t) = W (1 + a_gz/g) exactly, as ours (no vertical dynamics in
either model; the massless Z DOF is held by the bearing's axial spring alone). The horizontal
ground motion is the nodal load -m ag(t) in X and Y (relative coordinates: the UniformExcitation of
openseespy 3.7.1 doubles the inertia of ``-mass`` elements, see :mod:`fpb_env.bench.opensees_model`).
No damping. The bearing and its pendulum variants (``"element"``, ``"spring"``) are those of
:mod:`fpb_env.bench.opensees_3d`. :func:`rigid_mass_push` and :func:`rigid_mass_free` are the
closed-form checks (the stick circle |F| = mu W, the Coulomb-damped pendulum). SI units.
"""

from __future__ import annotations

import time

import numpy as np

from fpb_env.units import STANDARD_GRAVITY

from .opensees_3d import _bearing, _steps, _vertical_pattern
from .opensees_analysis import static_loads, transient
from .opensees_model import OPENSEES_YIELD_DISP


def rigid_mass_build(ops, mass: float, radius: float, friction, gravity: float = STANDARD_GRAVITY,
                     yield_disp: float = OPENSEES_YIELD_DISP, pendulum: str = "element") -> float:  # fmt: skip
    """The rigid mass on one ``singleFPBearing``, after its static gravity step; returns W = m g [N].

    Node 1: the dish (fixed); node 2: the mass (X, Y free with the mass m; Z free, massless;
    rotations fixed). Element 1: the bearing (friction model 1).
    """
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.node(2, 0.0, 0.0, 0.0)
    ops.fix(2, 0, 0, 0, 1, 1, 1)
    ops.mass(2, float(mass), float(mass), 0.0, 0.0, 0.0, 0.0)
    W = float(mass) * gravity
    _bearing(ops, 1, 2, 1, friction, radius, W, yield_disp, pendulum)
    static_loads(ops, {2: W})
    return W




def rigid_mass_run(ops, mass: float, radius: float, friction, ag: np.ndarray, record_dt: float, dt: float,
                   n_steps: int, gravity: float = STANDARD_GRAVITY, substeps: int = 1,
                   yield_disp: float = OPENSEES_YIELD_DISP, pendulum: str = "element") -> dict:  # fmt: skip
    """The rigid mass under a 3-component record.

    Parameters
    ----------
    mass : float
        m [kg].
    radius : float
        R [m].
    friction : CoulombFriction or MokhaFriction
        The bearing's law.
    ag : ndarray (n_samples, 2) or (n_samples, 3)
        Ground accelerations X, Y (and Z, positive up) at the record's step [m/s^2].
    record_dt : float
        The record's step [s].
    dt : float
        Output step [s]; OpenSees steps dt / ``substeps``.
    n_steps : int
        Steps of dt.

    Returns
    -------
    dict
        ``t`` (n + 1,) [s]; ``u`` (n + 1, 2) the sliding displacement X, Y [m]; ``f`` (n + 1, 2) the
        bearing shear on the mass [N] (friction plus pendulum); ``N`` (n + 1,) [N]; ``whole_s``,
        ``core_s`` wall times [s]; ``retried_by``, ``failed``.
    """
    t0 = time.perf_counter()
    ag = np.asarray(ag, dtype=float)
    W = rigid_mass_build(ops, mass, radius, friction, gravity, yield_disp, pendulum)
    for d in range(2):
        ops.timeSeries("Path", 2 + d, "-dt", float(record_dt), "-values", *ag[:, d].tolist())
        ops.pattern("Plain", 2 + d, 2 + d)
        load = [0.0] * 6
        load[d] = -float(mass)
        ops.load(2, *load)
    if ag.shape[1] > 2:
        _vertical_pattern(ops, 4, ag[:, 2], record_dt, gravity, {2: W})
    transient(ops)

    k_spring = W / radius if pendulum == "spring" else 0.0

    def read():
        # basic forces: N (axial, compression < 0), Vy (X), Vz (-Y), the mass's reaction on the element
        q = ops.eleResponse(1, "basicForce")
        ux, uy = ops.nodeDisp(2, 1), ops.nodeDisp(2, 2)
        return [ux, uy, -q[1] - k_spring * ux, q[2] - k_spring * uy, -q[0]]

    t1 = time.perf_counter()
    rows, retried, failed = _steps(ops, n_steps, dt, substeps, read)
    t2 = time.perf_counter()
    ops.wipe()
    rows = np.vstack([[0.0, 0.0, 0.0, 0.0, W], rows]) if len(rows) else np.array([[0.0, 0.0, 0.0, 0.0, W]])
    return {"t": np.arange(len(rows)) * dt, "u": rows[:, :2], "f": rows[:, 2:4], "N": rows[:, 4], "core_s": t2 - t1,
            "whole_s": time.perf_counter() - t0, "retried_by": retried, "failed": failed}  # fmt: skip




def rigid_mass_push(ops, mass: float, radius: float, friction, angle_deg: float, force_max: float, n: int = 200,
                    gravity: float = STANDARD_GRAVITY, pendulum: str = "element") -> dict:  # fmt: skip
    """Static push of the rigid mass: a horizontal force at ``angle_deg`` from X, raised from 0 to
    ``force_max`` [N] in ``n`` load steps. Returns ``force`` (n + 1,) [N] and ``u`` (n + 1, 2) [m]."""
    W = rigid_mass_build(ops, mass, radius, friction, gravity, pendulum=pendulum)
    th = np.radians(angle_deg)
    ops.timeSeries("Linear", 2)
    ops.pattern("Plain", 2, 2)
    ops.load(2, float(np.cos(th)), float(np.sin(th)), 0.0, 0.0, 0.0, 0.0)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 50)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", float(force_max) / n)
    ops.analysis("Static")
    f, u = [0.0], [(0.0, 0.0)]
    for _ in range(n):
        if ops.analyze(1) != 0:
            raise RuntimeError("OpenSees push step failed")
        f.append(ops.getLoadFactor(2))
        u.append((ops.nodeDisp(2, 1), ops.nodeDisp(2, 2)))
    ops.wipe()
    return {"force": np.array(f), "u": np.array(u), "W": W}


def rigid_mass_free(ops, mass: float, radius: float, friction, v0: float, angle_deg: float, dt: float,
                    n_steps: int, gravity: float = STANDARD_GRAVITY, pendulum: str = "element") -> dict:  # fmt: skip
    """Free sliding of the rigid mass from the centre with the initial velocity ``v0`` [m/s] at
    ``angle_deg`` from X (no ground motion). Returns ``t`` and ``u`` (n + 1, 2) [m]."""
    rigid_mass_build(ops, mass, radius, friction, gravity, pendulum=pendulum)
    th = np.radians(angle_deg)
    ops.setNodeVel(2, 1, float(v0 * np.cos(th)), "-commit")
    ops.setNodeVel(2, 2, float(v0 * np.sin(th)), "-commit")
    transient(ops)
    rows, _, failed = _steps(ops, n_steps, dt, 1, lambda: (ops.nodeDisp(2, 1), ops.nodeDisp(2, 2)))
    ops.wipe()
    if failed:
        raise RuntimeError("OpenSees free-sliding run failed")
    u = np.vstack([[0.0, 0.0], rows])
    return {"t": np.arange(len(u)) * dt, "u": u}
