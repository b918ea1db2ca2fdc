"""Modal analysis of an assembled model (the linear structure, friction elements free).

Units: periods [s], angular frequencies [rad/s], effective masses [kg]. Effective masses are for
the horizontal influence vector (``StructuralModel.influence``); ratios are over ``r^T M r``.
Zero-frequency (rigid-body) modes, e.g. a deck on flat sliders, get an infinite period.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .assembly import StructuralModel


@dataclass(frozen=True)
class ModalResult:
    """Modes sorted by increasing frequency.

    Attributes
    ----------
    omega : ndarray
        Angular frequencies [rad/s].
    periods : ndarray
        Periods [s] (``inf`` for rigid-body modes).
    shapes : ndarray (n_dof, n_modes)
        Mass-normalised mode shapes.
    effective_mass : ndarray
        Horizontal effective modal masses [kg].
    effective_mass_ratio : ndarray
        Effective mass over the total horizontal mass [-].
    """

    omega: np.ndarray
    periods: np.ndarray
    shapes: np.ndarray
    effective_mass: np.ndarray
    effective_mass_ratio: np.ndarray


def modal_analysis(model: StructuralModel, stiffness: np.ndarray | None = None) -> ModalResult:
    """Modes of ``model`` (or of ``stiffness`` in its place, e.g. with bearings locked)."""
    K = model.stiffness if stiffness is None else stiffness
    M = model.mass
    w2, phi = scipy.linalg.eigh(K, M)
    tol = 1e-9 * np.abs(w2).max()
    w2 = np.where(np.abs(w2) < tol, 0.0, w2)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    with np.errstate(divide="ignore"):
        periods = np.where(omega > 0, 2 * np.pi / np.where(omega > 0, omega, 1.0), np.inf)
    r = model.influence
    gamma = phi.T @ M @ r
    m_eff = gamma**2
    return ModalResult(omega, periods, phi, m_eff, m_eff / (r @ M @ r))
