"""FPBBridgeVectorEnv and the SB3 adapter: equal to the single env sub-env by sub-env.

The native vector env must give, bit for bit, what ``SyncVectorEnv`` of ``FPBBridgeEnv`` gives
(observations, rewards, flags and the whole info dict, in each autoreset mode) and what a lone
``FPBBridgeEnv`` reset with ``seed + i`` gives; the SB3 adapter what ``DummyVecEnv`` gives.
Short episodes: 2 s synthetic records with a 0.5 s tail (125 control steps).
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import fpb_env  # noqa: F401  (registers the ids)
from fpb_env.envs import FPBBridgeEnv
from fpb_env.envs.vector_env import PARALLEL_MIN_ENVS, FPBBridgeVectorEnv
from fpb_env.registration import ENV_IDS, VECTOR_ENTRY_POINT

# one xdist worker runs the module (--dist loadgroup): the parallel vector kernel (vec_kernel.vec_step)
# compiled once, not by both workers at the same time
pytestmark = pytest.mark.xdist_group("vector")

SHORT = {"synthetic_duration": 2.0, "tail_duration": 0.5}
CASES = [
    {},
    {"control": "both", "observation": "sensors", "obs_noise_std": 0.05},
    # small capacity: some episodes terminate early, so sub-envs end at different steps
    {"control": "friction", "per_bearing": True, "actuator_tau": 0.05, "rate_limit": 20.0,
     "displacement_capacity": 0.03},
]  # fmt: skip


def assert_same(a, b, path: str = "") -> None:
    """Exact equality of nested dicts / arrays / scalars, dtypes included."""
    if isinstance(a, tuple):  # e.g. the (obs, info) of reset and the five results of step
        assert isinstance(b, tuple) and len(a) == len(b), (path, a, b)
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (path, sorted(set(a) ^ set(b)))
        for key in a:
            assert_same(a[key], b[key], f"{path}/{key}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), path
        assert a.dtype == b.dtype and a.shape == b.shape, (path, a.dtype, b.dtype, a.shape, b.shape)
        if a.dtype == object:
            for x, y in zip(a, b, strict=True):
                assert_same(x, y, path + "[]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=path)
    else:
        assert type(a) is type(b) and a == b, (path, a, b)


def actions_for(env, n_steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.2, 1.2, (n_steps, *env.action_space.shape)).astype(np.float32)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("extra", CASES)
def test_equals_sync_vector_env_of_the_single_env(mode, extra):
    n = 3
    ref = SyncVectorEnv([lambda: FPBBridgeEnv(**SHORT, **extra) for _ in range(n)],
                        autoreset_mode=mode)  # fmt: skip
    vec = FPBBridgeVectorEnv(n, autoreset_mode=mode, **SHORT, **extra)
    assert vec.metadata["autoreset_mode"] == mode
    vec.parallel = True  # the threaded path (the default from PARALLEL_MIN_ENVS sub-envs)
    assert_same(ref.reset(seed=5), vec.reset(seed=5))
    ends = 0
    for a in actions_for(vec, 300):
        r1, r2 = ref.step(a), vec.step(a)
        assert_same(r1, r2)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= n  # every sub-env went through an autoreset
    # a partial reset with options, then more steps
    mask = np.array([False, True, False])
    opts = {"pga_g": 0.3, "reset_mask": mask}
    assert_same(ref.reset(seed=[None, 9, None], options=dict(opts)),
                vec.reset(seed=[None, 9, None], options=dict(opts)))  # fmt: skip
    for a in actions_for(vec, 20, seed=1):
        assert_same(ref.step(a), vec.step(a))


def test_many_envs_take_the_parallel_path():
    n = PARALLEL_MIN_ENVS + 3
    extra = {"synthetic_duration": 0.4, "tail_duration": 0.1, "control": "both"}
    ref = SyncVectorEnv([lambda: FPBBridgeEnv(**extra) for _ in range(n)])
    vec = FPBBridgeVectorEnv(n, **extra)
    assert vec.parallel
    assert_same(ref.reset(seed=2), vec.reset(seed=2))
    for a in actions_for(vec, 30):  # 25 steps per episode: one autoreset
        assert_same(ref.step(a), vec.step(a))


def test_disabled_autoreset_matches_sync_and_needs_masked_resets():
    n, mode = 2, AutoresetMode.DISABLED
    extra = {"synthetic_duration": 0.5, "tail_duration": 0.1, "control": "both"}
    ref = SyncVectorEnv([lambda: FPBBridgeEnv(**extra) for _ in range(n)], autoreset_mode=mode)
    vec = FPBBridgeVectorEnv(n, autoreset_mode=mode, **extra)
    assert_same(ref.reset(seed=0), vec.reset(seed=0))
    resets = 0
    for a in actions_for(vec, 80):
        r1, r2 = ref.step(a), vec.step(a)
        assert_same(r1, r2)
        ended = r1[2] | r1[3]
        if ended.any():
            with pytest.raises(RuntimeError, match="reset"):
                vec.step(a)
            opts = {"reset_mask": ended}
            assert_same(ref.reset(options=dict(opts)), vec.reset(options=dict(opts)))
            resets += 1
    assert resets >= 2


@pytest.mark.parametrize("extra", CASES)
def test_sub_env_i_equals_a_lone_env_seeded_seed_plus_i(extra):
    """Across an autoreset (NEXT_STEP): obs, reward, flags, info terms, the final peaks and
    the generator's state (the noise is drawn in blocks, but as if step by step)."""
    n, seed, options = 4, 21, {"pga_g": 0.55}
    vec = FPBBridgeVectorEnv(n, **SHORT, **extra)
    acts = actions_for(vec, 260, seed=3)
    obs, info = vec.reset(seed=seed, options=options)
    steps = [vec.step(a) for a in acts]
    for i in range(n):
        env = FPBBridgeEnv(**SHORT, **extra)
        o, inf = env.reset(seed=seed + i, options=options)
        np.testing.assert_array_equal(o, obs[i])
        assert inf["ground_motion"] == info["ground_motion"][i]
        pending, episodes = False, 0
        for a, (vo, vr, vt, vtr, vinfo) in zip(acts, steps, strict=True):
            if pending:  # NEXT_STEP: this step resets sub-env i (no seed, no options)
                o, inf = env.reset()
                np.testing.assert_array_equal(o, vo[i])
                assert vr[i] == 0.0 and not vt[i] and not vtr[i]
                assert vinfo["_ground_motion"][i] and vinfo["ground_motion"][i] == inf["ground_motion"]
                pending = False
                continue
            o, r, t, tr, inf = env.step(a[i])
            np.testing.assert_array_equal(o, vo[i])
            assert (r, t, tr) == (vr[i], vt[i], vtr[i])
            for key in ("reward_shear", "reward_disp", "reward_force", "reward_action",
                        "reward_termination", "time", "max_sliding_cm"):  # fmt: skip
                assert vinfo[key][i] == inf[key] and vinfo["_" + key][i]
            if t or tr:
                assert vinfo["_peaks"][i]
                assert {k: vinfo["peaks"][k][i] for k in inf["peaks"]} == inf["peaks"]
                pending, episodes = True, episodes + 1
        assert episodes >= 1
        assert vec.get_attr("np_random")[i].bit_generator.state == env.np_random.bit_generator.state


def test_max_episode_steps_truncates_as_time_limit():
    n, cap = 2, 7
    ref = SyncVectorEnv(
        [lambda: gym.wrappers.TimeLimit(FPBBridgeEnv(**SHORT), cap) for _ in range(n)]
    )
    vec = FPBBridgeVectorEnv(n, max_episode_steps=cap, **SHORT)
    assert_same(ref.reset(seed=1), vec.reset(seed=1))
    truncations = 0
    for a in actions_for(vec, 2 * cap + 3):
        r1, r2 = ref.step(a), vec.step(a)
        assert_same(r1, r2)
        truncations += int(r1[3].sum())
        assert "peaks" not in r2[4]  # the cap is not the episode's end: no peaks, as TimeLimit
    assert truncations == 2 * n


def test_make_vec_uses_the_vector_entry_point():
    for env_id in ENV_IDS:
        assert gym.spec(env_id).vector_entry_point == VECTOR_ENTRY_POINT
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        envs = gym.make_vec("fpb_env/FPBBridgeCombined-v0", num_envs=5,
                            vectorization_mode="vector_entry_point", **SHORT)  # fmt: skip
    # only Gymnasium's advice that a newer version (v1) of the id exists
    assert [str(w.message) for w in caught if "is out of date" not in str(w.message)] == []
    assert all(issubclass(w.category, DeprecationWarning) for w in caught)
    assert isinstance(envs, FPBBridgeVectorEnv) and envs.num_envs == 5
    assert envs.single_env.control == "both"
    assert envs.max_episode_steps == gym.spec("fpb_env/FPBBridgeCombined-v0").max_episode_steps
    assert envs.spec.kwargs["vectorization_mode"] == "vector_entry_point"
    assert isinstance(gym.make_vec("fpb_env/FPBBridge-v0", num_envs=2, **SHORT),
                      FPBBridgeVectorEnv)  # fmt: skip  (the default mode when it exists)
    assert isinstance(
        gym.make_vec("fpb_env/FPBBridge-v0", num_envs=2, vectorization_mode="sync", **SHORT),
        SyncVectorEnv,
    )


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spaces_dtypes_and_shapes(env_id):
    n = 3
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **SHORT)
    single = gym.make(env_id, **SHORT)
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space == gym.vector.utils.batch_space(single.observation_space, n)
    assert envs.action_space == gym.vector.utils.batch_space(single.action_space, n)
    assert envs.observation_space.dtype == envs.action_space.dtype == np.float32
    obs, info = envs.reset(seed=0)
    assert obs.dtype == np.float32 and obs in envs.observation_space and isinstance(info, dict)
    assert set(info) >= {"ground_motion", "_ground_motion", "pga_g", "record_seed", "n_steps"}
    envs.action_space.seed(0)
    obs2, rew, term, trunc, info = envs.step(envs.action_space.sample())
    assert obs2.shape == (n, *envs.single_observation_space.shape) and obs2.dtype == np.float32
    assert rew.shape == term.shape == trunc.shape == (n,)
    assert rew.dtype == np.float64 and term.dtype == trunc.dtype == np.bool_
    for key in ("reward_shear", "reward_action", "reward_termination", "time"):
        assert info[key].shape == (n,) and info[key].dtype == np.float64 and info["_" + key].all()
    np.testing.assert_allclose(
        rew, sum(info[k] for k in info if k.startswith("reward_")), rtol=0, atol=1e-12
    )
    assert obs2 is not envs.step(envs.action_space.sample())[0]  # fresh arrays every step
    assert envs.dt == single.unwrapped.dt and envs.metadata["render_fps"] == 50
    envs.close()


def test_determinism_seeds_and_gymnasium_wrappers():
    a = FPBBridgeVectorEnv(3, **SHORT)
    b = FPBBridgeVectorEnv(3, **SHORT)
    acts = actions_for(a, 140)
    ra = [a.reset(seed=[3, None, 4])]
    rb = [b.reset(seed=[3, None, 4])]
    assert ra[0][1]["record_seed"][0] == rb[0][1]["record_seed"][0]
    assert ra[0][1]["record_seed"][1] != rb[0][1]["record_seed"][1]  # None: fresh entropy
    a.reset(seed=3)
    b.reset(seed=3)
    for x in acts:
        for u, v in zip(a.step(x), b.step(x), strict=True):
            assert_same(u, v)
    stats = gym.wrappers.vector.RecordEpisodeStatistics(FPBBridgeVectorEnv(2, **SHORT))
    stats.reset(seed=0)
    done = False
    for x in acts[:, :2]:
        *_, info = stats.step(x)
        done = done or "episode" in info
    assert done
    assert a.get_attr("ground_motion")[0].name.startswith("synthetic_")
    assert a.get_attr("control_dt") == (0.02,) * 3


def test_bad_inputs_raise_before_the_solver():
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="num_envs"):
            FPBBridgeVectorEnv(bad, **SHORT)
    with pytest.raises(ValueError, match="render_mode"):
        FPBBridgeVectorEnv(2, render_mode="rgb_array", **SHORT)
    with pytest.raises(ValueError, match="autoreset_mode"):
        FPBBridgeVectorEnv(2, autoreset_mode="sometimes", **SHORT)
    with pytest.raises(ValueError, match="max_episode_steps"):
        FPBBridgeVectorEnv(2, max_episode_steps=0, **SHORT)
    with pytest.raises(TypeError, match="bogus"):
        FPBBridgeVectorEnv(2, bogus=1)
    with pytest.raises(ValueError, match="control_dt"):
        FPBBridgeVectorEnv(2, control_dt=0.012, dt=0.005)
    env = FPBBridgeVectorEnv(3, control="both", **SHORT)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((3, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="'pga'"):
        env.reset(options={"pga": 0.3})
    with pytest.raises(ValueError, match="pga_g"):
        env.reset(options={"pga_g": -1.0})
    with pytest.raises(ValueError, match="synthetic"):
        env.reset(options={"ground_motion": "nope"})
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": [True, False, True]})
    with pytest.raises(ValueError, match="seeds"):
        env.reset(seed=[1, 2])
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.full((3, 2), 0.5, dtype=np.float32))
    state = ("z", "f", "status", "v", "w_prev", "k", "level", "a_prev", "peak", "obs")  # VecState
    before = [getattr(env._st, s).copy() for s in state]
    for bad in (np.nan, np.inf):
        a = np.full((3, 2), 0.5, dtype=np.float32)
        a[1, 1] = bad
        with pytest.raises(ValueError, match=r"finite.*\[1\].*" + ("nan" if bad != bad else "inf")):
            env.step(a)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.float32))
    for s, x in zip(state, before, strict=True):
        np.testing.assert_array_equal(getattr(env._st, s), x, err_msg=s)
    env.step(np.full((3, 2), 0.5, dtype=np.float32))  # still usable
    one = FPBBridgeVectorEnv(2, **SHORT)
    one.reset(seed=0)
    one.step(np.zeros(2, dtype=np.float32))  # (N,) actions when n_act == 1


# --- the SB3 adapter ----------------------------------------------------------------------
def _same_sb3_step(r1, r2) -> None:
    assert_same(r1[:3], r2[:3])
    for a, b in zip(r1[3], r2[3], strict=True):
        assert_same(a, b)


@pytest.mark.parametrize("extra", [CASES[1], CASES[2]])
def test_sb3_adapter_equals_dummy_vec_env(extra):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

    from fpb_env.envs.sb3_vec import FPBBridgeSB3VecEnv

    n = 3
    ref = DummyVecEnv([lambda: FPBBridgeEnv(**SHORT, **extra) for _ in range(n)])
    vec = FPBBridgeSB3VecEnv(n, **SHORT, **extra)
    assert isinstance(vec, VecEnv) and vec.num_envs == n
    assert vec.observation_space == ref.observation_space
    assert vec.action_space == ref.action_space
    assert ref.seed(11) == vec.seed(11)
    assert_same(ref.reset(), vec.reset())
    assert ref.reset_infos == vec.reset_infos
    dones = 0
    acts = np.random.default_rng(0).uniform(-1.2, 1.2, (280, n, vec.action_space.shape[0]))
    for a in acts.astype(np.float32):
        r1, r2 = ref.step(a), vec.step(a)
        _same_sb3_step(r1, r2)
        assert ref.reset_infos == vec.reset_infos
        dones += int(r1[2].sum())
        for i in np.flatnonzero(r1[2]):
            assert "terminal_observation" in r2[3][i] and "peaks" in r2[3][i]
    assert dones >= n
    ref.set_options({"pga_g": 0.2})
    vec.set_options({"pga_g": 0.2})
    assert_same(ref.reset(), vec.reset())
    assert ref.reset_infos == vec.reset_infos and vec.reset_infos[0]["pga_g"] == pytest.approx(0.2)


def test_sb3_vec_env_api_and_ppo_learn():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from fpb_env.envs.sb3_vec import FPBBridgeSB3VecEnv, make_sb3_vec_env

    env = make_sb3_vec_env("fpb_env/FPBBridgeFriction-v0", n_envs=4, seed=0, **SHORT)
    assert isinstance(env, FPBBridgeSB3VecEnv) and env.venv.max_episode_steps == 100_000
    assert env.get_attr("render_mode") == [None] * 4 and env.render_mode is None
    assert env.get_attr("control", indices=[1, 2]) == ["friction"] * 2
    env.set_attr("tag", 7, indices=1)
    assert env.get_attr("tag", indices=[1]) == [7]
    with pytest.raises(AttributeError, match="configuration"):
        env.set_attr("control_dt", 0.05)
    assert env.env_is_wrapped(gym.Wrapper) == [False] * 4
    obs = env.reset()
    assert obs.shape == (4, 19) and obs.dtype == np.float32
    (o, info), = env.env_method("reset", indices=[2], seed=5)  # fmt: skip
    lone = FPBBridgeEnv(control="friction", **SHORT)
    o_ref, info_ref = lone.reset(seed=5)
    np.testing.assert_array_equal(o, o_ref)
    assert info == info_ref
    with pytest.raises(AttributeError, match="env_method"):
        env.env_method("episode_result")
    obs, rew, done, infos = env.step(np.zeros((4, 1), dtype=np.float32))
    assert rew.dtype == np.float32 and done.dtype == np.bool_ and len(infos) == 4
    assert isinstance(infos[0]["reward_shear"], float) and infos[0]["TimeLimit.truncated"] is False
    lean = make_sb3_vec_env({"control": "friction", **SHORT}, n_envs=2, seed=0, step_info=False)
    lean.reset()
    assert lean.step(np.zeros((2, 1), dtype=np.float32))[3] == [{"TimeLimit.truncated": False}] * 2
    with pytest.raises(ValueError, match="finite"):
        lean.step(np.full((2, 1), np.nan, dtype=np.float32))

    venv = VecMonitor(VecNormalize(make_sb3_vec_env("fpb_env/FPBBridge-v0", n_envs=4, seed=0,
                                                    synthetic_duration=0.5, tail_duration=0.1)))  # fmt: skip
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [16]}, device="cpu")  # fmt: skip
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes
