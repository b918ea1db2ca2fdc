"""Trained SB3 policies as controllers: :class:`RLPolicy` and :func:`load_policy` (re-exported by
:mod:`agents.policy` and :mod:`agents.rl`).

stable-baselines3 (the ``[rl]`` extra) and torch are imported inside the functions that need
them only: ``import fpb_env.benchmark`` imports neither.

:func:`load_policy` reads two run layouts:

* ours (``fpb-env train``): ``<run>/model.zip``, ``<run>/vecnormalize.pkl`` and
  ``<run>/config.json`` (``algo``, ``hyperparams.normalize``, ``hyperparams.frame_stack``);
  also ``<run>/best_model/best_model.zip`` and ``<run>/checkpoints/rl_model_<N>_steps.zip``
  with their own statistics beside them;
* rl-baselines3-zoo's: ``<log>/<algo>/<env>_<k>/<env>.zip`` (or ``best_model.zip``,
  ``rl_model_<N>_steps.zip``) with ``<run>/<env>/vecnormalize.pkl`` and ``<run>/<env>/config.yml``
  (``normalize``, ``frame_stack``) and ``args.yml`` (``algo``).

A run trained with observation normalisation whose statistics are missing is refused
(``ValueError`` naming the path): the policy would see observations on the wrong scale.
Frame-stacked policies (``frame_stack: k``, ``VecFrameStack`` over ``VecNormalize`` as the zoo
and ``fpb-env train`` build them) get raw single observations: :meth:`RLPolicy.predict`
normalises each frame, then stacks the last ``k`` per env itself.
"""

from __future__ import annotations

import json
import pickle
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from gymnasium import spaces

from .policy_maps import action_map_of, parse_wrappers

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

#: the algorithms of :func:`algo_class` by name, tried in this order when a run names none
ALGO_NAMES = ("ppo", "sac", "td3")
_CHECKPOINT = re.compile(r"(.*)_(\d+)_steps")


class RLPolicy:
    """A trained SB3 model as a controller on raw env observations.

    ``predict`` normalises observations with the saved ``VecNormalize`` statistics (if any; a
    copy, never updated), stacks the last ``frame_stack`` of them per env (zeros before the
    episode's first, as ``VecFrameStack``) and calls the model's ``predict``, which accepts
    single ``(n_obs,)`` and batched ``(n_envs, n_obs)`` observations and returns actions in the
    env's action space (clipped or unscaled by SB3).

    Parameters
    ----------
    model : BaseAlgorithm
        The SB3 model.
    vecnormalize : VecNormalize, optional
        Its observation statistics (per single frame).
    path : str, optional
        Where the model was loaded from (for ``repr``).
    frame_stack : int
        Number of stacked observations the model takes (1: none).
    action_map : callable, optional
        The run's agent-side action map (:mod:`~fpb_env.benchmark.policy_maps`): model output
        -> env action.
    """

    def __init__(self, model: BaseAlgorithm, vecnormalize: Any | None = None,
                 path: str | None = None, frame_stack: int = 1,
                 action_map: Any | None = None) -> None:  # fmt: skip
        self.model, self.vecnormalize, self.path = model, vecnormalize, path
        self.action_map = action_map
        k = int(frame_stack)
        space = model.observation_space
        if k < 1 or (k > 1 and (space.shape is None or len(space.shape) != 1 or space.shape[0] % k)):
            raise ValueError(f"frame_stack={frame_stack!r} does not divide the model's observation "
                             f"shape {space.shape}")  # fmt: skip
        self.frame_stack = k
        if k > 1:  # VecFrameStack's space repeats each bound k times (np.repeat)
            space = spaces.Box(space.low[::k], space.high[::k], dtype=space.dtype)
        self.observation_space = space
        self.action_space = model.action_space
        self._frames: np.ndarray | None = None  # (n_envs, k * n_obs) stacked, normalised
        self._fresh = np.zeros(0, dtype=bool)  # rows whose next observation starts an episode

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """The observation (one frame) as the model saw it in training (float32)."""
        obs = np.asarray(observation, dtype=np.float32)
        vn = self.vecnormalize
        if vn is None or not vn.norm_obs:
            return obs
        rms = vn.obs_rms
        out = (obs - rms.mean) / np.sqrt(rms.var + vn.epsilon)
        return np.clip(out, -vn.clip_obs, vn.clip_obs).astype(np.float32)

    def stack(self, observation: np.ndarray, episode_start: np.ndarray | None = None) -> np.ndarray:
        """Push the normalised ``observation`` ``(n_obs,)`` or ``(n_envs, n_obs)`` into the
        per-env frame buffers and return the stacked observations (oldest frame first)."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        n, width = batch.shape
        if self._frames is None or self._frames.shape != (n, width * self.frame_stack):
            self._frames = np.zeros((n, width * self.frame_stack), dtype=np.float32)
            self._fresh = np.ones(n, dtype=bool)
        if episode_start is not None:
            self._fresh |= np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n,))
        frames = self._frames
        frames[self._fresh] = 0.0
        self._fresh[:] = False
        frames[:, :-width] = frames[:, width:].copy()
        frames[:, -width:] = batch
        return frames[0].copy() if single else frames.copy()

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:  # fmt: skip
        """SB3's ``PolicyPredictor.predict``: ``(action, state)``; ``episode_start`` (per env)
        also restarts the frame stack of the envs it flags."""
        obs = self.normalize(observation)
        if self.frame_stack > 1:
            obs = self.stack(obs, episode_start)
        action, state = self.model.predict(obs, state=state, episode_start=episode_start,
                                           deterministic=deterministic)  # fmt: skip
        if self.action_map is not None:
            action = self.action_map(action)
        return action, state

    def reset(self) -> None:
        """Start a new episode in every env (clears the frame stacks; MLP policies have no
        other state)."""
        self._fresh[:] = True

    def __repr__(self) -> str:
        stack = f", frame_stack={self.frame_stack}" if self.frame_stack > 1 else ""
        return f"RLPolicy({type(self.model).__name__}, path={self.path!r}{stack})"


class _ZooLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that reads the zoo's ``config.yml``/``args.yml`` (``OrderedDict`` tags)
    as plain dicts, without the unsafe loader."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
    (pairs,) = loader.construct_sequence(node, deep=True)
    return {k: v for k, v in pairs}


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)


def _read_yaml(path: Path) -> dict[str, Any]:
    with open(path) as fh:
        return yaml.load(fh, Loader=_ZooLoader) or {}  # noqa: S506  (a safe loader subclass)


def norm_obs_of(normalize: Any) -> bool:
    """Whether the zoo's ``normalize`` value (bool, dict, or ``"dict(...)"`` string)
    normalised the observations."""
    if isinstance(normalize, str):
        normalize = eval(normalize, {"dict": dict})  # noqa: S307  (the zoo's own syntax)
    if isinstance(normalize, dict):
        return bool(normalize.get("norm_obs", True))
    return bool(normalize)


def _locate(path: Path) -> tuple[Path, str, dict[str, Any], list[Path]]:
    """The model file of ``path``, its layout (``"ours"``, ``"zoo"`` or ``"bare"``), the run
    metadata (``algo``, ``normalize``, ``frame_stack`` where known) and the candidate
    ``VecNormalize`` files, best first."""
    p = path
    if p.is_dir():
        zoo = _zoo_params(p)
        if (p / "model.zip").is_file() or zoo is None:
            p = p / "model.zip"
        else:
            p = next((f for f in (p / f"{zoo.name}.zip", p / "best_model.zip") if f.is_file()),
                     p / f"{zoo.name}.zip")  # fmt: skip
    if not p.is_file() and p.with_suffix(".zip").is_file():
        p = p.with_suffix(".zip")
    if not p.is_file():
        raise FileNotFoundError(f"no model at {path}")
    beside: list[Path] = []
    m = _CHECKPOINT.fullmatch(p.stem)
    if m:  # CheckpointCallback: <prefix>_<N>_steps.zip beside <prefix>_vecnormalize_<N>_steps.pkl
        beside.append(p.parent / f"{m[1]}_vecnormalize_{m[2]}_steps.pkl")
    for run in (p.parent, p.parent.parent):
        cfg = run / "config.json"
        if cfg.is_file():
            c = json.loads(cfg.read_text())
            hp = c.get("hyperparams", {})
            meta = {"algo": c.get("algo"), "normalize": hp.get("normalize", False),
                    "frame_stack": hp.get("frame_stack"), "env_wrapper": hp.get("env_wrapper")}  # fmt: skip
            return p, "ours", meta, [*beside, p.parent / "vecnormalize.pkl"]
    zoo = _zoo_params(p.parent, p.stem)
    if zoo is not None:
        cfg = _read_yaml(zoo / "config.yml") if (zoo / "config.yml").is_file() else {}
        args = _read_yaml(zoo / "args.yml") if (zoo / "args.yml").is_file() else {}
        meta = {"algo": args.get("algo"), "normalize": cfg.get("normalize", False),
                "frame_stack": cfg.get("frame_stack"), "env_wrapper": cfg.get("env_wrapper")}  # fmt: skip
        return p, "zoo", meta, [*beside, zoo / "vecnormalize.pkl"]
    return p, "bare", {}, [*beside, p.parent / "vecnormalize.pkl"]


def _zoo_params(run: Path, stem: str | None = None) -> Path | None:
    """The zoo's parameter folder ``<run>/<env>/`` (holding ``config.yml`` or ``args.yml``), the
    one named ``stem`` first."""
    if not run.is_dir():
        return None
    found = sorted(d for d in run.iterdir()
                   if d.is_dir() and ((d / "config.yml").is_file() or (d / "args.yml").is_file()))  # fmt: skip
    named = [d for d in found if d.name == stem]
    return (named or found or [None])[0]


def algo_class(name: str) -> type[BaseAlgorithm]:
    """The SB3 (or sb3-contrib) class of the zoo's algorithm name ``name``."""
    import importlib

    from stable_baselines3.common.base_class import BaseAlgorithm

    if name in ALGO_NAMES:
        return getattr(importlib.import_module("stable_baselines3"), name.upper())
    for module in ("stable_baselines3", "sb3_contrib"):
        try:
            cls = getattr(importlib.import_module(module), name.upper(), None)
        except ImportError:
            continue
        if isinstance(cls, type) and issubclass(cls, BaseAlgorithm):
            return cls
    raise ValueError(f"unknown algorithm {name!r}; known: {sorted(ALGO_NAMES)} (and sb3-contrib's)")


def load_policy(path: str | Path, algo: str | None = None, vecnormalize: str | Path | None = None,
                device: str = "cpu", frame_stack: int | None = None) -> RLPolicy:  # fmt: skip
    """Load a saved model of either run layout (see the module doc) as an :class:`RLPolicy`.

    Parameters
    ----------
    path : str or Path
        The model file, or a run folder (ours: its ``model.zip``; the zoo's: its ``<env>.zip``,
        else ``best_model.zip``).
    algo : str, optional
        The algorithm (one of :data:`ALGO_NAMES`, or a zoo name); default from the run's
        ``config.json`` or ``args.yml``, else each of :data:`ALGO_NAMES` is tried.
    vecnormalize : str or Path, optional
        The ``VecNormalize`` pickle; default the one of the model (a checkpoint's
        ``*_vecnormalize_<N>_steps.pkl``, else ``vecnormalize.pkl`` beside the model, or in
        the zoo's ``<run>/<env>/``).
    device : str
        Torch device.
    frame_stack : int, optional
        Stacked frames; default the run's ``frame_stack`` (1 without one).

    Raises
    ------
    FileNotFoundError
        No model at ``path``, or no file at ``vecnormalize``.
    ValueError
        The run normalised observations and its statistics are missing, or the statistics or
        the frame stack do not fit the model.
    """
    p, layout, meta, cands = _locate(Path(path))
    algo = algo or meta.get("algo")
    names = [algo] if algo else list(ALGO_NAMES)
    model = None
    for name in names:
        try:
            model = algo_class(name).load(p, device=device)
            break
        except Exception:  # noqa: BLE001  (wrong class for this file: try the next)
            if algo:
                raise
    if model is None:
        raise ValueError(f"{p} is not a model of any of {sorted(ALGO_NAMES)}")
    needs = norm_obs_of(meta.get("normalize", False))
    if vecnormalize is not None:
        vn_path: Path | None = Path(vecnormalize)
        if not vn_path.is_file():
            raise FileNotFoundError(f"no VecNormalize statistics at {vecnormalize}")
    elif layout == "bare" or needs:
        vn_path = next((c for c in cands if c.is_file()), None)
        if vn_path is None and needs:
            raise ValueError(
                f"{p}: the run normalised observations (normalize={meta.get('normalize')!r}) but its "
                f"VecNormalize statistics are missing (looked for {[str(c) for c in cands]}); pass "
                "vecnormalize=PATH"
            )
        if layout == "zoo" and vn_path is not None and _CHECKPOINT.fullmatch(p.stem) and vn_path == cands[-1]:
            warnings.warn(f"{p}: the zoo saves no statistics with its checkpoints; using the run's "
                          f"{vn_path} (those of its best or last model)", stacklevel=2)  # fmt: skip
    else:
        vn_path = None
    vn = None
    if vn_path is not None:
        with open(vn_path, "rb") as fh:
            vn = pickle.load(fh)
    k = int(frame_stack if frame_stack is not None else meta.get("frame_stack") or 1)
    policy = RLPolicy(model, vn, str(p), frame_stack=k,
                      action_map=action_map_of(parse_wrappers(meta.get("env_wrapper"))))
    if vn is not None and vn.norm_obs:
        n_obs = int(np.prod(policy.observation_space.shape))
        if vn.obs_rms.mean.shape != (n_obs,):
            raise ValueError(f"{vn_path}: statistics of shape {vn.obs_rms.mean.shape} do not fit the model's "
                             f"observations ({n_obs},) x frame_stack {k}")  # fmt: skip
    return policy
