"""The bidirectional task and its comparison (issue 21 section 4, issue 22 sections 2 and 4).

The task's identity (the registered id's float64 return is minus the task's score, recomputed
from independent ``simulate_2d`` runs with the lagged capacities), the batched 2-D evaluation
against the single env, the per-direction laws, the reference rows, the command's refusals by
name and an end-to-end run on short synthetic pairs; ``compare --task`` of a 1-D task against
the plain command. Short records throughout (a few seconds).
"""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import fpb_env  # noqa: F401  (registers the ids)
from agents.compare import main as compare_main
from agents.compare.main2d import ONE_D_ONLY
from agents.compare.runs2d import ORACLE_2D, oracle_rows, reference_rows, synthetic_training_pairs
from agents.control2d import ConstantLevels, PerDirection, direction_labels, per_direction
from agents.semi_active import LyapunovBangBang
from fpb_env.benchmark.batch2d import (
    BIDIRECTIONAL_ENV,
    BatchRunner2D,
    criteria_of,
    raw_criteria,
    references_2d,
    run_batch_2d,
    specs_of,
)
from fpb_env.benchmark.criterion import record_score
from fpb_env.benchmark.tasks import TASKS, task
from fpb_env.motion.pairs import GroundMotionPair


def short_pairs(n: int = 2, duration: float = 2.0) -> list[GroundMotionPair]:
    """Synthetic pairs of ``duration`` seconds (the training pairs' generator), renamed."""
    return [GroundMotionPair(p.h1, p.h2, p.dt, f"short_{i}") for i, p in
            enumerate(synthetic_training_pairs(n, duration))]  # fmt: skip


def test_the_bidirectional_task_is_registered_with_its_splits():
    tk = task(BIDIRECTIONAL_ENV)
    assert tk is TASKS[BIDIRECTIONAL_ENV] and tk.bidirectional and tk.score is record_score
    assert tk.channel == "devices" and tk.incidence_deg == (0.0,)
    assert tk.train == ("synthetic-pairs-train", "farfield-pairs") and tk.test == ("nearfield-pairs",)
    assert not any(t.bidirectional for k, t in TASKS.items() if k != BIDIRECTIONAL_ENV)


def test_return_of_the_registered_id_is_minus_the_task_score():
    """Varying actions with the default 0.02 s actuator lag under ``fpb_env/FPBBridge2D-v0``: the
    float64 return is minus the task's score of three independent ``simulate_2d`` runs (the
    episode's lagged capacities, every substep; devices at 0; devices at 1)."""
    from fpb_env.biaxial import simulate_2d

    pair = short_pairs(1, 2.0)[0]
    env = gym.make(BIDIRECTIONAL_ENV, ground_motions=pair, pga_range_g=None, incidence_deg=30.0, tail_duration=0.5,
                   displacement_capacity=math.inf)  # fmt: skip
    u = env.unwrapped
    rng = np.random.default_rng(5)
    env.reset(seed=0)
    ret, levels, done = 0.0, [], False
    d = math.exp(-u.sim_dt / 0.02)
    lev = np.zeros(2)
    while not done:
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        cmd = 0.5 * (np.clip(a.astype(np.float64), -1, 1) + 1.0)
        for _ in range(u.substeps):  # the lag, exact per substep (the env's documented map)
            lev = cmd + (lev - cmd) * d
            levels.append(lev.copy())
        _, r, done, _, info = env.step(a)
        ret += r
    core = u.core
    n = len(levels)

    def run(cap_dev):
        cap = np.ones((n, core.q))
        cap[:, list(core.maps.devices)] = cap_dev
        res = simulate_2d(u.model, pair, u.sim_dt, incidence_deg=30.0, capacity=cap, duration=n * u.sim_dt)
        fd = np.hypot(res.x.device_force, res.y.device_force).max()
        return raw_criteria((res.pier_shear_resultant.max(), res.bearing_sliding_resultant.max(), fd),
                            u.config.weight)  # fmt: skip

    raw = run(np.array(levels))
    ref = {"isolated": run(np.zeros((n, 2))), "hinged": run(np.ones((n, 2)))}
    score = task(BIDIRECTIONAL_ENV).score(raw, ref)
    assert 0.0 < score and ret == pytest.approx(-score, rel=1e-9, abs=1e-12)
    assert u.episode_result()["score"] == pytest.approx(score, rel=1e-9)


def test_batched_episodes_are_the_single_envs_and_run_many_is_run():
    pairs = short_pairs(2, 1.5)
    refs = references_2d(pairs, (0.0, 40.0), conventional=False)
    runner = BatchRunner2D(None, 3)  # fewer rows than episodes: rows take turns
    env = runner.env.single_env
    law = per_direction(LyapunovBangBang)
    one = run_batch_2d(law, pairs, incidence_deg=(0.0, 40.0), params={"high": 0.2}, refs=refs, runner=runner)
    both = runner.run_many([(ConstantLevels(env, level=0.1, level_y=0.3), specs_of(pairs, (0.0, 40.0))),
                            (law(env, high=0.2), specs_of(pairs, (0.0, 40.0)))], refs)  # fmt: skip
    assert [e.ret for e in both[1]] == [e.ret for e in one]
    for e in one:
        assert e.score == pytest.approx(-e.ret, rel=1e-12)
    single = gym.make(BIDIRECTIONAL_ENV, ground_motions="synthetic", pga_range_g=None, tail_duration=5.0,
                      displacement_capacity=math.inf).unwrapped  # fmt: skip
    for k, (th, p) in enumerate([(th, p) for th in (0.0, 40.0) for p in pairs]):
        ctrl = ConstantLevels(single, level=0.1, level_y=0.3)
        obs, _ = single.reset(seed=0, options={"ground_motion": p, "pga_g": None, "incidence_deg": th})
        ret, done = 0.0, False
        while not done:
            a, _ = ctrl.predict(obs)
            obs, r, done, _, _ = single.step(a)
            ret += r
        assert both[0][k].ret == ret  # bit for bit: the vector env's rows are the single env
        assert both[0][k].record == (p.name if th == 0.0 else f"{p.name}@40")


def test_per_direction_law_reads_its_own_direction():
    env = gym.make(BIDIRECTIONAL_ENV, ground_motions="synthetic").unwrapped
    labels = env.observation_labels
    x, y = direction_labels(labels, "x"), direction_labels(labels, "y")
    assert len(set(x)) == len(labels) == len(set(y))
    assert x[labels.index("deck_disp_x")] == "deck_disp" == y[labels.index("deck_disp_y")]
    assert x[labels.index("prev_action0")] == "prev_action0" == y[labels.index("prev_action1")]
    ctrl = PerDirection(env, LyapunovBangBang, high=0.3, low=0.05)
    obs = np.zeros(len(labels))
    obs[labels.index("deck_disp_x")], obs[labels.index("deck_vel_x")] = 0.1, 0.1  # moving away: dissipate
    obs[labels.index("deck_disp_y")], obs[labels.index("deck_vel_y")] = 0.1, -0.1  # returning: release
    a, _ = ctrl.predict(obs, episode_start=np.array([True]))
    np.testing.assert_allclose(0.5 * (a + 1.0), [0.3, 0.05], rtol=1e-6)
    with pytest.raises(ValueError, match="law must be"):
        PerDirection(env, None)
    with pytest.raises(ValueError, match="level_y"):
        ConstantLevels(env, level=0.1, level_y=1.5)


def test_reference_rows_and_the_oracle():
    pairs = short_pairs(2, 1.5)
    refs = references_2d(pairs)
    keys = [(p.name, "s", 0) for p in pairs]
    rows = reference_rows(keys, refs, None)
    iso = [r for r in rows if r["controller"] == "isolated"]
    assert [r["score"] for r in iso] == [2.0 / 3.0] * 2
    conv = [r for r in rows if r["controller"] == "conventional"]
    assert all(r["J1_conv"] == 1.0 and r["J1_iso"] > 1.0 for r in conv)
    hinged = [r for r in rows if r["controller"] == "hinged"]
    assert all(r["J9_hinged"] == 1.0 for r in hinged)
    orc = oracle_rows(rows)
    assert {r["controller"] for r in orc} == {ORACLE_2D}
    for r in orc:
        assert r["score"] == min(x["score"] for x in rows if x["record"] == r["record"] and x["group"] == "passive")
    ref = refs[pairs[0].name]
    assert criteria_of(ref["isolated"], ref)["score"] == record_score(ref["isolated"], ref)


@pytest.mark.parametrize("opt", [o for o, _, _ in ONE_D_ONLY])
def test_one_d_options_are_refused_for_the_2d_task_before_any_work(opt, capsys, tmp_path):
    extra = {"--records": ["--records"], "--rl": ["--rl", "x"], "--n-synthetic": ["--n-synthetic", "5"],
             "--clairvoyant-budget": ["--clairvoyant-budget", "5"]}.get(opt, [opt])  # fmt: skip
    out = tmp_path / "o"
    assert compare_main(["--task", BIDIRECTIONAL_ENV, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and opt in err and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize("argv, match", [
    (["--task", "fpb_env/Nope-v0"], "task must be one of"),
    (["--task", "fpb_env/FPBBridgeRecentre-v0", "--clairvoyant-budget", "5"], "--clairvoyant-budget"),
    (["--task", "fpb_env/FPBBridge-v1", "--records"], "--records"),
    (["--headroom", "--task", BIDIRECTIONAL_ENV, "--bootstrap", "0"], "--bootstrap"),
])  # fmt: skip
def test_task_errors_name_the_option(argv, match, capsys, tmp_path):
    assert compare_main([*argv, "--out", str(tmp_path / "o.json" if "--headroom" in argv else tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and match in err


def test_the_2d_comparison_end_to_end(monkeypatch, tmp_path, capsys):
    """``compare --task <2-D> --quick`` on two 1.5 s test pairs and two 1.5 s training pairs:
    every output written, the table printed, the isolated bridge at 2/3, the oracle below
    every passive level."""
    import agents.compare.main2d as m2
    import agents.compare.runs2d as r2

    test = short_pairs(2, 1.5)
    monkeypatch.setattr(m2, "test_pairs", lambda tk, fema: [("nearfield-pairs", test)])
    monkeypatch.setattr(r2, "synthetic_training_pairs", lambda n=8, duration=20.0: [
        GroundMotionPair(p.h1, p.h2, p.dt, f"tr_{p.name}") for p in short_pairs(2, 1.5)])  # fmt: skip
    out = tmp_path / "c"
    argv = ["--task", BIDIRECTIONAL_ENV, "--quick", "--out", str(out), "--cache", str(tmp_path / "cache"),
            "--bootstrap", "50"]  # fmt: skip
    assert compare_main(argv) == 0
    text = capsys.readouterr().out
    assert "intensity_ratchet" in text and ORACLE_2D in text
    for f in ("summary.md", "per_record.csv", "summary.csv", "results.json", "tuned.json", "criteria.png"):
        assert (out / f).is_file(), f
    res = json.loads((out / "results.json").read_text())
    assert res["task"] == BIDIRECTIONAL_ENV and res["incidence_deg"] == [0.0]
    mean = {n: s["mean"]["score"] for n, s in res["summary"].items()}
    assert mean["isolated"] == pytest.approx(2.0 / 3.0, abs=1e-12)
    assert mean[ORACLE_2D] <= min(v for n, v in mean.items() if n.startswith("constant_")) + 1e-12
    assert set(json.loads((out / "tuned.json").read_text())) >= {"constant", "lyapunov", "clipped_optimal"}
    # a second run reuses the cached references and the tuned parameters, and refuses to overwrite
    assert compare_main(argv) == 2
    assert compare_main([*argv, "--overwrite", "--tuned", str(out / "tuned.json"), "--no-figures"]) == 0


def test_task_of_a_1d_task_runs_the_1d_comparison_on_its_env(monkeypatch, tmp_path, capsys):
    """``--task fpb_env/FPBBridge-v1`` is ``--records --fema nearfield`` with the device env's
    controllers only: on the same (here: two short synthetic) records the same rows."""
    import importlib

    from fpb_env.motion.synthetic import default_motion

    m = importlib.import_module("agents.compare.main")  # the package exports the function main

    recs = [default_motion(s).truncated(2.0) for s in range(2)]
    train = [default_motion(10 + s).truncated(2.0) for s in range(2)]
    seen = {}

    def fake_sets(args, log=print):
        seen["sets"] = (args.records, args.fema)
        return [("paper", recs)]

    monkeypatch.setattr(m, "test_sets", fake_sets)
    monkeypatch.setattr(m, "training_suite", lambda quick, log=print: train)
    monkeypatch.chdir(tmp_path)  # no ./models: no RL policies
    common = ["--quick", "--no-oracle", "--no-figures", "--no-cache", "--bootstrap", "20"]
    assert compare_main(["--task", "fpb_env/FPBBridge-v1", "--out", str(tmp_path / "t"), *common]) == 0
    assert seen["sets"] == ([], "nearfield")
    assert compare_main(["--records", "--fema", "nearfield", "--out", str(tmp_path / "p"), *common]) == 0
    capsys.readouterr()
    rows_t = json.loads((tmp_path / "t" / "results.json").read_text())["rows"]
    rows_p = json.loads((tmp_path / "p" / "results.json").read_text())["rows"]
    names_t = {r["controller"] for r in rows_t}
    assert "friction_high" not in names_t and {"lyapunov", "isolated", "conventional"} <= names_t
    key = lambda r: (r["controller"], r["record"], r["seed"])  # noqa: E731
    same = {key(r): r["score"] for r in rows_p if r["controller"] in names_t}
    assert {key(r): r["score"] for r in rows_t} == same


@pytest.mark.expensive
def test_the_studies_run_on_fema_p695_pairs():
    """``rotd50_ladder`` and ``incidence_sweep`` on two FEMA P695 near-field pairs (cut to 6 s)."""
    pytest.importorskip("pandas", reason="the studies extra (pandas) is not installed")
    from fpb_env.biaxial import biaxial_paper_bridge
    from fpb_env.motion.pair_loading import load_fema_p695_pairs
    from fpb_env.studies.biaxial import incidence_sweep, rotd50_ladder

    try:
        pairs = [p.truncated(6.0) for p in load_fema_p695_pairs("nearfield")[:2]]
    except ImportError as exc:
        pytest.skip(f"the fema-p695 extra is not installed: {exc}")
    bridge = biaxial_paper_bridge("isolated")
    lad = rotd50_ladder(bridge, pairs, 1.0, [0.2, 0.4])
    assert list(lad["record"]) == [pairs[0].name] * 2 + [pairs[1].name] * 2
    assert (lad["scale_factor"] > 0).all() and lad.filter(like="DBR").to_numpy().max() > 0
    sw = incidence_sweep(bridge, pairs[0], [0.0, 45.0, 90.0])
    assert list(sw["incidence_deg"]) == [0.0, 45.0, 90.0]


def test_headroom_table_of_the_2d_task_on_short_pairs():
    """The four rows on record pairs (tiny grids): the passive ceiling is the best passive test
    mean, the oracle at or below it, the causal ceiling the causal law's own mean."""
    from agents.headroom import table_text
    from agents.headroom.grids import Candidate
    from agents.headroom.table import ROWS
    from agents.headroom.twod import causal_2d, headroom_2d

    train = [GroundMotionPair(p.h1, p.h2, p.dt, f"tr{i}") for i, p in enumerate(short_pairs(2, 1.5))]
    test = short_pairs(2, 1.5)
    passive = [Candidate(ConstantLevels, {"level": 0.0}), Candidate(ConstantLevels, {"level": 0.2})]
    res = headroom_2d(task(BIDIRECTIONAL_ENV), train, test, passive, causal_2d()[:1], n_boot=50, log=lambda s: None)
    assert list(res["rows"]) == list(ROWS)
    means = {r["setting"]: r["test"] for r in res["passive_grid"]}
    assert res["rows"][ROWS[1]]["score"]["mean"] == pytest.approx(min(means.values()), abs=1e-12)
    assert res["rows"][ROWS[3]]["score"]["mean"] <= res["rows"][ROWS[1]]["score"]["mean"] + 1e-12
    assert res["rows"][ROWS[2]]["score"]["mean"] == pytest.approx(res["causal_grid"][0]["test"], abs=1e-12)
    assert means["ConstantLevels(level=0.0)"] == pytest.approx(2.0 / 3.0, abs=1e-12)
    assert "headroom of fpb_env/FPBBridge2D-v0" in table_text(res)


def test_resultant_ratchet_levels_follow_the_resultant_peak():
    """Both devices at one level from the running peak of sqrt(ag_x^2 + ag_y^2); a new episode
    forgets it; the causal grid of the 2-D table holds four of them."""
    from agents.control2d import ResultantRatchet
    from agents.headroom.twod import causal_2d

    env = gym.make(BIDIRECTIONAL_ENV, ground_motions=short_pairs(1)[0], pga_range_g=None)
    u = env.unwrapped
    lab = u.observation_labels
    law = ResultantRatchet(env, level_ref=0.1, exponent=1.0, pga_ref=0.3)
    obs = np.zeros((2, len(lab)))
    g = 9.80665
    obs[:, lab.index("ground_acc_x")] = np.array([0.3 * g, 0.0]) / u.observation_scales["ground_acc_x"]
    obs[:, lab.index("ground_acc_y")] = np.array([0.4 * g, 0.15 * g]) / u.observation_scales["ground_acc_y"]
    a, _ = law.predict(obs, episode_start=np.array([True, True]))
    lev = 0.5 * (a[:, :2].astype(float) + 1.0)
    assert lev[:, 0] == pytest.approx([0.1 * 0.5 / 0.3, 0.1 * 0.15 / 0.3], abs=1e-6)
    assert np.array_equal(lev[:, 0], lev[:, 1])
    obs[:, lab.index("ground_acc_x")] = 0.0
    obs[:, lab.index("ground_acc_y")] = 0.0
    a2, _ = law.predict(obs, episode_start=np.array([False, True]))  # row 0 keeps its peak, row 1 starts over
    lev2 = 0.5 * (a2[:, 0].astype(float) + 1.0)
    assert lev2[0] == pytest.approx(lev[0, 0], abs=1e-7) and lev2[1] == pytest.approx(0.0, abs=1e-7)
    with pytest.raises(ValueError, match="pga_ref"):
        ResultantRatchet(env, pga_ref=0.0)
    assert sum(c.factory is ResultantRatchet for c in causal_2d()) == 4
