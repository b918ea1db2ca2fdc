"""Every numba-compiled (``cache=True``) module of the package, and nothing else.

The cores inline each other across files, but numba keys a cached function by its own file;
``_guard`` (run first, on the import of this subpackage) keeps the on-disk cache consistent with
these sources. ``tests/test_layout.py`` fails if a module outside this folder uses ``cache=True``.
"""

from . import _guard  # noqa: F401  (first: before any compiled module of this folder loads)
