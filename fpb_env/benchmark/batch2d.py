"""Batched evaluation on the bidirectional bridge: many episodes of one controller through the
native 2-D vector env, and the reference bridges of the record pairs.

The 2-D analogue of :mod:`~fpb_env.benchmark.batch`. :class:`BatchRunner2D` keeps one
:class:`fpb_env.envs.vector2d_env.FPBBridge2DVectorEnv` (``n_rows`` rows); :meth:`BatchRunner2D.run`
feeds it the episodes (a pair, its incidence angle, a seed, a PGA) row by row, each row taking
the next episode when its own ends, with **one** batched ``controller.predict(obs, episode_start=...)``
per control step. The env's arguments are those of ``fpb_env/FPBBridge2D-v0`` with the
evaluation window of the 1-D benchmark (:data:`EVAL2D_KWARGS`: the record as given, a 5 s
free-vibration tail, no displacement capacity), so the float64 return is minus the score.

The raw criteria of an episode (:func:`raw_criteria`) are the 1-D names taken on resultants:

* ``J1`` -- the peak resultant pier base shear ``max_i max_t sqrt(VPx_i^2 + VPy_i^2)`` [N];
* ``J3`` -- the peak resultant bearing sliding ``max_b max_t |u_b|`` (deck minus pier top) [m];
* ``J9`` -- the peak resultant force of the two abutment devices over ``W`` [-],

so :func:`~fpb_env.benchmark.criterion.record_score` is the 2-D criterion unchanged:
``(J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged) / 3``, the isolated bridge both devices at 0, the
hinged one both at 1 (:func:`references_2d`, which also runs the conventional bridge,
``biaxial_paper_bridge("conventional")``, for its ``J1``).

Units: SI; ``pga_g`` [g]; angles [deg].
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .criterion import record_score
from .settings import TAIL_DURATION

BIDIRECTIONAL_ENV = "fpb_env/FPBBridge2D-v0"
#: the evaluation window: the record as given (no PGA draw), a 5 s tail, no capacity
EVAL2D_KWARGS: dict[str, Any] = {"pga_range_g": None, "tail_duration": TAIL_DURATION,
                                 "displacement_capacity": math.inf}  # fmt: skip
MAX_ROWS_2D = 256


@dataclass(frozen=True)
class EpisodeSpec2D:
    """One episode: the pair (unscaled), its incidence angle [deg], the reset seed, the PGA [g]
    of the larger component (None: as recorded)."""

    pair: Any
    incidence_deg: float = 0.0
    seed: int | None = 0
    pga_g: float | None = None

    @property
    def key(self) -> str:
        """The episode's record key: the pair's name (with ``@<angle>`` unless at 0 deg)."""
        return episode_key(self.pair.name, self.incidence_deg)


def episode_key(name: str, incidence_deg: float) -> str:
    """``name``, or ``name@<angle>`` for a non-zero angle [deg] (one key per pair and angle)."""
    return name if incidence_deg == 0.0 else f"{name}@{incidence_deg:g}"


@dataclass
class Episode2D:
    """The outcome of one batched 2-D episode.

    Attributes
    ----------
    record : str
        The episode's key (:func:`episode_key`).
    seed, pga_g, incidence_deg
        As its :class:`EpisodeSpec2D`.
    measures : dict
        The raw criteria ``J1`` [N], ``J3`` [m], ``J9`` [-] (module doc).
    criteria : dict
        ``J1_iso``, ``J3_iso``, ``J9_hinged`` (the three ratios) and ``score``, against the
        references given to the run; else empty.
    ret : float
        The env's float64 return (minus the score against the env's own references).
    peaks : dict
        The env's ``info["peaks"]`` (kN, cm).
    steps : int
        Control steps.
    """

    record: str
    seed: int | None
    pga_g: float | None
    incidence_deg: float
    measures: dict[str, float]
    criteria: dict[str, float]
    ret: float
    peaks: dict[str, float]
    steps: int

    @property
    def score(self) -> float:
        """The score (NaN without references)."""
        return float(self.criteria.get("score", math.nan))


def raw_criteria(M: Sequence[float], weight: float) -> dict[str, float]:
    """``{"J1", "J3", "J9"}`` of the criterion peaks ``M`` = (VP [N], DB [m], F [N]) and the
    total bearing normal load ``weight`` [N]."""
    return {"J1": float(M[0]), "J3": float(M[1]), "J9": float(M[2]) / weight}


def criteria_of(raw: Mapping[str, float], ref: Mapping[str, Mapping[str, float]]) -> dict[str, float]:
    """The ratios and the score of raw criteria against a record's references."""
    iso, hin = ref["isolated"], ref["hinged"]
    out = {"J1_iso": raw["J1"] / iso["J1"] if iso["J1"] > 0 else 0.0,
           "J3_iso": raw["J3"] / iso["J3"] if iso["J3"] > 0 else 0.0,
           "J9_hinged": (raw["J9"] / hin["J9"] if hin["J9"] > 0 else math.inf) if raw["J9"] > 0 else 0.0}
    out["score"] = record_score(raw, ref)
    return out


def pair_digest(pair: Any) -> str:
    """A digest of a pair's samples and dt (the cache key of its references)."""
    h = hashlib.sha256()
    for a in (pair.h1, pair.h2):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    h.update(repr(float(pair.dt)).encode())
    return h.hexdigest()[:24]


def _env_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    from ..registration import ENV2D_KWARGS

    kw = {**ENV2D_KWARGS[BIDIRECTIONAL_ENV], **EVAL2D_KWARGS, **dict(env_kwargs or {})}
    kw["ground_motions"] = "synthetic"  # every episode's pair comes through the reset options
    return kw


class BatchRunner2D:
    """One 2-D vector env of ``n_rows`` rows kept for many runs.

    Parameters
    ----------
    env_kwargs : dict, optional
        ``FPBBridge2DEnv`` arguments over those of ``fpb_env/FPBBridge2D-v0`` and
        :data:`EVAL2D_KWARGS` (``ground_motions`` is ignored: the episodes bring their pairs).
    n_rows : int
        Rows stepped together.
    """

    def __init__(self, env_kwargs: Mapping[str, Any] | None = None, n_rows: int = 32) -> None:
        from ..envs.vector2d_env import FPBBridge2DVectorEnv

        self.env_kwargs = _env_kwargs(env_kwargs)
        self.env = FPBBridge2DVectorEnv(num_envs=int(n_rows), **self.env_kwargs)

    def controller(self, controller: Any, params: Mapping[str, Any] | None = None) -> Any:
        """``controller`` itself if it predicts, else ``controller(single env, **params)``."""
        if hasattr(controller, "predict") and not isinstance(controller, type):
            if params:
                raise ValueError("params are for a controller factory, not a built controller")
            return controller
        return controller(self.env.single_env, **dict(params or {}))

    def run(self, controller: Any, specs: Sequence[EpisodeSpec2D],
            refs: Mapping[str, Any] | None = None) -> list[Episode2D]:  # fmt: skip
        """Every episode of ``specs`` (in their order) under ``controller`` (built, or a factory
        of the single env); ``refs`` (:func:`references_2d`, by episode key) adds the ratios
        and the score."""
        return self.run_many([(controller, specs)], refs)[0]

    def run_many(self, jobs: Sequence[tuple[Any, Sequence[EpisodeSpec2D]]],
                 refs: Mapping[str, Any] | None = None) -> list[list[Episode2D]]:  # fmt: skip
        """Several controllers' episodes in the same rows: ``jobs`` is ``[(controller, specs)]``;
        returns each job's episodes in its specs' order.

        The episodes of every job share one queue, longest first (so the rows finish together);
        a row takes the next when its own ends. Every controller predicts on the whole batch at
        each step (its state is per row and reset where an episode starts) and each row takes
        the action of its own episode's controller: the rows are independent, so a controller's
        episodes are those of a run of its own (``tests/test_compare_2d.py``). Why: a control
        step's Python work is much of its cost at a few dozen rows, and is paid once here.
        """
        env, N = self.env, self.env.num_envs
        ctrls = [self.controller(c) for c, _ in jobs]
        w = env.config.weight
        queue = sorted(((j, k) for j, (_, sp) in enumerate(jobs) for k in range(len(sp))),
                       key=lambda jk: -jobs[jk[0]][1][jk[1]].pair.duration)  # fmt: skip
        queue.reverse()  # popped from the end: the longest first
        row_job, row_ep = np.full(N, -1), np.full(N, -1)
        ret = np.zeros(N)
        starts = np.zeros(N, dtype=bool)
        out: list[list[Episode2D | None]] = [[None] * len(sp) for _, sp in jobs]

        def start(rows) -> None:
            for r in rows:
                if not queue:
                    row_job[r] = row_ep[r] = -1
                    continue
                j, k = queue.pop()
                sp = jobs[j][1][k]
                env.reset_rows([int(r)], [sp.seed], {"ground_motion": sp.pair, "pga_g": sp.pga_g,
                                                      "incidence_deg": float(sp.incidence_deg)})  # fmt: skip
                row_job[r], row_ep[r], ret[r], starts[r] = j, k, 0.0, True

        start(range(N))
        act = np.tile(env.core.maps.a0, (N, 1))
        while (row_job >= 0).any():
            st = starts.copy()
            starts[:] = False
            for j, ctrl in enumerate(ctrls):
                mine = row_job == j
                a, _ = ctrl.predict(env.observations, episode_start=st)
                if mine.any():
                    act[mine] = np.asarray(a, dtype=np.float64)[mine]
            active = row_job >= 0
            env.advance(np.clip(act, -1.0, 1.0))
            ret += np.where(active, env.rewards, 0.0)
            ended = np.flatnonzero(active & (env.terminations | env.truncations))
            steps = env.get_attr("elapsed_steps")
            for r in ended.tolist():
                j, k = int(row_job[r]), int(row_ep[r])
                sp = jobs[j][1][k]
                raw = raw_criteria(env.criterion_peaks(r), w)
                crit = criteria_of(raw, refs[sp.key]) if refs is not None else {}
                out[j][k] = Episode2D(record=sp.key, seed=sp.seed, pga_g=sp.pga_g,
                                      incidence_deg=float(sp.incidence_deg), measures=raw, criteria=crit,
                                      ret=float(ret[r]), peaks=env.end_info(r)["peaks"],
                                      steps=int(steps[r]))  # fmt: skip
            start(ended)
        return [[e for e in eps if e is not None] for eps in out]


def specs_of(pairs: Sequence[Any], incidence_deg: Sequence[float] = (0.0,), seeds: Sequence[int | None] = (0,),
             pga_g: float | None = None) -> list[EpisodeSpec2D]:  # fmt: skip
    """The episodes of every (seed, angle, pair), seed-major, then angle, then pair."""
    return [EpisodeSpec2D(p, float(th), s, pga_g) for s in seeds for th in incidence_deg for p in pairs]


def run_batch_2d(controller: Any, pairs: Sequence[Any], *, incidence_deg: Sequence[float] = (0.0,),
                 seeds: Sequence[int | None] = (0,), pga_g: float | None = None,
                 params: Mapping[str, Any] | None = None, env_kwargs: Mapping[str, Any] | None = None,
                 refs: Mapping[str, Any] | None = None, runner: BatchRunner2D | None = None,
                 n_rows: int = MAX_ROWS_2D) -> list[Episode2D]:  # fmt: skip
    """Every (seed, angle, pair) episode of a controller, batched (:class:`BatchRunner2D`).

    ``controller`` is a built controller or a factory ``controller(env, **params)``; ``refs``
    the pairs' :func:`references_2d` (for the ratios and the score); ``runner`` a runner to
    reuse (its rows and arguments; ``env_kwargs`` and ``n_rows`` are then ignored).
    """
    specs = specs_of(pairs, incidence_deg, seeds, pga_g)
    if not specs:
        raise ValueError("no episodes: no pairs, angles or seeds")
    if runner is None:
        runner = BatchRunner2D(env_kwargs, min(int(n_rows), len(specs)))
    if params:
        controller = runner.controller(controller, params)
    return runner.run(controller, specs, refs)


def references_2d(pairs: Sequence[Any], incidence_deg: Sequence[float] = (0.0,), *, pga_g: float | None = None,
                  env_kwargs: Mapping[str, Any] | None = None, conventional: bool = True, cache: Any = None,
                  log: Callable[[str], None] | None = None) -> dict[str, dict[str, dict[str, float]]]:  # fmt: skip
    """The reference bridges of every (pair, angle) episode, by episode key: ``{"isolated",
    "hinged"[, "conventional"]}`` each ``{"J1", "J3", "J9"}`` (module doc).

    The isolated and the hinged bridges are the env's own references (both devices at 0 / 1,
    the bearings at multiplier 1, no lag: ``Env2DCore.references``, on the episode's ``ag``);
    the conventional bridge is :func:`fpb_env.biaxial.simulate_2d` of
    ``biaxial_paper_bridge("conventional", ground_load="complete")`` over the same window
    (its J3 and J9 are 0: no bearings, no device). ``cache`` (a ``ResultCache``) keeps them.
    """
    from ..envs._env2d_config import Env2DConfig
    from ..envs._env2d_core import Env2DCore

    kw = _env_kwargs(env_kwargs)
    core = Env2DCore(Env2DConfig.resolve(**kw))
    c = core.config
    t0 = time.perf_counter()
    conv_model = None
    out: dict[str, dict[str, dict[str, float]]] = {}
    for th in incidence_deg:
        for p in pairs:
            key = {"pair": pair_digest(p), "incidence_deg": float(th), "pga_g": pga_g, "dt": c.dt,
                   "control_dt": c.control_dt, "tail": c.tail_duration, "conventional": bool(conventional)}
            hit = cache.get("refs2d", key) if cache is not None else None
            if hit is None:
                d = core.draw(np.random.default_rng(0), {"ground_motion": p, "pga_g": pga_g,
                                                         "incidence_deg": float(th)})  # fmt: skip
                rr = core.references
                hit = {"isolated": raw_criteria(rr.run(d.ag, rr.cap_iso), c.weight),
                       "hinged": raw_criteria(rr.run(d.ag, rr.cap_hinged), c.weight)}
                if conventional:
                    if conv_model is None:
                        from ..biaxial import assemble_biaxial, biaxial_paper_bridge

                        conv_model = assemble_biaxial(biaxial_paper_bridge("conventional", ground_load="complete"))
                    hit["conventional"] = _conventional(conv_model, d, c)
                if cache is not None:
                    cache.put("refs2d", key, hit)
            out[episode_key(p.name, float(th))] = hit
    if log is not None:
        log(f"references of {len(out)} episodes in {time.perf_counter() - t0:.1f} s")
    return out


def _conventional(model: Any, d: Any, c: Any) -> dict[str, float]:
    from ..biaxial import simulate_2d

    n = d.ag.shape[0] - 1
    res = simulate_2d(model, d.pair, c.dt, incidence_deg=d.incidence_deg, duration=n * c.dt)
    return {"J1": float(res.pier_shear_resultant.max()), "J3": 0.0, "J9": 0.0}
