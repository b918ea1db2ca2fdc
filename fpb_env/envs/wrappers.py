"""Wrappers for :class:`fpb_env.envs.FPBBridgeEnv`.

``DiscreteLevels`` turns the continuous ``Box(-1, 1)`` action into a ``Discrete(k)`` choice of
levels, for DQN and other discrete-action agents. Levels are normalised levels ``s`` in [0, 1]
(the env's action is ``a = 2 s - 1``): for the abutment device ``s`` is the fraction of the
device capacity (0 = roller/off, 1 = held/on); for the bearings it spans
``friction_multiplier_range``.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..model._validate import show as _show


class DiscreteLevels(gym.ActionWrapper):
    """``Discrete(k)`` actions, each a fixed level of the wrapped env's controls.

    Parameters
    ----------
    env : gymnasium.Env
        An env with a ``Box(-1, 1, (n_act,))`` action space.
    levels : int or sequence
        An int ``k >= 2``: ``k`` evenly spaced levels ``0, 1/(k-1), ..., 1`` applied to every
        action entry. A sequence: explicit levels in [0, 1], each a scalar (applied to every
        entry) or a sequence of ``n_act`` values (one per entry), e.g. ``[0.0, 1.0]`` for
        off/on.

    Examples
    --------
    >>> import gymnasium, fpb_env
    >>> env = DiscreteLevels(gymnasium.make("fpb_env/FPBBridge-v0"), levels=[0.0, 1.0])
    >>> env.action_space
    Discrete(2)
    """

    def __init__(self, env: gym.Env, levels: int | Sequence = 2) -> None:
        super().__init__(env)
        box = env.action_space
        if not isinstance(box, spaces.Box) or box.shape is None or len(box.shape) != 1:
            raise TypeError(f"DiscreteLevels needs a 1-D Box action space, got {_show(box)}")
        n_act = box.shape[0]
        if isinstance(levels, (int, np.integer)) and not isinstance(levels, bool):
            if levels < 2:
                raise ValueError(f"levels must be >= 2, got {_show(levels)}")
            table = np.repeat(np.linspace(0.0, 1.0, int(levels))[:, None], n_act, axis=1)
        else:
            try:
                rows = [np.broadcast_to(np.asarray(lv, dtype=float), (n_act,)) for lv in levels]
            except (TypeError, ValueError):
                raise ValueError(
                    f"levels must be an int or a sequence of scalars or length-{n_act} rows, "
                    f"got {_show(levels)}"
                ) from None
            if not rows:
                raise ValueError("levels must not be empty")
            table = np.array(rows)
        if not np.all(np.isfinite(table)) or table.min() < 0.0 or table.max() > 1.0:
            raise ValueError(f"levels must lie in [0, 1], got {_show(levels)}")
        self.levels = table
        self._actions = (2.0 * table - 1.0).astype(np.float32)
        self.action_space = spaces.Discrete(len(table))

    def action(self, action: int) -> np.ndarray:
        """The Box action of level index ``action``."""
        i = int(action)
        if not 0 <= i < len(self._actions):
            raise ValueError(f"action must be in [0, {len(self._actions)}), got {_show(action)}")
        return self._actions[i].copy()
