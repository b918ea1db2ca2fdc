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

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._threads import openmp_wait_defaults
from ..model._validate import show as _show
from ._core import EnvConfig, EnvCore, warn
from ._streams import NOISE_BLOCK
from ._vec_rows import VecRows, _positive_int, check_rows_size

openmp_wait_defaults()

PARALLEL_MIN_ENVS = 32  # fewer bridges step on one thread (measured break-even, loaded machine)
__all__ = ["NOISE_BLOCK", "PARALLEL_MIN_ENVS", "FPBBridgeVectorEnv"]


class FPBBridgeVectorEnv(VecRows, VectorEnv):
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
    ``NOISE_BLOCK`` steps ahead (``_streams``), but the generator's state is put back to the step-by-step one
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

    ``core`` (the ``EnvCore`` stepped) and ``config`` (its ``EnvConfig``), ``single_env`` (an
    ``FPBBridgeEnv`` of the same configuration, built on first use; not itself stepped),
    ``model``, ``control_dt``, ``sim_dt``, ``substeps``, ``observation_labels``,
    ``ground_motions`` (the current record of each sub-env), ``parallel`` (numba threads or
    the calling thread); ``get_attr(name)`` gives per sub-env values.

    ## Methods for adapters

    ``check_actions``, ``check_options``, ``reset_rows(index, seeds, options)`` (reset some
    sub-envs, returns their reset infos), ``advance(actions, active)`` (one compiled step of the
    active sub-envs, returns the number of episodes that ended), ``end_info(i)``, and the live
    arrays ``observations``, ``rewards``, ``terminations``, ``truncations``, ``info_rows``
    (``INFO_KEYS`` by ``num_envs``), ``n_done``: the SB3 adapter runs on these.
    """

    metadata = {"render_modes": [], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int | None = None, render_mode: str | None = None,
                 **kwargs: Any) -> None:  # fmt: skip
        N = _positive_int("num_envs", num_envs)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                f"got {_show(autoreset_mode)}"
            ) from None
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for the vector env, got {_show(render_mode)}")
        cap = None
        if max_episode_steps is not None:
            if isinstance(max_episode_steps, bool) or not isinstance(
                max_episode_steps, int | np.integer
            ) or max_episode_steps < 1:  # fmt: skip
                raise ValueError(
                    "max_episode_steps must be a positive integer or None, "
                    f"got {_show(max_episode_steps)}"
                )
            cap = int(max_episode_steps)
        self.core = core = EnvCore(EnvConfig.resolve(**kwargs))  # checks every argument
        check_rows_size(core, N)  # before the batched spaces and the rows are allocated
        self.config = c = core.config
        self.env_kwargs = dict(kwargs)
        self.num_envs = N
        self.autoreset_mode = mode
        self.max_episode_steps = cap
        self.render_mode = None
        self.metadata = {**type(self).metadata, "render_fps": max(1, round(1.0 / c.control_dt)),
                         "autoreset_mode": mode}  # fmt: skip
        self.single_observation_space = core.observation_space
        self.single_action_space = core.action_space
        self.observation_space = batch_space(core.observation_space, N)
        self.action_space = batch_space(core.action_space, N)
        self.control_dt, self.sim_dt, self.substeps = c.control_dt, c.dt, c.substeps
        self.model = c.model
        self.observation_labels = core.observation_labels
        #: step the bridges on numba's threads (else on the calling thread); may be changed
        self.parallel = N >= PARALLEL_MIN_ENVS
        self._setup_rows(core, N, cap)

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
                    f"options['reset_mask'] must be a bool array of shape ({N},), got {_show(mask)}"
                )
            if not mask.any():
                raise ValueError("options['reset_mask'] must select at least one sub-env")
        options = self.check_options(options)
        infos: dict[str, Any] = {}
        index = list(range(N)) if mask is None else np.flatnonzero(mask).tolist()
        for i, info in zip(index, self.reset_rows(index, [seeds[i] for i in index], options),
                           strict=True):  # fmt: skip
            infos = self._add_info(infos, info, i)
        return self._st.obs.copy(), infos

    def step(self, actions: Any):
        """Step every sub-env: (obs, rewards, terminations, truncations, infos)."""
        a = self.check_actions(actions)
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
                f"sub-env(s) {np.flatnonzero(self._res.done).tolist()} have ended (or never "
                "started): reset them first (options={'reset_mask': mask})"
            )
        else:
            active = self._all
        n_ended = self.advance(a, active)
        res = self._res
        reward, term, trunc = res.reward.copy(), res.term.copy(), res.trunc.copy()
        ended = (term | trunc) if n_ended else None
        if mode == AutoresetMode.SAME_STEP and n_ended:
            infos = self._step_info(~ended)
            final = self._step_info(ended)
            final_obs = np.full(self.num_envs, None, dtype=object)
            index = np.flatnonzero(ended).tolist()
            for i in index:
                final_obs[i] = self._st.obs[i].copy()
                final = self._add_info(final, self.end_info(i), i)
            infos["final_obs"], infos["_final_obs"] = final_obs, ended.copy()
            infos["final_info"], infos["_final_info"] = final, ended.copy()
            for i, info in zip(index, self.reset_rows(index), strict=True):
                infos = self._add_info(infos, info, i)
            return self._st.obs.copy(), reward, term, trunc, infos
        infos = self._step_info(None if resetting is None else active)
        if n_ended:
            for i in np.flatnonzero(ended).tolist():
                infos = self._add_info(infos, self.end_info(i), i)
        if resetting is not None:
            index = np.flatnonzero(resetting).tolist()
            for i, info in zip(index, self.reset_rows(index), strict=True):
                infos = self._add_info(infos, info, i)
        if mode == AutoresetMode.NEXT_STEP and n_ended:
            self._autoreset |= ended
            self._n_auto += n_ended
        return self._st.obs.copy(), reward, term, trunc, infos

    def render(self) -> None:
        """Not supported (``render_mode=None`` only): warns and returns None."""
        warn("FPBBridgeVectorEnv does not render; use FPBBridgeEnv(render_mode='rgb_array')")

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Per sub-env values of ``name``: ``ground_motion``, ``np_random``,
        ``elapsed_steps``, ``n_steps``; any other is the shared ``FPBBridgeEnv`` attribute."""
        N = self.num_envs
        if name == "ground_motion":
            return tuple(self.ground_motions)
        if name == "np_random":  # their states as if the noise had been drawn step by step
            return self._streams.synced()
        if name == "elapsed_steps":
            return tuple(self._st.k.tolist())
        if name == "n_steps":
            return tuple(self._st.n_ctrl.tolist())
        if name == "render_mode":
            return (None,) * N
        return (getattr(self.single_env, name),) * N
