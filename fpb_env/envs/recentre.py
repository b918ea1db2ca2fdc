"""The re-centring task's env (``fpb_env/FPBBridgeRecentre-v0``): the benchmark reward plus the
residual bearing displacement at the window's end.

:class:`FPBBridgeRecentreEnv` is :class:`~fpb_env.envs.bridge_env.FPBBridgeEnv` (the same
dynamics, observation and step rewards, bit for bit) whose last step of an episode also pays
``-D_r / (3 D_r,lim)``: ``D_r`` the largest bearing sliding ``|DB - DP|`` over the bearings at the
episode's last step (``SimulationResult.residual_bearing_displacement``, from the same float64
state), ``D_r,lim`` = :data:`fpb_env.benchmark.tasks.RESIDUAL_LIMIT`. With ``reward="benchmark"``
the float64 return is then minus :func:`fpb_env.benchmark.tasks.recentre_score`
(``tests/test_recentre_task.py``). Any other reward is refused: the identity is the point.

The id has no native vector entry point (``gymnasium.make_vec`` steps copies of this env): the
native vector env would step the same dynamics but pay the v1 return without the residual term.
The batched evaluation (``run_batch``) runs the dynamics natively and scores the task from the
measures (``residual_bearing_disp``), so it needs none. Its episodes' ``ret`` and ``score`` are
the native vector env's, hence v1's (without the residual term): score the task with
``fpb_env.benchmark.tasks.TASKS[id].score(episode.measures, refs)``, as ``agents.headroom``,
``agents.learn`` and ``fpb-env compare --task`` do.

Units: SI (m).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..benchmark.tasks import RESIDUAL_LIMIT
from .bridge_env import FPBBridgeEnv


class FPBBridgeRecentreEnv(FPBBridgeEnv):
    """``FPBBridgeEnv`` whose return also counts the residual bearing displacement (module doc).

    Parameters
    ----------
    **kwargs
        As :class:`FPBBridgeEnv`; ``reward`` must be ``"benchmark"`` (the registration's).
    """

    def __init__(self, **kwargs: Any) -> None:
        reward = kwargs.get("reward", "dense")
        if reward != "benchmark":
            raise ValueError(f"FPBBridgeRecentreEnv needs reward='benchmark' (its return is minus the task's "
                             f"criterion), got reward={reward!r}")  # fmt: skip
        super().__init__(**kwargs)
        m = self.model
        n_p = m.spec.n_piers
        # sliding DB_i - DP_i of every bearing, as rows on the physical displacements
        self._slide_rows = np.array([m.output_row(f"DB{i + 1}") - m.output_row(f"DP{i + 1}") for i in range(n_p)])

    def residual_bearing_displacement(self) -> float:
        """The largest bearing sliding ``|DB - DP|`` [m] over the bearings at the episode's current last step."""
        rows = self._k * self.substeps  # the last row of the episode's history
        z = self._X[rows, : self.model.n_dof]
        return float(np.abs(self._slide_rows @ z).max()) if self._slide_rows.size else 0.0

    def step(self, action):
        """``FPBBridgeEnv.step``; the episode's last step also pays ``-D_r / (3 D_r,lim)``."""
        obs, reward, terminated, truncated, info = super().step(action)
        if terminated or truncated:
            d_r = self.residual_bearing_displacement()
            info["residual_bearing_disp"] = d_r
            reward = float(reward) - d_r / (3.0 * RESIDUAL_LIMIT)
        return obs, reward, terminated, truncated, info
