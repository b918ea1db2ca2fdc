"""``zero_action_head`` (issue 22, section 3): a PPO or SAC model whose action head is zeroed
outputs 0 for every observation, so that with the log-level map centred at a tuned passive level
the untrained policy is that passive, action for action; ``agents/hyperparams/ppo_zero.yml``
starts the bearing-friction task there."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

import fpb_env  # noqa: F401
from agents import rl
from agents.action_maps import LogLevelAction
from agents.passive import ConstantFriction
from fpb_env.benchmark.policy_maps import log_level

ENV = "fpb_env/FPBBridgeFriction-v1"
HP = {"policy": "MlpPolicy", "n_steps": 64, "batch_size": 64, "zero_action_head": True,
      "policy_kwargs": "dict(log_std_init=-4, net_arch=dict(pi=[16], vf=[16]))"}  # fmt: skip


@pytest.mark.parametrize("algo, extra", [("ppo", {}), ("sac", {"learning_starts": 10, "buffer_size": 100})])
def test_zeroed_head_outputs_zero(algo, extra):
    venv = DummyVecEnv([lambda: gym.make(ENV)])
    hp = {k: v for k, v in HP.items() if algo == "ppo" or k not in ("n_steps",)}
    if algo == "sac":
        hp["policy_kwargs"] = "dict(net_arch=[16])"
    model = rl.make_model(algo, venv, {**hp, **extra}, seed=0)
    obs = np.random.default_rng(0).normal(size=(32, *venv.observation_space.shape)).astype(np.float32) * 3
    act, _ = model.predict(obs, deterministic=True)
    assert np.array_equal(act, np.zeros_like(act))
    plain = rl.make_model(algo, venv, {**{k: v for k, v in hp.items() if k != "zero_action_head"}, **extra}, seed=0)
    assert not np.array_equal(plain.predict(obs, deterministic=True)[0], act)  # the zeroing is what does it


def test_untrained_policy_is_the_passive_action_for_action():
    env = gym.make(ENV)
    venv = DummyVecEnv([lambda: LogLevelAction(gym.make(ENV), center=0.4, decades=0.5)])
    model = rl.make_model("ppo", venv, HP, seed=1)
    passive = ConstantFriction(env, level=0.4)
    obs, _ = env.reset(seed=3)
    for _ in range(50):
        a_rl = log_level(model.predict(obs, deterministic=True)[0], 0.4, 0.5)
        a_p, _ = passive.predict(obs)
        assert np.array_equal(a_rl, a_p)  # the same float32 action, so the same episode bit for bit
        obs, _, term, trunc, _ = env.step(a_p)
        if term or trunc:
            break


def test_saved_untrained_policy_scores_the_passive_on_held_out_records(tmp_path):
    """The measurement of issue 22: an untrained zero-head policy, saved as a run of ``fpb-env
    train`` (VecNormalize statistics, the log-level map), scores the passive to 1e-9 on records
    through the held-out table (here a few short synthetic ones)."""
    import json

    from stable_baselines3.common.vec_env import VecNormalize
    from test_benchmark_reward import synthetic_records

    from agents.learn.heldout_rl import heldout_policies
    from fpb_env.benchmark.policy import load_policy
    from fpb_env.benchmark.reference_bridges import references
    from fpb_env.benchmark.tasks import TASKS

    wrapper = [{"agents.action_maps.LogLevelAction": {"center": 0.4, "decades": 0.5}}]
    venv = VecNormalize(DummyVecEnv([lambda: LogLevelAction(gym.make(ENV), center=0.4, decades=0.5)]),
                        norm_reward=False)  # fmt: skip
    model = rl.make_model("ppo", venv, HP, seed=2)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    (tmp_path / "config.json").write_text(json.dumps({"algo": "ppo", "env": ENV, "hyperparams": {
        "normalize": "dict(norm_obs=True, norm_reward=False)", "env_wrapper": wrapper}}))
    recs = synthetic_records(2, duration=3.0)
    refs = references(recs, conventional=False)
    res = heldout_policies(TASKS[ENV], recs, refs, 0.4, {"seed0": load_policy(tmp_path / "model.zip")},
                           n_boot=20, log=lambda s: None)  # fmt: skip
    pr = res["per_record"]
    assert max(abs(pr["seed0"][n] - pr["passive"][n]) for n in pr["passive"]) <= 1e-9


@pytest.mark.parametrize("argv, match", [
    (["evaluate-rl", "--task", ENV, "--policies", "/nonexistent.zip", "--passive", "0.4"], "no such file"),
    (["evaluate-rl", "--task", ENV, "--policies", "x", "--passive", "1.5"], "--passive must be"),
    (["evaluate-rl", "--task", "fpb_env/FPBBridge2D-v0", "--policies", "x", "--passive", "0.4"], "1-D friction"),
])
def test_evaluate_rl_refuses_before_any_work(argv, match, capsys):
    from agents.learn.cli import main as learn_main

    assert learn_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]
