"""Structured causal laws for the causal ceiling: a level from a running measure or the state,
and a release after the strong shaking.

One law, :class:`StructuredLaw` (:class:`DeviceLaw` drives the abutment device,
:class:`FrictionLaw` the bearing friction), vectorised over the rows as the classical laws of
:mod:`agents.semi_active`:

    s = clip(level_ref (x / x_ref)^exponent, level_min, level_max)   while shaking
    s = release                                                    once the shaking is over

with ``x`` one of :data:`SIGNALS`:

* running measures (ratchets: ``x`` never decreases) -- ``ground_acc_peak`` (the running peak
  ``|ag|`` [g], :class:`agents.adaptive.IntensityRatchet`'s), ``pier_shear_peak`` (the observed
  running peak pier shear / (0.1 W_ref) [-]), ``deck_disp_peak`` (observed running peak deck
  displacement [m]), ``arias`` (the running integral of ag^2 dt [m^2/s^3], the Arias intensity
  without its pi / 2g), ``pier_ductility_peak`` (the observed running peak displacement
  ductility of the yielding piers [-], the ``peak_pier_ductility`` entry of a bridge with pier
  hinges);
* the state (state-feedback levels) -- ``deck_disp`` (the deck-end displacement ``|u|`` [m]) and
  ``deck_vel`` (the deck-end velocity ``|v|`` [m/s]) now.

:class:`PairLaw` runs a device law and a friction law together on an env with both channels
(``control="both"``).

``exponent = 0`` is the constant ``level_ref``. The shaking is over when ``|ag|`` has stayed
below ``quiet_frac`` times its running peak for ``quiet`` seconds (it restarts if strong shaking
returns); ``release=None`` never releases. So ``FrictionLaw(level_ref=1, exponent=0,
release=0)`` holds high friction through the strong shaking and lowers it afterwards, to let the
pendulum re-centre the deck.

Units: as each signal; ``quiet`` [s]; levels [-].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fpb_env.analysis.metrics import W_REFERENCE
from fpb_env.model import _validate as check
from fpb_env.units import STANDARD_GRAVITY

from ..base import Controller

SIGNALS = ("ground_acc_peak", "pier_shear_peak", "deck_disp_peak", "arias", "deck_disp", "deck_vel",
           "pier_ductility_peak")
_ENTRY = {"ground_acc_peak": "ground_acc", "pier_shear_peak": "peak_pier_shear", "deck_disp_peak": "peak_deck_disp",
          "arias": "ground_acc", "deck_disp": "deck_disp", "deck_vel": "deck_vel",
          "pier_ductility_peak": "peak_pier_ductility"}  # fmt: skip


class StructuredLaw(Controller):
    """A level from a running measure or the state, released after the strong shaking (module doc).

    Parameters
    ----------
    env : gymnasium.Env
        The env (its observation layout and ``control_dt``).
    signal : str
        One of :data:`SIGNALS`.
    level_ref : float
        Level [-] at ``x = x_ref``, in [0, 1].
    exponent : float
        Power of ``x / x_ref`` [-], >= 0 (0: the constant ``level_ref``).
    x_ref : float
        Reference value of the signal (its units), > 0.
    level_max : float
        Highest level while shaking [-], in [0, 1].
    level_min : float
        Lowest level while shaking [-], in [0, level_max] (a floor under the ratchet).
    release : float or None
        Level [-] once the shaking is over; None: never released.
    quiet : float
        Seconds of quiet that end the shaking [s], > 0.
    quiet_frac : float
        Quiet means ``|ag| < quiet_frac`` x its running peak [-], in (0, 1].
    control_dt : float, optional
        The control step [s]; default the env's.
    """

    state_fields = {"x": 0.0, "a_max": 0.0, "quiet_t": 0.0}

    def __init__(self, env: Any = None, signal: str = "ground_acc_peak", level_ref: float = 0.1,
                 exponent: float = 0.0, x_ref: float = 0.3, level_max: float = 1.0,
                 release: float | None = None, quiet: float = 3.0, quiet_frac: float = 0.1,
                 control_dt: float | None = None, level_min: float = 0.0, **layout: Any) -> None:  # fmt: skip
        if signal not in SIGNALS:
            raise ValueError(f"signal must be one of {SIGNALS}, got {signal!r}")
        self.params = {"signal": signal, "level_ref": check.number("level_ref", level_ref, low=0.0, high=1.0),
                       "exponent": check.number("exponent", exponent, low=0.0),
                       "x_ref": check.positive("x_ref", x_ref),
                       "level_max": check.number("level_max", level_max, low=0.0, high=1.0),
                       "release": None if release is None else check.number("release", release, low=0.0, high=1.0),
                       "quiet": check.positive("quiet", quiet),
                       "quiet_frac": check.number("quiet_frac", quiet_frac, low=0.0, high=1.0, low_open=True)}
        if level_min:  # only a set floor is a parameter (the existing laws' params stay as they were)
            self.params["level_min"] = check.number("level_min", level_min, low=0.0, high=self.params["level_max"])
        self.requires = tuple(dict.fromkeys(("ground_acc", _ENTRY[signal])))
        super().__init__(env, **layout)
        if control_dt is None:
            if env is None:
                raise TypeError("pass env or control_dt")
            control_dt = env.unwrapped.control_dt
        self.control_dt = check.positive("control_dt", control_dt)

    def _signal(self, obs: np.ndarray, ag: np.ndarray) -> np.ndarray:
        sig = self.params["signal"]
        x = self._state["x"]
        if sig == "ground_acc_peak":
            np.maximum(x, np.abs(ag) / STANDARD_GRAVITY, out=x)
        elif sig == "arias":
            x += ag * ag * self.control_dt
        elif sig == "pier_ductility_peak":  # the entry's own value: the ductility [-], not metres
            x[:] = obs[:, self._col["peak_pier_ductility"]]
        elif sig == "pier_shear_peak":
            x[:] = self.value(obs, "peak_pier_shear") / (0.1 * W_REFERENCE)
        else:  # the observed running peak, or the state now
            x[:] = np.abs(self.value(obs, _ENTRY[sig]))
        return x

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        p = self.params
        ag = self.value(obs, "ground_acc")
        x = self._signal(obs, ag)
        if p["exponent"] == 0.0:
            s = np.full(x.shape, p["level_ref"])
        else:
            s = p["level_ref"] * (x / p["x_ref"]) ** p["exponent"]
        s = np.minimum(np.maximum(s, p.get("level_min", 0.0)), p["level_max"])
        if p["release"] is not None:
            st = self._state
            np.maximum(st["a_max"], np.abs(ag), out=st["a_max"])
            strong = np.abs(ag) >= p["quiet_frac"] * st["a_max"]
            st["quiet_t"][:] = np.where(strong, 0.0, st["quiet_t"] + self.control_dt)
            s = np.where(st["quiet_t"] >= p["quiet"], p["release"], s)
        return {self.drives[0]: s}


class DeviceLaw(StructuredLaw):
    """:class:`StructuredLaw` on the abutment device."""

    drives = ("device",)


class FrictionLaw(StructuredLaw):
    """:class:`StructuredLaw` on the bearing friction (one level for every bearing)."""

    drives = ("friction",)


class PairLaw(Controller):
    """A device law and a friction law together, on an env with ``control="both"``.

    Parameters
    ----------
    env : gymnasium.Env
        The env (both channels).
    device, friction : Candidate
        The two laws (``agents.headroom.grids.Candidate``: ``factory(env, **params)``), each
        driving its own channel only (e.g. ``ConstantLevel`` and ``FrictionLaw``).

    Each law keeps its own per-row state; the action is the device law's, with the friction
    entries taken from the friction law's.
    """

    drives = ("device", "friction")

    def __init__(self, env: Any = None, device: Any = None, friction: Any = None, **layout: Any) -> None:
        if device is None or friction is None:
            raise TypeError(f"PairLaw needs a device and a friction law, got device={device!r}, friction={friction!r}")
        super().__init__(env, **layout)
        self.laws = (device.factory(env, **device.params), friction.factory(env, **friction.params))
        for law, ch in zip(self.laws, ("device", "friction"), strict=True):
            if tuple(law.drives) != (ch,):
                raise ValueError(f"PairLaw's {ch} law must drive the {ch!r} channel only, got {law!r}")
        self.params = {"device": device.label, "friction": friction.label}

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:  # fmt: skip
        """The device law's action with the friction law's friction entries (SB3 ``predict``)."""
        a, _ = self.laws[0].predict(observation, state, episode_start, deterministic)
        b, _ = self.laws[1].predict(observation, state, episode_start, deterministic)
        s = self._slices["friction"]
        a = a.copy()
        a[..., s] = b[..., s]
        return a, None

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Reset both laws' state (all rows, or those where ``mask`` is True)."""
        for law in self.laws:
            law.reset(mask)
