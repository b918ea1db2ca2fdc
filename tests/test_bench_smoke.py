"""``fpb-env bench`` (:mod:`fpb_env.bench`): the quick run writes its JSON with every section; OpenSees.

The smoke test runs ``scripts/bench.py --quick`` as a user would (subprocess, repository root);
the OpenSees part is skipped when openseespy is not importable. The full-length OpenSees
comparison (Kobe, 50 s, dt = 0.005 s, a few seconds) needs openseespy too (the ``bench`` extra).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "scripts" / "bench.py"


def _load_bench():
    from types import SimpleNamespace

    from fpb_env.bench.common import records
    from fpb_env.bench.opensees import bench_opensees
    from fpb_env.bench.opensees_model import import_opensees

    return SimpleNamespace(import_opensees=import_opensees, records=records, bench_opensees=bench_opensees)


def _opensees_available() -> bool:
    try:
        _load_bench().import_opensees()
    except ImportError:
        return False
    return True


# on the xdist worker of tests/test_batch.py (--dist loadgroup): its batch section steps
# fpb_env.sim.batch.BatchStepper, whose kernels that group compiles once
@pytest.mark.xdist_group("batch")
def test_bench_quick_runs_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    cmd = [sys.executable, str(BENCH), "--quick", "--out", str(out)]
    if not _opensees_available():
        cmd += ["--skip", "opensees"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    for tag in ("[1a]", "[1b]", "[2]", "[4]", "[5]"):
        assert tag in proc.stdout
    data = json.loads(out.read_text())
    assert data["quick"] is True and data["machine"]["cpu_count"] >= 1
    # 1. steps per second: 3 configurations x 2 methods x 2 linear paths; batch N = 1 .. 1024
    assert len(data["single"]) == 12 and all(r["steps_per_s"] > 0 for r in data["single"])
    assert {r["N"] for r in data["batch"]} == {1, 16, 256, 1024}
    assert isinstance(data["batch_goal_5M_at_256"], bool)
    # 2. accuracy: every dt, ours and the Newmark variants, against the reference
    acc = data["accuracy"]
    assert [r["dt"] for r in acc["rows"]] == [0.02, 0.01, 0.005, 0.002, 0.001]
    for r in acc["rows"]:
        assert r["ours"]["wall_s"] > 0 and all(
            r[v]["error"] >= 0 for v in ("NM-ep 1e-4", "NM-tanh 1e-3")
        )
    s = acc["summary"][0]
    assert s["ours_error_at_0.005"] < 0.01 and s["ours_error_at_0.01"] < 0.02
    epp = acc["epp_sdof"]["summary"]  # the EPP SDOF row set: three cases, deviations and orders
    assert len(epp) == 3 and all(c["goal_1pct_at_0.005"] and c["max_abs"] < 0.01 and c["order"] > 1.8 for c in epp)
    assert all(set(c["deviations"]) == {"0.02", "0.01", "0.005", "0.0025"} for c in epp)
    # 3. OpenSees (when installed): the same mass matrix and periods, peaks within 2 %
    os_ = data.get("opensees", {"skipped": "--skip opensees"})
    if "skipped" not in os_:
        for config in ("isolated", "hinged"):
            assert os_["checks"][config]["mass_max_rel_diff"] < 1e-12
            assert os_["checks"][config]["periods_max_rel_diff"] < 1e-9
            assert os_["runs"][config]["max_abs_rel_diff"] < 0.02
            assert not os_["runs"][config]["opensees"]["failed"]
    # 4. env: measured, or skipped with the reason
    assert "rows" in data["env"] or "skipped" in data["env"]
    # 5. viaduct scaling: fitted exponents for both linear paths
    assert {r["spans"] for r in data["viaduct"]["rows"]} >= {10, 30}
    assert set(data["viaduct"]["fits"]) == {"modal", "full"}
    # the bidirectional section through the CLI (test_bench_biaxial.py checks its rows in detail)
    assert "[biaxial]" in proc.stdout and data["biaxial"]["single"] and data["biaxial"]["batch"]
    assert all(r["steps_per_s_2d"] > 0 for r in data["biaxial"]["single"])


def test_opensees_full_kobe_matches_ours():
    # Kobe (50 s) at dt = 0.005 s, isolated and hinged: OpenSees (flatSliderBearing, Newmark)
    # and ours agree within 2 % on every Table II key, with N = W_i in the bearings.
    bench = _load_bench()
    try:
        bench.import_opensees()
    except ImportError as exc:
        pytest.skip(str(exc))
    kobe = bench.records(quick=True)["kobe"]
    res = bench.bench_opensees(kobe, 0.005, 1, {})
    for config in ("isolated", "hinged"):
        run = res["runs"][config]
        assert run["max_abs_rel_diff"] < 0.02, run["rel_diff"]
        assert run["opensees"]["normal_force_min"] == pytest.approx(3.85e6, rel=1e-9)
        assert run["opensees"]["normal_force_max"] == pytest.approx(3.85e6, rel=1e-9)
    ue = res["checks"]["uniform_excitation"]
    assert ue["nodal_free_vs_ours_free_load"] == pytest.approx(1.0, abs=2e-3)
