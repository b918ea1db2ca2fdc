"""The benchmark reward's pieces outside the kernels: the per-episode references and the
observed running peaks.

Under ``reward="benchmark"`` the step reward (``env_kernels._reward_terms``) is

    r_t = -(dM_VP / VP_iso + dM_DB / DB_iso + dM_F / F_hinged) / 3

with ``M`` the running peaks over the substeps so far (max over piers of |VP|, max over piers of
|DB|, |F_device|), so the undiscounted return is ``-score``, the per-record mean criterion of
``agents.evaluation.record_score``. :class:`References` computes, at reset, on the episode's own
``ag`` (the dt grid, the whole window), the isolated reference (device multiplier 0, bearings
at 1) and the hinged one (device at 1 from the first substep), both with no lag, no rate limit
and no displacement capacity: the device levels 0 and 1 of ``FPBBridge-v0`` that
``agents.evaluation.references`` runs, by the same compiled stepper (``Stepper.advance`` with a
constant capacity, in one block) and the same output rows as the env's running peaks. Their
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

import numpy as np

from .._compiled.layout import OBS_CAP, OBS_PEAK, PEAK_AR_BLOCK, PEAK_DB, PEAK_FD_OFFSET, PEAK_VP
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

    Parameters
    ----------
    config : EnvConfig
        The env's configuration (its model, ``dt`` and method).
    """

    def __init__(self, config: Any) -> None:
        m = config.model
        self.model = m
        self.stepper = Stepper(m, config.dt, config.method)
        self.device = m.device_index
        prog = config.program
        self.n_piers = int(prog.ip[0])
        # the output rows (VP, MP, DP, DB per pier, AR) in the stepper's own coordinates (modal:
        # O T[:n, :n]), read off its history without converting every state to physical
        O = prog.outputs[prog.prow][:, : m.n_dof]
        T = self.stepper.to_physical
        self.rows = np.ascontiguousarray((O if T is None else O @ T[: m.n_dof, : m.n_dof]).T)
        q = m.n_friction
        self.cap_iso = np.ones(q)
        self.cap_hinged = np.ones(q)
        self.dev_capacity = 0.0
        if self.device is not None:
            self.cap_iso[self.device] = 0.0
            e = m.friction[self.device]
            self.dev_capacity = e.normal_load * max(e.mu_max, e.mu_min)
        self._caps: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._cache: OrderedDict[tuple[int, bytes], np.ndarray] = OrderedDict()

    def _run(self, ag: np.ndarray, cap: np.ndarray) -> tuple[float, float, float]:
        """Peaks (max over piers of |VP|, of |DB|, and |F_device|) of one constant capacity."""
        st = self.stepper
        st.reset(float(ag[0]))
        n = ag.size - 1
        st.advance(ag[1:], cap[:n])
        y = st.history.Z[:n, : self.model.n_dof] @ self.rows
        p = self.n_piers
        vp = float(np.abs(y[:, PEAK_VP * p : (PEAK_VP + 1) * p]).max(initial=0.0))
        db = float(np.abs(y[:, PEAK_DB * p : (PEAK_DB + 1) * p]).max(initial=0.0))
        fd = 0.0 if self.device is None else float(np.abs(st.F[:n, self.device]).max(initial=0.0))
        return vp, db, fd

    def peaks(self, ag: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The isolated and the hinged reference peaks (VP, DB, F) [N, m, N] on ``ag``."""
        n = ag.size - 1
        caps = self._caps.get(n)
        if caps is None:  # the last length only
            caps = (np.tile(self.cap_iso, (n, 1)), np.tile(self.cap_hinged, (n, 1)))
            self._caps = {n: caps}
        iso = self._run(ag, caps[0])
        hinged = self._run(ag, caps[1]) if self.device is not None else (0.0, 0.0, 0.0)
        return iso, hinged

    def inverse(self, ag: np.ndarray, name: str = "") -> np.ndarray:
        """``[1 / VP_iso, 1 / DB_iso, 1 / F_hinged]`` of the episode ``ag`` (0 for a zero
        reference), cached by ``ag``; raises ``ValueError`` for a zero hinged force (see the
        module doc)."""
        key = (ag.size, ag.tobytes())
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        (vp, db, _), (_, _, fh) = self.peaks(ag)
        if self.device is not None and fh == 0.0 and self.dev_capacity > 0.0 and (vp > 0 or db > 0):
            raise ValueError(
                f"the hinged reference's peak device force F_hinged is 0 on record {name!r} while "
                "the bridge moves: the benchmark reward's force term would be infinite"
            )
        inv = np.array([1.0 / r if r > 0.0 else 0.0 for r in (vp, db, fh)])
        self._cache[key] = inv
        if len(self._cache) > CACHE_SIZE:
            self._cache.popitem(last=False)
        return inv
