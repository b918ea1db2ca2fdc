"""The paper's three records and Table II, shipped with the package (``fpb_env/data``).

The provenance is complete, the package data is declared in pyproject, a records folder replaces
the shipped files of the same name, and, where the project's ``../shared`` folder is present, the
shipped samples, dt and Table II values equal its own (skipped without it).
"""

from __future__ import annotations

import fnmatch
import json
from pathlib import Path

import numpy as np
import pytest
import tomllib

import fpb_env
from fpb_env.analysis import paper
from fpb_env.motion.records import load_record
from fpb_env.motion.shipped import PAPER_RECORD_FILES, paper_data_dir, paper_record_path, paper_records_dir

from conftest import PAPER, RECORDS

ROOT = Path(__file__).resolve().parents[1]
PROVENANCE = ("event", "station", "component", "units", "unit_conversion", "source", "original_agency",
              "redistribution", "dt", "npts")  # fmt: skip


def _entries() -> dict[str, dict]:
    data = json.loads((paper_records_dir() / "records.json").read_text())
    return {e["file"]: e for e in data["records"]}


def test_the_three_records_and_their_provenance_are_shipped():
    folder = paper_records_dir()
    assert folder == fpb_env.paper_records_dir() and folder.is_relative_to(Path(fpb_env.__file__).parent)
    entries = _entries()
    assert set(entries) == set(PAPER_RECORD_FILES.values())
    assert sorted(p.name for p in folder.iterdir()) == sorted([*PAPER_RECORD_FILES.values(), "README.md",
                                                               "records.json"])  # fmt: skip
    readme = (folder / "README.md").read_text()
    for key, fname in PAPER_RECORD_FILES.items():
        e = entries[fname]
        missing = [k for k in PROVENANCE if not e.get(k)]
        assert not missing, (fname, missing)
        assert e["paper_key"] == key and e["redistribution"]["status"] and e["redistribution"]["text"]
        assert fname in readme
        gm = fpb_env.load_paper_record(key)
        assert gm.dt == e["dt"] and gm.n_samples == e["npts"]
        assert gm.pga_g == pytest.approx(e["pga_g"], abs=6e-6)
        assert gm.metadata["units"] == "g" and gm.metadata["redistribution"] == e["redistribution"]
    assert not list(folder.glob("*.AT2"))  # PEER NGA downloads stay out


def test_pyproject_ships_every_data_file():
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["fpb_env"]
    files = [p.relative_to(ROOT / "fpb_env").as_posix() for p in paper_data_dir().rglob("*") if p.is_file()]
    assert len(files) >= 6
    unshipped = [f for f in files if not any(fnmatch.fnmatch(f, g) and f.count("/") == g.count("/") for g in globs)]
    assert not unshipped, unshipped


def test_a_records_folder_replaces_the_shipped_file_of_the_same_name(tmp_path):
    kobe = fpb_env.load_paper_record("kobe")
    half = tmp_path / PAPER_RECORD_FILES["kobe"]
    values = "\n".join(f"{v:.17g}" for v in kobe.acceleration[:100] / 9.80665 / 2)
    half.write_text(f"# dt: 0.01\n# units: g\n{values}\n")
    assert paper_record_path("kobe", tmp_path) == half
    assert paper_record_path("kobe_1995_jma_ns.txt", tmp_path) == half
    assert paper_record_path("mexico", tmp_path) == paper_records_dir() / PAPER_RECORD_FILES["mexico"]
    m = paper.paper_records(tmp_path)
    assert m["kobe"].n_samples == 100 and m["kobe"].metadata["file"] == str(half)
    np.testing.assert_allclose(m["kobe"].acceleration, kobe.acceleration[:100] / 2, rtol=1e-15)
    assert m["mexico"].metadata["file"] == str(paper_records_dir() / PAPER_RECORD_FILES["mexico"])
    with pytest.raises(NotADirectoryError, match="records_dir"):
        paper_record_path("kobe", tmp_path / "nope")
    with pytest.raises(ValueError, match="'el_centro', 'kobe', 'mexico'.*got 'loma'"):
        fpb_env.load_paper_record("loma")


def test_shipped_table2_is_the_papers_with_its_citation():
    raw = json.loads(paper.paper_table_path().read_text())
    assert "Wang" in raw["_citation"] and "1998" in raw["_citation"] and "Table II" in raw["_citation"]
    t2 = paper.load_paper_table2()
    assert set(t2) == set(PAPER_RECORD_FILES) and all(set(c) == set(paper.CONFIGURATIONS) for c in t2.values())
    assert t2["kobe"]["hinged"]["AR"] == 5131.0 and t2["mexico"]["isolated"]["DB1"] == 53.30


@pytest.mark.skipif(not (RECORDS / "records.json").is_file(), reason="../shared/records not beside the checkout")
@pytest.mark.parametrize("fname", list(PAPER_RECORD_FILES.values()))
def test_shipped_samples_and_dt_equal_shared_records(fname):
    shipped, shared = load_record(paper_records_dir() / fname), load_record(RECORDS / fname)
    assert shipped.dt == shared.dt
    assert np.array_equal(shipped.acceleration, shared.acceleration)
    # the values as written, before any unit conversion: what np.loadtxt of the old tests read
    assert np.array_equal(np.loadtxt(paper_records_dir() / fname), np.loadtxt(RECORDS / fname))
    entry = {e["file"]: e for e in json.loads((RECORDS / "records.json").read_text())["records"]}[fname]
    assert {k: v for k, v in _entries()[fname].items() if k in entry} == entry  # the same metadata, plus more


@pytest.mark.skipif(not (PAPER / "table2_paper.json").is_file(), reason="../shared/paper/table2_paper.json absent")
def test_shipped_table2_equals_shared():
    shared = json.loads((PAPER / "table2_paper.json").read_text())
    ours = json.loads(paper.paper_table_path().read_text())
    assert {k: v for k, v in ours.items() if not k.startswith("_")} == {
        k: v for k, v in shared.items() if not k.startswith("_")}
    assert paper.load_paper_table2() == paper.load_paper_table2(PAPER / "table2_paper.json")


def test_compare_records_with_no_folder_takes_the_shipped_ones():
    from agents.compare import parse
    from agents.compare.runs import test_sets

    sets = test_sets(parse(["--records", "--out", "unused"]), log=lambda *_: None)
    assert [s for s, _ in sets] == ["paper"]
    m = paper.paper_records()
    assert [g.name for g in sets[0][1]] == [g.name for g in m.values()]
    assert all(np.array_equal(a.acceleration, b.acceleration) and a.dt == b.dt
               for a, b in zip(sets[0][1], m.values(), strict=True))  # fmt: skip
    assert [s for s, _ in test_sets(parse(["--out", "unused"]), log=lambda *_: None)] == ["synthetic"]
