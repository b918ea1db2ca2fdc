"""``fpb-env study`` and ``fpb-env fragility``: outputs written, a rerun resumes, another study in
the same folder is refused by name, bad values refused."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

pd = pytest.importorskip("pandas")

from fpb_env.cli import main  # noqa: E402


def test_fragility_short_run_writes_table_figure_and_raw(tmp_path, capsys):
    out = tmp_path / "frag"
    assert main(["fragility", "--stripes", "3", "--n-boot", "20", "--out", str(out)]) == 0
    sub = out / "synthetic"
    fits = pd.read_csv(sub / "fragility.csv")
    assert set(fits["controller"]) == {"isolated", "hinged", "constant_0.1", "intensity_ratchet"}
    assert {"theta_g", "sigma_ln", "status", "sample"} <= set(fits.columns)
    assert fits.loc[fits.status == "fitted", "theta_g"].gt(0).all()
    assert fits.loc[fits.status != "fitted", "theta_g"].isna().all()
    raw = pd.read_parquet(sub / "study" / "results.parquet")
    assert len(raw) == 20 * 3 * 4
    assert (sub / "fragility.png").stat().st_size > 1000
    # the hinged bridge never slides its bearings far; the device force of a constant 0.1 never reaches W
    c01 = fits[(fits.controller == "constant_0.1") & (fits.damage_state == "device_force_1W")]
    assert (c01.status == "not bracketed").all()
    shown = capsys.readouterr().out
    n_tasks = json.loads((sub / "timing.json").read_text())["tasks_run"]
    assert all(f"  {k}/{n_tasks} tasks (" in shown for k in range(1, n_tasks + 1)), shown  # every task said
    assert "  fitting (20 bootstrap resamples) ..." in shown
    assert main(["fragility", "--stripes", "3", "--n-boot", "20", "--out", str(out)]) == 0  # resumes
    assert json.loads((sub / "timing.json").read_text())["tasks_run"] == 0
    assert main(["fragility", "--stripes", "4", "--n-boot", "20", "--out", str(out)]) == 2  # another study
    assert "pass overwrite=True (--overwrite)" in capsys.readouterr().err


def test_study_command_runs_the_example(tmp_path, capsys):
    assert main(["study", "--example"]) == 0
    spec = json.loads(capsys.readouterr().out)
    spec["records"]["n"] = 2
    spec["records"]["duration_s"] = 3.0
    spec["ladder"]["values_g"] = [0.3]
    path = tmp_path / "s.json"
    path.write_text(json.dumps(spec))
    assert main(["study", str(path), "--out", str(tmp_path / "o"), "--csv"]) == 0
    df = pd.read_csv(tmp_path / "o" / "results.csv")
    assert len(df) == 2 * 1 * 2 * 3  # records x stripes x variants x controllers
    assert set(df["variant"]) == {"paper", "soft_abutment"}
    bad = dict(spec, ladder={"values_g": []})
    path.write_text(json.dumps(bad))
    assert main(["study", str(path), "--out", str(tmp_path / "o2")]) == 2
    assert "ladder.values_g is empty" in capsys.readouterr().err
    assert main(["study", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o3")]) == 2


def _tiny_study(tmp_path, capsys) -> Path:
    assert main(["study", "--example"]) == 0
    spec = json.loads(capsys.readouterr().out)
    spec.update(variants=[{"name": "paper", "bridge": None}], controllers=spec["controllers"][:1])
    spec["records"].update(n=2, duration_s=3.0)
    spec["ladder"]["values_g"] = [0.3]
    path = tmp_path / "s.json"
    path.write_text(json.dumps(spec))
    return path


def test_a_second_run_on_the_same_out_is_refused_by_name(tmp_path, capsys):
    from fpb_env.studies import Study, validate
    from fpb_env.studies.store import StudyBusyError, StudyStore

    spec, out = _tiny_study(tmp_path, capsys), tmp_path / "o"
    study_hash = validate(Study.from_json(spec)).study_hash
    with StudyStore(out, study_hash, {}):  # another run holds the folder
        with pytest.raises(StudyBusyError, match="in use by another run"):
            StudyStore(out, study_hash, {})
        assert main(["study", str(spec), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: {out} is in use by another run (process {os.getpid()} holds") and "\n" == err[-1]
        assert not (out / "results.parquet").exists()
    assert main(["study", str(spec), "--out", str(out)]) == 0  # released: the run goes ahead
    assert main(["study", str(spec), "--out", str(out)]) == 0  # and its own rerun resumes (lock released again)


@pytest.mark.parametrize("content", ['{"task_id": "TID", "rows": [{"x": 1}], "seconds": 0.1}', '{"rows": ',
                                     '{"task_id": "TID", "rows": {}, "seconds": 0.1}', '[]'])  # fmt: skip
def test_a_chunk_of_the_wrong_shape_is_named_and_moved_away(tmp_path, capsys, content):
    spec, out = _tiny_study(tmp_path, capsys), tmp_path / "o"
    assert main(["study", str(spec), "--out", str(out)]) == 0
    chunk = sorted(out.glob("chunks/*/run-*.json"))[0]
    chunk.write_text(content.replace("TID", chunk.stem))
    (out / "results.parquet").unlink()
    capsys.readouterr()
    assert main(["study", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {chunk} is not a chunk of this study") and err.rstrip().endswith("move it away")
    assert "KeyError" not in err and len(err.splitlines()) == 1
    chunk.rename(tmp_path / "moved.json")
    assert main(["study", str(spec), "--out", str(out)]) == 0  # recomputed
    assert chunk.is_file()


def test_heartbeat_speaks_when_the_work_is_silent():
    import threading

    from fpb_env.commands._progress import Heartbeat

    lines: list[str] = []
    two = threading.Event()

    def log(line):
        lines.append(line)
        if sum("... fitting" in x for x in lines) >= 2:
            two.set()

    with Heartbeat("warming up", every=0.05, log=log) as beat:
        beat.say("  1/3 tasks")
        beat.set("fitting")
        assert two.wait(30.0), lines  # silent work: a heartbeat line every `every` seconds
    assert lines[0] == "  1/3 tasks" and lines[1].startswith("  ... fitting, ") and lines[1].endswith(" s")
    n = len(lines)
    assert not threading.Event().wait(0.2) and len(lines) == n  # stopped with the block
