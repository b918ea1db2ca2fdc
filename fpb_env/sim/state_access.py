"""The current state of a stepper as copies, shared by ``Stepper`` and ``BatchStepper``.

Units: SI; ``z = [q; q_dot]`` physical [m, m/s], ``f`` [N] on the deck along +x, ``status`` 0 stuck or
+-1 sliding, ``v`` sliding velocities [m/s]. One row per bridge for ``BatchStepper``.
"""

from __future__ import annotations

import numpy as np

from .._compiled.linalg import _mul


class StateAccess:
    """The current state of a stepper as copies: ``z`` physical ``[q; q_dot]`` [m, m/s] (from
    the stepper's own, possibly modal, ``_z`` by ``_to_phys``), friction forces ``f`` [N],
    ``status`` (0 stuck, +-1 sliding) and sliding velocities ``v`` [m/s]; one row per bridge for
    ``BatchStepper``."""

    _to_phys: np.ndarray | None

    @property
    def z(self) -> np.ndarray:
        """Current physical state ``[q; q_dot]`` [m, m/s] (a copy)."""
        T = self._to_phys
        if T is None:
            return self._z.copy()
        zm = np.atleast_2d(self._z)
        out = np.empty((zm.shape[0], T.shape[0]))
        _mul(np.ascontiguousarray(zm), np.ascontiguousarray(T.T), out)
        return out.reshape(self._z.shape)

    @property
    def f(self) -> np.ndarray:
        """Current friction forces [N] (a copy)."""
        return self._f.copy()

    @property
    def status(self) -> np.ndarray:
        """Current status, 0 stuck or +-1 sliding (a copy)."""
        return self._status.copy()

    @property
    def v(self) -> np.ndarray:
        """Current sliding velocities [m/s] (a copy)."""
        return self._v.copy()

    # Both steppers hold a compiled entry point (``_run``, from ``layout.entry_point``), which
    # does not pickle; ``_fast_kernel`` makes it again.
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_run", None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._fast_kernel()
