"""Elastic response spectra of a ground motion.

Units: periods [s], spectral displacement Sd [m], pseudo-velocity Sv = omega Sd [m/s],
pseudo-acceleration Sa = omega^2 Sd [m/s^2] (``sa_g`` in [g]); damping ratio [-]. Sd is the peak
of ``|u|``, u the relative displacement of a linear oscillator
``u'' + 2 zeta omega u' + omega^2 u = -a_g(t)`` starting at rest; spectra are sign-free.

Method: the exact recursion for piecewise-linear excitation (Nigam & Jennings 1969,
"Calculation of response spectra from strong-motion earthquake records", BSSA 59(2):909-922),
``x[i+1] = A x[i] + B0 a[i] + B1 a[i+1]`` with x = (u, u'). A, B0, B1 come from one batched
matrix exponential over all periods; each period's recursion is then run as an equivalent
second-order recursive filter (``scipy.signal.lfilter``, compiled loop over time) with the
initial state set so that the oscillator starts at rest at t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, signal

from ..model._validate import show as _show
from ..units import STANDARD_GRAVITY
from .ground_motion import GroundMotion

__all__ = ["ResponseSpectrum", "oscillator_displacement", "response_spectrum"]


@dataclass(frozen=True, eq=False)
class ResponseSpectrum:
    """Elastic response spectrum.

    Parameters
    ----------
    periods : numpy.ndarray
        Oscillator periods [s].
    damping : float
        Damping ratio [-].
    sd : numpy.ndarray
        Spectral displacement [m].
    sv : numpy.ndarray
        Pseudo-spectral velocity ``omega * sd`` [m/s].
    sa : numpy.ndarray
        Pseudo-spectral acceleration ``omega^2 * sd`` [m/s^2] (the PGA at T = 0).
    name : str
        Name of the ground motion.
    """

    periods: np.ndarray
    damping: float
    sd: np.ndarray
    sv: np.ndarray
    sa: np.ndarray
    name: str = ""

    @property
    def sa_g(self) -> np.ndarray:
        """Pseudo-spectral acceleration [g]."""
        return self.sa / STANDARD_GRAVITY


def _check_periods(periods: np.ndarray | float) -> np.ndarray:
    if np.asarray(periods).dtype.kind not in "iuf":  # strings, bools, objects: not periods
        raise TypeError(f"periods must be real numbers [s], got {_show(periods)}")
    p = np.atleast_1d(np.array(periods, dtype=float))
    if p.ndim != 1 or p.size == 0:
        raise ValueError(f"periods must be a non-empty 1-D array, got shape {p.shape}")
    if not np.all(np.isfinite(p)) or np.any(p < 0.0):
        raise ValueError(f"periods must be finite and >= 0, got {_show(periods)}")
    return p


def _check_damping(damping: float) -> float:
    from ..model import _validate as check

    z = check.number("damping", damping)
    if not np.isfinite(z) or z < 0.0:
        raise ValueError(f"damping must be finite and >= 0, got {_show(damping)}")
    return z


def _filters(omega: np.ndarray, zeta: float, dt: float):
    """Per-period ``lfilter`` numerators b (n, 3), denominators a (n, 3), and zi factors (n, 2)."""
    n = omega.size
    m = np.zeros((n, 4, 4))
    m[:, 0, 1] = dt
    m[:, 1, 0] = -(omega**2) * dt
    m[:, 1, 1] = -2.0 * zeta * omega * dt
    m[:, 1, 2] = -dt  # forcing -a_g acts on u''
    m[:, 2, 3] = 1.0
    e = linalg.expm(m)
    a_mat = e[:, :2, :2]
    gamma0 = e[:, :2, 2]  # response to a constant unit excitation over the step
    gamma1 = e[:, :2, 3]  # response to a unit ramp 0 -> 1 over the step
    b1 = gamma1
    b0 = gamma0 - gamma1
    a11, a12, a21, a22 = a_mat[:, 0, 0], a_mat[:, 0, 1], a_mat[:, 1, 0], a_mat[:, 1, 1]
    num = np.stack(
        [
            b1[:, 0],
            b0[:, 0] - a22 * b1[:, 0] + a12 * b1[:, 1],
            -a22 * b0[:, 0] + a12 * b0[:, 1],
        ],
        axis=1,
    )
    den = np.stack([np.ones(n), -(a11 + a22), a11 * a22 - a12 * a21], axis=1)
    # lfilter state giving u[0] = 0 and u[1] = (B0 a[0] + B1 a[1])[0] (at rest at t = 0)
    zi = np.stack([-b1[:, 0], a22 * b1[:, 0] - a12 * b1[:, 1]], axis=1)
    return num, den, zi


def oscillator_displacement(
    gm: GroundMotion, periods: np.ndarray | float, damping: float = 0.05
) -> np.ndarray:
    """Relative displacement histories u(t) [m] of linear oscillators, shape (n_periods, n).

    Parameters
    ----------
    gm : GroundMotion
        Ground acceleration (piecewise linear between samples).
    periods : array_like
        Periods [s], > 0.
    damping : float
        Damping ratio [-].
    """
    p = _check_periods(periods)
    if np.any(p <= 0.0):
        raise ValueError(f"periods must be > 0 for response histories, got {_show(periods)}")
    zeta = _check_damping(damping)
    if not isinstance(gm, GroundMotion):
        raise TypeError(f"gm must be a GroundMotion, got {type(gm).__name__}")
    from ..sim.limits import check_buffers

    acc = gm.acceleration
    check_buffers(p.size * acc.size, 8, dt=gm.dt, duration=gm.duration, what=f"{p.size} oscillator histories")
    num, den, zi = _filters(2.0 * np.pi / p, zeta, gm.dt)
    out = np.empty((p.size, acc.size))
    for k in range(p.size):
        out[k], _ = signal.lfilter(num[k], den[k], acc, zi=zi[k] * acc[0])
    return out


def response_spectrum(
    gm: GroundMotion, periods: np.ndarray | float, damping: float = 0.05
) -> ResponseSpectrum:
    """Elastic displacement and pseudo-velocity/acceleration spectra of ``gm``.

    Parameters
    ----------
    gm : GroundMotion
        Ground acceleration [m/s^2].
    periods : array_like
        Oscillator periods [s], >= 0 (T = 0 gives Sd = Sv = 0 and Sa = PGA).
    damping : float
        Damping ratio [-], default 0.05.

    Returns
    -------
    ResponseSpectrum
        Peaks over the record (no free-vibration tail is added: use
        :meth:`GroundMotion.with_tail` for long periods).
    """
    p = _check_periods(periods)
    zeta = _check_damping(damping)
    sd = np.zeros(p.size)
    pos = p > 0.0
    if pos.any():
        u = oscillator_displacement(gm, p[pos], zeta)
        sd[pos] = np.max(np.abs(u), axis=1)
    omega = np.zeros(p.size)
    omega[pos] = 2.0 * np.pi / p[pos]
    sa = omega**2 * sd
    sa[~pos] = gm.pga
    for arr in (p, sd):
        arr.setflags(write=False)
    sv = omega * sd
    sv.setflags(write=False)
    sa.setflags(write=False)
    return ResponseSpectrum(p, zeta, sd, sv, sa, gm.name)
