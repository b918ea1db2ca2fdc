"""The stepping core shared by ``simulate()`` and the Gymnasium environment.

Units: SI. State ``z = [q; q_dot]`` relative to the ground; friction forces ``f`` [N] positive on
the deck along +x (see ``assembly``). Time ``t_k = k dt``; the ground acceleration is sampled on
that grid by linear interpolation of the record (eq. 14b), zero after its end.

Initial conditions: at rest, ``f[0] = 0``, all friction elements stuck.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg

from .._compiled.kernel import STATE_LIMIT, run_steps
from .._compiled.layout import (
    FULL,
    MODAL,
    History,
    StepModel,
    entry_point,
    history,
    hold_flag,
    plain,
    solver_cache,
    solver_work,
    step_model,
)
from .._compiled.linalg import _mul
from .._compiled.shear_balance import EXACT, PAPER
from .._threads import single_blas
from ..model import _validate as check
from ..model._validate import show as _show
from ..model.assembly import StructuralModel, assemble
from ..model.bridge import BridgeSpec
from ..model.modal import modal_analysis
from ..motion.ground_motion import GroundMotion
from .checks import check_energy_balance
from .hold import hinge_hold as _hinge_hold
from .limits import check_buffers
from .state_access import StateAccess
from .state_space import ContinuousSystem, continuous_system, discretize

METHODS = {"exact": EXACT, "paper": PAPER}
_F8 = np.dtype(np.float64)


def as_model(bridge: BridgeSpec | StructuralModel) -> StructuralModel:
    """Assemble a spec, or pass an assembled model through."""
    if isinstance(bridge, StructuralModel):
        return bridge
    if isinstance(bridge, BridgeSpec):
        return assemble(bridge)
    raise TypeError(f"bridge must be a BridgeSpec or StructuralModel, got {type(bridge).__name__}")


def _number(name: str, value) -> float:
    """``value`` as a positive finite float, else a ValueError naming ``name`` (a bool or a
    string: ``_validate.ArgumentTypeError``, a ValueError too)."""
    return check.positive(name, value)


def _count(name: str, value) -> int:
    """``value`` as a positive int, else a ValueError naming ``name``."""
    return check.integer(name, value, low=1)


def bytes_per_step(n2: int, q: int) -> int:
    """Bytes of the history buffers of one step of one bridge (``Stepper``: the stepper's and the
    physical states, forces, status, sliding velocities, solver counts) [bytes]."""
    return 8 * 2 * n2 + 8 * 2 * q + q + 4


def check_time_step(model: StructuralModel, dt: float) -> None:
    """Warn once if dt exceeds half the period of a mode with at least 5 % effective mass.

    The paper (Figures 7-8) shows that dt/T_i > 0.5 distorts the friction hysteresis.
    """
    modes = modal_analysis(model)
    bad = (modes.effective_mass_ratio >= 0.05) & (dt > 0.5 * modes.periods)
    if bad.any():
        T = float(modes.periods[bad].min())
        warnings.warn(
            f"dt = {dt} s exceeds half the period ({T:.4g} s) of a mode with "
            f"{100 * modes.effective_mass_ratio[bad].max():.0f} % effective mass; the hysteresis "
            "will be distorted (the paper's Figures 7-8)",
            stacklevel=3,
        )


class Stepper(StateAccess):
    """Exact constant-step integrator of one bridge (eq. 15 with the shear balance).

    Parameters
    ----------
    bridge : BridgeSpec or StructuralModel
        The bridge.
    dt : float
        Time step [s].
    method : {"exact", "paper"}
        Shear-balance solver (see ``shear_balance``).
    max_block : int
        Largest number of steps one ``advance`` call takes without reallocating.
    linear : {"auto", "modal", "full"}
        Coordinates of the linear part (see ``kernel``): "modal" needs classical damping and is
        O(n) per step; "full" keeps the full matrices (the check path). "auto" takes modal
        where the damping is classical.

    Attributes
    ----------
    Z, F, S, V : ndarray
        After ``advance(ag, ...)``, rows ``[:len(ag)]`` hold the physical state ``[q; q_dot]``,
        friction forces [N], status (0 stuck, +-1 sliding) and sliding velocities [m/s].
    """

    @single_blas
    def __init__(self, bridge, dt: float, method: str = "exact", max_block: int = 1,
                 linear: str = "auto") -> None:  # fmt: skip
        if not isinstance(method, str) or method not in METHODS:
            raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
        if not isinstance(linear, str) or linear not in ("auto", "modal", "full"):
            raise ValueError(f"linear must be 'auto', 'modal' or 'full', got {_show(linear)}")
        dt = _number("dt", dt)
        max_block = _count("max_block", max_block)
        self.model = m = as_model(bridge)
        check_energy_balance(m)  # warns once per model whose energy balance fails (sim.checks)
        self._q = m.n_friction
        self.dt = dt
        self.method = method
        self.system = continuous_system(m)
        n, q = m.n_dof, m.n_friction
        phi = _classical_modes(m)
        if linear == "modal" and phi is None:
            raise ValueError("linear='modal' needs classical damping (Phi' C Phi diagonal)")
        self.linear = "modal" if (linear != "full" and phi is not None) else "full"
        if self.linear == "modal":
            # eta'' + diag(Phi'C Phi) eta' + diag(omega^2) eta = Phi'B f + Phi'E ag: exact
            lam = np.diag(phi.T @ m.stiffness @ phi)
            dmp = np.diag(phi.T @ m.damping @ phi)
            A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(lam), -np.diag(dmp)]])
            Bf = np.vstack([np.zeros((n, q)), phi.T @ m.friction_location])
            Bg = np.concatenate([np.zeros(n), phi.T @ m.ground_load])
            own = ContinuousSystem(A, Bf, Bg)  # the stepper's own coordinates
            d = discretize(own, dt)
            self._to_phys = np.kron(np.eye(2), phi)  # z_phys = T z_modal
            self._to_modal = np.kron(np.eye(2), phi.T @ m.mass)  # Phi^-1 = Phi' M
            Cv = np.hstack([np.zeros((q, n)), m.friction_location.T @ phi])
            Bu = m.friction_location.T @ phi  # slider displacements u = B' q = B' Phi eta
            i = np.arange(n)
            diag = [d.A[i, i], d.A[i, n + i], d.A[n + i, i], d.A[n + i, n + i]]
        else:
            own = self.system
            d = discretize(own, dt)
            self._to_phys = self._to_modal = None
            Cv = np.hstack([np.zeros((q, n)), m.friction_location.T])
            Bu = m.friction_location.T
            diag = [np.zeros(n)] * 4
        self.discrete = d
        D = Cv @ d.B1
        fr = m.friction
        hold = _hinge_hold(fr, own, d, Cv, Bu, D, dt) if method == "exact" else {}
        self._h = h = hold["Hx"].size if hold else 0
        self._held = hold_flag(h)
        #: the constant record of the compiled step (``layout.StepModel``): B0, B1 transposed and
        #: the velocity columns of Cv, the kernel's layout
        self.step_model = step_model(
            linear=MODAL if self.linear == "modal" else FULL, A=d.A, a11=diag[0], a12=diag[1],
            a21=diag[2], a22=diag[3], B0=d.B0.T, B1=d.B1.T, E0=d.E0, E1=d.E1, Cv=Cv[:, n:], D=D,
            K=hold.pop("K") if h else _stick_gain(D, Cv[:, n:]), W=np.array([e.normal_load for e in fr]),
            mu_max=np.array([e.mu_max for e in fr]), mu_min=np.array([e.mu_min for e in fr]),
            rate=np.array([e.rate for e in fr]), method=METHODS[method], **hold,
        )  # fmt: skip
        self._work = plain(solver_work(q + h, 2 * n))
        self._alloc(max_block)
        self.reset()
        self._fast_kernel()

    def _fast_kernel(self) -> None:
        """``run_steps``'s entry point for this stepper's argument types (``layout.entry_point``)."""
        q = self.model.n_friction
        self._run = entry_point(run_steps, self._kmodel, self._held, self._z, self._f, 0.0, self._status,
                                self._v, np.zeros(1), np.zeros((1, q)), self._khist, self._cache,
                                self._work)  # fmt: skip

    def _alloc(self, size: int) -> None:
        n2, q = 2 * self.model.n_dof, self.model.n_friction
        check_buffers(size, bytes_per_step(n2, q), dt=self.dt, duration=size * self.dt,
                      what="Stepper.advance")  # fmt: skip
        self._hist = h = history(size, n2, q, h=self._h)
        self._khist = plain(h)
        self._Zk = h.Z
        self._Zp = self._Zk if self._to_phys is None else np.zeros((size, n2))
        self._rows = 0  # rows of _Zp that are stale (modal path converts on access)
        self.F, self.S, self.V, self.iters, self.G = h.F, h.S, h.V, h.iters, h.G

    @property
    def holds(self) -> int:
        """The number of hinge holds (``hinge_hold``): the shear balance is ``n_friction + holds`` wide."""
        return self._h

    @property
    def hold_flag(self):
        """The ``held`` argument of the compiled entry points for this stepper's model
        (``layout.hold_flag``: ``layout.HELD`` with hinge holds, else None)."""
        return self._held

    @property
    def to_physical(self) -> np.ndarray | None:
        """The map ``T`` of the stepper's own coordinates to ``[q; q_dot]`` (``kron(I2, Phi)``
        when modal), or None when they are physical already."""
        return self._to_phys

    @property
    def step_model(self) -> StepModel:
        """The constant record of the compiled step (``layout.StepModel``)."""
        return self._model

    @step_model.setter
    def step_model(self, model: StepModel) -> None:
        self._model = model
        self._kmodel = plain(model)  # the form the kernel takes

    @property
    def kernel_model(self) -> tuple:
        """``step_model`` as the plain tuple the compiled entry points take (``layout.plain``)."""
        return self._kmodel

    @property
    def history(self) -> History:
        """The ``History`` of the last ``advance`` (states in the stepper's own coordinates)."""
        return self._hist

    @property
    def Z(self) -> np.ndarray:
        """States ``[q; q_dot]`` of the last ``advance`` (rows ``[:len(ag)]``) [m, m/s]."""
        if self._rows:
            m = self._rows  # a compiled loop, not BLAS (no thread start-up on small blocks)
            _mul(self._Zk[:m], self._to_phys.T, self._Zp[:m])
            self._rows = 0
        return self._Zp

    def reset(self, ag0: float = 0.0, z0: np.ndarray | None = None) -> None:
        """Back to t = 0 with ground acceleration ``ag0`` [m/s^2], at rest or in state ``z0``
        ``[q; q_dot]`` (friction forces zero, all elements stuck)."""
        n2, q = 2 * self.model.n_dof, self.model.n_friction
        self._z = np.zeros(n2)
        if z0 is not None:
            try:
                z = np.asarray(z0, dtype=float)
            except (TypeError, ValueError):
                z = None
            if z is None or z.shape != (n2,) or not np.all(np.isfinite(z)):
                raise ValueError(f"the initial state (z0, simulate's initial_state) must be a finite array of "
                                 f"shape ({n2},), got {_show(z0)}")
            z0 = z
            self._z[:] = z0 if self._to_modal is None else self._to_modal @ z0
        self._f = np.zeros(q)
        self._status = np.zeros(q, dtype=np.int8)
        self._v = np.zeros(q)
        self.ag_prev = float(ag0)
        self.step_count = 0
        self._cache = plain(solver_cache(q + self._h))

    def advance(self, ag: np.ndarray, capacity: np.ndarray) -> int:
        """Take ``len(ag)`` steps; ``ag[k]`` [m/s^2] is at the end of step k, ``capacity`` the
        multipliers, shape ``(len(ag), n_friction)``, both C-contiguous float64. Rows
        ``[:len(ag)]`` of ``Z, F, S, V`` hold the results; returns ``len(ag)``.

        Raises
        ------
        ValueError
            If the state is out of range after the block (naming the first such step and its
            time; reset the stepper), or ``ag`` or ``capacity`` is not of the documented shape.
        """
        # the entry point takes exactly C-contiguous float64 arrays of these shapes
        if type(ag) is not np.ndarray or type(capacity) is not np.ndarray or ag.ndim != 1 \
                or ag.dtype != _F8 or capacity.dtype != _F8 or capacity.shape != (ag.shape[0], self._q) \
                or not (ag.flags.c_contiguous and capacity.flags.c_contiguous):  # fmt: skip
            ag, capacity = self._checked(ag, capacity)
        m = ag.shape[0]
        if m > self._Zk.shape[0]:
            self._alloc(m)
        w = self._run(self._kmodel, self._held, self._z, self._f, self.ag_prev, self._status, self._v, ag,
                      capacity, self._khist, self._cache, self._work)  # fmt: skip
        self._rows = m if self._to_phys is not None else 0
        if w - w != 0.0:  # NaN: the kernel found the state not finite (inf - inf is NaN too)
            self._raise_non_finite(m)
        self.ag_prev = w
        self.step_count += m
        return m

    def _checked(self, ag, capacity) -> tuple[np.ndarray, np.ndarray]:
        """``ag`` (1-D) and ``capacity`` of ``advance`` as C-contiguous float64, or an error."""
        try:
            a = np.ascontiguousarray(ag, dtype=float)
        except (TypeError, ValueError):
            a = None
        if a is None or a.ndim != 1:
            raise ValueError(f"ag must be a 1-D array of floats, got {_show(ag)}")
        return a, capacity_schedule(capacity, a.shape[0], self.model.n_friction)

    def _raise_non_finite(self, m: int) -> None:
        """The error of a block whose state left the range (``kernel.STATE_LIMIT``)."""
        ok = (np.abs(self._Zk[:m]) < STATE_LIMIT).all(axis=1) & (np.abs(self.F[:m]) < STATE_LIMIT).all(axis=1)
        step = self.step_count + (int(np.argmin(ok)) if not ok.all() else m - 1) + 1
        raise ValueError(
            f"the state is not finite at step {step} (t = {step * self.dt:.6g} s; NaN, inf or beyond "
            f"{STATE_LIMIT:g}): the ground acceleration or the capacities are out of range; reset"
        )


def _stick_gain(D: np.ndarray, Cvv: np.ndarray) -> np.ndarray:
    """``K = -D^-1 Cv`` (velocity columns): the forces that keep every element stuck,
    ``f = K z_hat`` (``v = v_hat + D f = 0``), the kernel's fast path for a step that starts and
    ends all stuck; empty (no fast path) when D is ill-conditioned or there is no element."""
    q = D.shape[0]
    if q == 0 or not np.all(np.isfinite(D)) or np.linalg.cond(D) > 1e10:
        return np.zeros((0, Cvv.shape[1]))
    return -np.linalg.solve(D, Cvv)


def _classical_modes(model: StructuralModel) -> np.ndarray | None:
    """Mass-normalised modes if they also diagonalise C (classical damping), else None."""
    w2, phi = scipy.linalg.eigh(model.stiffness, model.mass)
    Cm = phi.T @ model.damping @ phi
    off = Cm - np.diag(np.diag(Cm))
    scale = max(np.abs(np.diag(Cm)).max(), 1e-300)
    return phi if np.abs(off).max() <= 1e-9 * scale else None


def capacity_schedule(capacity, n_steps: int, n_friction: int) -> np.ndarray:
    """Expand ``capacity`` (None, a scalar, ``(n_friction,)`` or ``(n_steps, n_friction)``)
    to a C-contiguous ``(n_steps, n_friction)`` array of non-negative multipliers."""
    if capacity is None:
        return np.ones((n_steps, n_friction))
    if isinstance(capacity, bool | np.bool_):
        raise ValueError(f"capacity must be a number or an array of numbers, got {_show(capacity)}")
    try:
        c = np.asarray(capacity, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"capacity must be a number or an array of numbers, got {_show(capacity)}"
        ) from None
    if c.ndim == 0 or c.shape == (n_friction,):
        c = np.broadcast_to(c, (n_steps, n_friction))
    elif c.shape != (n_steps, n_friction):
        raise ValueError(
            f"capacity must be a scalar, ({n_friction},) or ({n_steps}, {n_friction}), got shape {c.shape}"
        )
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise ValueError(f"capacity multipliers must be finite and non-negative, got {_show(capacity)}")
    return np.ascontiguousarray(c)


@single_blas
def simulate(
    bridge: BridgeSpec | StructuralModel,
    ground_motion: GroundMotion,
    dt: float = 0.01,
    method: str = "exact",
    capacity=None,
    duration: float | None = None,
    initial_state: np.ndarray | None = None,
    linear: str = "auto",
    vertical: bool = True,
):
    """Simulate a bridge under a ground motion at a constant step.

    Parameters
    ----------
    bridge : BridgeSpec or StructuralModel
        The bridge (e.g. ``fpb_env.paper_bridge("isolated")``).
    ground_motion : GroundMotion
        Ground acceleration [m/s^2]; interpolated linearly onto ``t_k = k dt``.
    dt : float
        Time step [s] (the paper's 0.01 s by default).
    method : {"exact", "paper"}
        Shear-balance solver.
    capacity : float or array_like, optional
        Capacity multipliers of the friction elements: a constant, one per element
        ``(n_friction,)``, or per step ``(n_steps, n_friction)`` (row k applies at t_{k+1}).
    duration : float, optional
        Simulated time [s]; the record's duration by default (zero acceleration after its end).
    initial_state : array_like, optional
        ``[q; q_dot]`` at t = 0 [m, m/s]; at rest by default.
    linear : {"auto", "modal", "full"}
        Coordinates of the linear part (see ``Stepper``); the results agree to round-off.
    vertical : bool
        With a ground motion that has a vertical component (``ground_motion.vertical``), True
        (default) runs the vertical path (``fpb_env.sim.vertical``: time-varying normal loads of
        the bearings); False ignores the component. Without one it has no effect.

    Returns
    -------
    SimulationResult
        Time-first histories and ``peaks()``.
    """
    from .results import SimulationResult

    if not isinstance(ground_motion, GroundMotion):
        raise TypeError(f"ground_motion must be a GroundMotion, got {type(ground_motion).__name__}")
    vertical = check.boolean("vertical", vertical)
    if vertical and getattr(ground_motion, "vertical", None) is not None:
        from .vertical import simulate_vertical

        return simulate_vertical(bridge, ground_motion, dt, method, capacity, duration, initial_state, linear)
    stepper, t, ag, cap = prepare(bridge, ground_motion, dt, method, capacity, duration, initial_state, linear)
    n_steps = t.size - 1
    stepper.advance(np.ascontiguousarray(ag[1:]), cap)
    n2, q = 2 * stepper.model.n_dof, stepper.model.n_friction
    z0 = np.zeros(n2) if initial_state is None else np.asarray(initial_state, dtype=float)
    Z = np.vstack([z0[None, :], stepper.Z[:n_steps]])
    F = np.vstack([np.zeros((1, q)), stepper.F[:n_steps]])
    S = np.vstack([np.zeros((1, q), dtype=np.int8), stepper.S[:n_steps]])
    V = np.vstack([np.zeros((1, q)), stepper.V[:n_steps]])
    cap_full = np.vstack([cap[:1], cap]) if n_steps else np.ones((1, q))
    return SimulationResult.build(stepper, t, ag, Z, F, S, V, cap_full, ground_motion.name)


def prepare(bridge, ground_motion: GroundMotion, dt, method, capacity, duration, initial_state,
            linear, extra_per_step: int = 0) -> tuple[Stepper, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The checks and set-up of ``simulate`` (its arguments): the stepper (reset to the initial
    state), the step times ``t`` [s], ag on them [m/s^2] and the capacity schedule
    ``(n_steps, n_friction)``; ``extra_per_step`` bytes per step more of a caller's buffers."""
    dt = _number("dt", dt)
    T = ground_motion.duration if duration is None else _number("duration", duration)
    model = as_model(bridge)
    n_steps = np.floor(T / dt + 1e-9)
    # the histories of the stepper and of the result, and the time and ag arrays, per step
    per_step = 2 * bytes_per_step(2 * model.n_dof, model.n_friction) + 8 * (3 + model.n_friction) + extra_per_step
    check_buffers(n_steps, per_step, dt=dt, duration=T, what="simulate")
    n_steps = int(n_steps)
    if n_steps < 1:
        raise ValueError(
            f"dt = {_show(dt)} s is longer than the duration {_show(T)} s"
            + (" of the record" if duration is None else "")
            + ": no step to take"
        )
    stepper = Stepper(model, dt, method, max_block=1, linear=linear)
    check_time_step(stepper.model, stepper.dt)
    t = np.arange(n_steps + 1) * stepper.dt
    ag = ground_motion.sample(t)
    cap = capacity_schedule(capacity, n_steps, stepper.model.n_friction)
    stepper.reset(ag[0], initial_state)
    return stepper, t, ag, cap
