"""``agents.rl.load_policy`` on both run layouts (ours and rl-baselines3-zoo's, the latter built
by hand here; ``test_zoo.py`` runs the zoo itself): the statistics it picks, its refusal of a
normalised run without them, and the frame stacking of ``RLPolicy.predict``."""

from __future__ import annotations

import pickle
import shutil
from collections import OrderedDict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")
torch.set_num_threads(1)
yaml = pytest.importorskip("yaml")

from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize  # noqa: E402

from agents import rl  # noqa: E402
from agents.train import main  # noqa: E402

V1 = "fpb_env/FPBBridge-v1"
SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.5, "ground_motions": "synthetic"}
ZOO_ENV = "fpb_env-FPBBridge-v1"


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    """A tiny frame-stacked (2), normalised PPO run with a checkpoint at 32 steps."""
    out = tmp_path_factory.mktemp("runs") / "fs2"
    argv = ["--algo", "ppo", "--env", V1, "-n", "64", "--run-dir", str(out), "--verbose", "0",
            "--n-envs", "2", "--eval-freq", "0", "--save-freq", "32",
            "--env-kwargs", "synthetic_duration:2.0", "tail_duration:0.5", "ground_motions:synthetic",
            "-params", "n_steps:32", "batch_size:32", "n_epochs:1", "frame_stack:2",
            "policy_kwargs:dict(net_arch=[16])"]  # fmt: skip
    assert main(argv) == 0
    return out


def test_our_layout_and_its_checkpoints(run):
    policy = rl.load_policy(run)
    assert policy.frame_stack == 2 and policy.vecnormalize is not None and "frame_stack=2" in repr(policy)
    n_obs = gym.make(V1, **SHORT).observation_space.shape[0]
    assert policy.observation_space.shape == (n_obs,) and policy.model.observation_space.shape == (2 * n_obs,)
    ck = rl.load_policy(run / "checkpoints" / "rl_model_32_steps.zip")
    with open(run / "checkpoints" / "rl_model_vecnormalize_32_steps.pkl", "rb") as fh:
        stats = pickle.load(fh)
    np.testing.assert_array_equal(ck.vecnormalize.obs_rms.mean, stats.obs_rms.mean)
    assert not np.array_equal(stats.obs_rms.mean, policy.vecnormalize.obs_rms.mean)  # its own step's
    assert ck.frame_stack == 2  # read from the run's config.json two folders up


def test_missing_statistics_are_refused_by_path(run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(run, copy)
    (copy / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match="statistics are missing.*vecnormalize.pkl"):
        rl.load_policy(copy)
    (copy / "checkpoints" / "rl_model_vecnormalize_32_steps.pkl").unlink()
    with pytest.raises(ValueError, match="rl_model_32_steps.zip.*rl_model_vecnormalize_32_steps.pkl"):
        rl.load_policy(copy / "checkpoints" / "rl_model_32_steps.zip")
    with pytest.raises(FileNotFoundError, match="no VecNormalize statistics at"):
        rl.load_policy(copy, vecnormalize=copy / "nothing.pkl")
    with pytest.raises(ValueError, match="do not fit the model"):
        rl.load_policy(run, frame_stack=1)  # statistics of one frame, a model of two


def test_predict_stacks_frames_as_vecframestack(run):
    policy = rl.load_policy(run)
    n = 3
    venv = DummyVecEnv([lambda: gym.make(V1, **SHORT) for _ in range(n)])
    venv.seed(7)
    norm = VecNormalize.load(str(run / "vecnormalize.pkl"), venv)
    norm.training, norm.norm_reward = False, False
    stacked_env = VecFrameStack(norm, 2)
    stacked = stacked_env.reset()
    starts = np.ones(n, dtype=bool)
    rng = np.random.default_rng(0)
    n_resets = 0
    for _ in range(300):  # 125-step episodes: every sub-env restarts twice
        raw = norm.get_original_obs()
        action, _ = policy.predict(raw, episode_start=starts)
        expected, _ = policy.model.predict(stacked, deterministic=True)
        if policy.action_map is not None:  # the run's agent-side action map (ppo_fs.yml's v1)
            expected = policy.action_map(expected)
        np.testing.assert_allclose(action, expected, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(policy._frames, stacked, rtol=1e-5, atol=1e-6)
        stacked, _, starts, _ = stacked_env.step(rng.uniform(-1, 1, (n, 1)).astype(np.float32))
        n_resets += int(starts.sum())
    assert n_resets >= n


def test_single_observations_and_reset(run):
    policy = rl.load_policy(run)
    env = gym.make(V1, **SHORT)
    obs0, _ = env.reset(seed=0)
    obs1, *_ = env.step(np.zeros(1, np.float32))
    a0, _ = policy.predict(obs0)
    a1, _ = policy.predict(obs1)
    assert a0.shape == (1,) and env.action_space.contains(a1)
    fresh = rl.load_policy(run)
    b, _ = fresh.predict(np.stack([obs0, obs0]))
    b1, _ = fresh.predict(np.stack([obs1, obs1]))
    np.testing.assert_allclose(b1[0], a1, rtol=1e-6)  # batched and single stacks agree
    policy.reset()  # a new episode: the stack starts from zeros again
    np.testing.assert_allclose(policy.predict(obs0)[0], a0, rtol=1e-6)
    frames = policy._frames.reshape(2, -1)
    assert np.all(frames[0] == 0.0) and frames.shape[1] == obs0.size


def _zoo_layout(run: Path, root: Path, with_stats: bool = True) -> Path:
    """Our run rewritten as the zoo writes it: <log>/ppo/<env>_1/<env>.zip and <env>/*.yml."""
    zoo = root / "ppo" / f"{ZOO_ENV}_1"
    params = zoo / ZOO_ENV
    params.mkdir(parents=True)
    shutil.copy(run / "model.zip", zoo / f"{ZOO_ENV}.zip")
    shutil.copy(run / "checkpoints" / "rl_model_32_steps.zip", zoo / "rl_model_32_steps.zip")
    if with_stats:
        shutil.copy(run / "vecnormalize.pkl", params / "vecnormalize.pkl")
    cfg = OrderedDict([("frame_stack", 2), ("n_envs", 2), ("normalize", "dict(norm_obs=True, norm_reward=False)")])
    (params / "config.yml").write_text(yaml.dump(cfg))  # the zoo's own dump: OrderedDict tags
    (params / "args.yml").write_text(yaml.dump(OrderedDict([("algo", "ppo"), ("env", V1)])))
    return zoo


def test_zoo_layout(run, tmp_path):
    zoo = _zoo_layout(run, tmp_path)
    assert "OrderedDict" in (zoo / ZOO_ENV / "config.yml").read_text()
    policy = rl.load_policy(zoo)
    assert policy.path.endswith(f"{ZOO_ENV}.zip") and policy.frame_stack == 2
    ours = rl.load_policy(run)
    np.testing.assert_array_equal(policy.vecnormalize.obs_rms.mean, ours.vecnormalize.obs_rms.mean)
    with pytest.warns(UserWarning, match="no statistics with its checkpoints"):
        rl.load_policy(zoo / "rl_model_32_steps.zip")
    bare = _zoo_layout(run, tmp_path / "nostats", with_stats=False)
    with pytest.raises(ValueError, match=f"statistics are missing.*{ZOO_ENV}/vecnormalize.pkl"):
        rl.load_policy(bare)
