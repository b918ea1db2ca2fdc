"""Exact constant-step integrators of the bidirectional bridge: one bridge, or N at once.

Each direction's linear structure is discretised exactly as in 1-D (``fpb_env.sim.Stepper``:
eq. 15, modal where the damping is classical); the two are laid side by side in one state
``z = [eta_x; eta_y; eta_x'; eta_y']`` and stepped by the compiled core
``fpb_env._compiled.biaxial_kernel`` with the coupled shear balance
(``fpb_env._compiled.cone_balance``). The friction elements are the longitudinal model's, then
the transverse model's (``q = q_x + q_y``); a coupled bearing's two columns form one 2-D element
with ``|f| <= mu N`` (``BiaxialModel.pairs``), unless the model is ``coupling="uncoupled"``.

Units: SI. ``ag`` rows are ``(ag_x, ag_y)`` [m/s^2]: longitudinal, transverse.
"""

from __future__ import annotations

import numpy as np

from .._compiled.biaxial_held import held_history_2d, held_work_2d
from .._compiled.biaxial_kernel import (
    CHUNK_STRIDE,
    StepModel2D,
    _chunk_2d,
    history_2d,
    run_batch_2d,
    run_steps_2d,
    work_2d,
)
from .._compiled.layout import FULL, MODAL, STATE_LIMIT, entry_point, hold_flag, plain
from .._threads import single_blas
from ..model import _validate as check
from ..model._validate import show as _show
from ..sim.simulator import Stepper, _stick_gain
from .holds import held_model_2d

_F8 = np.dtype(np.float64)
#: BatchStepper2D steps fewer bridges serially (the vector env's PARALLEL_MIN_ENVS, measured in 1-D)
PARALLEL_MIN = 32


def as_biaxial_model(bridge):
    """Assemble a ``BiaxialBridgeSpec``, or pass a ``BiaxialModel`` through."""
    if all(hasattr(bridge, a) for a in ("x", "y", "pairs", "coupling")):
        return bridge  # a BiaxialModel (or a model built the same way)
    from .model import assemble_biaxial
    from .spec import BiaxialBridgeSpec

    if isinstance(bridge, BiaxialBridgeSpec):
        return assemble_biaxial(bridge)
    raise TypeError(f"bridge must be a BiaxialBridgeSpec or BiaxialModel, got {type(bridge).__name__}")


class _Layout:
    """The two 1-D steppers of a model and the combined step record (shared by both integrators)."""

    @single_blas
    def __init__(self, model, dt: float, linear: str) -> None:
        self.model = model
        self.dt = check.positive("dt", dt)
        self.sx = sx = Stepper(model.x, self.dt, "exact", linear=linear)
        self.sy = sy = Stepper(model.y, self.dt, "exact", linear=linear)
        mx, my = sx.step_model, sy.step_model
        nx, ny = model.x.n_dof, model.y.n_dof
        qx, qy = model.x.n_friction, model.y.n_friction
        n, q = nx + ny, qx + qy
        self.n, self.qx, self.qy = n, qx, qy
        self.q = q
        # the two 1-D states' entries in the combined one
        self.ix = np.concatenate([np.arange(nx), n + np.arange(nx)])
        self.iy = np.concatenate([nx + np.arange(ny), n + nx + np.arange(ny)])
        modal = sx.linear == "modal" and sy.linear == "modal"
        self.linear = "modal" if modal else "full"
        A = np.zeros((2 * n, 2 * n))
        A[np.ix_(self.ix, self.ix)] = sx.discrete.A
        A[np.ix_(self.iy, self.iy)] = sy.discrete.A
        diag = [np.concatenate([getattr(mx, a), getattr(my, a)]) for a in ("a11", "a12", "a21", "a22")]
        B0, B1 = np.zeros((q, 2 * n)), np.zeros((q, 2 * n))
        B0[:qx, self.ix], B0[qx:, self.iy] = mx.B0, my.B0
        B1[:qx, self.ix], B1[qx:, self.iy] = mx.B1, my.B1
        E = {}
        for name in ("E0", "E1"):
            ex, ey = np.zeros(2 * n), np.zeros(2 * n)
            ex[self.ix], ey[self.iy] = getattr(mx, name), getattr(my, name)
            E[name + "x"], E[name + "y"] = ex, ey
        Cv = np.zeros((q, n))
        Cv[:qx, :nx], Cv[qx:, nx:] = mx.Cv, my.Cv
        D = np.zeros((q, q))
        D[:qx, :qx], D[qx:, qx:] = mx.D, my.D
        fr = tuple(model.x.friction) + tuple(model.y.friction)
        partner = np.full(q, -1, dtype=np.int64)
        if model.coupling == "circular":
            for ix, iy in model.pairs:
                partner[ix], partner[qx + iy] = qx + iy, ix
        for ix, iy in getattr(model, "hinge_pairs", ()):  # a circular hinge: one 2-D element per slider pair
            ex, ey = model.x.friction[ix], model.y.friction[iy]
            if not (ex.kind == ey.kind == "hinge" and ex.normal_load == ey.normal_load):
                raise ValueError(f"hinge_pairs: ({ix}, {iy}) must pair two hinge sliders of equal capacity (one "
                                 f"circle), got {ex.label} ({ex.kind}, {ex.normal_load:g}) and {ey.label} "
                                 f"({ey.kind}, {ey.normal_load:g})")  # fmt: skip
            partner[ix], partner[qx + iy] = qx + iy, ix
        self.partner = partner
        self.record = StepModel2D(
            linear=MODAL if modal else FULL, A=A, a11=diag[0], a12=diag[1], a21=diag[2], a22=diag[3],
            B0=B0, B1=B1, Cv=Cv, D=D, K=np.ascontiguousarray(_stick_gain(D, Cv)),
            W=np.array([e.normal_load for e in fr]), mu_max=np.array([e.mu_max for e in fr]),
            mu_min=np.array([e.mu_min for e in fr]), rate=np.array([e.rate for e in fr]), partner=partner,
            lo=np.array([0] * qx + [nx] * qy, dtype=np.int64), nd=np.array([nx] * qx + [ny] * qy, dtype=np.int64), **E,
        )  # fmt: skip
        self.holds = sx.holds + sy.holds
        self.held = hold_flag(self.holds)
        if self.holds:  # the pier hinges' holds (biaxial_held)
            self.record = held_model_2d(self.record, sx, sy, self.ix, self.iy)
        self.plain = plain(self.record)

    def physical(self, Z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(Zx, Zy)``: the physical ``[q; q_dot]`` of each direction from stepper states (rows)."""
        out = []
        for idx, s in ((self.ix, self.sx), (self.iy, self.sy)):
            zi = Z[..., idx]
            T = s.to_physical
            out.append(zi if T is None else zi @ T.T)
        return out[0], out[1]

    def own(self, zx: np.ndarray, zy: np.ndarray) -> np.ndarray:
        """The stepper state of the physical states ``zx``, ``zy`` (1-D, one bridge)."""
        z = np.zeros(2 * self.n)
        for idx, s, zi in ((self.ix, self.sx, zx), (self.iy, self.sy, zy)):
            z[idx] = zi if s._to_modal is None else s._to_modal @ zi
        return z

    def checked_input(self, ag, capacity, lead: tuple) -> tuple[np.ndarray, np.ndarray]:
        """``ag`` of shape ``(*lead, m, 2)`` and ``capacity`` ``(*lead, m, q)`` (or None, a
        scalar, ``(q,)``), as C-contiguous float64, or a ValueError naming the argument."""
        try:
            a = np.ascontiguousarray(ag, dtype=float)
        except (TypeError, ValueError):
            a = None
        if a is None or a.ndim != len(lead) + 2 or a.shape[: len(lead)] != lead or a.shape[-1] != 2:
            raise ValueError(f"ag must be an array of shape {(*lead, 'm', 2)} (ag_x, ag_y per step), got {_show(ag)}")
        if not np.all(np.isfinite(a)):
            raise ValueError("ag must be finite (a NaN or inf ground acceleration)")
        shape = (*a.shape[:-1], self.q)
        if capacity is None:
            return a, np.ones(shape)
        try:
            c = np.asarray(capacity, dtype=float)
        except (TypeError, ValueError):
            c = None
        if c is None or isinstance(capacity, bool):
            raise ValueError(f"capacity must be a number or an array of numbers, got {_show(capacity)}")
        try:
            c = np.broadcast_to(c, shape)
        except ValueError:
            raise ValueError(f"capacity must broadcast to {shape}, got shape {c.shape}") from None
        if not np.all(np.isfinite(c)) or np.any(c < 0):
            raise ValueError(f"capacity multipliers must be finite and non-negative, got {_show(capacity)}")
        return a, np.ascontiguousarray(c)


class Stepper2D:
    """Exact constant-step integrator of one bidirectional bridge.

    Parameters
    ----------
    bridge : BiaxialBridgeSpec or BiaxialModel
        The bridge.
    dt : float
        Time step [s].
    max_block : int
        Steps one ``advance`` takes without reallocating.
    linear : {"auto", "modal", "full"}
        Coordinates of each direction's linear part (as ``fpb_env.sim.Stepper``).

    Attributes
    ----------
    Z, F, S, V, iters : ndarray
        After ``advance``, rows ``[:m]``: stepper states, friction forces [N] (longitudinal
        elements, then transverse), status (0 stuck, +-1 sliding) and sliding velocities [m/s].
    """

    def __init__(self, bridge, dt: float, max_block: int = 1, linear: str = "auto") -> None:
        self.model = as_biaxial_model(bridge)
        self.layout = lay = _Layout(self.model, dt, linear)
        self.dt = lay.dt
        self.n_friction = lay.q
        self._alloc(check.integer("max_block", max_block, low=1))
        self.reset()
        self._fast_kernel()

    def _fast_kernel(self) -> None:
        """``run_steps_2d``'s entry point for this stepper's argument types (``layout.entry_point``)."""
        lay = self.layout
        self._run = entry_point(run_steps_2d, lay.plain, lay.held, self._z, self._f, self._w, self._status, self._v,
                                self._lam, np.zeros((1, 2)), np.ones((1, lay.q)), plain(self._hist),
                                plain(self._work))  # fmt: skip

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_run", None)  # a compiled entry point: made again on unpickling
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._fast_kernel()

    def _alloc(self, m: int) -> None:
        lay = self.layout
        self._hist = _history(lay, m)
        self._work = _work(lay)
        self.Z, self.F, self.S, self.V, self.iters = self._hist[:5]
        #: the hold force g of each held hinge slider per step [N m] (``layout.holds`` columns, x then y)
        self.G = self._hist.G if lay.holds else np.zeros((m, 0))

    def reset(self, ag0=(0.0, 0.0), zx0: np.ndarray | None = None, zy0: np.ndarray | None = None) -> None:
        """Back to t = 0 with ground acceleration ``ag0 = (ag_x, ag_y)``, at rest or in the
        physical states ``zx0``, ``zy0`` (``[q; q_dot]`` of each direction); forces zero, all
        elements stuck."""
        lay = self.layout
        w = np.asarray(ag0, dtype=float)
        if w.shape != (2,) or not np.all(np.isfinite(w)):
            raise ValueError(f"ag0 must be two finite numbers (ag_x, ag_y), got {_show(ag0)}")
        self._w = w.copy()
        nx2, ny2 = 2 * self.model.x.n_dof, 2 * self.model.y.n_dof
        zx = np.zeros(nx2) if zx0 is None else _state("zx0", zx0, nx2)
        zy = np.zeros(ny2) if zy0 is None else _state("zy0", zy0, ny2)
        self._z = lay.own(zx, zy)
        self._f = np.zeros(lay.q)
        self._status = np.zeros(lay.q, dtype=np.int8)
        self._v = np.zeros(lay.q)
        self._lam = np.zeros(lay.q)
        self.step_count = 0

    def advance(self, ag, capacity=None) -> int:
        """Take ``len(ag)`` steps; ``ag[k] = (ag_x, ag_y)`` [m/s^2] at the end of step k,
        ``capacity`` the multipliers ``(len(ag), q)`` (or None, a scalar, ``(q,)``; a coupled
        bearing uses its longitudinal entry). Returns ``len(ag)``."""
        if not (type(ag) is np.ndarray and ag.dtype == _F8 and ag.ndim == 2 and ag.shape[1] == 2
                and ag.flags.c_contiguous and type(capacity) is np.ndarray and capacity.dtype == _F8
                and capacity.shape == (ag.shape[0], self.n_friction) and capacity.flags.c_contiguous):  # fmt: skip
            ag, capacity = self.layout.checked_input(ag, capacity, ())
        m = ag.shape[0]
        if m > self.Z.shape[0]:
            self._alloc(m)
        lay = self.layout
        r = self._run(lay.plain, lay.held, self._z, self._f, self._w, self._status, self._v, self._lam, ag, capacity,
                      plain(self._hist), plain(self._work))  # fmt: skip
        if r != 0.0:
            raise ValueError(f"the state is not finite or beyond {STATE_LIMIT:g} after step {self.step_count + m} "
                             f"(t = {(self.step_count + m) * self.dt:.6g} s): the ground acceleration or the "
                             "capacities are out of range; reset")  # fmt: skip
        self.step_count += m
        return m

    def physical(self, m: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(Zx, Zy)``: physical states of the rows ``[:m]`` of the last ``advance``."""
        return self.layout.physical(self.Z[: self.Z.shape[0] if m is None else m])


def _history(lay: _Layout, m: int, rows: int | None = None):
    """The history rows of the layout's kernel: ``History2D``, or ``HeldHistory2D`` with holds."""
    if lay.holds:
        return held_history_2d(m, 2 * lay.n, lay.q, lay.holds, rows)
    return history_2d(m, 2 * lay.n, lay.q, rows)


def _work(lay: _Layout, rows: int | None = None):
    """The scratch of the layout's kernel: ``Work2D``, or ``HeldWork2D`` (``q + h`` wide) with holds."""
    if lay.holds:
        return held_work_2d(lay.q, lay.holds, 2 * lay.n, rows)
    return work_2d(lay.q, 2 * lay.n, rows)


def _state(name: str, value, size: int) -> np.ndarray:
    try:
        z = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        z = None
    if z is None or z.shape != (size,) or not np.all(np.isfinite(z)):
        raise ValueError(f"{name} must be a finite array of shape ({size},), got {_show(value)}")
    return z


class BatchStepper2D:
    """N bidirectional bridges of one model stepped together (in parallel over bridges).

    Per bridge b the final state after each ``advance``: ``z[b]`` (stepper coordinates; the
    physical ``zx``, ``zy`` properties), ``f[b]`` [N], ``status[b]``, ``v[b]`` [m/s]. The same
    compiled step as ``Stepper2D``: a bridge gives bit-identical results on either.
    """

    def __init__(self, bridge, dt: float, n_bridges: int, linear: str = "auto") -> None:
        self.model = as_biaxial_model(bridge)
        self.layout = lay = _Layout(self.model, dt, linear)
        self.dt = lay.dt
        self.n_bridges = nb = check.integer("n_bridges", n_bridges, low=1)
        self.n_friction = lay.q
        import numba

        # fewer bridges than PARALLEL_MIN step on one thread without the parallel launch (its
        # start-up costs milliseconds per call on a loaded machine; the same compiled step)
        self.parallel = nb >= PARALLEL_MIN
        self._chunks = max(1, min(nb, numba.get_num_threads())) if self.parallel else 1
        rows = (self._chunks - 1) * CHUNK_STRIDE + 1
        self._rows = rows
        self._work = _work(lay, rows)
        self._hist = _history(lay, 1, rows)
        self.z = np.zeros((nb, 2 * lay.n))
        self.f = np.zeros((nb, lay.q))
        self.w_prev = np.zeros((nb, 2))
        self.status = np.zeros((nb, lay.q), dtype=np.int8)
        self.v = np.zeros((nb, lay.q))
        self.lam = np.zeros((nb, lay.q))
        self.iters = np.zeros(nb, dtype=np.int64)
        self.step_count = np.zeros(nb, dtype=np.int64)

    def reset(self, index=None, ag0=0.0) -> None:
        """Bridges ``index`` (all by default) back to rest with ground acceleration ``ag0``
        (scalar, ``(2,)`` or ``(len(index), 2)``)."""
        idx = slice(None) if index is None else np.asarray(index)
        for a in (self.z, self.f, self.v, self.lam):
            a[idx] = 0.0
        self.status[idx] = 0
        self.iters[idx] = 0
        self.step_count[idx] = 0
        self.w_prev[idx] = ag0

    def advance(self, ag, capacity=None) -> None:
        """``ag`` (N, m, 2) [m/s^2], ``capacity`` (N, m, q) multipliers (or None, a scalar,
        ``(q,)``): m steps of every bridge. Raises ValueError naming the bridges whose state
        went out of range."""
        a, c = self.layout.checked_input(ag, capacity, (self.n_bridges,))
        m = a.shape[1]
        if self._hist.Z.shape[1] < m:
            self._hist = _history(self.layout, m, self._rows)
        lay = self.layout
        args = (lay.plain, lay.held, self.z, self.f, self.w_prev, self.status, self.v, self.lam, a, c, self.iters)
        if self.parallel:
            bad = run_batch_2d(*args, self._chunks, plain(self._hist), plain(self._work))
        else:
            bad = _chunk_2d(0, self.n_bridges, 0, *args, plain(self._hist), plain(self._work))
        self.step_count += m
        if bad:
            which = np.flatnonzero(np.isnan(self.w_prev[:, 0]))
            raise ValueError(f"the state of bridge(s) {which.tolist()} is not finite or out of range after "
                             f"{m} steps; reset them")  # fmt: skip

    @property
    def zx(self) -> np.ndarray:
        """Physical longitudinal states ``[q; q_dot]`` (N, 2 n_x)."""
        return self.layout.physical(self.z)[0]

    @property
    def zy(self) -> np.ndarray:
        """Physical transverse states ``[q; q_dot]`` (N, 2 n_y)."""
        return self.layout.physical(self.z)[1]
