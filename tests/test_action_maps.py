"""Agent-side action maps (agents.action_maps): the log-level map, its wrappers and load_policy."""

import gymnasium as gym
import numpy as np
import pytest

import fpb_env  # noqa: F401
from agents.action_maps import LogLevelAction, action_map_of, log_level

SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.5}


def test_log_level_closed_form():
    a = np.array([-1.0, -0.5, 0.0, 0.5, 1.0, 3.0])
    s = (log_level(a, 0.1, 1.0) + 1.0) / 2.0
    np.testing.assert_allclose(s, [0.01, 0.1 / 10**0.5, 0.1, 0.1 * 10**0.5, 1.0, 1.0], rtol=1e-6)
    assert log_level(np.zeros(3), 0.2, 2.0).dtype == np.float32


@pytest.mark.parametrize("bad", [{"center": 0.0}, {"center": 1.5}, {"decades": -1.0},
                                 {"center": float("nan")}, {"decades": True}])
def test_bad_parameters_named(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        LogLevelAction(gym.make("fpb_env/FPBBridge-v1", **SHORT), **bad)


def test_wrapper_and_vec_wrapper_send_the_same_env_action():
    from fpb_env.envs.sb3_vec import make_sb3_vec_env

    env = LogLevelAction(gym.make("fpb_env/FPBBridge-v1", **SHORT), center=0.1, decades=1.0)
    k = env.unwrapped.observation_labels.index("prev_action0")
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.0], dtype=np.float32))
    assert obs[k] == pytest.approx(-0.8)  # level 0.1 -> a_env = 2 s - 1
    venv = LogLevelAction.vec(make_sb3_vec_env("fpb_env/FPBBridge-v1", 2, seed=0, **SHORT), 0.1, 1.0)
    venv.reset()
    obs, *_ = venv.step(np.array([[0.0], [1.0]], dtype=np.float32))
    np.testing.assert_allclose(obs[:, k], [-0.8, 1.0], rtol=1e-6)


def test_action_map_of_a_run_config():
    f = action_map_of([("agents.rl.MixedGroundMotions", {}),
                       ("agents.action_maps.LogLevelAction", {"center": 0.2, "decades": 0.5})])
    np.testing.assert_allclose(f(np.array([[0.0], [1.0]])), [[-0.6], [2 * 0.2 * 10**0.5 - 1]], rtol=1e-6)
    assert action_map_of([("agents.rl.MixedGroundMotions", {})]) is None


def test_trained_run_with_the_map_predicts_env_actions(tmp_path):
    """A tiny native-vec PPO run with the map (``-params env_wrapper:...``): ``load_policy``
    applies it, so its actions are the env actions the policy's outputs map to."""
    import json

    pytest.importorskip("stable_baselines3")
    from agents import rl
    from agents.train import main

    run = tmp_path / "run"
    wrapper = json.dumps([{"agents.action_maps.LogLevelAction": {"center": 0.1, "decades": 1.0}}])
    argv = ["--algo", "ppo", "--env", "fpb_env/FPBBridge-v1", "--verbose", "0", "--n-envs", "2",
            "--eval-freq", "0", "--env-kwargs", "synthetic_duration:2.0", "tail_duration:0.5",
            "ground_motions:synthetic", "-params", "n_steps:32", "batch_size:32", "n_epochs:1",
            "policy_kwargs:dict(net_arch=[16])", f"env_wrapper:{wrapper}", "-n", "64",
            "--run-dir", str(run)]  # fmt: skip
    assert main(argv) == 0
    assert json.loads((run / "config.json").read_text())["vec_env"] == "native"
    policy = rl.load_policy(run)
    obs = gym.make("fpb_env/FPBBridge-v1", **SHORT).reset(seed=0)[0]
    raw, _ = policy.model.predict(policy.normalize(obs), deterministic=True)
    act, _ = policy.predict(obs)
    np.testing.assert_allclose(act, log_level(raw, 0.1, 1.0), rtol=1e-6)
    assert -1.0 <= float(act[0]) <= 1.0
