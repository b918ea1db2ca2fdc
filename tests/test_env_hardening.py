"""Hardening of the stepping path and the envs: each test failed on the base commit 99eacb8.

Warnings through gymnasium's logger, strict action shapes, strict booleans and named numeric
errors, the friction range against mu < 1, the JSON round trip of an env spec with a
``BridgeSpec``, resource guards before allocating, dt longer than the record, and a state that
leaves the floating-point range.
"""

from __future__ import annotations

import time
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec

import fpb_env  # noqa: F401  (registers the ids)
from fpb_env import GroundMotion, Stepper, paper_bridge, simulate
from fpb_env.envs import FPBBridgeEnv
from fpb_env.envs.vector_env import FPBBridgeVectorEnv
from fpb_env.sim.batch import BatchStepper

SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.0}


def test_time_step_warning_with_a_percent_sign_does_not_crash():
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        env = gym.make("fpb_env/FPBBridge-v0", dt=0.05, control_dt=0.1, **SHORT)
    assert any("% effective mass" in str(w.message) for w in rec)
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))


@pytest.mark.parametrize("action", [np.zeros(1, np.float32), 0.0, np.zeros(3), [0.0]])
def test_single_env_refuses_an_action_of_the_wrong_shape(action):
    env = FPBBridgeEnv(control="both", **SHORT)  # two channels
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(action)
    env.step(np.zeros(2, np.float32))  # its own shape is fine


def test_one_channel_env_takes_its_own_shape_only():
    env = FPBBridgeEnv(**SHORT)
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    env.step([0.5])
    env.step(0.5)  # a scalar is the one channel's value
    with pytest.raises(ValueError, match=r"shape \(1,\)"):
        env.step(np.zeros(2))


def test_vector_env_and_adapter_refuse_short_actions():
    venv = FPBBridgeVectorEnv(3, control="both", **SHORT)
    venv.reset(seed=0)
    for bad in (np.zeros((3, 1)), np.zeros(3), np.zeros((3, 3))):
        with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
            venv.step(bad)
    pytest.importorskip("stable_baselines3")
    from fpb_env.envs.sb3_vec import FPBBridgeSB3VecEnv

    sb3 = FPBBridgeSB3VecEnv(2, control="both", **SHORT)
    sb3.reset()
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        sb3.step(np.zeros((2, 1)))


@pytest.mark.parametrize("value", [1, "yes", "False", 1.0])
def test_booleans_must_be_bool(value):
    with pytest.raises(TypeError, match="per_bearing"):
        FPBBridgeEnv(control="friction", per_bearing=value)
    FPBBridgeEnv(control="friction", per_bearing=np.bool_(True), **SHORT)  # numpy's bool is fine


def test_sb3_step_info_must_be_bool():
    pytest.importorskip("stable_baselines3")
    from fpb_env.envs.sb3_vec import FPBBridgeSB3VecEnv

    with pytest.raises(TypeError, match="step_info"):
        FPBBridgeSB3VecEnv(1, step_info="no")


def test_numeric_errors_name_the_field(kobe):
    spec = paper_bridge("isolated")
    with pytest.raises(ValueError, match="capacity.*'a'"):
        simulate(spec, kobe, dt=0.01, capacity="a")
    with pytest.raises(ValueError, match="dt.*'a'"):
        Stepper(spec, "a")
    with pytest.raises(ValueError, match="max_block.*'a'"):
        Stepper(spec, 0.01, max_block="a")
    st = Stepper(spec, 0.01)
    with pytest.raises(ValueError, match="capacity.*'a'"):
        st.advance(np.zeros(3), "a")
    with pytest.raises(ValueError, match="duration.*'x'"):
        simulate(spec, kobe, dt=0.01, duration="x")


def test_friction_range_keeps_mu_below_one():
    with pytest.raises(ValueError, match="friction_multiplier_range.*mu_max"):
        FPBBridgeEnv(control="friction", friction_multiplier_range=(0.5, 40.0))
    with pytest.raises(ValueError, match="friction_multiplier_range"):
        FPBBridgeEnv(control="both", friction_multiplier_range=(0.5, 27.0))
    FPBBridgeEnv(control="friction", friction_multiplier_range=(0.5, 20.0), **SHORT)


def test_env_spec_with_a_bridge_spec_round_trips_through_json():
    spec = paper_bridge("device", ground_load="complete", abutment_stiffness_ratio=5.0)
    env = gym.make("fpb_env/FPBBridge-v0", bridge=spec, **SHORT)
    again = gym.make(EnvSpec.from_json(env.spec.to_json()))
    assert again.unwrapped.model.spec == spec
    o1, _ = env.reset(seed=3)
    o2, _ = again.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    a = np.full(1, 0.3, np.float32)
    np.testing.assert_array_equal(env.step(a)[0], again.step(a)[0])


def test_resource_guards_refuse_before_allocating(kobe, monkeypatch):
    spec = paper_bridge("isolated")
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="dt = 1e-09"):
        simulate(spec, kobe, dt=1e-9)
    assert time.perf_counter() - t0 < 5.0
    with pytest.raises(ValueError, match="Stepper.*dt = 0.001"):
        Stepper(spec, 1e-3, max_block=10**12)
    env = FPBBridgeEnv(synthetic_duration=60.0)
    venv = FPBBridgeVectorEnv(64, synthetic_duration=60.0)
    monkeypatch.setenv("FPB_ENV_MAX_BYTES", "1M")
    with pytest.raises(ValueError, match="FPB_ENV_MAX_BYTES"):
        env.reset(seed=0)
    with pytest.raises(ValueError, match="FPB_ENV_MAX_BYTES"):
        venv.reset(seed=0)
    bs = BatchStepper(spec, 0.01, 2)
    m = 2000
    with pytest.raises(ValueError, match="BatchStepper"):
        bs.advance(np.zeros((2, m)), np.ones((2, m, bs.model.n_friction)))


def test_dt_longer_than_the_record_is_refused():
    gm = GroundMotion(np.zeros(5), 0.01)  # 0.04 s
    with pytest.raises(ValueError, match="dt = 0.1 s is longer than the duration"):
        simulate(paper_bridge("isolated"), gm, dt=0.1)


@pytest.mark.parametrize("level", [1e300 * 9.81, 1e308])
def test_a_state_that_is_not_finite_stops_the_run(level):
    gm = GroundMotion(np.full(1000, level), 0.01, name="huge")
    spec = paper_bridge("device", ground_load="complete")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning either: an error
        with pytest.raises(ValueError, match=r"not finite at step \d+ \(t = "):
            simulate(spec, gm, dt=0.01)
        env = FPBBridgeEnv(ground_motions=gm, pga_range_g=None, tail_duration=0.0)
        env.reset(seed=0)
        with pytest.raises(ValueError, match="not finite"):
            for _ in range(500):
                env.step(np.zeros(1, np.float32))
        venv = FPBBridgeVectorEnv(2, ground_motions=gm, pga_range_g=None, tail_duration=0.0)
        venv.reset(seed=0)
        with pytest.raises(ValueError, match=r"not finite at control step \d+ \(t = "):
            for _ in range(500):
                venv.step(np.zeros((2, 1)))
        with pytest.raises(RuntimeError, match="reset"):
            venv.step(np.zeros((2, 1)))
        bs = BatchStepper(spec, 0.01, 2)
        with pytest.raises(ValueError, match=r"not finite at step \d+"):
            bs.advance(np.full((2, 100), level), np.ones((2, 100, bs.model.n_friction)))


def test_steppers_take_other_dtypes_and_layouts_through_the_checked_path(kobe):
    # the entry points take exactly C-contiguous float64: anything else is converted first
    spec = paper_bridge("isolated")
    n = 200
    ag = np.ascontiguousarray(kobe.sample(np.arange(1, n + 1) * 0.01))
    runs = []
    for a, c in ((ag, np.ones((n, 2))), (ag.astype(np.float32), np.ones((n, 2), np.float32)),
                 (np.repeat(ag, 2)[::2], np.ones((n, 4))[:, ::2]), (list(ag), 1.0)):  # fmt: skip
        st = Stepper(spec, 0.01, max_block=n)
        st.advance(a, c)
        runs.append(st.Z[:n].copy())
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(runs[2], runs[0])
    np.testing.assert_array_equal(runs[3], runs[0])
    with pytest.raises(ValueError, match="ag must be a 1-D"):
        Stepper(spec, 0.01).advance(np.zeros((2, 2)), np.ones((2, 2)))
    bs = BatchStepper(spec, 0.01, 2)
    bs.advance(np.tile(ag[:8], (2, 1)).astype(np.float32), np.ones((2, 8, 2), np.float32))
    assert np.isfinite(bs.z).all()
