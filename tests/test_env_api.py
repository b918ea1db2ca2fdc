"""FPBBridgeEnv against the Gymnasium and SB3 APIs: checkers, determinism, pickling, specs,
vector envs, registration, the discrete wrapper, bad input and rendering.

Short episodes throughout: 3 s synthetic records with a 1 s tail (200 control steps).
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env

import fpb_env
from fpb_env import GroundMotion
from fpb_env.envs import DiscreteLevels, FPBBridgeEnv
from fpb_env.motion.synthetic import kanai_tajimi
from fpb_env.registration import ENV_IDS, register_envs

SHORT = {"synthetic_duration": 3.0, "tail_duration": 1.0}
# Gymnasium warns about unbounded Box observation spaces; SB3 and Gymnasium accept them (see
# conventions.md: Gymnasium, HighwayEnv and Minigrid allow-list the same two warnings).
ALLOWED_WARNINGS = (
    "A Box observation space minimum value is -infinity",
    "A Box observation space maximum value is infinity",
)
CASES = [
    ("fpb_env/FPBBridge-v0", {}),
    ("fpb_env/FPBBridge-v0", {"observation": "sensors", "obs_noise_std": 0.02}),
    ("fpb_env/FPBBridgeFriction-v0", {}),
    ("fpb_env/FPBBridgeFriction-v0", {"per_bearing": True}),
    ("fpb_env/FPBBridgeFriction-v0", {"observation": "sensors", "per_bearing": True}),
    ("fpb_env/FPBBridgeCombined-v0", {}),
    (
        "fpb_env/FPBBridgeCombined-v0",
        {"per_bearing": True, "actuator_tau": 0.05, "rate_limit": 20.0},
    ),
]


def unexpected(caught) -> list[str]:
    msgs = [str(w.message) for w in caught]
    return [m for m in msgs if not any(a in m for a in ALLOWED_WARNINGS)]


def record(
    seed: int = 0, duration: float = 3.0, pga_g: float = 0.5, name: str | None = None
) -> GroundMotion:
    gm = kanai_tajimi(np.random.default_rng(seed), pga_g, duration, 0.01)
    return GroundMotion(gm.acceleration, gm.dt, name or f"kt{seed}")


@pytest.mark.parametrize(("env_id", "extra"), CASES)
def test_checkers_pass_with_only_allowed_warnings(env_id, extra):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, **SHORT, **extra)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # includes the rgb_array render check
        sb3_check_env(env, warn=True)
    assert unexpected(caught) == []
    env.close()


@pytest.mark.parametrize("levels", [2, [0.0, 1.0], [0.0, 0.25, 1.0]])
def test_discrete_levels_wrapper(levels):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = DiscreteLevels(gym.make("fpb_env/FPBBridge-v0", **SHORT), levels=levels)
    assert isinstance(env.action_space, gym.spaces.Discrete)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env, warn=True)
    assert unexpected(caught) == []
    assert env.action(0).tolist() == [-1.0] and env.action(env.action_space.n - 1).tolist() == [1.0]
    with pytest.raises(ValueError, match="levels"):
        DiscreteLevels(gym.make("fpb_env/FPBBridge-v0", **SHORT), levels=[0.0, 2.0])
    per = DiscreteLevels(
        gym.make("fpb_env/FPBBridgeCombined-v0", **SHORT), levels=[[0.0, 0.5], [1.0, 0.0]]
    )
    np.testing.assert_array_equal(per.action(0), np.array([-1.0, 0.0], dtype=np.float32))


def rollout(env: gym.Env, seed: int, actions: np.ndarray):
    out = [env.reset(seed=seed)]
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            break
    return out


@pytest.mark.parametrize(
    "extra", [{}, {"observation": "sensors", "obs_noise_std": 0.05, "control": "both"}]
)
def test_same_seed_same_episode(extra):
    actions = np.random.default_rng(1).uniform(-1, 1, (400, 2)).astype(np.float32)
    a = FPBBridgeEnv(**SHORT, **extra)
    b = FPBBridgeEnv(**SHORT, **extra)
    acts = actions[:, : a.action_space.shape[0]]
    ra, rb = rollout(a, 7, acts), rollout(b, 7, acts)
    assert len(ra) == len(rb) == 201 and ra[-1][3] is True
    np.testing.assert_array_equal(ra[0][0], rb[0][0])
    assert ra[0][1] == rb[0][1]
    for sa, sb in zip(ra[1:], rb[1:], strict=True):
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        assert sa[4] == sb[4]
    assert "peaks" in ra[-1][4]
    # a different seed gives a different record
    rc = rollout(FPBBridgeEnv(**SHORT, **extra), 8, acts)
    assert rc[0][1]["ground_motion"] != ra[0][1]["ground_motion"]


def test_step_return_types_and_info_keys():
    env = FPBBridgeEnv(**SHORT)
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    assert set(info) >= {"ground_motion", "pga_g", "record_seed", "n_steps"}
    obs, r, term, trunc, info = env.step(env.action_space.sample())
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    keys = {"reward_shear", "reward_disp", "reward_force", "reward_action", "reward_termination",
            "pier_shear_kN", "deck_disp_cm", "device_force_kN", "abutment_force_kN",
            "max_sliding_cm", "time"}  # fmt: skip
    assert keys <= set(info) and all(type(info[k]) is float for k in keys)
    assert r == pytest.approx(sum(info[k] for k in keys if k.startswith("reward_")), abs=1e-12)
    assert env.dt == 0.02 and env.metadata["render_fps"] == 50


def test_pickle_round_trip_continues_identically():
    env = FPBBridgeEnv(**SHORT, control="both")
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.array([0.2, -0.4], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        a = np.array([0.7, 0.1], dtype=np.float32)
        s1, s2 = env.step(a), clone.step(a)
        np.testing.assert_array_equal(s1[0], s2[0])
        assert s1[1:] == s2[1:]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_spec_json_round_trip(env_id):
    spec = gym.spec(env_id)
    assert EnvSpec.from_json(spec.to_json()) == spec
    made = gym.make(env_id, **SHORT, pga_range_g=[0.2, 0.3])
    js = made.spec.to_json()
    assert json.loads(js)["kwargs"]["synthetic_duration"] == 3.0
    again = EnvSpec.from_json(js)
    assert again == made.spec
    again.make().reset(seed=0)


def test_registration_is_idempotent_and_ids_registered():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        register_envs()
        register_envs()
    assert caught == []
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.entry_point == "fpb_env.envs.bridge_env:FPBBridgeEnv"
        assert spec.max_episode_steps >= 10_000


def test_make_with_module_prefix_without_import():
    code = ("import sys, gymnasium; assert 'fpb_env' not in sys.modules; "
            "env = gymnasium.make('fpb_env:fpb_env/FPBBridge-v0', synthetic_duration=1.0, "
            "tail_duration=0.0); "
            "env.reset(seed=0); env.step(env.action_space.sample()); print('ok')")  # fmt: skip
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().endswith("ok")


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gymnasium_make_vec(mode):
    envs = gym.make_vec("fpb_env/FPBBridge-v0", num_envs=2, vectorization_mode=mode, **SHORT)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, *envs.single_observation_space.shape)
    for _ in range(3):
        obs, rew, term, trunc, _ = envs.step(envs.action_space.sample())
    assert rew.shape == (2,) and np.all(np.isfinite(obs))
    envs.close()


def test_sb3_subproc_vec_env():
    """SubprocVecEnv's workers start fresh (forkserver): the "fpb_env:" prefix registers there."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("fpb_env:fpb_env/FPBBridgeFriction-v0", n_envs=2, seed=0,
                        vec_env_cls=SubprocVecEnv, env_kwargs=SHORT)  # fmt: skip
    obs = venv.reset()
    for _ in range(3):
        obs, rew, done, info = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert obs.shape == (2, 19) and rew.shape == (2,)
    venv.close()


SCRIPT = """
import numpy as np
import fpb_env  # registers the ids; forkserver workers re-import this main module
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

if __name__ == "__main__":
    venv = make_vec_env("fpb_env/FPBBridge-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                        env_kwargs={"synthetic_duration": 1.0, "tail_duration": 0.0})
    venv.reset()
    for _ in range(3):
        obs, rew, done, info = venv.step(np.zeros((2, 1), dtype=np.float32))
    venv.close()
    print("ok", obs.shape)
"""


def test_sb3_subproc_vec_env_plain_id_fork():
    """With fork the workers inherit the parent's registry, so the plain id works."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("fpb_env/FPBBridge-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
                        env_kwargs=SHORT, vec_env_kwargs={"start_method": "fork"})  # fmt: skip
    venv.reset()
    obs, rew, done, info = venv.step(np.zeros((2, 1), dtype=np.float32))
    assert obs.shape == (2, 19)
    venv.close()


@pytest.mark.expensive
def test_sb3_subproc_vec_env_plain_id_from_a_script(tmp_path):
    """A user script that imports fpb_env: forkserver workers re-import it (about 20 s)."""
    path = tmp_path / "train.py"
    path.write_text(SCRIPT)
    res = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok (2, 19)"


def test_reset_options():
    suite = [record(1, name="a"), record(2, name="b")]
    env = FPBBridgeEnv(ground_motions=suite, tail_duration=1.0)
    _, info = env.reset(seed=0, options={})
    assert info["ground_motion"] in ("a", "b") and 0.1 <= info["pga_g"] <= 0.8
    _, info = env.reset(options={"ground_motion": "b", "pga_g": 0.3})
    assert info["ground_motion"] == "b" and info["pga_g"] == pytest.approx(0.3)
    _, info = env.reset(options={"ground_motion": "a", "pga_g": None})
    assert env.ground_motion == suite[0] and info["record_seed"] is None
    gm = record(5, name="external")
    env.reset(options={"ground_motion": gm})
    assert env.ground_motion.name == "external"
    with pytest.raises(ValueError, match="'nope'"):
        env.reset(options={"ground_motion": "nope"})
    with pytest.raises(ValueError, match="'pga'"):
        env.reset(options={"pga": 0.3})
    syn = FPBBridgeEnv(**SHORT)
    with pytest.raises(ValueError, match="synthetic"):
        syn.reset(options={"ground_motion": "a"})
    _, info = syn.reset(seed=4, options={"pga_g": 0.25})
    assert info["pga_g"] == pytest.approx(0.25) and isinstance(info["record_seed"], int)


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(TypeError, match="bogus"):
        FPBBridgeEnv(bogus=1)
    with pytest.raises(TypeError, match="bogus"):
        gym.make("fpb_env/FPBBridge-v0", bogus=1)
    with pytest.raises(ValueError, match="control_dt"):
        FPBBridgeEnv(control_dt=0.012, dt=0.005)
    with pytest.raises(ValueError, match="weight_force"):
        FPBBridgeEnv(weight_force=-1.0)
    with pytest.raises(ValueError, match="control"):
        FPBBridgeEnv(control="pier")
    with pytest.raises(ValueError, match="observation"):
        FPBBridgeEnv(observation="camera")
    with pytest.raises(ValueError, match="friction_multiplier_range"):
        FPBBridgeEnv(control="friction", friction_multiplier_range=(2.0, 1.0))
    with pytest.raises(ValueError, match="ground_motions"):
        FPBBridgeEnv(ground_motions="no-such-source")
    with pytest.raises(ValueError, match="device"):
        FPBBridgeEnv(bridge="isolated")
    with pytest.raises(TypeError, match="abutment_stiffnes"):
        FPBBridgeEnv(bridge={"abutment_stiffnes": 5.0})
    with pytest.raises(ValueError, match="per_bearing"):
        FPBBridgeEnv(per_bearing=True)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_never_reaches_the_solver(bad):
    env = FPBBridgeEnv(**SHORT, control="both")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([0.5, 0.5], dtype=np.float32))
    st = env.stepper
    before = (
        st.z,
        st.f,
        st.status,
        st.v,
        st.ag_prev,
        st.step_count,
        env._k,
        env._level.copy(),
        env._a_prev.copy(),
    )
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.5, bad], dtype=np.float32))
    after = (
        st.z,
        st.f,
        st.status,
        st.v,
        st.ag_prev,
        st.step_count,
        env._k,
        env._level.copy(),
        env._a_prev.copy(),
    )
    for x, y in zip(before, after, strict=True):
        np.testing.assert_array_equal(x, y)
    env.step(np.array([0.5, 0.5], dtype=np.float32))  # the env is still usable
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.float32))


def test_out_of_range_actions_are_clipped():
    a, b = FPBBridgeEnv(**SHORT), FPBBridgeEnv(**SHORT)
    a.reset(seed=2)
    b.reset(seed=2)
    for _ in range(30):
        sa = a.step(np.array([7.0], dtype=np.float32))
        sb = b.step(np.array([1.0], dtype=np.float32))
    np.testing.assert_array_equal(sa[0], sb[0])
    assert sa[1:] == sb[1:] and sa[0][-1] == 1.0
    a.step([-3.0])  # lists work too
    assert a.step(-5.0)[0][-1] == -1.0


def test_step_after_the_end_raises():
    env = FPBBridgeEnv(synthetic_duration=0.5, tail_duration=0.0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, dtype=np.float32))
    env.reset(seed=0)
    done = False
    while not done:
        *_, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        done = term or trunc
    assert "peaks" in info
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1, dtype=np.float32))


def test_render_rgb_array():
    env = gym.make("fpb_env/FPBBridgeCombined-v0", render_mode="rgb_array", **SHORT)
    env.reset(seed=0)
    frame0 = env.render()
    for _ in range(50):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame0.shape == frame.shape and not np.array_equal(frame0, frame)
    env.close()
    env2 = pickle.loads(pickle.dumps(env.unwrapped))  # the figure is not pickled
    assert env2.render().shape == (480, 640, 3)


def test_version_and_exports():
    assert fpb_env.envs.FPBBridgeEnv is FPBBridgeEnv
    doc = FPBBridgeEnv.__doc__
    for section in ("## Description", "## Action Space", "## Observation Space", "## Rewards",
                    "## Starting State", "## Episode End", "## Arguments",
                    "## Version History"):  # fmt: skip
        assert section in doc


def test_record_video_wrapper(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.wrappers.RecordVideo(
        gym.make("fpb_env/FPBBridge-v0", render_mode="rgb_array", synthetic_duration=0.2,
                 tail_duration=0.0),
        str(tmp_path), episode_trigger=lambda i: True,
    )  # fmt: skip
    env.reset(seed=0)
    done = False
    while not done:
        *_, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_render_without_mode_returns_none():
    env = FPBBridgeEnv(**SHORT)
    env.reset(seed=0)
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        assert env.render() is None
