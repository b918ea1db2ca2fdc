"""``fpb-env compare``: the short default run writes its outputs and refuses to overwrite them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from agents.compare import aggregate_rl, goal_checks

ROOT = Path(__file__).resolve().parents[1]
OUTPUTS = ("summary.md", "per_record.csv", "summary.csv", "results.json", "tuned.json",
           "criteria.png")  # fmt: skip


def _run(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "fpb_env.cli", "compare", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=300)  # fmt: skip


def test_default_compare_writes_files_and_refuses_to_overwrite(tmp_path):
    pytest.importorskip("matplotlib")
    p = _run(tmp_path)  # the README's main command, as is
    assert p.returncode == 0, p.stderr[-3000:]
    out = tmp_path / "results" / "compare"
    for f in OUTPUTS:
        assert (out / f).is_file(), f
    assert list(out.glob("history_*.png"))
    assert "best controller" in p.stdout and "NOT EVALUATED" in p.stdout
    res = json.loads((out / "results.json").read_text())
    names = set(res["summary"])
    assert {"conventional", "isolated", "hinged", "clipped_optimal", "lyapunov",
            "modulated_friction", "displacement_trigger", "friction_low",
            "friction_high"} <= names  # fmt: skip
    assert res["summary"]["isolated"]["mean"]["J1_iso"] == pytest.approx(1.0)
    assert res["summary"]["conventional"]["mean"]["J1_conv"] == pytest.approx(1.0)
    before = (out / "summary.md").read_text()
    again = _run(tmp_path)
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert (out / "summary.md").read_text() == before


def _rows(name, group, scores, j1=0.5, j3=0.1, j9=0.1):
    return [{"controller": name, "group": group, "record": f"r{i}", "seed": 0, "score": s,
             "J1_iso": j1, "J3_iso": j3, "J9": j9} for i, s in enumerate(scores)]  # fmt: skip


def test_goal_checks_and_rl_aggregation():
    rows = (_rows("hinged", "passive", [0.4, 0.4], j9=0.8) + _rows("constant_0.1", "passive",
            [0.35, 0.37]) + _rows("lyapunov", "semi-active", [0.3, 0.34], j1=1.2)
            + _rows("rl:sac:seed0", "rl-seed", [0.2, 0.3]) + _rows("rl:sac:seed1", "rl-seed",
            [0.3, 0.4], j9=0.5))  # fmt: skip
    agg, spread = aggregate_rl(rows, {"sac": ["rl:sac:seed0", "rl:sac:seed1"]})
    assert {r["record"]: r["score"] for r in agg} == {"r0": 0.25, "r1": 0.35}
    assert spread["rl:sac"]["seeds"] == 2 and spread["rl:sac"]["min"] == pytest.approx(0.25)
    g = goal_checks([r for r in rows if r["group"] != "rl-seed"] + agg, "constant_0.1")
    assert g["best"] == "rl:sac" and g["best_classical"] == "lyapunov"
    c = g["candidates"]
    assert c["lyapunov"]["better_than_best_constant"]
    assert not c["lyapunov"]["shear_le_isolated_every_record"]
    assert c["rl:sac"]["rl_ge_best_semi_active"]
    assert c["rl:sac"]["worst_force_over_hinged"] == pytest.approx(0.3 / 0.8)
    assert c["rl:sac"]["force_le_half_hinged_every_record"]
    # issue 11's RL lines: seed mean 0.30 against constant 0.36 and lyapunov 0.32
    assert c["rl:sac"]["rl_le_best_constant"] and c["rl:sac"]["rl_le_every_classical"]
    assert "rl_le_best_constant" not in c["lyapunov"]


def test_compare_intensities_non_causal_rows_and_the_cache(tmp_path):
    args = ("--n-synthetic", "2", "--pga-g", "unscaled", "0.5", "--clairvoyant-budget", "20", "--no-figures",
            "--cache", str(tmp_path / "cache"), "--bootstrap", "200")  # fmt: skip
    p = _run(tmp_path, *args, "--out", "a")
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads((tmp_path / "a" / "results.json").read_text())
    assert list(res["by_pga"]) == ["unscaled", "pga 0.5 g"] and res["pga_g"] is None
    rows = res["rows"]
    for sec in res["by_pga"].values():
        summ = sec["summary"]
        orc, clair = summ["oracle_constant (non-causal)"], summ["clairvoyant (non-causal)"]
        assert clair["mean"]["score"] <= orc["mean"]["score"] <= summ["constant_0.1"]["mean"]["score"] + 1e-12
        st = sec["stats"]["lyapunov"]
        assert st["score"]["lo"] <= st["score"]["mean"] <= st["score"]["hi"]
        assert st["diff_best_constant"] is not None
    assert rows and {r["controller"] for r in rows} >= {"oracle_constant (non-causal)", "intensity_ratchet"}
    assert "time per part" in p.stdout and "(non-causal)" in p.stdout
    cached = sorted(p.name.split("-")[0] for p in (tmp_path / "cache").glob("*.json"))
    assert {"oracle_constant", "clairvoyant", "references"} <= set(cached)
    again = _run(tmp_path, *args, "--out", "b", "--tuned", str(tmp_path / "a" / "tuned.json"))
    assert again.returncode == 0, again.stderr[-3000:]
    res_b = json.loads((tmp_path / "b" / "results.json").read_text())
    for sec in ("unscaled", "pga 0.5 g"):  # the same tuned parameters, the cached oracles: the same tables
        a, b = res["by_pga"][sec]["summary"], res_b["by_pga"][sec]["summary"]
        for name in ("lyapunov", "oracle_constant (non-causal)", "clairvoyant (non-causal)"):
            assert b[name]["mean"]["score"] == a[name]["mean"]["score"]
