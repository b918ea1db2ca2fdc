"""Native Gymnasium vector env of the bidirectional bridge: N bridges on one ``BatchStepper2D``.

:class:`FPBBridge2DVectorEnv` is ``num_envs`` copies of
:class:`fpb_env.envs.bridge2d_env.FPBBridge2DEnv` (same keyword arguments, spaces, observation,
reward and episode end), whose bridges step together in the lead's
:class:`fpb_env.biaxial.BatchStepper2D` (one compiled call per substep for all of them; the
substep's states give the running peaks). The capacities, measurement and reward are the shared
``Env2DCore``'s, row-batched and independent of N (``_env2d_core.row_products``), so sub-env
``i`` gives the same observations, rewards, flags and infos as ``FPBBridge2DEnv`` reset with
seed ``seed + i``, bit for bit (``tests/test_env_2d.py``).

Units and signs as in :mod:`fpb_env.envs.bridge2d_env`; observations float32, rewards float64.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._threads import openmp_wait_defaults
from ..model import _validate as check
from ..model._validate import show
from ._env2d_config import Env2DConfig
from ._env2d_core import STEP_KEYS, Env2DCore

openmp_wait_defaults()  # as vector_env: numba's OpenMP workers sleep between the per-substep regions

MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


class FPBBridge2DVectorEnv(VectorEnv):
    r"""``num_envs`` copies of :class:`FPBBridge2DEnv`, stepped together by one ``BatchStepper2D``.

    ## Arguments

    | argument | default | description |
    | --- | --- | --- |
    | ``num_envs`` | 1 | number of sub-envs N (>= 1) |
    | ``autoreset_mode`` | ``AutoresetMode.NEXT_STEP`` | ``NEXT_STEP`` or ``SAME_STEP`` |
    | ``max_episode_steps`` | None | truncate at this many steps, as ``TimeLimit`` |
    | ``render_mode`` | None | None only |
    | all others | | as :class:`FPBBridge2DEnv` (same names, defaults and checks) |

    ## Seeding, autoreset and infos

    As ``SyncVectorEnv`` of ``FPBBridge2DEnv``: ``reset(seed=s)`` seeds sub-env ``i`` with
    ``s + i`` (a list: one seed, or None, per sub-env); each sub-env draws its episodes from its
    own generator. ``NEXT_STEP``: the step after a sub-env ends resets it (its action ignored,
    reward 0, flags False, its reset info). ``SAME_STEP``: it is reset in the step it ends; the
    last observation is in ``info["final_obs"]``, its info in ``info["final_info"]``. Infos are
    dicts of arrays with ``"_key"`` masks (``VectorEnv._add_info``); ``info["peaks"]`` for the
    sub-envs whose episode ended. ``options`` of ``reset`` are ``FPBBridge2DEnv``'s plus
    ``"reset_mask"`` (a bool array of the sub-envs to reset).

    ## Methods for adapters

    ``reset_rows(index, seeds, options)`` (reset some sub-envs; their reset infos),
    ``advance(actions)`` (one control step of every sub-env; the number that ended),
    ``end_info(i)``, ``criterion_peaks(i)`` and the live arrays ``observations``, ``rewards``, ``terminations``,
    ``truncations``, ``info_rows`` (``STEP_KEYS`` by ``num_envs``): the SB3 adapter
    (``fpb_env.envs.sb3_vec2d``) runs on these.
    """

    metadata = {"render_modes": [], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, render_mode: str | None = None,
                 **kwargs: Any) -> None:  # fmt: skip
        from ..biaxial import BatchStepper2D

        N = check.integer("num_envs", num_envs, low=1)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in MODES:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in MODES]}, got {show(autoreset_mode)}")
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for the vector env, got {show(render_mode)}")
        self.max_episode_steps = None if max_episode_steps is None else check.integer(
            "max_episode_steps", max_episode_steps, low=1)  # fmt: skip
        self.core = core = Env2DCore(Env2DConfig.resolve(**kwargs))
        self.config = c = core.config
        self.env_kwargs = dict(kwargs)
        self.num_envs, self.autoreset_mode, self.render_mode = N, mode, None
        self.metadata = {**type(self).metadata, "render_fps": max(1, round(1.0 / c.control_dt)),
                         "autoreset_mode": mode}  # fmt: skip
        self.single_observation_space, self.single_action_space = core.observation_space, core.action_space
        self.observation_space = batch_space(core.observation_space, N)
        self.action_space = batch_space(core.action_space, N)
        self.control_dt, self.sim_dt, self.substeps, self.model = c.control_dt, c.dt, c.substeps, c.model
        self.observation_labels = core.observation_labels
        self.stepper = BatchStepper2D(c.model, c.dt, N)
        mp = core.maps
        self._rngs = [seeding.np_random()[0] for _ in range(N)]
        self._level = np.tile(mp.level0, (N, 1))
        self._a_prev = np.tile(mp.a0, (N, 1))
        self._pk = np.zeros((N, core.n_pk))
        self._inv = np.zeros((N, 3))
        self._k = np.zeros(N, dtype=np.int64)
        self._n_ctrl = np.ones(N, dtype=np.int64)
        self._ag = np.zeros((N, 1, 2))
        self._cap = np.zeros((N, c.substeps, core.q))
        self._S = np.zeros((N, core.n_s))
        self._rows = np.arange(N)
        self.ground_motions: list[Any] = [None] * N
        self.observations = np.zeros((N, core.n_obs), dtype=np.float32)
        self.rewards = np.zeros(N)
        self.terminations = np.zeros(N, dtype=bool)
        self.truncations = np.zeros(N, dtype=bool)
        self.info_rows = np.zeros((len(STEP_KEYS), N))
        self._done = np.ones(N, dtype=bool)  # ended (or never started)
        self._autoreset = np.zeros(N, dtype=bool)
        self._single_env = None

    @property
    def dt(self) -> float:
        """The control step [s] (``control_dt``)."""
        return self.control_dt

    @property
    def n_done(self) -> int:
        """Sub-envs whose episode has ended (or never started)."""
        return int(self._done.sum())

    # --- rows ---------------------------------------------------------------------------------
    def check_options(self, options: Any) -> dict[str, Any]:
        """``FPBBridge2DEnv``'s reset options, checked."""
        return self.core.check_options(options)

    def reset_rows(self, index: list[int], seeds: list[int | None] | None = None,
                   options: dict[str, Any] | None = None) -> list[dict[str, Any]]:  # fmt: skip
        """Reset the sub-envs ``index`` (seeding those with a seed); their reset infos."""
        core, options = self.core, options or {}
        draws = []
        for j, i in enumerate(index):
            seed = None if seeds is None else seeds[j]
            if seed is not None:
                self._rngs[i] = seeding.np_random(seed)[0]
            draws.append(core.draw(self._rngs[i], options))
        self._done[index] = True  # until each has started (the references may raise)
        inv = [core.inverse(d) for d in draws]
        longest = max(d.ag.shape[0] for d in draws) + self.substeps
        if longest > self._ag.shape[1]:
            grown = np.zeros((self.num_envs, longest + longest // 4, 2))
            grown[:, : self._ag.shape[1]] = self._ag
            self._ag = grown
        mp = core.maps
        for i, d, w in zip(index, draws, inv, strict=True):
            self._ag[i] = 0.0
            self._ag[i, : d.ag.shape[0]] = d.ag
            self._inv[i], self._level[i], self._a_prev[i], self._pk[i] = w, mp.level0, mp.a0, 0.0
            self._k[i], self._n_ctrl[i] = 0, d.n_ctrl
            self.ground_motions[i] = d.pair
            self.observations[i] = core.initial_obs(d.ag[0])
        self.stepper.reset(list(index), np.array([d.ag[0] for d in draws]))
        self._done[index] = False
        self._autoreset[index] = False
        return [core.reset_info(d) for d in draws]

    def advance(self, a: np.ndarray) -> int:
        """One control step of every sub-env under the clipped actions ``a`` (N, n_act) (rows
        that have ended step too, harmlessly, until they are reset); fills the live arrays and
        returns the number of episodes that ended."""
        core, st, sub = self.core, self.stepper, self.substeps
        core.capacities(a, self._level, self._cap)
        off = self._k * sub
        last = self._ag.shape[1] - 1
        step_max = None
        for j in range(sub):
            ag = self._ag[self._rows, np.minimum(off + j + 1, last)]
            st.advance(ag[:, None, :], np.ascontiguousarray(self._cap[:, j : j + 1]))
            S = core.pack(st.z, st.f, ag, self._S)
            qv = core.quantities(S)
            step_max = qv if step_max is None else np.maximum(step_max, qv)
        self._k += 1
        self._a_prev[:] = a
        reward, term, info = core.finish(step_max, self._pk, self._inv, self._k, self._n_ctrl)
        self.observations[:] = core.observe(self._S, st.status, self._a_prev, self._pk, self._level)
        trunc = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            trunc = ~term & (self._k >= self.max_episode_steps)
        stale = self._done
        self.rewards[:] = np.where(stale, 0.0, reward)
        self.terminations[:] = term & ~stale
        self.truncations[:] = trunc & ~stale
        self.info_rows[:] = info
        ended = self.terminations | self.truncations
        self._done |= ended
        return int(ended.sum())

    def end_info(self, i: int) -> dict[str, Any]:
        """The end-of-episode info of sub-env ``i`` (its peaks)."""
        return {"peaks": self.core.peaks(self._pk[i])}

    def criterion_peaks(self, i: int) -> np.ndarray:
        """The criterion's running peaks ``M`` (3,) of sub-env ``i``: the resultant pier shear
        [N], bearing sliding [m] and device force [N] (``Env2DCore.criterion_peaks``)."""
        return self.core.criterion_peaks(self._pk[i : i + 1])[0]

    def check_actions(self, actions: Any) -> np.ndarray:
        """``actions`` as the ``(num_envs, n_act)`` array the rows step, refused by name otherwise."""
        return self.core.checked_actions(actions, (self.num_envs, self.core.n_act))

    def _step_infos(self, rows: np.ndarray) -> dict[str, Any]:
        infos: dict[str, Any] = {}
        if not rows.any():  # as SyncVectorEnv: no step keys when no sub-env stepped
            return infos
        for key, vals in zip(STEP_KEYS, self.info_rows, strict=True):
            infos[key], infos["_" + key] = np.where(rows, vals, 0.0), rows.copy()
        return infos

    # --- Gymnasium API ------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:  # fmt: skip
        """Reset every sub-env (or those of ``options["reset_mask"]``); see the class doc."""
        N = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * N
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(N)]
        else:
            seeds = list(seed)
            if len(seeds) != N:
                raise ValueError(f"a list of seeds must have num_envs={N} entries, got {len(seeds)}")
        options = {} if options is None else dict(options)
        mask = options.pop("reset_mask", None)
        if mask is not None and (not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (N,)
                                 or not mask.any()):  # fmt: skip
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({N},) selecting at least one "
                             f"sub-env, got {show(mask)}")  # fmt: skip
        options = self.check_options(options)
        index = list(range(N)) if mask is None else np.flatnonzero(mask).tolist()
        infos: dict[str, Any] = {}
        for i, info in zip(index, self.reset_rows(index, [seeds[i] for i in index], options), strict=True):
            infos = self._add_info(infos, info, i)
        return self.observations.copy(), infos

    def step(self, actions: Any):
        """Step every sub-env: (obs, rewards, terminations, truncations, infos)."""
        a = self.check_actions(actions)
        resetting = self._autoreset.copy()
        if (self._done & ~resetting).any():
            raise RuntimeError("call reset() before step()")
        self._done |= resetting  # their step is discarded
        n_ended = self.advance(a)
        reward, term, trunc = self.rewards.copy(), self.terminations.copy(), self.truncations.copy()
        ended = term | trunc
        same = self.autoreset_mode == AutoresetMode.SAME_STEP
        infos = self._step_infos(~resetting & ~ended if same else ~resetting)
        if same and n_ended:
            final = self._step_infos(ended)
            final_obs = np.full(self.num_envs, None, dtype=object)
            index = np.flatnonzero(ended).tolist()
            for i in index:
                final_obs[i] = self.observations[i].copy()
                final = self._add_info(final, self.end_info(i), i)
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"], infos["_final_info"] = final, ended.copy()
            for i, info in zip(index, self.reset_rows(index), strict=True):
                infos = self._add_info(infos, info, i)
            return self.observations.copy(), reward, term, trunc, infos
        for i in np.flatnonzero(ended).tolist():
            infos = self._add_info(infos, self.end_info(i), i)
        index = np.flatnonzero(resetting).tolist()
        if index:
            for i, info in zip(index, self.reset_rows(index), strict=True):
                infos = self._add_info(infos, info, i)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._autoreset |= ended
        return self.observations.copy(), reward, term, trunc, infos

    def render(self) -> None:
        """Not supported (``render_mode=None`` only)."""
        return None

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Per sub-env values: ``ground_motion``, ``np_random``, ``elapsed_steps``; any other name
        is the shared attribute of an ``FPBBridge2DEnv`` of the same configuration."""
        if name == "ground_motion":
            return tuple(self.ground_motions)
        if name == "np_random":
            return tuple(self._rngs)
        if name == "elapsed_steps":
            return tuple(self._k.tolist())
        return (getattr(self.single_env, name),) * self.num_envs

    @property
    def single_env(self):
        """An ``FPBBridge2DEnv`` of the same configuration (built on first use; not stepped)."""
        if self._single_env is None:
            from .bridge2d_env import FPBBridge2DEnv

            self._single_env = FPBBridge2DEnv.from_core(self.core)
        return self._single_env
