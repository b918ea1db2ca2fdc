"""Agent-side action maps: how a policy's output becomes the env's action.

The env's action is a level ``s`` in [0, 1] per action entry, sent as ``a_env = 2 s - 1``
(``FPBBridgeEnv``: multiplier ``lo + s (hi - lo)``; for the abutment device ``s`` is the
capacity multiplier itself). :class:`LogLevelAction` lets the policy act on a log scale around a
tuned level instead:

    s = clip(center * 10 ** (decades * clip(a, -1, 1)), 0, 1)

so that the policy's zero output is the level ``center`` (a warm start at the best constant
level when SB3 initialises the action layer near zero, as PPO's orthogonal init with gain 0.01
does), ``a = -1`` is ``center / 10**decades`` and ``a = +1`` is ``center * 10**decades``
(clipped to 1). A step of the policy's output changes the level by a fixed ratio, which suits
the benchmark criterion: the levels that matter lie around 0.05-0.3, and the device's peak
force grows with the largest level an episode reaches.

The same map is a ``gymnasium.ActionWrapper`` (for single envs and rl-baselines3-zoo's
``env_wrapper``), a SB3 ``VecEnvWrapper`` (:meth:`LogLevelAction.vec`, for the native vector
env) and a plain function (:func:`log_level`, which :class:`agents.policy.RLPolicy` applies to
a loaded policy's predictions, so an evaluation sees env actions).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

# the map itself is the library's: load_policy applies it to a loaded policy's outputs
from fpb_env.benchmark.policy_maps import action_map_of, log_level  # noqa: F401  (re-exported)
from fpb_env.benchmark.policy_maps import check_log_level as _check


class LogLevelAction(gym.ActionWrapper):
    """Policy outputs on a log scale around the level ``center`` (see the module doc).

    Parameters
    ----------
    env : gymnasium.Env
        An fpb_env env (``Box(-1, 1)`` actions: ``a_env = 2 s - 1``).
    center : float
        The level of a zero policy output, in (0, 1] (e.g. the best constant level).
    decades : float
        Half the range of the map in decades of level (> 0).
    """

    def __init__(self, env: gym.Env, center: float = 0.1, decades: float = 1.0) -> None:
        super().__init__(env)
        self.center, self.decades = _check(center, decades)

    def action(self, action: np.ndarray) -> np.ndarray:
        """The env action of the policy output ``action``."""
        return log_level(action, self.center, self.decades)

    @staticmethod
    def vec(venv: Any, center: float = 0.1, decades: float = 1.0) -> Any:
        """The same map over a SB3 ``VecEnv`` (e.g. the native vector env's adapter)."""
        from stable_baselines3.common.vec_env import VecEnvWrapper

        c, d = _check(center, decades)

        class VecLogLevelAction(VecEnvWrapper):
            center, decades = c, d

            def reset(self):
                return self.venv.reset()

            def step_async(self, actions):
                self.venv.step_async(log_level(actions, c, d))

            def step_wait(self):
                return self.venv.step_wait()

        return VecLogLevelAction(venv)


#: agent-side action maps by class path (``env_wrapper`` entries), the wrappers of
#: :data:`fpb_env.benchmark.policy_maps.POLICY_ACTION_MAPS`
ACTION_MAPS = {"agents.action_maps.LogLevelAction": LogLevelAction}

