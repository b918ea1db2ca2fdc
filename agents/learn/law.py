"""The residual friction law that the direct policy search tunes: the train-tuned passive level
plus a learned linear correction on a few bounded causal features.

    s = clip(s_passive + theta . f(obs, history), 0, 1)

so ``theta = 0`` **is** the passive setting (the same float64 level, hence the same action, as
:class:`~fpb_env.benchmark.passive.ConstantFriction` at ``s_passive``): the search starts exactly
at the train-tuned passive and moves away only where it scores better. The features
(:data:`FEATURES`, each in [0, 1]) span the headroom's causal law families
(:mod:`agents.headroom.laws`) rather than copy one of them:

* ``bias`` -- 1 (a shift of the constant level);
* ``vel_sqrt`` -- ``min(sqrt(|v| / 0.5 m/s), 1)``, ``v`` the deck-end velocity (with ``bias``
  -s_passive and weight 1 this is the re-centring task's causal ceiling law);
* ``vel_lin`` -- ``min(|v| / 0.5 m/s, 1)``;
* ``disp`` -- ``min(|u| / 0.1 m, 1)``, ``u`` the deck-end displacement;
* ``sliding`` -- ``min(max_b |sliding_b| / 0.03 m, 1)``, the bearings' sliding offset (the
  residual displacement to re-centre; 0.03 m is about the task's limit ``mu_max R``);
* ``intensity`` -- ``min(peak |ag| / 0.6 g, 1)``, a ratchet on the running peak ground acceleration;
* ``released`` -- 1 once ``|ag|`` has stayed below 0.1 x its running peak for 3 s (the strong
  shaking is over; back to 0 if it returns), as ``StructuredLaw``'s release.

Each row of a batch has its own ``theta``: :meth:`ResidualFrictionLaw.assign` takes it from the
episode's payload (:class:`~fpb_env.benchmark.batch.EpisodeSpec`), so a whole CMA-ES population
runs in one batched call on the same episodes (common random numbers).

Units: ``s`` [-]; the feature scales as stated ([m/s], [m], [g], [s]).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from fpb_env.model import _validate as check
from fpb_env.units import STANDARD_GRAVITY

from ..base import Controller

FEATURES = ("bias", "vel_sqrt", "vel_lin", "disp", "sliding", "intensity", "released")
V_REF = 0.5  # [m/s] the causal ceiling's velocity scale
U_REF = 0.1  # [m]
SLIDE_REF = 0.03  # [m] about RESIDUAL_LIMIT
AG_REF = 0.6  # [g]
QUIET = 3.0  # [s]
QUIET_FRAC = 0.1  # [-]


class ResidualLaw(Controller):
    """``s = clip(s_passive + theta . f, 0, 1)`` on the channel :attr:`channel`: the state,
    the per-row weights and the level shared by :class:`ResidualFrictionLaw` and
    :class:`~agents.learn.device_law.ResidualDeviceLaw` (subclasses set ``features_names``,
    ``channel`` and implement :meth:`features`).

    Parameters
    ----------
    env : gymnasium.Env
        An env with the law's channel (its observation layout and ``control_dt``).
    passive : float
        The passive level ``s_passive`` [-] in [0, 1] (``theta = 0`` holds it).
    theta : sequence of float, optional
        The weights of ``features_names`` [-] (default zeros), for rows with no payload.
    control_dt : float, optional
        The control step [s]; default the env's.
    """

    features_names: tuple[str, ...] = ()
    channel = "friction"
    state_fields = {"a_max": 0.0, "quiet_t": 0.0}

    def __init__(self, env: Any = None, passive: float = 0.0, theta: Sequence[float] | None = None,
                 control_dt: float | None = None, **layout: Any) -> None:  # fmt: skip
        n = len(self.features_names)
        self.theta0 = check_weights(np.zeros(n) if theta is None else theta, self.features_names)
        self.params = {"passive": check.number("passive", passive, low=0.0, high=1.0),
                       "theta": self.theta0.tolist()}  # fmt: skip
        super().__init__(env, **layout)
        if control_dt is None:
            if env is None:
                raise TypeError("pass env or control_dt")
            control_dt = env.unwrapped.control_dt
        self.control_dt = check.positive("control_dt", control_dt)
        self._theta = np.zeros((0, n))

    @staticmethod
    def theta_map(x: np.ndarray) -> np.ndarray:
        """The search's coordinates to weights: the identity (the weights are free)."""
        return np.asarray(x, dtype=float)

    def _ensure(self, n: int) -> None:
        if n != self._n_envs:
            self._theta = np.tile(self.theta0, (n, 1))
        super()._ensure(n)

    def assign(self, n_rows: int, rows: np.ndarray, payloads: Sequence[Any], infos: Any) -> None:
        """Rows ``rows`` start episodes whose payloads are their ``theta`` (None: the default)."""
        self._ensure(int(n_rows))
        for r, p in zip(np.asarray(rows).tolist(), payloads, strict=True):
            self._theta[r] = self.theta0 if p is None else check_weights(p, self.features_names)

    def released(self, ag: np.ndarray) -> np.ndarray:
        """Per row, 1.0 once ``|ag|`` has stayed below ``QUIET_FRAC`` x its running peak for
        ``QUIET`` seconds, else 0.0 (updates the running peak ``a_max`` and the quiet time)."""
        st = self._state
        np.maximum(st["a_max"], np.abs(ag), out=st["a_max"])
        strong = np.abs(ag) >= QUIET_FRAC * st["a_max"]
        st["quiet_t"][:] = np.where(strong, 0.0, st["quiet_t"] + self.control_dt)
        return (st["quiet_t"] >= QUIET).astype(float)

    def features(self, obs: np.ndarray) -> np.ndarray:
        """The feature matrix ``(n, len(features_names))`` of a batch (updates the running state)."""
        raise NotImplementedError

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        f = self.features(obs)
        s = self.params["passive"] + np.einsum("ij,ij->i", self._theta, f)
        return {self.channel: np.clip(s, 0.0, 1.0)}


class ResidualFrictionLaw(ResidualLaw):
    """``s = clip(s_passive + theta . f, 0, 1)`` on the bearing friction (module doc).

    Parameters
    ----------
    env : gymnasium.Env
        A friction env (its observation layout and ``control_dt``).
    passive : float
        The passive level ``s_passive`` [-] in [0, 1] (``theta = 0`` holds it).
    theta : sequence of float, optional
        The weights of :data:`FEATURES` [-] (default zeros), for rows with no payload.
    control_dt : float, optional
        The control step [s]; default the env's.
    """

    drives = ("friction",)
    channel = "friction"
    requires = ("deck_vel", "deck_disp", "ground_acc")
    features_names = FEATURES

    def __init__(self, env: Any = None, passive: float = 0.0, theta: Sequence[float] | None = None,
                 control_dt: float | None = None, **layout: Any) -> None:  # fmt: skip
        super().__init__(env, passive, theta, control_dt, **layout)
        names = self.labels_like("bearing", "_sliding")
        self._slides = [self._col[nm] for nm in names]
        self._slide_scale = np.array([self._scale[nm] for nm in names])
        if not self._slides:
            raise ValueError("ResidualFrictionLaw needs the bearings' sliding entries (bearing<k>_sliding)")

    def features(self, obs: np.ndarray) -> np.ndarray:
        """The feature matrix ``(n, len(FEATURES))`` of a batch (updates the running state)."""
        ag = self.value(obs, "ground_acc")
        released = self.released(ag)
        v = np.abs(self.value(obs, "deck_vel"))
        slide = np.max(np.abs(obs[:, self._slides] * self._slide_scale), axis=1)
        f = np.empty((obs.shape[0], len(FEATURES)))
        f[:, 0] = 1.0
        f[:, 1] = np.minimum(np.sqrt(v / V_REF), 1.0)
        f[:, 2] = np.minimum(v / V_REF, 1.0)
        f[:, 3] = np.minimum(np.abs(self.value(obs, "deck_disp")) / U_REF, 1.0)
        f[:, 4] = np.minimum(slide / SLIDE_REF, 1.0)
        f[:, 5] = np.minimum(self._state["a_max"] / (AG_REF * STANDARD_GRAVITY), 1.0)
        f[:, 6] = released
        return f


def check_weights(theta: Any, names: Sequence[str]) -> np.ndarray:
    """``theta`` as a finite float array of ``len(names)``; ``ValueError`` naming it otherwise."""
    try:
        t = np.asarray(theta, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"theta must be {len(names)} numbers, got {theta!r}") from None
    if t.shape != (len(names),) or not np.all(np.isfinite(t)):
        raise ValueError(f"theta must be {len(names)} finite numbers (weights of {tuple(names)}), got {theta!r}")
    return t


def check_theta(theta: Any) -> np.ndarray:
    """``theta`` of :class:`ResidualFrictionLaw` (:func:`check_weights` of :data:`FEATURES`)."""
    return check_weights(theta, FEATURES)


def law_class(channel: str) -> type:
    """The residual law of an action channel: ``"friction"`` :class:`ResidualFrictionLaw`,
    ``"device"`` :class:`~agents.learn.device_law.ResidualDeviceLaw`."""
    if channel == "friction":
        return ResidualFrictionLaw
    if channel == "device":
        from .device_law import ResidualDeviceLaw

        return ResidualDeviceLaw
    raise ValueError(f"the residual laws drive the 'friction' or the 'device' channel, got channel={channel!r}")


LAWS = {"agents.learn.law.ResidualFrictionLaw": "friction", "agents.learn.device_law.ResidualDeviceLaw": "device"}


def law_name(cls: type) -> str:
    """The dotted name of a residual law class, as a run folder's ``config.json`` records it."""
    return f"{cls.__module__}.{cls.__qualname__}"


def load_law(folder: Any, env: Any) -> ResidualLaw:
    """The selected law of a run folder (``config.json`` of ``python -m agents.learn search``) on ``env``."""
    import json
    from pathlib import Path

    path = Path(folder) / "config.json"
    if not path.is_file():
        raise ValueError(f"no config.json in {folder!s}: not a run folder of python -m agents.learn search")
    cfg = json.loads(path.read_text())
    name = cfg.get("law", "agents.learn.law.ResidualFrictionLaw")
    if name not in LAWS:
        raise ValueError(f"{path} has law {name!r}, not one of {sorted(LAWS)}")
    cls = law_class(LAWS[name])
    if cfg.get("features") != list(cls.features_names):
        raise ValueError(f"{path} has features {cfg.get('features')!r}, this law {list(cls.features_names)!r}")
    return cls(env, passive=cfg["passive_level"], theta=cfg["selected"]["theta"])
