"""The controller interface: SB3's ``predict`` for single and batched observations, plus ``reset``.

A :class:`Controller` is built from an environment (or its ``observation_labels``,
``observation_scales`` and action layout) and decodes observations **by name**: the value in SI
of entry ``"deck_disp"`` is ``obs[..., labels.index("deck_disp")] * scales["deck_disp"]``. The
observation layout of ``fpb_env.envs.bridge_env.FPBBridgeEnv`` may therefore change without
breaking a controller, and a controller refuses an env that lacks an entry it needs.

Action layout: the env's action vector is split into *channels*, ``"device"`` (the abutment
device level, 1 entry) and ``"friction"`` (the bearing friction level, 1 entry or one per
bearing). A controller computes a normalised **level** ``s`` in [0, 1] for the channels it drives
(``s = 0`` is the lower end of the range, e.g. the roller / isolated bridge; ``s = 1`` the upper
end, e.g. the hinged bridge) and the base class maps it to the action ``a = 2 s - 1``. Channels a
controller does not drive keep the action the episode started with (read from the
``prev_action*`` entries of the first observation of each episode).

Per-env internal state (``(n_envs,)`` arrays named in ``state_fields``) is reset on ``reset()``,
for the envs flagged by ``episode_start``, and when the batch size changes, so
``stable_baselines3.common.evaluation.evaluate_policy`` runs on any controller unchanged.

The base class lives in the library because the benchmark's references are
:class:`~fpb_env.benchmark.passive.ConstantLevel` controllers; the classical laws of
:mod:`agents` derive from it (``agents.base`` is this module).

Units: SI after decoding ([m], [m/s], [N], [m/s^2]). Signs as in the env: +x along the deck,
displacements relative to the ground, device force on the deck.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

CHANNELS = ("device", "friction")


def action_layout(control: str, n_act: int) -> dict[str, np.ndarray]:
    """Indices of each channel in the action vector for an env ``control`` mode.

    Parameters
    ----------
    control : {"abutment", "friction", "both"}
        The env's ``control`` argument.
    n_act : int
        Length of its action vector.
    """
    if control == "abutment":
        layout = {"device": [0]}
    elif control == "friction":
        layout = {"friction": list(range(n_act))}
    elif control == "both":
        layout = {"device": [0], "friction": list(range(1, n_act))}
    else:
        raise ValueError(f"control must be 'abutment', 'friction' or 'both', got {control!r}")
    if max(max(v) for v in layout.values()) >= n_act or n_act < 1:
        raise ValueError(f"n_act={n_act!r} does not fit control={control!r}")
    return {k: np.asarray(v, dtype=np.int64) for k, v in layout.items()}


class Controller:
    """Base class of the classical controllers (SB3 ``PolicyPredictor`` + ``reset``).

    Parameters
    ----------
    env : gymnasium.Env, optional
        An ``fpb_env`` environment (wrapped or not); its ``observation_labels``,
        ``observation_scales``, ``control`` and ``n_act`` are read from ``env.unwrapped``.
    observation_labels : sequence of str, optional
        Instead of ``env``: the name of every observation entry.
    observation_scales : mapping, optional
        Instead of ``env``: the SI scale of every entry (physical value = obs x scale).
    control : str, optional
        Instead of ``env``: ``"abutment"``, ``"friction"`` or ``"both"``.
    n_act : int, optional
        Instead of ``env``: the length of the action vector.

    Notes
    -----
    Subclasses set ``drives`` (the channels they command), ``requires`` (the observation
    entries they need), ``state_fields`` (name -> initial value of their per-env state) and
    implement ``_levels(obs) -> {channel: (n,) or (n, n_channel) levels in [0, 1]}``, where
    ``obs`` is the float64 batch ``(n, n_obs)``, one row per env (rows of the state arrays).
    """

    drives: tuple[str, ...] = ("device",)
    requires: tuple[str, ...] = ()
    state_fields: Mapping[str, float] = {}
    params: dict[str, Any]

    def __init__(
        self,
        env: Any = None,
        *,
        observation_labels: Sequence[str] | None = None,
        observation_scales: Mapping[str, float] | None = None,
        control: str | None = None,
        n_act: int | None = None,
    ) -> None:
        if env is not None:
            u = env.unwrapped
            observation_labels = u.observation_labels
            observation_scales = u.observation_scales
            control, n_act = u.control, u.n_act
        if observation_labels is None or observation_scales is None or control is None:
            raise TypeError(
                "pass env, or observation_labels, observation_scales, control and n_act"
            )
        self.observation_labels = tuple(observation_labels)
        self.n_obs = len(self.observation_labels)
        self.control = control
        self.n_act = int(n_act)
        self.layout = action_layout(control, self.n_act)
        for ch in self.drives:
            if ch not in self.layout:
                raise ValueError(
                    f"{type(self).__name__} drives the {ch!r} channel, which an env with "
                    f"control={control!r} does not have"
                )
        self._col = {nm: i for i, nm in enumerate(self.observation_labels)}
        self._scale = {nm: float(observation_scales[nm]) for nm in self.observation_labels}
        missing = [nm for nm in self.requires if nm not in self._col]
        if missing:
            raise ValueError(f"{type(self).__name__} needs observation entries {missing}")
        self._prev_cols = [self._col.get(f"prev_action{i}") for i in range(self.n_act)]
        self._n_envs = 0
        self._state: dict[str, np.ndarray] = {}
        self._hold = np.zeros((0, self.n_act))
        self._fresh = np.zeros(0, dtype=bool)
        self._any_fresh = False
        self._slices = {ch: slice(int(c[0]), int(c[-1]) + 1) for ch, c in self.layout.items()}
        if not hasattr(self, "params"):
            self.params = {}

    # --- decoding -----------------------------------------------------------------------
    def value(self, obs: np.ndarray, name: str) -> np.ndarray:
        """Physical value (SI) of the entry ``name`` for each row of ``obs`` ``(n, n_obs)``."""
        return obs[:, self._col[name]] * self._scale[name]

    def has(self, name: str) -> bool:
        """Whether the observation has an entry ``name``."""
        return name in self._col

    def labels_like(self, prefix: str, suffix: str) -> list[str]:
        """Entry names ``prefix<k>suffix`` present, in order (e.g. ``bearing``, ``_sliding``)."""
        return [
            nm for nm in self.observation_labels
            if nm.startswith(prefix) and nm.endswith(suffix)
            and nm[len(prefix) : len(nm) - len(suffix)].isdigit()
        ]  # fmt: skip

    # --- state --------------------------------------------------------------------------
    def _ensure(self, n: int) -> None:
        if n != self._n_envs:
            self._n_envs = n
            self._state = {k: np.full(n, float(v)) for k, v in self.state_fields.items()}
            self._hold = np.zeros((n, self.n_act))
            self._fresh = np.ones(n, dtype=bool)
            self._any_fresh = True

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Reset the internal state of all envs, or of those where ``mask`` is True."""
        if self._n_envs == 0:
            return
        m = np.ones(self._n_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        for k, v in self.state_fields.items():
            self._state[k][m] = float(v)
        self._fresh[m] = True
        self._any_fresh = bool(self._fresh.any())

    # --- SB3 protocol -------------------------------------------------------------------
    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for ``observation`` ``(n_obs,)`` or ``(n_envs, n_obs)``; no recurrent state.

        Returns ``(action, None)`` with ``action`` float32 of shape ``(n_act,)`` or
        ``(n_envs, n_act)``. ``deterministic`` is ignored (the controllers are deterministic).
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != self.n_obs:
            raise ValueError(
                f"observation must have shape ({self.n_obs},) or (n_envs, {self.n_obs}), "
                f"got {np.shape(observation)}"
            )
        n = obs.shape[0]
        if n != self._n_envs:
            self._ensure(n)
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.any():  # most batched steps start nothing: skip the reset
                self.reset(np.broadcast_to(starts, (n,)))
        if self._any_fresh:  # latch the episode's initial action of undriven channels
            f = self._fresh
            for i, c in enumerate(self._prev_cols):
                self._hold[f, i] = obs[f, c] if c is not None else 0.0
            self._fresh[:] = False
            self._any_fresh = False
        action = self._hold.astype(np.float32)
        for ch, lev in self._levels(obs).items():
            lev = np.asarray(lev, dtype=np.float64).reshape(n, -1)
            # a = 2 s - 1 with s clipped to [0, 1]; one level broadcasts to every bearing
            action[:, self._slices[ch]] = np.minimum(np.maximum(2.0 * lev - 1.0, -1.0), 1.0)
        return (action[0] if single else action), None

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}({args})"


def describe(controller: Any) -> dict[str, Any]:
    """``{"class": name, "params": {...}}`` of a controller (JSON-friendly)."""
    return {"class": type(controller).__name__, "params": dict(getattr(controller, "params", {}))}
