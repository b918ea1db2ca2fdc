"""Ground motion pairs: two horizontal components (and an optional vertical one) of one recording,
applied to the bridge at an incidence angle.

Units as in :mod:`fpb_env.motion.ground_motion`: accelerations [m/s^2], dt [s], angles [deg]. The
vertical is positive UP. The components ``h1`` and ``h2`` are as recorded (e.g. the FEMA P695
``a`` and ``b``, or a station's ``000`` and ``090``), sampled at one ``dt`` with one length
(a pair of files that disagree is refused by name, or resampled / padded with a warning that
says so: :meth:`GroundMotionPair.from_motions`).

Incidence angle theta: the angle from the bridge's longitudinal axis x to the component h1,
counter-clockwise seen from above, with h2 taken 90 deg counter-clockwise from h1 (y = transverse,
x, y and up right-handed). The ground acceleration along the bridge's axes is then the rotation

    ag_x = h1 cos(theta) - h2 sin(theta),    ag_y = h1 sin(theta) + h2 cos(theta),

so the vector norm ``sqrt(ag_x^2 + ag_y^2)`` at every sample is that of ``(h1, h2)`` for every
theta; theta = 0 gives (h1, h2) and 90 deg gives (-h2, h1), exactly (the quarter turns are
exact, not through ``cos(pi/2) = 6e-17``). A recording whose h2 lies 90 deg *clockwise* from h1
(sensor azimuths such as 233 and 323 deg: azimuths grow clockwise) has ``metadata
["azimuths_deg"]`` saying so where the loader knows them; for it a sweep over theta runs the
other way round, and the set of results of a full sweep is the same.

Every transformation returns a new pair; a pair is never modified in place. Intensity measures
(:meth:`GroundMotionPair.rotd50`, :meth:`~GroundMotionPair.geomean_sa`) are in
:mod:`fpb_env.motion.rotd`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model import _validate as check
from ..units import STANDARD_GRAVITY
from . import rotd as _rotd
from ._component_codes import component_code
from .ground_motion import GroundMotion, SampledRecord, _checked_parts, _samples

__all__ = ["GroundMotionPair"]

_DT_RTOL = 1e-9  # [-]: dt values equal to this relative tolerance are the same dt
_NAMES = ("h1", "h2")


def _component(name: str, values: Any, record: str) -> np.ndarray:
    """A horizontal component as a read-only 1-D float array; a missing one refused by name."""
    if values is None:
        raise ValueError(f"{name} of ground motion pair {record!r} is missing (None): a pair needs both horizontal "
                         "components")  # fmt: skip
    if isinstance(values, GroundMotion):
        raise TypeError(f"{name} is a GroundMotion: build the pair with GroundMotionPair.from_motions(a, b)")
    arr = _samples(name, values, record)
    if arr.size == 0:
        raise ValueError(f"{name} of ground motion pair {record!r} is empty (0 samples): a pair needs both "
                         "horizontal components")  # fmt: skip
    return arr


@dataclass(frozen=True)
class GroundMotionPair(SampledRecord):
    """Two horizontal ground acceleration components sampled at one interval.

    Parameters
    ----------
    h1, h2 : array_like
        The horizontal components as recorded [m/s^2], first sample at t = 0, same length (at
        least 2 samples). None or an empty array is refused by name, as is a non-finite sample.
    dt : float
        Sample interval [s].
    name : str
        A label (the recording's name).
    metadata : dict, optional
        Anything else (event, station, component names ``components``, sensor azimuths
        ``azimuths_deg``, ...). Copied, never modified; not compared.
    vertical : array_like, optional
        Vertical ground acceleration [m/s^2], positive up, same dt and length. A PGA above 3 g
        warns (likely the wrong unit).
    """

    h1: np.ndarray
    h2: np.ndarray
    dt: float
    name: str = ""
    metadata: dict[str, Any] | None = field(default=None, compare=False)
    vertical: np.ndarray | None = None

    def __post_init__(self) -> None:
        name = str(self.name)
        h1, h2 = _component("h1", self.h1, name), _component("h2", self.h2, name)
        if h1.size != h2.size:
            raise ValueError(f"h2 of ground motion pair {name!r} has {h2.size} samples, h1 {h1.size}: the two "
                             "components must have the same length (GroundMotionPair.from_motions(..., pad=True) "
                             "pads the shorter with zeros)")  # fmt: skip
        if h1.size < 2:
            raise ValueError(f"h1 and h2 need at least 2 samples, got {h1.size}")
        vert, dt, meta = _checked_parts(h1.size, self.vertical, self.dt, self.metadata, name, "ground motion pair",
                                        f"the horizontals {h1.size}: the components")  # fmt: skip
        for arr in (h1, h2):
            arr.setflags(write=False)
        for key, value in (("h1", h1), ("h2", h2), ("vertical", vert), ("dt", dt), ("name", name), ("metadata", meta)):
            object.__setattr__(self, key, value)

    def __reduce__(self):
        """Pickle through the constructor (validated and read-only again when unpickled)."""
        vert = None if self.vertical is None else np.array(self.vertical)
        return (type(self), (np.array(self.h1), np.array(self.h2), self.dt, self.name, dict(self.metadata or {}), vert))

    def __eq__(self, other: object) -> bool:
        """Same name, dt and identical samples of every component (metadata is not compared)."""
        if not isinstance(other, GroundMotionPair):
            return NotImplemented
        return (self.name == other.name and self.dt == other.dt and np.array_equal(self.h1, other.h1)
                and np.array_equal(self.h2, other.h2) and self._same_vertical(other))  # fmt: skip

    def __hash__(self) -> int:
        vert = b"" if self.vertical is None else self.vertical.tobytes()
        return hash((self.name, self.dt, self.h1.tobytes(), self.h2.tobytes(), self.vertical is None, vert))

    # --- construction -----------------------------------------------------------------------
    @classmethod
    def from_motions(cls, a: GroundMotion, b: GroundMotion, vertical: GroundMotion | np.ndarray | None = None, *,
                     resample: bool = False, pad: bool = False, name: str | None = None) -> GroundMotionPair:
        """A pair from two 1-D records (and an optional vertical).

        Parameters
        ----------
        a, b : GroundMotion
            The components h1 and h2 [m/s^2]; None is refused by name.
        vertical : GroundMotion or array_like, optional
            The vertical [m/s^2, positive up]; by default ``a.vertical`` (else ``b.vertical``;
            both present and different is refused).
        resample : bool
            A component at another dt than ``a``: refused (False), or resampled linearly onto
            ``a.dt`` with a ``UserWarning`` (True; ``metadata["resampled_from_dt"]``).
        pad : bool
            Components of different lengths: refused (False), or the shorter padded with zeros at
            its end with a ``UserWarning`` (True; ``metadata["padded_samples"]``).
        name : str, optional
            The pair's name; by default the common start of the two names (else ``"a+b"``).

        Returns
        -------
        GroundMotionPair
            ``metadata``: a's, plus ``components`` (the two names).
        """
        for key, gm in (("a", a), ("b", b)):
            if gm is None:
                raise ValueError(f"{key} (horizontal component {'h1' if key == 'a' else 'h2'}) is missing (None): a "
                                 "pair needs both horizontal components")  # fmt: skip
            if not isinstance(gm, GroundMotion):
                raise TypeError(f"{key} must be a GroundMotion, got {type(gm).__name__}")
        check.boolean("resample", resample)
        check.boolean("pad", pad)
        if vertical is None:
            va, vb = a.vertical, b.vertical
            if va is not None and vb is not None and not np.array_equal(va, vb):
                raise ValueError(f"a ({a.name!r}) and b ({b.name!r}) carry different vertical components: give "
                                 "vertical= explicitly")  # fmt: skip
            vertical = va if va is not None else vb
        if vertical is not None and not isinstance(vertical, GroundMotion):
            vertical = GroundMotion(_samples("vertical", vertical, a.name), a.dt, "vertical")
        meta = {**(a.metadata or {}), "components": (a.name, b.name)}
        parts = {"h1": a, "h2": b} | ({} if vertical is None else {"vertical": vertical})
        for key, gm in list(parts.items())[1:]:
            if abs(gm.dt - a.dt) > _DT_RTOL * a.dt:
                if not resample:
                    raise ValueError(f"dt of {key} ({gm.name!r}) is {gm.dt:g} s, of h1 ({a.name!r}) {a.dt:g} s: the "
                                     "components must have the same dt (or pass resample=True)")  # fmt: skip
                warnings.warn(f"component {key} ({gm.name!r}, dt {gm.dt:g} s) is resampled linearly onto h1's dt "
                              f"{a.dt:g} s", UserWarning, stacklevel=2)  # fmt: skip
                meta.setdefault("resampled_from_dt", {})[key] = gm.dt
                parts[key] = gm.resample(a.dt)
        arrays = {k: gm.acceleration for k, gm in parts.items()}
        n = max(x.size for x in arrays.values())
        if any(x.size != n for x in arrays.values()):
            sizes = ", ".join(f"{k} {x.size}" for k, x in arrays.items())
            if not pad:
                raise ValueError(f"the components of {a.name!r} and {b.name!r} differ in length ({sizes} samples): "
                                 "they must have the same length (or pass pad=True)")  # fmt: skip
            warnings.warn(f"the components of {a.name!r} and {b.name!r} differ in length ({sizes} samples): the "
                          f"shorter is padded with zeros to {n}", UserWarning, stacklevel=2)  # fmt: skip
            meta["padded_samples"] = {k: n - x.size for k, x in arrays.items()}
            arrays = {k: np.pad(x, (0, n - x.size)) for k, x in arrays.items()}
        label = name if name is not None else _common_name(a.name, b.name)
        return cls(arrays["h1"], arrays["h2"], a.dt, label, meta, arrays.get("vertical"))

    @classmethod
    def unidirectional(cls, gm: GroundMotion) -> GroundMotionPair:
        """``gm`` as h1 with h2 = 0 (a 1-D record on the 2-D bridge); name, metadata, vertical kept,
        ``component(0)`` named as ``gm``."""
        if not isinstance(gm, GroundMotion):
            raise TypeError(f"gm must be a GroundMotion, got {type(gm).__name__}")
        meta = {**(gm.metadata or {}), "components": (gm.name, f"{gm.name}_h2")}
        return cls(gm.acceleration, np.zeros(gm.n_samples), gm.dt, gm.name, meta, gm.vertical)

    # --- basic properties -------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.h1.size)

    @property
    def pga(self) -> float:
        """The larger of the two components' peak accelerations [m/s^2]."""
        return float(max(np.max(np.abs(self.h1)), np.max(np.abs(self.h2))))

    @property
    def pga_g(self) -> float:
        """:attr:`pga` [g]."""
        return self.pga / STANDARD_GRAVITY

    @property
    def pga_rotd50(self) -> float:
        """RotD50 of the peak ground acceleration (the median over rotation angles) [m/s^2]."""
        return float(self.rotd50([0.0])[0])

    # --- the record along the bridge's axes ---------------------------------------------------
    def components(self, incidence_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The ground acceleration along the bridge's x and y axes at incidence ``incidence_deg``.

        Parameters
        ----------
        incidence_deg : float
            Angle theta from x to h1, counter-clockwise seen from above [deg]; finite (refused by
            name otherwise).

        Returns
        -------
        (ag_x, ag_y) : tuple of numpy.ndarray
            [m/s^2], new arrays: ``h1 cos(theta) - h2 sin(theta)``, ``h1 sin(theta) + h2 cos(theta)``.
        """
        theta = _angle(incidence_deg)
        quarter, rest = divmod(theta, 90.0)
        h1, h2 = self.h1, self.h2
        if rest == 0.0:  # exact quarter turns
            return [(h1.copy(), h2.copy()), (-h2, h1.copy()), (-h1, -h2), (h2.copy(), -h1)][int(quarter) % 4]
        c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
        return h1 * c - h2 * s, h1 * s + h2 * c

    def sample(self, t: np.ndarray, incidence_deg: float = 0.0) -> np.ndarray:
        """(ag_x, ag_y) at times ``t`` [s], shape (len(t), 2) [m/s^2]: linear between samples, zero
        outside the record."""
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        ax, ay = self.components(incidence_deg)
        return np.stack([np.interp(t_arr, self.time, c, left=0.0, right=0.0) for c in (ax, ay)], axis=-1)

    def component(self, i: int | str) -> GroundMotion:
        """The 1-D record of one horizontal component (0 or ``"h1"``, 1 or ``"h2"``), with the
        vertical; named after ``metadata["components"]`` when known, else ``"<name>_h1"``."""
        if isinstance(i, str) and i in _NAMES:
            k = _NAMES.index(i)
        elif check.is_number(i) and i in (0, 1):
            k = int(i)
        else:
            raise ValueError(f"component must be 0, 1, 'h1' or 'h2', got {check.show(i)}")
        names = (self.metadata or {}).get("components") or (f"{self.name}_h1", f"{self.name}_h2")
        meta = {**(self.metadata or {}), "pair": self.name, "pair_component": _NAMES[k]}
        return GroundMotion((self.h1, self.h2)[k], self.dt, str(names[k]), meta, self.vertical)

    # --- transformations (each returns a new pair) --------------------------------------------
    def _map(self, fn: Callable[[GroundMotion], GroundMotion]) -> GroundMotionPair:
        """``fn`` applied to both components (the vertical travels with h1)."""
        g1 = fn(GroundMotion(self.h1, self.dt, self.name, self.metadata, self.vertical))
        g2 = fn(GroundMotion(self.h2, self.dt, self.name))
        return GroundMotionPair(g1.acceleration, g2.acceleration, g1.dt, self.name, g1.metadata, g1.vertical)

    def scaled(self, factor: float) -> GroundMotionPair:
        """Every component scaled by ``factor`` [-] (> 0); ``metadata["scale_factor"]`` accumulates."""
        return self._map(lambda g: g.scaled(factor))

    def truncated(self, t_end: float) -> GroundMotionPair:
        """The samples at times <= ``t_end`` [s] (as :meth:`GroundMotion.truncated`)."""
        return self._map(lambda g: g.truncated(t_end))

    def resample(self, dt: float) -> GroundMotionPair:
        """Linear interpolation onto the step ``dt`` [s] (as :meth:`GroundMotion.resample`)."""
        return self._map(lambda g: g.resample(dt))

    def with_tail(self, seconds: float) -> GroundMotionPair:
        """Zeros appended for ``seconds`` [s] of free vibration (as :meth:`GroundMotion.with_tail`)."""
        return self._map(lambda g: g.with_tail(seconds))

    def time_scaled(self, factor: float) -> GroundMotionPair:
        """Same samples at the step ``dt * factor`` [s] (as :meth:`GroundMotion.time_scaled`)."""
        return self._map(lambda g: g.time_scaled(factor))

    # --- intensity measures and scaling ---------------------------------------------------------
    def rotd50(self, periods, damping: float = 0.05) -> np.ndarray:
        """RotD50 pseudo-acceleration spectrum (Boore 2010) [m/s^2] at ``periods`` [s] (>= 0)."""
        return _rotd.rotd(self.component(0), self.component(1), periods, damping, 50.0)

    def rotd100(self, periods, damping: float = 0.05) -> np.ndarray:
        """RotD100 (the largest over rotation angles) [m/s^2] at ``periods`` [s]."""
        return _rotd.rotd(self.component(0), self.component(1), periods, damping, 100.0)

    def geomean_sa(self, periods, damping: float = 0.05) -> np.ndarray:
        """Geometric mean ``sqrt(Sa_h1 Sa_h2)`` [m/s^2] at ``periods`` [s]."""
        return _rotd.geomean_spectrum(self.component(0), self.component(1), periods, damping)

    def rotd_spectrum(self, periods, damping: float = 0.05) -> _rotd.RotDSpectrum:
        """RotD0, RotD50, RotD100 and both component spectra (:class:`~fpb_env.motion.rotd.RotDSpectrum`)."""
        return _rotd.rotd_spectrum(self.component(0), self.component(1), periods, damping, self.name)

    def _scaled_to(self, measure: str, value: float, period: float, sa_g: float) -> GroundMotionPair:
        target = check.positive("sa_g", sa_g) * STANDARD_GRAVITY
        if value <= 0.0:
            raise ValueError(f"ground motion pair {self.name!r} has {measure} Sa({period:g} s) = 0: cannot scale it")
        out = self.scaled(target / value)
        meta = {**out.metadata, "scaled_to": {"measure": measure, "period_s": period, "sa_g": float(sa_g)}}
        return GroundMotionPair(out.h1, out.h2, out.dt, out.name, meta, out.vertical)

    def scaled_to_rotd50(self, period: float, sa_g: float, damping: float = 0.05) -> GroundMotionPair:
        """Both components scaled by one factor so that RotD50 Sa(``period``) [s] is ``sa_g`` [g]."""
        p = check.non_negative("period", period)
        return self._scaled_to("RotD50", float(self.rotd50([p], damping)[0]), p, sa_g)

    def scaled_to_geomean(self, period: float, sa_g: float, damping: float = 0.05) -> GroundMotionPair:
        """Both components scaled by one factor so that the geometric-mean Sa(``period``) [s] is
        ``sa_g`` [g]."""
        p = check.non_negative("period", period)
        return self._scaled_to("geometric-mean", float(self.geomean_sa([p], damping)[0]), p, sa_g)


def _angle(value: Any) -> float:
    """An incidence angle [deg]: a finite number, refused by name otherwise."""
    return check.number("incidence_deg", value)


def _common_name(a: str, b: str) -> str:
    """The recording both component names name (``st_000``, ``st_090`` -> ``st``: their component
    codes), else their common start without trailing separators, else ``"a+b"``."""
    ca, cb = component_code(a), component_code(b)
    if ca and cb and ca[:2] == cb[:2] and ca[2] != cb[2]:
        return ca[0]
    i = 0
    while i < min(len(a), len(b)) and a[i] == b[i]:
        i += 1
    stem = a[:i].rstrip("-_. ")
    return stem if stem else f"{a}+{b}"
