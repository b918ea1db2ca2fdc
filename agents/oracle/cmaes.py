"""A compact CMA-ES (Hansen's (mu/mu_w, lambda) rank-one and rank-mu updates) with ``ask``/``tell``.

The ask-and-tell form lets many independent searches (one per record) share one batched
evaluation of their populations (:mod:`agents.oracle.search`). Minimises.

References
----------
Hansen, N. (2016). The CMA evolution strategy: a tutorial. arXiv:1604.00772 (``purecma``).
"""

from __future__ import annotations

import math

import numpy as np


class CMAES:
    """One CMA-ES run in ``len(x0)`` dimensions.

    Parameters
    ----------
    x0 : array_like
        The initial mean.
    sigma0 : float
        The initial step size (> 0).
    rng : numpy.random.Generator
        The source of the samples.
    popsize : int, optional
        lambda (default ``4 + floor(3 ln N)``).
    """

    def __init__(self, x0, sigma0: float, rng: np.random.Generator, popsize: int | None = None) -> None:
        self.mean = np.asarray(x0, dtype=float).copy()
        N = self.N = self.mean.size
        if N < 1 or not float(sigma0) > 0.0:
            raise ValueError(f"need a non-empty x0 and sigma0 > 0, got {x0!r}, {sigma0!r}")
        self.sigma = float(sigma0)
        self.rng = rng
        lam = self.lam = int(popsize or 4 + int(3 * math.log(N)))
        mu = self.mu = lam // 2
        w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        self.w = w / w.sum()
        self.mueff = 1.0 / float(np.sum(self.w**2))
        me = self.mueff
        self.cc = (4 + me / N) / (N + 4 + 2 * me / N)
        self.cs = (me + 2) / (N + me + 5)
        self.c1 = 2 / ((N + 1.3) ** 2 + me)
        self.cmu = min(1 - self.c1, 2 * (me - 2 + 1 / me) / ((N + 2) ** 2 + me))
        self.damps = 1 + 2 * max(0.0, math.sqrt((me - 1) / (N + 1)) - 1) + self.cs
        self.chiN = math.sqrt(N) * (1 - 1 / (4 * N) + 1 / (21 * N**2))
        self.pc = np.zeros(N)
        self.ps = np.zeros(N)
        self.C = np.eye(N)
        self.B = np.eye(N)
        self.D = np.ones(N)
        self.evaluations = 0
        self._since_eig = 0

    def ask(self) -> np.ndarray:
        """``lambda`` candidates ``(lambda, N)``."""
        z = self.rng.standard_normal((self.lam, self.N))
        return self.mean + self.sigma * (z * self.D) @ self.B.T

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Update from the candidates ``X`` (as asked) and their values ``f`` (lower is better)."""
        X = np.asarray(X, dtype=float)
        f = np.asarray(f, dtype=float)
        N, mu = self.N, self.mu
        self.evaluations += len(f)
        idx = np.argsort(f, kind="stable")[:mu]
        old = self.mean
        self.mean = self.w @ X[idx]
        y = (self.mean - old) / self.sigma
        inv_sqrt = self.B @ np.diag(1.0 / self.D) @ self.B.T
        self.ps = (1 - self.cs) * self.ps + math.sqrt(self.cs * (2 - self.cs) * self.mueff) * (inv_sqrt @ y)
        gen = self.evaluations / self.lam
        hsig = float(np.linalg.norm(self.ps) / math.sqrt(1 - (1 - self.cs) ** (2 * gen)) / self.chiN
                     < 1.4 + 2 / (N + 1))  # fmt: skip
        self.pc = (1 - self.cc) * self.pc + hsig * math.sqrt(self.cc * (2 - self.cc) * self.mueff) * y
        art = (X[idx] - old) / self.sigma
        self.C = ((1 - self.c1 - self.cmu) * self.C
                  + self.c1 * (np.outer(self.pc, self.pc) + (1 - hsig) * self.cc * (2 - self.cc) * self.C)
                  + self.cmu * (art.T * self.w) @ art)  # fmt: skip
        self.sigma *= math.exp((self.cs / self.damps) * (np.linalg.norm(self.ps) / self.chiN - 1))
        self._since_eig += 1
        if self._since_eig >= max(1, int(1 / (10 * N * (self.c1 + self.cmu)))):
            self._since_eig = 0
            self.C = np.triu(self.C) + np.triu(self.C, 1).T
            d2, self.B = np.linalg.eigh(self.C)
            self.D = np.sqrt(np.maximum(d2, 1e-300))
