"""Synthetic ground motions: harmonic, Clough-Penzien filtered noise, near-fault pulses.

Units: acceleration [m/s^2], time [s], circular frequencies [rad/s], damping ratios [-]; a PGA
target carries the suffix ``_g`` [g]. Sign: positive along the bridge's +x axis; the random
records are symmetric in sign. Every random generator takes a ``numpy.random.Generator``:
the same seed gives the same record.

Clough-Penzien model (Clough & Penzien, *Dynamics of Structures*, 1975): white noise ``w(t)``
through the Kanai-Tajimi ground filter (Kanai 1957; Tajimi 1960) and the high-pass second
filter that removes the unbounded low-frequency content of Kanai-Tajimi,

    H(s) = (2 zeta_g omega_g s + omega_g^2) / (s^2 + 2 zeta_g omega_g s + omega_g^2)
           * s^2 / (s^2 + 2 zeta_f omega_f s + omega_f^2),

discretised exactly for a piecewise-constant input (zero-order hold) and run as a recursive
filter, times a Jennings-Housner-Tsai (1968) / Amin-Ang (1968) envelope
``(t/t1)^2`` for t < t1, 1 for t1 <= t <= t2, ``exp(-c (t - t2))`` after t2.

Site presets (:data:`SITE_PRESETS`, omega_g [rad/s], zeta_g [-]) are the values commonly quoted
from Lin & Yong (1987), "Evolutionary Kanai-Tajimi earthquake models", J. Eng. Mech.
113(8):1119-1137: rock 8 pi, 0.6; deep cohesionless soil 5 pi, 0.6; soft soil 2.4 pi, 0.85.
"firm" uses the classic Kanai-Tajimi value omega_g = 15.6 rad/s (2.5 Hz), zeta_g = 0.6
(Tajimi 1960; Housner & Jennings 1964), i.e. 5 pi rounded. The second filter defaults to
omega_f = omega_g / 10, zeta_f = 0.6 (as in Der Kiureghian & Neuenhofer 1992, EESD 21:713-740).

Near-fault pulse: Mavroeidis & Papageorgiou (2003), BSSA 93(3):1099-1131, velocity pulse
``v(t) = A/2 [1 + cos(2 pi fp (t - t0) / gamma)] cos(2 pi fp (t - t0) + nu)`` for
``|t - t0| <= gamma / (2 fp)``; the acceleration is its exact derivative.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from scipy import signal

from ..model._validate import number, show
from ..model._validate import show as _show
from ..sim.limits import check_buffers  # a leaf module (stdlib only): no cycle
from ..units import STANDARD_GRAVITY
from .ground_motion import GroundMotion

__all__ = [
    "SITE_PRESETS",
    "default_motion",
    "harmonic",
    "jennings_envelope",
    "kanai_tajimi",
    "near_fault_pulse",
]

SITE_PRESETS: dict[str, dict[str, float]] = {
    "rock": {"omega_g": 8.0 * math.pi, "zeta_g": 0.6},
    "firm": {"omega_g": 15.6, "zeta_g": 0.6},
    "soft": {"omega_g": 2.4 * math.pi, "zeta_g": 0.85},
}
ZETA_F_DEFAULT = 0.6  # [-] second-filter damping
OMEGA_F_RATIO = 0.1  # [-] omega_f / omega_g


def _num(name: str, value: Any, *, positive: bool = True, allow_zero: bool = False) -> float:
    v = number(name, value)  # a bool or a string is refused by name
    if positive and (v < 0.0 or (v == 0.0 and not allow_zero)):
        need = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {need}, got {show(value)}")
    return v


SAMPLE_BYTES = 16 * 8  # [bytes] the generators' work arrays per sample (noise, filter, envelope basis)


def _n_samples(duration: float, dt: float, extra: float = 0.0, check: bool = True) -> int:
    """Samples of a record of ``duration`` at ``dt`` (refused past the memory budget, with
    ``extra`` warm-up samples counted, unless ``check`` is False: a caller that checks later,
    before it allocates)."""
    steps = duration / dt + 1e-9
    if check:
        check_buffers(steps + 1.0 + extra, SAMPLE_BYTES, dt=dt, duration=duration, what="the synthetic record")
    n = int(math.floor(steps)) + 1
    if n < 2:
        raise ValueError(f"duration={_show(duration)} s must be at least dt={_show(dt)} s")
    return n


def _pga(pga_g: Any) -> float:
    """The target PGA [m/s^2] of ``pga_g`` [g] (> 0, finite in m/s^2 too)."""
    target = _num("pga_g", pga_g) * STANDARD_GRAVITY
    if not math.isfinite(target):
        raise ValueError(f"pga_g must be finite in m/s^2, got {_show(pga_g)}")
    return target


def _check_rng(rng: Any) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), got {_show(rng)}"
        )
    return rng


def harmonic(
    amplitude: float, omega: float, duration: float, dt: float, name: str = "harmonic"
) -> GroundMotion:
    """Harmonic ground acceleration ``amplitude * sin(omega t)``.

    Parameters
    ----------
    amplitude : float
        U [m/s^2].
    omega : float
        Omega [rad/s], > 0.
    duration, dt : float
        Record length and step [s].
    """
    u = _num("amplitude", amplitude, positive=False)
    w = _num("omega", omega)
    dt_ = _num("dt", dt)
    n = _n_samples(_num("duration", duration), dt_)
    t = np.arange(n) * dt_
    meta = {"generator": "harmonic", "amplitude": u, "omega": w}
    return GroundMotion(u * np.sin(w * t), dt_, name, meta)


def jennings_envelope(t: np.ndarray, t1: float, t2: float, c: float) -> np.ndarray:
    """Jennings-type time envelope [-]: ``(t/t1)^2``, then 1, then ``exp(-c (t - t2))``."""
    t1, t2, c = (_num(k, v, allow_zero=True) for k, v in (("t1", t1), ("t2", t2), ("c", c)))
    t = np.asarray(t, dtype=float)
    rise = np.ones_like(t) if t1 == 0.0 else np.clip(t / t1, 0.0, 1.0) ** 2
    return np.where(t > t2, np.exp(-c * (t - t2)), rise)


def _default_envelope(duration: float) -> tuple[float, float, float]:
    """t1 = 10 %, t2 = 50 % of the duration, decay to 5 % at the end."""
    t1, t2 = 0.1 * duration, 0.5 * duration
    return t1, t2, math.log(20.0) / (duration - t2)


@functools.lru_cache(maxsize=32)
def _end_weights(n: int) -> tuple[np.ndarray, np.ndarray]:
    """End velocity ``dt (wv . a)`` [m/s] and end displacement ``dt^2 (wd . a)`` [m] of ``n``
    samples ``a`` as two dot products: the trapezoid velocity, then the exact integral of the
    piecewise-linear acceleration, as :class:`GroundMotion` computes them, summed in closed
    form; cached, read-only."""
    i = np.arange(n, dtype=float)
    wv = np.ones(n)
    wv[[0, -1]] = 0.5
    first = np.where(i <= n - 3, n - 2 - i, 0.0)  # a_j in sum_k v_k, j = 0 ... n - 3
    second = np.where((i >= 1) & (i <= n - 2), n - 1 - i, 0.0)  # a_{j+1} in it
    wd = 0.5 * (first + second) + np.where(i <= n - 2, 1.0 / 3.0, 0.0) + np.where(i >= 1, 1.0 / 6.0, 0.0)
    wv.flags.writeable = wd.flags.writeable = False
    return wv, wd


def _end_values(a: np.ndarray, dt: float) -> tuple[float, float]:
    """Velocity [m/s] and displacement [m] at the end of the record ``a`` (see ``_end_weights``)."""
    wv, wd = _end_weights(a.size)
    return dt * float(wv @ a), dt * dt * float(wd @ a)


@functools.lru_cache(maxsize=32)
def _envelope_basis(n: int, dt: float, t1: float, t2: float, c: float) -> tuple:
    """The envelope ``e``, the baseline basis ``(e, e t/T)`` and its end (velocity,
    displacement) matrix; cached (read-only arrays): an env draws a record at every reset."""
    t = np.arange(n) * dt
    env = jennings_envelope(t, t1, t2, c)
    basis = (env, env * t / t[-1])
    m = np.array([_end_values(b, dt) for b in basis]).T
    for x in (env, basis[1], m):
        x.flags.writeable = False
    return env, basis, m


@functools.lru_cache(maxsize=32)
def _ground_filter(wg: float, zg: float, wf: float, zf: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ZOH discretisation (numerator, denominator) of the Clough-Penzien filter; cached."""
    num = np.polymul([2.0 * zg * wg, wg * wg], [1.0, 0.0, 0.0])
    den = np.polymul([1.0, 2.0 * zg * wg, wg * wg], [1.0, 2.0 * zf * wf, wf * wf])
    bd, ad, _ = signal.cont2discrete((num, den), dt, method="zoh")
    bd, ad = np.ravel(bd), np.asarray(ad)
    if not (np.isfinite(bd).all() and np.isfinite(ad).all()):  # checked once per (cached) design
        raise ValueError("non-finite filter coefficients")
    bd.flags.writeable = ad.flags.writeable = False
    return bd, ad


def _baseline_correct(a: np.ndarray, basis: tuple, m: np.ndarray, dt: float) -> np.ndarray:
    """Subtract ``c1 e(t) + c2 e(t) t/T`` so that the end velocity and displacement are zero."""
    r0, r1 = _end_values(a, dt)
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]  # the 2 x 2 system m c = r by Cramer's rule
    c0 = (r0 * m[1, 1] - m[0, 1] * r1) / det
    c1 = (m[0, 0] * r1 - m[1, 0] * r0) / det
    return a - c0 * basis[0] - c1 * basis[1]


def kanai_tajimi(
    rng: np.random.Generator,
    pga_g: float = 0.4,
    duration: float = 20.0,
    dt: float = 0.01,
    site: str = "firm",
    omega_g: float | None = None,
    zeta_g: float | None = None,
    omega_f: float | None = None,
    zeta_f: float | None = None,
    envelope: tuple[float, float, float] | None = None,
    baseline_correction: bool = True,
    name: str | None = None,
) -> GroundMotion:
    """Clough-Penzien (filtered Kanai-Tajimi) random ground acceleration, scaled to a PGA.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the white noise.
    pga_g : float
        Target peak ground acceleration [g]; met exactly.
    duration, dt : float
        Record length and step [s].
    site : {"rock", "firm", "soft"}
        Preset for ``omega_g``, ``zeta_g`` (see :data:`SITE_PRESETS`).
    omega_g, zeta_g : float, optional
        Kanai-Tajimi ground frequency [rad/s] and damping [-]; override the preset.
    omega_f, zeta_f : float, optional
        High-pass filter frequency [rad/s] (default ``omega_g / 10``) and damping [-] (0.6).
    envelope : (t1, t2, c), optional
        Envelope rise end [s], plateau end [s], decay rate [1/s]; default (0.1 D, 0.5 D,
        ln 20 / (0.5 D)), decaying to 5 % at the end of the duration D.
    baseline_correction : bool
        Subtract a smooth envelope-shaped correction so that the ground velocity and
        displacement both end at zero (before the PGA scaling, which keeps them zero).
    name : str, optional
        Record name; default ``"clough_penzien_<site>"``.

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2] with the parameters in ``metadata``.
    """
    _check_rng(rng)
    target = _pga(pga_g)
    dt_ = _num("dt", dt)
    dur = _num("duration", duration)
    n = _n_samples(dur, dt_, check=False)  # checked with the warm-up below, before any allocation
    if not isinstance(baseline_correction, bool | np.bool_):
        raise TypeError(f"baseline_correction must be a bool, got {_show(baseline_correction)}")
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name must be a string or None, got {name!r}")
    if not isinstance(site, str) or site not in SITE_PRESETS:
        raise ValueError(f"site must be one of {sorted(SITE_PRESETS)}, got {site!r}")
    wg = _num("omega_g", SITE_PRESETS[site]["omega_g"] if omega_g is None else omega_g)
    zg = _num("zeta_g", SITE_PRESETS[site]["zeta_g"] if zeta_g is None else zeta_g)
    wf = _num("omega_f" if omega_f is not None else "omega_f (omega_g / 10)",
              OMEGA_F_RATIO * wg if omega_f is None else omega_f)  # fmt: skip
    zf = _num("zeta_f", ZETA_F_DEFAULT if zeta_f is None else zeta_f)
    for label, w in (("omega_g", wg), ("omega_f", wf)):
        if w * dt_ > math.pi:  # above the Nyquist frequency of the record: not representable
            raise ValueError(f"{label} = {w!r} rad/s is above the Nyquist frequency pi/dt = {math.pi / dt_!r} "
                             f"rad/s of dt = {dt_!r} s")  # fmt: skip
    for label, z in (("zeta_g", zg), ("zeta_f", zf)):
        if z > 100.0:  # the filter is then a pure lag: overdamped beyond any site model
            raise ValueError(f"{label} must be at most 100, got {z!r}")
    if envelope is None:
        t1, t2, c = _default_envelope(n * dt_ - dt_)
    else:
        try:
            t1, t2, c = (float(x) for x in envelope)
        except (TypeError, ValueError):
            raise ValueError(f"envelope must be (t1, t2, c), got {envelope!r}") from None
        _num("envelope t1", t1, allow_zero=True)
        _num("envelope t2", t2, allow_zero=True)
        _num("envelope c", c, allow_zero=True)
        if t2 < t1:
            raise ValueError(f"envelope needs t1 <= t2, got t1={t1!r}, t2={t2!r}")

    try:
        bd, ad = _ground_filter(wg, zg, wf, zf, dt_)
    except (np.linalg.LinAlgError, ValueError, OverflowError):
        raise ValueError(f"the Clough-Penzien filter of omega_g = {wg!r}, zeta_g = {zg!r}, omega_f = {wf!r}, "
                         f"zeta_f = {zf!r} at dt = {dt_!r} s cannot be discretised (non-finite coefficients)") from None
    # warm-up so the filter output is stationary when the record starts
    warm = 5.0 / min(zg * wg, zf * wf) / dt_
    if not warm < 1e12:  # a vanishing filter damping, or a vanishing dt: the warm-up never ends
        raise ValueError(f"the filters' warm-up of 5 / min(zeta_g * omega_g, zeta_f * omega_f) = "
                         f"{5.0 / min(zg * wg, zf * wf)!r} s is {warm:.3g} steps of dt = {dt_!r} s: zeta_g * omega_g "
                         f"= {zg * wg!r} and zeta_f * omega_f = {zf * wf!r} [1/s] are too small, or dt is")  # fmt: skip
    try:
        _n_samples(dur, dt_, extra=warm)
    except ValueError as exc:  # name the parameters that make the warm-up long
        raise ValueError(f"the filters' warm-up of 5 / min(zeta_g * omega_g, zeta_f * omega_f) = {warm * dt_:.4g} s "
                         f"(omega_g = {wg!r}, zeta_g = {zg!r}, omega_f = {wf!r}, zeta_f = {zf!r}) is too long: "
                         f"{exc}") from None  # fmt: skip
    n_warm = int(math.ceil(warm))
    w = rng.standard_normal(n_warm + n)
    y = signal.lfilter(bd, ad, w)[n_warm:]
    env, basis, m = _envelope_basis(n, dt_, t1, t2, c)
    a = env * y
    if baseline_correction:
        a = _baseline_correct(a, basis, m, dt_)
    a *= target / np.max(np.abs(a))
    meta = {
        "generator": "clough_penzien",
        "site": site,
        "omega_g": wg,
        "zeta_g": zg,
        "omega_f": wf,
        "zeta_f": zf,
        "envelope": (t1, t2, c),
        "baseline_correction": bool(baseline_correction),
        "target_pga_g": float(pga_g),
    }
    return GroundMotion(a, dt_, name or f"clough_penzien_{site}", meta)


def near_fault_pulse(
    rng: np.random.Generator | None,
    pga_g: float,
    period: float,
    gamma: float = 2.0,
    nu: float = 0.0,
    t_peak: float | None = None,
    duration: float = 20.0,
    dt: float = 0.01,
    noise_ratio: float = 0.0,
    site: str = "firm",
    name: str | None = None,
) -> GroundMotion:
    """Mavroeidis-Papageorgiou (2003) velocity pulse, optionally on Clough-Penzien noise.

    Parameters
    ----------
    rng : numpy.random.Generator or None
        Noise source; may be None when ``noise_ratio == 0``.
    pga_g : float
        Peak ground acceleration of the result [g]; met exactly.
    period : float
        Pulse period ``Tp = 1 / fp`` [s].
    gamma : float
        Oscillatory character (number of half cycles scale) [-], > 1.
    nu : float
        Phase angle [rad].
    t_peak : float, optional
        Time of the envelope peak ``t0`` [s]; default ``max(gamma Tp / 2, duration / 4)``.
        The whole pulse must fit in the record.
    duration, dt : float
        Record length and step [s].
    noise_ratio : float
        PGA of the added Clough-Penzien noise relative to that of the pulse [-] (0 = none).
    site : str
        Site preset of the noise (see :func:`kanai_tajimi`).
    name : str, optional
        Record name; default ``"mp_pulse_T<period>"``.

    Returns
    -------
    GroundMotion
        Acceleration [m/s^2]; ``metadata`` has the pulse parameters.
    """
    target = _pga(pga_g)
    tp = _num("period", period)
    g = _num("gamma", gamma)
    if g <= 1.0:
        raise ValueError(f"gamma must be > 1, got {_show(gamma)}")
    phase = _num("nu", nu, positive=False)
    dt_ = _num("dt", dt)
    dur = _num("duration", duration)
    n = _n_samples(dur, dt_)
    ratio = _num("noise_ratio", noise_ratio, allow_zero=True)
    half = 0.5 * g * tp
    t0 = max(half, 0.25 * dur) if t_peak is None else _num("t_peak", t_peak, allow_zero=True)
    if t0 - half < -1e-9 or t0 + half > (n - 1) * dt_ + 1e-9:
        raise ValueError(
            f"the pulse [t_peak - gamma*period/2, t_peak + gamma*period/2] = "
            f"[{t0 - half:.3f}, {t0 + half:.3f}] s must lie within the record [0, {dur}] s"
        )
    t = np.arange(n) * dt_
    tau = t - t0
    fp = 1.0 / tp
    arg_env = 2.0 * math.pi * fp * tau / g
    arg = 2.0 * math.pi * fp * tau + phase
    pulse = -(math.pi * fp / g) * (
        np.sin(arg_env) * np.cos(arg) + g * np.sin(arg) * (1.0 + np.cos(arg_env))
    )
    pulse[np.abs(tau) > half] = 0.0
    pulse /= np.max(np.abs(pulse))
    if ratio > 0.0:
        if rng is None:
            raise ValueError("rng must be a numpy.random.Generator when noise_ratio > 0")
        noise = kanai_tajimi(rng, 1.0, (n - 1) * dt_, dt_, site=site).acceleration
        pulse = pulse + ratio * noise / np.max(np.abs(noise))
    a = pulse * (target / np.max(np.abs(pulse)))
    meta = {
        "generator": "mavroeidis_papageorgiou",
        "period": tp,
        "gamma": g,
        "nu": phase,
        "t_peak": t0,
        "noise_ratio": ratio,
        "site": site if ratio > 0.0 else None,
        "target_pga_g": float(pga_g),
    }
    return GroundMotion(a, dt_, name or f"mp_pulse_T{tp:g}", meta)


def default_motion(seed: int = 0) -> GroundMotion:
    """The built-in default excitation: firm-site Clough-Penzien, 0.4 g, 20 s, dt 0.01 s."""
    rng = np.random.default_rng(seed)
    return kanai_tajimi(rng, 0.4, 20.0, 0.01, site="firm", name=f"default_cp_firm_seed{seed}")
