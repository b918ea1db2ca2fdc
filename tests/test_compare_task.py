"""``fpb-env compare --task ID`` for the tasks with their own criterion or splits (issue 22
section 4, :mod:`agents.compare.task_run`): the re-centring task, the yielding piers and the
near-field pulses. Smoke runs on two short test and two short training records, the ranking by
the task's criterion (each row's score is ``task.score`` of its measures; the tuned point is the
grid's lowest training mean of it), the terms, the learned models of ``./models`` (an unloadable
folder skipped with a note), the outputs and the refusals by name before any work.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

import agents.compare.task_run as tr
from agents.compare.main import main as compare_main
from agents.compare.task import own_comparison
from fpb_env.benchmark.batch import run_batch
from fpb_env.benchmark.reference_bridges import references
from fpb_env.benchmark.tasks import COMBINED_ENV_V1, RECENTRE_ENV, TASKS, YIELD_ENV, task
from fpb_env.motion.synthetic import default_motion

OWN = (RECENTRE_ENV, YIELD_ENV, COMBINED_ENV_V1)
REPO = Path(__file__).resolve().parents[1]
RAW_KEYS = ("J1", "J2", "J3", "J4", "J5", "J6", "J7", "J8", "J9", "J10", "residual_bearing_disp", "pier_ductility",
            "residual_drift_ratio")  # fmt: skip


def _records():
    test = [default_motion(s).truncated(2.0) for s in range(2)]
    return test, [default_motion(10 + s).truncated(2.0) for s in range(2)]


@pytest.fixture
def short(monkeypatch, tmp_path):
    """Two 2 s test records and two 2 s training records; the working folder ``tmp_path``."""
    test, train = _records()
    monkeypatch.setattr(tr, "test_sets", lambda tk, fema: [("paper", test)])
    monkeypatch.setattr(tr, "train_records", lambda tk, quick: train)
    monkeypatch.chdir(tmp_path)
    return test, train


def test_every_task_has_a_whole_comparison():
    """The three tasks run their own comparison; v1, Friction-v1 and 2-D keep theirs."""
    assert {t for t, tk in TASKS.items() if own_comparison(tk)} == set(OWN)


@pytest.mark.parametrize("env_id", OWN)
def test_a_task_comparison_ranks_by_the_task_criterion(env_id, short, tmp_path, capsys):
    test, train = short
    tk = task(env_id)
    if env_id == RECENTRE_ENV:  # a learned model of the task, and a folder whose law cannot be loaded
        good = tmp_path / "models" / "cmaes_FPBBridgeRecentre-v0_seed0"
        shutil.copytree(REPO / "models" / good.name, good)
        bad = tmp_path / "models" / "cmaes_FPBBridgeRecentre-v0_seed1"
        bad.mkdir()
        (bad / "config.json").write_text(json.dumps({"features": ["nope"]}))
    out = tmp_path / "o"
    argv = ["--task", env_id, "--quick", "--out", str(out), "--cache", str(tmp_path / "c"), "--bootstrap", "50"]
    assert compare_main(argv) == 0
    text = capsys.readouterr().out
    for f in ("summary.md", "per_record.csv", "summary.csv", "results.json", "tuned.json", "criteria.png"):
        assert (out / f).is_file(), f
    res = json.loads((out / "results.json").read_text())
    assert res["task"] == env_id and res["best_passive"] == "constant"
    refs = references([*train, *test], conventional=False, bridge=tk.bridge)
    shown = [r for r in res["rows"] if r["group"] != "learned-seed"]
    assert {"isolated", "hinged", "constant"} <= {r["controller"] for r in shown}
    for r in res["rows"]:  # each row's score is the task's criterion of its measures
        m = {k: r[k] for k in RAW_KEYS}
        assert r["score"] == pytest.approx(tk.score(m, refs[r["record"]]), rel=1e-12, abs=1e-12)
        ratios = [v for k, v in r.items() if "/" in k]  # the terms: J1/J1_iso ... D_r/D_r,lim ...
        assert sum(ratios) / 3.0 == pytest.approx(r["score"], rel=1e-9)
    for n, st in res["stats"].items():  # the printed mean is the mean of those scores
        mean = float(np.mean([r["score"] for r in shown if r["controller"] == n]))
        assert st["score"]["mean"] == pytest.approx(mean, rel=1e-12)
        assert f"| {n} |" in text and f"{mean:.4f} [" in text
    # the tuned constant is the grid's lowest training mean of the task's score
    tuned = json.loads((out / "tuned.json").read_text())["constant"]
    assert tuned["score"] == min(g["score"] for g in tuned["grid"])
    ctl = next(c for c in tr.task_controllers(tk, quick=True) if c.name == "constant")
    point = next(p for p in ctl.points if tr.point_json(p) == tuned["params"])
    eps = run_batch(ctl.factory, train, env_id=env_id, params=point, refs=refs)
    assert tuned["score"] == pytest.approx(np.mean([tk.score(e.measures, refs[e.record]) for e in eps]), rel=1e-12)
    if env_id == RECENTRE_ENV:
        assert "D_r/D_r,lim" in text and "learned:cmaes" in text and "note: " in text and "seed1 skipped" in text
        assert {r["controller"] for r in res["rows"] if r["group"] == "learned"} == {"learned:cmaes"}
    if env_id == YIELD_ENV:
        assert "(mu-1)+/(mu_lim-1)" in text and "theta_r/theta_r,lim" in text
        assert all(math.isfinite(r["pier_ductility"]) for r in res["rows"])
    # an existing output is kept; --tuned reuses the tuned points, --no-figures draws nothing
    assert compare_main(argv) == 2
    assert "use --overwrite" in capsys.readouterr().err
    (out / "criteria.png").unlink()
    again = [*argv, "--overwrite", "--tuned", str(out / "tuned.json"), "--no-figures"]
    assert compare_main(again) == 0
    assert not (out / "criteria.png").exists()
    capsys.readouterr()


@pytest.mark.parametrize("env_id, extra, match", [
    *[(YIELD_ENV, x, x[0]) for x in (["--records"], ["--all-files"], ["--rl", "x"], ["--rl-torch"],
                                     ["--n-synthetic", "5"], ["--full"], ["--clairvoyant-budget", "5"],
                                     ["--no-oracle"], ["--pga-g", "0.3"])],
    (COMBINED_ENV_V1, ["--fema", "nearfield"], "--fema nearfield"),
    (RECENTRE_ENV, ["--bootstrap", "0"], "--bootstrap"),
    (RECENTRE_ENV, ["--seeds", "-1"], "--seeds"),
    (RECENTRE_ENV, ["--tuned", "nope.json"], "--tuned"),
])  # fmt: skip
def test_bad_options_are_refused_by_name_before_any_work(env_id, extra, match, capsys, tmp_path):
    out = tmp_path / "o"
    assert compare_main(["--task", env_id, *extra, "--out", str(out), "--cache", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and match in err and err.count("\n") == 1
    assert not out.exists() and not (tmp_path / "c").exists()


@pytest.mark.parametrize("tuned, match", [
    ({"nope": {"params": {}}}, "'nope' is not a tuned controller"),
    ({"constant": {"params": {"level": 0.123}}}, "not a point of its grid"),
    ([1], "not an object"),
])  # fmt: skip
def test_tuned_parameters_must_be_points_of_the_task_grids(tuned, match, capsys, tmp_path):
    path = tmp_path / "t.json"
    path.write_text(json.dumps(tuned))
    argv = ["--task", RECENTRE_ENV, "--tuned", str(path), "--out", str(tmp_path / "o"), "--no-cache"]
    assert compare_main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --tuned") and match in err


def test_fema_picks_the_near_field_part_of_the_test_split(monkeypatch):
    import agents.headroom.grids as grids

    monkeypatch.setattr(grids, "load_set", lambda name: [name])
    assert tr.test_sets(task(YIELD_ENV), None) == [("paper", ["paper"]), ("nearfield", ["nearfield"])]
    assert tr.test_sets(task(RECENTRE_ENV), "nearfield_pulse") == [("paper", ["paper"]),
                                                                   ("nearfield_pulse", ["nearfield_pulse"])]
    assert tr.test_sets(task(COMBINED_ENV_V1), None) == [("nearfield_pulse", ["nearfield_pulse"])]
