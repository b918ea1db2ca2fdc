"""fpb_env.benchmark: the criterion defined once (the score and the v1 reward's weights), and the
old ``agents`` paths that are the library's own objects."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

import fpb_env.benchmark as bm
from fpb_env._compiled.layout import TERM_DISP, TERM_FORCE, TERM_SHEAR
from fpb_env.benchmark.criterion import TERMS, record_score, reward_inverses

ISO = {"J1": 2.0, "J3": 0.5, "J9": 0.0}
HINGED = {"J1": 1.0, "J3": 0.01, "J9": 0.8}


def test_terms_are_in_the_reward_kernels_order():
    # the reward kernel reads the weights at TERM_SHEAR, TERM_DISP, TERM_FORCE
    assert (TERM_SHEAR, TERM_DISP, TERM_FORCE) == (0, 1, 2)
    assert TERMS == (("J1", "isolated"), ("J3", "isolated"), ("J9", "hinged"))


def test_record_score_closed_form_and_edges():
    ref = {"isolated": ISO, "hinged": HINGED}
    row = {"J1": 1.0, "J3": 0.25, "J9": 0.4}
    assert record_score(row, ref) == (1.0 / 2.0 + 0.25 / 0.5 + 0.4 / 0.8) / 3.0
    assert record_score(ISO, ref) == pytest.approx(2.0 / 3.0)  # the isolated bridge: (1, 1, 0)
    # no device force: the hinged reference is not read at all
    assert record_score({"J1": 1.0, "J3": 0.25, "J9": 0.0}, {"isolated": ISO}) == pytest.approx(1.0 / 3.0)
    # zero isolated peaks: zero terms; a zero hinged force with a device force: infinite
    zero = {"isolated": {"J1": 0.0, "J3": 0.0}, "hinged": {"J9": 0.0}}
    assert record_score({"J1": 1.0, "J3": 1.0, "J9": 0.0}, zero) == 0.0
    assert record_score({"J1": 1.0, "J3": 1.0, "J9": 0.1}, zero) == math.inf


def test_reward_inverses_follow_the_same_rules():
    w = reward_inverses((2.0, 0.5, 0.0), (1.0, 0.01, 0.8), device_can_carry=True)
    assert np.array_equal(w, [1 / 2.0, 1 / 0.5, 1 / 0.8])
    # the weights x the peaks, over the terms, is the score of those peaks
    peaks = {"J1": 1.0, "J3": 0.25, "J9": 0.4}
    ref = {"isolated": {"J1": 2.0, "J3": 0.5}, "hinged": {"J9": 0.8}}
    assert sum(w * [peaks[t] for t, _ in TERMS]) / len(TERMS) == pytest.approx(record_score(peaks, ref), rel=1e-15)
    assert np.array_equal(reward_inverses((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), device_can_carry=True), [0, 0, 0])
    assert np.array_equal(reward_inverses((1.0, 1.0, 0.0), (0.0, 0.0, 0.0), device_can_carry=False), [1, 1, 0])
    with pytest.raises(ValueError, match="F_hinged is 0 on record 'quake'"):
        reward_inverses((1.0, 1.0, 0.0), (1.0, 1.0, 0.0), device_can_carry=True, name="quake")


def test_the_v1_reward_uses_the_criterion():
    # one definition: the env's references module takes its weights from the criterion
    from fpb_env.envs import _benchmark

    assert _benchmark.reward_inverses is reward_inverses


@pytest.mark.parametrize("old, new", [
    ("agents.evaluation.batch", "fpb_env.benchmark.batch"),
    ("agents.evaluation.cache", "fpb_env.benchmark.cache"),
    ("agents.evaluation.single", "fpb_env.benchmark.single"),
    ("agents.evaluation.common", "fpb_env.benchmark.settings"),
    ("agents.base", "fpb_env.benchmark.controller"),
    ("agents.fast_policy", "fpb_env.benchmark.fast_policy"),
])  # fmt: skip
def test_old_module_paths_are_the_library_modules(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_old_names_are_the_library_objects():
    import agents
    import agents.evaluation as ev
    import agents.evaluation.scoring as scoring
    import agents.passive as passive

    for name in ev.__all__:
        if name not in ("tune", "TuneResult"):  # the comparison's tuning stays in agents
            assert getattr(ev, name) is getattr(bm, name), name
    for name in ("record_score", "references", "conventional_measures"):
        assert getattr(scoring, name) is getattr(bm, name), name
    for name in ("ConstantLevel", "ConstantFriction", "isolated", "hinged", "friction_low", "friction_high",
                 "conventional_result"):  # fmt: skip
        assert getattr(passive, name) is getattr(bm, name), name
    assert agents.Controller is bm.Controller and agents.ConstantLevel is bm.ConstantLevel


def test_policy_paths_and_action_maps():
    pytest.importorskip("stable_baselines3")
    import agents.action_maps as am
    import agents.policy as ap
    import agents.rl as rl
    from fpb_env.benchmark import policy, policy_maps

    assert ap.load_policy is rl.load_policy is policy.load_policy is bm.load_policy
    assert ap.RLPolicy is policy.RLPolicy and rl.parse_wrappers is policy_maps.parse_wrappers
    assert sorted(ap.ALGOS) == sorted(policy.ALGO_NAMES)
    assert all(ap.ALGOS[n] is policy.algo_class(n) for n in policy.ALGO_NAMES)
    # the library applies the map of every action-map wrapper agents trains with, and only those
    assert set(policy_maps.POLICY_ACTION_MAPS) == set(am.ACTION_MAPS)
    assert am.log_level is policy_maps.log_level and am.action_map_of is policy_maps.action_map_of


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        bm.nope  # noqa: B018
