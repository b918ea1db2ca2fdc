"""N bridges of one model stepped at once: the batched stepping core for vector envs and studies.

Every bridge has its own ground motion, capacity multipliers, state and stick/slip status, and
gets the same exact shear-balance solution as ``Stepper`` (the same compiled step,
``kernel.run_steps``), run in parallel over bridges (numba ``prange``). Units and state ordering
as in ``Stepper``: physical ``z = [q; q_dot]`` [m, m/s], friction forces [N], ag [m/s^2].
"""

from __future__ import annotations

import numba
import numpy as np

from .._compiled.kernel import CHUNK_STRIDE, run_batch
from .._compiled.layout import clear_cache, entry_point, history, plain, solver_cache, solver_work
from ..model import _validate as check
from .limits import check_buffers
from .simulator import Stepper, bytes_per_step
from .state_access import StateAccess

_F8 = np.dtype(np.float64)


class BatchStepper(StateAccess):
    """Exact constant-step integrator of ``n_bridges`` copies of one bridge.

    Parameters
    ----------
    bridge : BridgeSpec or StructuralModel
        The bridge (shared by all copies).
    dt : float
        Time step [s].
    n_bridges : int
        Number of copies N.
    method, linear : str
        As in ``Stepper``.
    """

    def __init__(self, bridge, dt: float, n_bridges: int, method: str = "exact", linear: str = "auto") -> None:
        check.integer("n_bridges", n_bridges, low=1)
        self.single = Stepper(bridge, dt, method, linear=linear)
        self.model = self.single.model
        self.dt = self.single.dt
        self.n_bridges = int(n_bridges)
        self._to_phys = self.single._to_phys  # z, f, status, v: (N, ...) copies (StateAccess)
        # one set of work rows per chunk of bridges (at most one chunk per numba thread)
        self._rows = numba.config.NUMBA_NUM_THREADS * CHUNK_STRIDE
        self._work = solver_work(self.model.n_friction + self.single.holds, 2 * self.model.n_dof, self._rows)
        self._hist = self._history(4)
        self._kwork = plain(self._work)
        self._steps = 0  # steps taken by the whole batch; a bridge's own count is since its reset
        self.reset()
        self._fast_kernel()

    def _fast_kernel(self) -> None:
        """``run_batch``'s entry point for this batch's argument types (``layout.entry_point``;
        ``advance`` passes only C-contiguous float64 ``ag`` and ``capacity``)."""
        N, q = self.n_bridges, self.model.n_friction
        self._run = entry_point(run_batch, self.single.kernel_model, self.single.hold_flag, self._z, self._f,
                                self._w_prev, self._status, self._v, np.zeros((N, 1)), np.zeros((N, 1, q)),
                                self.iterations, self._kcache, 1, self._khist, self._kwork)  # fmt: skip

    @property
    def step_count(self) -> np.ndarray:
        """Steps each bridge has taken since its reset."""
        return self._steps - self._start

    def _history(self, m: int):
        """History rows of one ``advance`` call of ``m`` steps, one per chunk (overwritten)."""
        r, n2, q = self._rows, 2 * self.model.n_dof, self.model.n_friction
        check_buffers(r * m, bytes_per_step(n2, q), dt=self.dt, duration=m * self.dt,
                      what="BatchStepper.advance")  # fmt: skip
        h = history(m, n2, q, r, self.single.holds)
        self._khist = plain(h)  # the kernel's form (layout.plain)
        return h

    def reset(self, index: np.ndarray | None = None, ag0: np.ndarray | float = 0.0) -> None:
        """Bring all bridges (or those in ``index``) back to rest at t = 0."""
        N, n2, q = self.n_bridges, 2 * self.model.n_dof, self.model.n_friction
        if index is None:
            self._z = np.zeros((N, n2))
            self._f = np.zeros((N, q))
            self._w_prev = np.zeros(N)
            self._status = np.zeros((N, q), dtype=np.int8)
            self._v = np.zeros((N, q))
            self._cache = solver_cache(q + self.single.holds, N)
            self._kcache = plain(self._cache)
            self.iterations = np.zeros(N, dtype=np.int64)
            self._start = np.zeros(N, dtype=np.int64)
            index = slice(None)
        for a in (self._z, self._f, self._v, self._status):
            a[index] = 0
        clear_cache(self._cache, index)
        self._w_prev[index] = ag0
        self.iterations[index] = 0
        self._start[index] = self._steps

    def advance(self, ag: np.ndarray, capacity: np.ndarray) -> None:
        """Take ``ag.shape[1]`` steps on every bridge; ``ag`` (N, m) [m/s^2] at the step ends,
        ``capacity`` (N, m, n_friction) multipliers (C-contiguous float64).

        Raises
        ------
        ValueError
            If a bridge's state is not finite after these steps (naming the bridges, the last
            step and its time); reset them before stepping on.
        """
        N, q = self.n_bridges, self.model.n_friction
        if type(ag) is not np.ndarray or type(capacity) is not np.ndarray or ag.ndim != 2 or \
                ag.shape[0] != N or capacity.shape != (*ag.shape, q):  # fmt: skip
            raise ValueError(
                f"ag must be an array of shape ({N}, m) and capacity ({N}, m, {q}), got "
                f"{getattr(ag, 'shape', ag)!r} and {getattr(capacity, 'shape', capacity)!r}"
            )
        if ag.dtype != _F8 or capacity.dtype != _F8 or not (ag.flags.c_contiguous
                                                             and capacity.flags.c_contiguous):  # fmt: skip
            ag = np.ascontiguousarray(ag, dtype=float)
            capacity = np.ascontiguousarray(capacity, dtype=float)
        m = ag.shape[1]
        if m > self._hist.Z.shape[1]:
            self._hist = self._history(m)
        n_chunks = max(1, min(self.n_bridges, numba.get_num_threads()))
        bad = self._run(self.single.kernel_model, self.single.hold_flag, self._z, self._f, self._w_prev,
                        self._status, self._v, ag, capacity, self.iterations, self._kcache, n_chunks, self._khist,
                        self._kwork)  # fmt: skip
        self._steps += m
        if bad:
            i = np.flatnonzero(np.isnan(self._w_prev))  # the kernel's mark
            k = int(self.step_count[i[0]])
            raise ValueError(
                f"the state of bridge(s) {i.tolist()} is not finite at step {k} (t = "
                f"{k * self.dt:.6g} s; it became so within the last {m} steps): the ground "
                "acceleration or the capacity multipliers are out of range; reset them"
            )

