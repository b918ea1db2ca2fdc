"""Reproduction of the paper's Table II, its quoted findings and studies, and the two scripts.

The records and the paper's Table II are the ones shipped with the package (no ../shared needed).
Table II is run once per module (nine runs at dt = 0.01 s, a few seconds); the script smoke runs
use ``--quick``, with no ``--records`` (the shipped default).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from fpb_env import paper

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def paper_t2() -> dict:
    return paper.load_paper_table2()


@pytest.fixture(scope="module")
def ours() -> dict:
    return paper.table2(dt=0.01)


@pytest.fixture(scope="module")
def comparison(ours, paper_t2) -> dict:
    return paper.compare_table2(ours, paper_t2)


# --- records --------------------------------------------------------------------------------
def test_paper_records_time_bases():
    m = paper.paper_records()
    assert set(m) == {"el_centro", "kobe", "mexico"}
    assert m["el_centro"].dt == pytest.approx(0.01)  # 0.02 s samples applied at 0.01 s
    assert m["kobe"].dt == pytest.approx(0.01)
    assert m["mexico"].dt == pytest.approx(0.02)
    assert m["el_centro"].pga_g == pytest.approx(0.349, abs=0.002)
    true = paper.paper_records(el_centro_time_factor=1.0)["el_centro"]
    assert true.dt == pytest.approx(0.02)
    assert true.duration == pytest.approx(2 * m["el_centro"].duration)
    assert paper.paper_table_path().is_file()


def test_compare_table2_of_the_paper_with_itself(paper_t2):
    c = paper.compare_table2(paper_t2, paper_t2)
    assert c["n_nonzero"] == 75 and len(c["zero_entries"]) == 6
    assert c["rms_log_error"] == 0.0 and c["within"]["3%"] == 75 and c["off"] == []


# --- Table II -------------------------------------------------------------------------------
def test_every_nonzero_entry_within_10_percent(comparison):
    assert comparison["n_nonzero"] == 75
    bad = [
        f"{e['record']}/{e['configuration']}/{e['quantity']}: {e['ours']:.4g} vs {e['paper']:.4g}"
        for e in comparison["entries"]
        if abs(e["ratio"] - 1.0) > 0.10
    ]
    assert not bad, bad


def test_table2_score(comparison):
    assert comparison["rms_log_error"] < 0.02
    assert comparison["within"]["3%"] >= 70
    assert comparison["zero_entries_all_zero"]  # AR without a hinge


def test_reductions_match_the_paper(ours, paper_t2):
    reds = paper.reductions(ours, paper_t2)
    assert len(reds) == len(paper.REDUCTIONS)
    for r in reds:
        assert abs(r["ours_pct"] - r["paper_table_pct"]) < 1.0, r
        assert abs(r["ours_pct"] - r["paper_text_pct"]) < 1.5, r


def test_qualitative_findings_hold(ours):
    findings = paper.qualitative_findings(ours)
    assert len(findings) == 5
    assert all(f["holds"] for f in findings), [f for f in findings if not f["holds"]]
    for rec in ("el_centro", "kobe"):
        c, i = ours[rec]["conventional"], ours[rec]["isolated"]
        assert i["VP1"] < c["VP1"] and i["VP2"] < c["VP2"]
    c, i = ours["mexico"]["conventional"], ours["mexico"]["isolated"]
    assert i["VP1"] > c["VP1"]
    for rec in ours:
        h = ours[rec]["hinged"]
        assert h["DB1"] < 1.0 and h["DB2"] < 1.0
        assert h["VP1"] < h["VP2"]


def test_findings_report_failures():
    t = {c: {q: 1.0 for q in paper.QUANTITIES} for c in paper.CONFIGURATIONS}
    t["hinged"] = {**t["hinged"], "DB1": 2.0, "VP1": 3.0}
    findings = paper.qualitative_findings({"kobe": t})
    assert [f["verdict"] for f in findings] == ["does not hold"] * 3


# --- the abutment-flexibility study ---------------------------------------------------------
def test_gamma_study_deck_displacement_grows_kobe():
    kobe = paper.paper_records()["kobe"]
    s = paper.abutment_flexibility_study(kobe)
    assert s["gamma"] == [1.0, 2.0, 5.0, 10.0, math.inf]
    assert all(s["normalised"][q][-1] == pytest.approx(1.0) for q in paper.STUDY_QUANTITIES)
    g = paper.deck_displacement_grows(s)
    assert g["monotone"] and g["overall"], g
    assert s["normalised"]["DB1"][0] > 2.0


# --- the scripts ----------------------------------------------------------------------------
def _run(script: str, out: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, f"scripts/{script}", "--out", str(out)]
    return subprocess.run(
        [*cmd, "--quick", *extra], cwd=REPO, capture_output=True, text=True, timeout=300
    )


def test_reproduce_table2_quick_smoke(tmp_path):
    r = _run("reproduce_table2.py", tmp_path)
    assert r.returncode == 0, r.stderr
    js, md = tmp_path / "table2_quick.json", tmp_path / "table2_quick.md"
    assert js.exists() and md.exists()
    data = json.loads(js.read_text())
    assert data["quick"] is True and "NOT comparable" in md.read_text()
    assert set(data["ours"]) == {"el_centro", "kobe", "mexico"}
    before = js.read_text()
    again = _run("reproduce_table2.py", tmp_path)
    assert again.returncode != 0 and "refusing to overwrite" in again.stderr
    assert js.read_text() == before
    assert _run("reproduce_table2.py", tmp_path, "--overwrite").returncode == 0


def test_reproduce_figures_quick_smoke(tmp_path):
    r = _run("reproduce_figures.py", tmp_path)
    assert r.returncode == 0, r.stderr
    for n in range(3, 21):
        png = tmp_path / f"fig{n:02d}_quick.png"
        assert png.exists() and png.stat().st_size > 1000, png
    for n in (3, 4, 6, 7, 8):
        assert (tmp_path / f"fig{n:02d}_U1.5_quick.png").exists()
    studies = json.loads((tmp_path / "studies_quick.json").read_text())
    assert studies["quick"] is True and set(studies["gamma"]) == {"el_centro", "kobe", "mexico"}
    assert set(studies["beta"]["kobe"]) == {"loads_scaled", "loads_held"}
    assert (tmp_path / "studies_quick.md").exists() and (tmp_path / "harmonic_quick.json").exists()
    stamp = (tmp_path / "fig09_quick.png").stat().st_mtime_ns
    again = _run("reproduce_figures.py", tmp_path)
    assert again.returncode != 0 and "refusing to overwrite" in again.stderr
    assert (tmp_path / "fig09_quick.png").stat().st_mtime_ns == stamp
