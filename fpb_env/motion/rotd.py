"""Orientation-independent response spectra of two horizontal components: RotD0, RotD50, RotD100
(Boore 2010) and the geometric mean.

Units: periods [s], spectral accelerations [m/s^2] (pseudo-acceleration ``omega^2 Sd``, as
:mod:`fpb_env.motion.spectra`), damping ratio [-], angles [deg].

Definitions (Boore, D. M., 2010, "Orientation-independent, nongeometric-mean measures of seismic
intensity from two horizontal components of motion", BSSA 100(4):1830-1835): the record rotated
by theta is ``a_theta(t) = a1(t) cos(theta) + a2(t) sin(theta)``. Its oscillator response is
``u_theta = u1 cos(theta) + u2 sin(theta)`` (the oscillator is linear), so the two components'
responses are computed once per period and rotated, never re-filtered per angle. ``RotDnn(T)`` is
the nn-th percentile over theta = 0, 1, ..., 179 deg of ``omega^2 max_t |u_theta(t)|``: RotD50
the median (numpy's linear percentile: the mean of the 90th and 91st of the 180 sorted values),
RotD100 the largest, RotD0 the smallest. Angles 180..359 add nothing (``|u_(theta+180)| =
|u_theta|``). The geometric mean is ``sqrt(Sa1 Sa2)`` of the components as recorded (it depends
on the sensor orientation; RotD50 does not). T = 0 gives the peaks of the rotated accelerations
(``RotD50`` at T = 0 is the RotD50 PGA).

Own code, not the optional ``pyrotd``: (1) no new dependency (``pyrotd`` imports setuptools'
deprecated ``pkg_resources``); (2) the oscillator is the project's exact recursion for
piecewise-linear excitation (Nigam & Jennings 1969, :func:`fpb_env.motion.spectra.
oscillator_displacement`), so RotD100 of a pair with ``a2 = 0`` is the 1-D spectrum of ``a1`` bit
for bit, while ``pyrotd`` works in the frequency domain (a periodic record: it wraps around unless
padded with zeros, and band-limited interpolation); (3) the rotation is one matrix product per
period over a pruned set of samples (below), exact, not the approximate pruning of Stewart et
al. (2017) that ``pyrotd`` uses. ``tests/test_rotd.py`` compares the two where ``pyrotd`` is
installed (within 1 % on a zero-padded record).

Exact pruning: ``|u_theta(t)| <= r(t) = sqrt(u1^2 + u2^2)``. With a level ``L = max_t r / 2``,
the samples with ``r < L`` cannot hold the peak of any angle whose peak over the samples with
``r >= L`` is at least ``L``; the angles whose peak there is below ``L`` (strongly polarised
motion) are recomputed over every sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._threads import single_blas
from ..model import _validate as check
from ..units import STANDARD_GRAVITY
from .ground_motion import GroundMotion
from .spectra import _check_damping, _check_periods, oscillator_displacement, response_spectrum

__all__ = ["ROTD_ANGLES_DEG", "RotDSpectrum", "geomean_spectrum", "rotated_peaks", "rotd", "rotd_spectrum"]

#: the rotation angles of Boore (2010) [deg]
ROTD_ANGLES_DEG = np.arange(180.0)
ROTD_ANGLES_DEG.setflags(write=False)
_PRUNE_FRACTION = 0.5  # [-] of the largest resultant: the level L of the exact pruning
_BLOCK_VALUES = 2**22  # rotated values computed at a time (32 MiB of float64)


@dataclass(frozen=True, eq=False)
class RotDSpectrum:
    """RotD0, RotD50, RotD100 and the component spectra of a pair of horizontal components.

    Parameters
    ----------
    periods : numpy.ndarray
        Oscillator periods [s].
    damping : float
        Damping ratio [-].
    rotd0, rotd50, rotd100 : numpy.ndarray
        The smallest, median and largest peak pseudo-acceleration over the rotation angles [m/s^2].
    sa1, sa2 : numpy.ndarray
        Pseudo-acceleration spectra of the two components as recorded [m/s^2].
    name : str
        Name of the pair.
    """

    periods: np.ndarray
    damping: float
    rotd0: np.ndarray
    rotd50: np.ndarray
    rotd100: np.ndarray
    sa1: np.ndarray
    sa2: np.ndarray
    name: str = ""

    @property
    def geomean(self) -> np.ndarray:
        """Geometric mean ``sqrt(sa1 sa2)`` [m/s^2]."""
        return np.sqrt(self.sa1 * self.sa2)

    @property
    def rotd50_g(self) -> np.ndarray:
        """RotD50 [g]."""
        return self.rotd50 / STANDARD_GRAVITY


@single_blas
def rotated_peaks(u1: np.ndarray, u2: np.ndarray, angles_deg: np.ndarray = ROTD_ANGLES_DEG) -> np.ndarray:
    """Peak of ``|u1 cos(theta) + u2 sin(theta)|`` over time for each angle.

    Parameters
    ----------
    u1, u2 : numpy.ndarray
        Histories of the two components, shape (m, n) or (n,) (any unit).
    angles_deg : array_like
        Rotation angles theta [deg].

    Returns
    -------
    numpy.ndarray
        Shape (m, n_angles) (or (n_angles,) for 1-D input), in the unit of ``u1``; exact (the
        pruning of the module docstring drops only samples that cannot hold a peak).
    """
    a, b = np.asarray(u1, dtype=float), np.asarray(u2, dtype=float)
    if a.shape != b.shape or a.ndim not in (1, 2) or a.shape[-1] == 0:
        raise ValueError(f"u1 and u2 must have the same non-empty shape (n,) or (m, n), got {a.shape} and {b.shape}")
    one = a.ndim == 1
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    rad = np.deg2rad(np.asarray(angles_deg, dtype=float).ravel())
    coeffs = np.stack([np.cos(rad), np.sin(rad)], axis=1)  # (n_angles, 2)
    out = np.empty((a.shape[0], rad.size))
    for k in range(a.shape[0]):
        r = np.hypot(a[k], b[k])
        level = _PRUNE_FRACTION * float(r.max())
        keep = r >= level
        peaks = _block_peaks(coeffs, a[k, keep], b[k, keep])
        low = peaks < level  # their peak may lie among the dropped samples
        if low.any():
            peaks[low] = _block_peaks(coeffs[low], a[k], b[k])
        out[k] = peaks
    return out[0] if one else out


def _block_peaks(coeffs: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``max_t |coeffs @ [a; b]|`` per row of coeffs, in blocks of samples (bounded memory)."""
    peaks = np.zeros(coeffs.shape[0])
    step = max(1, _BLOCK_VALUES // max(1, coeffs.shape[0]))
    for i in range(0, a.size, step):
        block = coeffs @ np.stack([a[i:i + step], b[i:i + step]])
        np.maximum(peaks, np.abs(block).max(axis=1), out=peaks)
    return peaks


def _check_pair(a: GroundMotion, b: GroundMotion) -> None:
    for name, gm in (("a", a), ("b", b)):
        if not isinstance(gm, GroundMotion):
            raise TypeError(f"{name} must be a GroundMotion, got {type(gm).__name__}")
    if a.dt != b.dt or a.n_samples != b.n_samples:
        raise ValueError(
            f"the components {a.name!r} (dt {a.dt:g} s, {a.n_samples} samples) and {b.name!r} (dt {b.dt:g} s, "
            f"{b.n_samples} samples) must have the same dt and length"
        )


def _percentiles(percentile) -> np.ndarray:
    q = np.atleast_1d(np.asarray(percentile))
    if q.dtype.kind not in "iuf" or q.ndim != 1 or q.size == 0 or not np.all((q >= 0) & (q <= 100)):
        raise ValueError(f"percentile must be a number in [0, 100] (or a sequence of them), "
                         f"got {check.show(percentile)}")
    return q.astype(float)


@single_blas
def _rotd_all(a: GroundMotion, b: GroundMotion, periods, damping: float, q: np.ndarray):
    """(periods (n_p,), percentiles (n_q, n_p)) [m/s^2]."""
    _check_pair(a, b)
    p = _check_periods(periods)
    zeta = _check_damping(damping)
    out = np.empty((q.size, p.size))
    pos = p > 0.0
    if pos.any():
        omega2 = (2.0 * np.pi / p[pos]) ** 2
        peaks = rotated_peaks(oscillator_displacement(a, p[pos], zeta), oscillator_displacement(b, p[pos], zeta))
        out[:, pos] = np.percentile(peaks, q, axis=1, method="linear") * omega2
    if (~pos).any():  # T = 0: the rotated ground accelerations themselves
        pga = rotated_peaks(a.acceleration, b.acceleration)
        out[:, ~pos] = np.percentile(pga, q, method="linear")[:, None]
    return p, out


def rotd(a: GroundMotion, b: GroundMotion, periods, damping: float = 0.05, percentile=50.0) -> np.ndarray:
    """RotDnn pseudo-acceleration spectrum of two horizontal components (Boore 2010).

    Parameters
    ----------
    a, b : GroundMotion
        The two horizontal components [m/s^2], same dt and length (refused otherwise).
    periods : array_like
        Periods [s], >= 0.
    damping : float
        Damping ratio [-], default 0.05.
    percentile : float or sequence of float
        nn in [0, 100]: 50 RotD50 (the default), 100 RotD100, 0 RotD0.

    Returns
    -------
    numpy.ndarray
        [m/s^2], shape (n_periods,), or (n_percentiles, n_periods) for a sequence of percentiles.
    """
    q = _percentiles(percentile)
    _, out = _rotd_all(a, b, periods, damping, q)
    return out if np.ndim(percentile) else out[0]


@single_blas
def geomean_spectrum(a: GroundMotion, b: GroundMotion, periods, damping: float = 0.05) -> np.ndarray:
    """Geometric-mean pseudo-acceleration spectrum ``sqrt(Sa_a Sa_b)`` [m/s^2].

    Parameters
    ----------
    a, b : GroundMotion
        The two horizontal components as recorded, same dt and length.
    periods : array_like
        Periods [s], >= 0.
    damping : float
        Damping ratio [-].
    """
    _check_pair(a, b)
    return np.sqrt(response_spectrum(a, periods, damping).sa * response_spectrum(b, periods, damping).sa)


@single_blas
def rotd_spectrum(a: GroundMotion, b: GroundMotion, periods, damping: float = 0.05, name: str = "") -> RotDSpectrum:
    """RotD0, RotD50, RotD100 and both component spectra in one pass.

    Parameters
    ----------
    a, b : GroundMotion
        The two horizontal components [m/s^2], same dt and length.
    periods : array_like
        Periods [s], >= 0.
    damping : float
        Damping ratio [-].
    name : str
        A label (the pair's name).
    """
    p, out = _rotd_all(a, b, periods, damping, np.array([0.0, 50.0, 100.0]))
    sa1, sa2 = response_spectrum(a, p, damping).sa, response_spectrum(b, p, damping).sa
    arrays = (p, out[0], out[1], out[2], np.array(sa1), np.array(sa2))
    for arr in arrays:
        arr.setflags(write=False)
    return RotDSpectrum(arrays[0], float(damping), *arrays[1:], name=str(name))
