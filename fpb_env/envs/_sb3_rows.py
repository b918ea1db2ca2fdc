"""The Stable-Baselines3 ``VecEnv`` over a rows vector env, shared by the 1-D and 2-D adapters
(needs ``stable-baselines3``).

:class:`RowsSB3VecEnv` runs on the rows interface that both native vector envs
(:class:`fpb_env.envs.vector_env.FPBBridgeVectorEnv`,
:class:`fpb_env.envs.vector2d_env.FPBBridge2DVectorEnv`) offer: ``check_options``,
``check_actions``, ``reset_rows(index, seeds, options)``, ``advance(actions)``, ``end_info(i)``,
``n_done``, ``get_attr``, ``single_env`` and the live arrays ``observations``, ``rewards``,
``terminations``, ``truncations``, ``info_rows``. It gives SB3's own ``VecEnv`` semantics, those of
``DummyVecEnv``: an episode that ends is reset in the same step, its last observation goes to
``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` is ``truncated and not
terminated``, ``dones`` is ``terminated or truncated``, rewards are float32, and ``seed(s)`` seeds
sub-env ``i`` with ``s + i`` at the next ``reset()``. The subclasses
(:mod:`fpb_env.envs.sb3_vec`, :mod:`fpb_env.envs.sb3_vec2d`) build the vector env and say which
attributes are per sub-env and which are the env's configuration.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from ..model._validate import show


class RowsSB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over the rows vector env ``venv`` (see the module doc).

    Parameters
    ----------
    venv : FPBBridgeVectorEnv or FPBBridge2DVectorEnv
        The vector env whose rows are the sub-envs.
    info_keys : tuple of str
        The names of the rows of ``venv.info_rows`` (the per-step ``info`` keys).
    step_info : bool
        Put the per-step ``info`` keys into every ``infos[i]``.
    """

    #: attributes whose values differ by sub-env (read from ``venv.get_attr``)
    per_env: tuple[str, ...] = ()
    #: the end of ``set_attr``'s refusal
    _set_attr_hint = "; build a new one with the wanted kwargs"

    def __init__(self, venv: Any, info_keys: tuple[str, ...], step_info: bool = True) -> None:
        self.venv, self.info_keys, self.step_info = venv, info_keys, step_info
        self._user_attrs: list[dict[str, Any]] = [{} for _ in range(venv.num_envs)]
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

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
            infos = [dict(zip(self.info_keys, row, strict=True)) for row in cols]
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
            if end and self._end_keys_first():  # the single env's key order: peaks before TimeLimit
                del info["TimeLimit.truncated"]
                info.update(end)
                info["TimeLimit.truncated"] = tl[i]
            else:
                info.update(end)
            info["terminal_observation"] = venv.observations[i].copy()
        for i, reset_info in zip(index, venv.reset_rows(index), strict=True):
            self.reset_infos[i] = reset_info

    def _end_keys_first(self) -> bool:
        """Whether the end-of-episode keys go before ``TimeLimit.truncated`` in ``infos[i]``."""
        return self.step_info

    def close(self) -> None:
        """Close the vector env (SB3 ``VecEnv`` API)."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Per sub-env: the attributes of ``per_env`` and those set by ``set_attr``; otherwise the
        attribute of the vector env's single env, shared by all."""
        idx = list(self._get_indices(indices))
        if attr_name in self.per_env:
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in idx]
        out = []
        for i in idx:
            if attr_name in self._user_attrs[i]:
                out.append(self._user_attrs[i][attr_name])
            else:
                out.append(getattr(self.venv.single_env, attr_name))
        return out

    def _is_configuration(self, attr_name: str) -> bool:
        """Whether ``attr_name`` is part of the env's configuration or state (not settable)."""
        return attr_name in self.per_env or hasattr(self.venv.single_env, attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Store a new attribute per sub-env. The env's own attributes (its configuration and
        state) are read-only: they were compiled into the vector env at construction."""
        if self._is_configuration(attr_name):
            raise AttributeError(
                f"{show(attr_name)} is part of the env's configuration or state and cannot be set "
                f"on a running {type(self).__name__}{self._set_attr_hint}"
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
            f"{type(self).__name__} supports env_method 'reset', 'get_wrapper_attr', 'render' "
            f"and 'close', got {show(method_name)}"
        )

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:  # fmt: skip
        """False for every sub-env: the sub-envs are rows of one vector env (SB3 ``VecEnv`` API)."""
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        """None per sub-env: the vector env does not render (SB3 ``VecEnv`` API)."""
        return [None] * self.num_envs


def registered_spec(env_id: str, entry_point: str, kind: str) -> gym.envs.registration.EnvSpec:
    """The spec of the registered id ``env_id`` (``"fpb_env:"`` prefix allowed), refused by name
    unless its entry point is ``entry_point`` (the env class ``kind``)."""
    import fpb_env  # noqa: F401  (registers the ids)

    spec = gym.spec(env_id.removeprefix("fpb_env:"))
    if spec.entry_point != entry_point:
        raise ValueError(f"{show(env_id)} is not an {kind} id (entry point {show(spec.entry_point)})")
    return spec
