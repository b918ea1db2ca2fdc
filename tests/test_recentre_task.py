"""The re-centring task (``fpb_env/FPBBridgeRecentre-v0``, ``fpb_env.benchmark.tasks``): its float64
return is minus its criterion; its dynamics are FPBBridgeFriction-v1's; the batched measures give
the same residual; registering it changed no existing id; the task registry's errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_benchmark_reward import synthetic_records

import fpb_env  # noqa: F401
from fpb_env.analysis.metrics import response_measures
from fpb_env.benchmark import EVAL_KWARGS, references, run_batch
from fpb_env.benchmark.passive import ConstantFriction
from fpb_env.benchmark.tasks import RECENTRE_ENV, RESIDUAL_KEY, RESIDUAL_LIMIT, TASKS, recentre_score, task
from fpb_env.envs.bridge_env import FPBBridgeEnv
from fpb_env.envs.recentre import FPBBridgeRecentreEnv
from fpb_env.registration import ENV_KWARGS, V1_ENV_KWARGS


def _rollout(env, gm, actions):
    obs, _ = env.reset(seed=0, options={"ground_motion": gm})
    obs_l, rew, done, k, info = [obs], [], False, 0, {}
    while not done:
        obs, r, te, tr, info = env.step(actions[k % len(actions)])
        obs_l.append(obs)
        rew.append(r)
        done, k = te or tr, k + 1
    return np.array(obs_l), np.array(rew), te, tr, info


def test_return_is_minus_the_task_score():
    recs = synthetic_records(3, 6.0)
    env = gym.make(RECENTRE_ENV, ground_motions=recs, pga_range_g=None, **EVAL_KWARGS)
    refs = references(recs, env_kwargs=EVAL_KWARGS, conventional=False)
    rng = np.random.default_rng(1)
    gaps, residuals = [], []
    for gm in recs:
        _, rew, te, tr, info = _rollout(env, gm, rng.uniform(-1, 1, (40, 1)).astype(np.float32))
        assert te and not tr
        res = env.unwrapped.episode_result()
        row = response_measures(res, energy=False)
        d_r = float(np.abs(res.residual_bearing_displacement).max())
        assert info[RESIDUAL_KEY] == pytest.approx(d_r, rel=1e-12, abs=1e-15)
        row[RESIDUAL_KEY] = d_r
        gaps.append(abs(float(np.sum(rew, dtype=np.float64)) + recentre_score(row, refs[gm.name])))
        residuals.append(d_r)
    assert max(gaps) < 1e-9
    assert min(residuals) > 0.0  # the term is present, so the identity tests it


def test_dynamics_are_friction_v1s_and_only_the_last_reward_differs():
    gm = synthetic_records(1, 5.0)[0]
    kw = {"ground_motions": [gm], "pga_range_g": None, **EVAL_KWARGS}
    acts = np.random.default_rng(2).uniform(-1, 1, (30, 1)).astype(np.float32)
    o1, r1, *_ = _rollout(gym.make("fpb_env/FPBBridgeFriction-v1", **kw), gm, acts)
    o2, r2, _, _, info = _rollout(gym.make(RECENTRE_ENV, **kw), gm, acts)
    assert np.array_equal(o1, o2)
    assert np.array_equal(r1[:-1], r2[:-1])
    assert r2[-1] == pytest.approx(r1[-1] - info[RESIDUAL_KEY] / (3 * RESIDUAL_LIMIT), abs=1e-15)


def test_batched_residual_equals_the_single_env():
    recs = synthetic_records(2, 5.0)
    eps = run_batch(ConstantFriction, recs, env_id=RECENTRE_ENV, params={"level": 0.7})
    env = gym.make(RECENTRE_ENV, ground_motions=recs, pga_range_g=None, **EVAL_KWARGS)
    a = np.array([2 * 0.7 - 1], dtype=np.float32)
    for gm, ep in zip(recs, eps, strict=True):
        *_, info = _rollout(env, gm, [a])
        assert ep.measures[RESIDUAL_KEY] == pytest.approx(info[RESIDUAL_KEY], rel=1e-9, abs=1e-12)


def test_existing_ids_unchanged():
    # the same registrations as before the task ids, and a rollout of each equals the class built
    # directly with those kwargs
    for table in (ENV_KWARGS, V1_ENV_KWARGS):
        for env_id, kwargs in table.items():
            spec = gym.spec(env_id)
            assert spec.entry_point == "fpb_env.envs.bridge_env:FPBBridgeEnv"
            assert spec.vector_entry_point == "fpb_env.envs.vector_env:FPBBridgeVectorEnv"
            assert dict(spec.kwargs) == kwargs
    gm = synthetic_records(1, 3.0)[0]
    kw = {"ground_motions": [gm], "pga_range_g": None, "tail_duration": 1.0}
    for env_id, kwargs in V1_ENV_KWARGS.items():
        env = gym.make(env_id, **kw)
        acts = np.random.default_rng(3).uniform(-1, 1, (20, env.unwrapped.n_act)).astype(np.float32)
        o1, r1, *_ = _rollout(env, gm, acts)
        o2, r2, *_ = _rollout(FPBBridgeEnv(**kwargs, **kw), gm, acts)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    assert gym.spec(RECENTRE_ENV).vector_entry_point is None  # make_vec steps copies of the task's env


def test_recentre_env_refuses_another_reward():
    with pytest.raises(ValueError, match="reward='benchmark'.*'dense'"):
        FPBBridgeRecentreEnv(control="friction")


def test_task_registry():
    assert {"fpb_env/FPBBridge-v1", "fpb_env/FPBBridgeFriction-v1", RECENTRE_ENV} <= set(TASKS)  # and later tasks
    for env_id, tk in TASKS.items():
        assert tk.env_id == env_id and gym.spec(env_id) is not None
        assert not set(tk.train) & set(tk.test)
    with pytest.raises(ValueError, match="task must be one of .*'nope'"):
        task("nope")
    assert RESIDUAL_LIMIT == pytest.approx(0.0291, abs=1e-4)


def test_gymnasium_env_checker_passes():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(RECENTRE_ENV, synthetic_duration=2.0, tail_duration=0.5)
    check_env(env.unwrapped, skip_render_check=True)
