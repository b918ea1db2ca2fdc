"""Controllers of the bidirectional env (``fpb_env/FPBBridge2D-v0``): constant device levels, and
the classical 1-D laws applied in each direction.

The env's action is the two devices' levels ``(a_x, a_y)`` (and, with
``action="devices+friction"``, an isotropic friction multiplier); a level ``s`` in [0, 1] is the
action ``2 s - 1``, as in 1-D.

* :class:`ConstantLevels` -- passive devices: ``level`` in x and ``level_y`` (default ``level``) in y.
* :class:`PerDirection` -- a 1-D law of :mod:`agents.semi_active` / :mod:`agents.adaptive` run
  independently in each direction: the x device's law sees the x entries of the observation
  under their 1-D names (``deck_disp_x`` as ``deck_disp``, ``ground_acc_x`` as ``ground_acc``,
  ``bearing1_sliding_x`` as ``bearing1_sliding``, ...) and the y device's the y entries. The
  running peaks (``peak_pier_shear``, ...) are the resultants in both. No 1-D law is copied:
  each direction is an instance of the 1-D class on a renamed observation layout, so a law that
  needs an entry the 2-D observation lacks is refused by the 1-D class itself. Why per
  direction: the abutment device in each direction acts on that direction's deck-end motion
  (the slip-force devices are separate elements, unlike the bearings' coupled friction), so
  the 1-D laws' physics (dissipating the deck end's motion) holds component by component.
  :class:`agents.semi_active.ClippedOptimal` designs on the direction's own ``StructuralModel``
  (``model.x`` / ``model.y`` of the ``BiaxialModel``).
* :class:`ResultantRatchet` -- both devices at one level that ratchets up with the running peak
  of the **resultant** ground acceleration ``sqrt(ag_x^2 + ag_y^2)``: the intensity ratchet of
  :class:`agents.adaptive.IntensityRatchet` on the measure of the two components together (the
  bidirectional task's criterion is on resultant peaks, so its intensity is the resultant's).

Units: levels [-]; the 1-D laws' parameters in their units.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fpb_env.model import _validate as check
from fpb_env.units import STANDARD_GRAVITY

DIRECTIONS = ("x", "y")


def _levels_env(env: Any) -> tuple[tuple[str, ...], dict[str, float], int]:
    u = env.unwrapped
    return tuple(u.observation_labels), dict(u.observation_scales), int(u.action_space.shape[0])


class _Controller2D:
    """SB3 ``predict`` on batches of the 2-D observation: levels -> actions (subclasses)."""

    params: dict[str, Any]

    def __init__(self, env: Any) -> None:
        self.observation_labels, self.observation_scales, self.n_act = _levels_env(env)
        self.n_obs = len(self.observation_labels)
        self._a0 = np.array([env.unwrapped.core.maps.a0], dtype=np.float32)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Reset every row's state (or the rows of ``mask``)."""

    def _levels(self, obs: np.ndarray, starts: np.ndarray | None) -> np.ndarray:
        raise NotImplementedError

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:  # fmt: skip
        """Actions ``(n_act,)`` or ``(n, n_act)`` (float32) for one or a batch of observations."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = obs[None] if single else obs
        if obs.ndim != 2 or obs.shape[1] != self.n_obs:
            raise ValueError(f"observation must have shape ({self.n_obs},) or (n, {self.n_obs}), "
                             f"got {np.shape(observation)}")  # fmt: skip
        act = np.repeat(self._a0, obs.shape[0], axis=0)
        lev = np.clip(self._levels(obs, episode_start), 0.0, 1.0)  # (n, 2): the devices x, y
        act[:, :2] = 2.0 * lev - 1.0
        return (act[0] if single else act), None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.params.items())})"


class ConstantLevels(_Controller2D):
    """Passive devices: constant levels in x and y.

    Parameters
    ----------
    env : gymnasium.Env
        A bidirectional env.
    level : float
        The x device's level [-] in [0, 1] (0: free, the isolated bridge; 1: the hinged one).
    level_y : float, optional
        The y device's level [-]; default ``level``.
    """

    def __init__(self, env: Any = None, level: float = 0.0, level_y: float | None = None) -> None:
        lx = check.number("level", level, low=0.0, high=1.0)
        ly = lx if level_y is None else check.number("level_y", level_y, low=0.0, high=1.0)
        self.params = {"level": lx, "level_y": ly}
        super().__init__(env)

    def _levels(self, obs: np.ndarray, starts: np.ndarray | None) -> np.ndarray:
        return np.broadcast_to(np.array([self.params["level"], self.params["level_y"]]), (obs.shape[0], 2))


class ResultantRatchet(_Controller2D):
    """Both devices at ``clip(level_ref (a_max / pga_ref)^exponent, 0, level_max)``, ``a_max``
    the running peak of ``sqrt(ag_x^2 + ag_y^2)`` [g] since the episode started (module doc).

    Parameters
    ----------
    env : gymnasium.Env
        A bidirectional env (its ``ground_acc_x`` and ``ground_acc_y`` entries).
    level_ref : float
        Level [-] at ``a_max = pga_ref``, in [0, 1].
    exponent : float
        Power of the intensity [-], >= 0 (0: the constant ``level_ref``).
    pga_ref : float
        Reference intensity [g], > 0.
    level_max : float
        Highest level [-], in [0, 1].
    """

    def __init__(self, env: Any = None, level_ref: float = 0.1, exponent: float = 0.5, pga_ref: float = 0.3,
                 level_max: float = 1.0) -> None:  # fmt: skip
        self.params = {"level_ref": check.number("level_ref", level_ref, low=0.0, high=1.0),
                       "exponent": check.number("exponent", exponent, low=0.0),
                       "pga_ref": check.positive("pga_ref", pga_ref),
                       "level_max": check.number("level_max", level_max, low=0.0, high=1.0)}  # fmt: skip
        super().__init__(env)
        lab = self.observation_labels
        missing = [nm for nm in ("ground_acc_x", "ground_acc_y") if nm not in lab]
        if missing:
            raise ValueError(f"ResultantRatchet needs the observation entries {missing}")
        self._cols = [lab.index("ground_acc_x"), lab.index("ground_acc_y")]
        self._scales = np.array([self.observation_scales["ground_acc_x"], self.observation_scales["ground_acc_y"]])
        self._a_max = np.zeros(0)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Forget the running peak (every row, or those of ``mask``)."""
        if mask is None:
            self._a_max[:] = 0.0
        else:
            self._a_max[np.asarray(mask, dtype=bool)] = 0.0

    def _levels(self, obs: np.ndarray, starts: np.ndarray | None) -> np.ndarray:
        n = obs.shape[0]
        if self._a_max.shape[0] != n:
            self._a_max = np.zeros(n)
        if starts is not None:
            self._a_max[np.asarray(starts, dtype=bool).reshape(-1)] = 0.0
        ag = obs[:, self._cols] * self._scales  # [m/s^2], the two components
        np.maximum(self._a_max, np.hypot(ag[:, 0], ag[:, 1]) / STANDARD_GRAVITY, out=self._a_max)
        p = self.params
        if p["exponent"] == 0.0:
            s = np.full(n, p["level_ref"])
        else:
            s = p["level_ref"] * (self._a_max / p["pga_ref"]) ** p["exponent"]
        s = np.minimum(s, p["level_max"])
        return np.column_stack([s, s])


def direction_labels(labels: tuple[str, ...], d: str) -> tuple[str, ...]:
    """The 2-D labels renamed for the law of direction ``d``: ``<name>_<d>`` becomes ``<name>``,
    the other direction's ``<name>_<e>`` becomes ``<name>~<e>`` (kept, unused),
    ``prev_action<k>`` / ``applied_level<k>`` of this direction's device becomes ``...0``; others
    keep their names (the resultant peaks, the stuck flags)."""
    k = DIRECTIONS.index(d)
    out = []
    for nm in labels:
        head, _, tail = nm.rpartition("_")
        if tail in DIRECTIONS and head:
            out.append(head if tail == d else f"{head}~{tail}")
        elif nm.startswith(("prev_action", "applied_level")) and nm[-1].isdigit():
            base, i = nm.rstrip("0123456789"), int(nm[len(nm.rstrip("0123456789")):])
            out.append(f"{base}0" if i == k else f"{base}~{i}")
        else:
            out.append(nm)
    return tuple(out)


class PerDirection(_Controller2D):
    """A 1-D device law in each direction (module doc).

    Parameters
    ----------
    env : gymnasium.Env
        A bidirectional env.
    law : type
        A 1-D :class:`fpb_env.benchmark.controller.Controller` that drives the ``"device"``
        channel (e.g. ``agents.semi_active.LyapunovBangBang``).
    **params
        The law's parameters (the same in both directions).
    """

    def __init__(self, env: Any = None, law: Any = None, **params: Any) -> None:
        if law is None or not isinstance(law, type) or "device" not in getattr(law, "drives", ()):
            raise ValueError(f"law must be a 1-D controller class driving the device, got {law!r}")
        super().__init__(env)
        self.params = {"law": law.__name__, **params}
        self.laws = []
        model = getattr(env.unwrapped, "model", None)
        for d in DIRECTIONS:
            labels = direction_labels(self.observation_labels, d)
            scales = {new: self.observation_scales[old] for new, old in zip(labels, self.observation_labels,
                                                                            strict=True)}  # fmt: skip
            kw = dict(params)
            if law.__name__ == "ClippedOptimal" and model is not None and "model" not in kw:
                kw["model"] = getattr(model, d)  # the direction's own design model
            if "control_dt" in law.__init__.__code__.co_varnames and "control_dt" not in kw:
                kw["control_dt"] = env.unwrapped.control_dt
            self.laws.append(law(None, observation_labels=labels, observation_scales=scales, control="abutment",
                                 n_act=1, **kw))  # fmt: skip

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Reset both laws' state (every row, or those of ``mask``)."""
        for law in self.laws:
            law.reset(mask)

    def _levels(self, obs: np.ndarray, starts: np.ndarray | None) -> np.ndarray:
        out = np.empty((obs.shape[0], 2))
        for k, law in enumerate(self.laws):
            a, _ = law.predict(obs, episode_start=starts)
            out[:, k] = 0.5 * (np.asarray(a, dtype=np.float64)[:, 0] + 1.0)
        return out


def per_direction(law: Any) -> Any:
    """A factory ``factory(env, **params)`` of :class:`PerDirection` for ``law`` (named after it),
    for the batched runners and the tuning."""

    def factory(env: Any = None, **params: Any) -> PerDirection:
        return PerDirection(env, law, **params)

    factory.__name__ = f"PerDirection[{law.__name__}]"
    factory.law = law
    return factory
