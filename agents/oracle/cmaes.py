"""CMA-ES with ``ask``/``tell``: pycma's ``CMAEvolutionStrategy`` (the ``cma`` package) behind
the small interface the clairvoyant search uses (:class:`CMAES`).

The ask-and-tell form lets many independent searches (one per record) share one batched
evaluation of their populations (:mod:`agents.oracle.search`). Minimises. Each run draws its
samples from its own ``numpy.random.Generator`` (pycma's ``randn`` option), never from numpy's
global state, so that a record's search does not depend on the other records searched beside it.

pycma replaced a hand-written CMA-ES (Hansen 2016's updates). ``scripts/compare_cmaes.py``
measures both on the clairvoyant search (same records, budgets and search seeds): at the full
budget (1000 evaluations per record) pycma's mean score was lower on ``fpb-env compare``'s
synthetic motions (0.3534 against 0.3551) and equal on the paper's three records (0.3120); at
the quick budget (100) equal on the synthetic motions and 0.0006 higher on the paper's records.
Its ask/tell costs about 0.07 s per 1000 evaluations (the hand-written one 0.015 s), nothing
beside the simulations; ``import cma`` takes about 1-2 s (it loads scipy.stats and matplotlib),
once, when the first search starts.

References
----------
Hansen, N. (2016). The CMA evolution strategy: a tutorial. arXiv:1604.00772.
Hansen, N., Akimoto, Y. and Baudis, P. (2019). CMA-ES/pycma on GitHub. Zenodo,
doi:10.5281/zenodo.2559634.
"""

from __future__ import annotations

import math

import numpy as np

CMA_HINT = "pip install -e '.[plot]' (or pip install cma)"


class CMAES:
    """One CMA-ES run in ``len(x0)`` dimensions (pycma's defaults otherwise).

    Parameters
    ----------
    x0 : array_like
        The initial mean.
    sigma0 : float
        The initial step size (> 0).
    rng : numpy.random.Generator
        The source of the samples.
    popsize : int, optional
        lambda (default ``4 + floor(3 ln N)``, pycma's).

    Attributes
    ----------
    lam, N : int
        The population size and the dimension.
    """

    def __init__(self, x0, sigma0: float, rng: np.random.Generator, popsize: int | None = None) -> None:
        mean = np.asarray(x0, dtype=float).ravel()
        if mean.size < 1 or not np.all(np.isfinite(mean)) or not float(sigma0) > 0.0:
            raise ValueError(f"need a non-empty finite x0 and sigma0 > 0, got {x0!r}, {sigma0!r}")
        try:
            import cma
        except ImportError as exc:  # a clear error, not a deep traceback inside the search
            raise ImportError(f"the clairvoyant search needs pycma: {CMA_HINT}") from exc
        self.N = int(mean.size)
        self.lam = int(popsize or 4 + int(3 * math.log(self.N)))
        opts = {"popsize": self.lam, "randn": lambda *shape: rng.standard_normal(shape),
                "seed": float("nan"),  # pycma seeds numpy's global state unless seed is NaN
                "verbose": -9, "verb_log": 0, "verb_disp": 0}  # fmt: skip
        self._es = cma.CMAEvolutionStrategy(mean, float(sigma0), opts)

    @property
    def mean(self) -> np.ndarray:
        """The current mean ``(N,)``."""
        return np.asarray(self._es.mean, dtype=float)

    @property
    def sigma(self) -> float:
        """The current step size."""
        return float(self._es.sigma)

    @property
    def D(self) -> np.ndarray:
        """The axis lengths of the sampling ellipsoid in units of ``sigma``: the square roots of
        the eigenvalues of C, times pycma's per-coordinate scaling ``sigma_vec``."""
        return np.asarray(self._es.sm.D, dtype=float) * float(np.max(self._es.sigma_vec.scaling))

    @property
    def evaluations(self) -> int:
        """Candidates told so far."""
        return int(self._es.countevals)

    def ask(self) -> np.ndarray:
        """``lambda`` candidates ``(lambda, N)``."""
        return np.array(self._es.ask(), dtype=float)

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Update from the candidates ``X`` (as asked) and their values ``f`` (lower is better)."""
        X = np.asarray(X, dtype=float)
        f = np.asarray(f, dtype=float)
        if X.shape != (self.lam, self.N) or f.shape != (self.lam,) or not np.all(np.isfinite(f)):
            raise ValueError(f"tell needs the {self.lam} candidates as asked and {self.lam} finite values, "
                             f"got X of shape {X.shape} and f of shape {f.shape}")  # fmt: skip
        self._es.tell(list(X), f.tolist())
