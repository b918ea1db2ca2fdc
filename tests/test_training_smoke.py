"""Smoke tests of the RL stack: tiny PPO/SAC/TD3 runs, save, load_policy, evaluate_policy,
and ``scripts/train.py`` end to end (outputs, no overwrite of an existing run folder)."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.evaluation import evaluate_policy  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from agents import rl  # noqa: E402

torch = pytest.importorskip("torch")
torch.set_num_threads(1)  # tiny nets: threads only add overhead (and the machine is shared)

ROOT = Path(__file__).resolve().parents[1]
ENV_ID = "fpb_env/FPBBridge-v0"
SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.5}  # 125-step episodes
TINY = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 2},
    "sac": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
    "td3": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
}


@pytest.mark.parametrize("algo", sorted(rl.ALGOS))
def test_learn_save_load_evaluate(algo, tmp_path):
    hp = rl.load_hyperparams(algo, ENV_ID)
    hp.update(TINY[algo], policy_kwargs="dict(net_arch=[16])")
    n_envs = 2 if algo == "ppo" else 1
    venv = make_vec_env(functools.partial(rl.make_env, ENV_ID, rl.parse_wrappers(hp["env_wrapper"])),
                        n_envs=n_envs, seed=0, env_kwargs=SHORT,
                        monitor_kwargs={"info_keywords": rl.PEAK_KEYS})  # fmt: skip
    venv = VecNormalize(venv, gamma=hp["gamma"])
    model = rl.make_model(algo, venv, hp, seed=0)
    model.learn(total_timesteps=256)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    stats = venv.obs_rms.mean.copy()

    policy = rl.load_policy(tmp_path, algo=algo)
    env = gym.make(ENV_ID, **SHORT)
    obs, _ = env.reset(seed=1)
    action, state = policy.predict(obs)
    assert state is None and action.shape == (1,) and env.action_space.contains(action)
    batch, _ = policy.predict(np.stack([obs, obs, obs]))
    assert batch.shape == (3, 1) and np.allclose(batch, action)
    mean, _ = evaluate_policy(policy, env, n_eval_episodes=2)
    assert np.isfinite(mean)
    np.testing.assert_array_equal(policy.vecnormalize.obs_rms.mean, stats)  # never updated
    # the normalisation is the one VecNormalize applied in training
    np.testing.assert_allclose(policy.normalize(obs), venv.normalize_obs(obs), rtol=1e-6)


def test_load_policy_without_vecnormalize(tmp_path):
    env = gym.make(ENV_ID, **SHORT)
    model = rl.make_model("ppo", env, {"n_steps": 32, "batch_size": 16,
                                       "policy_kwargs": "dict(net_arch=[8])"})  # fmt: skip
    model.save(tmp_path / "m.zip")
    policy = rl.load_policy(tmp_path / "m.zip")  # algo found by trying the classes
    assert policy.vecnormalize is None
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(policy.normalize(obs), obs)


def test_split_and_wrappers():
    train, val = rl.farfield_split()
    ids = lambda s: {r.metadata["record_id"] for r in s}  # noqa: E731
    assert not ids(train) & ids(val) and len(train) + len(val) == 44
    assert all(n.startswith("p695_farfield_") for n in train.names + val.names)
    assert rl.farfield_split()[1].names == val.names  # fixed seed, same split
    env = rl.MixedGroundMotions(gym.make(ENV_ID, **SHORT), suite=train, p_suite=1.0)
    _, info = env.reset(seed=0)
    assert info["ground_motion"] in train.names
    env = rl.MixedGroundMotions(gym.make(ENV_ID, **SHORT), suite=train, p_suite=0.0)
    assert env.reset(seed=0)[1]["ground_motion"].startswith("synthetic")
    sched = [(val[0], 0.3), (val[1], 0.6)]
    env = rl.EpisodePeaks(rl.RecordSchedule(gym.make(ENV_ID, **SHORT), sched))
    names = [env.reset()[1]["ground_motion"] for _ in range(3)]
    assert names == [val[0].name, val[1].name, val[0].name]
    env.unwrapped._n_ctrl = 3  # a short episode: the peaks appear at its end
    for _ in range(3):
        *_, term, trunc, info = env.step(np.zeros(1, np.float32))
    assert trunc and all(k in info for k in rl.PEAK_KEYS)


def test_parse_kv():
    assert rl.parse_kv(["a:1", "b:[1, 2]", "c:synthetic", "d:'x'"]) == {
        "a": 1, "b": [1, 2], "c": "synthetic", "d": "x"}  # fmt: skip


def _train(tmp_path: Path, n: int = 256, freq: int = 128) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "scripts/train.py", "--algo", "ppo", "--env", ENV_ID, "-n", str(n),
           "--seed", "3", "-f", str(tmp_path), "--eval-freq", str(2 * freq), "--n-envs", "2",
           "--eval-episodes", "1", "--val-pga", "0.3", "--save-freq", str(freq), "--verbose", "0",
           "--env-kwargs", "synthetic_duration:2.0", "tail_duration:0.5",
           "-params", "n_steps:64", "batch_size:32", "n_epochs:1",
           "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_train_script_end_to_end(tmp_path):
    res = _train(tmp_path)
    assert res.returncode == 0, res.stderr
    run = tmp_path / "ppo" / "fpb_env-FPBBridge-v0_3"
    for name in (
        "model.zip",
        "vecnormalize.pkl",
        "config.json",
        "best_model/best_model.zip",
        "best_model/vecnormalize.pkl",
        "eval/evaluations.npz",
    ):
        assert (run / name).is_file(), name
    assert list((run / "checkpoints").glob("rl_model_vecnormalize_*_steps.pkl"))
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["algo"] == "ppo" and cfg["seed"] == 3 and cfg["n_timesteps"] == 256
    assert cfg["env_kwargs"] == {"synthetic_duration": 2.0, "tail_duration": 0.5}
    assert cfg["hyperparams"]["n_steps"] == 64 and cfg["steps_per_second"] > 0
    assert "--algo" in cfg["command"] and cfg["versions"]["stable_baselines3"]
    assert not set(cfg["validation"]["records"]) & set(cfg["train_motions"]["farfield_train"])
    policy = rl.load_policy(run)
    env = gym.make(ENV_ID, **SHORT)
    assert np.isfinite(evaluate_policy(policy, env, n_eval_episodes=1)[0])

    before = {p: p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file()}
    res = _train(tmp_path, n=64, freq=0)  # same folder: must not overwrite
    assert res.returncode == 0, res.stderr
    assert {p: p.stat().st_mtime_ns for p in run.rglob("*") if p.is_file()} == before
    assert (tmp_path / "ppo" / "fpb_env-FPBBridge-v0_3_2" / "model.zip").is_file()
