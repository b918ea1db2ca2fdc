"""Stable-Baselines3 ``VecEnv`` over the bidirectional vector env (needs ``stable-baselines3``).

:class:`FPBBridge2DSB3VecEnv` steps ``n_envs`` bidirectional bridges through
:class:`fpb_env.envs.vector2d_env.FPBBridge2DVectorEnv` with SB3's own ``VecEnv`` semantics, those
of ``DummyVecEnv`` of ``FPBBridge2DEnv``: an episode that ends is reset in the same step, its
last observation goes to ``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]``
is ``truncated and not terminated``, ``dones`` is ``terminated or truncated``, rewards are
float32, and ``seed(s)`` seeds sub-env ``i`` with ``s + i`` at the next ``reset()``. The results
equal ``DummyVecEnv`` of ``FPBBridge2DEnv`` env by env (same seeds, same actions).

The ``VecEnv`` methods are those of the 1-D adapter (:class:`fpb_env.envs._sb3_rows.RowsSB3VecEnv`,
on the 2-D vector env's ``reset_rows`` / ``advance``); this module says which attributes are per
sub-env and keeps the 2-D adapter's own info key order and ``close``.
"""

from __future__ import annotations

from typing import Any

from ..model import _validate as check
from ._env2d_core import STEP_KEYS
from ._sb3_rows import RowsSB3VecEnv, registered_spec
from .vector2d_env import FPBBridge2DVectorEnv


class FPBBridge2DSB3VecEnv(RowsSB3VecEnv):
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

    per_env = ("ground_motion", "np_random", "elapsed_steps")
    _set_attr_hint = ""

    def __init__(self, n_envs: int = 1, *, max_episode_steps: int | None = None, **env_kwargs: Any) -> None:
        n_envs = check.integer("n_envs", n_envs, low=1)
        super().__init__(FPBBridge2DVectorEnv(n_envs, max_episode_steps=max_episode_steps, **env_kwargs), STEP_KEYS)

    def _end_keys_first(self) -> bool:
        """False: ``peaks`` follows ``TimeLimit.truncated`` in the 2-D adapter's infos."""
        return False

    def _is_configuration(self, attr_name: str) -> bool:
        """The per-sub-env names, ``render_mode``, and the vector env's own attributes."""
        return attr_name in (*self.per_env, "render_mode") or hasattr(self.venv, attr_name)

    def close(self) -> None:
        """Nothing to release."""


def make_sb3_vec_env2d(env_id: str = "fpb_env/FPBBridge2D-v0", n_envs: int = 1, seed: int | None = None,
                       **overrides: Any) -> FPBBridge2DSB3VecEnv:  # fmt: skip
    """An ``FPBBridge2DSB3VecEnv`` of a registered bidirectional id (its kwargs and
    ``max_episode_steps``, as ``make_vec_env`` would), seeded as ``make_vec_env(id, n_envs, seed)``
    seeds (sub-env ``i`` gets ``seed + i`` at the first ``reset()``); ``overrides`` replace the
    id's kwargs (e.g. ``ground_motions="synthetic"``)."""
    from fpb_env.registration import ENV2D_ENTRY_POINT

    spec = registered_spec(check.text("env_id", env_id), ENV2D_ENTRY_POINT, "FPBBridge2DEnv")
    env = FPBBridge2DSB3VecEnv(n_envs, max_episode_steps=spec.max_episode_steps, **{**spec.kwargs, **overrides})
    env.seed(seed)
    return env
