"""The first cache guard (superseded by ``_cache``), kept to clean up its layout.

Since ``_cache`` files every compiled function under a folder named by the digest of all the
compiled sources, the files this guard managed (``*.nbi``, ``*.nbc`` directly in
``_compiled/__pycache__`` or in the ``NUMBA_CACHE_DIR`` mirror) are never read again;
``_cache.CompiledCache.prune`` deletes the in-tree ones on the first compilation. What follows
is the original description.

Numba keys a cached function by its own source file only (its modification time and size). The
compiled cores here inline functions from other files: ``kernel._steps_plain`` inlines
``shear_balance.solve_box``, the vector env's ``vec_kernel._chunk`` inlines ``kernel._steps_plain`` and
``env_kernels._measure``. After an edit of one of those files (an editable install, a
``git pull``) numba would load a stale compiled copy of the others: wrong results, or a crash
when an argument layout changed. ``invalidate_stale_caches`` runs once on ``import fpb_env``,
before anything compiles: it hashes the compiled sources and, when the hash differs from the one
stored beside the cache, deletes the package's cache files (``*.nbi``, ``*.nbc``) so that
numba compiles afresh. A fresh install has fresh files and pays nothing but the hash (well under
a millisecond).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent  # the ``_compiled`` folder: every cached numba function
STAMP = "fpb_env_numba_sources.sha256"


def sources_hash(package: Path = PACKAGE) -> str:
    """SHA-256 over the compiled sources (name and content of each)."""
    h = hashlib.sha256()
    for path in sorted(package.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_dirs(package: Path = PACKAGE) -> list[Path]:
    """Where numba keeps the package's cache: ``__pycache__`` beside the sources, or the mirror
    of the source tree under ``NUMBA_CACHE_DIR`` when that is set."""
    dirs = {package / "__pycache__"}
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root:
        dirs.add(Path(root) / package.relative_to(package.anchor))
    return sorted(dirs)


def invalidate_stale_caches(package: Path = PACKAGE) -> bool:
    """Delete the package's numba cache files if the compiled sources changed since they were
    written; returns True if it deleted any. Never raises (a read-only install is left as it
    is: numba then uses its user cache, which a reinstall renews)."""
    try:
        digest = sources_hash(package)
        removed = False
        for d in cache_dirs(package):
            stamp = d / STAMP
            if not d.is_dir():  # nothing cached yet: what numba writes now matches these sources
                if d.parent.is_dir() and os.access(d.parent, os.W_OK):
                    d.mkdir(exist_ok=True)
                    stamp.write_text(digest + "\n")
                continue
            if stamp.exists() and stamp.read_text().strip() == digest:
                continue
            for f in list(d.glob("*.nbi")) + list(d.glob("*.nbc")):
                f.unlink(missing_ok=True)
                removed = True
            stamp.write_text(digest + "\n")
        return removed
    except OSError:
        return False
