"""``fpb-env``: the commands, their lazy imports, and their checks before anything is computed.

Every unusable path is one ``error: ...`` line on stderr naming the option and quoting the value,
with a non-zero exit status and nothing computed (nothing on stdout); existing outputs are not
overwritten. Each command runs as a user would run it (a subprocess from a scratch folder).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("torch", "stable_baselines3", "matplotlib", "ray")


def _run(cwd: Path, *args: str, script: str | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    head = [str(ROOT / "scripts" / script)] if script else ["-m", "fpb_env.cli"]
    return subprocess.run([sys.executable, *head, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)  # fmt: skip


def _one_line_error(p: subprocess.CompletedProcess, *fragments: str) -> None:
    assert p.returncode != 0, p.stdout[-2000:]
    err = p.stderr.strip()
    assert "Traceback" not in err, err[-3000:]
    assert len(err.splitlines()) == 1 and err.startswith("error:"), err[-3000:]
    for f in fragments:
        assert f in err, (f, err)
    assert p.stdout.strip() == "", p.stdout[-2000:]  # refused before computing anything


@pytest.fixture
def a_file(tmp_path) -> Path:
    """A regular file: a folder cannot be made under it."""
    f = tmp_path / "plain.txt"
    f.write_text("not a folder\n")
    return f


# --- the command line itself ----------------------------------------------------------------
def test_help_lists_every_command_and_imports_nothing_heavy(tmp_path):
    code = ("import sys\nfrom fpb_env import cli\ntry:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"print('HEAVY', sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))")  # fmt: skip
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    for command in ("simulate", "compare", "train", "reproduce", "bench"):
        assert command in p.stdout
    assert "HEAVY []" in p.stdout, p.stdout[-500:]


def test_version_and_help_in_plain_text(tmp_path):
    import fpb_env

    p = _run(tmp_path, "--version")
    assert p.returncode == 0 and p.stdout.strip() == f"fpb-env {fpb_env.__version__}", (p.stdout, p.stderr)
    for args in (["--help"], ["study", "--help"], ["fragility", "--help"], ["compare", "--help"]):
        p = _run(tmp_path, *args)
        assert p.returncode == 0, p.stderr[-2000:]
        for markup in ("``", ":mod:", ":func:", ":class:", ":meth:", ":data:"):
            assert markup not in p.stdout, (args, markup, p.stdout[:3000])
    assert "agents.compare" in _run(tmp_path, "--help").stdout  # the role's target stays, as text


def test_train_refuses_a_silent_budget_change_in_a_subprocess(tmp_path):
    pytest.importorskip("stable_baselines3")
    _one_line_error(_run(tmp_path, "train", "--algo", "ppo", "--env", "fpb_env/FPBBridge-v1", "-n", "0"),
                    "-n/--n-timesteps", "got 0")  # fmt: skip
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").rglob("*.json"))


def test_reproduce_and_bench_help_are_the_commands_own(tmp_path):
    for args, flag in ((("reproduce", "table2"), "--paper-table"), (("reproduce", "figures"), "--out"),
                       (("bench",), "--ref-cache")):  # fmt: skip
        p = _run(tmp_path, *args, "--help")
        assert p.returncode == 0 and flag in p.stdout, p.stderr[-2000:]
    p = _run(tmp_path, "reproduce", "tables")
    assert p.returncode == 2 and "invalid choice" in p.stderr


# --- output paths checked before computing ----------------------------------------------------
def test_reproduce_table2_out_under_a_file_is_refused_first(tmp_path, a_file):
    bad = str(a_file / "out")
    _one_line_error(_run(tmp_path, "reproduce", "table2", "--out", bad, "--quick"), "--out", repr(bad))
    # the script wrapper is the same command
    _one_line_error(_run(tmp_path, "--out", bad, "--quick", script="reproduce_table2.py"), "--out")


def test_reproduce_figures_out_is_a_file(tmp_path, a_file):
    _one_line_error(_run(tmp_path, "reproduce", "figures", "--out", str(a_file), "--quick"), "--out",
                    repr(str(a_file)))  # fmt: skip


def test_reproduce_missing_records_folder(tmp_path):
    missing = str(tmp_path / "no_records")
    _one_line_error(_run(tmp_path, "reproduce", "table2", "--records", missing, "--out", str(tmp_path / "o")),
                    "--records", repr(missing))  # fmt: skip


@pytest.mark.parametrize("dt, says", [("0", "positive number of seconds, got 0.0"),
                                      ("nan", "positive number of seconds, got nan"),
                                      ("-0.01", "positive number of seconds"),
                                      ("1e-6", "memory budget"),  # Mexico, 163 s: ~96 GiB of histories
                                      ("200", "shorter than the shortest run")])  # fmt: skip
def test_reproduce_table2_bad_dt_is_refused_before_any_run(tmp_path, dt, says):
    out = tmp_path / "o"
    _one_line_error(_run(tmp_path, "reproduce", "table2", "--out", str(out), "--dt", dt), "--dt", says)
    assert not out.exists()


def test_simulate_json_under_a_file_is_refused_first(tmp_path, a_file):
    bad = str(a_file / "peaks.json")
    _one_line_error(_run(tmp_path, "simulate", "--config", "isolated", "--json", bad), "--json", repr(bad))


def test_simulate_existing_json_is_kept(tmp_path):
    out = tmp_path / "peaks.json"
    out.write_text("{}")
    _one_line_error(_run(tmp_path, "simulate", "--config", "isolated", "--json", str(out)), "--overwrite")
    assert out.read_text() == "{}"


def test_bench_out_checked_and_never_overwritten(tmp_path, a_file):
    bad = str(a_file / "bench.json")
    _one_line_error(_run(tmp_path, "bench", "--quick", "--out", bad), "--out", repr(bad))
    existing = tmp_path / "bench.json"
    existing.write_text('{"mine": 1}')
    _one_line_error(_run(tmp_path, "bench", "--quick", "--out", str(existing)), "--overwrite")
    assert json.loads(existing.read_text()) == {"mine": 1}
    _one_line_error(_run(tmp_path, "bench", "--quick", "--out", str(tmp_path)), "--out", "folder")


def test_train_log_folder_under_a_file_is_refused_first(tmp_path, a_file):
    pytest.importorskip("stable_baselines3")
    bad = str(a_file / "runs")
    _one_line_error(_run(tmp_path, "train", "--algo", "ppo", "-n", "64", "-f", bad), "--log-folder", repr(bad))


def test_compare_out_is_a_file(tmp_path, a_file):
    _one_line_error(_run(tmp_path, "compare", "--out", str(a_file), "--no-figures"), "--out", repr(str(a_file)))


# --- compare's inputs -------------------------------------------------------------------------
def test_compare_missing_records(tmp_path):
    missing = str(tmp_path / "missing")
    _one_line_error(_run(tmp_path, "compare", "--records", missing, "--out", str(tmp_path / "o")),
                    "--records", repr(missing))  # fmt: skip


def test_compare_missing_or_broken_tuned(tmp_path):
    missing = str(tmp_path / "missing.json")
    _one_line_error(_run(tmp_path, "compare", "--tuned", missing, "--out", str(tmp_path / "o")),
                    "--tuned", repr(missing))  # fmt: skip
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    _one_line_error(_run(tmp_path, "compare", "--tuned", str(broken), "--out", str(tmp_path / "o")),
                    "--tuned", repr(str(broken)))  # fmt: skip


def test_compare_mistyped_rl_path_is_an_error(tmp_path):
    typo = str(tmp_path / "runs" / "ppo" / "modle.zip")
    p = _run(tmp_path, "compare", "--rl", typo, "--out", str(tmp_path / "o"), "--no-figures")
    _one_line_error(p, "--rl", repr(typo))
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_unwritable_place_is_refused_even_as_root(tmp_path):
    # /proc refuses new files whatever the permission bits say (root passes os.access)
    bad = "/proc/fpb_env_test/peaks.json"
    _one_line_error(_run(tmp_path, "simulate", "--config", "isolated", "--json", bad), "--json", repr(bad),
                    "not writable")  # fmt: skip
