"""Stable-Baselines3 ``VecEnv`` over the native vector env (needs ``stable-baselines3``).

:class:`FPBBridgeSB3VecEnv` steps ``n_envs`` bridges in one compiled call (through
:class:`fpb_env.envs.vector_env.FPBBridgeVectorEnv`) and follows SB3's own ``VecEnv``
semantics, those of ``DummyVecEnv`` of ``FPBBridgeEnv``: an episode that ends is reset in the
same step, its last observation goes to ``infos[i]["terminal_observation"]``,
``infos[i]["TimeLimit.truncated"]`` is ``truncated and not terminated``, ``dones`` is
``terminated or truncated``, rewards are float32, and ``seed(s)`` seeds sub-env ``i`` with
``s + i`` at the next ``reset()`` (options likewise, through ``set_options``). The results equal
``DummyVecEnv`` of ``FPBBridgeEnv`` env by env (same seeds, same actions).

``infos[i]`` holds the ``FPBBridgeEnv`` step info (Python floats) and, at an episode end,
``"peaks"``; ``step_info=False`` leaves out the per-step keys (only ``TimeLimit.truncated``, and
at an episode end ``peaks`` and ``terminal_observation``), which is faster for large N.

:func:`make_sb3_vec_env` builds one from a registered id (its kwargs and ``max_episode_steps``,
as ``make_vec_env`` would) or from a kwargs dict.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from .._compiled.layout import INFO_KEYS
from ..model._validate import show as _show
from ._config import _bool
from ._vec_rows import _positive_int
from .vector_env import FPBBridgeVectorEnv

_PER_ENV = ("ground_motion", "np_random", "elapsed_steps", "n_steps", "render_mode")


class FPBBridgeSB3VecEnv(VecEnv):
    """``n_envs`` copies of ``FPBBridgeEnv`` as an SB3 ``VecEnv`` (see the module doc).

    Parameters
    ----------
    n_envs : int
        Number of sub-envs (>= 1).
    step_info : bool
        Put the per-step ``info`` keys of ``FPBBridgeEnv`` into every ``infos[i]``.
    max_episode_steps : int, optional
        Truncate at this many steps (as ``gym.make``'s ``TimeLimit``).
    **env_kwargs
        Keyword arguments of ``FPBBridgeEnv``.
    """

    def __init__(self, n_envs: int = 1, *, step_info: bool = True,
                 max_episode_steps: int | None = None, **env_kwargs: Any) -> None:  # fmt: skip
        self.step_info = _bool("step_info", step_info)
        n_envs = _positive_int("n_envs", n_envs)  # by its own name, not the vector env's num_envs
        self.venv = FPBBridgeVectorEnv(n_envs, max_episode_steps=max_episode_steps, **env_kwargs)
        self._user_attrs: list[dict[str, Any]] = [{} for _ in range(self.venv.num_envs)]
        self._actions: np.ndarray | None = None
        super().__init__(self.venv.num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)  # fmt: skip
        self.metadata = {**self.metadata, "render_fps": self.venv.metadata["render_fps"]}

    # --- VecEnv API -----------------------------------------------------------------------
    def reset(self) -> np.ndarray:
        """Reset every sub-env with the seeds of ``seed()`` and options of ``set_options()``
        (used once), and return the observations ``(n_envs, n_obs)``."""
        venv = self.venv
        options = [venv.check_options(self._options[i] or {}) for i in range(self.num_envs)]
        for i in range(self.num_envs):
            self.reset_infos[i] = venv.reset_rows([i], [self._seeds[i]], options[i])[0]
        self._reset_seeds()
        self._reset_options()
        return venv.observations.copy()

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for ``step_wait`` (SB3 ``VecEnv`` API)."""
        self._actions = actions

    def step_wait(self):
        """(obs, rewards float32, dones, infos), resetting every sub-env that ended."""
        venv = self.venv
        if self._actions is None:
            raise RuntimeError("step_async() must be called before step_wait()")
        if venv.n_done:
            raise RuntimeError("call reset() before step()")
        a = venv.check_actions(self._actions)
        self._actions = None
        n_ended = venv.advance(a)
        rewards = venv.rewards.astype(np.float32)
        term, trunc = venv.terminations, venv.truncations
        dones = term | trunc
        tl = (trunc & ~term).tolist()
        if self.step_info:
            cols = venv.info_rows.T.tolist()
            infos = [dict(zip(INFO_KEYS, row, strict=True)) for row in cols]
            for info, t in zip(infos, tl, strict=True):
                info["TimeLimit.truncated"] = t
        else:
            infos = [{"TimeLimit.truncated": t} for t in tl]
        if n_ended:
            self._end_episodes(np.flatnonzero(dones).tolist(), infos, tl)
        return venv.observations.copy(), rewards, dones, infos

    def _end_episodes(self, index: list[int], infos: list[dict[str, Any]], tl: list[bool]) -> None:
        """Complete the infos of the sub-envs in ``index`` and reset them (SB3's same-step
        autoreset)."""
        venv = self.venv
        for i in index:
            info = infos[i]
            end = venv.end_info(i)
            if end and self.step_info:  # the single env's key order: peaks before TimeLimit
                del info["TimeLimit.truncated"]
                info.update(end)
                info["TimeLimit.truncated"] = tl[i]
            else:
                info.update(end)
            info["terminal_observation"] = venv.observations[i].copy()
        for i, reset_info in zip(index, venv.reset_rows(index), strict=True):
            self.reset_infos[i] = reset_info

    def close(self) -> None:
        """Close the vector env (SB3 ``VecEnv`` API)."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Per sub-env: ``ground_motion``, ``np_random``, ``elapsed_steps``, ``n_steps``,
        attributes set by ``set_attr``; otherwise the shared ``FPBBridgeEnv`` attribute."""
        idx = list(self._get_indices(indices))
        if attr_name in _PER_ENV:
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in idx]
        out = []
        for i in idx:
            if attr_name in self._user_attrs[i]:
                out.append(self._user_attrs[i][attr_name])
            else:
                out.append(getattr(self.venv.single_env, attr_name))
        return out

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Store a new attribute per sub-env. The env's own attributes (its configuration and
        state) are read-only: they were compiled into the vector env at construction."""
        if attr_name in _PER_ENV or hasattr(self.venv.single_env, attr_name):
            raise AttributeError(
                f"{_show(attr_name)} is part of the env's configuration or state and cannot be set "
                "on a running FPBBridgeSB3VecEnv; build a new one with the wanted kwargs"
            )
        for i in self._get_indices(indices):
            self._user_attrs[i][attr_name] = value

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None,
                   **method_kwargs) -> list[Any]:  # fmt: skip
        """Call ``reset`` (per sub-env: ``(obs, info)``, with ``seed``/``options``),
        ``get_wrapper_attr``, ``render`` (None) or ``close`` on the sub-envs."""
        idx = list(self._get_indices(indices))
        if method_name == "reset":
            out = []
            seed = method_kwargs.get("seed")
            options = self.venv.check_options(method_kwargs.get("options") or {})
            for i in idx:
                self.reset_infos[i] = info = self.venv.reset_rows([i], [seed], options)[0]
                out.append((self.venv.observations[i].copy(), dict(info)))
            return out
        if method_name == "get_wrapper_attr":
            return self.get_attr(method_args[0], idx)
        if method_name in ("render", "close"):
            return [None] * len(idx)
        raise AttributeError(
            f"FPBBridgeSB3VecEnv supports env_method 'reset', 'get_wrapper_attr', 'render' "
            f"and 'close', got {_show(method_name)}"
        )

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:  # fmt: skip
        """False for every sub-env: the sub-envs are rows of one vector env (SB3 ``VecEnv`` API)."""
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        """None per sub-env: the vector env does not render (SB3 ``VecEnv`` API)."""
        return [None] * self.num_envs


def make_sb3_vec_env(id_or_kwargs: str | Mapping[str, Any] = "fpb_env/FPBBridge-v0",
                     n_envs: int = 1, seed: int | None = None, *, step_info: bool = True,
                     **overrides: Any) -> FPBBridgeSB3VecEnv:  # fmt: skip
    """An ``FPBBridgeSB3VecEnv`` seeded as ``make_vec_env(id, n_envs, seed)`` seeds.

    Parameters
    ----------
    id_or_kwargs : str or mapping
        A registered ``fpb_env`` id (its kwargs and ``max_episode_steps`` are used, as
        ``gym.make`` would) or the ``FPBBridgeEnv`` keyword arguments.
    n_envs : int
        Number of sub-envs.
    seed : int, optional
        Seed of the first ``reset()`` (sub-env ``i`` gets ``seed + i``); None: random.
    step_info : bool
        See :class:`FPBBridgeSB3VecEnv`.
    **overrides
        Keyword arguments that override those of the id (e.g. ``synthetic_duration``).
    """
    if isinstance(id_or_kwargs, str):
        env_id = id_or_kwargs.removeprefix("fpb_env:")
        import fpb_env  # noqa: F401  (registers the ids)

        spec = gym.spec(env_id)
        if spec.entry_point != "fpb_env.envs.bridge_env:FPBBridgeEnv":
            raise ValueError(
                f"{_show(id_or_kwargs)} is not an FPBBridgeEnv id (entry point {_show(spec.entry_point)})"
            )
        kwargs = {**spec.kwargs, **overrides}
        cap = spec.max_episode_steps
    elif isinstance(id_or_kwargs, Mapping):
        kwargs = {**id_or_kwargs, **overrides}
        cap = kwargs.pop("max_episode_steps", None)
    else:
        raise TypeError(
            f"id_or_kwargs must be an env id or a kwargs mapping, got {_show(id_or_kwargs)}"
        )
    env = FPBBridgeSB3VecEnv(n_envs, step_info=step_info, max_episode_steps=cap, **kwargs)
    env.seed(seed)
    return env
