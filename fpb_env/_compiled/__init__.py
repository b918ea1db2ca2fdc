"""Every numba-compiled (``cache=True``) module of the package, with the record layout they share
(``layout``) and the cache machinery (``_cache``, ``_guard``).

The cores inline each other across files and numba freezes their constants, but numba keys a
cached function by its own file only. ``_cache.install`` (run first, on the import of this
subpackage, before any compiled module loads) keys the cache of every function in this folder by
the digest of all of its sources instead, one cache folder per digest (see ``_cache``).
``tests/test_layout.py`` fails if a module outside this folder uses ``cache=True``.
"""

from pathlib import Path

from ._cache import install

CACHE = install(Path(__file__).resolve().parent, "fpb_env")
