"""One env core: the front ends read no private attributes of other objects, the config's
defaults are the env's, the kernel records are built by their factories, and the modules stay
small."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np

import fpb_env  # noqa: F401
from fpb_env._compiled import layout
from fpb_env.envs import FPBBridgeEnv
from fpb_env.envs._core import EnvConfig, EnvCore
from fpb_env.envs.vector_env import FPBBridgeVectorEnv

PKG = Path(fpb_env.__file__).resolve().parent
FRONT_ENDS = ("envs/bridge_env.py", "envs/vector_env.py", "envs/sb3_vec.py", "envs/_vec_rows.py")
OWNED = ["envs/*.py", "_compiled/kernel.py", "_compiled/env_kernels.py", "_compiled/vec_kernel.py",
         "_compiled/shear_balance.py", "_compiled/linalg.py", "_compiled/layout.py",
         "sim/simulator.py", "sim/batch.py", "registration.py"]  # fmt: skip


def private_reads(path: Path) -> list[str]:
    """``x._name`` attribute reads where ``x`` is not ``self``/``cls`` (dunders and a
    namedtuple's ``_replace`` / ``_fields`` excepted)."""
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
            continue
        if node.attr.startswith("__") or node.attr in ("_replace", "_fields", "_asdict"):
            continue
        if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
            continue
        found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_front_ends_read_no_private_attributes_of_other_objects():
    found = [hit for name in FRONT_ENDS for hit in private_reads(PKG / name)]
    assert found == []


def test_config_defaults_are_the_env_defaults():
    env = inspect.signature(FPBBridgeEnv.__init__).parameters
    cfg = inspect.signature(EnvConfig.resolve).parameters
    assert set(env) - {"self", "render_mode"} == set(cfg) - {"cls"}
    for name, p in cfg.items():
        assert p.default == env[name].default, name


def test_vector_env_is_configured_from_the_core():
    venv = FPBBridgeVectorEnv(2, control="both", synthetic_duration=2.0)
    assert isinstance(venv.core, EnvCore) and venv.config is venv.core.config
    assert venv._single_env is None  # built only when asked for
    assert venv.single_env.control == "both" and venv.single_env.config is venv.config


def test_records_and_named_slots():
    env = FPBBridgeEnv()
    st = env.stepper
    assert isinstance(st.step_model, layout.StepModel) and isinstance(st.history, layout.History)
    assert isinstance(env.core.program, layout.MeasureProgram)
    assert isinstance(env.core.action_map, layout.ActionMap)
    assert layout.N_OUT == layout.OUT_REWARD + 1 == 11
    assert len(layout.INFO_KEYS) == layout.N_INFO
    assert layout.INFO_KEYS[layout.INFO_SLIDING] == "max_sliding_cm"
    assert layout.INFO_KEYS[layout.INFO_TERMS + layout.TERM_ACTION] == "reward_action"
    # the ag array grows by _replace: the other fields are the same arrays
    venv = FPBBridgeVectorEnv(2, synthetic_duration=2.0, tail_duration=0.0)
    before = venv._st
    venv.reset(seed=0)
    venv.reset(seed=0, options={"ground_motion": fpb_env.GroundMotion(np.zeros(4000), 0.01),
                                   "pga_g": None})
    assert venv._st.ag.shape[1] > before.ag.shape[1] and venv._st.z is before.z


def test_info_and_reward_come_from_the_kernel_terms():
    env = FPBBridgeEnv(synthetic_duration=2.0)
    env.reset(seed=1)
    _, r, _, _, info = env.step(np.full(1, 0.5, np.float32))
    terms = [info[k] for k in ("reward_shear", "reward_disp", "reward_force", "reward_action")]
    assert r == ((terms[0] + terms[1]) + terms[2]) + terms[3] + info["reward_termination"]


def test_modules_stay_small():
    sizes = {p.relative_to(PKG).as_posix(): len(p.read_text().splitlines())
             for pattern in OWNED for p in PKG.glob(pattern)}  # fmt: skip
    assert sizes and max(sizes.values()) <= 450, sizes
