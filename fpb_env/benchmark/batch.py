"""Batched evaluation: many episodes of one controller at once through the native vector env.

:func:`run_batch` runs every (seed, record) episode of a controller in the rows of one
:class:`fpb_env.envs.measured.MeasuredVectorEnv` (``n_envs`` rows at most; a row whose
episode ends takes the next episode, so rows stay busy however the records' lengths differ).
Every control step makes **one** batched ``controller.predict(obs_batch, episode_start=...)``
call for all rows; rows that have ended (and wait for nothing) are frozen (``advance(actions,
active=mask)``). The criteria J1-J10 are accumulated in the compiled step (no histories): the
same values as ``response_measures`` of the single-env path, to rounding
(``tests/test_eval_batch.py``).

Controllers: anything with SB3's ``predict`` for a batch ``(n_rows, n_obs)``, with per-row
state reset by ``episode_start`` (:mod:`fpb_env.benchmark.passive`, the classical laws of
:mod:`agents.semi_active`, :class:`fpb_env.benchmark.policy.RLPolicy`), or a factory ``controller(env, **params)``
of one (``env`` is an ``FPBBridgeEnv`` of the batch's configuration). A controller with a
method ``assign(n_rows, rows, payloads, infos)`` is told which episode each (re)started row
runs: the per-episode ``payload`` of an :class:`EpisodeSpec` and the reset ``info`` (e.g.
``"n_steps"``), before the ``predict`` that starts them (time-indexed schedules,
per-episode levels: :mod:`agents.oracle`).

:class:`BatchRunner` keeps one vector env for many runs; :meth:`BatchRunner.stream` is the
engine, fed by a ``pull`` callback (so searches can ask for new episodes as results come in).

Units: SI; ``pga_g`` [g]; forces [N]; displacements [m]; energies [J].
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode

from ..analysis.metrics import normalise
from ..envs.measured import MeasuredVectorEnv
from ..motion.ground_motion import GroundMotion
from .criterion import record_score
from .settings import DEVICE_ENV_V1, EVAL_KWARGS

MAX_ROWS = 512  # rows of one vector env (more episodes take turns)


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run: the record, its reset seed, its PGA and a per-episode payload.

    Attributes
    ----------
    ground_motion : GroundMotion
        The record (unscaled; ``pga_g`` scales it).
    seed : int or None
        The env reset seed (observation noise, if any).
    pga_g : float or None
        Scale the record to this PGA [g]; None: as recorded.
    payload : any
        Passed to the controller's ``assign`` (None if it has none).
    """

    ground_motion: GroundMotion
    seed: int | None = 0
    pga_g: float | None = None
    payload: Any = None


@dataclass
class BatchEpisode:
    """The outcome of one batched episode.

    Attributes
    ----------
    index : int
        Position in the episodes run (``run_batch``: seed-major, then record).
    record : str
        The record's name as given (the key of the references).
    seed, pga_g, payload
        As in the :class:`EpisodeSpec`.
    measures : dict
        Raw criteria as :func:`fpb_env.analysis.metrics.response_measures`: ``J1`` ... ``J8``
        [N, N m, m, m/s^2], ``J9``, ``J10``, ``bearing_dissipation`` [-], ``input_energy`` [J].
    criteria : dict
        With references: ``J1_iso`` ... ``J8_iso`` (and ``J*_conv`` where the references have
        the conventional bridge) and ``score``, the per-record mean criterion; else empty.
    max_sliding_m : float
        Peak bearing sliding |DB - DP| [m].
    steps : int
        Control steps of the episode.
    duration : float
        The episode's window (record + tail) [s].
    dt : float
        The simulation step [s].
    ret : float
        The env's undiscounted float64 return (v1: minus the score against the env's own
        references).
    ground_motion : GroundMotion
        The record as applied (scaled).
    payload : any
        As in the :class:`EpisodeSpec`.
    peaks : dict
        The running peaks with the keys and units of :meth:`fpb_env.SimulationResult.peaks`
        (kN, kN-m, cm; on the step times).
    """

    index: int
    record: str
    seed: int | None
    pga_g: float | None
    measures: dict
    criteria: dict
    max_sliding_m: float
    steps: int
    duration: float
    dt: float
    ret: float
    ground_motion: GroundMotion
    payload: Any = None
    peaks: dict = dataclasses.field(default_factory=dict)

    @property
    def score(self) -> float:
        """The per-record mean criterion (NaN without references)."""
        return float(self.criteria.get("score", float("nan")))

    def row(self) -> dict[str, Any]:
        """A flat dict: ``record``, ``seed``, ``pga_g``, the measures, the criteria,
        ``max_sliding_m``, ``steps`` and ``return``."""
        return {"record": self.record, "seed": self.seed, "pga_g": self.pga_g, **self.measures,
                **self.criteria, "max_sliding_m": self.max_sliding_m, "steps": self.steps,
                "return": self.ret}  # fmt: skip


def env_kwargs_of(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The keyword arguments of a batched env: the registration's, the evaluation defaults
    (:data:`~fpb_env.benchmark.settings.EVAL_KWARGS`), then ``env_kwargs`` (the records are given per
    episode, so ``ground_motions`` and ``pga_range_g`` are not used)."""
    try:
        spec = gymnasium.spec(env_id)
    except gymnasium.error.Error as exc:
        raise ValueError(f"env_id {env_id!r} is not a registered id: {exc}") from None
    kw = {**dict(spec.kwargs), **EVAL_KWARGS, **dict(env_kwargs or {})}
    kw.pop("ground_motions", None)
    kw["pga_range_g"] = None
    return kw


class BatchRunner:
    """One :class:`~fpb_env.envs.measured.MeasuredVectorEnv` for many batched runs.

    Parameters
    ----------
    env_id : str
        A registered ``fpb_env`` id (its registration kwargs are used).
    env_kwargs : dict, optional
        Extra env arguments (see :func:`env_kwargs_of`).
    n_rows : int
        Rows of the vector env (episodes stepped together).
    parallel : bool
        Step the rows on numba's threads. Off by default: on the shared 2-core project machine
        (load average 4) the 59 test records took 8-16 s per controller on 2 threads and
        1.4-1.9 s on the calling thread (the threads wait for time slices at every step).
    accumulate : bool
        Accumulate J4-J8 and J10 (False: the peaks only, J1-J3, J9 and the score, faster; see
        :class:`~fpb_env.envs.measured.MeasuredVectorEnv`).
    """

    def __init__(self, env_id: str = DEVICE_ENV_V1, env_kwargs: Mapping[str, Any] | None = None,
                 n_rows: int = MAX_ROWS, parallel: bool = False, accumulate: bool = True) -> None:  # fmt: skip
        if isinstance(n_rows, bool) or not isinstance(n_rows, int | np.integer) or n_rows < 1:
            raise ValueError(f"n_rows must be a positive integer, got {n_rows!r}")
        self.env_id = env_id
        self.env_kwargs = env_kwargs_of(env_id, env_kwargs)
        self.env = MeasuredVectorEnv(int(n_rows), autoreset_mode=AutoresetMode.DISABLED,
                                     accumulate=accumulate, **self.env_kwargs)  # fmt: skip
        self.env.parallel = bool(parallel)

    def controller(self, controller: Any, params: Mapping[str, Any] | None = None) -> Any:
        """``controller`` itself if it predicts (no ``params``), else ``controller(env, **params)``
        with the runner's ``FPBBridgeEnv`` (a class is always a factory)."""
        params = dict(params or {})
        if not isinstance(controller, type) and hasattr(controller, "predict"):
            if params:
                raise ValueError(f"params {params} given with a controller instance {controller!r}")
            return controller
        if not callable(controller):
            raise TypeError(f"controller must predict or build a controller, got {controller!r}")
        return controller(self.env.single_env, **params)

    def stream(self, controller: Any, pull: Callable[[int], Sequence[EpisodeSpec]],
               push: Callable[[EpisodeSpec, BatchEpisode], None],
               refs: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, float]:  # fmt: skip
        """Run episodes as ``pull(k)`` hands them out (up to ``k`` specs; may be empty until a
        result comes in) and give each result to ``push(spec, episode)``; ends when no row runs
        and ``pull`` has nothing. ``controller`` predicts (see :meth:`controller`).

        Returns ``{"episodes", "vector_steps", "seconds"}``.
        """
        env = self.env
        N = env.num_envs
        specs: list[EpisodeSpec | None] = [None] * N
        active = np.zeros(N, dtype=np.bool_)
        start = np.zeros(N, dtype=np.bool_)
        ret = np.zeros(N)
        assign = getattr(controller, "assign", None)
        count = {"episodes": 0, "vector_steps": 0}
        t0 = time.perf_counter()

        def fill() -> None:
            free = np.flatnonzero(~active)
            new = list(pull(len(free))) if free.size else []
            if len(new) > free.size:
                raise RuntimeError(f"pull({free.size}) returned {len(new)} episodes")
            rows = free[: len(new)].tolist()
            infos = []
            for r, sp in zip(rows, new, strict=True):
                infos += env.reset_rows([r], [sp.seed], {"ground_motion": sp.ground_motion,
                                                         "pga_g": sp.pga_g})  # fmt: skip
                specs[r] = sp
            if rows:
                active[rows] = start[rows] = True
                ret[rows] = 0.0
                if assign is not None:
                    assign(N, np.asarray(rows), [sp.payload for sp in new], infos)

        fill()
        while active.any():
            action, _ = controller.predict(env.observations, state=None, episode_start=start,
                                           deterministic=True)  # fmt: skip
            start[:] = False
            a = np.ascontiguousarray(action, dtype=np.float64).reshape(N, -1)
            ended = env.advance(a, active)
            ret += env.rewards
            count["vector_steps"] += 1
            if ended:
                for r in np.flatnonzero(active & (env.terminations | env.truncations)).tolist():
                    active[r] = False
                    push(specs[r], self._episode(r, specs[r], float(ret[r]), refs))
                    count["episodes"] += 1
                fill()
        return {**count, "seconds": time.perf_counter() - t0}

    def _episode(self, r: int, sp: EpisodeSpec, ret: float, refs) -> BatchEpisode:
        env = self.env
        raw = env.measures(r)
        slide, steps = raw.pop("max_sliding_m"), raw.pop("steps")
        crit: dict[str, Any] = {}
        name = sp.ground_motion.name
        if refs is not None:
            if name not in refs:
                raise KeyError(f"no references for record {name!r}")
            ref = refs[name]
            crit = normalise(raw, ref.get("conventional"), ref["isolated"])
            crit = {k: v for k, v in crit.items() if k not in raw}
            crit["score"] = record_score(raw, ref)
        return BatchEpisode(index=-1, record=name, seed=sp.seed, pga_g=sp.pga_g, measures=raw,
                            criteria=crit, max_sliding_m=slide, steps=steps,
                            duration=(steps * env.substeps) * env.sim_dt, dt=env.sim_dt, ret=ret,
                            ground_motion=env.ground_motions[r], payload=sp.payload,
                            peaks=env.peaks(r))  # fmt: skip

    def run(self, controller: Any, specs: Sequence[EpisodeSpec],
            refs: Mapping[str, Mapping[str, Any]] | None = None) -> list[BatchEpisode]:  # fmt: skip
        """Every spec's episode, in the order given (``index`` set)."""
        todo = [(i, dataclasses.replace(sp)) for i, sp in enumerate(specs)][::-1]  # distinct objects
        out: list[BatchEpisode | None] = [None] * len(todo)
        index_of: dict[int, int] = {}

        def pull(k: int) -> list[EpisodeSpec]:
            got = []
            while todo and len(got) < k:
                i, sp = todo.pop()
                index_of[id(sp)] = i
                got.append(sp)
            return got

        def push(sp: EpisodeSpec, ep: BatchEpisode) -> None:
            ep.index = index_of.pop(id(sp))
            out[ep.index] = ep

        self.stream(controller, pull, push, refs)
        return out  # type: ignore[return-value]


def run_batch(controller: Any, records: Sequence[GroundMotion], *, env_id: str = DEVICE_ENV_V1,
              env_kwargs: Mapping[str, Any] | None = None, params: Mapping[str, Any] | None = None,
              seeds: Sequence[int | None] = (0,), pga_g: float | None = None,
              refs: Mapping[str, Mapping[str, Any]] | None = None, n_envs: int = MAX_ROWS,
              payloads: Sequence[Any] | None = None,
              runner: BatchRunner | None = None) -> list[BatchEpisode]:  # fmt: skip
    """Every (seed, record) episode of ``controller`` at once, through the native vector env.

    Parameters
    ----------
    controller : controller or factory
        Anything with SB3's ``predict`` for a batch of observations ``(n_rows, n_obs)`` with
        per-row state reset by ``episode_start`` (e.g. :class:`agents.LyapunovBangBang`,
        :class:`~fpb_env.benchmark.policy.RLPolicy`), or a factory ``controller(env, **params)`` of one (a
        controller class).
    records : sequence of GroundMotion
        The records (names key ``refs``; a record may appear more than once).
    env_id : str
        The env id; default ``fpb_env/FPBBridge-v1`` (the benchmark reward, the observed peaks,
        the actuator lag).
    env_kwargs : dict, optional
        Extra env arguments over the registration's and ``EVAL_KWARGS`` (5 s tail, no
        displacement capacity).
    params : dict, optional
        The factory's parameters.
    seeds : sequence of int or None
        Env reset seeds; the episodes are every (seed, record), seed-major, as
        :func:`~fpb_env.benchmark.single.iter_episodes`.
    pga_g : float, optional
        Scale every record to this PGA [g]; None: unscaled.
    refs : dict, optional
        ``{record: {"isolated": raw, "hinged": raw[, "conventional": raw]}}`` of
        :func:`~fpb_env.benchmark.reference_bridges.references` at the same ``pga_g``: adds the
        normalised criteria and the score.
    n_envs : int
        Largest number of rows stepped together (more episodes take turns in the rows).
    payloads : sequence, optional
        One payload per episode for a controller with ``assign`` (see the module doc).
    runner : BatchRunner, optional
        Reuse this runner's vector env (its ``env_id`` and ``env_kwargs`` then apply).

    Returns
    -------
    list of BatchEpisode
        One per episode, in order: the raw J1-J10 (``measures``), the J*_iso and ``score``
        (``criteria``, with ``refs``), ``max_sliding_m`` [m], ``steps`` and the return; ``row()``
        flattens one.

    Notes
    -----
    The raw criteria equal those of :func:`fpb_env.analysis.metrics.response_measures` on the
    single env's ``episode_result()`` to rounding (about 1e-15 relative, checked to 1e-9) for
    a controller whose batched actions equal its one-by-one actions; an RL policy's batched
    forward pass may differ from the one-by-one pass in the last float32 bits.
    """
    specs = [EpisodeSpec(gm, seed, pga_g) for seed in seeds for gm in records]
    if payloads is not None:
        if len(payloads) != len(specs):
            raise ValueError(f"payloads must have one entry per episode ({len(specs)}), got {len(payloads)}")
        specs = [EpisodeSpec(s.ground_motion, s.seed, s.pga_g, p) for s, p in zip(specs, payloads, strict=True)]
    if not specs:
        return []
    if runner is None:
        runner = BatchRunner(env_id, env_kwargs, min(int(n_envs), len(specs)))
    return runner.run(runner.controller(controller, params), specs, refs)
