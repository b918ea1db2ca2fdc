"""The benchmark: its criterion, its reference bridges, and the evaluation of controllers on
fixed records, batched or one episode at a time.

* :func:`record_score` -- the per-record mean criterion (:mod:`~fpb_env.benchmark.criterion`,
  the one definition the v1 reward also uses):

      score = (J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged) / 3

  the peak pier shear and peak deck displacement relative to the isolated bridge, and the peak
  abutment force relative to the hinged bridge (device level 1) on the same record. The
  isolated bridge scores 2/3 (1, 1, 0). Lower is better. Under the v1 ids the float64 episode
  return is minus this score (``tests/test_benchmark_reward.py``).
* :func:`references` -- the isolated, hinged and conventional bridges on the same records
  (batched, optionally cached in a :class:`ResultCache`; :mod:`~fpb_env.benchmark.references`).
* :func:`run_batch` -- every (seed, record) episode of a controller at once through the native
  vector env, with J1-J10 accumulated in the compiled step (:mod:`~fpb_env.benchmark.batch`);
  :class:`BatchRunner` keeps its vector env for many runs.
* :func:`run_episode`, :func:`iter_episodes`, :func:`run_records` -- one ``gymnasium.make`` env,
  episode by episode, with full :class:`fpb_env.SimulationResult` histories
  (:mod:`~fpb_env.benchmark.single`).
* :data:`TASKS` -- the control suite's tasks: an env id, its criterion and its record split
  (:mod:`~fpb_env.benchmark.tasks`; the re-centring task :data:`RECENTRE_ENV` adds the residual
  bearing displacement over :data:`RESIDUAL_LIMIT` to the criterion; the yielding-pier task
  :data:`YIELD_ENV` the piers' ductility demand over :data:`DUCTILITY_LIMIT` and residual drift
  over :data:`DRIFT_LIMIT`).
* Controllers the library itself needs: the :class:`Controller` base class
  (:mod:`~fpb_env.benchmark.controller`), the passive :class:`ConstantLevel` and
  :class:`ConstantFriction` and the conventional bridge (:mod:`~fpb_env.benchmark.passive`),
  and saved SB3 policies (:func:`load_policy`, :mod:`~fpb_env.benchmark.policy`; their numpy
  fast path :func:`numpy_policy`, :mod:`~fpb_env.benchmark.fast_policy`).

Every run lifts the displacement capacity (:data:`EVAL_KWARGS`) so that every controller is
judged on the whole record, with a 5 s free-vibration tail.

The classical control laws, the learning, the tuning, the sweeps and the comparison app are the
``agents`` package, which builds on this one (``agents.evaluation``, ``agents.passive``,
``agents.base``, ``agents.policy`` and ``agents.fast_policy`` re-export these names); nothing
here imports ``agents``. The names load on first use, so ``import fpb_env.benchmark`` is cheap
and never imports stable-baselines3 or torch (only :func:`load_policy` does, when called).

Units: SI; ``pga_g`` [g]; ``tail_duration`` [s].
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name -> the submodule defining it (loaded on first access: the envs import
#: ``criterion`` while ``fpb_env`` itself is still being imported, so this package may not
#: import the evaluation modules eagerly)
_WHERE = {
    **dict.fromkeys(("DEVICE_ENV", "DEVICE_ENV_V1", "EVAL_KWARGS", "FRICTION_ENV", "FRICTION_ENV_V1",
                     "TAIL_DURATION", "TIMING"), "settings"),
    **dict.fromkeys(("N_TERMS", "TERMS", "record_score"), "criterion"),
    **dict.fromkeys(("conventional_measures", "references"), "reference_bridges"),
    **dict.fromkeys(("MAX_ROWS", "BatchEpisode", "BatchRunner", "EpisodeSpec", "env_kwargs_of", "run_batch"),
                    "batch"),
    **dict.fromkeys(("ResultCache", "record_digest"), "cache"),
    **dict.fromkeys(("Episode", "iter_episodes", "make_env", "run_episode", "run_records"), "single"),
    **dict.fromkeys(("Controller", "action_layout", "describe"), "controller"),
    **dict.fromkeys(("ConstantFriction", "ConstantLevel", "conventional_result", "friction_high", "friction_low",
                     "hinged", "isolated"), "passive"),
    **dict.fromkeys(("RLPolicy", "load_policy"), "policy"),
    **dict.fromkeys(("NumpyPolicy", "numpy_policy"), "fast_policy"),
    **dict.fromkeys(("DRIFT_LIMIT", "DUCTILITY_LIMIT", "RECENTRE_ENV", "RESIDUAL_LIMIT", "TASKS", "Task", "YIELD_ENV",
                     "recentre_score", "task", "yield_score"), "tasks"),
}  # fmt: skip

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value  # later lookups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
