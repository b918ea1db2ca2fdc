"""The benchmark reward (``reward="benchmark"``, the v1 ids): the return telescopes to minus the
mean criterion of ``agents.evaluation``; single and vector env agree bit for bit; edge cases,
argument errors, the observation, v0 unchanged, the env checkers on the v1 ids."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import fpb_env  # noqa: F401
from agents.evaluation import EVAL_KWARGS, record_score, references
from fpb_env import GroundMotion
from fpb_env.analysis.metrics import W_REFERENCE, response_measures
from fpb_env.envs.bridge_env import FPBBridgeEnv
from fpb_env.envs.vector_env import FPBBridgeVectorEnv
from fpb_env.motion.suites import load_folder
from fpb_env.registration import V1_IDS, register_v1_envs

from conftest import RECORDS

V1 = {"reward": "benchmark", "observe_peaks": True, "actuator_tau": 0.02}
FEW = ("elcentro_1940_ns", "kobe_1995_jma_ns_bench30s", "northridge_1994_rinaldi_228")


def synthetic_records(n: int, duration: float = 8.0) -> list[GroundMotion]:
    """``n`` records of the env's default synthetic generator (seeds 0 ...)."""
    env = FPBBridgeEnv(synthetic_duration=duration, tail_duration=0.0)
    out = []
    for s in range(n):
        env.reset(seed=s)
        gm = env.ground_motion
        out.append(GroundMotion(gm.acceleration, gm.dt, f"synthetic_{s}"))
    return out


def shared_records(names: tuple[str, ...] | None = None) -> list[GroundMotion]:
    if not (RECORDS / "records.json").is_file():
        pytest.skip("needs ../shared/records beside the checkout: all its records, beyond the paper's three "
                    "shipped with the package")
    suite = load_folder(RECORDS, "*.txt")
    recs = list(suite)
    return recs if names is None else [gm for gm in recs if gm.name in names]


def single_returns(records, control="abutment", seed=0, **kw):
    """Per record: (float64 return, -score of the episode against ``references``)."""
    env = FPBBridgeEnv(control=control, ground_motions=records, pga_range_g=None,
                       **{**EVAL_KWARGS, **V1, **kw})  # fmt: skip
    refs = references(records, env_kwargs=EVAL_KWARGS, conventional=False)
    rng = np.random.default_rng(seed)
    out = []
    for gm in records:
        env.reset(seed=seed, options={"ground_motion": gm})
        ret, done = 0.0, False
        while not done:
            _, r, te, tr, info = env.step(rng.uniform(-1, 1, env.n_act).astype(np.float32))
            ret += r
            done = te or tr
        assert te and not tr  # the window end terminates under this reward
        row = response_measures(env.episode_result(), energy=False)
        out.append((ret, -record_score(row, refs[gm.name])))
    return out


def test_return_is_minus_score_synthetic():
    gaps = [abs(r - s) for r, s in single_returns(synthetic_records(3))]
    assert max(gaps) < 1e-9


def test_return_is_minus_score_shared_records():
    gaps = [abs(r - s) for r, s in single_returns(shared_records(FEW))]
    assert max(gaps) < 1e-9


def test_return_is_minus_score_combined():
    gaps = [abs(r - s) for r, s in single_returns(synthetic_records(2, 6.0), control="both")]
    assert max(gaps) < 1e-9


def test_return_is_minus_score_friction():
    # no device: the force term is absent, and the isolated bridge's J9 (abutment) is 0
    gaps = [abs(r - s) for r, s in single_returns(synthetic_records(2, 6.0), control="friction")]
    assert max(gaps) < 1e-9


@pytest.mark.expensive
@pytest.mark.parametrize("control", ["abutment", "both", "friction"])
def test_return_is_minus_score_every_record(control):
    gaps = [abs(r - s) for r, s in single_returns(shared_records(), control=control)]
    assert max(gaps) < 1e-9


def test_in_env_references_match_the_evaluation():
    recs = synthetic_records(2)
    env = FPBBridgeEnv(ground_motions=recs, pga_range_g=None, **{**EVAL_KWARGS, **V1})
    refs = references(recs, env_kwargs=EVAL_KWARGS, conventional=False)
    for gm in recs:
        env.reset(options={"ground_motion": gm})
        (vp, db, _), (_, _, fh) = env.core.references.peaks(env._ag)
        ref = refs[gm.name]
        assert vp == pytest.approx(ref["isolated"]["J1"], rel=1e-12)
        assert db == pytest.approx(ref["isolated"]["J3"], rel=1e-12)
        assert fh / W_REFERENCE == pytest.approx(ref["hinged"]["J9"], rel=1e-12)


def test_vector_env_return_is_minus_score_and_bit_equal():
    recs = synthetic_records(2, 6.0)
    kw = {"ground_motions": recs, "pga_range_g": None, **EVAL_KWARGS, **V1}
    refs = references(recs, env_kwargs=EVAL_KWARGS, conventional=False)
    venv = FPBBridgeVectorEnv(2, autoreset_mode=AutoresetMode.DISABLED, **kw)
    env = FPBBridgeEnv(**kw)
    for gm in recs:
        obs_v, _ = venv.reset(seed=3, options={"ground_motion": gm})
        obs_s, _ = env.reset(seed=3, options={"ground_motion": gm})
        assert np.array_equal(obs_v[0], obs_s)
        rng = np.random.default_rng(1)
        ret = np.zeros(2)
        while True:
            a = rng.uniform(-1, 1, (2, 1))
            obs_v, r, te, tr, info = venv.step(a)
            obs_s, rs, tes, trs, infs = env.step(a[0])
            assert np.array_equal(obs_v[0], obs_s) and r[0] == rs and (te[0], tr[0]) == (tes, trs)
            for key in ("reward_shear", "reward_disp", "reward_force", "reward_action"):
                assert info[key][0] == infs[key]
            ret += r
            if te.all() or tr.any():
                break
        assert te.all() and not tr.any()
        pk = info["peaks"]
        for b in range(2):
            row = {"J1": max(pk["VP1"][b], pk["VP2"][b]) * 1e3,
                   "J3": max(pk["DB1"][b], pk["DB2"][b]) / 100.0,
                   "J9": pk["FD"][b] * 1e3 / W_REFERENCE}  # fmt: skip
            assert abs(ret[b] + record_score(row, refs[gm.name])) < 1e-9
        assert ret[0] == pytest.approx(-record_score(
            response_measures(env.episode_result(), energy=False), refs[gm.name]), abs=1e-9)


def test_step_info_terms_sum_to_the_reward():
    env = FPBBridgeEnv(synthetic_duration=3.0, tail_duration=1.0, **V1)
    env.reset(seed=0)
    for _ in range(50):
        _, r, *_, info = env.step(np.array([0.5], dtype=np.float32))
        terms = [info[k] for k in ("reward_shear", "reward_disp", "reward_force")]
        assert info["reward_action"] == 0.0 and all(t <= 0.0 for t in terms)
        assert r == terms[0] + terms[1] + terms[2]


def test_observation_labels_and_values():
    env = FPBBridgeEnv(synthetic_duration=3.0, tail_duration=1.0, **V1)
    labels = env.observation_labels
    assert labels[-4:] == ("peak_pier_shear", "peak_deck_disp", "peak_device_force",
                           "applied_multiplier_0")  # fmt: skip
    assert env.observation_space.shape == (len(labels),)
    obs, _ = env.reset(seed=0)
    assert np.all(obs[-4:] == 0.0)
    for _ in range(40):
        obs, *_ = env.step(np.array([1.0], dtype=np.float32))
    c = env.config
    pk = env.core.peaks(env._peak)
    assert obs[-4] == pytest.approx(max(pk["VP1"], pk["VP2"]) * 1e3 / c.scales[0], rel=1e-6)
    assert obs[-3] == pytest.approx(max(pk["DB1"], pk["DB2"]) / 100 / c.scales[1], rel=1e-6)
    assert obs[-2] == pytest.approx(pk["FD"] * 1e3 / c.scales[2], rel=1e-6)
    assert obs[-1] == pytest.approx(1.0 - math.exp(-40 * 0.02 / 0.02), rel=1e-6)
    # no lag: no applied level; the friction env has no force peak
    assert FPBBridgeEnv(reward="benchmark", observe_peaks=True).observation_labels[-1] == "peak_device_force"
    fr = FPBBridgeEnv(control="friction", reward="benchmark", observe_peaks=True)
    assert fr.observation_labels[-2:] == ("peak_pier_shear", "peak_deck_disp")


def test_friction_env_has_no_force_term():
    env = FPBBridgeEnv(control="friction", synthetic_duration=3.0, tail_duration=1.0, **V1)
    env.reset(seed=0)
    ret, done = 0.0, False
    while not done:
        _, r, te, tr, info = env.step(np.array([0.0], dtype=np.float32))
        assert info["reward_force"] == 0.0
        ret += r
        done = te or tr
    assert te and -1.0 < ret < 0.0


def test_zero_device_force_gives_zero_term():
    # the device never engages (level 0 held, no lag): J9 = 0, the divisor stays 3
    recs = synthetic_records(1, 5.0)
    refs = references(recs, env_kwargs=EVAL_KWARGS, conventional=False)
    env = FPBBridgeEnv(ground_motions=recs, pga_range_g=None, reward="benchmark", **EVAL_KWARGS)
    env.reset(options={"ground_motion": recs[0]})
    ret, done = 0.0, False
    while not done:
        _, r, te, tr, info = env.step(np.array([-1.0]))
        assert info["reward_force"] == 0.0
        ret += r
        done = te or tr
    row = response_measures(env.episode_result(), energy=False)
    assert row["J9"] == 0.0
    assert ret == pytest.approx(-2.0 / 3.0, abs=1e-9)
    assert ret == pytest.approx(-record_score(row, refs[recs[0].name]), abs=1e-9)


def test_zero_hinged_force_raises_at_reset():
    env = FPBBridgeEnv(synthetic_duration=3.0, tail_duration=1.0, reward="benchmark")
    refs = env.core.references
    # a hinged device carrying nothing: the runs come in (isolated, hinged) pairs
    refs.run = lambda ags, caps: np.array([[1.0, 1.0, 0.0], [0.5, 0.5, 0.0]] * (len(ags) // 2))
    with pytest.raises(ValueError, match="F_hinged"):
        env.reset(seed=0)
    with pytest.raises(RuntimeError):
        env.step(np.array([0.0]))


def test_zero_record_gives_zero_reward():
    gm = GroundMotion(np.zeros(200), 0.01, "still")
    env = FPBBridgeEnv(ground_motions=[gm], pga_range_g=None, tail_duration=0.5, reward="benchmark")
    env.reset(seed=0)
    for _ in range(10):
        _, r, *_ = env.step(np.array([1.0]))
        assert r == 0.0


def test_capacity_termination_adds_its_penalty():
    env = FPBBridgeEnv(synthetic_duration=5.0, tail_duration=1.0, reward="benchmark",
                       displacement_capacity=1e-4, termination_penalty=7.0)  # fmt: skip
    env.reset(seed=0)
    done = False
    while not done:
        _, r, te, tr, info = env.step(np.array([-1.0]))
        done = te or tr
    assert te and info["reward_termination"] == -7.0
    assert r == pytest.approx(info["reward_shear"] + info["reward_disp"] + info["reward_force"] - 7.0)


@pytest.mark.parametrize("name", ["weight_shear", "weight_disp", "weight_force", "weight_action"])
def test_weights_refused_under_benchmark(name):
    with pytest.raises(ValueError, match=name):
        FPBBridgeEnv(reward="benchmark", **{name: 1.0})
    with pytest.raises(ValueError, match=name):
        FPBBridgeVectorEnv(2, reward="benchmark", **{name: 0.0})
    FPBBridgeEnv(**{name: 1.0})  # dense: fine


@pytest.mark.parametrize("bad", [{"reward": "sparse"}, {"reward": 1}, {"observe_peaks": "yes"}])
def test_bad_arguments(bad):
    key = next(iter(bad))
    with pytest.raises((ValueError, TypeError), match=key):
        FPBBridgeEnv(**bad)


def test_v0_unchanged():
    for v0 in ("fpb_env/FPBBridge-v0", "fpb_env/FPBBridgeFriction-v0", "fpb_env/FPBBridgeCombined-v0"):
        spec = gym.spec(v0)
        assert set(spec.kwargs) == {"control"}
        u = gym.make(v0).unwrapped
        assert u.config.reward == "dense" and not u.config.observe_peaks
        assert u.config.actuator_tau == 0.0 and u.config.weights == (1.0, 1.0, 1.0, 0.1)


def test_dense_reward_unchanged_by_the_new_arguments():
    kw = {"synthetic_duration": 2.0, "tail_duration": 0.5}
    a, b = FPBBridgeEnv(**kw), FPBBridgeEnv(reward="dense", observe_peaks=False, **kw)
    a.reset(seed=4)
    b.reset(seed=4)
    done = False
    while not done:
        oa, ra, ta, tra, ia = a.step(np.array([0.3]))
        ob, rb, tb, trb, ib = b.step(np.array([0.3]))
        assert np.array_equal(oa, ob) and ra == rb and ia == ib
        done = ta or tra
    assert tra and not ta  # dense: the window end truncates


@pytest.fixture
def v1_ids():
    """The v1 ids (registered on ``import fpb_env``; registering again is a no-op)."""
    register_v1_envs()
    assert all(env_id in gym.registry for env_id in V1_IDS)
    return V1_IDS


@pytest.mark.parametrize("env_id", V1_IDS)
def test_v1_checkers(env_id, v1_ids):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    spec = gym.spec(env_id)
    assert spec.kwargs["reward"] == "benchmark" and spec.kwargs["actuator_tau"] == 0.02
    env = gym.make(env_id, synthetic_duration=2.0, tail_duration=0.5)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(lower|upper) bound.*")
        check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                        synthetic_duration=2.0, tail_duration=0.5)  # fmt: skip
    assert venv.unwrapped.config.reward == "benchmark"
    venv.reset(seed=0)
    venv.step(np.zeros((2, venv.single_action_space.shape[0]), dtype=np.float32))


def test_sb3_adapter_benchmark():
    from fpb_env.envs.sb3_vec import FPBBridgeSB3VecEnv

    venv = FPBBridgeSB3VecEnv(2, synthetic_duration=1.0, tail_duration=0.2, **V1)
    venv.reset()
    done_seen = False
    for _ in range(80):
        _, r, d, infos = venv.step(np.zeros((2, 1), dtype=np.float32))
        assert np.all(r <= 0.0)
        if d.any():
            done_seen = True
            assert not infos[int(np.flatnonzero(d)[0])].get("TimeLimit.truncated", False)
    assert done_seen
