"""The package layout: compiled code in one folder, modules of a readable size, scripts that are
thin wrappers, the old import paths kept until 1.0, and the public names importable.
"""

from __future__ import annotations

import ast
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import fpb_env

ROOT = Path(__file__).resolve().parents[1]
CODE_DIRS = ("fpb_env", "agents", "scripts")
MAX_LINES = 450
TOO_LONG_ALLOWED = {
    "fpb_env/motion/records.py": "cohesive: the record formats and their loaders in one place",
}
# old public module path -> the module it now is (the shims replace themselves in sys.modules)
MOVED = {
    "fpb_env.records": "fpb_env.motion.records",
    "fpb_env.suites": "fpb_env.motion.suites",
    "fpb_env.synthetic": "fpb_env.motion.synthetic",
    "fpb_env.spectra": "fpb_env.motion.spectra",
    "fpb_env.newmark": "fpb_env.sim.newmark",
    "fpb_env.paper": "fpb_env.analysis.paper",
    "fpb_env.metrics": "fpb_env.analysis.metrics",
}
HEAVY = ("torch", "stable_baselines3", "matplotlib", "ray")


def _modules(*dirs: str) -> list[Path]:
    return sorted(p for d in dirs for p in (ROOT / d).rglob("*.py") if "__pycache__" not in p.parts)


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def test_cache_true_only_in_compiled():
    # the cache guard hashes fpb_env/_compiled/ only: a cached kernel elsewhere could go stale
    pattern = re.compile(r"cache\s*=\s*True")
    offenders = [_rel(p) for p in _modules(*CODE_DIRS, "tests")
                 if "_compiled" not in p.parts and p.name not in ("test_layout.py", "test_cache_race.py")
                 and pattern.search(p.read_text())]  # fmt: skip
    assert not offenders, offenders


def test_no_module_over_the_line_limit():
    sizes = {_rel(p): len(p.read_text().splitlines()) for p in _modules(*CODE_DIRS)}
    over = {f: n for f, n in sizes.items() if n > MAX_LINES and f not in TOO_LONG_ALLOWED}
    assert not over, f"modules over {MAX_LINES} lines: {over}"


def test_too_long_allow_list_is_current():
    # an entry whose file no longer exists is stale (a split file that shrank may stay: the lead
    # clears the branch-core entries at merge)
    assert all((ROOT / f).is_file() for f in TOO_LONG_ALLOWED), TOO_LONG_ALLOWED


def test_scripts_do_not_touch_sys_path():
    offenders = [_rel(p) for p in _modules("scripts") if "sys.path" in p.read_text()]
    assert not offenders, offenders


def test_package_modules_do_not_import_tests():
    offenders = []
    for p in _modules("fpb_env", "agents"):
        for node in ast.walk(ast.parse(p.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            if any(n == "tests" or n.startswith(("tests.", "reference_event", "conftest")) for n in names):
                offenders.append(_rel(p))
    assert not offenders, offenders


def test_reference_solver_is_independent_of_the_library():
    # the oracle imports numpy, scipy and the stdlib only, and nothing of fpb_env outside itself
    for p in _modules("fpb_env/analysis/reference"):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                assert node.level == 1, (_rel(p), node.module)  # from .x import ... only
            elif isinstance(node, ast.ImportFrom | ast.Import):
                mods = [node.module] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                for m in mods:
                    top = m.split(".")[0]
                    assert top in ("numpy", "scipy", "__future__") or top in sys.stdlib_module_names, (_rel(p), m)


@pytest.mark.parametrize("old, new", sorted(MOVED.items()))
def test_old_module_paths_are_the_moved_modules(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_sb3_vec_path_imports():
    pytest.importorskip("stable_baselines3")
    mod = importlib.import_module("fpb_env.envs.sb3_vec")
    assert callable(mod.make_sb3_vec_env) and isinstance(mod.FPBBridgeSB3VecEnv, type)
    assert sys.modules["fpb_env.envs.sb3_vec"] is mod


def test_public_names_importable():
    missing = [n for n in fpb_env.__all__ if not hasattr(fpb_env, n)]
    assert not missing, missing


def test_batch_stepper_and_load_record_from_fpb_env():
    from fpb_env import BatchStepper, load_record  # noqa: F401


def test_import_fpb_env_imports_nothing_heavy():
    code = ("import sys, fpb_env, fpb_env.cli\n"
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))")  # fmt: skip
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.strip() == "[]", p.stdout
