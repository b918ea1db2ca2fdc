"""Gymnasium environment: semi-active control of the bridge shaken in both horizontal directions.

A thin adapter over the lead's :class:`fpb_env.biaxial.Stepper2D` (the coupled bidirectional
bearings): every ``control_dt`` the action sets the levels of the two abutment devices (and,
with ``action="devices+friction"``, an isotropic bearing-friction multiplier), the stepper takes
``substeps`` exact steps, and the shared ``Env2DCore`` (``_env2d_core``) measures the substeps,
folds the running resultant peaks and returns the observation, the reward and the info. The
page of the env is ``_env2d_doc.ENV2D_DOC``; its native vector version is
:class:`fpb_env.envs.vector2d_env.FPBBridge2DVectorEnv` (bit-equal on the same seeds).

Units: SI internally; ``info`` reports kN and cm with a suffix. Directions: x longitudinal
(along the deck), y transverse. Observations float32, the simulator float64.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ._env2d_config import Env2DConfig
from ._env2d_core import STEP_KEYS, Env2DCore
from ._env2d_doc import ENV2D_DOC


class FPBBridge2DEnv(gym.Env):  # noqa: D101  (the page is _env2d_doc.ENV2D_DOC)
    __doc__ = ENV2D_DOC

    metadata = {"render_modes": [], "render_fps": 50}

    def __init__(
        self,
        action: str = "devices",
        bridge: Any = None,
        ground_motions: Any = "synthetic",
        pga_range_g: tuple[float, float] | None = (0.1, 0.8),
        incidence_deg: float | None = None,
        synthetic_duration: float = 20.0,
        synthetic_site: str = "firm",
        tail_duration: float = 10.0,
        control_dt: float = 0.02,
        dt: float = 0.005,
        friction_multiplier_range: tuple[float, float] = (0.5, 4.0),
        actuator_tau: float = 0.02,
        shear_scale: float | None = None,
        disp_scale: float = 0.2,
        force_scale: float | None = None,
        displacement_capacity: float = 0.6,
        termination_penalty: float = 1000.0,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode must be None (FPBBridge2DEnv does not render), got {render_mode!r}")
        kwargs = dict(locals())
        for key in ("self", "render_mode", "__class__"):
            kwargs.pop(key, None)
        self._init_core(Env2DCore(Env2DConfig.resolve(**kwargs)))

    @classmethod
    def from_core(cls, core: Env2DCore) -> FPBBridge2DEnv:
        """An env on the configuration of an existing ``Env2DCore`` (not its state)."""
        env = cls.__new__(cls)
        env._init_core(Env2DCore(core.config))
        return env

    def _init_core(self, core: Env2DCore) -> None:
        from ..biaxial import Stepper2D

        self.core = core
        self.config = c = core.config
        self.render_mode = None
        self.model = c.model
        self.sim_dt, self.control_dt, self.substeps = c.dt, c.control_dt, c.substeps
        self.metadata = {**type(self).metadata, "render_fps": max(1, round(1.0 / c.control_dt))}
        self.action_space = core.action_space
        self.observation_space = core.observation_space
        #: name of each observation entry, and the physical scale it is divided by (SI)
        self.observation_labels = core.observation_labels
        self.observation_scales = core.observation_scales
        self.stepper = Stepper2D(c.model, c.dt, max_block=c.substeps)
        mp = core.maps
        self._level = mp.level0[None].copy()
        self._a_prev = mp.a0[None].copy()
        self._pk = np.zeros((1, core.n_pk))
        self._cap = np.zeros((1, c.substeps, core.q))
        self._S = np.zeros((c.substeps, core.n_s))
        self._inv = np.zeros((1, 3))
        self._ag = np.zeros((1, 2))
        self._k, self._n_ctrl, self._done = 0, 0, True
        self.ground_motion = None  # the episode's (scaled) GroundMotionPair
        self.incidence_deg: float | None = None

    @property
    def dt(self) -> float:
        """The control step [s] (``control_dt``)."""
        return self.control_dt

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: draw (or take from ``options``) a record pair, a PGA and an angle."""
        super().reset(seed=seed)
        core = self.core
        d = core.draw(self.np_random, core.check_options(options))
        self._done = True  # until the episode has started (the references may raise)
        self._inv[0] = core.inverse(d)
        self.ground_motion, self.incidence_deg = d.pair, d.incidence_deg
        self._ag, self._n_ctrl = d.ag, d.n_ctrl
        self.stepper.reset(tuple(d.ag[0]))
        mp = core.maps
        self._level[0], self._a_prev[0], self._pk[:] = mp.level0, mp.a0, 0.0
        self._k, self._done = 0, False
        return core.initial_obs(d.ag[0]), core.reset_info(d)

    def step(self, action):
        """Hold the action for ``control_dt``: (obs, reward, terminated, truncated, info)."""
        if self._done:
            raise RuntimeError("the episode has ended (or never started): call reset()")
        core = self.core
        a = core.checked_actions(action, (core.n_act,))
        core.capacities(a, self._level, self._cap)
        sub = self.substeps
        off = self._k * sub
        ag = self._ag[off + 1 : off + 1 + sub]
        st = self.stepper
        st.advance(ag, self._cap[0])
        S = core.pack(st.Z[:sub], st.F[:sub], ag, self._S)
        step_max = core.quantities(S).max(axis=0, keepdims=True)
        self._k += 1
        self._a_prev[:] = a
        reward, done, info = core.finish(step_max, self._pk, self._inv, np.array([self._k]),
                                         np.array([self._n_ctrl]))  # fmt: skip
        obs = core.observe(S[sub - 1 :], st.S[sub - 1 : sub], self._a_prev, self._pk, self._level)[0]
        out = dict(zip(STEP_KEYS, info[:, 0].tolist(), strict=True))
        terminated = bool(done[0])
        if terminated:
            self._done = True
            out["peaks"] = core.peaks(self._pk[0])
        return obs, float(reward[0]), terminated, False, out

    def episode_result(self) -> dict[str, Any]:
        """The episode so far (or the one that ended): ``peaks`` (as ``info["peaks"]``, kN and
        cm), ``criterion_peaks`` (the resultant pier shear [N], bearing sliding [m] and device
        force [N] of the criterion), ``terms`` (each over its reference, ``[VP / VP_iso,
        DB / DB_iso, F / F_hinged]``) and ``score`` (their mean: minus the return, without a
        capacity termination), ``ground_motion`` and ``incidence_deg``."""
        if self.ground_motion is None:
            raise RuntimeError("no episode yet: call reset()")
        M = self.core.criterion_peaks(self._pk)[0]
        terms = M * self._inv[0]
        return {"peaks": self.core.peaks(self._pk[0]), "criterion_peaks": M.tolist(), "terms": terms.tolist(),
                "score": float(terms.sum() / terms.size), "ground_motion": self.ground_motion.name,
                "incidence_deg": self.incidence_deg}  # fmt: skip
