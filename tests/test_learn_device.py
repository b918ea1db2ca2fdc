"""The residual device law of ``agents.learn`` on the yielding-pier task: the zero-weight law is
the passive device level to 1e-9, each row runs its own weights, the features are bounded and
read the observed ductility, a short search starts at the passive and resumes exactly, the run
folder loads back, and the CLI's refusals (on a few short synthetic records at 2 g, strong
enough that the non-ductile piers yield)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_benchmark_reward import synthetic_records

import fpb_env  # noqa: F401
from agents.learn import evaluate, load_law, load_state, run_search
from agents.learn.cli import main as learn_main
from agents.learn.device_law import DEVICE_FEATURES, ResidualDeviceLaw
from agents.learn.law import law_class
from agents.passive import ConstantLevel
from fpb_env.benchmark.batch import BatchRunner, run_batch
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.tasks import DUCTILITY_KEY, TASKS, YIELD_BRIDGE, YIELD_ENV

TASK = TASKS[YIELD_ENV]
N = len(DEVICE_FEATURES)


@pytest.fixture(scope="module")
def setup():
    recs = [gm.scaled_to_pga(2.0) for gm in synthetic_records(3, duration=3.0)]
    refs = references(recs, conventional=False, bridge=YIELD_BRIDGE)
    runner = BatchRunner(TASK.env_id, None, 8, accumulate=False)
    return recs, refs, runner


def test_the_channel_picks_the_law():
    assert law_class("device") is ResidualDeviceLaw and law_class("friction").__name__ == "ResidualFrictionLaw"
    with pytest.raises(ValueError, match="channel='both'"):
        law_class("both")


def test_zero_weights_are_the_passive_level(setup):
    recs, refs, runner = setup
    law = ResidualDeviceLaw(runner.env.single_env, passive=0.11)
    got = evaluate(runner, law, TASK, refs, [(np.zeros(N), recs)])[0]
    eps = run_batch(ConstantLevel, recs, params={"level": 0.11}, runner=runner)
    want = np.array([TASK.score(e.measures, refs[e.record]) for e in eps])
    assert np.max(np.abs(got - want)) <= 1e-9
    assert max(e.measures[DUCTILITY_KEY] for e in eps) > 1.0  # the piers yield: the damage terms are in play
    moved = evaluate(runner, law, TASK, refs, [(np.r_[0.0, 0.3, np.zeros(N - 2)], recs)])[0]
    assert np.max(np.abs(moved - want)) > 1e-4  # a weight on the intensity moves the score


def test_each_row_runs_its_own_weights(setup):
    recs, refs, runner = setup
    law = ResidualDeviceLaw(runner.env.single_env, passive=0.1)
    a, b = np.linspace(-0.05, 0.1, N), np.r_[0.1, np.zeros(N - 1)]
    both = evaluate(runner, law, TASK, refs, [(a, recs), (b, recs)])
    alone = [evaluate(runner, law, TASK, refs, [(t, recs)])[0] for t in (a, b)]
    assert np.allclose(both[0], alone[0], rtol=0, atol=1e-12) and np.allclose(both[1], alone[1], rtol=0, atol=1e-12)
    assert not np.allclose(both[0], both[1])


def test_features_are_bounded_and_read_the_ductility(setup):
    env = setup[2].env.single_env
    u = env.unwrapped
    lab = u.observation_labels
    law = ResidualDeviceLaw(env, passive=0.1, control_dt=0.5)
    obs = np.zeros((3, len(lab)))
    obs[:, lab.index("ground_acc")] = np.array([20.0, 2.0, 0.0]) / u.observation_scales["ground_acc"]
    obs[:, lab.index("peak_pier_ductility")] = [0.5, 1.4, 9.0]  # the entry's value is the ductility
    obs[:, lab.index("peak_deck_disp")] = np.array([0.1, 1.0, 0.0]) / u.observation_scales["peak_deck_disp"]
    law.predict(obs, episode_start=np.ones(3, dtype=bool))
    f = law.features(obs)
    assert np.all((f >= 0) & (f <= 1))
    g = DEVICE_FEATURES.index
    assert f[0, g("intensity")] == 1.0 and f[1, g("intensity")] == pytest.approx(2.0 / 9.80665)
    assert f[1, g("intensity_sqrt")] == pytest.approx(np.sqrt(2.0 / 9.80665))
    assert list(f[:, g("ductility")]) == pytest.approx([0.0, 0.4, 1.0])
    assert list(f[:, g("disp_peak")]) == pytest.approx([0.5, 1.0, 0.0])


@pytest.mark.parametrize("kw, match", [({"theta": [1.0]}, f"theta must be {N}"),
                                       ({"theta": [np.inf] * N}, f"theta must be {N} finite"),
                                       ({"passive": -0.1}, "passive")])
def test_law_errors_name_the_field(setup, kw, match):
    with pytest.raises(ValueError, match=match):
        ResidualDeviceLaw(setup[2].env.single_env, **kw)


def test_the_law_needs_the_hinged_bridge():
    import gymnasium as gym

    with pytest.raises(ValueError, match="peak_pier_ductility"):
        ResidualDeviceLaw(gym.make("fpb_env/FPBBridge-v1"), passive=0.1)


def test_search_starts_at_the_passive_resumes_and_loads_back(setup, tmp_path):
    recs, refs, runner = setup
    train, val = recs[:2], recs[2:]
    kw = {"passive": 0.11, "seed": 2, "runner": runner, "popsize": 3, "sigma0": 0.1, "log": lambda s: None}
    whole = run_search(TASK, train, val, refs, generations=2, folder=tmp_path / "a", **kw)
    run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "b", **kw)
    resumed = run_search(TASK, train, val, refs, generations=2, folder=tmp_path / "b", **kw)
    assert whole["curve"] == resumed["curve"] and whole["best"] == resumed["best"]
    assert load_state(tmp_path / "a")["setup"]["channel"] == "device"
    from agents.learn.device_law import THETA_LOWER, THETA_UPPER

    for e in whole["curve"][1:]:  # every mean the search scored is a ratchet with a release
        assert np.all(np.array(e["mean_theta"]) >= THETA_LOWER) and np.all(np.array(e["mean_theta"]) <= THETA_UPPER)
    eps = run_batch(ConstantLevel, val, params={"level": 0.11}, runner=runner)
    passive_val = np.mean([TASK.score(e.measures, refs[e.record]) for e in eps])
    assert whole["curve"][0]["val_mean"] == pytest.approx(passive_val, abs=1e-9)
    assert whole["best"]["val"] <= whole["curve"][0]["val_mean"]
    cfg = {"law": "agents.learn.device_law.ResidualDeviceLaw", "features": list(DEVICE_FEATURES),
           "passive_level": 0.11, "selected": whole["best"]}  # fmt: skip
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    law = load_law(tmp_path, runner.env.single_env)
    assert isinstance(law, ResidualDeviceLaw) and np.array_equal(law.theta0, whole["best"]["theta"])
    (tmp_path / "config.json").write_text(json.dumps({**cfg, "law": "agents.nope.Law"}))
    with pytest.raises(ValueError, match="agents.nope.Law"):
        load_law(tmp_path, runner.env.single_env)


@pytest.mark.parametrize("argv, match", [
    (["search", "--task", "fpb_env/FPBBridge-v1"], "pier hinges"),
    (["search", "--task", "fpb_env/FPBBridgeCombined-v1"], "1-D friction or device task"),
    (["search", "--task", "fpb_env/FPBBridge2D-v0"], "1-D friction or device task"),
])
def test_cli_refuses_tasks_without_a_residual_law(argv, match, capsys):
    assert learn_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0]


def test_shipped_device_configs_select_on_validation_only():
    from pathlib import Path

    cfgs = sorted(Path(__file__).resolve().parents[1].glob("models/cmaes*_FPBBridgeYield-v0_seed*/config.json"))
    if not cfgs:
        pytest.skip("no yielding-task models shipped")
    for p in cfgs:
        cfg = json.loads(p.read_text())
        key = "val_objective" if "shear_limit" in cfg else "val_mean"  # the safety-aware search's penalised score
        vals = [e[key] for e in cfg["curve"]]
        assert cfg["law"] == "agents.learn.device_law.ResidualDeviceLaw"
        assert cfg["selected"]["val"] == min(vals) and cfg["selected"]["generation"] == vals.index(min(vals))


def test_the_search_keeps_the_weights_a_ratchet_with_a_release():
    from agents.learn.device_law import THETA_LOWER, THETA_UPPER

    x = np.array([-0.3, -0.2, 0.1, -0.05, 0.0, 0.4])
    t = ResidualDeviceLaw.theta_map(x)
    assert np.all(t >= THETA_LOWER) and np.all(t <= THETA_UPPER)
    assert list(t) == pytest.approx([-0.3, 0.2, 0.1, 0.05, 0.0, -0.4])  # reflected at 0, the bias free
    assert np.array_equal(ResidualDeviceLaw.theta_map(np.zeros(N)), np.zeros(N))  # x = 0 is the passive


def test_amplified_records_are_scaled_copies_named_by_factor(setup):
    from agents.learn.cli import amplified

    recs = setup[0][:2]
    out = amplified(recs, [1.0, 2.0])
    assert [g.name for g in out] == [recs[0].name, recs[1].name, f"{recs[0].name}@x2", f"{recs[1].name}@x2"]
    assert out[0] is recs[0] and np.array_equal(out[2].acceleration, 2.0 * recs[0].acceleration)


@pytest.mark.parametrize("scales", [["0"], ["1", "1"], ["nan"], ["11"]])
def test_cli_refuses_bad_train_scales(scales, capsys):
    assert learn_main(["search", "--task", YIELD_ENV, "--train-scales", *scales]) == 2
    assert "--train-scales must be" in capsys.readouterr().err
