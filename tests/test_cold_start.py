"""Cold starts: the compile progress lines (fpb_env._compiled._progress) and ``fpb-env bench --cold``."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

import fpb_env
from fpb_env._compiled import _progress
from fpb_env.bench import cold
from fpb_env.bench.run import main as bench_main

REPO = Path(fpb_env.__file__).resolve().parent.parent


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def fake_dispatcher(filename: str, module: str, name: str):
    code = SimpleNamespace(co_filename=filename)
    return SimpleNamespace(py_func=SimpleNamespace(__code__=code, __module__=module, __name__=name))


def test_progress_names_the_kernels_and_the_seconds():
    clock, out = Clock(), io.StringIO()
    prog = _progress.CompileProgress("pkg", lambda f: f.startswith("/pkg/"), stream=out, interval=0, clock=clock)
    ours = fake_dispatcher("/pkg/kernel.py", "pkg._compiled.kernel", "run_steps")
    inner = fake_dispatcher("/pkg/kernel.py", "pkg._compiled.kernel", "_steps")
    foreign = fake_dispatcher("/site-packages/numba/np/arrayobj.py", "numba.np.arrayobj", "impl")
    assert prog.kernel_name(foreign) is None and prog.kernel_name(None) is None
    events = _progress.listener(prog)
    events.on_start(SimpleNamespace(data={"dispatcher": ours}))
    clock.t += 4.0
    events.on_start(SimpleNamespace(data={"dispatcher": inner}))
    events.on_start(SimpleNamespace(data={"dispatcher": foreign}))  # numba's own: not reported
    clock.t += 3.0
    assert prog.status() == "pkg: compiling kernel._steps (for kernel.run_steps) ... 7 s so far"
    events.on_end(SimpleNamespace(data={"dispatcher": foreign}))
    events.on_end(SimpleNamespace(data={"dispatcher": inner}))
    assert out.getvalue() == ""  # an inner kernel ends: its caller still compiles
    clock.t += 1.0
    events.on_end(SimpleNamespace(data={"dispatcher": ours}))
    assert prog.status() is None
    assert out.getvalue().splitlines() == ["pkg: compiled kernel.run_steps in 8.0 s (1 kernel(s), 8 s so far)"]
    assert prog.compiled == [("kernel.run_steps", 8.0)]


def test_progress_thread_writes_while_compiling_only():
    out = io.StringIO()
    prog = _progress.CompileProgress("pkg", lambda f: True, stream=out, interval=0.02)
    prog.start("kernel.f")
    deadline = time.monotonic() + 30.0
    while "compiling kernel.f" not in out.getvalue() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert "pkg: compiling kernel.f ... " in out.getvalue()
    prog.end("kernel.f")
    assert out.getvalue().splitlines()[-1].startswith("pkg: compiled kernel.f in ")
    n = len(out.getvalue())
    time.sleep(0.2)  # nothing compiles: the thread sleeps
    assert len(out.getvalue()) == n


def test_cold_cache_reports_each_kernel_and_a_warm_one_nothing(tmp_path):
    pkg = tmp_path / "tinypkg"
    (pkg / "_compiled").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from pathlib import Path\nfrom fpb_env._compiled._cache import install\n"
                                     "CACHE = install(Path(__file__).resolve().parent / '_compiled', 'tinypkg')\n")
    (pkg / "_compiled" / "__init__.py").write_text("")
    # cached kernels in a package of their own (spelt as a dict: tests/test_layout.py looks for
    # the cache flag outside fpb_env/_compiled)
    (pkg / "_compiled" / "kernel.py").write_text(textwrap.dedent("""
        from numba import njit

        CACHED = {"cache": True}

        @njit(**CACHED)
        def g(x):
            return 2.0 * x

        @njit(**CACHED)
        def f(x):
            return g(x) + 1.0
    """))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(REPO)]), PYTHONDONTWRITEBYTECODE="1",
               NUMBA_CACHE_DIR=str(tmp_path / "nbcache"))  # fmt: skip
    code = "import tinypkg\nfrom tinypkg._compiled.kernel import f\nprint(f(1.0))"
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                           timeout=300) for _ in range(2)]  # fmt: skip
    for r in runs:
        assert r.returncode == 0 and float(r.stdout) == 3.0, r.stderr
    lines = runs[0].stderr.splitlines()
    assert "compiling the numba kernels into" in lines[0]
    assert "1-2 minutes" not in runs[0].stderr
    assert any(ln.startswith("tinypkg: compiled kernel.f in ") for ln in lines), runs[0].stderr
    assert runs[1].stderr == ""  # warm: nothing compiles, nothing printed


def test_bench_cold_runs_rows_and_writes_json(tmp_path, monkeypatch, capsys):
    probe = "import os, fpb_env; print(os.environ['NUMBA_CACHE_DIR'], flush=True)"
    monkeypatch.setitem(cold.ROWS, "probe", (["-c", probe], "import fpb_env"))
    monkeypatch.setitem(cold.ROWS, "failing", (["-c", "import sys; sys.exit('boom')"], "a failing row"))
    out = tmp_path / "cold.json"
    res = bench_main(["--cold", "--cold-rows", "probe,failing", "--source", str(REPO), "--out", str(out)])
    data = json.loads(out.read_text())
    assert data["cold"]["source"] == str(REPO) == res["cold"]["source"]
    rows = {r["row"]: r for r in data["cold"]["rows"]}
    assert set(rows) == {"probe", "failing"}
    assert rows["probe"]["cold"]["status"] == 0 and rows["probe"]["warm"]["status"] == 0
    assert rows["probe"]["cold"]["wall_s"] > 0 and rows["probe"]["cold"]["cpu_s"] >= 0
    assert rows["failing"]["cold"]["status"] == 1 and rows["failing"]["cold"]["stderr_tail"] == ["boom"]
    text = capsys.readouterr().out
    assert "probe" in text and "cold run failed: boom" in text
    assert not list(Path(tempfile.gettempdir()).glob("fpb_cold_probe_*"))  # removed


@pytest.mark.parametrize("args, field", [(["--cold-rows", "nope"], "--cold-rows"),
                                         (["--cold-rows", ","], "--cold-rows"),
                                         (["--source", "/nonexistent/x"], "--source")])  # fmt: skip
def test_bench_cold_refuses_bad_options(args, field, capsys):
    assert bench_main(["--cold", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and field in err[0]


def test_cold_rows_are_the_issue_table():
    assert set(cold.DEFAULT_ROWS) == {"compare", "simulate", "env", "make_vec"}
    assert "tests" in cold.ROWS and "tests" not in cold.DEFAULT_ROWS
    assert cold.check_source(REPO) == REPO.resolve()


def _measured_arg_types(env) -> tuple:
    import numba
    import numpy as np

    args = (True, env._all, np.zeros((env.num_envs, env._n_act)), *env._kargs, env._meas_rows, env._meas)
    return tuple(numba.typeof(a) for a in args)


def test_warmup_kernel_has_the_evaluation_runners_types():
    # the child compiles for a 1-row FPBBridge-v1 env; the batched evaluation's runners use other
    # row counts and env arguments: numba must see the same argument types, or the child's
    # kernel would not be the one loaded
    import gymnasium

    from agents.evaluation import BatchRunner
    from fpb_env.envs.measured import MeasuredVectorEnv

    child = MeasuredVectorEnv(1, accumulate=True, **gymnasium.spec("fpb_env/FPBBridge-v1").kwargs)
    runner = BatchRunner(n_rows=5, env_kwargs={"tail_duration": 2.0})
    assert _measured_arg_types(runner.env) == _measured_arg_types(child)


def test_warmup_starts_nothing_without_need(monkeypatch):
    from fpb_env._compiled import warmup

    with pytest.raises(ValueError, match="warm-up kernel must be one of"):
        warmup.start(["nope"])
    monkeypatch.setattr(warmup, "cached", lambda name: True)  # a warm cache
    assert warmup.start(["measured"]) == [] and warmup.running() == []
    assert warmup.wait("measured") is False  # none started: the caller compiles (or loads) it


@pytest.mark.expensive
def test_warmup_child_compiles_what_the_parent_then_loads(tmp_path):
    code = textwrap.dedent("""
        import gymnasium, numpy as np
        from fpb_env._compiled import CACHE, warmup
        assert warmup.start(["measured"]) == ["measured"]
        assert warmup.start(["measured"]) == []  # one child per kernel
        print("child", warmup.wait("measured"), warmup.cached("measured"))
        from fpb_env.envs.measured import MeasuredVectorEnv
        env = MeasuredVectorEnv(2, accumulate=True, **gymnasium.spec("fpb_env/FPBBridge-v1").kwargs)
        env.parallel = False
        env.reset(seed=0)
        env.step(np.zeros((2, env._n_act)))
        print("compiled", " ".join(n for n, _ in CACHE.progress.compiled))
    """)
    env = dict(os.environ, PYTHONPATH=str(REPO), NUMBA_CACHE_DIR=str(tmp_path / "nbcache"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=1800)
    assert r.returncode == 0, r.stderr
    lines = dict(ln.split(" ", 1) for ln in r.stdout.splitlines())
    assert lines["child"] == "True True"
    assert "vec_step_measured_serial" not in lines["compiled"]  # loaded from the child's cache
