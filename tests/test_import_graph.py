"""The library stands on its own: nothing under ``fpb_env/`` imports the application layer
``agents`` (statically, by the import graph of every module, including imports inside functions),
and a study and a batched run with library-only controllers load no ``agents`` module (nor
torch, stable-baselines3, ray or matplotlib) in a fresh process."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = ROOT / "fpb_env"
APP = "agents"
HEAVY = ("torch", "stable_baselines3", "ray", "matplotlib")
#: a string that names an ``agents`` module (or ``module:Class`` / ``module.Class`` in it)
NAMES_APP = re.compile(rf"^{APP}(\.[A-Za-z_]\w*)*(:[A-Za-z_]\w*)?$")
#: the library's strings that name ``agents`` code, each with why it is not a dependency; a new
#: one fails :func:`test_library_strings_naming_agents_are_the_known_ones` until listed here
ALLOWED_NAMES = {
    # the app's entry points: `fpb-env compare` / `fpb-env train` dispatch to agents by name
    ("fpb_env/cli.py", "agents.compare"),
    ("fpb_env/cli.py", "agents.train"),
    # the CLI's default studies: a user's choice of controller (agents' classical laws), imported
    # by the study only when it runs them
    ("fpb_env/commands/study.py", "agents.semi_active:LyapunovBangBang"),
    ("fpb_env/commands/fragility.py", "agents.adaptive:IntensityRatchet"),
    ("fpb_env/commands/fragility.py", "agents.semi_active:LyapunovBangBang"),
    ("fpb_env/bench/studies.py", "agents.semi_active:LyapunovBangBang"),
    # a saved run's env_wrapper names this wrapper: the library applies its map, never imports it
    ("fpb_env/benchmark/policy_maps.py", "agents.action_maps.LogLevelAction"),
}


def _modules() -> list[Path]:
    return sorted(p for p in LIBRARY.rglob("*.py") if "__pycache__" not in p.parts)


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def _package_of(path: Path) -> list[str]:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return parts if path.name == "__init__.py" else parts[:-1]


def imported_modules(path: Path, source: str | None = None) -> list[str]:
    """Every module ``path`` imports (its text, or ``source`` placed at ``path``), anywhere in
    it (top level, functions, branches), as absolute dotted names; ``from X import y`` gives
    ``X`` and ``X.y`` (y may be a module); ``import_module("literal")`` calls count too."""
    tree = ast.parse(path.read_text() if source is None else source, filename=str(path))
    out: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = _package_of(path)
                base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            out.append(mod)
            out += [f"{mod}.{a.name}" for a in node.names if a.name != "*"]
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)
              and ((isinstance(node.func, ast.Attribute) and node.func.attr == "import_module")
                   or (isinstance(node.func, ast.Name) and node.func.id in ("import_module", "__import__")))):
            out.append(node.args[0].value)  # importlib.import_module("...") with a literal name
    return out


def _is_app(name: str) -> bool:
    return name == APP or name.startswith(APP + ".")


def test_the_walk_sees_imports_inside_functions():
    # the checker itself, on a probe placed in fpb_env/studies/: lazy imports in a function, a
    # relative import, import_module with a literal name
    src = ("def f():\n    from agents.evaluation import run_batch\n    import agents\n"
           "    import importlib\n    importlib.import_module('agents.passive')\n"
           "from ..benchmark import batch\nfrom . import plan\n")  # fmt: skip
    names = set(imported_modules(LIBRARY / "studies" / "_probe.py", src))
    assert {"agents.evaluation", "agents", "agents.passive", "fpb_env.benchmark", "fpb_env.benchmark.batch",
            "fpb_env.studies.plan"} <= names, names  # fmt: skip


def test_no_library_module_imports_agents():
    offenders = {}
    for p in _modules():
        bad = sorted({n for n in imported_modules(p) if _is_app(n)})
        if bad:
            offenders[_rel(p)] = bad
    assert not offenders, f"library modules importing the app layer: {offenders}"


def _strings(path: Path) -> list[str]:
    """The string constants of ``path`` outside docstrings."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docs.add(id(body[0].value))
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]  # fmt: skip


def test_library_strings_naming_agents_are_the_known_ones():
    # a string naming agents code is how a dynamic import would hide from the import graph
    found = {(_rel(p), s) for p in _modules() for s in _strings(p) if NAMES_APP.match(s)}
    assert found <= ALLOWED_NAMES, f"new strings naming agents code: {sorted(found - ALLOWED_NAMES)}"
    assert ("fpb_env/cli.py", "agents.compare") in found  # the check sees the dispatch table


def test_a_study_and_a_batch_run_without_agents(tmp_path):
    code = f"""
import sys
import numpy as np
import fpb_env, fpb_env.benchmark, fpb_env.studies
from fpb_env.benchmark import ConstantLevel, references, run_batch
from fpb_env.motion.synthetic import kanai_tajimi
from fpb_env.studies import ControllerSpec, Ladder, Records, Study, run
from fpb_env.studies.executors import LocalExecutor

loaded = sorted(m for m in sys.modules if m.split(".")[0] in {(APP, *HEAVY)!r})
assert not loaded, ("imports", loaded)
st = Study(records=Records("synthetic", n=1, duration_s=1.0), ladder=Ladder((0.3,)),
           controllers=(ControllerSpec("const", "fpb_env.benchmark.passive:ConstantLevel", {{"level": 0.1}}),),
           env_kwargs={{"tail_duration": 0.2}}, chunk_steps=2000)
df = run(st, LocalExecutor(workers=1))
assert len(df) == 1 and 0.0 < df["score"].iloc[0] < 2.0, df
gm = kanai_tajimi(np.random.default_rng(0), pga_g=0.3, duration=1.0, name="probe")
refs = references([gm], env_kwargs={{"tail_duration": 0.2}}, conventional=False)
eps = run_batch(ConstantLevel, [gm], env_kwargs={{"tail_duration": 0.2}}, params={{"level": 0.1}}, refs=refs)
assert len(eps) == 1 and abs(eps[0].ret + eps[0].score) < 1e-9, (eps[0].ret, eps[0].score)
print(sorted(m for m in sys.modules if m.split(".")[0] in {(APP, *HEAVY)!r}))
"""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900, env=env,
                       cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.strip().splitlines()[-1] == "[]", p.stdout
