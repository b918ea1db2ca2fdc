"""The random streams of the vector env's sub-envs, and their observation noise drawn ahead.

Sub-env ``i`` has its own ``np.random.Generator`` (``gymnasium.utils.seeding.np_random``), as
in ``SyncVectorEnv``: it draws the PGA, the record (or the synthetic record seed) and the
observation noise. The compiled step cannot call a generator, so the noise is drawn
``NOISE_BLOCK`` control steps at a time into the ``VecState.noise`` rows (``noise_ptr`` is the
next row); before a reset, and when a user reads the generators, each one is put back to the
state that drawing step by step would have left: the same numbers in the same order.
"""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding

NOISE_BLOCK = 64  # control steps of observation noise drawn at once per sub-env


class NoiseStreams:
    """The generators of ``N`` sub-envs and the bookkeeping of their noise blocks.

    Parameters
    ----------
    N : int
        Number of sub-envs.
    n_sensor : int
        Noisy entries of an observation.
    noise : ndarray
        ``VecState.noise``, ``(N, NOISE_BLOCK, n_sensor)`` (empty without noise).
    ptr : ndarray
        ``VecState.noise_ptr``, ``(N,)`` int64.
    """

    def __init__(self, N: int, n_sensor: int, noise: np.ndarray, ptr: np.ndarray) -> None:
        self.rngs: list[np.random.Generator | None] = [None] * N
        self._n_sensor = n_sensor
        self._buf, self._ptr = noise, ptr
        self._state: list[dict | None] = [None] * N  # generator state at a block's start

    def prepare(self, i: int, seed: int | None) -> np.random.Generator:
        """The generator of sub-env ``i`` for a reset: seeded anew with ``seed``, or created,
        or synchronised to the step-by-step state."""
        if seed is not None:
            self.rngs[i], _ = seeding.np_random(seed)
            self._state[i] = None
            self._ptr[i] = self._buf.shape[1]
        elif self.rngs[i] is None:
            self.rngs[i], _ = seeding.np_random()
        else:
            self.sync(i)
        return self.rngs[i]

    def sync(self, i: int) -> None:
        """Bring sub-env ``i``'s generator to where drawing the noise step by step would have
        left it: back to the start of the current block, then forward by the draws used."""
        state = self._state[i]
        if state is not None:
            rng = self.rngs[i]
            rng.bit_generator.state = state
            used = int(self._ptr[i])
            if used:
                rng.standard_normal(used * self._n_sensor)
            self._state[i] = None
        self._ptr[i] = self._buf.shape[1]

    def synced(self) -> tuple[np.random.Generator | None, ...]:
        """Every generator, in its step-by-step state."""
        for i, rng in enumerate(self.rngs):
            if rng is not None:
                self.sync(i)
        return tuple(self.rngs)

    def refill(self, active: np.ndarray) -> None:
        """A new block of noise for every active sub-env that has used up its block."""
        for i in np.flatnonzero(active & (self._ptr >= self._buf.shape[1])).tolist():
            rng = self.rngs[i]
            self._state[i] = rng.bit_generator.state
            self._buf[i] = rng.standard_normal(self._buf.shape[1:])
            self._ptr[i] = 0
