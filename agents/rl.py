"""Reinforcement-learning agents for ``fpb_env``: SB3 algorithms, zoo-style hyperparameters,
the training/validation record split and a loader that turns a saved run into a controller.

* :data:`ALGOS` maps the zoo's algorithm names to SB3 classes.
* :func:`load_hyperparams` reads ``agents/hyperparams/{algo}.yml`` (keyed by env id, with the
  rl-baselines3-zoo keys) and :func:`make_model` builds the model from such a dict.
* :func:`farfield_split` is the one train/validation split of the FEMA P695 far-field set.
  The test records (the paper's El Centro, Kobe and Mexico City records and the FEMA P695
  near-field set) appear nowhere in this module: never train or tune on them.
* :class:`MixedGroundMotions` mixes training motions (the env takes one ``ground_motions``
  source): each episode is a far-field training record with probability ``p_suite``, otherwise
  the env's own synthetic record; the PGA is drawn from the env's ``pga_range_g`` either way.
* :class:`RecordSchedule` plays a fixed list of (record, PGA) episodes in order, so that every
  evaluation of the ``EvalCallback`` sees exactly the same validation episodes.
* :class:`EpisodePeaks` flattens ``info["peaks"]`` at the last step into scalar keys for
  ``Monitor(info_keywords=PEAK_KEYS)`` (Monitor reads info only at the episode end, where the
  per-step keys such as ``pier_shear_kN`` hold just the last step's value).
* :func:`load_policy` returns an :class:`RLPolicy`: SB3's ``predict`` on raw env observations,
  with the run's saved ``VecNormalize`` observation statistics applied (never updated).

Units as in the env: peaks in kN and cm (suffix in the key), PGA in g.
"""

from __future__ import annotations

import ast
import json
import pickle
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

import fpb_env  # noqa: F401  (registers the env ids)
from fpb_env.motion.ground_motion import GroundMotion
from fpb_env.motion.suites import GroundMotionSuite, load_fema_p695

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC, "td3": TD3}
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
SPLIT_FRACTION = 0.75  # [-] share of far-field recordings (events) used for training
SPLIT_SEED = 2026  # fixed: the one train/validation split of the far-field set
VAL_PGA_G = (0.3, 0.6)  # [g] each validation record is played at these PGAs
PEAK_KEYS = ("peak_VP_kN", "peak_DB_cm", "peak_S_cm", "peak_FD_kN", "peak_AR_kN", "terminated")
# zoo keys that configure the run, not the algorithm's constructor
RUN_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "env_wrapper",
            "noise_type", "noise_std", "frame_stack", "callback", "vec_env_wrapper")  # fmt: skip


# --- hyperparameters ------------------------------------------------------------------------
def load_hyperparams(algo: str, env_id: str, folder: str | Path | None = None) -> dict[str, Any]:
    """The hyperparameters of ``algo`` for ``env_id`` from ``{folder}/{algo}.yml`` (a copy).

    Keys follow rl-baselines3-zoo; ``policy_kwargs`` stays a string until :func:`make_model`.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {algo!r}")
    path = Path(folder or HYPERPARAMS_DIR) / f"{algo}.yml"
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
    return ALGOS[algo](hyperparams.get("policy", "MlpPolicy"), env, seed=seed, device=device,
                       tensorboard_log=tensorboard_log, verbose=verbose, **kw)  # fmt: skip


# --- record split and wrappers --------------------------------------------------------------
def farfield_split(
    fraction: float = SPLIT_FRACTION, seed: int = SPLIT_SEED
) -> tuple[GroundMotionSuite, GroundMotionSuite]:
    """(train, validation) suites of the FEMA P695 far-field set, split by recording.

    ``GroundMotionSuite.split`` is applied to the component-``a`` suite (one entry per
    recording) with ``np.random.default_rng(seed)``; both horizontal components of a
    recording then go to the same side, since the two components of one station and event are
    strongly correlated (splitting them would leak validation motions into training).
    """
    full = load_fema_p695("farfield")
    train_a, _ = load_fema_p695("farfield", ("a",)).split(fraction, np.random.default_rng(seed))
    ids = {r.metadata["record_id"] for r in train_a}
    train = tuple(r for r in full if r.metadata["record_id"] in ids)
    val = tuple(r for r in full if r.metadata["record_id"] not in ids)
    return (GroundMotionSuite(train, "fema_p695_farfield/train"),
            GroundMotionSuite(val, "fema_p695_farfield/val"))  # fmt: skip


def _suite(source: GroundMotionSuite | str) -> GroundMotionSuite:
    if isinstance(source, GroundMotionSuite):
        return source
    parts = {"farfield-train": 0, "farfield-val": 1}
    if source not in parts:
        raise ValueError(f"suite must be a GroundMotionSuite or one of {sorted(parts)}")
    return farfield_split()[parts[source]]


class MixedGroundMotions(gym.Wrapper):
    """Each episode a record of ``suite`` with probability ``p_suite``, else the env's own
    (synthetic) motion; the PGA is drawn from the env's ``pga_range_g`` in both cases.

    The choice uses the wrapper's generator, seeded by ``reset(seed=...)``; an explicit
    ``options["ground_motion"]`` is passed through unchanged.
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


class EpisodePeaks(gym.Wrapper):
    """Adds the scalar episode peaks :data:`PEAK_KEYS` to the last step's ``info``."""

    def step(self, action):
        """Step; at the episode end add ``peak_*`` (max over piers) and ``terminated``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            pk = info.get("peaks", {})

            def top(prefix: str) -> float:
                vals = [v for k, v in pk.items() if re.fullmatch(prefix + r"\d+", k)]
                return max(vals) if vals else float("nan")

            info.update(peak_VP_kN=top("VP"), peak_DB_cm=top("DB"), peak_S_cm=top("S"),
                        peak_FD_kN=pk.get("FD", 0.0), peak_AR_kN=pk.get("AR", float("nan")),
                        terminated=bool(terminated))  # fmt: skip
        return obs, reward, terminated, truncated, info


def parse_wrappers(spec: Any) -> list[tuple[str, dict[str, Any]]]:
    """The zoo's ``env_wrapper`` value (a dotted class path, a ``{path: kwargs}`` dict, or a
    list of these) as a list of ``(path, kwargs)``."""
    if not spec:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((path, kw),) = item.items()
            out.append((path, dict(kw or {})))
        else:
            raise ValueError(f"env_wrapper entries are 'module.Class' or {{path: kwargs}}: {item!r}")
    return out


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


# --- trained policies -----------------------------------------------------------------------
class RLPolicy:
    """A trained SB3 model as a controller on raw env observations.

    ``predict`` normalises observations with the saved ``VecNormalize`` statistics (if any; a
    copy, never updated) and calls the model's ``predict``, which accepts single ``(n_obs,)``
    and batched ``(n_envs, n_obs)`` observations and returns actions in the env's action
    space (clipped or unscaled by SB3).
    """

    def __init__(self, model: BaseAlgorithm, vecnormalize: Any | None = None,
                 path: str | None = None) -> None:  # fmt: skip
        self.model, self.vecnormalize, self.path = model, vecnormalize, path
        self.observation_space = model.observation_space
        self.action_space = model.action_space

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """The observation as the model saw it in training (float32)."""
        obs = np.asarray(observation, dtype=np.float32)
        vn = self.vecnormalize
        if vn is None or not vn.norm_obs:
            return obs
        rms = vn.obs_rms
        out = (obs - rms.mean) / np.sqrt(rms.var + vn.epsilon)
        return np.clip(out, -vn.clip_obs, vn.clip_obs).astype(np.float32)

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        """SB3's ``PolicyPredictor.predict``: ``(action, state)``."""
        return self.model.predict(self.normalize(observation), state=state,
                                  episode_start=episode_start,
                                  deterministic=deterministic)  # fmt: skip

    def reset(self) -> None:
        """No internal state (MLP policies)."""

    def __repr__(self) -> str:
        return f"RLPolicy({type(self.model).__name__}, path={self.path!r})"


def _vecnormalize_path(model_path: Path) -> Path | None:
    cands = [model_path.parent / "vecnormalize.pkl"]
    m = re.fullmatch(r"(.*)_(\d+)_steps", model_path.stem)
    if m:  # CheckpointCallback: <prefix>_<N>_steps.zip beside <prefix>_vecnormalize_<N>_steps.pkl
        cands.insert(0, model_path.parent / f"{m[1]}_vecnormalize_{m[2]}_steps.pkl")
    return next((p for p in cands if p.is_file()), None)


def load_policy(path: str | Path, algo: str | None = None, vecnormalize: str | Path | None = None,
                device: str = "cpu") -> RLPolicy:  # fmt: skip
    """Load a saved model (``model.zip``, a checkpoint, or a run folder holding ``model.zip``).

    Parameters
    ----------
    path : str or Path
        The model file or its folder.
    algo : str, optional
        Key of :data:`ALGOS`; default from ``config.json`` beside the model, else each
        algorithm is tried.
    vecnormalize : str or Path, optional
        The ``VecNormalize`` pickle; default ``vecnormalize.pkl`` beside the model (or the
        checkpoint's ``*_vecnormalize_<N>_steps.pkl``); none found: no normalisation.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "model.zip"
    if not p.is_file() and p.with_suffix(".zip").is_file():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise FileNotFoundError(f"no model at {path}")
    cfg = p.parent / "config.json"
    if algo is None and cfg.is_file():
        algo = json.loads(cfg.read_text()).get("algo")
    names = [algo] if algo else list(ALGOS)
    model = None
    for name in names:
        try:
            model = ALGOS[name].load(p, device=device)
            break
        except Exception:  # noqa: BLE001  (wrong class for this file: try the next)
            if algo:
                raise
    if model is None:
        raise ValueError(f"{p} is not a model of any of {sorted(ALGOS)}")
    vn_path = Path(vecnormalize) if vecnormalize is not None else _vecnormalize_path(p)
    vn = None
    if vn_path is not None:
        with open(vn_path, "rb") as fh:
            vn = pickle.load(fh)
    return RLPolicy(model, vn, str(p))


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
