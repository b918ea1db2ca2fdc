"""Reinforcement-learning agents for ``fpb_env``: SB3 algorithms, zoo-style hyperparameters,
the training/validation record split and a loader that turns a saved run into a controller.

* :data:`ALGOS` maps the zoo's algorithm names to SB3 classes.
* :func:`load_hyperparams` reads ``agents/hyperparams/{algo}.yml`` (keyed by env id, with the
  rl-baselines3-zoo keys; or any such file) and :func:`make_model` builds the model from such
  a dict.
* :func:`farfield_split` is the one train/validation split of the FEMA P695 far-field set
  (``fpb_env.motion.suites.farfield_split``, re-exported; the env sources
  ``"farfield-train"`` and ``"farfield-val"`` are its two sides).
  The test records (the paper's El Centro, Kobe and Mexico City records and the FEMA P695
  near-field set) appear nowhere in this module: never train or tune on them.
* :class:`MixedGroundMotions` mixes training motions as a wrapper: each episode is a far-field
  training record with probability ``p_suite``, otherwise the env's own motion; the PGA is
  drawn from the env's ``pga_range_g`` either way. Superseded by the env's own mixed source,
  ``ground_motions={"mix": ["farfield-train", "synthetic"], "p": [p, 1 - p]}`` (which also runs
  in the native vector env); kept so that the v0 configurations and models reproduce.
* :class:`RecordSchedule` plays a fixed list of (record, PGA) episodes in order, so that every
  evaluation of the ``EvalCallback`` sees exactly the same validation episodes.
* :class:`EpisodePeaks` (a gym wrapper) and :class:`VecEpisodePeaks` (over a ``VecEnv``, e.g.
  the native vector env's SB3 adapter) flatten ``info["peaks"]`` at the last step into the
  scalar keys :data:`PEAK_KEYS` for ``Monitor`` / ``VecMonitor(info_keywords=PEAK_KEYS)``
  (they read info only at the episode end, where the per-step keys such as ``pier_shear_kN``
  hold just the last step's value).
* :func:`load_policy` returns an :class:`RLPolicy` (both from :mod:`agents.policy`): SB3's
  ``predict`` on raw env observations, with the run's saved ``VecNormalize`` observation
  statistics applied (never updated) and its frames stacked.

Units as in the env: peaks in kN and cm (suffix in the key), PGA in g.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise
from stable_baselines3.common.vec_env import VecEnvWrapper

import fpb_env  # noqa: F401  (registers the env ids)
from agents.policy import ALGOS, RLPolicy, load_policy  # noqa: F401  (re-exported)
from fpb_env.benchmark.policy_maps import parse_wrappers  # noqa: F401  (re-exported)
from fpb_env.motion.ground_motion import GroundMotion
from fpb_env.motion.suites import (  # noqa: F401  (farfield_split and its constants re-exported)
    FARFIELD_SPLITS,
    SPLIT_FRACTION,
    SPLIT_SEED,
    GroundMotionSuite,
    farfield_split,
)

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
VAL_PGA_G = (0.3, 0.6)  # [g] each validation record is played at these PGAs
PEAK_KEYS = ("peak_VP_kN", "peak_DB_cm", "peak_S_cm", "peak_FD_kN", "peak_AR_kN", "terminated")
# zoo keys that configure the run, not the algorithm's constructor
RUN_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "env_wrapper",
            "noise_type", "noise_std", "frame_stack", "callback", "vec_env_wrapper",
            "zero_action_head")  # fmt: skip


# --- hyperparameters ------------------------------------------------------------------------
def load_hyperparams(algo: str, env_id: str, folder: str | Path | None = None) -> dict[str, Any]:
    """The hyperparameters of ``algo`` for ``env_id`` (a copy).

    Parameters
    ----------
    algo : str
        A key of :data:`ALGOS`.
    env_id : str
        The env id (the YAML key).
    folder : str or Path, optional
        A folder of ``{algo}.yml`` files (default :data:`HYPERPARAMS_DIR`), or one YAML file
        (as the zoo's ``--conf-file``, e.g. ``agents/hyperparams/ppo_fs.yml``).

    Notes
    -----
    Keys follow rl-baselines3-zoo; ``policy_kwargs`` stays a string until :func:`make_model`.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {algo!r}")
    base = Path(folder or HYPERPARAMS_DIR)
    path = base if base.suffix in (".yml", ".yaml") else base / f"{algo}.yml"
    with open(path) as fh:
        table = yaml.safe_load(fh) or {}
    if env_id not in table:
        raise KeyError(f"no hyperparameters for {env_id!r} in {path}; known: {sorted(table)}")
    return dict(table[env_id])


def _schedule(value: Any) -> Any:
    """Zoo's ``lin_3e-4`` strings: a linear schedule from the value to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return float(value) if isinstance(value, str) else value


def model_kwargs(hyperparams: dict[str, Any], n_actions: int) -> dict[str, Any]:
    """The algorithm constructor's keyword arguments from a zoo-style dict (as the zoo does)."""
    kw = {k: v for k, v in hyperparams.items() if k not in RUN_KEYS}
    if isinstance(kw.get("policy_kwargs"), str):
        kw["policy_kwargs"] = eval(kw["policy_kwargs"], {"dict": dict, "nn": _nn()})  # noqa: S307
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = tuple(kw["train_freq"])
    noise = hyperparams.get("noise_type")
    if noise:
        sigma = float(hyperparams.get("noise_std", 0.1)) * np.ones(n_actions)
        cls = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if noise not in cls:
            raise ValueError(f"noise_type must be one of {sorted(cls)}, got {noise!r}")
        kw["action_noise"] = cls[noise](np.zeros(n_actions), sigma)
    return kw


def _nn():
    import torch.nn as nn

    return nn


def make_model(algo: str, env, hyperparams: dict[str, Any], seed: int | None = None,
               device: str = "cpu", tensorboard_log: str | None = None,
               verbose: int = 0) -> BaseAlgorithm:  # fmt: skip
    """A new SB3 model of ``algo`` on the (vectorised) ``env`` with zoo-style ``hyperparams``."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {algo!r}")
    kw = model_kwargs(hyperparams, int(np.prod(env.action_space.shape)))
    model = ALGOS[algo](hyperparams.get("policy", "MlpPolicy"), env, seed=seed, device=device,
                        tensorboard_log=tensorboard_log, verbose=verbose, **kw)  # fmt: skip
    if hyperparams.get("zero_action_head"):
        zero_action_head(model)
    return model


def zero_action_head(model: BaseAlgorithm) -> None:
    """Zero the last layer of the policy's action mean (weights and bias), so that the untrained
    deterministic policy outputs 0 for every observation: with an action map centred at a tuned
    passive level (:class:`agents.action_maps.LogLevelAction`) training starts exactly at that
    passive (issue 22). PPO / A2C: ``policy.action_net``; SAC / TD3: the actor's last layer."""
    import torch

    pol = model.policy
    if hasattr(pol, "action_net"):
        layer = pol.action_net
    elif hasattr(pol, "actor") and hasattr(pol.actor, "mu"):
        mu = pol.actor.mu
        linear = [m for m in mu.modules() if isinstance(m, torch.nn.Linear)]  # TD3: Linear then Tanh
        layer = mu if isinstance(mu, torch.nn.Linear) else linear[-1]
    else:
        raise ValueError(f"zero_action_head: no action layer found on {type(pol).__name__}")
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()


# --- record split and wrappers --------------------------------------------------------------
def _suite(source: GroundMotionSuite | str) -> GroundMotionSuite:
    if isinstance(source, GroundMotionSuite):
        return source
    if source not in FARFIELD_SPLITS:
        raise ValueError(f"suite must be a GroundMotionSuite or one of {sorted(FARFIELD_SPLITS)}, got {source!r}")
    return farfield_split()[FARFIELD_SPLITS[source]]


class MixedGroundMotions(gym.Wrapper):
    """Each episode a record of ``suite`` with probability ``p_suite``, else the env's own
    (synthetic) motion; the PGA is drawn from the env's ``pga_range_g`` in both cases.

    The choice uses the wrapper's generator, seeded by ``reset(seed=...)``; an explicit
    ``options["ground_motion"]`` is passed through unchanged. Superseded by the env's mixed
    source ``ground_motions={"mix": [suite, "synthetic"], "p": [p_suite, 1 - p_suite]}`` (the
    same distribution, drawn with the env's ``np_random``, so a different stream); kept, with
    its stream, for the v0 configurations and models.
    """

    def __init__(self, env: gym.Env, suite: GroundMotionSuite | str = "farfield-train",
                 p_suite: float = 0.4) -> None:  # fmt: skip
        super().__init__(env)
        if not 0.0 <= float(p_suite) <= 1.0:
            raise ValueError(f"p_suite must be in [0, 1], got {p_suite!r}")
        self.suite, self.p_suite = _suite(suite), float(p_suite)
        self._rng: np.random.Generator | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Choose the source of the episode's motion, then reset the env."""
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(None if seed is None else [int(seed), 8461])
        options = dict(options or {})
        if "ground_motion" not in options and self._rng.random() < self.p_suite:
            options["ground_motion"] = self.suite.sample(self._rng)
        return self.env.reset(seed=seed, options=options)


class RecordSchedule(gym.Wrapper):
    """Plays ``episodes`` [(GroundMotion or record name, pga_g or None), ...] in order,
    cycling; :meth:`restart` goes back to the first (call it before each evaluation)."""

    def __init__(self, env: gym.Env, episodes: Sequence[tuple[GroundMotion | str, Any]]) -> None:
        super().__init__(env)
        self.episodes = list(episodes)
        if not self.episodes:
            raise ValueError("episodes must not be empty")
        self._next = 0

    def restart(self) -> None:
        """The next reset plays the first episode."""
        self._next = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset into the next scheduled (record, PGA)."""
        gm, pga = self.episodes[self._next % len(self.episodes)]
        self._next += 1
        return self.env.reset(seed=seed, options={**(options or {}), "ground_motion": gm,
                                                  "pga_g": pga})  # fmt: skip


def validation_schedule(pgas: Sequence[float] = VAL_PGA_G) -> list[tuple[GroundMotion, float]]:
    """Every far-field validation record at every PGA of ``pgas`` [g]."""
    return [(gm, float(p)) for p in pgas for gm in farfield_split()[1]]


def peak_summary(peaks: dict[str, float], terminated: bool) -> dict[str, Any]:
    """The scalar :data:`PEAK_KEYS` of an episode's ``info["peaks"]`` (max over piers; NaN for
    what the peaks lack, e.g. an episode cut by the time-limit cap; FD 0 without a device)."""

    def top(prefix: str) -> float:
        vals = [v for k, v in peaks.items() if re.fullmatch(prefix + r"\d+", k)]
        return max(vals) if vals else float("nan")

    return {"peak_VP_kN": top("VP"), "peak_DB_cm": top("DB"), "peak_S_cm": top("S"),
            "peak_FD_kN": peaks.get("FD", 0.0),
            "peak_AR_kN": peaks.get("AR", float("nan")), "terminated": bool(terminated)}  # fmt: skip


class EpisodePeaks(gym.Wrapper):
    """Adds the scalar episode peaks :data:`PEAK_KEYS` to the last step's ``info``."""

    def step(self, action):
        """Step; at the episode end add ``peak_*`` (max over piers) and ``terminated``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info.update(peak_summary(info.get("peaks", {}), terminated))
        return obs, reward, terminated, truncated, info


class VecEpisodePeaks(VecEnvWrapper):
    """:class:`EpisodePeaks` over an SB3 ``VecEnv``: adds :data:`PEAK_KEYS` to the info of every
    sub-env whose episode ended (``terminated`` is ``not info["TimeLimit.truncated"]``), so that
    a ``VecMonitor(info_keywords=PEAK_KEYS)`` on top logs them."""

    def reset(self):
        """Reset the wrapped ``VecEnv``."""
        return self.venv.reset()

    def step_wait(self):
        """Step; complete the infos of the sub-envs that ended."""
        obs, rewards, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones).tolist():
            info = infos[i]
            info.update(peak_summary(info.get("peaks", {}), not info.get("TimeLimit.truncated", False)))
        return obs, rewards, dones, infos


def _resolve(path: str) -> Any:
    import importlib

    module, _, name = path.rpartition(".")
    return getattr(importlib.import_module(module), name)


def make_env(env_id: str, wrappers: Sequence[tuple[str, dict[str, Any]]] = (),
             **env_kwargs: Any) -> gym.Env:  # fmt: skip
    """``gymnasium.make(env_id, **env_kwargs)`` wrapped in ``wrappers`` (``(dotted class
    path, kwargs)`` pairs, innermost first) and :class:`EpisodePeaks`: a picklable factory for
    ``make_vec_env(functools.partial(make_env, env_id, wrappers), ...)``."""
    env = gym.make(env_id, **env_kwargs)
    for path, kw in wrappers:
        env = _resolve(path)(env, **kw)
    return EpisodePeaks(env)


def parse_kv(items: Sequence[str] | None) -> dict[str, Any]:
    """Zoo-style ``key:value`` arguments; values by ``ast.literal_eval``, else kept as strings."""
    out: dict[str, Any] = {}
    for item in items or ():
        if ":" not in item:
            raise ValueError(f"expected key:value, got {item!r}")
        key, raw = item.split(":", 1)
        try:
            out[key] = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            out[key] = raw
    return out
