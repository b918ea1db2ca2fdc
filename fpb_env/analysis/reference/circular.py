"""Closed form of steady circular sliding: a rigid mass on one FPB whose base moves on a circle.

Model (SI units)
----------------
A rigid mass ``m`` [kg] on one bearing of pendulum stiffness ``k`` [N/m] (``k = W / R`` for an
FPB, ``W = m g``), viscous damping ``c`` [N s/m] (0 for none) and friction ``mu W`` opposing the
sliding velocity (a circular yield surface). The base moves on a circle of radius ``a`` [m] at
``omega`` [rad/s]: ``u_g = a (cos wt, sin wt)``, so ``ag = -a omega^2 (cos wt, sin wt)``. With ``u``
the mass's displacement relative to the base::

    m u'' + c u' + k u + mu m g u' / |u'| = -m ag = m omega^2 a (cos wt, sin wt)

Steady state (derivation)
-------------------------
Write vectors as complex numbers and try ``u = rho exp(i (wt - phi))``: then ``u' = i w u``,
``u'' = -w^2 u`` and ``u' / |u'| = i exp(i (wt - phi))`` (the velocity is tangent to the orbit, the
speed ``w rho`` constant). Dividing by ``exp(i (wt - phi))``::

    (k - m w^2) rho + i (c w rho + mu m g) = m w^2 a exp(i phi)

Its modulus gives the orbit radius and its argument the phase lag of ``u`` behind ``u_g``::

    ((k - m w^2) rho)^2 + (c w rho + mu m g)^2 = (m w^2 a)^2
    phi = atan2(c w rho + mu m g, (k - m w^2) rho)                       in (0, pi)

(with ``c = 0``: ``((k - m w^2) rho)^2 + (mu m g)^2 = (m w^2 a)^2``). The left side grows with
``rho``, so a steady sliding orbit exists (and is unique) iff the inertial force beats breakaway,
``m w^2 a > mu m g``, and away from undamped resonance (``k = m w^2``, ``c = 0``: no steady state).
For a velocity-dependent friction ``mu(v) = mu_max - (mu_max - mu_min) exp(-rate v)`` the speed
``v = w rho`` is constant, so the same relation holds with ``mu(w rho)``; still increasing in ``rho``,
it is solved by bracketing.

The friction force is tangential (``mu m g``), the restoring force radial (``k rho``); the bearing
force on the mass has magnitude ``sqrt((k rho)^2 + (c w rho + mu m g)^2) = m w^2 |u + u_g|``.
The energy dissipated by friction per cycle is ``2 pi rho mu m g``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq


@dataclass(frozen=True)
class CircularOrbit:
    """The steady circular sliding orbit (see the module notes).

    Attributes
    ----------
    radius : float
        rho, the orbit radius of the relative displacement [m].
    phase : float
        phi, lag of the relative displacement behind the base displacement [rad], in (0, pi).
    speed : float
        Sliding speed ``omega rho`` [m/s].
    mu : float
        Friction coefficient at that speed [-].
    friction_force : float
        ``mu m g`` [N] (tangential).
    bearing_force : float
        Magnitude of the bearing's total horizontal force on the mass [N].
    omega : float
        Forcing circular frequency [rad/s].
    amplitude : float
        Base orbit radius a [m].
    """

    radius: float
    phase: float
    speed: float
    mu: float
    friction_force: float
    bearing_force: float
    omega: float
    amplitude: float

    def displacement(self, t) -> np.ndarray:
        """Steady relative displacement ``u(t)`` (len(t), 2) [m]."""
        th = self.omega * np.asarray(t, dtype=float) - self.phase
        return self.radius * np.stack([np.cos(th), np.sin(th)], axis=-1)

    def ground_acceleration(self, t) -> np.ndarray:
        """The base acceleration ``ag(t)`` (len(t), 2) [m/s^2] that drives this orbit."""
        th = self.omega * np.asarray(t, dtype=float)
        return -self.amplitude * self.omega**2 * np.stack([np.cos(th), np.sin(th)], axis=-1)


def _positive(name, value, allow_zero=False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ValueError(f"{name} must be a {'non-negative' if allow_zero else 'positive'} number, got {value!r}")
    x = float(value)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise ValueError(f"{name} must be a {'non-negative' if allow_zero else 'positive'} number, got {value!r}")
    return x


def circular_orbit(m, k, mu, omega, amplitude, *, c=0.0, g=9.80665, mu_min=None, rate=0.0) -> CircularOrbit:
    """Steady circular sliding of a rigid mass on one bearing under a circular base motion.

    Parameters
    ----------
    m : float
        Mass [kg].
    k : float
        Pendulum stiffness [N/m] (``m g / R`` for an FPB of radius R; 0 for a flat slider).
    mu : float
        Friction coefficient [-] (``mu_max`` of a velocity-dependent law).
    omega : float
        Circular frequency of the base orbit [rad/s].
    amplitude : float
        Radius a of the base orbit [m].
    c : float
        Viscous damping [N s/m].
    g : float
        Gravity [m/s^2] (W = m g).
    mu_min, rate : float, optional
        Low-speed coefficient [-] and rate [s/m] of ``mu(v) = mu - (mu - mu_min) exp(-rate v)``
        (default: Coulomb, ``mu_min = mu``).

    Returns
    -------
    CircularOrbit

    Raises
    ------
    ValueError
        For a bad argument (named), when ``m omega^2 a <= mu_min m g`` (the bearing never slides
        steadily), or at undamped resonance ``k = m omega^2`` (no steady state).
    """
    m, k, mu = _positive("m", m), _positive("k", k, True), _positive("mu", mu, True)
    omega, a = _positive("omega", omega), _positive("amplitude", amplitude)
    c, g = _positive("c", c, True), _positive("g", g)
    mu_lo = mu if mu_min is None else _positive("mu_min", mu_min, True)
    rate = _positive("rate", rate, True)
    if mu_lo > mu:
        raise ValueError(f"mu_min must not exceed mu, got mu_min = {mu_lo} > mu = {mu}")
    drive = m * omega**2 * a
    if drive <= mu_lo * m * g:
        raise ValueError(f"omega = {omega}, amplitude = {a}: m omega^2 a = {drive} N does not exceed the "
                         f"breakaway force mu m g = {mu_lo * m * g} N (no steady sliding)")  # fmt: skip
    det = k - m * omega**2
    quad_a = det**2 + (c * omega) ** 2
    if quad_a <= 1e-24 * (k**2 + (m * omega**2) ** 2):
        raise ValueError(f"omega = {omega} is the undamped resonance sqrt(k / m): no steady orbit")

    def mu_of(rho):
        return mu - (mu - mu_lo) * np.exp(-rate * omega * rho)

    def resid(rho):
        return (det * rho) ** 2 + (c * omega * rho + mu_of(rho) * m * g) ** 2 - drive**2

    if mu_lo == mu:
        # the quadratic quad_a rho^2 + 2 c w mu m g rho + (mu m g)^2 - drive^2 = 0, its positive root
        fm = mu * m * g
        qb = c * omega * fm
        rho = (-qb + np.sqrt(qb**2 - quad_a * (fm**2 - drive**2))) / quad_a
    else:
        rho = brentq(resid, 0.0, drive / np.sqrt(quad_a), xtol=1e-300, rtol=4 * np.finfo(float).eps)
    mu_v = float(mu_of(rho))
    tang = c * omega * rho + mu_v * m * g
    phase = float(np.arctan2(tang, det * rho))
    return CircularOrbit(radius=float(rho), phase=phase, speed=float(omega * rho), mu=mu_v,
                         friction_force=mu_v * m * g, bearing_force=float(np.hypot(k * rho, tang)),
                         omega=omega, amplitude=a)  # fmt: skip
