"""Running controllers on fixed records: the benchmark's evaluation (now in the library,
:mod:`fpb_env.benchmark`) and the comparison's tuning.

* :func:`tune` -- grid search on training records (batched; :mod:`~agents.evaluation.tuning`):
  the comparison app's step, kept here.
* Every other name is :mod:`fpb_env.benchmark`'s, re-exported so the old paths keep working:
  :func:`run_batch`, :class:`BatchRunner`, :class:`EpisodeSpec`, :class:`BatchEpisode`
  (``agents.evaluation.batch`` is :mod:`fpb_env.benchmark.batch`); :func:`run_episode`,
  :func:`iter_episodes`, :func:`run_records`, :func:`make_env` (``.single``); :func:`references`
  and :func:`record_score` (``.scoring``: :mod:`fpb_env.benchmark.reference_bridges` and
  :mod:`fpb_env.benchmark.criterion`); :class:`ResultCache`, :func:`record_digest` (``.cache``);
  :data:`EVAL_KWARGS` and the env ids (``.common`` is :mod:`fpb_env.benchmark.settings`).

**Mean criterion** (:func:`fpb_env.benchmark.record_score`), per record, then averaged over
records: ``score = (J1_iso + J3_iso + J9 / J9_hinged) / 3``. Lower is better. Units: SI;
``pga_g`` [g]; ``tail_duration`` [s].
"""

from fpb_env.benchmark.batch import MAX_ROWS, BatchEpisode, BatchRunner, EpisodeSpec, env_kwargs_of, run_batch
from fpb_env.benchmark.cache import ResultCache, record_digest
from fpb_env.benchmark.criterion import record_score
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.settings import (
    DEVICE_ENV,
    DEVICE_ENV_V1,
    EVAL_KWARGS,
    FRICTION_ENV,
    FRICTION_ENV_V1,
    TAIL_DURATION,
    TIMING,
)
from fpb_env.benchmark.single import Episode, iter_episodes, make_env, run_episode, run_records

from . import batch, cache, common, scoring, single  # noqa: F401  (the old submodule paths)
from .tuning import TuneResult, tune

__all__ = ["DEVICE_ENV", "DEVICE_ENV_V1", "EVAL_KWARGS", "FRICTION_ENV", "FRICTION_ENV_V1", "MAX_ROWS",
           "TAIL_DURATION", "TIMING", "BatchEpisode", "BatchRunner", "Episode", "EpisodeSpec", "ResultCache",
           "TuneResult", "env_kwargs_of", "iter_episodes", "make_env", "record_digest", "record_score",
           "references", "run_batch", "run_episode", "run_records", "tune"]
