"""Big record files: the size is checked before reading, the values are streamed, progress is shown.

The streamed parse (numpy's C parser a block of lines at a time) must give exactly what the
line-by-line parser gives, across block boundaries, and must hand every file it cannot take to
that parser, which names the line of an error.
"""

from __future__ import annotations

import numpy as np
import pytest

from fpb_env.motion import _reading
from fpb_env.motion.records import DEFAULT_MAX_FILE_BYTES, _single_column_slow, load_record, load_single_column
from fpb_env.units import STANDARD_GRAVITY as G


def _write(path, values, head="# dt: 0.01\n# units: g\n", fmt="{:.9e}", tail="\n"):
    path.write_text(head + "\n".join(fmt.format(v) for v in values) + tail)
    return path


@pytest.mark.parametrize("tail", ["\n", ""], ids=["newline_at_end", "no_newline_at_end"])
def test_streamed_blocks_equal_the_line_by_line_parse(tmp_path, monkeypatch, tail):
    values = np.random.default_rng(3).normal(0.0, 0.2, 5001)
    p = _write(tmp_path / "r.txt", values, tail=tail)
    monkeypatch.setattr(_reading, "_CHUNK_BYTES", 997)  # many blocks, cut mid-line
    gm = load_single_column(p)
    slow, comments, error = _single_column_slow(p)
    assert error is None and [c for _, c in comments] == ["# dt: 0.01", "# units: g"]
    assert gm.n_samples == 5001 and np.array_equal(gm.acceleration, slow * G)
    assert gm.metadata["header"] == {"dt": "0.01", "units": "g"}


@pytest.mark.parametrize(("body", "line", "says"), [
    ("0.1\n0.2\n# late\n0.3\n", None, None),  # a late comment: read, as before
    ("0.1\n\n0.2\n", None, None),  # a blank line: skipped, as before
    ("0.1\n0.2 0.3\n", 4, "one value per line"),
    ("0.1 0.2\n \n0.3\n", 3, "one value per line"),  # a blank line must not hide the second value
    ("0.1\nnan\n", 4, "non-finite"),
    ("0.1\n1,5\n", 4, "cannot read a number"),
])  # fmt: skip
def test_what_the_fast_parser_cannot_take_goes_line_by_line(tmp_path, monkeypatch, body, line, says):
    monkeypatch.setattr(_reading, "_CHUNK_BYTES", 4)
    p = tmp_path / "r.txt"
    p.write_text("# dt: 0.01\n# units: g\n" + body)
    if says is None:
        assert load_single_column(p).n_samples == (3 if "0.3" in body else 2)
        monkeypatch.setattr(_reading, "_CHUNK_BYTES", 2**24)  # and in one block
        assert load_single_column(p).n_samples == (3 if "0.3" in body else 2)
    else:
        for chunk in (4, 2**24):
            monkeypatch.setattr(_reading, "_CHUNK_BYTES", chunk)
            with pytest.raises(ValueError, match=rf"line {line}: .*{says}"):
                load_single_column(p)


def test_size_checked_before_reading(tmp_path):
    p = _write(tmp_path / "r.txt", np.zeros(100))
    size = p.stat().st_size
    for loader in (load_record, load_single_column):
        with pytest.raises(ValueError, match=rf"over the limit of 50 B .*max_bytes={size}"):
            loader(p, max_bytes=50)
    assert load_record(p, max_bytes=size).n_samples == 100
    for bad in (True, 0, -1, 1.5, "10"):
        with pytest.raises(ValueError, match="max_bytes must be a positive integer"):
            load_record(p, max_bytes=bad)
    assert DEFAULT_MAX_FILE_BYTES == 2**30
    at2 = tmp_path / "r.AT2"
    at2.write_text("PEER\nx\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS=    2, DT=   .0100 SEC\n0.1 0.2\n")
    with pytest.raises(ValueError, match="over the limit"):
        load_record(at2, max_bytes=10)
    assert load_record(at2).n_samples == 2


def test_progress_on_stderr_for_a_big_file(tmp_path, monkeypatch, capsys):
    p = _write(tmp_path / "r.txt", np.ones(2000))
    load_record(p)
    assert capsys.readouterr().err == ""  # small: silent
    monkeypatch.setattr(_reading, "PROGRESS_BYTES", 1000)
    monkeypatch.setattr(_reading, "_REPORT_EVERY", 0.0)
    monkeypatch.setattr(_reading, "_CHUNK_BYTES", 4096)
    load_record(p)
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"loading {p} (") and err[-1].startswith(f"loaded {p}: 2000 values in ")
    assert any("% of" in line for line in err[1:-1])
    load_record(p, progress=False)
    assert capsys.readouterr().err == ""
