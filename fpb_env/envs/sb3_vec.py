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

from collections.abc import Mapping
from typing import Any

from .._compiled.layout import INFO_KEYS
from ..model._validate import show as _show
from ._config import _bool
from ._sb3_rows import RowsSB3VecEnv, registered_spec
from ._vec_rows import _positive_int
from .vector_env import FPBBridgeVectorEnv


class FPBBridgeSB3VecEnv(RowsSB3VecEnv):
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

    per_env = ("ground_motion", "np_random", "elapsed_steps", "n_steps", "render_mode")

    def __init__(self, n_envs: int = 1, *, step_info: bool = True,
                 max_episode_steps: int | None = None, **env_kwargs: Any) -> None:  # fmt: skip
        step_info = _bool("step_info", step_info)
        n_envs = _positive_int("n_envs", n_envs)  # by its own name, not the vector env's num_envs
        venv = FPBBridgeVectorEnv(n_envs, max_episode_steps=max_episode_steps, **env_kwargs)
        super().__init__(venv, INFO_KEYS, step_info)
        self.metadata = {**self.metadata, "render_fps": self.venv.metadata["render_fps"]}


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
        spec = registered_spec(id_or_kwargs, "fpb_env.envs.bridge_env:FPBBridgeEnv", "FPBBridgeEnv")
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
