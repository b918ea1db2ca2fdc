"""The headroom table (``agents.headroom``): the structured laws' behaviour and errors, the table's
invariants on a few synthetic records, and the ``fpb-env compare --headroom`` errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from test_benchmark_reward import synthetic_records

import fpb_env  # noqa: F401
from agents.compare.main import main as compare_main
from agents.headroom import ROWS, Candidate, DeviceLaw, FrictionLaw, headroom, table_text
from agents.passive import ConstantFriction, ConstantLevel
from fpb_env.benchmark.tasks import RECENTRE_ENV, TASKS
from fpb_env.units import STANDARD_GRAVITY


def _obs(env, ag):
    """Observations with only ``ground_acc`` set (``ag`` [m/s^2], one row each)."""
    u = env.unwrapped
    obs = np.zeros((len(ag), len(u.observation_labels)))
    obs[:, u.observation_labels.index("ground_acc")] = np.asarray(ag) / u.observation_scales["ground_acc"]
    return obs


def test_release_after_the_shaking_and_again_when_it_returns():
    env = gym.make("fpb_env/FPBBridgeFriction-v1", synthetic_duration=2.0)
    law = FrictionLaw(env, level_ref=1.0, exponent=0.0, release=0.0, quiet=0.1, quiet_frac=0.2)
    # row 0 shakes then is quiet; row 1 shakes throughout
    seq = [(3.0, 3.0)] * 3 + [(0.1, 3.0)] * 5 + [(3.0, 3.0)]
    acts = [law.predict(_obs(env, ag), episode_start=np.array([k == 0] * 2))[0][:, 0] for k, ag in enumerate(seq)]
    acts = np.array(acts)
    assert np.all(acts[:3] == 1.0) and np.all(acts[:, 1] == 1.0)
    # 0.1 s of quiet at control_dt 0.02 s: released from the 5th quiet step on, back at the shaking
    assert list(acts[3:8, 0]) == [1.0, 1.0, 1.0, 1.0, -1.0]
    assert acts[8, 0] == 1.0


def test_ratchet_never_decreases_and_rows_are_independent():
    env = gym.make("fpb_env/FPBBridge-v1", synthetic_duration=2.0)
    law = DeviceLaw(env, signal="ground_acc_peak", level_ref=0.1, exponent=1.0, x_ref=0.3)
    g = STANDARD_GRAVITY
    a1, _ = law.predict(_obs(env, [0.3 * g, 0.6 * g]), episode_start=np.array([True, True]))
    a2, _ = law.predict(_obs(env, [0.0, 0.0]), episode_start=np.array([False, False]))
    s1, s2 = (a1[:, 0] + 1) / 2, (a2[:, 0] + 1) / 2
    assert s1 == pytest.approx([0.1, 0.2], rel=1e-6)
    assert np.array_equal(s1, s2)  # the running peak holds
    one, _ = DeviceLaw(env, signal="ground_acc_peak", level_ref=0.1, exponent=1.0, x_ref=0.3).predict(
        _obs(env, [0.6 * g])[0])
    assert one[0] == a1[1, 0]  # a single row gives the batch's row


@pytest.mark.parametrize("kw, match", [({"signal": "pga"}, "signal must be one of"),
                                       ({"quiet": 0.0}, "quiet"), ({"level_ref": True}, "level_ref"),
                                       ({"release": 2.0}, "release"), ({"quiet_frac": 0.0}, "quiet_frac")])
def test_law_errors_name_the_field(kw, match):
    env = gym.make("fpb_env/FPBBridgeFriction-v1", synthetic_duration=2.0)
    with pytest.raises(ValueError, match=match):
        FrictionLaw(env, **kw)
    with pytest.raises(ValueError, match="drives the 'friction' channel"):
        FrictionLaw(gym.make("fpb_env/FPBBridge-v0", synthetic_duration=2.0))


def test_table_invariants_on_synthetic_records():
    recs = synthetic_records(5, 5.0)
    train, test = recs[:2], recs[2:]
    tk = TASKS[RECENTRE_ENV]
    passive = [Candidate(ConstantFriction, {"level": lv}) for lv in (0.0, 0.5, 1.0)]
    causal = [Candidate(FrictionLaw, {"level_ref": 0.5, "exponent": 0.0}),  # = the passive 0.5
              Candidate(FrictionLaw, {"level_ref": 1.0, "exponent": 0.0, "release": 0.0, "quiet": 1.0})]
    res = headroom(tk, train, test, passive, causal, n_boot=200, log=lambda s: None)
    rows = res["rows"]
    assert list(rows) == list(ROWS)
    m = {k: r["score"]["mean"] for k, r in rows.items()}
    assert m[ROWS[3]] <= m[ROWS[1]] <= m[ROWS[0]]
    assert m[ROWS[1]] == min(g["test"] for g in res["passive_grid"])
    assert m[ROWS[2]] == min(g["test"] for g in res["causal_grid"])
    # the causal grid holds a law equal to the passive 0.5: its score is that setting's, bit for bit
    assert res["causal_grid"][0]["test"] == res["passive_grid"][1]["test"]
    for r in rows.values():
        assert r["score"]["lo"] <= r["score"]["mean"] <= r["score"]["hi"]
    gap = res["causal_minus_passive_ceiling"]
    assert gap["mean"] == pytest.approx(m[ROWS[2]] - m[ROWS[1]], abs=1e-12)
    assert res["has_room"] == (gap["hi"] < 0.0)
    assert rows[ROWS[0]]["diff_train_passive"]["mean"] == 0.0
    per = res["per_record"]
    assert all(per[ROWS[3]][n] <= per[ROWS[1]][n] for n in per[ROWS[3]])
    assert "causal ceiling - passive ceiling" in table_text(res)


def test_table_refuses_shared_records_and_empty_grids():
    recs = synthetic_records(2, 3.0)
    tk = TASKS["fpb_env/FPBBridge-v1"]
    grid = [Candidate(ConstantLevel, {"level": 0.1})]
    with pytest.raises(ValueError, match="share names"):
        headroom(tk, recs, recs, grid, grid, log=lambda s: None)
    with pytest.raises(ValueError, match="must not be empty"):
        headroom(tk, recs[:1], recs[1:], grid, [], log=lambda s: None)


@pytest.mark.parametrize("argv, match", [
    (["--headroom"], "--headroom needs --task"),
    (["--headroom", "--task", "nope"], "task must be one of"),
    (["--task", "fpb_env/FPBBridgeRecentre-v0", "--no-oracle"], "--no-oracle"),  # --task alone: its comparison
    (["--headroom", "--task", "fpb_env/FPBBridge-v1", "--out", "x.txt"], "a .json file"),
    (["--headroom", "--task", "fpb_env/FPBBridge-v1", "--bootstrap", "0"], "--bootstrap"),
])  # fmt: skip
def test_cli_errors(argv, match, capsys, tmp_path):
    assert compare_main([*argv, "--cache", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0]


def test_cli_prints_the_table_and_writes_json(monkeypatch, tmp_path, capsys):
    import json

    import agents.headroom.cli as cli

    recs = synthetic_records(4, 4.0)
    monkeypatch.setattr(cli, "load_split", lambda sets: recs[:2] if "farfield" in sets else recs[2:])
    monkeypatch.setattr(cli, "passive", lambda ch, task_id=None: [Candidate(ConstantFriction, {"level": lv})
                                                                   for lv in (0.2, 0.8)])
    monkeypatch.setattr(cli, "causal", lambda ch, task_id=None: [Candidate(FrictionLaw, {
        "signal": "deck_vel", "level_ref": 1.0, "exponent": 1.0, "x_ref": 0.5})])
    monkeypatch.setattr(cli, "ORACLE_EXTRA", {"friction": []})
    out = tmp_path / "h.json"
    argv = ["--headroom", "--task", RECENTRE_ENV, "--out", str(out), "--cache", str(tmp_path / "c"),
            "--bootstrap", "100"]
    assert compare_main(argv) == 0
    text = capsys.readouterr().out
    assert "| causal ceiling | FrictionLaw(signal=deck_vel" in text and "causal ceiling - passive ceiling" in text
    res = json.loads(out.read_text())
    assert list(res["rows"]) == list(ROWS) and res["n_test"] == 2 and res["task"] == RECENTRE_ENV
    assert compare_main(argv) == 2  # an existing --out is kept
    assert "exists; use --overwrite" in capsys.readouterr().err
