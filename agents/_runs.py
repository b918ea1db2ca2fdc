"""The run folders of ``fpb-env train``: choosing one, finding its latest checkpoint, resuming its
evaluation log, and saving a checkpoint on interruption.

Layout of a run folder (all paths relative to it):

* ``config.json``: the command, hyperparameters, env kwargs, versions; ``finished``,
  ``steps_done``, ``steps_per_second`` and one ``sessions`` entry per ``train`` invocation
  (a resumed run adds one);
* ``model.zip``, ``vecnormalize.pkl`` and (off-policy) ``replay_buffer.pkl``: the last model;
* ``checkpoints/rl_model_<N>_steps.zip`` with ``rl_model_vecnormalize_<N>_steps.pkl`` and
  ``rl_model_replay_buffer_<N>_steps.pkl`` (SB3 ``CheckpointCallback`` names; an interrupted
  session saves one more at the step it reached);
* ``monitor/train_<session>.monitor.csv`` (``VecMonitor``; ``stable_baselines3.common.monitor.
  load_results`` reads them all), ``eval/evaluations.npz`` (continued by a resumed run),
  ``best_model/`` (``best_model.zip`` and its ``vecnormalize.pkl``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from fpb_env.commands.outputs import UsageError

CHECKPOINTS = "checkpoints"
PREFIX = "rl_model"
_STEPS = re.compile(rf"{PREFIX}_(\d+)_steps\.zip")


@dataclass(frozen=True)
class Checkpoint:
    """A saved state of a run: the model and, where saved, its statistics and replay buffer."""

    model: Path
    steps: int
    vecnormalize: Path | None
    replay_buffer: Path | None


def run_stem(env_id: str, seed: int) -> str:
    """``<env id with '/' and ':' -> '-'>_<seed>``."""
    return f"{env_id.replace('/', '-').replace(':', '-')}_{seed}"


def run_folder(log_folder: str | Path, algo: str, env_id: str, seed: int) -> Path:
    """A new folder ``<log>/<algo>/<env>_<seed>`` (or ``..._<seed>_<k>``), created here."""
    base = Path(log_folder) / algo
    stem = run_stem(env_id, seed)
    base.mkdir(parents=True, exist_ok=True)
    for k in range(1, 10_000):
        path = base / (stem if k == 1 else f"{stem}_{k}")
        try:
            path.mkdir()  # atomic: two runs never share a folder
            return path
        except FileExistsError:
            continue
    raise RuntimeError(f"no free run folder for {base / stem}")


def latest_run_folder(log_folder: str | Path, algo: str, env_id: str, seed: int) -> Path | None:
    """The newest existing ``<log>/<algo>/<env>_<seed>[_<k>]`` (the highest ``k``), or None."""
    base = Path(log_folder) / algo
    stem = run_stem(env_id, seed)
    found = [(1, base / stem)] if (base / stem).is_dir() else []
    if base.is_dir():
        for p in base.iterdir():
            m = re.fullmatch(re.escape(stem) + r"_(\d+)", p.name)
            if m and p.is_dir():
                found.append((int(m[1]), p))
    return max(found)[1] if found else None


def read_config(run: Path) -> dict[str, Any] | None:
    """The run's ``config.json`` (None if it has none)."""
    path = run / "config.json"
    return json.loads(path.read_text()) if path.is_file() else None


def write_config(run: Path, config: dict[str, Any]) -> None:
    """Write ``config.json`` (through a temporary file: an interruption never leaves half a file)."""
    tmp = run / "config.json.tmp"
    tmp.write_text(json.dumps(config, indent=2, default=str) + "\n")
    tmp.replace(run / "config.json")


def latest_checkpoint(run: Path) -> Checkpoint | None:
    """The saved state with the most steps: a ``checkpoints/`` entry or the final model."""
    best: Checkpoint | None = None
    ck = run / CHECKPOINTS
    if ck.is_dir():
        for p in ck.iterdir():
            m = _STEPS.fullmatch(p.name)
            if m:
                n = int(m[1])
                if best is None or n > best.steps:
                    best = Checkpoint(p, n, _file(ck / f"{PREFIX}_vecnormalize_{n}_steps.pkl"),
                                      _file(ck / f"{PREFIX}_replay_buffer_{n}_steps.pkl"))  # fmt: skip
    cfg = read_config(run) or {}
    final = run / "model.zip"
    if final.is_file() and cfg.get("steps_done") is not None:
        n = int(cfg["steps_done"])
        if best is None or n >= best.steps:
            best = Checkpoint(final, n, _file(run / "vecnormalize.pkl"), _file(run / "replay_buffer.pkl"))
    return best


def _file(path: Path) -> Path | None:
    return path if path.is_file() else None


def is_finished(run: Path) -> bool:
    """The run ended normally (runs written before ``finished`` existed: a final model)."""
    cfg = read_config(run)
    if cfg is None:
        return False
    return bool(cfg.get("finished", (run / "model.zip").is_file()))


def check_fresh_dir(run: Path, option: str = "--run-dir") -> None:
    """``run`` may take a new run: it is absent or an empty folder; otherwise a
    ``UsageError`` says what it holds and how to continue it."""
    if not run.exists():
        return
    if not run.is_dir():
        raise UsageError(f"{option} {str(run)!r} is not a folder")
    if not any(run.iterdir()):
        return
    ck = latest_checkpoint(run)
    if is_finished(run):
        steps = ck.steps if ck else "?"
        raise UsageError(f"{option} {str(run)!r} holds a finished run ({steps} steps): it is never "
                         "overwritten; pass --resume to continue it to a larger -n, or another folder")  # fmt: skip
    if ck is not None:
        raise UsageError(f"{option} {str(run)!r} holds an interrupted run (latest checkpoint at {ck.steps} "
                         "steps): pass --resume to continue it, or another folder")  # fmt: skip
    raise UsageError(f"{option} {str(run)!r} is not empty and holds no run: pass an empty or new folder")


def discard(run: Path) -> None:
    """Remove a new run folder whose setup failed (it was absent or empty before this run, as
    :func:`check_fresh_dir` and :func:`run_folder` ensure): what it holds is this run's only."""
    import shutil

    if run.is_dir() and read_config(run) is None and latest_checkpoint(run) is None:
        shutil.rmtree(run, ignore_errors=True)


def differences(saved: dict[str, Any], now: dict[str, Any], skip: tuple[str, ...] = ()) -> list[str]:
    """Keys whose values differ between two JSON-like dicts (compared as JSON)."""
    a, b = (json.loads(json.dumps(d, default=str)) for d in (saved, now))
    return sorted(k for k in set(a) | set(b) if k not in skip and a.get(k) != b.get(k))


def save_checkpoint(model: Any, run: Path) -> Path:
    """Save the model, its ``VecNormalize`` and (off-policy) replay buffer under the
    ``CheckpointCallback`` names at its current step; returns the model path."""
    ck = run / CHECKPOINTS
    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    path = ck / f"{PREFIX}_{n}_steps.zip"
    model.save(path)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(ck / f"{PREFIX}_vecnormalize_{n}_steps.pkl"))
    if getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(ck / f"{PREFIX}_replay_buffer_{n}_steps.pkl")
    return path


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
    """EvalCallback that restarts the eval env's :class:`agents.rl.RecordSchedule` first, and
    that can continue an earlier session's ``evaluations.npz`` (:meth:`continue_log`)."""

    def continue_log(self) -> int:
        """Load the earlier evaluations of ``log_path`` (kept in the next save) and their best
        mean reward (a new best model must beat it); returns how many were loaded."""
        path = Path(f"{self.log_path}.npz") if self.log_path else None
        if path is None or not path.is_file():
            return 0
        with np.load(path) as data:
            self.evaluations_timesteps = [int(t) for t in data["timesteps"]]
            self.evaluations_results = [list(r) for r in data["results"]]
            self.evaluations_length = [list(r) for r in data["ep_lengths"]]
            if "successes" in data.files:
                self.evaluations_successes = [list(r) for r in data["successes"]]
        if self.evaluations_results:
            self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))
            self.last_mean_reward = float(np.mean(self.evaluations_results[-1]))
        return len(self.evaluations_timesteps)

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.env_method("restart")
        return super()._on_step()
