"""N bridges of one model stepped at once: the batched stepping core for vector envs and studies.

Every bridge has its own ground motion, capacity multipliers, state and stick/slip status, and
gets the same exact shear-balance solution as ``Stepper`` (the same compiled step,
``kernel.run_steps``), run in parallel over bridges (numba ``prange``). Units and state ordering
as in ``Stepper``: physical ``z = [q; q_dot]`` [m, m/s], friction forces [N], ag [m/s^2].
"""

from __future__ import annotations

import numba
import numpy as np

from .._compiled.kernel import CHUNK_STRIDE, run_batch, work_arrays
from .simulator import StateAccess, Stepper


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
        if isinstance(n_bridges, bool) or not isinstance(n_bridges, int | np.integer) or n_bridges < 1:
            raise ValueError(f"n_bridges must be a positive integer, got {n_bridges!r}")
        self.single = Stepper(bridge, dt, method, linear=linear)
        self.model = self.single.model
        self.dt = self.single.dt
        self.n_bridges = int(n_bridges)
        self._to_phys = self.single._to_phys  # z, f, status, v: (N, ...) copies (StateAccess)
        # one set of work rows per chunk of bridges (at most one chunk per numba thread)
        self._rows = numba.config.NUMBA_NUM_THREADS * CHUNK_STRIDE
        self._work = work_arrays(self.model.n_friction, 2 * self.model.n_dof, self._rows)
        self._hist = self._history(4)
        self.reset()

    def _history(self, m: int) -> tuple:
        """History rows of one ``advance`` call of ``m`` steps, one per chunk (overwritten)."""
        r, n2, q = self._rows, 2 * self.model.n_dof, self.model.n_friction
        e = np.zeros
        return (e((r, m, n2)), e((r, m, q)), e((r, m, q), dtype=np.int8), e((r, m, q)),
                e((r, m), dtype=np.int32))  # fmt: skip

    def reset(self, index: np.ndarray | None = None, ag0: np.ndarray | float = 0.0) -> None:
        """Bring all bridges (or those in ``index``) back to rest at t = 0."""
        N, n2, q = self.n_bridges, 2 * self.model.n_dof, self.model.n_friction
        qq = max(q, 1)
        if index is None:
            self._z = np.zeros((N, n2))
            self._f = np.zeros((N, q))
            self._w_prev = np.zeros(N)
            self._status = np.zeros((N, q), dtype=np.int8)
            self._v = np.zeros((N, q))
            self._lu = np.zeros((N, qq, qq))
            self._piv = np.zeros((N, 2 * qq), dtype=np.int64)
            self._mask = np.zeros((N, qq), dtype=np.bool_)
            self._cache_m = np.full((N, 1), -1, dtype=np.int64)
            self.iterations = np.zeros(N, dtype=np.int64)
            index = slice(None)
        for a in (self._z, self._f, self._v, self._status, self._mask):
            a[index] = 0
        self._w_prev[index] = ag0
        self._cache_m[index] = -1
        self.iterations[index] = 0

    def advance(self, ag: np.ndarray, capacity: np.ndarray) -> None:
        """Take ``ag.shape[1]`` steps on every bridge; ``ag`` (N, m) [m/s^2] at the step ends,
        ``capacity`` (N, m, n_friction) multipliers (C-contiguous float64)."""
        s = self.single
        m = ag.shape[1]
        if m > self._hist[0].shape[1]:
            self._hist = self._history(m)
        n_chunks = max(1, min(self.n_bridges, numba.get_num_threads()))
        run_batch(*s._mats, *s._law, s._code, self._z, self._f, self._w_prev, self._status,
                  self._v, ag, capacity, self.iterations, self._lu, self._piv, self._mask,
                  self._cache_m, n_chunks, self._hist, self._work)  # fmt: skip

