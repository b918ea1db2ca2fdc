"""The checks of ``fpb-env train``'s flags, made before anything is built.

:func:`check` turns every unusable flag into a :class:`fpb_env.commands.outputs.UsageError`
naming the flag and the value (the command prints it as one ``error: ...`` line, exit status 2):
the env id (registered, an fpb_env env), ``-n``, ``--n-envs``, ``--seed``, ``--val-pga``,
``--device``, the hyperparameter file and every ``-params`` key (known to the algorithm, of the
right type and range, ``policy_kwargs`` evaluable), and ``--env-kwargs`` (known to the env, no
bool or string where the env takes a number, then the env built once, so that its own refusal
comes first). :func:`budget_notice` says when SB3 rounds ``-n`` up to whole rollouts.
"""

from __future__ import annotations

import argparse
import inspect
import math
import numbers
import os
import warnings
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from agents import rl
from agents.action_maps import ACTION_MAPS
from fpb_env.commands.outputs import UsageError
from fpb_env.model import _validate as v

FPB_ENTRY_POINT = "fpb_env.envs.bridge_env:FPBBridgeEnv"
MAX_SEED = 2**31 - 1  # the run adds the steps done and 10_000 (eval env): numpy takes seeds < 2**32
# -params keys that a flag sets (the model's constructor gets them from the flag)
BY_FLAG = {"seed": "--seed", "device": "--device", "verbose": "--verbose", "tensorboard_log": "--tensorboard-log",
           "env": "--env"}  # fmt: skip
# integer keys -> their lowest value (SB3: gradient_steps -1 = as many as env steps, sde_sample_freq -1 = never)
INTS = {"n_timesteps": 1, "n_envs": 1, "n_steps": 1, "batch_size": 1, "n_epochs": 1, "buffer_size": 1,
        "learning_starts": 0, "frame_stack": 1, "policy_delay": 1, "target_update_interval": 1,
        "gradient_steps": -1, "sde_sample_freq": -1, "stats_window_size": 1}  # fmt: skip
# real keys -> (low, high, low open); None allowed for the *_OPTIONAL ones
REALS = {"learning_rate": (0.0, math.inf, True), "gamma": (0.0, 1.0, False), "gae_lambda": (0.0, 1.0, False),
         "clip_range": (0.0, math.inf, True), "clip_range_vf": (0.0, math.inf, True),
         "ent_coef": (0.0, math.inf, False), "vf_coef": (0.0, math.inf, False),
         "max_grad_norm": (0.0, math.inf, True), "tau": (0.0, 1.0, True), "target_kl": (0.0, math.inf, True),
         "noise_std": (0.0, math.inf, False), "target_policy_noise": (0.0, math.inf, False),
         "target_noise_clip": (0.0, math.inf, False)}  # fmt: skip
REALS_OPTIONAL = ("clip_range_vf", "target_kl")
SCHEDULES = ("learning_rate", "clip_range", "clip_range_vf")  # may be the zoo's "lin_<value>"
BOOLS = ("use_sde", "normalize_advantage", "optimize_memory_usage", "use_sde_at_warmup")


@dataclass(frozen=True)
class Checked:
    """What the checks resolved: the hyperparameters, env kwargs, wrappers and vec-env mode."""

    hyperparams: dict[str, Any]
    env_kwargs: dict[str, Any]
    wrappers: list
    mode: str


def _flag_number(option: str, value, check, **kw):
    """``check(option, value, **kw)`` (a :mod:`fpb_env.model._validate` check) as a UsageError."""
    try:
        return check(option, value, **kw)
    except (TypeError, ValueError) as exc:
        raise UsageError(str(exc)) from None


def env_id_of(option_value: str) -> tuple[str, Any]:
    """The id of ``--env`` (a ``fpb_env:`` prefix dropped) and its spec; refuses an unknown id
    or another package's env."""
    env_id = option_value.removeprefix("fpb_env:")
    try:
        spec = gym.spec(env_id)
    except gym.error.Error:
        known = sorted(k for k, s in gym.registry.items() if s.entry_point == FPB_ENTRY_POINT)
        raise UsageError(f"--env {option_value!r} is not a registered env id; the fpb_env ids: {known}") from None
    if spec.entry_point != FPB_ENTRY_POINT:
        raise UsageError(f"--env {option_value!r} is not an fpb_env environment (entry point "
                         f"{spec.entry_point!r}): fpb-env train trains on the fpb_env/ ids")  # fmt: skip
    return env_id, spec


def parse_pairs(option: str, items) -> dict[str, Any]:
    """``key:value`` items (:func:`agents.rl.parse_kv`) with the option named in a refusal."""
    for item in items or ():
        key = item.split(":", 1)[0]
        if ":" not in item or not key.strip():
            raise UsageError(f"{option} expects key:value items, got {item!r}")
    return rl.parse_kv(items)


def _known_keys(algo: str) -> set[str]:
    from agents.policy import algo_class

    names = set(inspect.signature(algo_class(algo).__init__).parameters)
    return (names | set(rl.RUN_KEYS)) - {"self", "env", "_init_setup_model", "args", "kwargs"}


def _real(key: str, value) -> None:
    low, high, low_open = REALS[key]
    if value is None and key in REALS_OPTIONAL:
        return
    if key in SCHEDULES and isinstance(value, str) and value.startswith("lin_"):
        try:
            value = float(value[4:])
        except ValueError:
            raise ValueError(f"{key} {value!r}: a zoo schedule is lin_<number>") from None
    if key == "ent_coef" and isinstance(value, str) and (value == "auto" or value.startswith("auto_")):
        return  # SAC's learned entropy coefficient (its start value after "auto_")
    v.number(key, value, low=low, high=high, low_open=low_open)


def check_hyperparams(algo: str, hp: dict[str, Any], given: dict[str, Any]) -> None:
    """Refuse an unknown key of ``-params`` (``given``), and any value of ``hp`` (the file's
    and ``given``'s) of the wrong type or out of range, naming where it came from."""
    known = _known_keys(algo)
    for key in given:
        if key in BY_FLAG:
            raise UsageError(f"-params {key}: set by the flag {BY_FLAG[key]}, not by -params")
        if key not in known:
            raise UsageError(f"-params {key}:{given[key]!r}: {algo} has no hyperparameter {key!r}; "
                             f"known: {sorted(known - set(BY_FLAG))}")  # fmt: skip
    for key, value in hp.items():
        where = f"-params {key}:{value!r}" if key in given else f"the hyperparameter file's {key}: {value!r}"
        try:
            if key in INTS:
                if isinstance(value, float) and value.is_integer():
                    value = int(value)  # YAML's !!float 5e5
                v.integer(key, value, low=INTS[key])
            elif key in REALS:
                _real(key, value)
            elif key in BOOLS:
                v.boolean(key, value)
            elif key == "train_freq":
                steps = value[0] if isinstance(value, list | tuple) and len(value) == 2 else value
                v.integer(key, steps, low=1)
                if isinstance(value, list | tuple) and value[1] not in ("step", "episode"):
                    raise ValueError(f"train_freq's unit must be 'step' or 'episode', got {value[1]!r}")
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{where}: {exc}") from None
    for key in ("policy_kwargs", "normalize"):  # zoo strings that make_model/normalize_kwargs evaluate
        if not isinstance(hp.get(key), str):
            continue
        where = f"-params {key}" if key in given else f"the hyperparameter file's {key}"
        try:
            value = rl.model_kwargs({key: hp[key]}, 1)[key] if key == "policy_kwargs" else _normalize(hp[key])
        except Exception as exc:  # noqa: BLE001  (an evaluated string can raise anything)
            raise UsageError(f"{where} {hp[key]!r} does not evaluate: {type(exc).__name__}: {exc}") from None
        if not isinstance(value, dict | bool):
            raise UsageError(f"{where} {hp[key]!r} must evaluate to a dict, got {value!r}")
    try:  # the constructor's kwargs as make_model builds them (the action noise made)
        rl.model_kwargs(hp, 1)
    except (ValueError, TypeError) as exc:
        raise UsageError(f"the hyperparameters of {algo}: {exc}") from None


def _normalize(value: str) -> Any:
    from agents.train import normalize_kwargs

    return normalize_kwargs(value, 0.99) or False


def _env_signature(spec) -> inspect.Signature:
    module, _, name = spec.entry_point.partition(":")
    import importlib

    return inspect.signature(getattr(importlib.import_module(module), name).__init__)


def check_env_kwargs(env_id: str, spec, kwargs: dict[str, Any], given: dict[str, Any]) -> tuple[int, int]:
    """Refuse ``--env-kwargs`` (``given``) the env does not take, or a bool or a string where
    its default is a number; then build the env once with ``kwargs`` (the file's and the
    flag's) so that its own ``ValueError``/``TypeError`` is the refusal. Returns the sizes of
    its observation and action."""
    sig = _env_signature(spec)
    params = {k: p for k, p in sig.parameters.items() if k != "self"}
    for key, value in given.items():
        if key not in params:
            raise UsageError(f"--env-kwargs {key}:{value!r}: {env_id} takes no argument {key!r}; "
                             f"its arguments: {sorted(params)}")  # fmt: skip
        default = params[key].default
        numeric = isinstance(default, numbers.Real) and not isinstance(default, bool)
        if numeric and (isinstance(value, bool | np.bool_ | str)):
            raise UsageError(f"--env-kwargs {key}:{value!r}: {key} takes a number, got {value!r} "
                             f"({type(value).__name__})")  # fmt: skip
    try:
        with warnings.catch_warnings():  # a v0 id's "out of date" notice: the run itself shows it
            warnings.simplefilter("ignore")
            env = gym.make(env_id, **kwargs)
    except (ValueError, TypeError, KeyError, OSError) as exc:
        text = str(exc).split(" was raised from the environment creator")[0]
        raise UsageError(f"--env-kwargs {' '.join(f'{k}:{x!r}' for k, x in given.items()) or '(none)'}: "
                         f"{env_id} refuses its arguments: {text}") from None  # fmt: skip
    sizes = (int(np.prod(env.observation_space.shape)), int(np.prod(env.action_space.shape)))
    env.close()
    return sizes


def check_memory(algo: str, hp: dict[str, Any], n_envs: int, n_obs: int, n_act: int) -> None:
    """Refuse a replay or rollout buffer past the memory budget (``FPB_ENV_MAX_BYTES``, as
    ``simulate``'s), before SB3 allocates it: float32 rows of observation, next observation
    (off-policy), action, reward and flags."""
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from agents.policy import algo_class
    from fpb_env.sim.limits import ENV_VAR, format_bytes, max_bytes

    cls = algo_class(algo)
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()}
    if issubclass(cls, OnPolicyAlgorithm):
        rows, per_row, what = int(hp.get("n_steps", defaults.get("n_steps", 1))) * n_envs, n_obs + n_act + 6, "rollout"
    else:
        rows = int(hp.get("buffer_size", defaults.get("buffer_size", 1)))
        per_row, what = 2 * n_obs + n_act + 3, "replay"
    need, limit = 4.0 * rows * per_row * int(hp.get("frame_stack") or 1), max_bytes()
    if need > limit:
        raise UsageError(f"the {what} buffer of {rows} rows (n_steps x n_envs, or buffer_size) would need "
                         f"{format_bytes(need)}, over the limit of {format_bytes(limit)}: lower it, or raise the "
                         f"limit with {ENV_VAR}")  # fmt: skip



def check(args: argparse.Namespace) -> Checked:
    """Every check of the module doc, in the order of the flags; returns what they resolved.

    Raises
    ------
    UsageError
        Naming the flag (or hyperparameter) and the value.
    """
    from agents import train as cmd

    env_id, spec = env_id_of(args.env)
    if args.n_timesteps is not None:
        _flag_number("-n/--n-timesteps", args.n_timesteps, v.integer, low=1)
    if args.n_envs is not None:
        _flag_number("--n-envs", args.n_envs, v.integer, low=1)
    if not 0 <= args.seed <= MAX_SEED:
        raise UsageError(f"--seed must be an integer in [0, {MAX_SEED}], got {args.seed}")
    for g in args.val_pga:
        _flag_number("--val-pga", g, v.positive)
    most = 4 * (os.cpu_count() or 1)
    if args.num_threads > most:  # <= 0 means torch's default
        raise UsageError(f"--num-threads must be at most {most} (4 x this machine's cores), got {args.num_threads}")
    try:
        import torch

        torch.device(args.device)
    except (RuntimeError, TypeError, ValueError) as exc:
        raise UsageError(f"--device {args.device!r} is not a torch device ({exc})") from None
    given_hp = parse_pairs("-params", args.hyperparams)
    given_env = parse_pairs("--env-kwargs", args.env_kwargs)
    try:
        hp = cmd.resolve_hyperparams(args)
    except KeyError as exc:  # no entry for the id in the file
        raise UsageError(f"--env {args.env!r}: {exc.args[0]}") from None
    except (OSError, yaml.YAMLError) as exc:
        raise UsageError(f"-conf/--conf-file {args.conf_file!r} is not a hyperparameter YAML: {exc}") from None
    if not isinstance(hp, dict):
        raise UsageError(f"the hyperparameters of --env {args.env!r} are not a mapping: {hp!r}")
    check_hyperparams(args.algo, hp, given_hp)
    env_kwargs = {**(hp.get("env_kwargs") or {}), **given_env}
    try:
        wrappers = rl.parse_wrappers(hp.get("env_wrapper"))
        mode = cmd.vec_env_mode(args, wrappers)
        built = cmd.native_kwargs(env_kwargs, wrappers) if mode == "native" else env_kwargs
    except ValueError as exc:  # UsageError too
        raise UsageError(str(exc)) from None
    for path, _ in wrappers:
        if path not in ACTION_MAPS:
            try:
                rl._resolve(path)
            except (ImportError, AttributeError, ValueError) as exc:
                raise UsageError(f"env_wrapper {path!r} is not an importable class ({exc})") from None
    n_obs, n_act = check_env_kwargs(env_id, spec, built, given_env)
    check_memory(args.algo, hp, int(hp.get("n_envs", 1)), n_obs, n_act)
    if mode == "subproc" and int(hp.get("n_envs", 1)) > 8 * (os.cpu_count() or 1):
        raise UsageError(f"--n-envs {hp.get('n_envs')} with --vec-env subproc would start as many processes on "
                         f"{os.cpu_count()} cores: use --vec-env native or dummy")  # fmt: skip
    return Checked(hp, env_kwargs, wrappers, mode)


def rollout_steps(algo: str, hp: dict[str, Any], n_envs: int) -> tuple[int, str] | None:
    """The env steps SB3 collects between two checks of the budget, and why (None: an episode
    unit, whose length varies)."""
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    from agents.policy import algo_class

    cls = algo_class(algo)
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items()}
    if issubclass(cls, OnPolicyAlgorithm):
        n_steps = int(hp.get("n_steps", defaults.get("n_steps", 1)))
        return n_steps * n_envs, f"{algo.upper()} collects n_steps x n_envs = {n_steps} x {n_envs}"
    freq = hp.get("train_freq", defaults.get("train_freq", 1))
    if isinstance(freq, list | tuple):
        if freq[1] != "step":
            return None
        freq = freq[0]
    return int(freq) * n_envs, f"{algo.upper()} collects train_freq x n_envs = {int(freq)} x {n_envs}"


def budget_notice(algo: str, hp: dict[str, Any], n_timesteps: int, n_envs: int, start: int = 0) -> str | None:
    """A one-line notice when ``-n`` is not a whole number of rollouts after ``start`` steps:
    SB3 runs to the next whole rollout (None when it is whole)."""
    unit = rollout_steps(algo, hp, n_envs)
    if unit is None or n_timesteps <= start:
        return None
    size, why = unit
    runs = start + math.ceil((n_timesteps - start) / size) * size
    if runs == n_timesteps:
        return None
    return (f"note: -n {n_timesteps} runs {runs} steps: {why} = {size} env steps per rollout, and SB3 stops "
            f"after a whole rollout (pass a multiple of {size} to run exactly -n)")  # fmt: skip
