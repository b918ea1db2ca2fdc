"""The envs with yielding piers (issue 20): a hinged bridge passed as ``bridge=`` observes the
hinge state at the end of the observation (the plastic rotations, the peak ductility so far),
against a hand computation from the episode's histories; the vector env agrees with the single
env bit for bit; Gymnasium's and SB3's checkers pass; bridges without hinges observe what
they did before."""

from __future__ import annotations

import dataclasses
import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from fpb_env.envs import FPBBridgeEnv
from fpb_env.envs._bridge_arg import spec_from_fields
from fpb_env.envs._hinge_obs import PLASTIC_ROTATION_SCALE, yield_displacements
from fpb_env.envs.vector_env import FPBBridgeVectorEnv
from fpb_env.model.hinge import PierHinge
from fpb_env.model.presets import paper_bridge

SHORT = {"synthetic_duration": 3.0, "tail_duration": 1.0, "pga_range_g": (0.9, 1.2)}
#: a weak EPP hinge on both piers: the synthetic records yield it within a few seconds
WEAK = {"pier_hinge": PierHinge(yield_drift=0.0005, plastic_hinge_length=0.5, yield_curvature=0.002)}
HINGE_LABELS = ["pier1_plastic_rotation", "pier2_plastic_rotation", "peak_pier_ductility"]
ALLOWED = ("A Box observation space minimum value is -infinity", "A Box observation space maximum value is infinity")


def test_registered_ids_observe_no_hinge_state():
    for env_id in ("fpb_env/FPBBridge-v0", "fpb_env/FPBBridge-v1", "fpb_env/FPBBridgeFriction-v0"):
        env = gym.make(env_id, **SHORT).unwrapped
        assert not any("plastic" in lab or "ductility" in lab for lab in env.observation_labels)
        env.close()
    plain, hinged = FPBBridgeEnv(**SHORT), FPBBridgeEnv(bridge=WEAK, **SHORT)
    assert list(hinged.observation_labels) == [*plain.observation_labels, *HINGE_LABELS]
    assert hinged.observation_space.shape == (plain.observation_space.shape[0] + 3,)


@pytest.mark.parametrize("extra", [{}, {"observe_peaks": True, "actuator_tau": 0.02}])
def test_hinge_state_matches_the_histories(extra):
    env = FPBBridgeEnv(bridge=WEAK, **SHORT, **extra)
    obs, _ = env.reset(seed=3)
    np.testing.assert_array_equal(obs[-3:], 0.0)  # at rest
    rng = np.random.default_rng(0)
    observed = [obs]
    for _ in range(120):
        obs, _, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        observed.append(obs)
        if term or trunc:
            break
    res = env.episode_result()
    sub = env.substeps
    tp = np.column_stack([res.response["TP1"], res.response["TP2"]])[::sub]  # the control-step ends
    dp = np.abs(res.pier_top_displacement)
    dy = yield_displacements(res.model)
    assert np.all(np.isfinite(dy)) and dy[0] == dy[1]  # one preset, equal piers: the exact ductility
    peak_mu = np.maximum.accumulate(np.max(dp / dy, axis=1))[::sub]
    got = np.array(observed)
    np.testing.assert_allclose(got[:, -3:-1], (tp / PLASTIC_ROTATION_SCALE).astype(np.float32), rtol=1e-5,
                               atol=1e-7)  # fmt: skip
    np.testing.assert_allclose(got[:, -1], peak_mu.astype(np.float32), rtol=1e-5, atol=1e-7)
    assert peak_mu[-1] > 1.0 and np.abs(tp).max() > 0.0  # the hinges yielded in this episode


# on the xdist worker of the hinged group (tests/test_criteria_hinges.py): the hinged vector kernel compiled once
@pytest.mark.xdist_group("hinged")
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_equals_the_single_env_bit_for_bit(mode):
    from test_vector_env import actions_for, assert_same

    n = 3
    kw = {**SHORT, "bridge": WEAK, "synthetic_duration": 1.5, "tail_duration": 0.3}
    ref = SyncVectorEnv([lambda: FPBBridgeEnv(**kw) for _ in range(n)], autoreset_mode=mode)
    vec = FPBBridgeVectorEnv(n, autoreset_mode=mode, **kw)
    assert_same(ref.reset(seed=5), vec.reset(seed=5))
    ends = 0
    for a in actions_for(vec, 120):
        r1, r2 = ref.step(a), vec.step(a)
        assert_same(r1, r2)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= n
    assert np.abs(vec.observations[:, -1]).max() > 0.0


def test_checkers_pass_with_a_hinged_bridge():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    for env_id, control in (("fpb_env/FPBBridge-v0", "abutment"), ("fpb_env/FPBBridge-v0", "friction"),
                            ("fpb_env/FPBBridge-v1", "abutment")):  # fmt: skip
        env = gym.make(env_id, bridge=WEAK, control=control, **SHORT)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
            sb3_check_env(env, warn=True)
        assert [str(w.message) for w in caught if not any(a in str(w.message) for a in ALLOWED)] == []
        env.close()


def test_hinged_spec_round_trips_through_json():
    spec = paper_bridge("device", ground_load="complete", pier_hinge="modern")
    data = json.loads(json.dumps(dataclasses.asdict(spec)))
    assert spec_from_fields(data) == spec
    env = FPBBridgeEnv(bridge=data, **SHORT)
    assert list(env.observation_labels[-3:]) == HINGE_LABELS


def test_a_hinged_episode_result_keeps_the_holds_and_balances_energy():
    """The env records the hinge holds of every step (``hinge_hold``), so the episode's result
    integrates the in-step bubbles: its energy balance holds as simulate()'s does (without the
    holds it was off by 6.8e-3 on this episode)."""
    env = FPBBridgeEnv(bridge=paper_bridge("device", pier_hinge="non_ductile"), control="abutment")
    env.reset(seed=0)
    for _ in range(300):
        *_, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            break
    res = env.episode_result()
    assert env.stepper.holds == 2 and res.hold_force is not None
    assert np.any(res.hold_force != 0.0)
    assert res.energy_residual < 1e-6
