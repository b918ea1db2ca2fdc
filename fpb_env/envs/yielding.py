"""The yielding-pier task's env (``fpb_env/FPBBridgeYield-v0``): the abutment device on the paper
bridge with non-ductile yielding piers, the benchmark reward plus the piers' damage at the
episode's end.

:class:`FPBBridgeYieldEnv` is :class:`~fpb_env.envs.bridge_env.FPBBridgeEnv` (the same dynamics,
observation and step rewards, bit for bit, as ``FPBBridge-v1`` given the same ``bridge``) whose
last step of an episode also pays

    -(max(mu - 1, 0) / (mu_lim - 1) + theta_r / theta_r,lim) / 3

with ``mu`` the peak displacement ductility demand over the hinged piers (the kernel's running
peak of ``|DP_i|`` on the simulation substeps over ``Delta_y,i``: the batched measures'
``pier_ductility``, bit for bit the same peak) and ``theta_r`` the residual drift ratio, the
largest ``|DP_i| / h_i`` at the episode's last step (the measures' ``residual_drift_ratio``);
the limits are :data:`fpb_env.benchmark.tasks.DUCTILITY_LIMIT` and
:data:`~fpb_env.benchmark.tasks.DRIFT_LIMIT` (their sources are in that module). With
``reward="benchmark"`` the float64 return is then minus :func:`fpb_env.benchmark.tasks.yield_score`
against the references of the env's own (hinged-pier) bridge (``tests/test_yield_task.py``).
Any other reward, and a bridge without pier hinges, are refused: the identity is the point.

The id has no native vector entry point (``gymnasium.make_vec`` steps copies of this env): the
native vector env would step the same dynamics but pay the v1 return without the damage terms.
``run_batch`` on the id runs the dynamics natively (its registration's kwargs, the hinged
bridge included) and the task is scored from the measures. Its episodes' ``ret`` and ``score``
are the native vector env's, hence v1's (without the damage terms): score the task with
``fpb_env.benchmark.tasks.TASKS[id].score(episode.measures, refs)``, as ``agents.headroom``,
``agents.learn`` and ``fpb-env compare --task`` do.

## Version History

* v0: initial release (issue 22): ``control="abutment"``, the v1 kwargs (benchmark reward,
  observed peaks, 0.02 s actuator lag) and ``bridge={"pier_hinge": "non_ductile"}`` (both piers
  on :func:`fpb_env.model.presets.column_preset` ``"non_ductile"``: EPP hinges, so the hinge
  state -- plastic rotations and the peak ductility so far -- is observed too); the terminal
  damage terms above with ``mu_lim = 1.5`` and ``theta_r,lim = 1 %``.

Units: SI (m); ductility and drift ratio [-].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._compiled.layout import PEAK_DP
from ..benchmark.tasks import damage_terms
from ._hinge_obs import hinged_piers, yield_displacements
from .bridge_env import FPBBridgeEnv


class FPBBridgeYieldEnv(FPBBridgeEnv):
    """``FPBBridgeEnv`` whose return also counts the piers' ductility demand and residual drift
    (module doc).

    Parameters
    ----------
    **kwargs
        As :class:`FPBBridgeEnv`; ``reward`` must be ``"benchmark"`` (the registration's) and the
        bridge must have pier hinges.
    """

    def __init__(self, **kwargs: Any) -> None:
        reward = kwargs.get("reward", "dense")
        if reward != "benchmark":
            raise ValueError(f"FPBBridgeYieldEnv needs reward='benchmark' (its return is minus the task's "
                             f"criterion), got reward={reward!r}")  # fmt: skip
        super().__init__(**kwargs)
        m = self.model
        self._hinged = np.array(hinged_piers(m), dtype=np.int64)
        if not self._hinged.size:
            raise ValueError("FPBBridgeYieldEnv needs a bridge with pier hinges (e.g. bridge={'pier_hinge': "
                             f"'non_ductile'}}), got a bridge without: bridge={kwargs.get('bridge')!r}")  # fmt: skip
        self._n_p = m.spec.n_piers
        self._dy = yield_displacements(m)[self._hinged]
        self._heights = np.array(m.spec.pier_heights, dtype=float)
        self._dp_rows = np.array([m.output_row(f"DP{i + 1}") for i in range(self._n_p)])

    def pier_ductility(self) -> float:
        """The peak displacement ductility demand [-] of the episode so far: max over the hinged
        piers of the running peak ``|DP_i|`` on the substeps over ``Delta_y,i``."""
        return float(np.max(self._peak[PEAK_DP * self._n_p + self._hinged] / self._dy))

    def residual_drift_ratio(self) -> float:
        """The largest ``|DP_i| / h_i`` [-] over the piers at the episode's current last step."""
        z = self._X[self._k * self.substeps, : self.model.n_dof]
        return float((np.abs(self._dp_rows @ z) / self._heights).max())

    def step(self, action):
        """``FPBBridgeEnv.step``; the episode's last step also pays the damage terms."""
        obs, reward, terminated, truncated, info = super().step(action)
        if terminated or truncated:
            mu, drift = self.pier_ductility(), self.residual_drift_ratio()
            info["pier_ductility"] = mu
            info["residual_drift_ratio"] = drift
            reward = float(reward) - damage_terms(mu, drift)
        return obs, reward, terminated, truncated, info
