"""fpb_env._compiled._guard: numba cache files are dropped when a compiled source changes."""

from __future__ import annotations

import shutil

from fpb_env._compiled import _guard as cg


def make_package(tmp_path):
    pkg = tmp_path / "_compiled"
    pkg.mkdir()
    for path in cg.PACKAGE.glob("*.py"):
        shutil.copy(path, pkg / path.name)
    return pkg


def caches(pkg):
    return sorted(p.name for d in (pkg / "__pycache__",) for p in d.glob("*.nb*"))


def write_caches(pkg):
    for d in (pkg / "__pycache__",):
        d.mkdir(exist_ok=True)
        (d / "kernel.run_steps-1.py311.nbi").write_text("index")
        (d / "kernel.run_steps-1.py311.1.nbc").write_text("code")


def test_fresh_tree_is_stamped_and_kept(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = make_package(tmp_path)
    assert not cg.invalidate_stale_caches(pkg)  # nothing cached: only the stamps are written
    write_caches(pkg)  # what numba writes next matches these sources
    assert not cg.invalidate_stale_caches(pkg)
    assert len(caches(pkg)) == 2


def test_unstamped_or_changed_sources_drop_the_caches(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    pkg = make_package(tmp_path)
    write_caches(pkg)  # caches of unknown provenance
    assert cg.invalidate_stale_caches(pkg) and caches(pkg) == []
    write_caches(pkg)
    assert not cg.invalidate_stale_caches(pkg) and len(caches(pkg)) == 2
    with open(pkg / "shear_balance.py", "a") as f:  # an edit of an inlined file
        f.write("\n# edited\n")
    assert cg.sources_hash(pkg) != cg.sources_hash(cg.PACKAGE)
    assert cg.invalidate_stale_caches(pkg) and caches(pkg) == []


def test_numba_cache_dir_mirror_is_covered(tmp_path, monkeypatch):
    pkg = make_package(tmp_path)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "nbcache"))
    dirs = cg.cache_dirs(pkg)
    assert any(str(tmp_path / "nbcache") in str(d) and d.name == "_compiled" for d in dirs)
    mirror = tmp_path / "nbcache" / pkg.relative_to(pkg.anchor)
    mirror.mkdir(parents=True)
    (mirror / "kernel.run_steps-1.py311.nbi").write_text("index")
    assert cg.invalidate_stale_caches(pkg)
    assert not list(mirror.glob("*.nbi"))
