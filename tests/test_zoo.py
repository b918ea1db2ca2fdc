"""rl-baselines3-zoo on our ids (the ``[zoo]`` extra): ``python -m rl_zoo3.train`` trains on
``fpb_env/FPBBridge-v1`` from ``agents/hyperparams/ppo.yml`` (tiny budget, short synthetic
episodes), and ``agents.rl.load_policy`` reads its run folder."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytestmark = pytest.mark.skipif(importlib.util.find_spec("rl_zoo3") is None,
                                reason="rl_zoo3 is not installed (the [zoo] extra)")  # fmt: skip

ROOT = Path(__file__).resolve().parents[1]
V1 = "fpb_env/FPBBridge-v1"
ZOO_ENV = "fpb_env-FPBBridge-v1"


def test_zoo_trains_on_v1_and_load_policy_reads_it(tmp_path):
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", V1, "--gym-packages", "fpb_env",
           "--conf-file", str(ROOT / "agents" / "hyperparams" / "ppo.yml"), "-n", "256", "-f", str(tmp_path),
           "--seed", "0", "--eval-freq", "-1", "--num-threads", "1", "--device", "cpu",
           "--env-kwargs", "synthetic_duration:2.0", "tail_duration:0.5",
           "-params", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1", "frame_stack:2",
           "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    run = tmp_path / "ppo" / f"{ZOO_ENV}_1"
    assert (run / f"{ZOO_ENV}.zip").is_file() and (run / ZOO_ENV / "vecnormalize.pkl").is_file()
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    from agents import rl

    policy = rl.load_policy(run)
    assert policy.frame_stack == 2 and policy.vecnormalize is not None  # from config.yml
    assert type(policy.model).__name__ == "PPO"  # from args.yml
    eval_env = Monitor(gym.make(V1, synthetic_duration=2.0, tail_duration=0.5))
    mean, _ = evaluate_policy(policy, eval_env, n_eval_episodes=1)
    assert -5.0 < mean < 0.0  # minus the score of one episode
    (run / ZOO_ENV / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match="statistics are missing"):
        rl.load_policy(run)
    assert np.isfinite(mean)
