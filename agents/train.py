"""``fpb-env train``: an SB3 agent on an fpb_env environment, with rl-baselines3-zoo flag names.

    fpb-env train --algo ppo --env fpb_env/FPBBridge-v0 -n 1000000 --seed 0

(``python scripts/train.py ...`` is the same command.)

Hyperparameters come from ``agents/hyperparams/{algo}.yml`` (zoo keys), overridden by
``-params key:value``; ``--env-kwargs key:value`` are added to the file's ``env_kwargs``.
Training envs: ``make_vec_env`` over ``agents.rl.make_env`` (the file's ``env_wrapper``, by
default :class:`agents.rl.MixedGroundMotions`: synthetic motions and the far-field training
records), each in a ``Monitor`` logging the episode peaks ``agents.rl.PEAK_KEYS``; optional
``VecNormalize``. Validation (``EvalCallback``): every far-field validation record at the
PGAs ``--val-pga``, the same episodes at every evaluation. The test records (the paper's
records, the FEMA P695 near-field set) are never used here.

Outputs in ``<log-folder>/<algo>/<env id with '/' -> '-'>_<seed>/`` (an existing folder is
never overwritten: the next free ``_<seed>_<k>`` is used): ``model.zip``,
``vecnormalize.pkl``, ``config.json`` (command, hyperparameters, env kwargs, versions, wall
time, steps/s), ``monitor/`` (per-env Monitor CSVs), ``eval/evaluations.npz``,
``best_model/`` (model + vecnormalize.pkl), ``checkpoints/`` (model + VecNormalize each).
"""

from __future__ import annotations

import argparse
import functools
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import stable_baselines3 as sb3
import torch
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CheckpointCallback,
    EvalCallback,
)
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

import fpb_env
from agents import rl
from fpb_env.commands.outputs import UsageError, check_input_dir, check_output_dir, fail

ROOT = Path(__file__).resolve().parents[1]  # the repository of an editable install (git commit)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The options of ``fpb-env train`` (rl-baselines3-zoo names)."""
    p = argparse.ArgumentParser(prog="fpb-env train", description=__doc__.split("\n")[0])
    p.add_argument("--algo", required=True, choices=sorted(rl.ALGOS))
    p.add_argument("--env", default="fpb_env/FPBBridge-v0")
    p.add_argument("-n", "--n-timesteps", type=int, default=-1, help="default: the file's")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-f", "--log-folder", default="runs")
    p.add_argument("--eval-freq", type=int, default=100_000, help="total steps; <= 0: off")
    p.add_argument("--eval-episodes", type=int, default=-1, help="default: the whole schedule")
    p.add_argument("--val-pga", type=float, nargs="+", default=list(rl.VAL_PGA_G), help="[g]")
    p.add_argument("--save-freq", type=int, default=-1, help="total steps; <= 0: off")
    p.add_argument("--vec-env", choices=("dummy", "subproc"), default="dummy")
    p.add_argument("--n-envs", type=int, default=-1, help="default: the file's")
    p.add_argument("--device", default="cpu")
    p.add_argument("--num-threads", type=int, default=1, help="torch threads; <= 0: torch's")
    p.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY:VALUE")
    p.add_argument("-params", "--hyperparams", nargs="+", default=[], metavar="KEY:VALUE")
    p.add_argument("-conf", "--conf-file", default=None, help="folder of {algo}.yml files")
    p.add_argument("--progress", action="store_true", help="SB3 progress bar (tqdm, rich)")
    p.add_argument("--tensorboard-log", default=None)
    p.add_argument("--verbose", type=int, default=1)
    return p.parse_args(argv)


def run_folder(log_folder: str | Path, algo: str, env_id: str, seed: int) -> Path:
    """A new folder ``<log>/<algo>/<env>_<seed>`` (or ``..._<seed>_<k>``), created here."""
    base = Path(log_folder) / algo
    stem = f"{env_id.replace('/', '-').replace(':', '-')}_{seed}"
    base.mkdir(parents=True, exist_ok=True)
    for k in range(1, 10_000):
        path = base / (stem if k == 1 else f"{stem}_{k}")
        try:
            path.mkdir()  # atomic: two runs never share a folder
            return path
        except FileExistsError:
            continue
    raise RuntimeError(f"no free run folder for {base / stem}")


def normalize_kwargs(value, gamma: float) -> dict | None:
    """The zoo's ``normalize``: true/false or a ``dict(...)`` string of VecNormalize kwargs."""
    if isinstance(value, str):
        value = eval(value, {"dict": dict})  # noqa: S307  (zoo semantics)
    if value is None or value is False:
        return None
    return {"gamma": gamma, **({} if value is True else dict(value))}


class SaveVecNormalize(BaseCallback):
    """``callback_on_new_best``: save the VecNormalize statistics beside the best model."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            self.path.mkdir(parents=True, exist_ok=True)
            vn.save(str(self.path / "vecnormalize.pkl"))
        return True


class ScheduledEval(EvalCallback):
    """EvalCallback that restarts the eval env's :class:`agents.rl.RecordSchedule` first."""

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.env_method("restart")
        return super()._on_step()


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
    """The command: 0 when the run is written, 2 (one line on stderr) for unusable arguments."""
    args = parse_args(argv)
    try:  # before anything is built: the output folder must be writable, the inputs exist
        check_output_dir(args.log_folder, "-f/--log-folder")
        if args.conf_file is not None:
            check_input_dir(args.conf_file, "-conf/--conf-file")
        return 0 if train(args, argv) else 1
    except UsageError as exc:
        return fail(exc)


def train(args: argparse.Namespace, argv: list[str] | None = None) -> Path:
    """Train as ``args`` say; returns the run folder."""
    if args.num_threads > 0:
        torch.set_num_threads(args.num_threads)
    hp = rl.load_hyperparams(args.algo, args.env, args.conf_file)
    hp.update(rl.parse_kv(args.hyperparams))
    if args.n_timesteps > 0:
        hp["n_timesteps"] = args.n_timesteps
    if args.n_envs > 0:
        hp["n_envs"] = args.n_envs
    n_timesteps, n_envs = int(hp["n_timesteps"]), int(hp.get("n_envs", 1))
    env_kwargs = {**(hp.get("env_kwargs") or {}), **rl.parse_kv(args.env_kwargs)}
    wrappers = rl.parse_wrappers(hp.get("env_wrapper"))
    out = run_folder(args.log_folder, args.algo, args.env, args.seed)
    print(f"run folder: {out}", flush=True)

    vec_cls = SubprocVecEnv if args.vec_env == "subproc" else DummyVecEnv
    env = make_vec_env(functools.partial(rl.make_env, args.env, wrappers), n_envs=n_envs,
                       seed=args.seed, env_kwargs=env_kwargs, vec_env_cls=vec_cls,
                       monitor_dir=str(out / "monitor"),
                       monitor_kwargs={"info_keywords": rl.PEAK_KEYS})  # fmt: skip
    norm = normalize_kwargs(hp.get("normalize", False), float(hp.get("gamma", 0.99)))
    if norm is not None:
        env = VecNormalize(env, **norm)

    callbacks: list[BaseCallback] = []
    schedule = rl.validation_schedule(args.val_pga)
    n_eval = len(schedule) if args.eval_episodes <= 0 else args.eval_episodes
    if args.eval_freq > 0:
        eval_kwargs = {k: v for k, v in env_kwargs.items() if k != "ground_motions"}
        eval_env = make_vec_env(functools.partial(rl.make_env, args.env,
                                                  [("agents.rl.RecordSchedule",
                                                    {"episodes": schedule})]),
                                n_envs=1, seed=args.seed + 10_000, env_kwargs=eval_kwargs,
                                monitor_kwargs={"info_keywords": rl.PEAK_KEYS})  # fmt: skip
        if norm is not None:
            eval_env = VecNormalize(
                eval_env, training=False, norm_reward=False, **{k: v for k, v in norm.items() if k != "norm_reward"}
            )
        callbacks.append(ScheduledEval(
            eval_env, n_eval_episodes=n_eval, eval_freq=max(args.eval_freq // n_envs, 1),
            best_model_save_path=str(out / "best_model"), log_path=str(out / "eval"),
            deterministic=True, callback_on_new_best=SaveVecNormalize(out / "best_model"),
            verbose=args.verbose))  # fmt: skip
    if args.save_freq > 0:
        callbacks.append(CheckpointCallback(max(args.save_freq // n_envs, 1),
                                            str(out / "checkpoints"), name_prefix="rl_model",
                                            save_vecnormalize=True))  # fmt: skip

    model = rl.make_model(args.algo, env, hp, seed=args.seed, device=args.device,
                          tensorboard_log=args.tensorboard_log, verbose=args.verbose)  # fmt: skip
    config = {
        "command": [sys.executable, *sys.argv] if argv is None else ["fpb-env", "train", *argv],
        "algo": args.algo, "env": args.env, "seed": args.seed, "n_timesteps": n_timesteps,
        "n_envs": n_envs, "vec_env": args.vec_env, "device": args.device,
        "num_threads": torch.get_num_threads(), "hyperparams": hp, "env_kwargs": env_kwargs,
        "train_motions": {"wrappers": wrappers, "farfield_train": list(
            rl.farfield_split()[0].names)},
        "validation": {"records": list(rl.farfield_split()[1].names), "pga_g": args.val_pga,
                       "eval_freq": args.eval_freq, "eval_episodes": n_eval},
        "versions": versions(), "args": vars(args),
    }  # fmt: skip
    t0 = time.time()
    model.learn(total_timesteps=n_timesteps, callback=callbacks or None,
                progress_bar=args.progress)  # fmt: skip
    wall = time.time() - t0
    model.save(out / "model.zip")
    if norm is not None:
        env.save(str(out / "vecnormalize.pkl"))
    config.update(wall_time_s=round(wall, 2), steps_done=int(model.num_timesteps),
                  steps_per_second=round(model.num_timesteps / wall, 1))  # fmt: skip
    (out / "config.json").write_text(json.dumps(config, indent=2, default=str) + "\n")
    env.close()
    print(f"done: {model.num_timesteps} steps in {wall:.1f} s "
          f"({model.num_timesteps / wall:.0f} steps/s) -> {out}", flush=True)  # fmt: skip
    return out


if __name__ == "__main__":
    sys.exit(main())
