"""Numba's on-disk cache for the compiled sources, keyed by their digest.

Numba keys a cached function by its own source file only. The compiled cores here inline
functions from other files (``kernel._steps_plain`` inlines ``shear_balance.solve_box``, the vector
env's ``vec_kernel._chunk`` inlines ``kernel._steps_plain`` and ``env_kernels._measure``), and numba
freezes module-level constants such as ``MU_ITERS`` into the machine code. So a cache is valid
only for the exact set of sources that was in memory when it was compiled.

:func:`install` (called once, by ``_compiled/__init__``, before any compiled module loads)

* takes the SHA-256 digest of the folder's ``*.py`` files as they are at that moment, the
  sources this process is about to import;
* inserts a cache locator, first in numba's list, that claims only the functions defined in
  that folder and files them under one folder per digest,
  ``<root>/<digest[:16]>/``. A process that imported old sources and is still compiling while
  a ``git pull`` lands writes under the old digest, where no process importing the new sources
  looks. A file whose content differs from what was hashed (edited between the digest and its
  own import) is compiled without a cache;
* says once on stderr, at the first compilation in that folder, that kernels are compiling,
  then, through ``_progress.CompileProgress``, which kernel compiles and the seconds so far, at
  least every 5 s; a warm cache compiles nothing and prints nothing.

The roots are tried in numba's own order: ``numba.config.CACHE_DIR/fpb_env`` (when
``NUMBA_CACHE_DIR`` is set), ``__pycache__/numba`` beside the sources, numba's user-wide cache
folder ``<user cache dir>/numba/fpb_env``, then, with one warning, a private folder under the
temporary directory, and finally no cache at all (every process compiles). ``import fpb_env``
never fails for want of a writable folder. Older digest folders of the chosen root are pruned
when a new one starts, keeping the :data:`KEEP` most recent.

User code is not affected: the locator returns ``None`` for any file outside the folder, and
numba's global configuration is left alone.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import stat
import sys
import tempfile
import warnings
from pathlib import Path

DIGEST_CHARS = 16  # of the hex digest, in folder names: 64 bits are plenty against collisions
KEEP = 3  # digest folders kept per root (the current one included)
COMPILE_NOTICE = (
    "{label}: compiling the numba kernels into {folder} (first run after an install or an edit: "
    "each kernel once, when a command first needs it; the lines below name them) ..."
)


class CacheWarning(UserWarning):
    """The compiled kernels cannot be cached where numba would normally put them."""


def source_hashes(package: Path) -> dict[str, str]:
    """SHA-256 of each ``*.py`` file of ``package`` (by file name), read now."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(package.glob("*.py"))}


def digest_of(hashes: dict[str, str]) -> str:
    """One digest over the file names and their hashes (hex)."""
    h = hashlib.sha256()
    for name in sorted(hashes):
        h.update(name.encode() + b"\0" + hashes[name].encode() + b"\n")
    return h.hexdigest()


def _writable(folder: Path) -> bool:
    """Create ``folder`` if needed and check that a file can be written in it (numba's test)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _private_tmp_root(label: str) -> Path | None:
    """A per-user folder under the temporary directory that no other user can write.

    Numba unpickles what it finds in a cache folder, so a folder in a shared ``/tmp`` that
    another user created (or can write) must not be used.
    """
    try:
        base = Path(tempfile.gettempdir())
    except (OSError, FileNotFoundError):
        return None
    uid = os.getuid() if hasattr(os, "getuid") else 0
    root = base / f"{label}-numba-{uid}"
    try:
        root.mkdir(mode=0o700, exist_ok=True)
        st = root.lstat()
        if (not stat.S_ISDIR(st.st_mode) or (hasattr(os, "getuid") and st.st_uid != uid)
                or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)):  # fmt: skip
            return Path(tempfile.mkdtemp(prefix=f"{label}-numba-"))
        return root
    except OSError:
        return None


def default_roots(package: Path, label: str) -> list[Path]:
    """The cache roots in numba's order of preference (see the module docstring)."""
    import numba
    from numba.misc.appdirs import AppDirs

    roots = []
    if numba.config.CACHE_DIR:
        roots.append(Path(numba.config.CACHE_DIR) / label)
    roots.append(package / "__pycache__" / "numba")
    roots.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / label)
    return roots


class CompiledCache:
    """The cache of one folder of compiled sources (see the module docstring).

    Parameters
    ----------
    package : Path
        The folder whose ``*.py`` files hold every ``cache=True`` function.
    label : str
        Name used in folder names and messages (``"fpb_env"``).
    roots : list of Path, optional
        Candidate roots, most preferred first; default :func:`default_roots`.
    """

    def __init__(self, package: Path, label: str = "fpb_env", roots: list[Path] | None = None) -> None:
        self.package = Path(package).resolve()
        self.label = label
        self.hashes = source_hashes(self.package)  # once: the sources this process imports
        self.digest = digest_of(self.hashes)
        self._roots = roots
        self._folder: Path | None = None
        self._chosen = False
        self._announced = False
        self._warned_changed = False
        self.progress = None  # the _progress.CompileProgress of install()

    # --- where ----------------------------------------------------------------------------
    @property
    def folder(self) -> Path | None:
        """The cache folder of this digest, or None when nothing is writable (chosen on first use)."""
        if not self._chosen:
            self._chosen = True
            self._folder = self._choose()
        return self._folder

    def _choose(self) -> Path | None:
        key = self.digest[:DIGEST_CHARS]
        roots = self._roots if self._roots is not None else default_roots(self.package, self.label)
        for root in roots:
            if _writable(root / key):
                return root / key
        tried = ", ".join(str(r) for r in roots)
        tmp = _private_tmp_root(self.label)
        if tmp is not None and _writable(tmp / key):
            self._warn(f"no writable numba cache folder (tried {tried}); caching the compiled kernels in "
                       f"{tmp / key} instead")
            return tmp / key
        self._warn(f"no writable numba cache folder (tried {tried} and the temporary folder); compiling "
                   "without a cache, so every process compiles the kernels it uses")
        return None

    def _warn(self, message: str) -> None:
        # Attributed to the folder (no source line to quote), so the warning prints as one line.
        warnings.warn_explicit(f"{self.label}: {message}", CacheWarning, str(self.package), 0,
                               module=f"{self.label}._compiled")  # fmt: skip

    def owns(self, py_file: str) -> bool:
        """True if ``py_file`` is one of this folder's sources."""
        try:
            return Path(py_file).resolve().parent == self.package
        except OSError:
            return False

    def unchanged(self, py_file: str) -> bool:
        """True if ``py_file`` still has the content that went into the digest."""
        name = Path(py_file).name
        try:
            now = hashlib.sha256(Path(py_file).read_bytes()).hexdigest()
        except OSError:
            return False
        if now == self.hashes.get(name):
            return True
        if not self._warned_changed:
            self._warned_changed = True
            self._warn(f"{name} changed after this process hashed the compiled sources; its kernels are "
                       "compiled without a cache in this process")
        return False

    # --- the first compilation ------------------------------------------------------------
    def announce(self) -> None:
        """Say once on stderr that a compilation starts, and prune old digest folders."""
        if self._announced:
            return
        self._announced = True
        folder = self.folder
        where = str(folder) if folder is not None else "memory (no writable cache folder)"
        print(COMPILE_NOTICE.format(label=self.label, folder=where), file=sys.stderr, flush=True)
        if folder is not None:
            self.prune(folder.parent)

    def prune(self, root: Path, keep: int = KEEP) -> list[Path]:
        """Delete all but the ``keep`` most recent digest folders of ``root`` (never this one)."""
        key = self.digest[:DIGEST_CHARS]
        try:
            others = [p for p in root.iterdir() if p.is_dir() and p.name != key
                      and len(p.name) == DIGEST_CHARS and all(c in "0123456789abcdef" for c in p.name)]  # fmt: skip
            others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
        except OSError:
            return []
        removed = others[max(keep - 1, 0):]
        for p in removed:
            shutil.rmtree(p, ignore_errors=True)  # another process may be using it: best effort
        for f in [*self.package.glob("__pycache__/*.nbi"), *self.package.glob("__pycache__/*.nbc")]:
            f.unlink(missing_ok=True)  # the first guard's layout: never read again
        return removed


def _locator_class(cache: CompiledCache):
    """A numba cache locator bound to ``cache``: it claims the functions of its folder only."""
    from numba.core.caching import _CacheLocator

    class DigestLocator(_CacheLocator):
        _cache = cache

        def __init__(self, py_func, py_file, folder):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._folder = folder

        def get_cache_path(self):
            return str(self._folder) if self._folder is not None else ""

        def ensure_cache_path(self):
            if self._folder is not None:
                super().ensure_cache_path()

        def get_source_stamp(self):
            return self._cache.digest  # the whole folder's sources, not this file's alone

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            c = cls._cache
            if not c.owns(py_file):
                return None  # someone else's code: numba's own locators
            folder = c.folder if c.unchanged(py_file) else None
            return cls(py_func, py_file, folder)

    return DigestLocator


def _no_cache_patch() -> None:
    """Make numba neither load nor save for a locator without a folder (idempotent).

    Numba has no locator answer meaning "do not cache"; without a folder its save would fail
    (and its load would look in the working directory), so both are skipped for those
    locators only.
    """
    from numba.core import caching

    for name in ("_load_overload", "_save_overload"):
        original = getattr(caching.Cache, name)
        if getattr(original, "_fpb_env", False):
            continue

        def wrapper(self, sig, data, _original=original):
            if getattr(self._impl.locator, "_folder", True) is None:
                return None
            return _original(self, sig, data)

        wrapper._fpb_env = True
        setattr(caching.Cache, name, wrapper)


def _listener(cache: CompiledCache):
    from numba.core import event

    class FirstCompile(event.Listener):
        def on_start(self, ev):
            if cache._announced:
                return
            disp = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
            code = getattr(getattr(disp, "py_func", None), "__code__", None)
            if code is not None and cache.owns(code.co_filename):
                cache.announce()

        def on_end(self, ev):
            pass

    return FirstCompile()


def install(package: Path, label: str = "fpb_env", roots: list[Path] | None = None) -> CompiledCache:
    """Key numba's cache of the functions in ``package`` by the digest of its sources.

    Parameters
    ----------
    package : Path
        The folder of compiled sources (every ``cache=True`` function lives there).
    label : str
        Name used in folder names and messages.
    roots : list of Path, optional
        Candidate cache roots, most preferred first (default :func:`default_roots`).

    Returns
    -------
    CompiledCache
        The cache; ``.digest`` and ``.folder`` say what it uses.
    """
    from numba.core import caching, event

    from ._progress import CompileProgress, listener

    cache = CompiledCache(package, label, roots)
    caching.CacheImpl._locator_classes.insert(0, _locator_class(cache))
    _no_cache_patch()
    event.register("numba:compile", _listener(cache))
    cache.progress = CompileProgress(label, cache.owns)
    event.register("numba:compile", listener(cache.progress))
    return cache
