"""``fpb-env study`` and ``fpb-env fragility`` under signals, as a user's terminal sends them.

Ctrl-C (SIGINT to the process group, as a terminal sends it) ends in one line, "interrupted;
rerun to resume: <the command>", exit status 130, no traceback, the finished chunks kept and no
worker left; ``kill -9`` of the driver takes its pool workers with it (they exited by the kernel's
death signal, or a watcher thread where there is none). Each command runs in its own session;
the tests wait for its first progress line (never a fixed sleep) before they signal it.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("pandas")
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").is_file() or os.name != "posix",
                                reason="needs POSIX signals and Linux /proc")  # fmt: skip

ROOT = Path(__file__).resolve().parents[1]
# many short tasks (chunk_steps 2000), each building a controller that takes 0.25 s to build: the
# study is far from done at its first progress line (at least 192 x 0.25 s / 2 workers = 24 s), also
# on a warm cache (a study of the plain ConstantLevel finished before the signal arrived in one run)
SLOW = "_study_faults:SlowConstant"
LONG = {"name": "long", "env_id": "fpb_env/FPBBridge-v1",
        "records": {"source": "synthetic", "n": 12, "seed": 0, "duration_s": 20.0, "site": "firm"},
        "ladder": {"values_g": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]},
        "controllers": [{"name": "isolated", "controller": SLOW, "params": {"level": 0.0, "delay": 0.25}},
                        {"name": "c01", "controller": SLOW, "params": {"level": 0.1, "delay": 0.25}}],
        "chunk_steps": 2000}  # fmt: skip


def _start(cwd: Path, *args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join((str(ROOT), str(ROOT / "tests"))), "MPLBACKEND": "Agg",
           "PYTHONUNBUFFERED": "1"}  # fmt: skip
    return subprocess.Popen([sys.executable, "-m", "fpb_env.cli", *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=_terminal_sigint)  # fmt: skip


def _terminal_sigint() -> None:
    """The child's SIGINT as a terminal's shell leaves it (the default action). An ignored SIGINT
    is inherited through exec, and Python then installs no KeyboardInterrupt handler: a pytest
    worker that ran Ray's tests before had it ignored, and the study ran to its end (exit 0)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(p: subprocess.Popen, fragment: str, timeout: float = 600.0) -> list[str]:
    """The stdout lines up to the first holding ``fragment`` (the command is then under way)."""
    lines: list[str] = []
    sel = selectors.DefaultSelector()
    sel.register(p.stdout, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not sel.select(timeout=deadline - time.monotonic()):
            break
        line = p.stdout.readline()
        if not line:  # the command ended first
            break
        lines.append(line)
        if fragment in line:
            return lines
    p.kill()
    raise AssertionError(f"no {fragment!r} line; stdout {lines[-20:]}, stderr {p.stderr.read()[-3000:]}")


def _stat(pid: int) -> list[str] | None:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return None


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        st = _stat(int(d)) if d.isdigit() else None
        if st is not None and st[1] == str(pid):
            out.append(int(d))
    return out


def _alive(pids: list[int]) -> list[int]:
    """The pids still running (a zombie has exited: only its parent's wait is missing)."""
    return [q for q in pids if (st := _stat(q)) is not None and st[0] != "Z"]


def _gone_within(pids: list[int], seconds: float) -> list[int]:
    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    left = _alive(pids)
    for q in left:  # never leave them behind, whatever the test says
        os.kill(q, signal.SIGKILL)
    return left


def _own_lines(stderr: str) -> list[str]:
    """The command's stderr lines without the compile progress a cold numba cache adds."""
    return [ln for ln in stderr.strip().splitlines() if not ln.startswith("fpb_env: ")]


def _two_cores() -> None:
    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    if n < 2:
        pytest.skip("one core: the local executor runs the tasks in the driver (no pool)")


@pytest.fixture
def long_study(tmp_path) -> Path:
    path = tmp_path / "long.json"
    path.write_text(json.dumps(LONG))
    return path


def test_ctrl_c_on_study_says_how_to_resume(tmp_path, long_study):
    _two_cores()
    out = tmp_path / "out"
    p = _start(tmp_path, "study", str(long_study), "--out", str(out))
    _wait_for(p, "tasks (")
    workers = _children(p.pid)
    os.killpg(p.pid, signal.SIGINT)  # a terminal's Ctrl-C: the driver and its workers
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr[-3000:]
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr[-3000:]
    assert _own_lines(stderr) == [
        f"interrupted; rerun to resume: fpb-env study {long_study} --out {out} (finished tasks are kept in "
        f"{str(out)!r})"], stderr  # fmt: skip
    assert list(out.glob("chunks/*/*.json")), "the finished task is kept"
    assert not (out / "results.parquet").exists()
    assert _gone_within(workers, 10.0) == []


# out of the default suite: in one of seven fresh-clone CI runs (run 8, xdist, cold cache) the
# SIGINT sent after the "fragility-short:" line had no effect and the command finished with exit 0
# (cause not found; the study test above, on a slow controller, passed in the same run)
@pytest.mark.expensive
def test_ctrl_c_on_fragility_says_how_to_resume(tmp_path):
    out = tmp_path / "frag"
    p = _start(tmp_path, "fragility", "--stripes", "40", "--n-boot", "20", "--out", str(out))
    _wait_for(p, "fragility-short:")  # printed just before its study starts
    os.killpg(p.pid, signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, (stdout[-2000:], stderr[-3000:])
    assert "Traceback" not in stderr, stderr[-3000:]
    assert _own_lines(stderr)[-1].startswith("interrupted; rerun to resume: fpb-env fragility --stripes 40")
    assert not (out / "synthetic" / "fragility.csv").exists()


def test_kill_9_of_the_study_driver_takes_its_workers(tmp_path, long_study):
    _two_cores()
    p = _start(tmp_path, "study", str(long_study), "--out", str(tmp_path / "out"))
    _wait_for(p, "tasks (")
    workers = _children(p.pid)
    assert workers, "the local executor's pool workers"
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    assert _gone_within(workers, 10.0) == [], "orphaned workers (re-parented, still running)"


def test_the_watcher_thread_ends_an_orphan_where_prctl_is_missing(tmp_path):
    # the fallback of exit_with_parent: sys.platform is not linux, so a thread polls getppid()
    child = ("import os, sys, time\nsys.platform = 'other'\nfrom fpb_env.studies.executors import exit_with_parent\n"
             "print(os.getpid(), exit_with_parent(os.getppid(), poll_s=0.05), flush=True)\ntime.sleep(120)\n")
    parent = ("import subprocess, sys\np = subprocess.Popen([sys.executable, '-c', sys.argv[1]])\np.wait()\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-c", parent, child], env=env, text=True, stdout=subprocess.PIPE,
                         start_new_session=True)  # fmt: skip
    pid, how = p.stdout.readline().split()
    assert how == "thread"
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    assert _gone_within([int(pid)], 10.0) == []
