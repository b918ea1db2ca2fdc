"""``fpb-env train`` (``agents.train.main``, in-process, tiny budgets): the native vector env by
default, ``--run-dir``, resuming from the latest checkpoint (PPO; SAC with its replay buffer),
an interrupted run, the continued evaluation log, frame stacking, and refusals by name."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from stable_baselines3.common.callbacks import CheckpointCallback  # noqa: E402
from stable_baselines3.common.monitor import load_results  # noqa: E402

from agents import rl  # noqa: E402
from agents import train as train_cmd  # noqa: E402
from agents.train import main, native_kwargs, vec_env_mode  # noqa: E402
from fpb_env import GroundMotion  # noqa: E402
from fpb_env.commands.outputs import UsageError  # noqa: E402

V1 = "fpb_env/FPBBridge-v1"
ENV = ["--verbose", "0", "--n-envs", "2", "--eval-freq", "0",
       "--env-kwargs", "synthetic_duration:2.0", "tail_duration:0.5", "ground_motions:synthetic"]  # fmt: skip
PPO = ["--algo", "ppo", "--env", V1, *ENV, "-params", "n_steps:32", "batch_size:32", "n_epochs:1",
       "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip
SAC = ["--algo", "sac", "--env", V1, *ENV, "-params", "learning_starts:32", "batch_size:16",
       "buffer_size:1000", "gradient_steps:1", "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip


def _cfg(run: Path) -> dict:
    return json.loads((run / "config.json").read_text())


def _steps(run: Path) -> int:
    return int(rl.load_policy(run).model.num_timesteps)


def test_native_vec_env_by_default_with_peaks_in_the_monitor(tmp_path):
    run = tmp_path / "exact" / "folder"
    assert main([*PPO, "-n", "256", "--run-dir", str(run), "--save-freq", "128"]) == 0
    cfg = _cfg(run)
    assert cfg["vec_env"] == "native" and cfg["finished"] and cfg["steps_done"] == 256
    assert cfg["steps_per_second"] > 0 and cfg["sessions"][0]["steps_per_second"] > 0
    assert cfg["env_kwargs"]["ground_motions"] == "synthetic"
    log = load_results(str(run / "monitor"))
    assert len(log) >= 2 and set(rl.PEAK_KEYS) <= set(log.columns)  # 125-step episodes ended
    assert np.isfinite(log["peak_VP_kN"]).all() and (log["r"] < 0).all()
    assert (run / "checkpoints" / "rl_model_128_steps.zip").is_file()
    assert (run / "checkpoints" / "rl_model_vecnormalize_128_steps.pkl").is_file()
    assert _steps(run) == 256


def test_resume_continues_to_the_larger_n(tmp_path, capsys):
    run = tmp_path / "run"
    assert main([*PPO, "-n", "128", "--run-dir", str(run), "--save-freq", "64"]) == 0
    capsys.readouterr()
    before = (run / "monitor" / "train_1.monitor.csv").read_text()
    # the same folder without --resume: a finished run is never overwritten
    assert main([*PPO, "-n", "256", "--run-dir", str(run)]) == 2
    assert "finished run (128 steps)" in capsys.readouterr().err and _steps(run) == 128
    assert main([*PPO, "-n", "256", "--run-dir", str(run), "--save-freq", "64", "--resume"]) == 0
    assert "resuming at 128 steps" in capsys.readouterr().out
    assert _steps(run) == 256
    cfg = _cfg(run)
    first, second = cfg["sessions"]
    assert (first["start_step"], first["end_step"]) == (0, 128)
    assert (second["start_step"], second["end_step"], second["resumed_from"]) == (128, 256, "model.zip")
    assert second["env_seed"] == 128 and second["steps_per_second"] > 0 and cfg["steps_done"] == 256
    assert (run / "monitor" / "train_1.monitor.csv").read_text() == before  # kept
    assert (run / "monitor" / "train_2.monitor.csv").is_file()
    assert (run / "checkpoints" / "rl_model_192_steps.zip").is_file()
    # nothing left to do at the same -n
    assert main([*PPO, "-n", "256", "--run-dir", str(run), "--resume"]) == 0
    assert "done already" in capsys.readouterr().out and len(_cfg(run)["sessions"]) == 2


def test_resume_without_run_dir_takes_the_newest_seed_folder(tmp_path):
    args = [*PPO, "-f", str(tmp_path), "--seed", "4"]
    assert main([*args, "-n", "64"]) == 0
    assert main([*args, "-n", "64"]) == 0  # a second, new run: ..._4_2
    base = tmp_path / "ppo" / "fpb_env-FPBBridge-v1_4"
    assert (base.parent / f"{base.name}_2" / "model.zip").is_file()
    assert main([*args, "-n", "128", "--resume"]) == 0
    assert _steps(base.parent / f"{base.name}_2") == 128 and _steps(base) == 64


def test_sac_resume_restores_the_replay_buffer(tmp_path):
    run = tmp_path / "sac"
    assert main([*SAC, "-n", "96", "--run-dir", str(run), "--save-freq", "48"]) == 0
    assert (run / "checkpoints" / "rl_model_replay_buffer_48_steps.pkl").is_file()
    assert main([*SAC, "-n", "160", "--run-dir", str(run), "--resume"]) == 0
    with open(run / "replay_buffer.pkl", "rb") as fh:
        buf = pickle.load(fh)
    assert buf.pos == 80 and not buf.full  # 160 transitions of 2 envs: none lost on resume
    assert _steps(run) == 160


class _Interrupt(CheckpointCallback):
    """A checkpoint callback that interrupts training (as Ctrl-C) after 64 steps."""

    def _on_step(self) -> bool:
        if self.num_timesteps >= 64:
            raise KeyboardInterrupt
        return super()._on_step()


def test_interrupted_run_saves_a_checkpoint_and_resumes(tmp_path, monkeypatch, capsys):
    run = tmp_path / "run"
    with monkeypatch.context() as m:
        m.setattr(train_cmd, "CheckpointCallback", _Interrupt)
        assert main([*PPO, "-n", "256", "--run-dir", str(run), "--save-freq", "1000"]) == 130
    cfg = _cfg(run)
    assert not cfg["finished"] and cfg["sessions"][0]["interrupted"]
    assert (run / "checkpoints" / "rl_model_64_steps.zip").is_file() and not (run / "model.zip").exists()
    assert (run / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl").is_file()
    capsys.readouterr()
    assert main([*PPO, "-n", "256", "--run-dir", str(run)]) == 2
    assert "interrupted run (latest checkpoint at 64 steps)" in capsys.readouterr().err
    assert main([*PPO, "-n", "128", "--run-dir", str(run), "--resume"]) == 0
    cfg = _cfg(run)
    assert cfg["finished"] and cfg["sessions"][1]["resumed_from"] == "checkpoints/rl_model_64_steps.zip"
    assert _steps(run) == 128


def test_resume_keeps_the_evaluation_log(tmp_path, monkeypatch):
    t = np.arange(0.0, 1.0, 0.01)
    short = [(GroundMotion(np.sin(2 * np.pi * t), 0.01, "val_short"), 0.3)]
    monkeypatch.setattr(rl, "validation_schedule", lambda pgas: short)  # a 1 s validation episode
    run = tmp_path / "run"
    args = [*PPO, "--run-dir", str(run), "--save-freq", "64", "--eval-freq", "64"]
    assert main([*args, "-n", "128"]) == 0
    assert main([*args, "-n", "256", "--resume"]) == 0
    with np.load(run / "eval" / "evaluations.npz") as data:
        assert data["timesteps"].tolist() == [64, 128, 192, 256]
    assert (run / "best_model" / "best_model.zip").is_file()


def test_frame_stacked_ppo_from_ppo_fs_yml(tmp_path):
    run = tmp_path / "fs"
    conf = str(Path(rl.HYPERPARAMS_DIR) / "ppo_fs.yml")
    assert main([*PPO, "-n", "64", "--run-dir", str(run), "--conf-file", conf]) == 0
    cfg = _cfg(run)
    assert cfg["hyperparams"]["frame_stack"] == 4
    policy = rl.load_policy(run)
    n_obs = policy.observation_space.shape[0]
    assert policy.frame_stack == 4 and policy.model.observation_space.shape == (4 * n_obs,)
    assert policy.vecnormalize.obs_rms.mean.shape == (n_obs,)  # per frame: VecNormalize under the stack


def test_resume_refuses_other_hyperparameters(tmp_path, capsys):
    run = tmp_path / "run"
    assert main([*PPO, "-n", "64", "--run-dir", str(run)]) == 0
    capsys.readouterr()
    assert main([*PPO, "n_epochs:2", "-n", "128", "--run-dir", str(run), "--resume"]) == 2
    assert "['n_epochs']" in capsys.readouterr().err
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    assert main([*PPO, "-n", "64", "--run-dir", str(other)]) == 2
    assert "not empty and holds no run" in capsys.readouterr().err


def test_vec_env_defaults_and_the_mixed_wrapper():
    ns = train_cmd.parse_args(["--algo", "ppo", "--env", V1])
    assert vec_env_mode(ns, []) == "native"
    mixed = [("agents.rl.MixedGroundMotions", {"suite": "farfield-train", "p_suite": 0.4})]
    assert vec_env_mode(ns, mixed) == "dummy"  # the v0 keys' wrapper: single envs unless asked
    assert native_kwargs({"tail_duration": 1.0}, mixed) == {
        "tail_duration": 1.0, "ground_motions": {"mix": ["farfield-train", "synthetic"], "p": [0.4, 0.6]}}
    with pytest.raises(UsageError, match="env_wrapper 'x.Y' cannot wrap the native vector env"):
        native_kwargs({}, [("x.Y", {})])
    ns = train_cmd.parse_args(["--algo", "ppo", "--env", "CartPole-v1", "--vec-env", "native"])
    with pytest.raises(UsageError, match="--vec-env native needs an fpb_env id"):
        vec_env_mode(ns, [])


def test_a_run_that_fails_to_start_leaves_no_folder(tmp_path, monkeypatch, capsys):
    run = tmp_path / "bad"
    # not a PPO argument: refused by name before anything is built (it was a TypeError of SB3's)
    assert main([*PPO, "learning_starts:3", "-n", "64", "--run-dir", str(run)]) == 2
    assert "-params learning_starts:3: ppo has no hyperparameter" in capsys.readouterr().err
    assert not run.exists()

    def broken(*a, **k):
        raise TypeError("the model cannot be built")

    with monkeypatch.context() as m:  # a failure while building (after the checks)
        m.setattr(rl, "make_model", broken)
        with pytest.raises(TypeError, match="cannot be built"):
            main([*PPO, "-n", "64", "--run-dir", str(run)])
    assert not run.exists()
    assert main([*PPO, "-n", "64", "--run-dir", str(run)]) == 0  # so the same command can be rerun


def test_a_budget_that_is_not_whole_rollouts_is_said(tmp_path, capsys):
    run = tmp_path / "run"
    assert main([*PPO, "-n", "100", "--run-dir", str(run)]) == 0  # 32 x 2 = 64 steps per rollout
    err = capsys.readouterr().err
    assert "note: -n 100 runs 128 steps" in err and "n_steps x n_envs = 32 x 2" in err, err
    assert _cfg(run)["steps_done"] == 128  # the notice says what SB3 does
