"""Statistics of ``fpb-env compare``: bootstrap intervals that resample *recordings*.

The two horizontal components (a, b) of one FEMA P695 recording share the event, the station
and the site, so they are not independent draws: a bootstrap over records would treat them as
such and give intervals too narrow. :func:`cluster_bootstrap` resamples the recordings
(clusters: ``runs.recording_of``; each paper record is its own) with replacement and takes the
mean over all the records (and seeds) of the recordings drawn; the 95 % interval is the
percentile interval of ``n_boot`` such means. :func:`paired` does the same for the per-record
difference of two controllers on the same records (one draw serves both, so the record-to-record
variation common to both cancels).

Units: the scores' (dimensionless).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

N_BOOT = 2000
LEVEL = 0.95


def cluster_bootstrap(values: Sequence[float], clusters: Sequence[str], n_boot: int = N_BOOT,
                      seed: int = 0, level: float = LEVEL) -> dict[str, float]:  # fmt: skip
    """Mean of ``values`` and its percentile interval, resampling ``clusters`` with replacement.

    Returns ``{"mean", "lo", "hi", "clusters", "n"}`` (NaN for no values).
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"mean": float("nan"), "lo": float("nan"), "hi": float("nan"), "clusters": 0, "n": 0}
    if len(clusters) != v.size:
        raise ValueError(f"clusters must have one entry per value ({v.size}), got {len(clusters)}")
    names, idx = np.unique(np.asarray(clusters, dtype=str), return_inverse=True)
    m = names.size
    sums = np.bincount(idx, weights=v, minlength=m)
    counts = np.bincount(idx, minlength=m).astype(float)
    draw = np.random.default_rng(seed).integers(0, m, size=(int(n_boot), m))
    means = sums[draw].sum(axis=1) / counts[draw].sum(axis=1)
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [a, 1.0 - a])
    return {"mean": float(v.mean()), "lo": float(lo), "hi": float(hi), "clusters": int(m), "n": int(v.size)}


def paired(a: Mapping[tuple, float], b: Mapping[tuple, float], cluster_of: Mapping[tuple, str],
           n_boot: int = N_BOOT, seed: int = 0) -> dict[str, float]:  # fmt: skip
    """``mean(a - b)`` over the keys both have (e.g. (record, seed)), with its cluster
    bootstrap interval; ``cluster_of[key]`` the key's recording."""
    keys = [k for k in a if k in b]
    return cluster_bootstrap([a[k] - b[k] for k in keys], [cluster_of[k] for k in keys], n_boot, seed)


def score_stats(rows: list[dict], best_constant: str, cluster: Mapping[str, str],
                n_boot: int = N_BOOT) -> dict[str, dict]:  # fmt: skip
    """Per controller: the mean score with its interval (``score``) and the paired difference to
    ``best_constant`` with its interval (``diff_best_constant``); RL seed rows are left out
    (their agent's seed-mean rows stand for them)."""
    by: dict[str, dict[tuple, float]] = {}
    for r in rows:
        if r["group"] == "rl-seed":
            continue
        by.setdefault(r["controller"], {})[(r["record"], r["seed"])] = float(r["score"])
    cl = {k: cluster[k[0]] for d in by.values() for k in d}
    base = by.get(best_constant, {})
    out = {}
    for name, d in by.items():
        keys = list(d)
        out[name] = {"score": cluster_bootstrap([d[k] for k in keys], [cl[k] for k in keys], n_boot),
                     "diff_best_constant": paired(d, base, cl, n_boot) if base else None}  # fmt: skip
    return out
