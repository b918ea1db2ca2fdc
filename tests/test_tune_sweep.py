"""``fpb-env train --tune`` (``agents.sweep``, ``agents.sweep_trial``, ``agents.sweep_tuner``) on a
local Ray: refusals by name before Ray starts; a sweep of 2 trials (tiny PPO budgets) whose
driver is killed (SIGKILL) once its first trial has finished and the experiment state on disk
lists a checkpoint of the second, then ``Tuner.restore`` finishing the second trial from its
newest checkpoint (that one or later, never step 0) without rerunning the first; the same
command on the finished sweep (nothing rerun) exporting the best trial, which ``load_policy``
reads."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
torch.set_num_threads(1)
ray = pytest.importorskip("ray")

# one xdist worker runs every Ray test (one local Ray at a time; --dist loadgroup)
pytestmark = pytest.mark.xdist_group("ray")
tune = pytest.importorskip("ray.tune")

import gymnasium as gym  # noqa: E402

from agents import rl, sweep_trial, sweep_tuner  # noqa: E402
from agents.sweep import Dimension, Sweep  # noqa: E402
from fpb_env.commands.outputs import UsageError  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
V1 = "fpb_env/FPBBridge-v1"
SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.5, "ground_motions": "synthetic"}
N, EVAL = 640, 128  # env steps per trial; a validation (one episode) and a Tune report every 128
TRAIN = ["--algo", "ppo", "--env", V1, "-n", str(N), "--eval-freq", str(EVAL), "--eval-episodes", "1",
         "--val-pga", "0.3", "--verbose", "0", "--n-envs", "2",
         "--env-kwargs", *(f"{k}:{v}" for k, v in SHORT.items()),
         "-params", "n_steps:32", "batch_size:32", "n_epochs:1", "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip
SEARCH = ["--search", "learning_rate:loguniform(1e-4, 1e-3)", "--num-samples", "2"]


def _sweep_argv(storage: Path) -> list[str]:
    return [*TRAIN, *SEARCH, "--max-concurrent-trials", "1", "--storage", str(storage), "--tune-name", "s"]


# --- refusals, before Ray starts -----------------------------------------------------------------
@pytest.fixture
def no_ray(monkeypatch):
    """Ray must not start: ``ray.init`` fails the test."""

    def init(*a, **k):
        raise AssertionError("ray.init called")

    monkeypatch.setattr(ray, "init", init)


@pytest.mark.parametrize(("extra", "message"), [
    (["--search", "lerning_rate:loguniform(1e-4,1e-3)"], "unknown hyperparameter(s) ['lerning_rate']"),
    (["--search", "n_timesteps:choice(1000, 2000)"], "unknown hyperparameter(s) ['n_timesteps']"),
    (["--num-samples", "0"], "--num-samples 0: must be a positive integer"),
    (["--num-samples", "-3"], "--num-samples -3"),
    (["--search", "learning_rate:loguniform(0, 1e-3)"], "loguniform needs 0 < lo"),
    (["--search", "n_steps:choice()"], "choice() needs at least one value"),
    (["--search", "gamma:uniform(1, 0.9)"], "needs finite bounds lo < hi"),
    (["--search", "gamma:normal(0.9, 0.1)"], "unknown distribution 'normal'"),
    (["--search", "gamma=0.9"], "expected NAME:DIST"),
    (["--seeds", "1", "1"], "repeated seeds"),
    (["--cpus-per-trial", "0"], "--cpus-per-trial 0"),
    (["--max-concurrent-trials", "0"], "--max-concurrent-trials 0"),
    (["--run-dir", "x"], "--run-dir: not with --tune"),
    (["--resume"], "--resume: not with --tune"),
    (["--eval-freq", "0"], "--eval-freq 0: a sweep needs validation"),
    (["--eval-freq", "100000"], "--eval-freq 100000 > -n 640"),
    (["--tune-name", "a/b"], "--tune-name 'a/b'"),
])  # fmt: skip
def test_bad_arguments_are_refused_by_name_before_ray_starts(no_ray, tmp_path, capsys, extra, message):
    argv = [*TRAIN, "--storage", str(tmp_path / "st"), *extra]
    assert sweep_tuner.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err, err
    assert not (tmp_path / "st").exists()  # nothing written


def test_the_sweep_spec_samples_the_same_trials_and_refuses_in_python(tmp_path):
    sweep = Sweep(train_argv=tuple(TRAIN), space={"learning_rate": "loguniform(1e-4, 1e-3)",
                                                  "n_steps": ("choice", 32, 64)},
                  storage=tmp_path, seeds=(0, 1), num_samples=3)  # fmt: skip
    sweep.check()
    assert sweep.name == "ppo_FPBBridge-v1" and sweep.path == tmp_path / "ppo_FPBBridge-v1"
    a, b = sweep.samples(), sweep.samples()
    assert a == b and len(a) == 3 and all(1e-4 <= s["learning_rate"] < 1e-3 and s["n_steps"] in (32, 64) for s in a)
    assert Sweep.from_json(json.loads(json.dumps(sweep.to_json()))) == sweep
    grid = sweep_tuner.param_space(sweep)  # every sample x every seed
    assert len(grid["trial"]["grid_search"]) == 3 and grid["seed"]["grid_search"] == [0, 1]
    assert str(Dimension.parse("randint(1, 4)")) == "randint(1, 4)"
    with pytest.raises(UsageError, match="unknown hyperparameter"):
        Sweep(train_argv=tuple(TRAIN), space={"lr": "uniform(0, 1)"}, storage=tmp_path).check()
    with pytest.raises(UsageError, match="--num-samples 0"):
        Sweep(train_argv=tuple(TRAIN), storage=tmp_path, num_samples=0).check()


def test_other_settings_on_an_existing_sweep_folder_are_refused(no_ray, tmp_path, capsys):
    sweep, _ = sweep_tuner.sweep_of(_sweep_argv(tmp_path))
    sweep.write()
    assert sweep_tuner.main([*_sweep_argv(tmp_path), "--sample-seed", "7"]) == 2
    assert "holds a sweep with other settings ['sample_seed']" in capsys.readouterr().err


class _Stop(Exception):
    pass


@pytest.mark.parametrize(("address", "num_cpus", "expected"), [
    (None, 3, {"num_cpus": 3, "include_dashboard": False}),  # a local Ray by default
    ("auto", None, {"address": "auto"}),
    ("ray://head:10001", None, {"address": "ray://head:10001"}),
])  # fmt: skip
def test_a_local_ray_by_default_else_the_cluster_at_address(monkeypatch, tmp_path, address, num_cpus, expected):
    calls = []

    def init(**kw):
        calls.append(kw)
        raise _Stop

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", init)
    sweep, _ = sweep_tuner.sweep_of(_sweep_argv(tmp_path))
    with pytest.raises(_Stop):
        sweep_tuner.run(sweep, address, num_cpus)
    assert calls == [expected]


def test_fpb_env_and_agents_never_import_ray():
    code = ("import sys, fpb_env, agents, agents.rl, agents.train, agents.sweep, agents.sweep_trial, "
            "agents.sweep_tuner; assert 'ray' not in sys.modules, 'ray imported'")  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, env=env, timeout=120)


def test_the_newest_complete_checkpoint_on_disk_is_found_and_a_cut_copy_is_not(tmp_path):
    """What a restarted trial resumes from (``sweep_trial.on_disk``), without Ray: a checkpoint
    folder counts when every file of its manifest is there at its size."""

    def checkpoint(k: int, steps: int) -> Path:
        d = tmp_path / f"checkpoint_{k:06d}"
        (d / sweep_trial.RUN / "checkpoints").mkdir(parents=True)
        (d / sweep_trial.RUN / "checkpoints" / f"rl_model_{steps}_steps.zip").write_bytes(b"z" * (100 + k))
        (d / "metrics.json").write_text(json.dumps({"timesteps": steps, "finished": False}))
        (d / sweep_trial.MANIFEST).write_text(json.dumps(sweep_trial._files(d)))
        return d

    assert sweep_trial.on_disk(tmp_path) == (None, -1)
    a, b, c = checkpoint(0, 128), checkpoint(1, 256), checkpoint(2, 384)
    assert all(map(sweep_trial.is_complete, (a, b, c)))
    assert sweep_trial.on_disk(tmp_path) == (c, 2)
    zip_c = next((c / sweep_trial.RUN / "checkpoints").iterdir())
    zip_c.write_bytes(zip_c.read_bytes()[:50])  # the copy cut short by a kill
    assert not sweep_trial.is_complete(c) and sweep_trial.on_disk(tmp_path) == (b, 2)
    (b / sweep_trial.MANIFEST).write_text('{"run/con')  # the manifest's own copy cut short
    assert sweep_trial.on_disk(tmp_path) == (a, 2)
    (tmp_path / "checkpoint_000007").mkdir()  # an empty folder: not a checkpoint, but its index is taken
    assert sweep_trial.on_disk(tmp_path) == (a, 7)


# --- on a local Ray -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_ray():
    """A local Ray of 2 CPUs (its workers import this checkout); the numba cache warmed first."""
    env = gym.make(V1, **SHORT)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
        ray.init(num_cpus=2, include_dashboard=False)
        try:
            yield ray.get_runtime_context().gcs_address
        finally:
            ray.shutdown()


def _trial_states(path: Path) -> list[tuple[str, str, dict, Path | None]] | None:
    """(trial id, status, last result, latest registered checkpoint folder) of each trial in the
    sweep's latest experiment state on disk, decoded as ``Tuner.restore`` decodes it; None while
    a file there is being written (Tune copies the state to the storage in the background)."""
    import pickle

    from ray import cloudpickle
    from ray.tune.trainable.metadata import _TrainingRunMetadata

    files = sorted(path.glob("experiment_state-*.json"))
    try:
        data = json.loads(files[-1].read_text())
        for f in path.glob("basic-variant-state-*.json"):  # the searcher's state (a pickle), restored too
            cloudpickle.loads(f.read_bytes())
    except (OSError, ValueError, IndexError, EOFError, pickle.UnpicklingError):  # being written, or not yet
        return None
    out = []
    for state, meta in data["trial_data"]:
        s, m = json.loads(state), _TrainingRunMetadata.from_json_state(meta)
        latest = m.checkpoint_manager.latest_checkpoint_result if m.checkpoint_manager else None
        out.append((s["trial_id"], s["status"], m.last_result or {}, Path(latest.checkpoint.path) if latest else None))
    return out


def _results(trial_dir: Path) -> list[dict]:
    return [json.loads(line) for line in (trial_dir / "result.json").read_text().splitlines()]


def _trial_dir(path: Path, trial_id: str) -> Path:
    (d,) = path.glob(f"*_{trial_id}")
    return d


def _ready_to_kill(path: Path) -> list | None:
    """The trial states when a kill now is one ``Tuner.restore`` must resume from the checkpoint
    it lists: the first trial finished (its ``result.json`` whole); the second running, with a
    registered checkpoint of an unfinished run that is complete on disk. Else None.

    (``last_result["checkpoint_dir_name"]`` is not enough: a report's checkpoint is registered
    by a later ``save`` round trip, and a state saved in between names it there only.)"""
    states = _trial_states(path)
    if not states or len(states) != 2:
        return None
    done = [t for t in states if t[1] == "TERMINATED"]
    running = [t for t in states if t[1] == "RUNNING" and t[3] is not None]
    if not (done and running) or not sweep_trial.is_complete(running[0][3]):
        return None
    if json.loads((running[0][3] / "metrics.json").read_text())["finished"]:
        return None  # too late: the second trial has finished training
    try:
        first = _results(_trial_dir(path, done[0][0]))
    except (OSError, ValueError):  # being copied
        return None
    return states if len(first) == N // EVAL + 1 and first[-1]["finished"] else None


@pytest.fixture(scope="module")
def restored(local_ray, tmp_path_factory):
    """The sweep killed after its first trial finished and the second registered a checkpoint,
    then restored. The driver is stopped (SIGSTOP) while the files are checked, so that what is
    checked is what the restore reads, then killed (SIGKILL)."""
    base = tmp_path_factory.mktemp("tune")
    path = base / "st" / "s"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TUNE_GLOBAL_CHECKPOINT_S": "0"}  # state saved every step
    with open(base / "driver.log", "w") as log:
        proc = subprocess.Popen([sys.executable, "-m", "agents.train", "--tune", *_sweep_argv(base / "st"),
                                 "--address", local_ray], cwd=base, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)  # fmt: skip
        # ~40 s on a quiet machine; the deadline only bounds a failure (2 cores at load 14: 150 s was too short)
        deadline, killed_at = time.time() + 480, None
        try:
            while time.time() < deadline and proc.poll() is None:
                if _ready_to_kill(path):
                    os.killpg(proc.pid, signal.SIGSTOP)  # the driver, and its background copy to the storage
                    killed_at = _ready_to_kill(path)
                    if killed_at:
                        break
                    os.killpg(proc.pid, signal.SIGCONT)  # a file was being written: later
                time.sleep(0.05)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)  # the sweep stops here (or a failed test leaves no driver)
            proc.wait(timeout=30)
    log = (base / "driver.log").read_text()
    assert killed_at is not None, f"not interrupted as planned: {_trial_states(path)}\n{log}"
    first = next(t[0] for t in killed_at if t[1] == "TERMINATED")
    second, listed = next((t[0], t[3]) for t in killed_at if t[1] == "RUNNING")
    before = {first: (_trial_dir(path, first) / "result.json").read_text(),
              second: (_trial_dir(path, second) / "result.json").read_text()}  # fmt: skip
    ck_first = sorted(p.name for p in _trial_dir(path, first).glob("checkpoint_*"))
    deadline = time.time() + 60  # the killed driver's trial actor is gone (its CPU free again)
    while ray.available_resources().get("CPU", 0) < 2 and time.time() < deadline:
        time.sleep(0.2)
    # the actor may have persisted one more checkpoint after the state was saved: the newest wins
    newest, _ = sweep_trial.on_disk(_trial_dir(path, second))
    ck_second = {p.name: (p / "metrics.json").read_bytes() for p in _trial_dir(path, second).glob("checkpoint_*")
                 if (p / "metrics.json").is_file()}  # fmt: skip

    sweep = Sweep.read(path)
    assert tune.Tuner.can_restore(str(path))
    tuner = tune.Tuner.restore(str(path), trainable=sweep_trial.trainable(sweep.train_argv, sweep.cpus_per_trial),
                               resume_unfinished=True, resume_errored=True)  # fmt: skip
    results = tuner.fit()
    steps = {p: json.loads((p / "metrics.json").read_text())["timesteps"] for p in (listed, newest)}
    return {"path": path, "sweep": sweep, "results": results, "first": first, "second": second,
            "before": before, "ck_first": ck_first, "base": base, "listed_steps": steps[listed],
            "newest_steps": steps[newest], "ck_second": ck_second}  # fmt: skip


def test_restore_finishes_the_second_trial_without_rerunning_the_first(restored):
    path, first, second = restored["path"], restored["first"], restored["second"]
    results = restored["results"]
    assert len(results) == 2 and not results.errors
    assert all(r.metrics["finished"] and r.metrics["timesteps"] == N for r in results)
    # the first trial: untouched (its results and checkpoints as they were; one session)
    d1 = _trial_dir(path, first)
    assert (d1 / "result.json").read_text() == restored["before"][first]
    assert sorted(p.name for p in d1.glob("checkpoint_*")) == restored["ck_first"]
    r1 = _results(d1)
    assert len(r1) == N // EVAL + 1 and {r["session"] for r in r1} == {1} and r1[-1]["finished"]
    # the second: its reports before the kill kept, then continued from its last checkpoint
    d2 = _trial_dir(path, second)
    assert (d2 / "result.json").read_text().startswith(restored["before"][second])
    r2 = _results(d2)
    old = [r for r in r2 if r["session"] == 1]
    new = [r for r in r2 if r["session"] == 2]
    assert old and new and len(old) + len(new) == len(r2) and not old[-1]["finished"] and new[-1]["finished"]
    resumed_at = new[0]["start_step"]  # its newest checkpoint on disk: at least the one listed, never step 0
    assert resumed_at == restored["newest_steps"] >= restored["listed_steps"] >= EVAL
    # the new session's checkpoints went into new folders, none into one the killed session left
    after = {p.name: p for p in d2.glob("checkpoint_*")}
    assert all((after[n] / "metrics.json").read_bytes() == b for n, b in restored["ck_second"].items())
    assert len(after) > len(restored["ck_second"])
    assert all(r["start_step"] == resumed_at for r in new)
    assert [r["timesteps"] for r in new if not r["finished"]] == list(range(resumed_at + EVAL, N + 1, EVAL))
    # the run folder in its final checkpoint: two fpb-env train sessions, the second resumed
    (res2,) = [r for r in results if Path(r.path).name == d2.name]
    with res2.checkpoint.as_directory() as ck:
        cfg = json.loads((Path(ck) / "run" / "config.json").read_text())
    s1, s2 = cfg["sessions"]
    assert s1["start_step"] == 0 and s2["start_step"] == resumed_at
    assert s2["resumed_from"] == f"checkpoints/rl_model_{resumed_at}_steps.zip"
    assert cfg["steps_done"] == N and cfg["finished"]
    assert cfg["validation"]["records"] == list(rl.farfield_split()[1].names)  # never the test records


def test_rerun_of_the_command_resumes_nothing_and_exports_the_best_trial(restored, capsys):
    path, base = restored["path"], restored["base"]
    before = {d.name: (d / "result.json").read_text() for d in path.glob("sample*")}
    export = base / "models"
    argv = [*_sweep_argv(base / "st"), "--export", str(export)]
    assert sweep_tuner.main(argv) == 0  # the Ray of the fixture, as it is
    out = capsys.readouterr().out
    assert "2/2 trials finished" in out
    assert {d.name: (d / "result.json").read_text() for d in path.glob("sample*")} == before  # nothing rerun
    scores = {r.metrics["best_val_score"]: r for r in restored["results"]}
    best = scores[min(scores)]
    (dest,) = export.iterdir()
    assert dest.name == f"ppo_FPBBridge-v1_seed{best.config['seed']}" and f"-> {dest}" in out
    info = json.loads((dest / "tune_trial.json").read_text())
    assert info["hyperparams"] == best.config["trial"]["hyperparams"] and info["trial"] == Path(best.path).name
    cfg = json.loads((dest / "config.json").read_text())
    assert cfg["hyperparams"]["learning_rate"] == info["hyperparams"]["learning_rate"]
    obs, _ = gym.make(V1, **SHORT).reset(seed=1)
    for model in (dest, dest / "best_model" / "best_model.zip"):
        policy = rl.load_policy(model)
        assert policy.vecnormalize is not None
        action, _ = policy.predict(obs)
        assert action.shape == policy.action_space.shape and np.all(np.isfinite(action))
    # an export is never overwritten
    assert sweep_tuner.main(argv) == 2
    assert "never overwritten" in capsys.readouterr().err
