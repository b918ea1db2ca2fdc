"""Many per-record searches run as one batched stream, and what the oracle modules share.

:func:`run_searches` drives one generator per record: each yields a list of payloads (level
vectors of a :class:`~agents.oracle.schedule.LevelSchedule`), receives their
:class:`~agents.evaluation.BatchEpisode` results, and finally returns its result. All the
searches' episodes go through one :meth:`agents.evaluation.BatchRunner.stream`: a row whose
episode ends takes the next queued episode of any record, so a record whose search waits for
a long episode does not hold up the others.

Units: levels [-]; ``pga_g`` [g].
"""

from __future__ import annotations

from collections import deque
from collections.abc import Generator, Mapping, Sequence
from typing import Any

import gymnasium

from fpb_env import GroundMotion

from ..evaluation import MAX_ROWS, BatchEpisode, BatchRunner, EpisodeSpec, ResultCache, record_digest
from ..evaluation.batch import env_kwargs_of
from .schedule import LevelSchedule

Search = Generator[Sequence[Any], Sequence[BatchEpisode], Any]


def run_searches(runner: BatchRunner, controller: Any, searches: Mapping[str, tuple[GroundMotion, Search]],
                 refs: Mapping[str, Any], *, seed: int | None = 0,
                 pga_g: float | None = None) -> dict[str, Any]:  # fmt: skip
    """Run every search to its end; returns ``{name: its return value}``.

    Parameters
    ----------
    runner : BatchRunner
        The vector env (its rows are shared by all searches).
    controller : controller
        Predicts in batch and takes the payloads by ``assign`` (a ``LevelSchedule``).
    searches : dict
        ``{name: (record, generator)}``; the generator yields non-empty lists of payloads and
        is sent the list of their episodes.
    refs : dict
        The references of the records (by record name), for the scores.
    seed, pga_g
        The episodes' reset seed and PGA [g] (None: unscaled).
    """
    queue: deque[EpisodeSpec] = deque()
    tags: dict[int, tuple[str, int]] = {}
    waiting: dict[str, list] = {}
    results: dict[str, Any] = {}

    def advance(name: str, episodes: list[BatchEpisode] | None) -> None:
        gm, gen = searches[name]
        try:
            payloads = next(gen) if episodes is None else gen.send(episodes)
        except StopIteration as stop:
            results[name] = stop.value
            return
        payloads = list(payloads)
        if not payloads:
            raise RuntimeError(f"search {name!r} asked for no episodes")
        waiting[name] = [len(payloads), [None] * len(payloads)]
        for i, p in enumerate(payloads):
            sp = EpisodeSpec(gm, seed, pga_g, p)
            tags[id(sp)] = (name, i)
            queue.append(sp)

    def pull(k: int) -> list[EpisodeSpec]:
        return [queue.popleft() for _ in range(min(k, len(queue)))]

    def push(sp: EpisodeSpec, ep: BatchEpisode) -> None:
        name, i = tags.pop(id(sp))
        w = waiting[name]
        w[1][i] = ep
        w[0] -= 1
        if w[0] == 0:
            del waiting[name]
            advance(name, w[1])

    for name in searches:
        advance(name, None)
    runner.stream(controller, pull, push, refs)
    if waiting:
        raise RuntimeError(f"searches {sorted(waiting)} did not finish")
    return results


def settings_key(env_id: str, env_kwargs: Mapping[str, Any] | None, pga_g: float | None,
                 seed: int | None) -> dict[str, Any]:  # fmt: skip
    """The settings every oracle cache key holds: the env's resolved arguments, PGA and seed."""
    gymnasium.spec(env_id)  # a bad id raises here
    kw = {k: (v if isinstance(v, int | float | str | bool | type(None)) else repr(v))
          for k, v in env_kwargs_of(env_id, env_kwargs).items()}  # fmt: skip
    return {"env_id": env_id, "env_kwargs": kw, "pga_g": pga_g, "seed": seed}


def cached(cache: ResultCache | None, kind: str, records: Sequence[GroundMotion],
           key_of) -> tuple[dict[str, Any], list[GroundMotion], dict[str, dict]]:  # fmt: skip
    """``(hits by record name, records to compute, their keys)``; ``key_of(gm, digest)``."""
    hits, todo, keys = {}, [], {}
    for gm in records:
        if gm.name in hits or gm.name in keys:
            continue
        key = key_of(gm, record_digest(gm))
        hit = cache.get(kind, key) if cache is not None else None
        if hit is not None:
            hits[gm.name] = hit
        else:
            keys[gm.name] = key
            todo.append(gm)
    return hits, todo, keys


def full_rows(records: Sequence[GroundMotion], levels: Mapping[str, Sequence[float]], refs, *, env_id: str,
              env_kwargs, pga_g, seed, K: int, n_rows: int = MAX_ROWS) -> dict[str, dict]:  # fmt: skip
    """Every record's flat row (all J's, the criteria, the score) of its schedule ``levels[name]``,
    re-run with the accumulators."""
    recs = [gm for gm in records if gm.name in levels]
    if not recs:
        return {}
    runner = BatchRunner(env_id, env_kwargs, min(n_rows, len(recs)))
    ctrl = LevelSchedule(runner.env.single_env, levels=[0.0] * K)
    specs = [EpisodeSpec(gm, seed, pga_g, list(levels[gm.name])) for gm in recs]
    eps = runner.run(ctrl, specs, refs)
    return {ep.record: ep.row() for ep in eps}
