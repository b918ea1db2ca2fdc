"""``fpb-env bench --cold``: the first call of each headline command on an empty numba cache.

Each row runs in a fresh Python process, in the source folder, with ``NUMBA_CACHE_DIR`` set to
a new, empty folder (removed afterwards), then once more in another fresh process on the cache
the first one filled (the warm column). The source folder on ``PYTHONPATH`` is this checkout by default;
``--source DIR`` (or ``FPB_ENV_COLD_SOURCE``) measures another one, e.g. a worktree of an
older commit, the same way. Rows:

``compare``   ``fpb-env compare`` (its default records, and the RL runs of the checkout's
              ``models/``), output and result cache in a new temporary folder, so no cached
              reference or oracle is reused;
``simulate``  ``fpb_env.simulate`` of the paper's isolated bridge under the default motion;
``env``       ``gymnasium.make("fpb_env/FPBBridge-v1")``, reset and one step;
``make_vec``  ``gymnasium.make_vec("fpb_env/FPBBridge-v1", 4)``, reset and one step;
``tests``     the README's test command, ``python -m pytest -q -n auto --dist loadgroup``
              (only when asked for: it takes minutes).

Per row: wall time [s] and CPU time [s] (user + system of the child and its children: less
sensitive than wall time to other work on a shared machine), its exit status, and the load
average before it started.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIMULATE = """
import fpb_env
from fpb_env.motion.synthetic import default_motion
fpb_env.simulate(fpb_env.paper_bridge("isolated"), default_motion(), dt=0.01).peaks()
"""
ENV = """
import gymnasium, fpb_env
env = gymnasium.make("fpb_env/FPBBridge-v1")
env.reset(seed=0)
env.step(env.action_space.sample())
"""
MAKE_VEC = """
import gymnasium, fpb_env
env = gymnasium.make_vec("fpb_env/FPBBridge-v1", 4)
env.reset(seed=0)
env.step(env.action_space.sample())
"""
#: name -> (command after the interpreter, with {tmp} the row's temporary folder, and what it is)
ROWS = {
    "compare": (["-m", "fpb_env.cli", "compare", "--out", "{tmp}/compare", "--cache", "{tmp}/cache"],
                "fpb-env compare"),
    "simulate": (["-c", SIMULATE], "fpb_env.simulate (paper bridge, default motion)"),
    "env": (["-c", ENV], 'gym.make("fpb_env/FPBBridge-v1"), reset and one step'),
    "make_vec": (["-c", MAKE_VEC], 'gymnasium.make_vec("fpb_env/FPBBridge-v1", 4), reset and one step'),
    "tests": (["-m", "pytest", "-q", "-n", "auto", "--dist", "loadgroup"], "the README's test command"),
}
DEFAULT_ROWS = ("compare", "simulate", "env", "make_vec")
TIMEOUT = 3600.0  # [s] per process


def default_source() -> Path:
    """The checkout measured: ``FPB_ENV_COLD_SOURCE``, else the one this module belongs to."""
    env = os.environ.get("FPB_ENV_COLD_SOURCE")
    return Path(env) if env else Path(__file__).resolve().parents[2]


def parse_rows(text: str) -> list[str]:
    """The row names of a comma-separated ``--cold-rows``; ``ValueError`` naming an unknown one."""
    rows = [r.strip() for r in text.split(",") if r.strip()]
    bad = [r for r in rows if r not in ROWS]
    if bad or not rows:
        raise ValueError(f"--cold-rows must name rows among {', '.join(ROWS)}, got {text!r}")
    return rows


def check_source(source: Path) -> Path:
    """``source`` resolved; ``ValueError`` unless it holds an ``fpb_env`` package."""
    src = Path(source).expanduser().resolve()
    if not (src / "fpb_env" / "__init__.py").is_file():
        raise ValueError(f"--source must be a checkout holding fpb_env/__init__.py, got {str(source)!r}")
    return src


def run_once(args: list[str], source: Path, cache_dir: Path, tmp: Path, cwd: Path) -> dict:
    """One fresh process of ``python args`` in ``cwd`` with ``NUMBA_CACHE_DIR=cache_dir`` and
    ``source`` first on ``PYTHONPATH``; its wall and CPU seconds, exit status and the tail of its
    stderr."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), PYTHONDONTWRITEBYTECODE="1")
    env["PYTHONPATH"] = os.pathsep.join([str(source), *filter(None, [os.environ.get("PYTHONPATH")])])
    cmd = [sys.executable, *(a.replace("{tmp}", str(tmp)) for a in args)]
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    c0 = os.times()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True, timeout=TIMEOUT)  # fmt: skip
        status, err = p.returncode, p.stderr
    except subprocess.TimeoutExpired as exc:
        status, err = "timeout", str(exc.stderr or "")
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    return {"wall_s": wall, "cpu_s": cpu, "status": status, "loadavg": load,
            "stderr_tail": err.strip().splitlines()[-5:] if err else []}  # fmt: skip


def run_row(name: str, source: Path, warm: bool = True) -> dict:
    """Row ``name``: cold on a new empty cache, then (``warm``) again on the cache it filled."""
    args, what = ROWS[name]
    tmp = Path(tempfile.mkdtemp(prefix=f"fpb_cold_{name}_"))
    try:
        cache_dir = tmp / "numba"
        cache_dir.mkdir()
        cwd = source  # as a user runs them: fpb-env compare also picks up the checkout's models/ runs
        row = {"row": name, "what": what, "cold": run_once(args, source, cache_dir, tmp, cwd)}
        if warm:
            shutil.rmtree(tmp / "compare", ignore_errors=True)  # the result cache stays: as a rerun
            row["warm"] = run_once(args, source, cache_dir, tmp, cwd)
        return row
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cell(r: dict | None) -> str:
    if r is None:
        return "-"
    ok = "" if r["status"] == 0 else f" (exit {r['status']})"
    return f"{r['wall_s']:7.1f} s wall {r['cpu_s']:7.1f} s cpu{ok}"


def bench_cold(rows: list[str], source: Path, warm: bool = True) -> dict:
    """Run ``rows`` one after the other, print the table, return ``{"source", "rows"}``."""
    print(f"\n[cold] first call in a fresh process, empty numba cache, source {source}")
    print(f"{'row':9} {'load':>5}  {'cold':32} {'warm':32}")
    out = []
    for name in rows:
        r = run_row(name, source, warm and name != "tests")  # the suite once: minutes
        out.append(r)
        print(f"{name:9} {r['cold']['loadavg']:5.2f}  {_cell(r['cold']):32} {_cell(r.get('warm')):32}", flush=True)
        for part in ("cold", "warm"):
            if part in r and r[part]["status"] != 0:
                print(f"    {part} run failed: " + " | ".join(r[part]["stderr_tail"]))
    return {"source": str(source), "rows": out}
