"""``fpb-env train``: an SB3 agent on an fpb_env environment, with rl-baselines3-zoo flag names.

    fpb-env train --algo ppo --env fpb_env/FPBBridge-v1 -n 5000000 --seed 0
    fpb-env train --algo ppo --env fpb_env/FPBBridge-v1 --run-dir models/ppo_FPBBridge-v1_seed0
    fpb-env train --algo ppo --env fpb_env/FPBBridge-v1 -n 8000000 --seed 0 --resume

Hyperparameters come from ``agents/hyperparams/{algo}.yml`` (zoo keys; ``-conf`` names another
folder or one YAML file, e.g. ``agents/hyperparams/ppo_fs.yml``), overridden by
``-params key:value``; ``--env-kwargs key:value`` are added to the file's ``env_kwargs``.

Training envs (``--vec-env``):

* ``native`` (the default for fpb_env ids whose ``env_wrapper`` holds at most action maps,
  :mod:`agents.action_maps`, which wrap the ``VecEnv`` in every mode): the native vector env
  through the SB3 adapter (``fpb_env.envs.sb3_vec.make_sb3_vec_env``: the id's kwargs and
  ``max_episode_steps``, as ``gymnasium.make_vec(id, vectorization_mode="vector_entry_point")``),
  all ``n_envs`` bridges stepped in one compiled call; :class:`agents.rl.VecEpisodePeaks` puts
  the episode peaks into the infos. An ``env_wrapper`` of :class:`agents.rl.MixedGroundMotions`
  becomes the env's mixed source ``ground_motions={"mix": [suite, <source>], "p": [...]}``;
  other wrappers need ``dummy`` or ``subproc``;
* ``dummy`` / ``subproc``: ``n_envs`` single envs (``agents.rl.make_env``: the file's
  ``env_wrapper``, e.g. the v0 keys' ``MixedGroundMotions``) in a ``DummyVecEnv`` or
  ``SubprocVecEnv``.

Then ``VecMonitor`` logging :data:`agents.rl.PEAK_KEYS`, optional ``VecNormalize``
(``normalize``) and ``VecFrameStack`` (``frame_stack``, over the normalised frames, as the
zoo). Validation (``EvalCallback``): every far-field validation record at the PGAs
``--val-pga``, the same episodes at every evaluation. The test records (the paper's records, the
FEMA P695 near-field set) are never used here.

Outputs (:mod:`agents._runs`): ``--run-dir PATH``, or a new
``<log-folder>/<algo>/<env id with '/' -> '-'>_<seed>[_<k>]/`` (an existing run is never
overwritten). ``--save-freq N`` checkpoints the model, ``VecNormalize`` and (SAC, TD3) the
replay buffer every N steps; an interrupted run (Ctrl-C) saves one more. ``--resume`` continues
the run of ``--run-dir`` (or the newest ``<env>_<seed>[_<k>]``) from its latest checkpoint to
``-n`` steps in total (``reset_num_timesteps=False``; monitor and evaluation logs continue; its
envs are seeded ``seed + steps done``); with nothing to resume it refuses. ``config.json``
records the env-steps/s of every session.

``--tune`` makes the command a Ray Tune sweep of such runs (:mod:`agents.sweep_tuner`, the
``[distributed]`` extra; its own options: ``fpb-env train --tune --help``).
"""

from __future__ import annotations

import argparse
import functools
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3 as sb3
import torch
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecFrameStack, VecMonitor, VecNormalize

import fpb_env
from agents import _runs, rl, train_checks
from agents._runs import SaveVecNormalize, ScheduledEval, run_folder  # noqa: F401  (public names)
from agents.action_maps import ACTION_MAPS
from agents.policy import algo_class
from fpb_env.commands._help import plain_text
from fpb_env.commands.outputs import UsageError, check_output_dir, fail

ROOT = Path(__file__).resolve().parents[1]  # the repository of an editable install (git commit)
VEC_ENVS = ("native", "dummy", "subproc")
FPB_ENTRY_POINT = "fpb_env.envs.bridge_env:FPBBridgeEnv"
MIXED = "agents.rl.MixedGroundMotions"
# may change when a run is resumed; everything else must match the saved run
RESUME_FREE = ("n_timesteps",)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The options of ``fpb-env train`` (rl-baselines3-zoo names)."""
    p = argparse.ArgumentParser(prog="fpb-env train", description=plain_text(__doc__.split("\n")[0]))
    p.add_argument("--algo", required=True, choices=sorted(rl.ALGOS))
    p.add_argument("--env", default="fpb_env/FPBBridge-v0")
    p.add_argument("-n", "--n-timesteps", type=int, default=None, help="total env steps; default: the file's")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-f", "--log-folder", default="runs")
    p.add_argument("--run-dir", default=None, help="the exact run folder (instead of -f's)")
    p.add_argument("--resume", action="store_true", help="continue the run from its latest checkpoint")
    p.add_argument("--eval-freq", type=int, default=100_000, help="total steps; <= 0: off")
    p.add_argument("--eval-episodes", type=int, default=-1, help="default: the whole schedule")
    p.add_argument("--val-pga", type=float, nargs="+", default=list(rl.VAL_PGA_G), help="[g]")
    p.add_argument("--save-freq", type=int, default=-1, help="total steps; <= 0: off")
    p.add_argument("--vec-env", choices=VEC_ENVS, default=None,
                   help="default: native for fpb_env ids without env_wrapper, else dummy")  # fmt: skip
    p.add_argument("--n-envs", type=int, default=None, help="default: the file's")
    p.add_argument("--device", default="cpu")
    p.add_argument("--num-threads", type=int, default=1, help="torch threads; <= 0: torch's")
    p.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY:VALUE")
    p.add_argument("-params", "--hyperparams", nargs="+", default=[], metavar="KEY:VALUE")
    p.add_argument("-conf", "--conf-file", default=None, help="folder of {algo}.yml files, or a YAML file")
    p.add_argument("--progress", action="store_true", help="SB3 progress bar (tqdm, rich)")
    p.add_argument("--tensorboard-log", default=None)
    p.add_argument("--verbose", type=int, default=1)
    p.add_argument("--tune", action="store_true",
                   help="a Ray Tune sweep of such runs (agents.sweep_tuner; its options: --tune --help)")  # fmt: skip
    return p.parse_args(argv)


def normalize_kwargs(value, gamma: float) -> dict | None:
    """The zoo's ``normalize``: true/false or a ``dict(...)`` string of VecNormalize kwargs."""
    if isinstance(value, str):
        value = eval(value, {"dict": dict})  # noqa: S307  (zoo semantics)
    if value is None or value is False:
        return None
    return {"gamma": gamma, **({} if value is True else dict(value))}


def versions() -> dict[str, str]:
    """Versions of Python and the packages, and the git commit, for ``config.json``."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True, timeout=10).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {"python": platform.python_version(), "fpb_env": fpb_env.__version__,
            "stable_baselines3": sb3.__version__, "torch": torch.__version__,
            "gymnasium": gym.__version__, "numpy": np.__version__, "git_commit": commit,
            "platform": platform.platform()}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """The command: 0 when the run is written, 2 (one line on stderr) for unusable arguments,
    130 when interrupted (after saving a checkpoint)."""
    given = sys.argv[1:] if argv is None else list(argv)
    if "--tune" in given:  # a Ray Tune sweep of such runs (the [distributed] extra)
        from agents.sweep_tuner import main as sweep_main

        return sweep_main([a for a in given if a != "--tune"])
    args = parse_args(argv)
    try:  # before anything is built: the output folder must be writable, the inputs exist
        check_output_dir(args.run_dir or args.log_folder, "--run-dir" if args.run_dir else "-f/--log-folder")
        if args.conf_file is not None and not Path(args.conf_file).exists():
            raise UsageError(f"-conf/--conf-file {args.conf_file!r} does not exist")
        return 0 if train(args, argv) else 1
    except UsageError as exc:
        return fail(exc)
    except KeyboardInterrupt:
        print("interrupted: rerun the command with --resume to continue", file=sys.stderr)
        return 130


def vec_env_mode(args: argparse.Namespace, wrappers: list) -> str:
    """The ``--vec-env`` of this run (its default resolved)."""
    env_id = args.env.removeprefix("fpb_env:")
    try:
        fpb = gym.spec(env_id).entry_point == FPB_ENTRY_POINT
    except gym.error.Error:
        fpb = False
    if args.vec_env is None:  # action maps (agents.action_maps) also wrap the native env
        other = [w for w, _ in wrappers if w not in ACTION_MAPS]
        return "native" if fpb and not other else "dummy"
    if args.vec_env == "native" and not fpb:
        raise UsageError(f"--vec-env native needs an fpb_env id, got --env {args.env!r}")
    return args.vec_env


def native_kwargs(env_kwargs: dict[str, Any], wrappers: list) -> dict[str, Any]:
    """``env_kwargs`` for the native vector env: a ``MixedGroundMotions`` wrapper becomes the
    env's mixed source (same distribution; the native env takes no gym wrappers)."""
    kw = dict(env_kwargs)
    for path, wkw in wrappers:
        if path in ACTION_MAPS:  # applied over the SB3 adapter (build_vec_env)
            continue
        if path != MIXED:
            raise UsageError(f"env_wrapper {path!r} cannot wrap the native vector env; use --vec-env dummy")
        base = kw.get("ground_motions", "synthetic")
        if isinstance(base, dict):
            raise UsageError("env_wrapper MixedGroundMotions over a mixed ground_motions source: put both into "
                             "ground_motions={'mix': [...], 'p': [...]}")  # fmt: skip
        p = float(wkw.get("p_suite", 0.4))
        kw["ground_motions"] = {"mix": [wkw.get("suite", "farfield-train"), base], "p": [p, 1.0 - p]}
    return kw


def _single_env(env_id: str, wrappers: list, env_kwargs: dict[str, Any], seed: int, rank: int) -> gym.Env:
    env = rl.make_env(env_id, wrappers, **env_kwargs)
    env.action_space.seed(seed + rank)  # as make_vec_env seeds each factory's env
    return env


def build_vec_env(mode: str, env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any],
                  wrappers: list, monitor_file: Path | None = None):  # fmt: skip
    """A ``VecEnv`` of ``mode`` under :class:`agents.rl.VecEpisodePeaks` and a ``VecMonitor``
    (writing ``monitor_file``, if given). Training and evaluation envs get the same wrapper
    stack, as SB3's ``sync_envs_normalization`` needs."""
    if mode == "native":
        from fpb_env.envs.sb3_vec import make_sb3_vec_env

        env = make_sb3_vec_env(env_id, n_envs, seed, step_info=False, **native_kwargs(env_kwargs, wrappers))
    else:
        rest = [w for w in wrappers if w[0] not in ACTION_MAPS]
        fns = [functools.partial(_single_env, env_id, rest, env_kwargs, seed, i) for i in range(n_envs)]
        env = SubprocVecEnv(fns) if mode == "subproc" else DummyVecEnv(fns)
        env.seed(seed)
    for path, wkw in wrappers:  # the action maps over the VecEnv in every mode (one stack)
        if path in ACTION_MAPS:
            env = ACTION_MAPS[path].vec(env, **dict(wkw or {}))
    if getattr(env, "spec", None) is None:  # the VecMonitor header names the env id
        env.spec = gym.spec(env_id.removeprefix("fpb_env:"))
    if monitor_file is not None:
        monitor_file.parent.mkdir(parents=True, exist_ok=True)
    return VecMonitor(rl.VecEpisodePeaks(env), None if monitor_file is None else str(monitor_file),
                      info_keywords=rl.PEAK_KEYS)  # fmt: skip


def _resume_state(args: argparse.Namespace, hp: dict[str, Any], env_kwargs: dict[str, Any]):
    """The run folder and, when resuming, its saved config and latest checkpoint."""
    if args.run_dir is not None:
        out = Path(args.run_dir)
    elif args.resume:
        out = _runs.latest_run_folder(args.log_folder, args.algo, args.env, args.seed)
    else:
        out = None
    if out is None and args.resume:
        raise UsageError(f"--resume: no run of --algo {args.algo} --env {args.env} --seed {args.seed} under "
                         f"-f/--log-folder {args.log_folder!r}: nothing to resume (drop --resume to start one)")
    if out is None:
        return run_folder(args.log_folder, args.algo, args.env, args.seed), None, None
    saved = _runs.read_config(out) if out.is_dir() else None
    ck = _runs.latest_checkpoint(out) if out.is_dir() else None
    if args.resume and saved is None and ck is None:
        what = "does not exist" if not out.exists() else "holds no run"
        raise UsageError(f"--resume: the run folder {str(out)!r} {what}: nothing to resume (drop --resume to "
                         "start a run)")  # fmt: skip
    if not args.resume:
        _runs.check_fresh_dir(out)
        out.mkdir(parents=True, exist_ok=True)
        return out, None, None
    if saved is None or ck is None:
        raise UsageError(f"--resume: {str(out)!r} has {'no config.json' if saved is None else 'no checkpoint'} "
                         "to resume from (was it written by fpb-env train with --save-freq?)")  # fmt: skip
    for key in ("algo", "env"):
        if saved.get(key) != getattr(args, key):
            raise UsageError(f"--resume: {str(out)!r} is a run of --{key} {saved.get(key)!r}, "
                             f"not {getattr(args, key)!r}")  # fmt: skip
    diff = _runs.differences(saved.get("hyperparams", {}), hp, RESUME_FREE)
    if _runs.differences({"env_kwargs": saved.get("env_kwargs", {})}, {"env_kwargs": env_kwargs}):
        diff.append("--env-kwargs")
    if diff:
        raise UsageError(f"--resume: the hyperparameters differ from those of {str(out)!r} in {diff}; a resumed "
                         "run continues the same experiment (start a new run to change them)")  # fmt: skip
    return out, saved, ck


def resolve_hyperparams(args: argparse.Namespace) -> dict[str, Any]:
    """The run's hyperparameters: the file's (``-conf``), then ``-params``, ``-n`` and
    ``--n-envs``."""
    hp = rl.load_hyperparams(args.algo, args.env.removeprefix("fpb_env:"), args.conf_file)
    hp.update(rl.parse_kv(args.hyperparams))
    if args.n_timesteps is not None:
        hp["n_timesteps"] = args.n_timesteps
    if args.n_envs is not None:
        hp["n_envs"] = args.n_envs
    return hp


def train(args: argparse.Namespace, argv: list[str] | None = None,
          after_eval: BaseCallback | None = None) -> Path:  # fmt: skip
    """Train (or continue training) as ``args`` say; returns the run folder. ``after_eval``
    (e.g. :class:`agents.sweep_trial.ReportToTune`) runs after every evaluation, the
    ``EvalCallback`` its ``parent``."""
    checked = train_checks.check(args)  # every flag, before anything is built
    if args.num_threads > 0:
        torch.set_num_threads(args.num_threads)
    hp, env_kwargs, wrappers, mode = checked.hyperparams, checked.env_kwargs, checked.wrappers, checked.mode
    n_timesteps, n_envs = int(hp["n_timesteps"]), int(hp.get("n_envs", 1))
    frame_stack = int(hp.get("frame_stack") or 1)
    out, saved, ck = _resume_state(args, hp, env_kwargs)
    start = ck.steps if ck is not None else 0
    print(f"run folder: {out}" + (f" (resuming at {start} steps)" if ck else ""), flush=True)
    if ck is not None and start >= n_timesteps:
        print(f"done already: {start} >= -n {n_timesteps} steps; pass a larger -n to continue", flush=True)
        return out
    notice = train_checks.budget_notice(args.algo, hp, n_timesteps, n_envs, start)
    if notice:
        print(notice, file=sys.stderr, flush=True)
    session = len(saved.get("sessions", [])) + 1 if saved else 1
    seed = args.seed + start  # a resumed run draws new episodes, not the first session's again

    try:  # a new run that fails before it starts leaves no folder behind (it would block a rerun)
        env = build_vec_env(mode, args.env, n_envs, seed, env_kwargs, wrappers,
                            out / "monitor" / f"train_{session}.monitor.csv")  # fmt: skip
        norm = normalize_kwargs(hp.get("normalize", False), float(hp.get("gamma", 0.99)))
        if norm is not None:
            if ck is not None:
                if ck.vecnormalize is None:
                    raise UsageError(f"--resume: {ck.model} has no VecNormalize statistics beside it")
                env = VecNormalize.load(str(ck.vecnormalize), env)
                env.training = True
            else:
                env = VecNormalize(env, **norm)
        if frame_stack > 1:
            env = VecFrameStack(env, frame_stack)

        callbacks: list[BaseCallback] = []
        schedule = rl.validation_schedule(args.val_pga)
        n_eval = len(schedule) if args.eval_episodes <= 0 else args.eval_episodes
        if args.eval_freq > 0:
            eval_kwargs = {k: v for k, v in env_kwargs.items() if k != "ground_motions"}
            maps = [w for w in wrappers if w[0] in ACTION_MAPS]  # the same action map
            eval_env = build_vec_env("dummy", args.env, 1, args.seed + 10_000, eval_kwargs,
                                     [("agents.rl.RecordSchedule", {"episodes": schedule}), *maps])  # fmt: skip
            if norm is not None:
                eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                        **{k: v for k, v in norm.items() if k != "norm_reward"})  # fmt: skip
            if frame_stack > 1:
                eval_env = VecFrameStack(eval_env, frame_stack)
            evaluation = ScheduledEval(
                eval_env, n_eval_episodes=n_eval, eval_freq=max(args.eval_freq // n_envs, 1),
                best_model_save_path=str(out / "best_model"), log_path=str(out / "eval"),
                deterministic=True, callback_on_new_best=SaveVecNormalize(out / "best_model"),
                callback_after_eval=after_eval, verbose=args.verbose)  # fmt: skip
            if ck is not None:
                evaluation.continue_log()
            callbacks.append(evaluation)
        if args.save_freq > 0:
            callbacks.append(CheckpointCallback(max(args.save_freq // n_envs, 1), str(out / _runs.CHECKPOINTS),
                                                name_prefix=_runs.PREFIX, save_vecnormalize=True,
                                                save_replay_buffer=True))  # fmt: skip

        if ck is None:
            model = rl.make_model(args.algo, env, hp, seed=seed, device=args.device,
                                  tensorboard_log=args.tensorboard_log, verbose=args.verbose)  # fmt: skip
        else:
            model = algo_class(args.algo).load(ck.model, env=env, device=args.device,
                                               tensorboard_log=args.tensorboard_log, verbose=args.verbose)  # fmt: skip
            model.set_random_seed(seed)
            if hasattr(model, "replay_buffer"):
                if ck.replay_buffer is not None:
                    model.load_replay_buffer(ck.replay_buffer)
                else:
                    print(f"warning: no replay buffer beside {ck.model}: continuing with an empty one",
                          file=sys.stderr)  # fmt: skip
    except BaseException:
        if ck is None:
            _runs.discard(out)
        raise

    command = [sys.executable, *sys.argv] if argv is None else ["fpb-env", "train", *argv]
    config = saved or {
        "command": command, "algo": args.algo, "env": args.env, "seed": args.seed,
        "n_envs": n_envs, "vec_env": mode, "device": args.device, "hyperparams": hp,
        "env_kwargs": env_kwargs,
        "train_motions": {"env_kwargs_ground_motions": env_kwargs.get("ground_motions", "synthetic"),
                          "wrappers": wrappers, "farfield_train": list(rl.farfield_split()[0].names)},
        "validation": {"records": list(rl.farfield_split()[1].names), "pga_g": args.val_pga,
                       "eval_freq": args.eval_freq, "eval_episodes": n_eval},
        "sessions": [],
    }  # fmt: skip
    record = {"session": session, "command": command, "start_step": start,
              "resumed_from": None if ck is None else str(ck.model.relative_to(out)), "env_seed": seed,
              "vec_env": mode, "num_threads": torch.get_num_threads(), "versions": versions(),
              "args": vars(args)}  # fmt: skip
    config.update(n_timesteps=n_timesteps, finished=False, num_threads=torch.get_num_threads(),
                  versions=record["versions"], args=vars(args))  # fmt: skip
    config["sessions"] = [*config.get("sessions", []), record]
    _runs.write_config(out, config)

    t0 = time.time()
    interrupted = False
    try:
        model.learn(total_timesteps=n_timesteps - start, callback=callbacks or None,
                    progress_bar=args.progress, reset_num_timesteps=ck is None)  # fmt: skip
    except KeyboardInterrupt:
        interrupted = True
    wall = time.time() - t0
    done = int(model.num_timesteps) - start
    rate = round(done / wall, 1) if wall > 0 else 0.0
    record.update(end_step=int(model.num_timesteps), wall_time_s=round(wall, 2), steps_per_second=rate,
                  interrupted=interrupted)  # fmt: skip
    if interrupted:
        path = _runs.save_checkpoint(model, out)
        record["saved"] = str(path.relative_to(out))
    else:
        model.save(out / "model.zip")
        if norm is not None:
            model.get_vec_normalize_env().save(str(out / "vecnormalize.pkl"))
        if getattr(model, "replay_buffer", None) is not None:
            model.save_replay_buffer(out / "replay_buffer.pkl")
    config.update(wall_time_s=round(wall, 2), steps_done=int(model.num_timesteps), steps_per_second=rate,
                  finished=not interrupted,
                  total_wall_time_s=round(sum(s.get("wall_time_s", 0.0) for s in config["sessions"]), 2))  # fmt: skip
    _runs.write_config(out, config)
    env.close()
    print(f"{'interrupted' if interrupted else 'done'}: {model.num_timesteps} steps ({done} in this session, "
          f"{wall:.1f} s, {rate:.0f} env-steps/s, --vec-env {mode}) -> {out}", flush=True)  # fmt: skip
    if interrupted:
        raise KeyboardInterrupt
    return out


if __name__ == "__main__":
    sys.exit(main())
