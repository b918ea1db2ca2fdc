"""The rows of the vector env: the per-sub-env arrays of ``vec_kernel.vec_step`` and the public
methods that reset, step and read them (``reset_rows``, ``advance``, ``end_info``, the live
arrays), on which :class:`fpb_env.envs.vector_env.FPBBridgeVectorEnv`'s Gymnasium API and the SB3
adapter (``sb3_vec``) both run.

The arrays are the ``layout`` records ``VecState`` (row ``b`` per sub-env), ``VecResults`` and
``VecWork``, built by their factories; when a longer episode needs a wider ``ag`` the state
record is rebuilt with ``_replace``. Units: SI; observations float32, rewards float64.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numba
import numpy as np

from .._compiled.layout import INFO_KEYS, clear_cache, entry_point, plain, vec_cache, vec_results, vec_state, vec_work
from .._compiled.vec_kernel import NON_FINITE, THREAD_STRIDE, vec_step, vec_step_serial
from .._threads import _ctl as _blas_controller
from ..model import _validate as check
from ..model._validate import show as _show
from ..sim.limits import check_buffers, check_bytes, format_bytes
from ._config import longest_record
from ._core import NO_CAP, EnvCore
from ._streams import NOISE_BLOCK, NoiseStreams

#: [bytes] a batched Box's low and high (float32), its two bound masks, and the temporaries
#: of building them, per entry
SPACE_BYTES = 32
#: copies of a sub-env's episode ground acceleration alive during a reset (measured: a reset of
#: 10 000 sub-envs of 30 s episodes at dt = 0.005 s grew the peak RSS by 1.16 GiB; estimate 1.13 GiB)
AG_COPIES = 2.5
PROGRESS_AFTER = 5.0  # [s] a reset running this long starts reporting its progress
PROGRESS_EVERY = 10.0  # [s] and then reports this often
_MASK_KEYS = tuple("_" + key for key in INFO_KEYS)


def _positive_int(name: str, value: Any) -> int:
    return check.integer(name, value, low=1)


def _nbytes(record: Any) -> int:
    return sum(a.nbytes for a in record if isinstance(a, np.ndarray))


def check_rows_size(core: EnvCore, N: int) -> None:
    """Refuse ``N`` sub-envs whose arrays would exceed the memory budget (``sim.limits``),
    before any is allocated: the state rows, ``AG_COPIES`` times the ground accelerations of
    the longest episode a reset can draw (the drawn records, and the state's ``ag`` rows grown
    by 5/4), and the batched spaces' bounds (``SPACE_BYTES`` per entry)."""
    c = core.config
    noisy = c.obs_noise_std > 0.0
    one = vec_state(1, core.n_act, 2 * c.model.n_dof, c.model.n_friction, core.n_obs, core.n_peak,
                    NOISE_BLOCK if noisy else 0, core.n_sensor if noisy else 0, core.stepper.holds)  # fmt: skip
    longest = longest_record(c.suite, c.synthetic_duration)
    n_ag = (math.ceil((longest + c.tail_duration) / c.control_dt) + 1) * c.substeps + 1
    row = _nbytes(one) - one.ag.nbytes + _nbytes(vec_results(1)) + AG_COPIES * 8 * n_ag \
        + SPACE_BYTES * (core.n_obs + core.n_act)
    check_bytes(float(N) * row, f"FPBBridgeVectorEnv(num_envs={N})",
                f"use fewer sub-envs (each takes about {format_bytes(row)} with episodes of up to {longest:.4g} s "
                f"of record (the longest record, or synthetic_duration) plus tail_duration = {c.tail_duration:.4g} s "
                f"at dt = {c.dt!r} s), a longer dt or shorter episodes")  # fmt: skip


class VecRows:
    """``num_envs`` sub-envs of one ``EnvCore`` as rows of arrays (mixed into the vector env)."""

    num_envs: int
    control_dt: float
    sim_dt: float
    ground_motions: list[Any]

    def _setup_rows(self, core: EnvCore, N: int, cap: int | None) -> None:
        """The arrays of ``N`` rows; ``cap`` the time-limit cap (None: none)."""
        self._single_env = None
        c, m = core.config, core.config.model
        n2, q = 2 * m.n_dof, m.n_friction
        self._n_act = core.n_act
        self._ep = core.episode._replace(max_steps=NO_CAP if cap is None else cap)
        noisy = c.obs_noise_std > 0.0
        self._st = vec_state(N, core.n_act, n2, q, core.n_obs, core.n_peak,
                             NOISE_BLOCK if noisy else 0, core.n_sensor if noisy else 0,
                             core.stepper.holds)  # fmt: skip
        self._res = vec_results(N)
        # work arrays of one control step, one set per chunk of bridges (as many chunks as
        # numba threads): chunk c uses row c * THREAD_STRIDE, so no two threads write to one
        # cache line (false sharing)
        rows = numba.config.NUMBA_NUM_THREADS * THREAD_STRIDE
        check_buffers(rows * c.substeps, 8 * (2 * n2 + 4 * q) + q + 4, dt=c.dt,
                      duration=c.control_dt, what="FPBBridgeVectorEnv work arrays")  # fmt: skip
        self._work = vec_work(rows, c.substeps, n2, q, core.n_y, core.stepper.holds)
        self._streams = NoiseStreams(N, core.n_sensor, self._st.noise, self._st.noise_ptr)
        self._mask_all = np.ones((len(INFO_KEYS), N), dtype=np.bool_)
        self._autoreset = np.zeros(N, dtype=np.bool_)  # NEXT_STEP: to be reset by the next step
        self._res.done[:] = True  # ended (or never started): needs a reset
        self._n_done, self._n_auto = N, 0  # their counts
        self._all = np.ones(N, dtype=np.bool_)
        self.ground_motions: list[Any] = [None] * N
        self._pack()
        self._fast_kernel()

    def _pack(self) -> None:
        """The records as the plain tuples ``vec_step`` takes (again when one is rebuilt)."""
        core = self.core
        amap, mdl, *rest = (plain(r) for r in (core.action_map, core.stepper.step_model, core.program, self._st,
                                               self._res, self._work, self._ep))  # fmt: skip
        self._kargs = (amap, mdl, core.stepper.hold_flag, *rest)  # the hold flag after the model

    def _fast_kernel(self) -> None:
        """Drop the kernel's entry point: the next step takes the one of ``self.parallel``
        (``_entry``), so a run that never steps on threads never compiles the ``prange`` kernel."""
        self._vec_step, self._kernel_parallel = None, None

    def _entry(self, parallel: bool) -> Any:
        """``vec_step``'s (or ``vec_step_serial``'s) entry point for these argument types
        (``layout.entry_point``): the records' arrays keep their types when rebuilt, the actions
        are checked."""
        return entry_point(vec_step if parallel else vec_step_serial, True, self._all,
                           np.zeros((self.num_envs, self._n_act)), *self._kargs)  # fmt: skip

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("_vec_step", None)  # a compiled entry point is not pickled
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._fast_kernel()

    @property
    def single_env(self):
        """An ``FPBBridgeEnv`` of the same configuration (built on first use; not stepped)."""
        if self._single_env is None:
            from .bridge_env import FPBBridgeEnv

            self._single_env = FPBBridgeEnv.from_core(self.core)
        return self._single_env

    # --- the live arrays (read by adapters; copy what you keep) ---------------------------
    @property
    def observations(self) -> np.ndarray:
        """The current observations ``(N, n_obs)`` float32 (live: copy to keep)."""
        return self._st.obs

    @property
    def rewards(self) -> np.ndarray:
        """The rewards of the last ``advance`` ``(N,)`` (live)."""
        return self._res.reward

    @property
    def terminations(self) -> np.ndarray:
        """The termination flags of the last ``advance`` ``(N,)`` (live)."""
        return self._res.term

    @property
    def truncations(self) -> np.ndarray:
        """The truncation flags of the last ``advance`` ``(N,)`` (live)."""
        return self._res.trunc

    @property
    def info_rows(self) -> np.ndarray:
        """The step infos of the last ``advance``, ``(len(INFO_KEYS), N)`` (live)."""
        return self._res.info

    @property
    def n_done(self) -> int:
        """How many sub-envs have ended (or never started) and wait for a reset."""
        return self._n_done

    def _one_blas_thread(self):
        """A context in which BLAS runs on the calling thread only (``_threads``)."""
        return _blas_controller().limit(limits=1, user_api="blas")

    # --- per-sub-env machinery (shared with the SB3 adapter) ------------------------------
    def check_options(self, options: Any) -> dict[str, Any]:
        """Validate reset options once, before any sub-env is touched (``EnvCore``)."""
        return self.core.check_options(options)

    def reset_rows(self, index: Any, seeds: Any = None,
                   options: dict[str, Any] | None = None) -> list[dict[str, Any]]:  # fmt: skip
        """Reset the sub-envs ``index`` (as ``FPBBridgeEnv.reset(seed=seeds[j],
        options=options)``, options checked by ``check_options``) into their rows; returns
        their reset infos in that order."""
        index = [int(i) for i in index]
        seeds = [None] * len(index) if seeds is None else list(seeds)
        if len(seeds) != len(index):
            raise ValueError(f"seeds must have one entry per index ({len(index)}), got {_show(seeds)}")
        options = {} if options is None else options
        with self._one_blas_thread():
            rngs = [self._streams.prepare(i, s) for i, s in zip(index, seeds, strict=True)]
            eps = self._draw_all(rngs, options)
            # every reference run of these resets in one compiled call, before any row
            # changes (it may raise)
            inverses = self.core.reference_inverses(eps)
            return [self._reset_one(*args) for args in zip(index, rngs, eps, inverses, strict=True)]

    def _draw_all(self, rngs: list[np.random.Generator], options: dict[str, Any]) -> list[Any]:
        """The episodes of a reset, one per generator; a reset of many sub-envs that takes
        long says how far it is on stderr (first after ``PROGRESS_AFTER`` s, then every
        ``PROGRESS_EVERY`` s), so that it never goes silent for long."""
        t0 = last = time.monotonic()
        eps = []
        for j, rng in enumerate(rngs):
            eps.append(self.core.draw_episode(rng, options, 8 * self.num_envs))
            if j % 64 == 63:
                now = time.monotonic()
                if now - last >= (PROGRESS_AFTER if last == t0 else PROGRESS_EVERY):
                    last = now
                    print(f"FPBBridgeVectorEnv: drew the records of {j + 1}/{len(rngs)} sub-envs "
                          f"({now - t0:.0f} s)", file=sys.stderr, flush=True)  # fmt: skip
        if last != t0 and self.core.references is not None:
            print(f"FPBBridgeVectorEnv: running the benchmark references of {len(eps)} records",
                  file=sys.stderr, flush=True)  # fmt: skip
        return eps

    def _reset_one(self, i: int, rng: np.random.Generator, ep: Any, inverse: Any) -> dict[str, Any]:
        core = self.core
        st = self._st
        peak = np.zeros(st.peak.shape[1])
        core.start_peaks(ep, peak, inverse)
        n = ep.ag.size
        if st.ag.shape[1] < n:
            width = max(n, st.ag.shape[1] * 5 // 4)
            check_buffers(width, 8 * self.num_envs, dt=self.sim_dt, duration=width * self.sim_dt,
                          what="FPBBridgeVectorEnv ground accelerations")  # fmt: skip
            wide = np.zeros((self.num_envs, width))
            wide[:, : st.ag.shape[1]] = st.ag
            self._st = st = st._replace(ag=wide)  # the record is rebuilt, not re-packed
            self._pack()
        st.ag[i, :n] = ep.ag
        for a in (st.z, st.f, st.status, st.v):
            a[i] = 0
        st.peak[i] = peak
        clear_cache(vec_cache(st), i)
        st.w_prev[i] = ep.ag[0]
        st.level[i] = self.config.controls.level0
        st.a_prev[i] = self.config.controls.a0
        st.k[i], st.n_ctrl[i] = 0, ep.n_ctrl
        if self._res.done[i]:
            self._res.done[i] = False
            self._n_done -= 1
        if self._autoreset[i]:
            self._autoreset[i] = False
            self._n_auto -= 1
        self.ground_motions[i] = ep.ground_motion
        core.initial_obs(st.a_prev[i], float(ep.ag[0]), st.obs[i], rng)
        return core.reset_info(ep)

    def check_actions(self, actions: Any) -> np.ndarray:
        """``actions`` as a C-contiguous float64 ``(N, n_act)`` array (``(N,)`` when ``n_act ==
        1``), or a ValueError naming the expected and the given shape."""
        N, n_act = self.num_envs, self._n_act
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"actions must be an array of shape ({N}, {n_act}), got {_show(actions)}"
            ) from None
        if a.shape != (N, n_act):
            if n_act == 1 and a.shape == (N,):
                a = a.reshape(N, 1)
            else:
                raise ValueError(f"actions must have shape ({N}, {n_act}), got shape {a.shape}")
        return np.ascontiguousarray(a)

    def advance(self, actions: Any, active: np.ndarray | None = None) -> int:
        """One control step of the sub-envs in ``active`` (all by default; a bool array) in one
        compiled call, the observation noise included; returns the number of episodes that
        ended. Raises ``ValueError`` for non-finite actions (nothing stepped) and for a sub-env
        whose state is not finite after the step (it then needs a reset)."""
        a = actions
        if type(a) is not np.ndarray or a.dtype != np.float64 or a.shape != (self.num_envs, self._n_act) \
                or not a.flags.c_contiguous:  # fmt: skip
            a = self.check_actions(a)
        if active is None:
            active = self._all
        elif not (isinstance(active, np.ndarray) and active.dtype == np.bool_
                  and active.shape == (self.num_envs,)):  # fmt: skip
            raise ValueError(f"active must be a bool array of shape ({self.num_envs},), got {_show(active)}")
        elif not active.flags.c_contiguous:
            active = np.ascontiguousarray(active)
        if self._ep.noise_std > 0.0:
            self._streams.refill(active)
        par = bool(self.parallel)
        if par is not self._kernel_parallel:
            self._vec_step, self._kernel_parallel = self._entry(par), par
        ended = self._vec_step(par, active, a, *self._kargs)
        if ended < 0:
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
            raise ValueError(f"actions must be finite; sub-env(s) {bad.tolist()} got {a[bad].tolist()}")
        if ended >= NON_FINITE:
            self._raise_non_finite()
        self._n_done += ended
        return ended

    def _raise_non_finite(self) -> None:
        st, done = self._st, self._res.done
        bad = np.flatnonzero(np.isnan(st.w_prev))
        done[bad] = True  # they need a reset
        self._autoreset[bad] = False
        self._n_done = int(done.sum())
        self._n_auto = int(self._autoreset.sum())
        k = int(st.k[bad[0]])
        raise ValueError(
            f"the state of sub-env(s) {bad.tolist()} is not finite at control step {k} (t = "
            f"{k * self.control_dt:.6g} s): the ground acceleration is out of range; reset them"
        )

    def end_info(self, i: int) -> dict[str, Any]:
        """``{"peaks": ...}`` if sub-env ``i``'s episode itself ended (not only the
        ``max_episode_steps`` cap, after which ``FPBBridgeEnv`` reports no peaks), else {}."""
        if self._res.term[i] or self._st.k[i] >= self._st.n_ctrl[i]:
            return {"peaks": self.core.peaks(self._st.peak[i])}
        return {}

    def _step_info(self, report: np.ndarray | None) -> dict[str, Any]:
        """The step keys of the sub-envs in ``report`` (None: all) with their masks."""
        vals = self._res.info.copy()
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

