"""One trial of a sweep (:mod:`agents.sweep`) as a Ray Tune function trainable:
:func:`run_trial`, and :func:`trainable` (it with the sweep's flags and its resources).

A trial is one ``fpb-env train`` run (:func:`agents.train.train`, nothing else) in a local run
folder, with the sweep's flags, its seed and its sample's ``-params``. After every evaluation
(``EvalCallback`` on the far-field validation records) :class:`ReportToTune` saves a checkpoint
of the run (:func:`agents._runs.save_checkpoint`) and reports to Tune the metrics of
:func:`metrics` with a Tune checkpoint: a copy of the run folder (``config.json``, ``eval/``,
``best_model/``, ``monitor/`` and the latest ``checkpoints/`` entry). At the end the whole run
folder (with ``model.zip``) is reported once more, ``finished`` true.

A trial restarted by Tune (``Tuner.restore``, or after a failure) continues from its latest
checkpoint (:func:`resume_point`): the run folder is copied back and trained on with ``--resume``
(a new session of the same run: ``config.json`` records it), never from the start. The latest
is the newest of ``tune.get_checkpoint()`` and the complete checkpoints in the trial's folder: a
report persists its checkpoint before Tune's driver registers it (a second round trip, ``save``)
and before the experiment state listing it is written (every ``TUNE_GLOBAL_CHECKPOINT_S``,
copied to the storage in the background), so a driver killed in between leaves a checkpoint on
disk that ``tune.get_checkpoint()`` does not name (or ``None``). Each checkpoint holds
``manifest.json`` (its files and sizes), which tells a complete folder from one whose copy a
kill cut short.

Validation score: minus the mean return of an evaluation (lower is better; the v1 envs' return
is minus the benchmark score), the test records never used.
"""

from __future__ import annotations

import json
import re
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agents import _runs

RUN = "run"  # the run folder's name inside a Tune checkpoint
METRIC, MODE = "best_val_score", "min"  # the sweep's metric: the trial's best validation score so far
MANIFEST = "manifest.json"  # in each Tune checkpoint: {relative path: size in bytes} of its other files
_CHECKPOINT = re.compile(r"checkpoint_(\d+)")  # Tune's checkpoint folders in a trial folder


def metrics(run: Path, steps: int, finished: bool) -> dict[str, Any]:
    """The metrics of a run folder for ``tune.report``.

    Returns
    -------
    dict
        ``val_score`` (the last evaluation's, minus its mean return), ``best_val_score`` (the
        lowest so far: that of ``best_model/``), ``best_timesteps`` (its env steps),
        ``evaluations`` (how many), ``timesteps`` (env steps done), ``session`` (the
        ``fpb-env train`` sessions of the run: 2 and more after a restore), ``start_step``
        (where the current session began) and ``finished``.
    """
    with np.load(run / "eval" / "evaluations.npz") as data:
        means = np.asarray(data["results"], dtype=float).mean(axis=1)
        steps_at = np.asarray(data["timesteps"])
    best = int(np.argmax(means))  # the first maximum: EvalCallback keeps a strictly better model
    sessions = (_runs.read_config(run) or {}).get("sessions", [])
    return {"val_score": float(-means[-1]), "best_val_score": float(-means[best]),
            "best_timesteps": int(steps_at[best]), "evaluations": int(len(means)), "timesteps": int(steps),
            "session": len(sessions), "start_step": int(sessions[-1]["start_step"]) if sessions else 0,
            "finished": bool(finished)}  # fmt: skip


def _snapshot(run: Path, dest: Path, steps: int | None) -> None:
    """Copy the run folder into ``dest``: all of it, or (``steps`` given) without the
    ``checkpoints/`` entries of other steps."""
    ignore = None
    if steps is not None:
        keep = f"_{steps}_steps."

        def ignore(folder: str, names: list[str]) -> list[str]:
            if Path(folder).name != _runs.CHECKPOINTS:
                return []
            return [n for n in names if keep not in n]

    shutil.copytree(run, dest, ignore=ignore)


def _files(folder: Path) -> dict[str, int]:
    return {p.relative_to(folder).as_posix(): p.stat().st_size for p in sorted(folder.rglob("*")) if p.is_file()}


def is_complete(checkpoint: Path) -> bool:
    """Whether a Tune checkpoint folder holds every file its ``manifest.json`` lists, at the
    listed size (a copy cut short by a kill does not; nor a folder without a manifest)."""
    try:
        listed = json.loads((Path(checkpoint) / MANIFEST).read_text())
    except (OSError, ValueError):  # absent, or its own copy cut short
        return False
    have = _files(Path(checkpoint))
    return isinstance(listed, dict) and bool(listed) and all(have.get(k) == v for k, v in listed.items())


def _steps(checkpoint: Path) -> int:
    return int(json.loads((Path(checkpoint) / "metrics.json").read_text())["timesteps"])


def on_disk(trial_dir: Path) -> tuple[Path | None, int]:
    """The newest complete checkpoint in a trial folder (the most env steps, then the highest
    index; None if none) and the highest index of any ``checkpoint_<k>`` folder there (-1 if none)."""
    found = [(int(m[1]), p) for p in Path(trial_dir).glob("checkpoint_*") if (m := _CHECKPOINT.fullmatch(p.name))]
    top = max((k for k, _ in found), default=-1)
    done = [(_steps(p), k, p) for k, p in found if is_complete(p)]
    return (max(done)[2] if done else None), top


def report(run: Path, steps: int, finished: bool, checkpoint_steps: int | None = None) -> dict[str, Any]:
    """``tune.report`` the run's :func:`metrics` with a copy of the run folder (and its
    ``manifest.json``) as the Tune checkpoint (persisted by Tune before this returns); returns
    the metrics."""
    from ray import tune

    values = metrics(run, steps, finished)
    with tempfile.TemporaryDirectory(prefix="fpb-ck-") as tmp:
        _snapshot(run, Path(tmp) / RUN, checkpoint_steps)
        (Path(tmp) / "metrics.json").write_text(json.dumps(values, indent=2) + "\n")
        (Path(tmp) / MANIFEST).write_text(json.dumps(_files(Path(tmp)), indent=1) + "\n")
        tune.report(values, checkpoint=tune.Checkpoint.from_directory(tmp))
    return values


@contextmanager
def resume_point() -> Iterator[Path | None]:
    """The checkpoint folder a (re)started trial continues from, or None for a new trial.

    The newest (most env steps) of ``tune.get_checkpoint()`` and, when the storage is a local
    or shared folder, the complete checkpoints of :func:`on_disk`. Tune's checkpoint index is
    moved past every ``checkpoint_<k>`` folder there, so that a new report never writes into a
    folder that a killed session left behind."""
    import pyarrow.fs
    from ray import tune

    ck = tune.get_checkpoint()
    disk, storage = None, tune.get_context().get_storage()
    if isinstance(storage.storage_filesystem, pyarrow.fs.LocalFileSystem):
        disk, top = on_disk(Path(storage.trial_fs_path))
        storage.current_checkpoint_index = max(storage.current_checkpoint_index, top)
    if ck is None:
        yield disk
        return
    with ck.as_directory() as d:
        tuned = Path(d)
        newer = disk is not None and (not (tuned / "metrics.json").is_file() or _steps(disk) > _steps(tuned))
        yield disk if newer else tuned


class ReportToTune(BaseCallback):
    """``EvalCallback(callback_after_eval=...)``: checkpoint the run, then :func:`report`."""

    def __init__(self, run: Path) -> None:
        super().__init__()
        self.run = Path(run)

    def _on_step(self) -> bool:
        _runs.save_checkpoint(self.model, self.run)
        steps = int(self.model.num_timesteps)
        report(self.run, steps, finished=False, checkpoint_steps=steps)
        return True


def trial_argv(base_argv: Sequence[str], seed: int, hyperparams: dict[str, Any], run: Path) -> list[str]:
    """The ``fpb-env train`` flags of one trial: the sweep's, its seed and run folder, and one
    ``-params`` with the sweep's fixed values then the sample's (the later key wins)."""
    from agents.train import parse_args

    fixed = list(parse_args(list(base_argv)).hyperparams)
    sampled = [f"{k}:{v!r}" for k, v in hyperparams.items()]
    out = [*base_argv, "--seed", str(seed), "--run-dir", str(run)]
    return [*out, "-params", *fixed, *sampled] if fixed or sampled else out


def run_trial(config: dict[str, Any], base_argv: Sequence[str] = ()) -> None:
    """The function trainable: train the trial ``config`` (``seed``, ``trial.hyperparams``)
    with the sweep's ``fpb-env train`` flags ``base_argv``, reporting to Tune."""
    from agents import train as train_cmd

    work = Path(tempfile.mkdtemp(prefix="fpb-trial-"))
    run = work / RUN
    try:
        argv = trial_argv(base_argv, int(config["seed"]), dict(config["trial"]["hyperparams"]), run)
        finished = False
        with resume_point() as ck:
            if ck is not None:  # continue the run where its last persisted report left it
                shutil.copytree(ck / RUN, run)
                argv.append("--resume")
                finished = bool(json.loads((ck / "metrics.json").read_text()).get("finished"))
        if ck is not None and finished:  # killed after its last report: nothing left to train
            report(run, int((_runs.read_config(run) or {}).get("steps_done", 0)), finished=True)
            return
        args = train_cmd.parse_args(argv)
        train_cmd.train(args, argv, after_eval=ReportToTune(run))
        cfg = _runs.read_config(run) or {}
        report(run, int(cfg.get("steps_done", 0)), finished=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def trainable(base_argv: Sequence[str], cpus_per_trial: float = 1.0):
    """:func:`run_trial` with the sweep's flags (``tune.with_parameters``) and ``cpus_per_trial``
    CPUs per trial (``tune.with_resources``): what ``Tuner`` and ``Tuner.restore`` take."""
    from ray import tune

    fn = tune.with_parameters(run_trial, base_argv=tuple(base_argv))
    return tune.with_resources(fn, {"cpu": float(cpus_per_trial)})
