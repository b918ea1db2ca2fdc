"""Element matrices of a 2D Euler-Bernoulli frame (longitudinal plane of the bridge).

Units: [N/m], [N], [N m], [kg], [kg m], [kg m^2]. DOF ordering of a two-node element:
``(ux_i, uy_i, rz_i, ux_j, uy_j, rz_j)`` in global axes (x along the deck, y up, rz
counter-clockwise). The element runs from node i to node j at angle ``theta`` from +x.
"""

from __future__ import annotations

import numpy as np


def _rotation(theta: float) -> np.ndarray:
    # exact zeros for axis-aligned members, so decoupled DOFs stay exactly decoupled
    c, s = (0.0 if abs(x) < 1e-12 else x for x in (np.cos(theta), np.sin(theta)))
    T = np.zeros((6, 6))
    for k in (0, 3):
        T[k : k + 3, k : k + 3] = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
    return T


def frame_stiffness(E: float, A: float, I: float, L: float, theta: float) -> np.ndarray:
    """Global stiffness matrix (6x6) of a frame element [N/m, N, N m]."""
    a = E * A / L
    b = E * I / L**3
    k = np.array(
        [
            [a, 0, 0, -a, 0, 0],
            [0, 12 * b, 6 * b * L, 0, -12 * b, 6 * b * L],
            [0, 6 * b * L, 4 * b * L**2, 0, -6 * b * L, 2 * b * L**2],
            [-a, 0, 0, a, 0, 0],
            [0, -12 * b, -6 * b * L, 0, 12 * b, -6 * b * L],
            [0, 6 * b * L, 2 * b * L**2, 0, -6 * b * L, 4 * b * L**2],
        ]
    )
    T = _rotation(theta)
    return T.T @ k @ T


def frame_mass(rho: float, A: float, L: float, theta: float, model: str = "consistent") -> np.ndarray:
    """Global mass matrix (6x6) of a frame element [kg, kg m, kg m^2].

    ``"consistent"``: axial rho A L / 6 [2 1; 1 2] and the cubic-Hermite bending mass
    (rho A L / 420) [...]. ``"lumped"``: rho A L / 2 on each translation, nothing on rotations.
    """
    m = rho * A * L
    if model == "lumped":
        return np.diag([m / 2, m / 2, 0.0, m / 2, m / 2, 0.0])
    c = m / 420.0
    M = np.zeros((6, 6))
    M[np.ix_([0, 3], [0, 3])] = (m / 6.0) * np.array([[2.0, 1.0], [1.0, 2.0]])
    bend = c * np.array(
        [
            [156, 22 * L, 54, -13 * L],
            [22 * L, 4 * L**2, 13 * L, -3 * L**2],
            [54, 13 * L, 156, -22 * L],
            [-13 * L, -3 * L**2, -22 * L, 4 * L**2],
        ]
    )
    M[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = bend
    T = _rotation(theta)
    return T.T @ M @ T


def beam_uniform_load(w: float, L: float) -> np.ndarray:
    """Consistent nodal loads (uy_i, rz_i, uy_j, rz_j) of a uniform load ``w`` [N/m] on a
    horizontal beam of length ``L`` [m] (positive up)."""
    return np.array([w * L / 2, w * L**2 / 12, w * L / 2, -w * L**2 / 12])
