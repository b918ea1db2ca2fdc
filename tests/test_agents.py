"""The classical controllers: SB3 predict protocol, evaluate_policy, and physics sanity checks.

Short synthetic records keep this fast; the El Centro check uses the record shipped with the package.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fpb_env  # noqa: F401
from agents import (
    ClippedOptimal,
    ConstantFriction,
    ConstantLevel,
    DisplacementTrigger,
    FrictionBangBang,
    LyapunovBangBang,
    ModulatedFriction,
    friction_high,
    friction_low,
    hinged,
    isolated,
)  # fmt: skip
from agents.evaluation import DEVICE_ENV, FRICTION_ENV, make_env, references, run_records, tune
from fpb_env.analysis.metrics import response_measures
from fpb_env.motion.ground_motion import GroundMotion
from fpb_env.motion.synthetic import kanai_tajimi

DEVICE = [
    (isolated, {}), (hinged, {}), (ConstantLevel, {"level": 0.1}),
    (LyapunovBangBang, {"high": 0.2}), (ClippedOptimal, {"r": 3.0}),
    (ClippedOptimal, {"r": 3.0, "mode": "on-off", "level_max": 0.2}),
    (ModulatedFriction, {"gain": 1.0}), (DisplacementTrigger, {"d_on": 0.02}),
]  # fmt: skip
FRICTION = [(friction_low, {}), (friction_high, {}), (FrictionBangBang, {})]
ALL = [(f, p, DEVICE_ENV) for f, p in DEVICE] + [(f, p, FRICTION_ENV) for f, p in FRICTION]
IDS = [f"{f.__name__}{p}" for f, p, _ in ALL]


def motion(seed: int = 3, duration: float = 6.0, pga_g: float = 0.5) -> GroundMotion:
    return kanai_tajimi(np.random.default_rng(seed), pga_g, duration, 0.01, name=f"kt{seed}")


@pytest.fixture(scope="module")
def gm() -> GroundMotion:
    return motion()


def _env(env_id, gm, **kw):
    return make_env([gm], env_id, {"tail_duration": 1.0, **kw})


@pytest.mark.parametrize(("factory", "params", "env_id"), ALL, ids=IDS)
def test_predict_single_and_batched(factory, params, env_id, gm):
    env = _env(env_id, gm)
    ctrl = factory(env, **params)
    obs, _ = env.reset(options={"ground_motion": gm, "pga_g": None})
    for _ in range(20):
        a, state = ctrl.predict(obs)
        assert state is None and a.shape == env.action_space.shape and a.dtype == np.float32
        assert env.action_space.contains(a)
        obs, *_ = env.step(a)
    batch = np.stack([obs, obs, 0.5 * obs])
    a, state = ctrl.predict(batch, episode_start=np.array([True, False, False]))
    assert state is None and a.shape == (3, *env.action_space.shape)
    assert np.all(np.abs(a) <= 1.0)
    # the same observation gives the same action in a fresh batch row
    ctrl.reset()
    a1, _ = ctrl.predict(obs)
    ctrl.reset()
    a2, _ = ctrl.predict(np.stack([obs, obs]))
    np.testing.assert_array_equal(a2[0], a1)
    env.close()


@pytest.mark.parametrize(("factory", "params", "env_id"), ALL, ids=IDS)
def test_evaluate_policy_runs(factory, params, env_id, gm):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    kw = {"ground_motions": [gm], "pga_range_g": None, "tail_duration": 0.5}
    venv = make_vec_env(env_id, n_envs=2, seed=0, env_kwargs=kw)
    ctrl = factory(venv.envs[0], **params)
    mean, std = evaluate_policy(ctrl, venv, n_eval_episodes=2, warn=False)
    assert math.isfinite(mean) and math.isfinite(std)
    venv.close()


def test_decoding_is_by_name(gm):
    """A controller built from permuted labels gives the same action on permuted observations."""
    env = _env(DEVICE_ENV, gm)
    u = env.unwrapped
    perm = np.random.default_rng(0).permutation(len(u.observation_labels))
    labels = [u.observation_labels[i] for i in perm]
    kw = {"observation_scales": u.observation_scales, "control": "abutment", "n_act": 1}
    for factory, params in [(ClippedOptimal, {"r": 3.0, "model": u.model}),
                            (LyapunovBangBang, {"high": 0.3})]:  # fmt: skip
        a = factory(env, **params)
        b = factory(observation_labels=labels, **kw, **params)
        obs, _ = env.reset(options={"ground_motion": gm, "pga_g": None})
        for _ in range(60):
            act, _ = a.predict(obs)
            np.testing.assert_allclose(b.predict(obs[perm])[0], act, rtol=1e-6, atol=1e-7)
            obs, *_ = env.step(act)
    env.close()


def test_layouts_and_refusals(gm):
    both = _env("fpb_env/FPBBridgeCombined-v0", gm, per_bearing=True)
    obs, _ = both.reset(options={"ground_motion": gm, "pga_g": None})
    a, _ = ConstantLevel(both, 0.25).predict(obs)
    # the device channel is driven; the bearings keep the episode's initial action
    assert a[0] == pytest.approx(-0.5) and np.allclose(a[1:], obs[-both.unwrapped.n_act + 1:])
    a, _ = FrictionBangBang(both).predict(obs)
    assert a.shape == (3,)
    with pytest.raises(ValueError, match="channel"):
        ConstantLevel(_env(FRICTION_ENV, gm), 0.5)
    with pytest.raises(ValueError, match="level"):
        ConstantLevel(_env(DEVICE_ENV, gm), 1.5)
    with pytest.raises(ValueError, match="needs observation"):
        LyapunovBangBang(_env(DEVICE_ENV, gm, observation="sensors"))


def test_episode_start_resets_state(gm):
    env = _env(DEVICE_ENV, gm)
    ctrl = ModulatedFriction(env, gain=2.0)
    obs, _ = env.reset(options={"ground_motion": gm, "pga_g": None})
    for _ in range(200):
        a, _ = ctrl.predict(obs)
        obs, *_ = env.step(a)
    assert ctrl._state["peak_prev"][0] > 0.0
    ctrl.predict(np.stack([obs, obs]))  # batch size change: fresh state
    assert np.all(ctrl._state["peak_prev"] == 0.0)
    ctrl._state["peak_prev"][:] = 1.0
    ctrl.predict(np.stack([obs, obs]), episode_start=np.array([False, True]))
    assert ctrl._state["peak_prev"][0] == 1.0 and ctrl._state["peak_prev"][1] == 0.0
    env.close()


def test_high_friction_reduces_deck_displacement():
    g = motion(seed=11, duration=10.0, pga_g=0.6)
    lo, hi = (run_records(ConstantFriction, [g], env_id=FRICTION_ENV, params={"level": lv})[0]
              for lv in (0.0, 1.0))  # fmt: skip
    db = [np.abs(e.result.deck_displacement).max() for e in (lo, hi)]
    assert db[1] < 0.8 * db[0]


def test_hinged_abutment_force_is_the_largest():
    g = motion(seed=12, duration=10.0, pga_g=0.6)
    force = {}
    for f, p in DEVICE:
        ep = run_records(f, [g], env_kwargs={"tail_duration": 2.0}, params=p)[0]
        force[f"{f.__name__}{p}"] = response_measures(ep.result, energy=False)["J9"]
    top = max(force, key=force.get)
    assert top.startswith("hinged"), force
    assert force["isolated{}"] == 0.0


def test_isolated_pier_shear_far_below_conventional_on_el_centro():
    from fpb_env.analysis.paper import paper_records

    gm = paper_records()["el_centro"].truncated(12.0)
    ref = references([gm], env_kwargs={"tail_duration": 1.0})[gm.name]
    assert ref["isolated"]["J1"] < 0.2 * ref["conventional"]["J1"]
    assert ref["hinged"]["J9"] > 0.3  # the hinged deck end carries a large abutment force


def test_tune_picks_the_best_grid_point(gm):
    res = tune(ConstantLevel, {"level": [0.0, 0.1, 1.0]}, {"tail_duration": 1.0}, [gm])
    scores = dict((p["level"], s) for p, s in res.table)
    assert res.best["level"] == min(scores, key=scores.get)
    assert scores[0.0] == pytest.approx(2.0 / 3.0)  # the isolated bridge: (1 + 1 + 0) / 3
