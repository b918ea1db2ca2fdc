"""``simulate_2d``: a bidirectional bridge under a record pair at an incidence angle.

Units: SI inside; the incidence angle in degrees at the interface (``incidence_deg``). The
record's first component ``h1`` makes the angle theta with the longitudinal axis x,
counter-clockwise seen from above: ``ag_x = h1 cos(theta) - h2 sin(theta)``, ``ag_y = h1 sin(theta)
+ h2 cos(theta)`` (``GroundMotionPair.components``). Each component is sampled on the step grid
by linear interpolation, zero after the record's end (eq. 14b, as 1-D).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from .._threads import single_blas
from ..model import _validate as check
from ..motion.ground_motion import GroundMotion
from ..sim.limits import check_buffers
from ..sim.results import SimulationResult
from ..sim.simulator import bytes_per_step, check_time_step
from .results import BiaxialResult
from .stepper import Stepper2D, as_biaxial_model
from .vertical import run_vertical


def _components(motion, incidence_deg: float) -> tuple[GroundMotion, GroundMotion, str]:
    """The longitudinal and transverse records of ``motion`` at the incidence angle."""
    if isinstance(motion, GroundMotion):
        th = math.radians(incidence_deg)
        c, s = math.cos(th), math.sin(th)
        a = motion.acceleration
        return GroundMotion(c * a, motion.dt, motion.name), GroundMotion(s * a, motion.dt, motion.name), motion.name
    if hasattr(motion, "components") and hasattr(motion, "dt"):
        ax, ay = motion.components(incidence_deg)
        name = getattr(motion, "name", "")
        return GroundMotion(ax, motion.dt, name), GroundMotion(ay, motion.dt, name), name
    raise TypeError(f"motion must be a GroundMotionPair or a GroundMotion, got {type(motion).__name__}")


@single_blas
def simulate_2d(bridge, motion, dt: float = 0.005, *, incidence_deg: float = 0.0, capacity=None,
                duration: float | None = None, vertical: bool = True,
                pendulum_stiffness=None) -> BiaxialResult:  # fmt: skip
    """Simulate a bidirectional bridge under a record pair at a constant step.

    Parameters
    ----------
    bridge : BiaxialBridgeSpec or BiaxialModel
        The bridge (e.g. ``fpb_env.biaxial.biaxial_paper_bridge("isolated")``).
    motion : GroundMotionPair or GroundMotion
        The two horizontal components [m/s^2]; a single ``GroundMotion`` is the pair (h1, 0).
    dt : float
        Time step [s].
    incidence_deg : float
        Angle of the first component from the longitudinal axis [deg] (finite).
    capacity : float or array_like, optional
        Capacity multipliers: a constant, ``(q,)`` or ``(n_steps, q)`` with ``q`` the friction
        elements of both directions (x first; a coupled bearing reads its x entry).
    duration : float, optional
        Simulated time [s]; the record's by default.
    vertical : bool
        With a record that has a vertical component (``motion.vertical``), True (default) runs
        the vertical path (:func:`fpb_env.biaxial.vertical.run_vertical`: the bearings' normal
        loads ``N = W (1 + a_gz / g)`` drive their friction circles and pendulum stiffness
        ``N / R``); False ignores the component.
    pendulum_stiffness : array_like, optional
        ``W / R`` [N/m] of each friction element in the stepper's order (x elements, then y; 0
        for devices), for the vertical path of a model without a spec (``from_matrices``); from
        the spec's bearings otherwise.

    Returns
    -------
    BiaxialResult
    """
    theta = check.number("incidence_deg", incidence_deg)
    vertical = check.boolean("vertical", vertical)
    gx, gy, name = _components(motion, theta)
    av = getattr(motion, "vertical", None) if vertical else None
    dt = check.positive("dt", dt)
    T = gx.duration if duration is None else check.positive("duration", duration)
    model = as_biaxial_model(bridge)
    n_steps = math.floor(T / dt + 1e-9)
    per_step = 2 * (bytes_per_step(2 * model.x.n_dof, model.x.n_friction)
                    + bytes_per_step(2 * model.y.n_dof, model.y.n_friction)) + 8 * (6 + model.n_friction)  # fmt: skip
    check_buffers(n_steps, per_step, dt=dt, duration=T, what="simulate_2d")
    if n_steps < 1:
        raise ValueError(f"dt = {dt:g} s is longer than the duration {T:g} s: no step to take")
    if av is not None and (model.x.has_hinges or model.y.has_hinges):
        raise ValueError("pier hinges are not supported on the vertical path of simulate_2d in this version: "
                         f"{name or 'the record'} has a vertical component; pass vertical=False to run it "
                         "horizontally")  # fmt: skip
    stepper = Stepper2D(model, dt, max_block=n_steps)
    check_time_step(model.x, dt)
    check_time_step(model.y, dt)
    t = np.arange(n_steps + 1) * dt
    ag = np.column_stack([gx.sample(t), gy.sample(t)])
    q = model.n_friction
    cap = stepper.layout.checked_input(ag[1:], capacity, ())[1]
    stepper.reset(ag[0])
    runs = (None, None)
    if av is None:
        stepper.advance(np.ascontiguousarray(ag[1:]), cap)
    else:
        runs = run_vertical(stepper, GroundMotion(np.asarray(av), motion.dt).sample(t), ag, cap, pendulum_stiffness)
    Zx, Zy = stepper.physical(n_steps)
    qx = model.x.n_friction
    parts = []
    lay = stepper.layout
    hx = lay.sx.holds
    for d, Zd, cols, s, gcols in ((0, Zx, slice(0, qx), lay.sx, slice(0, hx)),
                                  (1, Zy, slice(qx, q), lay.sy, slice(hx, lay.holds))):  # fmt: skip
        Z = np.vstack([np.zeros((1, Zd.shape[1])), Zd])
        F = np.vstack([np.zeros((1, cols.stop - cols.start)), stepper.F[:n_steps, cols]])
        S = np.vstack([np.zeros((1, cols.stop - cols.start), dtype=np.int8), stepper.S[:n_steps, cols]])
        V = np.vstack([np.zeros((1, cols.stop - cols.start)), stepper.V[:n_steps, cols]])
        C = np.vstack([cap[:1, cols], cap[:, cols]])
        # the 1-D result's builder reads the model, dt, method, system and solver counts of a stepper
        # and the hinge holds' forces (the bubbles within each step) of this direction's sliders
        view = SimpleNamespace(model=s.model, dt=dt, method="exact", system=s.system, iters=stepper.iters,
                               holds=s.holds, step_model=s.step_model, G=stepper.G[:n_steps, gcols])  # fmt: skip
        parts.append(SimulationResult.build(view, t, ag[:, d], Z, F, S, V, C, name, vertical=runs[d]))
    iters = np.concatenate([[0], stepper.iters[:n_steps]])
    return BiaxialResult(parts[0], parts[1], model, theta, iters)
