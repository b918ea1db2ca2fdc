"""The policy search of ``agents.learn``: the zero-weight law is the passive setting, each row runs
its own weights, a short CMA-ES run resumes to the same result as an uninterrupted one, the
held-out table's invariants, and the CLI's refusals (on a few short synthetic records)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_benchmark_reward import synthetic_records

import fpb_env  # noqa: F401
from agents.learn import FEATURES, ResidualFrictionLaw, evaluate, load_state, run_search
from agents.learn.cli import main as learn_main
from agents.learn.heldout import heldout, heldout_text
from agents.passive import ConstantFriction
from fpb_env.benchmark.batch import BatchRunner, run_batch
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.tasks import RECENTRE_ENV, TASKS

TASK = TASKS[RECENTRE_ENV]


@pytest.fixture(scope="module")
def setup():
    recs = synthetic_records(3, duration=3.0)
    refs = references(recs, conventional=False)
    runner = BatchRunner(TASK.env_id, None, 8, accumulate=False)
    return recs, refs, runner


def test_zero_weights_are_the_passive(setup):
    recs, refs, runner = setup
    law = ResidualFrictionLaw(runner.env.single_env, passive=0.4)
    got = evaluate(runner, law, TASK, refs, [(np.zeros(len(FEATURES)), recs)])[0]
    eps = run_batch(ConstantFriction, recs, params={"level": 0.4}, runner=runner)
    want = np.array([TASK.score(e.measures, refs[e.record]) for e in eps])
    assert np.max(np.abs(got - want)) <= 1e-9
    # and a weight that moves the level changes the score (the identity is not vacuous)
    moved = evaluate(runner, law, TASK, refs, [(np.r_[0.3, np.zeros(len(FEATURES) - 1)], recs)])[0]
    assert np.max(np.abs(moved - want)) > 1e-4


def test_each_row_runs_its_own_weights(setup):
    recs, refs, runner = setup
    law = ResidualFrictionLaw(runner.env.single_env, passive=0.3)
    a, b = np.linspace(-0.2, 0.4, len(FEATURES)), np.r_[0.0, 0.7, np.zeros(len(FEATURES) - 2)]
    both = evaluate(runner, law, TASK, refs, [(a, recs), (b, recs)])
    alone = [evaluate(runner, law, TASK, refs, [(t, recs)])[0] for t in (a, b)]
    assert np.allclose(both[0], alone[0], rtol=0, atol=1e-12) and np.allclose(both[1], alone[1], rtol=0, atol=1e-12)
    assert not np.allclose(both[0], both[1])


def test_features_are_bounded_and_release_latches(setup):
    _, _, runner = setup
    env = runner.env.single_env
    u = env.unwrapped
    law = ResidualFrictionLaw(env, passive=0.5, control_dt=0.5)
    obs = np.zeros((2, len(u.observation_labels)))
    col = u.observation_labels.index("ground_acc")
    obs[:, col] = np.array([30.0, 30.0]) / u.observation_scales["ground_acc"]
    obs[:, u.observation_labels.index("deck_vel")] = np.array([5.0, 0.1]) / u.observation_scales["deck_vel"]
    law.predict(obs, episode_start=np.array([True, True]))
    f = law.features(obs)
    assert np.all((f >= 0) & (f <= 1)) and f[0, 1] == 1.0 and f[1, 1] == pytest.approx(np.sqrt(0.2))
    obs[:, col] = 0.0
    for _ in range(6):  # 3 s of quiet at control_dt 0.5 s
        f = law.features(obs)
    assert list(f[:, FEATURES.index("released")]) == [1.0, 1.0]


@pytest.mark.parametrize("kw, match", [({"theta": [1.0, 2.0]}, "theta must be 7"),
                                       ({"theta": [np.nan] * 7}, "theta must be 7 finite"),
                                       ({"passive": True}, "passive"), ({"passive": 1.5}, "passive")])
def test_law_errors_name_the_field(setup, kw, match):
    with pytest.raises(ValueError, match=match):
        ResidualFrictionLaw(setup[2].env.single_env, **kw)


def test_search_starts_at_the_passive_and_resumes_exactly(setup, tmp_path):
    recs, refs, runner = setup
    train, val = recs[:2], recs[2:]
    kw = {"passive": 0.4, "seed": 3, "runner": runner, "popsize": 3, "sigma0": 0.3, "log": lambda s: None}
    whole = run_search(TASK, train, val, refs, generations=2, folder=tmp_path / "a", **kw)
    run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "b", **kw)
    assert len(load_state(tmp_path / "b")["curve"]) == 2
    resumed = run_search(TASK, train, val, refs, generations=2, folder=tmp_path / "b", **kw)
    assert whole["curve"] == resumed["curve"] and whole["best"] == resumed["best"]
    assert np.array_equal(whole["es"].mean, resumed["es"].mean)
    c0 = whole["curve"][0]
    eps = run_batch(ConstantFriction, val, params={"level": 0.4}, runner=runner)
    assert c0["val_mean"] == pytest.approx(np.mean([TASK.score(e.measures, refs[e.record]) for e in eps]), abs=1e-9)
    assert whole["best"]["val"] <= c0["val_mean"]  # selection never picks worse than the passive on validation
    assert whole["curve"][2]["evaluations"] == 6
    with pytest.raises(ValueError, match="other"):
        run_search(TASK, train, val, refs, generations=2, folder=tmp_path / "a", **{**kw, "seed": 4})


def test_heldout_table(setup):
    recs, refs, _ = setup
    thetas = {"seed0": np.zeros(len(FEATURES)), "seed1": np.r_[-0.2, 0.5, np.zeros(len(FEATURES) - 2)]}
    r = heldout(TASK, recs, refs, 0.4, thetas, n_boot=50, log=lambda s: None)
    assert r["per_seed"]["seed0"]["diff_passive"]["mean"] == pytest.approx(0.0, abs=1e-12)
    pr = r["per_record"]
    sm = np.mean([list(pr["seed0"].values()), list(pr["seed1"].values())], axis=0)
    assert np.allclose(list(pr["seed mean"].values()), sm)
    b, c = r["passive_ceiling"]["mean"], r["causal_ceiling"]["mean"]
    if b > c:
        assert r["seed_mean"]["fraction_b_to_c"] == pytest.approx((b - sm.mean()) / (b - c))
    assert r["spread"]["min"] <= r["spread"]["max"]
    assert "held-out evaluation" in heldout_text(r)


@pytest.mark.parametrize("argv, match", [
    (["search", "--task", "fpb_env/FPBBridge-v1"], "pier hinges"),
    (["search", "--task", "nope"], "task must be one of"),
    (["search", "--task", RECENTRE_ENV, "--seeds", "1", "1"], "distinct"),
    (["search", "--task", RECENTRE_ENV, "--sigma0", "0"], "sigma0"),
    (["evaluate", "--task", RECENTRE_ENV, "--folder", "/nonexistent"], "run search first"),
    (["search", "--task", RECENTRE_ENV, "--shear-limit", "1.05"], "go together"),
    (["search", "--task", RECENTRE_ENV, "--shear-weight", "2"], "go together"),
    (["search", "--task", RECENTRE_ENV, "--shear-limit", "0", "--shear-weight", "2"], "--shear-limit must"),
    (["search", "--task", RECENTRE_ENV, "--shear-limit", "1.05", "--shear-weight", "nan"], "--shear-weight must"),
    (["evaluate", "--task", RECENTRE_ENV, "--prefix", "a/b"], "--prefix"),
])
def test_cli_refuses_before_any_work(argv, match, capsys):
    assert learn_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0]


def test_shipped_configs_select_on_validation_only():
    """Every shipped model's selection is the lowest validation score of its curve (never test)."""
    from pathlib import Path

    cfgs = sorted(Path(__file__).resolve().parents[1].glob("models/cmaes_*/config.json"))
    if not cfgs:
        pytest.skip("no cmaes models shipped")
    for p in cfgs:
        cfg = json.loads(p.read_text())
        vals = [e["val_mean"] for e in cfg["curve"]]
        assert cfg["selected"]["val"] == min(vals)
        assert cfg["selected"]["generation"] == vals.index(min(vals))


def test_load_law_reads_a_run_folder(setup, tmp_path):
    from agents.learn import load_law

    env = setup[2].env.single_env
    theta = np.linspace(-0.1, 0.1, len(FEATURES))
    (tmp_path / "config.json").write_text(json.dumps({"features": list(FEATURES), "passive_level": 0.3,
                                                      "selected": {"theta": theta.tolist()}}))  # fmt: skip
    law = load_law(tmp_path, env)
    assert law.params["passive"] == 0.3 and np.array_equal(law.theta0, theta)
    with pytest.raises(ValueError, match="no config.json"):
        load_law(tmp_path / "none", env)


def test_cli_evaluate_refuses_an_existing_out(tmp_path, capsys):
    d = tmp_path / f"cmaes_{RECENTRE_ENV.split('/')[-1]}_seed0"
    d.mkdir()
    (d / "config.json").write_text("{}")
    out = tmp_path / "r.json"
    out.write_text("{}")
    argv = ["evaluate", "--task", RECENTRE_ENV, "--seeds", "0", "--folder", str(tmp_path), "--out", str(out)]
    assert learn_main(argv) == 2
    assert "use --overwrite" in capsys.readouterr().err


def test_shear_penalty_term():
    from agents.learn.search import shear_penalty

    assert shear_penalty(np.array([0.9, 1.05, 1.10, 1.30]), 1.05, 2.0) == pytest.approx(2.0 * (0.05 + 0.25) / 4)
    assert shear_penalty(np.array([0.5, 1.0]), 1.05, 10.0) == 0.0  # under the line: no penalty


def test_safe_search_penalises_shear_and_selects_on_it(setup, tmp_path):
    from agents.learn.search import shear_penalty
    from fpb_env.benchmark.criterion import inverse

    recs, refs, runner = setup
    train, val = recs[:2], recs[2:]
    eps = run_batch(ConstantFriction, recs, params={"level": 0.4}, runner=runner)
    j1 = {e.record: e.measures["J1"] * inverse(refs[e.record]["isolated"]["J1"]) for e in eps}
    limit = 0.5 * min(j1.values())  # a line every short record crosses, so the term is not vacuous
    kw = {"passive": 0.4, "seed": 1, "runner": runner, "popsize": 3, "sigma0": 0.3, "log": lambda s: None}
    st = run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "s", shear_limit=limit,
                    shear_weight=2.0, **kw)  # fmt: skip
    c0 = st["curve"][0]
    want_tr = shear_penalty(np.array([j1[g.name] for g in train]), limit, 2.0)
    want_va = shear_penalty(np.array([j1[g.name] for g in val]), limit, 2.0)
    assert want_tr > 0 and c0["train_penalty"] == pytest.approx(want_tr, abs=1e-12)
    assert c0["val_penalty"] == pytest.approx(want_va, abs=1e-12)
    assert c0["train_best"] == pytest.approx(c0["train_mean"] + want_tr, abs=1e-12)  # the objective holds the term
    objs = [e["val_objective"] for e in st["curve"]]
    assert st["best"]["val"] == min(objs) and st["best"]["generation"] == objs.index(min(objs))
    assert st["best"]["val"] == pytest.approx(st["best"]["val_score"] + st["best"]["val_penalty"])
    # a checkpoint of one weight never resumes under another, nor as the plain search
    for other in ({"shear_limit": limit, "shear_weight": 3.0}, {}):
        with pytest.raises(ValueError, match="other"):
            run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "s", **other, **kw)
    with pytest.raises(ValueError, match="shear_weight needs a shear_limit"):
        run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "t", shear_weight=1.0, **kw)
    with pytest.raises(ValueError, match="shear_weight must be positive"):
        run_search(TASK, train, val, refs, generations=1, folder=tmp_path / "t", shear_limit=1.05, **kw)


def test_shipped_safe_configs_select_on_penalised_validation():
    """The safety-aware models' selection is the lowest penalised validation score (never test)."""
    from pathlib import Path

    cfgs = sorted(Path(__file__).resolve().parents[1].glob("models/cmaes-safe_*/config.json"))
    if not cfgs:
        pytest.skip("no safety-aware cmaes models shipped")
    for p in cfgs:
        cfg = json.loads(p.read_text())
        assert cfg["shear_limit"] > 0 and cfg["shear_weight"] > 0
        objs = [e["val_mean"] + e["val_penalty"] for e in cfg["curve"]]
        assert cfg["selected"]["val"] == pytest.approx(min(objs), abs=1e-12)
        assert cfg["selected"]["generation"] == objs.index(min(objs))
