"""The compiled cache is keyed by the digest of the sources a process imported.

A tiny package with its own compiled folder and the same ``fpb_env._compiled._cache.install``
stands in for the real one, so that each compile takes a second, not minutes. Children run with
``PYTHONDONTWRITEBYTECODE`` so that Python itself never serves a stale ``.pyc`` of an edit
made within the same second.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

import fpb_env
from fpb_env._compiled import _cache

REPO = Path(fpb_env.__file__).resolve().parent.parent
NOTICE = "compiling the numba kernels into"

INIT = """
from pathlib import Path
from fpb_env._compiled._cache import install
CACHE = install(Path(__file__).resolve().parent / "_compiled", "tinypkg")
"""
KERNEL = """
from numba import njit
from .consts import MU_ITERS

@njit(cache=True)
def f(x):
    return x + MU_ITERS  # numba freezes MU_ITERS (another file) into the machine code
"""
CHILD = """
import sys
import tinypkg
from tinypkg._compiled.kernel import f
print("imported", flush=True)
sys.stdin.readline()  # the parent may edit the sources now: this process compiles the old ones
print("result", f(1.0), flush=True)
"""


def _env(root: Path, **extra) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), str(REPO)]), PYTHONDONTWRITEBYTECODE="1")
    env.pop("NUMBA_CACHE_DIR", None)
    env.update(extra)
    return env


def make_tiny(root: Path, mu_iters: int = 1) -> Path:
    pkg = root / "tinypkg"
    (pkg / "_compiled").mkdir(parents=True)
    (pkg / "__init__.py").write_text(INIT)
    (pkg / "_compiled" / "__init__.py").write_text("")
    (pkg / "_compiled" / "consts.py").write_text(f"MU_ITERS = {mu_iters}\n")
    (pkg / "_compiled" / "kernel.py").write_text(KERNEL)
    return pkg


def run_child(root: Path, edit=None, **env) -> tuple[float, str]:
    """Import the tiny package, let ``edit`` change the sources, then compile and call f(1.0)."""
    p = subprocess.Popen([sys.executable, "-c", CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=_env(root, **env), cwd=root)  # fmt: skip
    assert p.stdout.readline().strip() == "imported", p.stderr.read()
    if edit is not None:
        edit()
    out, err = p.communicate("go\n", timeout=300)
    assert p.returncode == 0, err
    return float(out.split()[-1]), err


def test_edit_during_a_compile_is_never_served(tmp_path):
    pkg = make_tiny(tmp_path)
    consts = pkg / "_compiled" / "consts.py"
    def pull_and_import():
        # a git pull lands while process A (which imported MU_ITERS = 1) compiles, and another
        # process imports the new sources before A saves (with the first guard, that import
        # re-stamped the cache folder, so A's stale kernels were then served as fresh)
        consts.write_text("MU_ITERS = 2\n")
        subprocess.run([sys.executable, "-c", "import tinypkg"], env=_env(tmp_path), cwd=tmp_path, check=True)

    a, err_a = run_child(tmp_path, edit=pull_and_import)
    assert a == 2.0  # A runs the code it imported
    assert err_a.count(NOTICE) == 1  # cold: said once
    b, err_b = run_child(tmp_path)  # a new process imports the new sources
    assert b == 3.0, "a process that imported new sources loaded a kernel compiled from old ones"
    assert err_b.count(NOTICE) == 1  # cold for the new digest
    c, err_c = run_child(tmp_path)
    assert c == 3.0 and NOTICE not in err_c  # warm: nothing compiles, nothing printed
    folders = sorted(p.name for p in (pkg / "_compiled" / "__pycache__" / "numba").iterdir())
    assert len(folders) == 2 and all(len(f) == _cache.DIGEST_CHARS for f in folders)
    consts.write_text("MU_ITERS = 1\n")  # back to the first sources: their cache is still good
    d, err_d = run_child(tmp_path)
    assert d == 2.0 and NOTICE not in err_d


def test_file_edited_between_digest_and_import_is_not_cached(tmp_path):
    pkg = make_tiny(tmp_path)
    cache = _cache.CompiledCache(pkg / "_compiled", "tinypkg", roots=[tmp_path / "root"])
    kernel = pkg / "_compiled" / "kernel.py"
    assert cache.unchanged(str(kernel))
    kernel.write_text(KERNEL + "\n# edited\n")
    with pytest.warns(_cache.CacheWarning, match="kernel.py changed"):
        assert not cache.unchanged(str(kernel))
    assert cache.owns(str(kernel)) and not cache.owns(str(tmp_path / "elsewhere.py"))


def test_old_digest_folders_are_pruned(tmp_path):
    pkg = make_tiny(tmp_path)
    root = tmp_path / "root"
    cache = _cache.CompiledCache(pkg / "_compiled", "tinypkg", roots=[root])
    olds = [root / f"{i:016x}" for i in range(5)]
    for i, p in enumerate(olds):
        p.mkdir(parents=True)
        os.utime(p, (1e9 + i, 1e9 + i))
    (root / "not-a-digest").mkdir()
    assert cache.folder == root / cache.digest[: _cache.DIGEST_CHARS]
    removed = cache.prune(root)
    left = sorted(p.name for p in root.iterdir())
    assert set(removed) == set(olds[:3])  # the two most recent stay, with the current one
    assert left == sorted([olds[3].name, olds[4].name, cache.folder.name, "not-a-digest"])


def test_numba_cache_dir_is_honoured(tmp_path, monkeypatch):
    import numba

    pkg = make_tiny(tmp_path)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "nbcache"))
    cache = _cache.CompiledCache(pkg / "_compiled", "tinypkg")
    assert cache.folder.parent == tmp_path / "nbcache" / "tinypkg"


def test_no_writable_folder_falls_back_to_tmp_then_to_no_cache(tmp_path, monkeypatch):
    pkg = make_tiny(tmp_path)
    blocked = tmp_path / "file"
    blocked.write_text("")  # a folder cannot be made under a file, even as root
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    cache = _cache.CompiledCache(pkg / "_compiled", "tinypkg", roots=[blocked / "a", blocked / "b"])
    with pytest.warns(_cache.CacheWarning, match="no writable numba cache folder .*instead") as rec:
        folder = cache.folder
    assert len(rec) == 1 and folder.parent == tmp_path / "tmp" / f"tinypkg-numba-{os.getuid()}"
    monkeypatch.setattr(tempfile, "tempdir", str(blocked))
    cache = _cache.CompiledCache(pkg / "_compiled", "tinypkg", roots=[blocked / "a"])
    with pytest.warns(_cache.CacheWarning, match="compiling without a cache"):
        assert cache.folder is None


def test_a_shared_tmp_folder_of_another_user_is_not_used(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planted = tmp_path / f"tinypkg-numba-{os.getuid()}"
    planted.mkdir()
    planted.chmod(0o777)  # world-writable: anyone could plant pickles there
    root = _cache._private_tmp_root("tinypkg")
    assert root is not None and root != planted and root.parent == tmp_path


def test_no_cache_child_compiles_and_runs(tmp_path):
    """With no folder writable at all, functions still compile and run; nothing is written."""
    make_tiny(tmp_path)
    blocked = tmp_path / "file"
    blocked.write_text("")
    script = textwrap.dedent(f"""
        import tempfile, warnings
        tempfile.tempdir = {str(blocked)!r}
        from pathlib import Path
        from fpb_env._compiled import _cache
        real = _cache.default_roots
        def roots(package, label):
            return [Path({str(blocked)!r}) / "x"] if label == "tinypkg" else real(package, label)
        _cache.default_roots = roots
        from tinypkg._compiled.kernel import f
        print(f(1.0))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=_env(tmp_path),
                         cwd=tmp_path, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert float(out.stdout.split()[-1]) == 2.0
    assert out.stderr.count("compiling without a cache") == 1
    assert not list(tmp_path.rglob("*.nbi"))


def _setpriv_works() -> bool:
    if sys.platform != "linux" or os.geteuid() != 0 or shutil.which("setpriv") is None:
        return False
    r = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", "id", "-u"],
                       capture_output=True, text=True)  # fmt: skip
    return r.returncode == 0 and r.stdout.strip() == "65534"


@pytest.mark.skipif(not _setpriv_works(), reason="needs root and setpriv to run as an unprivileged user")
def test_read_only_install_imports_with_one_warning():
    """A read-only copy of the package, HOME unwritable, an unprivileged user: import works."""
    base = Path(tempfile.mkdtemp(prefix="fpb_ro_"))
    try:
        base.chmod(0o755)
        shutil.copytree(REPO / "fpb_env", base / "fpb_env", ignore=shutil.ignore_patterns("__pycache__"))
        (base / "home").mkdir()
        for p in [base, *base.rglob("*")]:
            p.chmod(0o555 if p.is_dir() else 0o444)
        env = dict(os.environ, PYTHONPATH=str(base), HOME=str(base / "home"), PYTHONDONTWRITEBYTECODE="1")
        env.pop("NUMBA_CACHE_DIR", None)
        env.pop("XDG_CACHE_HOME", None)
        code = "import fpb_env; from fpb_env._compiled import CACHE; print(fpb_env.__file__); print(CACHE.folder)"
        r = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable,
                            "-c", code], capture_output=True, text=True, env=env, cwd="/", timeout=300)  # fmt: skip
        assert r.returncode == 0, r.stderr
        file, folder = r.stdout.split()
        assert file.startswith(str(base))
        assert folder.startswith(tempfile.gettempdir()) and "fpb_env-numba-65534" in folder
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and "no writable numba cache folder" in lines[0], r.stderr
    finally:
        for p in [base, *base.rglob("*")]:
            if p.is_dir():
                p.chmod(0o755)
        shutil.rmtree(base, ignore_errors=True)


def test_the_package_kernels_use_the_digest_folder():
    from numba.core import caching

    from fpb_env._compiled import CACHE, linalg

    assert CACHE.digest == _cache.digest_of(_cache.source_hashes(CACHE.package))
    assert caching.CacheImpl._locator_classes[0].__name__ == "DigestLocator"
    locator = linalg._mul._cache._impl.locator
    assert type(locator).__name__ == "DigestLocator"
    assert Path(locator.get_cache_path()) == CACHE.folder
    assert CACHE.folder.name == CACHE.digest[: _cache.DIGEST_CHARS]


def test_user_code_keeps_numba_default_locators(tmp_path, monkeypatch):
    import importlib

    (tmp_path / "user_mod_fpb_test.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef g(x):\n"
                                                   "    return x + 1\n")  # fmt: skip
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("user_mod_fpb_test")
    locator = mod.g._cache._impl.locator
    assert type(locator).__name__ != "DigestLocator"
    from numba import config

    # numba's own choice: its in-tree __pycache__, or NUMBA_CACHE_DIR when that is set
    assert (config.CACHE_DIR or str(tmp_path)) in locator.get_cache_path()
