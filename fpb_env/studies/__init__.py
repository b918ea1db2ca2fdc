"""Studies at scale: multiple-stripe / incremental dynamic analysis over records x intensities x
bridge variants x controllers x seeds, run locally or on a Ray cluster, and fragility curves.

* :class:`Study` (:mod:`~fpb_env.studies.spec`) -- the declarative grid: :class:`Records`, a
  :class:`Ladder` of PGA or Sa(T, 5 %) stripes, :class:`Variant` bridges,
  :class:`ControllerSpec` controllers (``"module:Class"`` or a saved policy), the env id and
  seeds; JSON in and out; :func:`study_hash`.
* :func:`run` (:mod:`~fpb_env.studies.runner`) -- the table (pandas), one row per run, through
  the batched evaluation path of :mod:`fpb_env.benchmark`, with ``executor="local"`` or
  ``"ray"`` (:mod:`~fpb_env.studies.executors`); chunks saved to ``out`` as they complete, so
  a rerun resumes (:mod:`~fpb_env.studies.store`).
* Fragility (:mod:`~fpb_env.studies.fragility`, :mod:`~fpb_env.studies.damage`): damage states
  on the table's columns and lognormal fits with bootstrap intervals over recordings.

pandas, pyarrow and statsmodels are the ``[studies]`` extra and Ray the ``[distributed]``
extra; none of them is imported until used (``import fpb_env`` imports none, and
``import fpb_env.studies`` neither).

Units: SI inside; intensities ``*_g`` [g]; periods and durations ``*_s`` [s].
"""

from .damage import DEFAULT_DAMAGE_STATES, DamageState, default_damage_states, exceedances
from .fragility import LognormalFit, fit_fragility, fit_lognormal, lognormal_cdf, stripe_fractions
from .fragility_plot import plot_fragility
from .plan import Plan, Task, plan, study_hash
from .runner import run, validate
from .spec import ControllerSpec, Ladder, Records, Study, Variant
from .store import StudyExistsError

__all__ = ["DEFAULT_DAMAGE_STATES", "ControllerSpec", "DamageState", "Ladder", "LognormalFit", "Plan", "Records",
           "Study", "StudyExistsError", "Task", "Variant", "default_damage_states", "exceedances", "fit_fragility",
           "fit_lognormal", "lognormal_cdf", "plan", "plot_fragility", "run", "stripe_fractions", "study_hash",
           "validate"]
