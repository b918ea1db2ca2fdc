"""FPBBridgeEnv physics: one stepping core with simulate(), the level-0/1 limits, observation,
reward and actuator semantics, termination.

Short strong synthetic records (5 s Clough-Penzien at 0.6 g, 1 s tail).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fpb_env
from fpb_env import GroundMotion, paper_bridge, simulate
from fpb_env.envs import FPBBridgeEnv
from fpb_env.envs.bridge_env import PIER_DISP_SCALE, SLIDING_SCALE
from fpb_env.motion.synthetic import kanai_tajimi

CHECK = ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "S1", "S2")


@pytest.fixture(scope="module")
def strong() -> GroundMotion:
    return kanai_tajimi(np.random.default_rng(7), 0.6, 5.0, 0.01, name="strong")


def run_constant(env: FPBBridgeEnv, gm: GroundMotion, action) -> tuple[list, dict]:
    env.reset(seed=0, options={"ground_motion": gm, "pga_g": None})
    a = np.broadcast_to(np.asarray(action, dtype=np.float32), env.action_space.shape).copy()
    steps = []
    while True:
        step = env.step(a)
        steps.append(step)
        if step[2] or step[3]:
            return steps, step[4]


def multipliers(env: FPBBridgeEnv, action) -> np.ndarray:
    """The constant capacity multipliers of a constant action (no lag, no rate limit)."""
    a = np.broadcast_to(np.asarray(action, dtype=np.float32).astype(float), (env.n_act,))
    amap = env.core.action_map
    level = np.where(amap.ctrl >= 0, 0.5 * (a[np.maximum(amap.ctrl, 0)] + 1.0), 0.0)
    return np.where(amap.ctrl >= 0, amap.lo + level * (amap.hi - amap.lo), amap.lo)


CONSTANT = [
    ("abutment", False, 1.0), ("abutment", False, -1.0), ("abutment", False, 0.0),
    ("friction", False, 1.0), ("friction", False, -1.0), ("friction", True, [0.5, -0.5]),
    ("both", True, [0.0, 1.0, -1.0]),
]  # fmt: skip


@pytest.mark.parametrize(("control", "per_bearing", "action"), CONSTANT)
def test_constant_action_matches_simulate(strong, control, per_bearing, action):
    env = FPBBridgeEnv(control=control, per_bearing=per_bearing, tail_duration=1.0)
    steps, info = run_constant(env, strong, action)
    res = env.episode_result()
    cap = multipliers(env, action)
    duration = env._n_ctrl * env.control_dt
    ref = simulate(env.model.spec, strong, dt=env.sim_dt, capacity=cap, duration=duration)
    assert res.time.shape == ref.time.shape and res.time[-1] >= strong.duration + 1.0 - 1e-9
    for name in ("time", "ground_acceleration", "displacement", "velocity", "friction_force",
                 "status", "sliding_velocity", "capacity_multiplier",
                 "solver_iterations"):  # fmt: skip
        a, b = getattr(res, name), getattr(ref, name)
        scale = max(float(np.max(np.abs(b))), 1e-300)
        assert np.max(np.abs(a - b)) <= 1e-12 * scale, name
    assert info["peaks"] == pytest.approx(ref.peaks(), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("ground_load", ["complete", "free"])
def test_level_zero_is_the_isolated_bridge(strong, ground_load):
    env = FPBBridgeEnv(bridge={"ground_load": ground_load}, tail_duration=1.0)
    _, info = run_constant(env, strong, -1.0)
    duration = env._n_ctrl * env.control_dt
    iso = simulate(paper_bridge("isolated", ground_load=ground_load), strong, dt=env.sim_dt,
                   duration=duration).peaks()  # fmt: skip
    for k in CHECK:
        assert info["peaks"][k] == pytest.approx(iso[k], rel=1e-12, abs=1e-12), k
    assert info["peaks"]["FD"] == 0.0


def test_level_one_is_the_hinged_bridge(strong):
    env = FPBBridgeEnv(tail_duration=1.0)  # ground_load="complete" by default
    steps, info = run_constant(env, strong, 1.0)
    duration = env._n_ctrl * env.control_dt
    hinged = simulate(paper_bridge("hinged", ground_load="complete"), strong, dt=env.sim_dt,
                      duration=duration).peaks()  # fmt: skip
    for k in (*CHECK[:8], "AR"):
        assert info["peaks"][k] == pytest.approx(hinged[k], rel=0.01), k
    # the device holds: its force is the hinged reaction (plus the end node's inertia)
    assert info["peaks"]["FD"] == pytest.approx(hinged["AR"], rel=0.2)


def test_info_raw_values_agree_with_the_episode_peaks(strong):
    env = FPBBridgeEnv(control="both", tail_duration=1.0)
    rng = np.random.default_rng(0)
    env.reset(seed=0, options={"ground_motion": strong, "pga_g": 0.5})
    infos, rewards = [], []
    while True:
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        infos.append(info)
        rewards.append(r)
        if term or trunc:
            break
    pk = info["peaks"]
    assert max(i["pier_shear_kN"] for i in infos) == pytest.approx(
        max(pk["VP1"], pk["VP2"]), rel=1e-12
    )
    assert max(i["deck_disp_cm"] for i in infos) == pytest.approx(
        max(pk["DB1"], pk["DB2"]), rel=1e-12
    )
    assert max(i["device_force_kN"] for i in infos) == pytest.approx(pk["FD"], rel=1e-12)
    assert max(i["abutment_force_kN"] for i in infos) == pytest.approx(pk["AR"], rel=1e-12)
    assert max(i["max_sliding_cm"] for i in infos) == pytest.approx(
        max(pk["S1"], pk["S2"]), rel=1e-12
    )
    # reward = the weighted normalised terms (defaults 1, 1, 1, 0.1; W = 7700 kN)
    i = infos[len(infos) // 2]
    assert i["reward_shear"] == pytest.approx(-i["pier_shear_kN"] / 770.0, rel=1e-12)
    assert i["reward_disp"] == pytest.approx(-i["deck_disp_cm"] / 20.0, rel=1e-12)
    assert i["reward_force"] == pytest.approx(-i["device_force_kN"] / 7700.0, rel=1e-12)
    for i, r in zip(infos, rewards, strict=True):
        terms = i["reward_shear"] + i["reward_disp"] + i["reward_force"] + i["reward_action"]
        assert r == pytest.approx(terms + i["reward_termination"], abs=1e-12)


def test_reward_weights_and_scales_are_used(strong):
    base = FPBBridgeEnv(tail_duration=1.0)
    custom = FPBBridgeEnv(tail_duration=1.0, weight_shear=2.0, weight_disp=0.0, weight_force=0.5,
                          weight_action=0.0, shear_scale=1.0e6, force_scale=2.0e6)  # fmt: skip
    _, ib = run_constant(base, strong, 0.3)
    _, ic = run_constant(custom, strong, 0.3)
    assert ic["reward_disp"] == 0.0 and ic["reward_action"] == 0.0
    assert ic["reward_shear"] == pytest.approx(-2.0 * ic["pier_shear_kN"] / 1000.0, rel=1e-12)
    assert ic["reward_force"] == pytest.approx(-0.5 * ic["device_force_kN"] / 2000.0, rel=1e-12)
    assert ib["pier_shear_kN"] == ic["pier_shear_kN"]


def test_observation_layout_and_scales(strong):
    env = FPBBridgeEnv(control="both", tail_duration=1.0)
    obs0, _ = env.reset(seed=0, options={"ground_motion": strong, "pga_g": None})
    assert obs0.shape == (20,)
    np.testing.assert_array_equal(obs0[[3, 7]], [1.0, 1.0])  # all stuck at rest
    for _ in range(120):
        obs, *_ = env.step(np.array([-0.6, 0.2], dtype=np.float32))
    res = env.episode_result()
    k = -1
    for b in range(2):
        u = res.bearing_sliding[k, b]
        assert obs[4 * b] == pytest.approx(u / SLIDING_SCALE, rel=1e-5, abs=1e-7)
        assert obs[4 * b + 1] == pytest.approx(res.sliding_velocity[k, b], rel=1e-5, abs=1e-7)
        ratio = res.friction_force[k, b] / res.friction_capacity[k, b]
        assert obs[4 * b + 2] == pytest.approx(ratio, rel=1e-5, abs=1e-7)
        assert obs[4 * b + 3] == float(res.status[k, b] == 0)
    for i in range(2):
        assert obs[8 + 3 * i] == pytest.approx(
            res.pier_top_displacement[k, i] / PIER_DISP_SCALE, rel=1e-5, abs=1e-7
        )
        assert obs[10 + 3 * i] == pytest.approx(
            res.pier_base_shear[k, i] / 770e3, rel=1e-5, abs=1e-7
        )
    assert obs[14] == pytest.approx(
        res.response["deck_end_left"][k] / SLIDING_SCALE, rel=1e-5, abs=1e-7
    )
    assert obs[16] == pytest.approx(res.device_force[k] / 7.7e6, rel=1e-5, abs=1e-7)
    assert obs[17] == pytest.approx(res.ground_acceleration[k] / 9.80665, rel=1e-5, abs=1e-7)
    np.testing.assert_allclose(obs[18:], [-0.6, 0.2], rtol=1e-6)
    assert np.all(np.abs(obs[[2, 6]]) <= 1.0 + 1e-6)


def test_sensor_observation_and_noise(strong):
    clean = FPBBridgeEnv(observation="sensors", tail_duration=1.0)
    noisy = FPBBridgeEnv(observation="sensors", obs_noise_std=0.1, tail_duration=1.0)
    assert clean.observation_space.shape == (15,)
    opts = {"ground_motion": strong, "pga_g": None}
    clean.reset(seed=1, options=opts)
    noisy.reset(seed=1, options=opts)
    a = np.array([0.0], dtype=np.float32)
    for _ in range(60):
        oc, rc, *_ = clean.step(a)
        on, rn, *_ = noisy.step(a)
    assert rc == rn  # noise changes observations only
    diff = on - oc
    assert diff[-1] == 0.0 and 0.01 < np.std(diff[:-1]) < 0.5
    res = clean.episode_result()
    row = res.model.output_row("deck_end_left")
    acc = res.acceleration[-1] @ row + res.ground_acceleration[-1]  # absolute, eq. 8
    assert oc[11] == pytest.approx(acc / 9.80665, rel=1e-5, abs=1e-6)
    pier = res.acceleration[-1] @ res.model.output_row("DP1") + res.ground_acceleration[-1]
    assert oc[5] == pytest.approx(pier / 9.80665, rel=1e-5, abs=1e-6)


def test_actuator_lag_and_rate_limit(strong):
    tau, dt = 0.05, 0.005
    env = FPBBridgeEnv(actuator_tau=tau, tail_duration=1.0)
    env.reset(seed=0, options={"ground_motion": strong, "pga_g": None})
    for _ in range(5):
        env.step(np.array([1.0], dtype=np.float32))
    cap = env.episode_result().capacity_multiplier[1:, 2]
    k = np.arange(1, cap.size + 1)
    np.testing.assert_allclose(cap, 1.0 - np.exp(-k * dt / tau), rtol=1e-12)
    rate = 10.0  # [1/s]: the full range in 0.1 s
    env = FPBBridgeEnv(rate_limit=rate, tail_duration=1.0)
    env.reset(seed=0, options={"ground_motion": strong, "pga_g": None})
    for _ in range(10):
        env.step(np.array([1.0], dtype=np.float32))
    cap = env.episode_result().capacity_multiplier[1:, 2]
    np.testing.assert_allclose(cap[:19], rate * dt * np.arange(1, 20), rtol=1e-12)
    assert np.all(cap[20:] == 1.0)


def test_termination_on_displacement_capacity(strong):
    env = FPBBridgeEnv(displacement_capacity=0.02, termination_penalty=50.0, tail_duration=1.0)
    steps, info = run_constant(env, strong, -1.0)
    obs, r, term, trunc, info = steps[-1]
    assert term is True and trunc is False and len(steps) < env._n_ctrl
    assert info["reward_termination"] == -50.0 and r < -50.0
    assert info["max_sliding_cm"] > 2.0 and max(info["peaks"]["S1"], info["peaks"]["S2"]) > 2.0
    never = FPBBridgeEnv(displacement_capacity=math.inf, tail_duration=1.0)
    steps, info = run_constant(never, strong, -1.0)
    assert steps[-1][3] is True and len(steps) == never._n_ctrl


def test_flexible_abutment_device(strong):
    env = FPBBridgeEnv(bridge={"abutment_stiffness_ratio": 5.0}, tail_duration=1.0)
    assert "AR_left" in env.model.output_labels and "abut_left.ux" in env.model.dof_labels
    steps, info = run_constant(env, strong, 1.0)
    res = env.episode_result()
    ar = np.max(np.abs(res.response["AR_left"])) / 1e3
    assert max(s[4]["abutment_force_kN"] for s in steps) == pytest.approx(ar, rel=1e-12)
    spec = paper_bridge("hinged", ground_load="complete", abutment_stiffness_ratio=5.0)
    hinged = simulate(spec, strong, dt=env.sim_dt, duration=env._n_ctrl * env.control_dt).peaks()
    # held device in series with the abutment spring ~ the flexible hinge (plus a 10 t node)
    assert info["peaks"]["DB1"] == pytest.approx(hinged["DB1"], rel=0.05)


def test_registered_default_uses_complete_ground_load():
    env = fpb_env.envs.FPBBridgeEnv()
    assert env.model.spec.ground_load == "complete" and env.model.device_index is not None
    fr = fpb_env.envs.FPBBridgeEnv(control="friction")
    assert fr.model.device_index is None and fr.model.spec.ground_load == "complete"
