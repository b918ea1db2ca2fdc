"""Issue 19, section 4, library side: sizes checked before allocating, records shorter than one
step refused, inputs a configuration does not use still checked. Each refusal names the argument
and comes before any work (no reset, no simulation, within seconds)."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

import fpb_env  # noqa: F401  (registers the ids)
from fpb_env import GroundMotion, paper_bridge
from fpb_env.envs import _vec_rows
from fpb_env.envs.bridge_env import FPBBridgeEnv
from fpb_env.envs.vector_env import FPBBridgeVectorEnv

BLIP = GroundMotion(np.ones(2), 0.01, "blip")  # 0.01 s: shorter than the 0.02 s control step


@pytest.mark.parametrize("n", [10**7, 10**5])
def test_num_envs_over_the_memory_budget_is_refused_before_allocating(n):
    FPBBridgeVectorEnv(2)  # the kernels loaded (or compiled) first: not what is timed
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=rf"num_envs={n}\) would need about .* over the limit of 4 GiB") as info:
        gym.make_vec("fpb_env/FPBBridge-v1", num_envs=n)
    assert "FPB_ENV_MAX_BYTES" in str(info.value)
    assert time.perf_counter() - t0 < 10.0


def test_num_envs_budget_follows_the_limit(monkeypatch):
    FPBBridgeVectorEnv(64)
    monkeypatch.setenv("FPB_ENV_MAX_BYTES", "1M")
    with pytest.raises(ValueError, match=r"num_envs=64\).*over the limit of 1 MiB"):
        FPBBridgeVectorEnv(64)


def test_a_long_vector_reset_reports_its_progress(monkeypatch, capsys):
    monkeypatch.setattr(_vec_rows, "PROGRESS_AFTER", 0.0)
    monkeypatch.setattr(_vec_rows, "PROGRESS_EVERY", 0.0)
    venv = FPBBridgeVectorEnv(128, synthetic_duration=1.0, tail_duration=0.2)
    venv.reset(seed=0)
    err = capsys.readouterr().err
    assert "FPBBridgeVectorEnv: drew the records of 64/128 sub-envs" in err
    assert "128/128" in err


def test_a_short_reset_is_silent(capsys):
    FPBBridgeVectorEnv(4, synthetic_duration=1.0, tail_duration=0.2).reset(seed=0)
    assert "FPBBridgeVectorEnv" not in capsys.readouterr().err


@pytest.mark.parametrize("make", [lambda gm: FPBBridgeEnv(ground_motions=gm),
                                  lambda gm: FPBBridgeVectorEnv(2, ground_motions=gm),
                                  lambda gm: FPBBridgeEnv(ground_motions={"mix": ["synthetic", [gm]]})])  # fmt: skip
def test_a_record_shorter_than_one_step_is_refused_at_construction(make):
    with pytest.raises(ValueError, match=r"the record 'blip' lasts 0.01 s, shorter than one control step"):
        make(BLIP)


def test_a_record_shorter_than_one_step_is_refused_at_reset():
    env = FPBBridgeEnv(synthetic_duration=1.0)
    with pytest.raises(ValueError, match=r"options\['ground_motion'\]: the record 'blip' lasts 0.01 s"):
        env.reset(seed=0, options={"ground_motion": BLIP})
    venv = FPBBridgeVectorEnv(2, synthetic_duration=1.0)
    with pytest.raises(ValueError, match=r"options\['ground_motion'\]: the record 'blip'"):
        venv.reset(seed=0, options={"ground_motion": BLIP})
    with pytest.raises(ValueError, match=r"synthetic_duration = 0.01 s is shorter than one control step"):
        FPBBridgeEnv(synthetic_duration=0.01)
    # one control step of record is enough
    FPBBridgeEnv(ground_motions=GroundMotion(np.ones(3), 0.01, "step"))


@pytest.mark.parametrize("config, name, value", [
    ("hinged", "abutment_node_mass", -5), ("isolated", "device_capacity", -1), ("conventional", "device_capacity", 0),
    ("isolated", "abutment_node_mass", float("nan")),
])  # fmt: skip
def test_overrides_a_configuration_does_not_use_are_still_checked(config, name, value):
    with pytest.raises(ValueError, match=rf"{name} must be (positive|a finite number)"):
        paper_bridge(config, **{name: value})


def test_a_study_s_records_are_sized_before_they_are_generated():
    pytest.importorskip("pandas")
    from fpb_env.studies import Records
    from fpb_env.studies.records import load_records

    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"records: 1000000000 synthetic records .* over the limit"):
        load_records(Records("synthetic", n=10**9))
    assert time.perf_counter() - t0 < 1.0
