"""Results of a bidirectional run: each direction as a 1-D result, and the resultants.

:class:`BiaxialResult` holds ``.x`` (longitudinal) and ``.y`` (transverse), each a
:class:`fpb_env.sim.results.SimulationResult` of that direction's model, so every 1-D history
and property works per direction (``.y.pier_base_shear``, ``.x.energy``: the equations of motion
of each direction are separate, with the bearings' friction components as their loads, so each
direction's energy balance holds on its own). The resultants combine the two: the horizontal
vector's magnitude at every step. Units: SI in the histories; ``peaks()`` in the paper's units
(kN, kN m, cm), as the 1-D ``peaks()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.results import SimulationResult
from ..units import CM, KN


@dataclass(frozen=True)
class BiaxialResult:
    """Histories of one bidirectional simulation.

    Attributes
    ----------
    x, y : SimulationResult
        The longitudinal and the transverse direction (their ``friction_force`` columns are the
        x and y components of each bearing's friction vector; a coupled bearing's ``status`` is 1
        in both while it slides).
    model : BiaxialModel
        The model run.
    incidence_deg : float
        The incidence angle of the record's first component from the longitudinal axis [deg].
    solver_iterations : ndarray (n_steps + 1,)
        Linear solves of the shear balance per step.
    """

    x: SimulationResult
    y: SimulationResult
    model: object
    incidence_deg: float
    solver_iterations: np.ndarray

    @property
    def time(self) -> np.ndarray:
        """Step times [s]."""
        return self.x.time

    @property
    def ground_acceleration(self) -> np.ndarray:
        """``(n_steps + 1, 2)`` ground acceleration ``(ag_x, ag_y)`` on the step grid [m/s^2]."""
        return np.column_stack([self.x.ground_acceleration, self.y.ground_acceleration])

    @property
    def n_piers(self) -> int:
        """Number of piers."""
        return self.x.n_piers

    @staticmethod
    def _norm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.sqrt(a * a + b * b)

    @property
    def bearing_sliding_resultant(self) -> np.ndarray:
        """``|u_b|`` of each pier's bearing (deck minus pier top, both directions) [m],
        ``(n_steps + 1, n_piers)``."""
        return self._norm(self.x.bearing_sliding, self.y.bearing_sliding)

    @property
    def pier_top_resultant(self) -> np.ndarray:
        """Resultant pier-top displacement [m], ``(n_steps + 1, n_piers)``."""
        return self._norm(self.x.pier_top_displacement, self.y.pier_top_displacement)

    @property
    def deck_displacement_resultant(self) -> np.ndarray:
        """Resultant deck displacement at each pier's bearing [m], ``(n_steps + 1, n_piers)``."""
        return self._norm(self.x.deck_displacement, self.y.deck_displacement)

    @property
    def pier_shear_resultant(self) -> np.ndarray:
        """Resultant pier base shear [N], ``(n_steps + 1, n_piers)``."""
        return self._norm(self.x.pier_base_shear, self.y.pier_base_shear)

    @property
    def pier_moment_resultant(self) -> np.ndarray:
        """Resultant pier base moment [N m], ``(n_steps + 1, n_piers)``."""
        return self._norm(self.x.pier_base_moment, self.y.pier_base_moment)

    @property
    def bearing_friction_resultant(self) -> np.ndarray:
        """``|F|`` of each bearing's friction vector [N], ``(n_steps + 1, n_bearings)`` (never above
        its capacity ``mu N`` with ``coupling="circular"``)."""
        ix = [p[0] for p in self.model.pairs]
        iy = [p[1] for p in self.model.pairs]
        return self._norm(self.x.friction_force[:, ix], self.y.friction_force[:, iy])

    def peaks(self) -> dict[str, float]:
        """Peak absolute responses: the 1-D keys of each direction suffixed ``_x`` / ``_y``
        (``VP1_x``, ``DB2_y``, ``S1_x``, ...), and the maxima over time of the resultants:
        ``DBR{i}`` (bearing sliding) [cm], ``DPR{i}`` (pier top) [cm], ``VPR{i}`` (pier base
        shear) [kN], ``MPR{i}`` [kN m], ``DDR`` (deck at the bearings, the largest) [cm]."""
        out = {f"{k}_x": v for k, v in self.x.peaks().items()}
        out.update({f"{k}_y": v for k, v in self.y.peaks().items()})
        rows = (("DBR", self.bearing_sliding_resultant, CM), ("DPR", self.pier_top_resultant, CM),
                ("VPR", self.pier_shear_resultant, KN), ("MPR", self.pier_moment_resultant, KN))  # fmt: skip
        for key, hist, unit in rows:
            pk = np.abs(hist).max(axis=0) if hist.size else np.zeros(0)
            for i, value in enumerate(pk):
                out[f"{key}{i + 1}"] = float(value) / unit
        d = self.deck_displacement_resultant
        out["DDR"] = float(d.max()) / CM if d.size else 0.0
        return out

    @property
    def energy_residual(self) -> float:
        """The larger of the two directions' energy-balance residuals [-]."""
        return max(self.x.energy_residual, self.y.energy_residual)
