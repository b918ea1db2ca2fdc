"""Trained SB3 policies as controllers: :class:`RLPolicy` and :func:`load_policy` moved to the
library, :mod:`fpb_env.benchmark.policy` (the studies evaluate saved policies); they stay
importable here, with :data:`ALGOS`, the SB3 classes by the zoo's algorithm names (this module
imports stable-baselines3; the library's imports it only when loading a model).
"""

from __future__ import annotations

from stable_baselines3.common.base_class import BaseAlgorithm

from fpb_env.benchmark.policy import ALGO_NAMES, RLPolicy, algo_class, load_policy, norm_obs_of

__all__ = ["ALGOS", "ALGO_NAMES", "RLPolicy", "algo_class", "load_policy", "norm_obs_of"]

ALGOS: dict[str, type[BaseAlgorithm]] = {name: algo_class(name) for name in ALGO_NAMES}
