"""Native Gymnasium vector env: N bridges on friction pendulum bearings stepped in one call.

:class:`FPBBridgeVectorEnv` is ``num_envs`` independent copies of :class:`FPBBridgeEnv` (same
keyword arguments, same spaces, same observation, reward and episode end), stepped by one
compiled, thread-parallel call per vector step (``vec_kernel.vec_step``: action mapping, the
exact shear-balance steps, observation, reward and running peaks of every bridge). Sub-env ``i``
gives the same observations, rewards, flags and infos as ``FPBBridgeEnv`` reset with seed
``seed + i``, i.e. as ``gymnasium.vector.SyncVectorEnv`` of ``FPBBridgeEnv`` with the same
autoreset mode, bit for bit. No episode histories are kept (no ``episode_result``, no render).

Units and signs as in :mod:`fpb_env.envs.bridge_env`; observations float32, rewards float64.

Threads: ``numba.get_num_threads()`` workers step the bridges when ``parallel`` (N >=
``PARALLEL_MIN_ENVS``). Resets run their BLAS calls (the synthetic records' filter design) on
one thread (``threadpoolctl``, as ``fpb_env._threads``): otherwise OpenBLAS's worker threads spin-wait
after every reset and take a core from the stepping threads. Importing this module sets
``OMP_WAIT_POLICY=PASSIVE`` with ``GOMP_SPINCOUNT=20000`` unless either is set already
(``fpb_env._threads.openmp_wait_defaults``): numba's OpenMP workers then spin only briefly
between the per-step parallel regions, and sleep after that instead of spinning on. On a
shared machine an endlessly spinning worker loses its CPU and every region then waits for a
scheduler time slice (measured on the 2-core project machine beside two CPU hogs: 8 ms instead
of 0.45 ms per vector step at N = 256). It takes effect only before numba's first parallel
launch in the process.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from gymnasium import logger
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._compiled.vec_kernel import INFO_KEYS, N_OUT, THREAD_STRIDE, vec_step
from .._threads import _ctl as _blas_controller
from .._threads import openmp_wait_defaults
from ..motion.ground_motion import GroundMotion
from ._config import _nonneg, check_options, episode_steps, initial_obs, peaks_dict, pick_motion
from .bridge_env import FPBBridgeEnv

openmp_wait_defaults()

_MASK_KEYS = tuple("_" + key for key in INFO_KEYS)
NOISE_BLOCK = 64  # control steps of observation noise drawn at once per sub-env
PARALLEL_MIN_ENVS = 32  # fewer bridges step on one thread (measured break-even, loaded machine)
_NO_CAP = 2**62


class FPBBridgeVectorEnv(VectorEnv):
    r"""``num_envs`` copies of :class:`FPBBridgeEnv`, stepped together in compiled code.

    ## Arguments

    | argument | default | description |
    | --- | --- | --- |
    | ``num_envs`` | 1 | number of sub-envs N (>= 1) |
    | ``autoreset_mode`` | ``AutoresetMode.NEXT_STEP`` | ``NEXT_STEP``, ``SAME_STEP`` or ``DISABLED`` |
    | ``max_episode_steps`` | None | truncate at this many steps, as ``TimeLimit`` (1) |
    | ``render_mode`` | None | None only |
    | all others | | as :class:`FPBBridgeEnv` (same names, defaults and checks) |

    (1) ``gymnasium.make_vec`` passes the registration's safety cap (100 000 steps).

    ## Spaces

    ``single_observation_space`` and ``single_action_space`` are those of ``FPBBridgeEnv``;
    ``observation_space`` is ``Box(-inf, inf, (N, n_obs), float32)``, ``action_space``
    ``Box(-1, 1, (N, n_act), float32)``. Actions of shape ``(N, n_act)`` (or ``(N,)`` when
    ``n_act == 1``); any non-finite entry raises ``ValueError`` before anything is stepped,
    also in the row of a sub-env that this step resets (whose action is otherwise ignored).

    ## Seeding

    ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (a list gives one seed, or None, per
    sub-env), exactly as ``SyncVectorEnv``: each sub-env has its own ``np.random.Generator``
    (``seeding.np_random``) that draws its PGA, record (or synthetic record seed) and
    observation noise, at the first and at every later (auto)reset. ``options`` (the
    ``FPBBridgeEnv`` options, plus ``"reset_mask"``: a bool array of the sub-envs to reset)
    apply to every sub-env reset by that call. The observation noise is drawn
    ``NOISE_BLOCK`` steps ahead, but the generator's state is put back to the step-by-step one
    before every reset and by ``get_attr("np_random")``, so the streams are the same.

    ## Autoreset

    ``metadata["autoreset_mode"]`` is the mode chosen, ``NEXT_STEP`` by default (Gymnasium's
    default). ``NEXT_STEP``: the step after a sub-env terminates or truncates resets it, ignoring
    its action, and returns its first observation with reward 0, both flags False and its reset
    info. ``SAME_STEP``: a sub-env that ends is reset in the same step; the returned observation
    is the new episode's, the last one is in ``info["final_obs"]`` (object array) and its step
    info in ``info["final_info"]``. ``DISABLED``: reset ended sub-envs with
    ``reset(options={"reset_mask": mask})``; stepping one raises ``RuntimeError``.

    ## Info

    A dict of arrays of shape ``(N,)`` with boolean masks ``"_key"`` (Gymnasium's
    ``VectorEnv._add_info`` layout): every step key of ``FPBBridgeEnv`` (``time``,
    ``reward_shear``, ``reward_disp``, ``reward_force``, ``reward_action``,
    ``reward_termination``, ``pier_shear_kN``, ``deck_disp_cm``, ``device_force_kN``,
    ``abutment_force_kN``, ``max_sliding_cm``) for the sub-envs stepped, the reset keys
    (``ground_motion``, ``pga_g``, ``record_seed``, ``n_steps``, ``time``) for those reset, and
    ``info["peaks"]`` (a dict of arrays with masks: ``VP1`` ..., ``AR``, ``S1`` ..., ``FD``)
    for those whose episode ended this step.

    ## Attributes

    ``single_env`` (the ``FPBBridgeEnv`` whose configuration is stepped; not itself stepped),
    ``model``, ``control_dt``, ``sim_dt``, ``substeps``, ``observation_labels``,
    ``ground_motions`` (the current record of each sub-env), ``parallel`` (numba threads or
    the calling thread); ``get_attr(name)`` gives per sub-env values.
    """

    metadata = {"render_modes": [], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, render_mode: str | None = None,
                 **kwargs: Any) -> None:  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                f"got {autoreset_mode!r}"
            ) from None
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for the vector env, got {render_mode!r}")
        cap = None
        if max_episode_steps is not None:
            if isinstance(max_episode_steps, bool) or not isinstance(
                max_episode_steps, int | np.integer
            ) or max_episode_steps < 1:  # fmt: skip
                raise ValueError(
                    "max_episode_steps must be a positive integer or None, "
                    f"got {max_episode_steps!r}"
                )
            cap = int(max_episode_steps)
        self.single_env = env = FPBBridgeEnv(**kwargs)  # checks every argument, builds the model
        self.env_kwargs = dict(kwargs)
        N = self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.max_episode_steps = cap
        self.render_mode = None
        self.metadata = {**type(self).metadata, "render_fps": env.metadata["render_fps"],
                         "autoreset_mode": mode}  # fmt: skip
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(env.observation_space, N)
        self.action_space = batch_space(env.action_space, N)
        self.control_dt, self.sim_dt, self.substeps = env.control_dt, env.sim_dt, env.substeps
        self.model = env.model
        self.observation_labels = env.observation_labels
        #: step the bridges on numba's threads (else on the calling thread); may be changed
        self.parallel = N >= PARALLEL_MIN_ENVS
        self._setup(env, N, cap)

    # --- construction ---------------------------------------------------------------------
    def _setup(self, env: FPBBridgeEnv, N: int, cap: int | None) -> None:
        st = env.stepper
        m = self.model
        n2, q, sub = 2 * m.n_dof, m.n_friction, env.substeps
        qq = max(q, 1)
        self._n_act, self._n_obs, self._n_sensor = env.n_act, env._n_obs, env._n_sensor
        self._noise = env._noise
        prm = np.array([env._disp_cap, env._penalty, env.control_dt, env._noise])
        self._ctl = (env._ctrl, env._lo, env._hi, float(env._decay), float(env._max_step))
        self._mats = (*st._mats, *st._law, st._code)
        self._prog = env._prog  # the single env's measure program (same values)
        self._prm, self._cap_steps = prm, _NO_CAP if cap is None else cap
        self._a0, self._level0 = env._a0, env._level0
        z = np.zeros
        self._a_prev, self._level = z((N, env.n_act)), z((N, q))
        self._z, self._f, self._w_prev = z((N, n2)), z((N, q)), z(N)
        self._status, self._v = z((N, q), dtype=np.int8), z((N, q))
        self._ag = z((N, 1))
        self._k, self._n_ctrl = z(N, dtype=np.int64), np.ones(N, dtype=np.int64)
        self._lu, self._piv = z((N, qq, qq)), z((N, 2 * qq), dtype=np.int64)
        self._cmask, self._cm = z((N, qq), dtype=np.bool_), np.full((N, 1), -1, dtype=np.int64)
        # work arrays of one control step, one set per chunk of bridges (as many chunks as
        # numba threads): chunk c uses row c * THREAD_STRIDE, so no two threads write to one
        # cache line (false sharing)
        nt = numba.config.NUMBA_NUM_THREADS * THREAD_STRIDE
        self._cap = z((nt, sub, q))
        self._Zk, self._Zp = z((nt, sub, n2)), z((nt, sub, n2))
        self._F, self._S, self._V = z((nt, sub, q)), z((nt, sub, q), dtype=np.int8), z((nt, sub, q))
        self._its = z((nt, sub), dtype=np.int32)
        self._y = z((nt, env._y.size))
        self._wq, self._wn, self._wb = z((nt, 5, q)), z((nt, n2)), z((nt, q), dtype=np.bool_)
        self._out = z((nt, N_OUT))
        self._obs = z((N, self._n_obs), dtype=np.float32)
        self._peak = z((N, env._peak.size))
        self._reward, self._term, self._trunc = z(N), z(N, dtype=np.bool_), z(N, dtype=np.bool_)
        self._info = z((len(INFO_KEYS), N))
        self._mask_all = np.ones((len(INFO_KEYS), N), dtype=np.bool_)
        self._done = np.ones(N, dtype=np.bool_)  # ended (or never started): needs a reset
        self._autoreset = z(N, dtype=np.bool_)  # NEXT_STEP: to be reset by the next step
        self._n_done, self._n_auto = N, 0  # their counts
        self._all = np.ones(N, dtype=np.bool_)
        self._rngs: list[np.random.Generator | None] = [None] * N
        self.ground_motions: list[Any] = [None] * N
        self._n_piers, self._has_dev = m.spec.n_piers, m.device_index is not None
        self._res = (self._reward, self._term, self._trunc, self._done, self._info)
        self._work = (self._cap, self._Zk, self._Zp, self._F, self._S, self._V, self._its, self._y,
                      self._out, self._wq, self._wn, self._wb)  # fmt: skip
        # observation noise, drawn NOISE_BLOCK steps at a time from each sub-env's generator
        # (the same numbers in the same order as step by step; see _sync_noise)
        nb, ns = (NOISE_BLOCK, self._n_sensor) if self._noise > 0.0 else (0, 0)
        self._nbuf, self._nptr = z((N, nb, ns)), np.full(N, nb, dtype=np.int64)
        self._nstate: list[dict | None] = [None] * N
        self._pack_state()

    def _pack_state(self) -> None:
        """The per-bridge state arrays of ``vec_step``, in its order (again after ``_ag``
        grows)."""
        self._st = (self._a_prev, self._level, self._z, self._f, self._w_prev, self._status,
                    self._v, self._ag, self._k, self._n_ctrl, self._lu, self._piv, self._cmask,
                    self._cm, self._obs, self._peak, self._nbuf, self._nptr)  # fmt: skip

    def _sync_noise(self, i: int) -> None:
        """Bring sub-env ``i``'s generator to where drawing the noise step by step would have
        left it: back to the start of the current block, then forward by the draws used."""
        state = self._nstate[i]
        if state is not None:
            rng = self._rngs[i]
            rng.bit_generator.state = state
            used = int(self._nptr[i])
            if used:
                rng.standard_normal(used * self._n_sensor)
            self._nstate[i] = None
        self._nptr[i] = self._nbuf.shape[1]

    def _refill_noise(self, active: np.ndarray) -> None:
        """A new block of noise for every active sub-env that has used up its block."""
        for i in np.flatnonzero(active & (self._nptr >= self._nbuf.shape[1])).tolist():
            rng = self._rngs[i]
            self._nstate[i] = rng.bit_generator.state
            self._nbuf[i] = rng.standard_normal(self._nbuf.shape[1:])
            self._nptr[i] = 0

    def _one_blas_thread(self):
        """A context in which BLAS runs on the calling thread only (``_threads``)."""
        return _blas_controller().limit(limits=1, user_api="blas")

    # --- per-sub-env machinery (shared with the SB3 adapter) ------------------------------
    def _check_options(self, options: dict[str, Any]) -> dict[str, Any]:
        """Validate reset options once, before any sub-env is touched."""
        options = check_options(options)
        if options.get("pga_g") is not None:
            _nonneg("options['pga_g']", options["pga_g"], positive=True)
        gm = options.get("ground_motion")
        if gm is not None and not isinstance(gm, GroundMotion):  # a bad name or type raises
            pick_motion(np.random.default_rng(0), {"ground_motion": gm, "pga_g": None},
                        self.single_env._suite, None, 1.0, "firm")  # fmt: skip
        return options

    def _reset_one(self, i: int, seed: int | None, options: dict[str, Any]) -> dict[str, Any]:
        """Reset sub-env ``i`` (as ``FPBBridgeEnv.reset(seed=seed, options=options)``) into row
        ``i`` of the buffers; returns its reset info."""
        if seed is not None:
            self._rngs[i], _ = seeding.np_random(seed)
            self._nstate[i] = None
            self._nptr[i] = self._nbuf.shape[1]
        elif self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        else:
            self._sync_noise(i)
        rng = self._rngs[i]
        env = self.single_env
        gm, record_seed = pick_motion(rng, options, env._suite, env._pga_range, env._syn_duration,
                                      env._syn_site)  # fmt: skip
        n_ctrl = episode_steps(gm, env._tail, self.control_dt)
        n_steps = n_ctrl * self.substeps
        ag = gm.sample(np.arange(n_steps + 1) * self.sim_dt)
        if self._ag.shape[1] < n_steps + 1:
            wide = np.zeros((self.num_envs, max(n_steps + 1, self._ag.shape[1] * 5 // 4)))
            wide[:, : self._ag.shape[1]] = self._ag
            self._ag = wide
            self._pack_state()
        self._ag[i, : n_steps + 1] = ag
        for a in (self._z, self._f, self._status, self._v, self._lu, self._piv, self._cmask,
                  self._peak):  # fmt: skip
            a[i] = 0
        self._cm[i] = -1
        self._w_prev[i] = ag[0]
        self._level[i] = self._level0
        self._a_prev[i] = self._a0
        self._k[i], self._n_ctrl[i] = 0, n_ctrl
        if self._done[i]:
            self._done[i] = False
            self._n_done -= 1
        if self._autoreset[i]:
            self._autoreset[i] = False
            self._n_auto -= 1
        self.ground_motions[i] = gm
        obs = self._obs[i]
        initial_obs(env._lin, env._okind, env._oidx, env._oscale, self._a_prev[i], float(ag[0]),
                    obs)  # fmt: skip
        if self._noise > 0.0:
            obs[: self._n_sensor] += self._noise * rng.standard_normal(self._n_sensor)
        return {"ground_motion": gm.name, "pga_g": gm.pga_g, "record_seed": record_seed,
                "n_steps": n_ctrl, "time": 0.0}  # fmt: skip

    def _check_actions(self, actions: Any) -> np.ndarray:
        N, n_act = self.num_envs, self._n_act
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"actions must be an array of shape ({N}, {n_act}), got {actions!r}"
            ) from None
        if a.shape != (N, n_act):
            if n_act == 1 and a.shape == (N,):
                a = a.reshape(N, 1)
            else:
                raise ValueError(f"actions must have shape ({N}, {n_act}), got shape {a.shape}")
        return np.ascontiguousarray(a)

    def _advance(self, a: np.ndarray, active: np.ndarray) -> int:
        """One control step of the sub-envs in ``active`` (one compiled call, the observation
        noise included); returns the number of episodes that ended."""
        if self._noise > 0.0:
            self._refill_noise(active)
        ended = vec_step(self.parallel, active, a, self._ctl, self._mats, self._prog, self._st,
                         self._res, self._work, self._prm, self._cap_steps)
        if ended < 0:
            self._raise_non_finite(a)
        self._n_done += ended
        return ended

    @staticmethod
    def _raise_non_finite(a: np.ndarray) -> None:
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
        raise ValueError(f"actions must be finite; sub-env(s) {bad.tolist()} got {a[bad].tolist()}")

    def _peaks(self, i: int) -> dict[str, float]:
        return peaks_dict(self._peak[i], self._n_piers, self._has_dev)

    def _end_info(self, i: int) -> dict[str, Any]:
        """``{"peaks": ...}`` if sub-env ``i``'s episode itself ended (not only the
        ``max_episode_steps`` cap, after which ``FPBBridgeEnv`` reports no peaks), else {}."""
        if self._term[i] or self._k[i] >= self._n_ctrl[i]:
            return {"peaks": self._peaks(i)}
        return {}

    def _step_info(self, report: np.ndarray | None) -> dict[str, Any]:
        """The step keys of the sub-envs in ``report`` (None: all) with their masks."""
        vals = self._info.copy()
        if report is None:
            masks = self._mask_all.copy()
        else:
            if not report.any():
                return {}
            vals[:, ~report] = 0.0
            masks = np.repeat(report[None, :], len(INFO_KEYS), axis=0)
        info: dict[str, Any] = {}
        # iterating the 2-D arrays yields their rows (views) in C, faster than indexing
        for key, mkey, row, mrow in zip(INFO_KEYS, _MASK_KEYS, vals, masks, strict=True):
            info[key] = row
            info[mkey] = mrow
        return info

    # --- Gymnasium API --------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """The control step [s] (``control_dt``)."""
        return self.control_dt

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
                raise ValueError(
                    f"a list of seeds must have num_envs={N} entries, got {len(seeds)}"
                )
        options = {} if options is None else dict(options)
        mask = options.pop("reset_mask", None)
        if mask is not None:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (N,):
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({N},), got {mask!r}"
                )
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one sub-env")
        options = self._check_options(options)
        infos: dict[str, Any] = {}
        index = range(N) if mask is None else np.flatnonzero(mask).tolist()
        with self._one_blas_thread():
            for i in index:
                infos = self._add_info(infos, self._reset_one(i, seeds[i], options), i)
        return self._obs.copy(), infos

    def step(self, actions: Any):
        """Step every sub-env: (obs, rewards, terminations, truncations, infos)."""
        a = self._check_actions(actions)
        mode = self.autoreset_mode
        resetting = None
        if mode == AutoresetMode.NEXT_STEP:
            if self._n_done > self._n_auto:
                raise RuntimeError("call reset() before step()")
            active = self._all
            if self._n_auto:
                resetting = self._autoreset.copy()
                active = ~resetting
        elif self._n_done:
            raise RuntimeError(
                f"sub-env(s) {np.flatnonzero(self._done).tolist()} have ended (or never "
                "started): reset them first (options={'reset_mask': mask})"
            )
        else:
            active = self._all
        n_ended = self._advance(a, active)
        reward, term, trunc = self._reward.copy(), self._term.copy(), self._trunc.copy()
        ended = (term | trunc) if n_ended else None
        if mode == AutoresetMode.SAME_STEP and n_ended:
            infos = self._step_info(~ended)
            final = self._step_info(ended)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended).tolist():
                final_obs[i] = self._obs[i].copy()
                final = self._add_info(final, self._end_info(i), i)
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"], infos["_final_info"] = final, ended.copy()
            with self._one_blas_thread():
                for i in np.flatnonzero(ended).tolist():
                    infos = self._add_info(infos, self._reset_one(i, None, {}), i)
            return self._obs.copy(), reward, term, trunc, infos
        infos = self._step_info(None if resetting is None else active)
        if n_ended:
            for i in np.flatnonzero(ended).tolist():
                infos = self._add_info(infos, self._end_info(i), i)
        if resetting is not None:
            with self._one_blas_thread():
                for i in np.flatnonzero(resetting).tolist():
                    infos = self._add_info(infos, self._reset_one(i, None, {}), i)
        if mode == AutoresetMode.NEXT_STEP and n_ended:
            self._autoreset |= ended
            self._n_auto += n_ended
        return self._obs.copy(), reward, term, trunc, infos

    def render(self) -> None:
        """Not supported (``render_mode=None`` only): warns and returns None."""
        logger.warn("FPBBridgeVectorEnv does not render; use FPBBridgeEnv(render_mode='rgb_array')")

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Per sub-env values of ``name``: ``ground_motion``, ``np_random``,
        ``elapsed_steps``, ``n_steps``; any other is the shared ``FPBBridgeEnv`` attribute."""
        N = self.num_envs
        if name == "ground_motion":
            return tuple(self.ground_motions)
        if name == "np_random":
            for i in range(N):  # their states as if the noise had been drawn step by step
                if self._rngs[i] is not None:
                    self._sync_noise(i)
            return tuple(self._rngs)
        if name == "elapsed_steps":
            return tuple(self._k.tolist())
        if name == "n_steps":
            return tuple(self._n_ctrl.tolist())
        if name == "render_mode":
            return (None,) * N
        return (getattr(self.single_env, name),) * N
