"""Stable-Baselines3 ``VecEnv`` over the bidirectional vector env (needs ``stable-baselines3``).

:class:`FPBBridge2DSB3VecEnv` steps ``n_envs`` bidirectional bridges through
:class:`fpb_env.envs.vector2d_env.FPBBridge2DVectorEnv` with SB3's own ``VecEnv`` semantics, those
of ``DummyVecEnv`` of ``FPBBridge2DEnv``: an episode that ends is reset in the same step, its
last observation goes to ``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]``
is ``truncated and not terminated``, ``dones`` is ``terminated or truncated``, rewards are
float32, and ``seed(s)`` seeds sub-env ``i`` with ``s + i`` at the next ``reset()``. The results
equal ``DummyVecEnv`` of ``FPBBridge2DEnv`` env by env (same seeds, same actions).

(``fpb_env.envs.sb3_vec`` is built on the 1-D vector env's compiled rows, so it is not reused:
this adapter is the same shape on the 2-D vector env's ``reset_rows`` / ``advance``.)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from ..model import _validate as check
from ..model._validate import show
from ._env2d_core import STEP_KEYS
from .vector2d_env import FPBBridge2DVectorEnv


class FPBBridge2DSB3VecEnv(VecEnv):
    """``n_envs`` copies of ``FPBBridge2DEnv`` as an SB3 ``VecEnv`` (see the module doc).

    Parameters
    ----------
    n_envs : int
        Number of sub-envs (>= 1).
    max_episode_steps : int, optional
        Truncate at this many steps (as ``gym.make``'s ``TimeLimit``).
    **env_kwargs
        Keyword arguments of ``FPBBridge2DEnv``.
    """

    def __init__(self, n_envs: int = 1, *, max_episode_steps: int | None = None, **env_kwargs: Any) -> None:
        n_envs = check.integer("n_envs", n_envs, low=1)
        self.venv = FPBBridge2DVectorEnv(n_envs, max_episode_steps=max_episode_steps, **env_kwargs)
        self._actions: np.ndarray | None = None
        self._user_attrs: list[dict[str, Any]] = [{} for _ in range(n_envs)]
        super().__init__(n_envs, self.venv.single_observation_space, self.venv.single_action_space)

    def reset(self) -> np.ndarray:
        """Reset every sub-env with the seeds of ``seed()`` and the options of ``set_options()``."""
        venv = self.venv
        options = [venv.check_options(self._options[i] or {}) for i in range(self.num_envs)]
        for i in range(self.num_envs):
            self.reset_infos[i] = venv.reset_rows([i], [self._seeds[i]], options[i])[0]
        self._reset_seeds()
        self._reset_options()
        return venv.observations.copy()

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for ``step_wait``."""
        self._actions = actions

    def step_wait(self):
        """(obs, rewards float32, dones, infos), resetting every sub-env that ended."""
        venv = self.venv
        if self._actions is None:
            raise RuntimeError("step_async() must be called before step_wait()")
        if venv.n_done:
            raise RuntimeError("call reset() before step()")
        a = venv.core.checked_actions(self._actions, (self.num_envs, venv.core.n_act))
        self._actions = None
        n_ended = venv.advance(a)
        rewards = venv.rewards.astype(np.float32)
        term, trunc = venv.terminations.copy(), venv.truncations.copy()
        dones = term | trunc
        infos = [dict(zip(STEP_KEYS, col, strict=True)) for col in venv.info_rows.T.tolist()]
        for info, t in zip(infos, (trunc & ~term).tolist(), strict=True):
            info["TimeLimit.truncated"] = t
        if n_ended:
            index = np.flatnonzero(dones).tolist()
            for i in index:
                infos[i]["peaks"] = venv.end_info(i)["peaks"]
                infos[i]["terminal_observation"] = venv.observations[i].copy()
            for i, reset_info in zip(index, venv.reset_rows(index), strict=True):
                self.reset_infos[i] = reset_info
        return venv.observations.copy(), rewards, dones, infos

    def close(self) -> None:
        """Nothing to release."""

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Per sub-env values (``ground_motion``, ``np_random``, ``elapsed_steps``, attributes set
        by ``set_attr``), otherwise the shared ``FPBBridge2DEnv`` attribute."""
        idx = list(self._get_indices(indices))
        if attr_name in ("ground_motion", "np_random", "elapsed_steps"):
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in idx]
        return [self._user_attrs[i][attr_name] if attr_name in self._user_attrs[i]
                else self.venv.get_attr(attr_name)[i] for i in idx]  # fmt: skip

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Store a new attribute per sub-env; the env's own attributes are read-only."""
        if attr_name in ("ground_motion", "np_random", "elapsed_steps", "render_mode") or hasattr(self.venv, attr_name):
            raise AttributeError(f"{show(attr_name)} is part of the env's configuration or state and cannot be set "
                                 "on a running FPBBridge2DSB3VecEnv")  # fmt: skip
        for i in self._get_indices(indices):
            self._user_attrs[i][attr_name] = value

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        """``reset`` (per sub-env ``(obs, info)``), ``get_wrapper_attr``, ``render``, ``close``."""
        idx = list(self._get_indices(indices))
        if method_name == "reset":
            options = self.venv.check_options(method_kwargs.get("options") or {})
            out = []
            for i in idx:
                self.reset_infos[i] = info = self.venv.reset_rows([i], [method_kwargs.get("seed")], options)[0]
                out.append((self.venv.observations[i].copy(), dict(info)))
            return out
        if method_name == "get_wrapper_attr":
            return self.get_attr(method_args[0], idx)
        if method_name in ("render", "close"):
            return [None] * len(idx)
        raise AttributeError(f"FPBBridge2DSB3VecEnv supports env_method 'reset', 'get_wrapper_attr', 'render' and "
                             f"'close', got {show(method_name)}")  # fmt: skip

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """False for every sub-env (they are rows of one vector env)."""
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        """None per sub-env: the env does not render."""
        return [None] * self.num_envs


def make_sb3_vec_env2d(env_id: str = "fpb_env/FPBBridge2D-v0", n_envs: int = 1, seed: int | None = None,
                       **overrides: Any) -> FPBBridge2DSB3VecEnv:  # fmt: skip
    """An ``FPBBridge2DSB3VecEnv`` of a registered bidirectional id (its kwargs and
    ``max_episode_steps``, as ``make_vec_env`` would), seeded as ``make_vec_env(id, n_envs, seed)``
    seeds (sub-env ``i`` gets ``seed + i`` at the first ``reset()``); ``overrides`` replace the
    id's kwargs (e.g. ``ground_motions="synthetic"``)."""
    import fpb_env  # noqa: F401  (registers the ids)
    from fpb_env.registration import ENV2D_ENTRY_POINT

    spec = gym.spec(check.text("env_id", env_id).removeprefix("fpb_env:"))
    if spec.entry_point != ENV2D_ENTRY_POINT:
        raise ValueError(f"{show(env_id)} is not an FPBBridge2DEnv id (entry point {show(spec.entry_point)})")
    env = FPBBridge2DSB3VecEnv(n_envs, max_episode_steps=spec.max_episode_steps, **{**spec.kwargs, **overrides})
    env.seed(seed)
    return env
