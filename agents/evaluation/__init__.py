"""Running controllers on fixed records: batched and single-env evaluation, the references, the
mean criterion, tuning.

* :func:`run_batch` -- every (seed, record) episode of a controller at once through the native
  vector env, with J1-J10 accumulated in the compiled step (:mod:`~agents.evaluation.batch`);
  :class:`BatchRunner` keeps its vector env for many runs.
* :func:`run_episode`, :func:`iter_episodes`, :func:`run_records` -- one ``gymnasium.make`` env,
  episode by episode, with full :class:`fpb_env.SimulationResult` histories
  (:mod:`~agents.evaluation.single`).
* :func:`references` -- the isolated, hinged and conventional bridges on the same records
  (batched, optionally cached in a :class:`ResultCache`); :func:`record_score` -- the mean
  criterion (:mod:`~agents.evaluation.scoring`).
* :func:`tune` -- grid search on training records (batched; :mod:`~agents.evaluation.tuning`).

**Mean criterion**, per record, then averaged over records:

    score = (J1_iso + J3_iso + J9 / J9_hinged) / 3

the peak pier shear and peak deck displacement relative to the isolated bridge, and the peak
abutment force relative to the hinged bridge (device level 1) on the same record. The isolated
bridge scores 2/3 (1, 1, 0). Lower is better. Under the v1 ids the float64 episode return is
minus this score (``tests/test_benchmark_reward.py``).

Every run lifts the displacement capacity (``EVAL_KWARGS``) so that every controller is judged
on the whole record, with a 5 s free-vibration tail. Units: SI; ``pga_g`` [g];
``tail_duration`` [s].
"""

from .batch import MAX_ROWS, BatchEpisode, BatchRunner, EpisodeSpec, env_kwargs_of, run_batch
from .cache import ResultCache, record_digest
from .common import (
    DEVICE_ENV,
    DEVICE_ENV_V1,
    EVAL_KWARGS,
    FRICTION_ENV,
    FRICTION_ENV_V1,
    TAIL_DURATION,
    TIMING,
)
from .scoring import record_score, references
from .single import Episode, iter_episodes, make_env, run_episode, run_records
from .tuning import TuneResult, tune

__all__ = ["DEVICE_ENV", "DEVICE_ENV_V1", "EVAL_KWARGS", "FRICTION_ENV", "FRICTION_ENV_V1", "MAX_ROWS",
           "TAIL_DURATION", "TIMING", "BatchEpisode", "BatchRunner", "Episode", "EpisodeSpec", "ResultCache",
           "TuneResult", "env_kwargs_of", "iter_episodes", "make_env", "record_digest", "record_score",
           "references", "run_batch", "run_episode", "run_records", "tune"]
