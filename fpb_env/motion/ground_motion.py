"""Ground motions: a uniformly sampled horizontal ground acceleration, optionally with its vertical
component.

Units: acceleration [m/s^2], velocity [m/s], displacement [m], time [s]. Other units appear only
at input/output with a suffix in the name (``pga_g``). Sign: positive in the bridge's +x
(longitudinal) direction; ground velocity and displacement are the time integrals of the
acceleration with the same sign, starting from rest (zero at t = 0).
The first sample is at t = 0; between samples the acceleration is linear (the paper's eq. 14b).
After the last sample the acceleration is zero.

The optional vertical component ``vertical`` [m/s^2] is positive UP, shares the horizontal's ``dt``
and length (a loader resamples or pads, and says so), and is carried by every transformation:
``scaled`` and ``scaled_to_pga`` scale both components by the same (horizontal) factor. A record
without it (``vertical=None``, every FEMA P695 record) is horizontal only, exactly as before.

Every transformation (:meth:`GroundMotion.scaled`, :meth:`GroundMotion.resample`, ...) returns a
new :class:`GroundMotion`; a record is never modified in place.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model import _validate as check
from ..model._validate import show as _show
from ..units import STANDARD_GRAVITY

VERTICAL_PGA_WARN_G = 3.0  # [g]: above it a vertical component is likely in the wrong unit


class SampledRecord:
    """What a :class:`GroundMotion` and a :class:`~fpb_env.motion.pairs.GroundMotionPair` share:
    ``n_samples`` samples at the interval ``dt`` [s] from t = 0, and an optional vertical
    component ``vertical`` [m/s^2, positive up] of the same length."""

    n_samples: int
    dt: float
    vertical: np.ndarray | None

    @property
    def time(self) -> np.ndarray:
        """Sample times [s]."""
        return np.arange(self.n_samples) * self.dt

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return (self.n_samples - 1) * self.dt

    @property
    def has_vertical(self) -> bool:
        """Whether the record carries a vertical component."""
        return self.vertical is not None

    @property
    def pga_v(self) -> float:
        """Peak vertical ground acceleration [m/s^2] (0 without a vertical component)."""
        return 0.0 if self.vertical is None else float(np.max(np.abs(self.vertical)))

    def sample_vertical(self, t: np.ndarray) -> np.ndarray:
        """Vertical acceleration at times ``t`` [s] [m/s^2] (zeros without a vertical component)."""
        t_arr = np.asarray(t, dtype=float)
        if self.vertical is None:
            return np.zeros_like(t_arr)
        return np.interp(t_arr, self.time, self.vertical, left=0.0, right=0.0)

    def _same_vertical(self, other: SampledRecord) -> bool:
        """Both without a vertical component, or both with identical vertical samples."""
        return (self.vertical is None and other.vertical is None) or (
            self.vertical is not None and other.vertical is not None
            and np.array_equal(self.vertical, other.vertical)
        )


@dataclass(frozen=True)
class GroundMotion(SampledRecord):
    """A ground acceleration history sampled at a constant interval.

    Parameters
    ----------
    acceleration : array_like
        Ground acceleration samples [m/s^2], first sample at t = 0.
    dt : float
        Sample interval [s].
    name : str
        A label (record name).
    metadata : dict, optional
        Anything else (event, station, source, ...). Copied, never modified.
    vertical : array_like, optional
        Vertical ground acceleration [m/s^2], positive up, sampled at the same ``dt`` with the
        same number of samples as ``acceleration`` (a length mismatch is refused, naming both
        lengths). A vertical PGA above 3 g warns (``UserWarning``): it is likely in the wrong
        unit. None: a horizontal record.
    """

    acceleration: np.ndarray
    dt: float
    name: str = ""
    metadata: dict[str, Any] | None = field(default=None, compare=False)
    vertical: np.ndarray | None = None

    def __post_init__(self) -> None:
        acc = _samples("acceleration", self.acceleration, self.name)
        if acc.size < 2:
            raise ValueError(f"acceleration needs at least 2 samples, got {acc.size}")
        vert, dt, meta = _checked_parts(acc.size, self.vertical, self.dt, self.metadata, self.name, "ground motion",
                                        f"the horizontal acceleration {acc.size}: the two components")  # fmt: skip
        acc.setflags(write=False)
        object.__setattr__(self, "acceleration", acc)
        object.__setattr__(self, "vertical", vert)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "metadata", meta)

    def __reduce__(self):
        """Pickle through the constructor, so that an unpickled record is validated and frozen
        again (the default would restore a writable array)."""
        vert = None if self.vertical is None else np.array(self.vertical)
        return (type(self), (np.array(self.acceleration), self.dt, self.name, dict(self.metadata or {}), vert))

    # --- basic properties -------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.acceleration.size)

    @property
    def pga(self) -> float:
        """Peak ground acceleration [m/s^2]."""
        return float(np.max(np.abs(self.acceleration)))

    @property
    def pga_g(self) -> float:
        """Peak ground acceleration [g]."""
        return self.pga / STANDARD_GRAVITY

    @property
    def pga_v_g(self) -> float:
        """Peak vertical ground acceleration [g] (0 without a vertical component)."""
        return self.pga_v / STANDARD_GRAVITY

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Acceleration at times ``t`` [s], linear between samples, zero outside the record."""
        t_arr = np.asarray(t, dtype=float)
        return np.interp(t_arr, self.time, self.acceleration, left=0.0, right=0.0)

    # --- equality -----------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        """Same name, same dt and identical samples of both components (metadata is not compared)."""
        if not isinstance(other, GroundMotion):
            return NotImplemented
        return (
            self.name == other.name
            and self.dt == other.dt
            and np.array_equal(self.acceleration, other.acceleration)
            and self._same_vertical(other)
        )

    def __hash__(self) -> int:
        if self.vertical is None:  # as before the vertical component existed
            return hash((self.name, self.dt, self.acceleration.tobytes()))
        return hash((self.name, self.dt, self.acceleration.tobytes(), self.vertical.tobytes()))

    # --- integrals and intensity measures -----------------------------------------------
    @property
    def velocity(self) -> np.ndarray:
        """Ground velocity at the sample times [m/s].

        Exact integral of the piecewise-linear acceleration (the trapezoid rule), starting from
        rest, with no baseline correction.
        """
        a = self.acceleration
        v = np.zeros_like(a)
        np.cumsum(0.5 * self.dt * (a[1:] + a[:-1]), out=v[1:])
        return v

    @property
    def displacement(self) -> np.ndarray:
        """Ground displacement at the sample times [m].

        Exact double integral of the piecewise-linear acceleration,
        ``d[i+1] = d[i] + v[i] dt + dt^2 (a[i]/3 + a[i+1]/6)``, starting from rest, with no
        baseline correction.
        """
        a, dt = self.acceleration, self.dt
        v = self.velocity
        d = np.zeros_like(a)
        np.cumsum(v[:-1] * dt + dt * dt * (a[:-1] / 3.0 + a[1:] / 6.0), out=d[1:])
        return d

    @property
    def pgv(self) -> float:
        """Peak ground velocity [m/s]: max ``|velocity|`` (no baseline correction)."""
        return float(np.max(np.abs(self.velocity)))

    @property
    def pgd(self) -> float:
        """Peak ground displacement [m]: max ``|displacement|`` (no baseline correction)."""
        return float(np.max(np.abs(self.displacement)))

    def _cumulative_arias(self) -> np.ndarray:
        """Cumulative Arias intensity at the sample times [m/s] (exact for linear segments)."""
        a = self.acceleration
        seg = (self.dt / 3.0) * (a[:-1] ** 2 + a[:-1] * a[1:] + a[1:] ** 2)
        cum = np.zeros_like(a)
        np.cumsum(seg, out=cum[1:])
        return cum * (np.pi / (2.0 * STANDARD_GRAVITY))

    @property
    def arias_intensity(self) -> float:
        """Arias intensity ``pi/(2 g) * integral of a(t)^2 dt`` [m/s].

        The integral is exact for the piecewise-linear acceleration.
        """
        return float(self._cumulative_arias()[-1])

    def significant_duration(self, lo: float = 0.05, hi: float = 0.95) -> float:
        """Significant duration [s]: time from ``lo`` to ``hi`` fractions of the Arias intensity.

        Parameters
        ----------
        lo, hi : float
            Fractions of the total Arias intensity [-], ``0 <= lo < hi <= 1``
            (default 5 %-95 %, the D5-95 duration).

        Returns
        -------
        float
            ``t(hi) - t(lo)`` [s], each time linearly interpolated on the Husid curve.
        """
        lo_f, hi_f = _real("lo", lo), _real("hi", hi)
        if not (0.0 <= lo_f < hi_f <= 1.0):
            raise ValueError(f"need 0 <= lo < hi <= 1, got lo={_show(lo)}, hi={_show(hi)}")
        cum = self._cumulative_arias()
        if cum[-1] <= 0.0:
            raise ValueError(f"ground motion {self.name!r} is all zeros: no significant duration")
        husid = cum / cum[-1]

        def crossing(level: float) -> float:
            i = int(np.searchsorted(husid, level, side="left"))
            if i == 0:
                return 0.0
            i = min(i, self.n_samples - 1)
            frac = (level - husid[i - 1]) / (husid[i] - husid[i - 1])
            return (i - 1 + frac) * self.dt

        return crossing(hi_f) - crossing(lo_f)

    # --- transformations (each returns a new GroundMotion) ------------------------------
    def _derived(self, acceleration: np.ndarray, dt: float, vertical: np.ndarray | None, /,
                 **metadata: Any) -> GroundMotion:  # fmt: skip
        return GroundMotion(acceleration, dt, self.name, {**(self.metadata or {}), **metadata}, vertical)

    def _vertical_map(self, fn) -> np.ndarray | None:
        """``fn(vertical)``, or None without a vertical component."""
        return None if self.vertical is None else fn(self.vertical)

    def scaled(self, factor: float) -> GroundMotion:
        """Amplitude of both components scaled by ``factor`` [-] (> 0); metadata ``scale_factor``
        accumulates."""
        f = _positive("factor", factor)
        total = float((self.metadata or {}).get("scale_factor", 1.0)) * f
        return self._derived(self.acceleration * f, self.dt, self._vertical_map(lambda v: v * f), scale_factor=total)

    def scaled_to_pga(self, pga_g: float) -> GroundMotion:
        """Amplitude scaled so that the peak ground acceleration is ``pga_g`` [g] (> 0).

        The horizontal PGA sets the factor; the vertical component is scaled by the same factor
        (its V/H ratio is kept)."""
        target = _positive("pga_g", pga_g) * STANDARD_GRAVITY
        if self.pga == 0.0:
            raise ValueError(f"ground motion {self.name!r} is all zeros: cannot scale it to a PGA")
        return self.scaled(target / self.pga)

    def resample(self, dt: float) -> GroundMotion:
        """Linear interpolation onto the step ``dt`` [s].

        Samples at 0, dt, 2 dt, ... up to the last one <= :attr:`duration` (the end time is kept
        when it is a multiple of ``dt``). No anti-alias filter is applied when down-sampling.
        """
        new_dt = _positive("dt", dt)
        from ..sim.limits import check_buffers

        check_buffers(self.duration / new_dt + 1.0, 3 * 8, dt=new_dt, duration=self.duration, what="resample(dt)")
        n = int(np.floor(self.duration / new_dt + 1e-9)) + 1
        if n < 2:
            raise ValueError(
                f"dt={_show(dt)} s is longer than the duration {_show(self.duration)} s of {self.name!r}"
            )
        t = np.arange(n) * new_dt
        acc = np.interp(t, self.time, self.acceleration)
        vert = self._vertical_map(lambda v: np.interp(t, self.time, v))
        return self._derived(acc, new_dt, vert, resampled_from_dt=self.dt)

    def with_tail(self, seconds: float) -> GroundMotion:
        """Zeros appended for ``seconds`` [s] (rounded up to whole steps) of free vibration."""
        s = _real("seconds", seconds)
        if not np.isfinite(s) or s < 0.0:
            raise ValueError(f"seconds must be finite and >= 0, got {_show(seconds)}")
        from ..sim.limits import check_buffers

        check_buffers(s / self.dt + self.n_samples, 8, dt=self.dt, duration=s, what="the free-vibration tail (seconds)")
        n = int(np.ceil(s / self.dt - 1e-9))
        acc = np.concatenate([self.acceleration, np.zeros(n)])
        vert = self._vertical_map(lambda v: np.concatenate([v, np.zeros(n)]))
        tail = float((self.metadata or {}).get("tail_s", 0.0)) + n * self.dt
        return self._derived(acc, self.dt, vert, tail_s=tail)

    def time_scaled(self, factor: float) -> GroundMotion:
        """Same samples applied at the step ``dt * factor`` [s] (factor > 0).

        ``factor = 0.5`` applies 0.02 s samples at 0.01 s (the paper's use of El Centro):
        the record is compressed in time, its frequencies doubled, its PGA unchanged.
        """
        f = _positive("factor", factor)
        total = float((self.metadata or {}).get("time_scale_factor", 1.0)) * f
        return self._derived(self.acceleration, self.dt * f, self.vertical, time_scale_factor=total)

    def truncated(self, t_end: float) -> GroundMotion:
        """The samples at times <= ``t_end`` [s] (needs ``t_end >= dt``; beyond the end: all)."""
        t = _real("t_end", t_end)
        if not np.isfinite(t) or t < self.dt * (1.0 - 1e-9):
            raise ValueError(
                f"t_end must be finite and >= dt={_show(self.dt)} s (2 samples), got {_show(t_end)}"
            )
        n = min(int(np.floor(t / self.dt + 1e-9)) + 1, self.n_samples)
        return self._derived(self.acceleration[:n], self.dt, self._vertical_map(lambda v: v[:n]))


def _checked_parts(n: int, vertical: Any, dt: Any, metadata: Any, record: str, kind: str,
                   horizontals: str) -> tuple[np.ndarray | None, float, dict[str, Any]]:  # fmt: skip
    """The validated ``vertical`` [m/s^2] (read-only, or None), ``dt`` [s] and ``metadata`` (a new
    dict) of the record ``record`` (a ``kind``: ``"ground motion"``) of ``n`` horizontal samples;
    ``horizontals`` (``"the horizontal acceleration {n}: the two components"``) names them in the
    length-mismatch message."""
    vert = None
    if vertical is not None:
        vert = _samples("vertical", vertical, record)
        if vert.size != n:
            raise ValueError(f"vertical of {kind} {record!r} has {vert.size} samples, {horizontals} must have the "
                             "same length (and dt)")  # fmt: skip
        pga_v_g = float(np.max(np.abs(vert))) / STANDARD_GRAVITY
        if pga_v_g > VERTICAL_PGA_WARN_G:  # stacklevel 4: the caller of the record's constructor
            warnings.warn(f"vertical PGA of {kind} {record!r} is {pga_v_g:.3g} g, above {VERTICAL_PGA_WARN_G:g} g: "
                          "is it in m/s^2?", UserWarning, stacklevel=4)  # fmt: skip
        vert.setflags(write=False)
    dt_f = check.positive("dt", dt)
    if not np.isfinite((n - 1) * dt_f):
        raise ValueError(f"dt = {check.show(dt)} s over {n} samples gives an infinite duration")
    if metadata is not None and not isinstance(metadata, Mapping):
        raise TypeError(f"metadata must be a mapping or None, got {_show(metadata)}")
    return vert, dt_f, dict(metadata) if metadata else {}


def _samples(name: str, values: Any, record: str) -> np.ndarray:
    """``values`` as a 1-D float array of finite numbers, refused by ``name`` otherwise."""
    try:
        raw = np.asarray(values)
        arr = None if raw.dtype.kind in "bcMmSUV" else np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric, got {_show(type(values))}") from exc
    if arr is None:  # bools, complex numbers, dates, strings: not accelerations
        raise TypeError(f"{name} must be real numbers [m/s^2], got an array of dtype {raw.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} of ground motion {record!r} has a non-finite value {_show(arr[i])} at sample {i}")
    return arr


def _real(name: str, value: Any) -> float:
    """``value`` as a float (NaN and inf allowed: the caller checks the range); a bool or a
    string is refused by name."""
    if not check.is_number(value):
        check.number(name, value)  # raises the named ArgumentTypeError
    return float(value)


def _positive(name: str, value: float) -> float:
    """``value`` as a float, or ValueError naming ``name`` if it is not finite and > 0."""
    return check.positive(name, value)
