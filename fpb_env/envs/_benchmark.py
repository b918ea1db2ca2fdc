"""The benchmark reward's pieces outside the kernels: the per-episode references and the
observed running peaks.

Under ``reward="benchmark"`` the step reward (``env_kernels._reward_terms``) is

    r_t = -(dM_VP / VP_iso + dM_DB / DB_iso + dM_F / F_hinged) / 3

with ``M`` the running peaks over the substeps so far (max over piers of |VP|, max over piers of
|DB|, |F_device|), so the undiscounted return is ``-score``, the per-record mean criterion of
:func:`fpb_env.benchmark.record_score`; the weights ``1 / VP_iso, 1 / DB_iso, 1 / F_hinged``
and their zero rules are the criterion's own (:func:`fpb_env.benchmark.criterion.reward_inverses`,
the one definition of the criterion). :class:`References` computes, at reset, on the episode's own
``ag`` (the dt grid, the whole window), the isolated reference (device multiplier 0, bearings
at 1) and the hinged one (device at 1 from the first substep), both with no lag, no rate limit
and no displacement capacity: the device levels 0 and 1 of ``FPBBridge-v0`` that
:func:`fpb_env.benchmark.references` runs, by the same compiled step (``kernel._steps_plain``, run by
``_compiled.ref_kernel``: all the references of one reset in one parallel call, peaks only) and
the same output rows as the env's running peaks. Their
inverses go into the peak vector of the episode (``layout.PEAK_REF_OFFSET``), where the kernel
reads them; they are never observed.

Edge cases (as ``record_score``): a zero isolated peak gives a zero term (inverse 0); so does a
zero device force in the episode. A hinged peak force of 0 on a record that moves the bridge,
with a device that can carry force at level 1, raises ``ValueError`` at reset (the force term
would be infinite as soon as the device carries any force); with no device (the friction env)
the force term is absent.

Units: SI (forces N, displacements m, ag m/s^2).
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from typing import Any

import numba
import numpy as np

from .._compiled.kernel import CHUNK_STRIDE
from .._compiled.layout import (
    OBS_CAP,
    OBS_PEAK,
    PEAK_AR_BLOCK,
    PEAK_DB,
    PEAK_FD_OFFSET,
    PEAK_VP,
    history,
    plain,
    solver_cache,
    solver_work,
)
from .._compiled.ref_kernel import reference_peaks
from ..benchmark.criterion import reward_inverses
from ..sim.simulator import Stepper

CACHE_SIZE = 256  # references kept per env (keyed by the episode's ag)


def with_peaks(program: Any, model: Any, controls: Any, scales: tuple[float, float, float],
               lag: bool) -> Any:  # fmt: skip
    """``program`` (an ``ObservationProgram``) with the running peaks appended: max over piers
    of |VP| / ``shear_scale``, of |DB| / ``disp_scale``, and, with a device, |F_device| /
    ``force_scale``; under an actuator lag also the applied capacity multiplier of the element
    each action entry drives (the actuator's state, so the problem stays Markov). No noise."""
    kinds = [(OBS_PEAK, PEAK_VP, "peak_pier_shear", scales[0]),
             (OBS_PEAK, PEAK_DB, "peak_deck_disp", scales[1])]  # fmt: skip
    if model.device_index is not None:
        kinds.append((OBS_PEAK, PEAK_AR_BLOCK + PEAK_FD_OFFSET, "peak_device_force", scales[2]))
    if lag:
        for a in range(controls.n_act):
            j = int(np.flatnonzero(controls.ctrl == a)[0])
            kinds.append((OBS_CAP, j, f"applied_multiplier_{a}", 1.0))
    return dataclasses.replace(
        program,
        okind=np.concatenate([program.okind, [k[0] for k in kinds]]).astype(np.int64),
        oidx=np.concatenate([program.oidx, [k[1] for k in kinds]]).astype(np.int64),
        oscale=np.concatenate([program.oscale, [1.0 / k[3] for k in kinds]]),
        names=[*program.names, *((k[2], k[3]) for k in kinds)],
    )


class References:
    """The isolated and hinged references of the benchmark reward, per episode (cached).

    The reference runs go through ``_compiled.ref_kernel.reference_peaks``: every uncached
    episode of one reset (one row, or all rows a vector env resets together) and both
    references in one parallel call, with no history kept.

    Parameters
    ----------
    config : EnvConfig
        The env's configuration (its model, ``dt`` and method).
    """

    BLOCK = 256  # steps per History block of a reference run

    def __init__(self, config: Any) -> None:
        m = config.model
        self.model = m
        self.stepper = Stepper(m, config.dt, config.method)
        self.device = m.device_index
        prog = config.program
        self.n_piers = p = int(prog.ip[0])
        # the VP and DB output rows in the stepper's own coordinates (modal: O T[:n, :n]), so
        # the kernel reads them off the state it steps without converting it to physical
        O = prog.outputs[prog.prow][:, : m.n_dof]
        T = self.stepper.to_physical
        rows = (O if T is None else O @ T[: m.n_dof, : m.n_dof]).T
        self.rows = np.ascontiguousarray(np.hstack([rows[:, PEAK_VP * p : (PEAK_VP + 1) * p],
                                                    rows[:, PEAK_DB * p : (PEAK_DB + 1) * p]]))
        q = m.n_friction
        self.cap_iso = np.ones(q)
        self.cap_hinged = np.ones(q)
        self.dev_capacity = 0.0
        if self.device is not None:
            self.cap_iso[self.device] = 0.0
            e = m.friction[self.device]
            self.dev_capacity = e.normal_load * max(e.mu_max, e.mu_min)
        r, n2 = numba.config.NUMBA_NUM_THREADS * CHUNK_STRIDE, 2 * m.n_dof
        hq = self.stepper.holds
        self._scratch = (np.zeros((r, n2)), np.zeros((r, q)), np.zeros((r, q), dtype=np.int8),
                         np.zeros((r, q)), np.zeros((r, self.BLOCK, q)),
                         plain(solver_cache(q + hq, r)), plain(history(self.BLOCK, n2, q, r, hq)),
                         plain(solver_work(q + hq, n2, r)))  # fmt: skip
        self._cache: OrderedDict[tuple[int, bytes], np.ndarray] = OrderedDict()

    def run(self, ags: list[np.ndarray], caps: np.ndarray) -> np.ndarray:
        """Peaks ``(R, 3)`` (max over piers of |VP|, of |DB|, and |F_device|) [N, m, N] of the
        runs from rest on ``ags[r]`` (t = 0 first, on the dt grid) with the constant
        multipliers ``caps[r]``; ``ValueError`` if a run leaves the state's range."""
        R = len(ags)
        n = np.array([a.size - 1 for a in ags], dtype=np.int64)
        w = np.zeros((R, int(n.max(initial=0)) + 1))
        for i, a in enumerate(ags):
            w[i, : a.size] = a
        out = np.zeros((R, 3))
        chunks = max(1, min(R, numba.get_num_threads()))
        dev = -1 if self.device is None else int(self.device)
        st = self.stepper
        reference_peaks(st.kernel_model, st.hold_flag, w, n, np.ascontiguousarray(caps, dtype=float),
                        self.rows, self.n_piers, dev, out, chunks, *self._scratch)  # fmt: skip
        if not np.all(np.isfinite(out)):
            bad = np.flatnonzero(~np.isfinite(out[:, 0])).tolist()
            raise ValueError(f"the benchmark reward's reference run(s) {bad} left the state's "
                             "range: the ground acceleration is out of range")  # fmt: skip
        return out

    def peaks(self, ag: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The isolated and the hinged reference peaks (VP, DB, F) [N, m, N] on ``ag``."""
        if self.device is None:
            iso = self.run([ag], self.cap_iso[None])[0]
            return tuple(iso), (0.0, 0.0, 0.0)
        out = self.run([ag, ag], np.stack([self.cap_iso, self.cap_hinged]))
        return tuple(out[0]), tuple(out[1])

    def inverse(self, ag: np.ndarray, name: str = "") -> np.ndarray:
        """``[1 / VP_iso, 1 / DB_iso, 1 / F_hinged]`` of the episode ``ag`` (0 for a zero
        reference), cached by ``ag``; raises ``ValueError`` for a zero hinged force (see the
        module doc)."""
        return self.inverse_many([ag], [name])[0]

    def inverse_many(self, ags: list[np.ndarray], names: list[str]) -> list[np.ndarray]:
        """:meth:`inverse` of several episodes, the uncached ones in one compiled call."""
        keys = [(a.size, a.tobytes()) for a in ags]
        todo = {}
        for j, key in enumerate(keys):
            if key not in self._cache and key not in todo:
                todo[key] = j
        if todo:
            js = list(todo.values())
            two = self.device is not None
            runs = [ags[j] for j in js for _ in range(1 + two)]
            caps = np.array([c for _ in js for c in ((self.cap_iso, self.cap_hinged) if two
                                                      else (self.cap_iso,))])  # fmt: skip
            out = self.run(runs, caps).reshape(len(js), 1 + two, 3)
            for (key, j), pk in zip(todo.items(), out, strict=True):
                hinged = pk[1] if two else (0.0, 0.0, 0.0)  # no device: no force term
                self._cache[key] = reward_inverses(pk[0], hinged, device_can_carry=two and self.dev_capacity > 0.0,
                                                   name=names[j])  # fmt: skip
        res = []
        for key in keys:
            self._cache.move_to_end(key)
            res.append(self._cache[key])
        while len(self._cache) > CACHE_SIZE:
            self._cache.popitem(last=False)
        return res
