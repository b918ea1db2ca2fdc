"""The ground-motion source of the bridge envs (the ``ground_motions`` argument), resolved once.

A source is one of

* ``"synthetic"``: the stochastic generator (resolved to ``None``);
* ``"fema-farfield"`` / ``"fema-nearfield"``: a FEMA P695 set (``suites.load_fema_p695``);
* ``"farfield-train"`` / ``"farfield-val"``: a side of the project's far-field split
  (``suites.farfield_split``, also ``agents.rl.farfield_split``);
* a folder or a record file, a ``GroundMotion``, a list of them or a ``GroundMotionSuite``;
* a **mix** ``{"mix": [source, ...], "p": [p_1, ...]}`` of any of the above: each episode
  draws its source with probability ``p_i`` (one ``rng.random()`` draw of the env's
  ``np_random``), then its record from that source as a lone source would (a synthetic
  record, or a uniformly drawn record of the suite). ``p`` are probabilities that sum to 1;
  without ``p`` the sources are equally likely. Mixes do not nest. Under a mix the reset info's
  ``record_seed`` is -1 (not None) for a record of a suite, so that it batches in vector envs.

Every check runs at construction; errors name the key (``ground_motions['p']``,
``ground_motions['mix'][1]``) and the value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model._validate import show as _show
from ..motion.ground_motion import GroundMotion

_FEMA = {"fema-farfield": "farfield", "fema-nearfield": "nearfield"}
MIX_KEYS = ("mix", "p")
P_TOLERANCE = 1e-6  # [-] allowed |sum(p) - 1|


def build_suite(source: Any, name: str = "ground_motions"):
    """The ground-motion suite of one source (None for the synthetic generator).

    Parameters
    ----------
    source : str, Path, GroundMotion, list of GroundMotion or GroundMotionSuite
        A source other than a mix (see the module doc).
    name : str
        How errors call the argument (``"ground_motions"`` or a mix entry).
    """
    from ..motion.suites import FARFIELD_SPLITS, GroundMotionSuite, farfield_split, load_fema_p695, load_folder

    if isinstance(source, str) and source == "synthetic":
        return None
    if isinstance(source, str) and source in _FEMA:
        return load_fema_p695(_FEMA[source])
    if isinstance(source, str) and source in FARFIELD_SPLITS:
        return farfield_split()[FARFIELD_SPLITS[source]]
    if isinstance(source, GroundMotionSuite):
        return source
    if isinstance(source, GroundMotion):
        return GroundMotionSuite((source,), source.name)
    if isinstance(source, (str, Path)):
        path = Path(source)
        if path.is_dir():
            return load_folder(path)
        if path.is_file():
            from ..motion.records import load_record

            return GroundMotionSuite((load_record(path),), path.stem)
        raise ValueError(
            f"{name}={source!r} is neither 'synthetic', one of {sorted(_FEMA) + sorted(FARFIELD_SPLITS)}, "
            "a mix {'mix': [...], 'p': [...]}, nor an existing path"
        )
    if isinstance(source, (list, tuple)):
        for i, gm in enumerate(source):
            if not isinstance(gm, GroundMotion):
                raise TypeError(f"{name}[{i}] must be a GroundMotion, got {_show(gm)}")
        return GroundMotionSuite(tuple(source), "custom")
    raise TypeError(
        f"{name} must be a str, a path, a GroundMotion, a list of them, a GroundMotionSuite or a "
        f"mix dict, got {source!r}"
    )


@dataclass(frozen=True, eq=False)
class MotionMix:
    """Sources drawn per episode with probabilities ``p`` (see the module doc).

    Attributes
    ----------
    sources : tuple
        The resolved sources: a ``GroundMotionSuite``, or None for the synthetic generator.
    p : tuple of float
        Their probabilities [-] (sum 1).
    labels : tuple of str
        A label per source (the name given, or the suite's name).
    """

    sources: tuple[Any, ...]
    p: tuple[float, ...]
    labels: tuple[str, ...]

    def choose(self, rng: np.random.Generator) -> int:
        """The index of the episode's source: one ``rng.random()`` draw."""
        u = rng.random()
        acc = 0.0
        for i, p in enumerate(self.p):
            acc += p
            if u < acc:
                return i
        # u within rounding of 1 (sum(p) slightly below 1): the last source that can be drawn
        return max(i for i, p in enumerate(self.p) if p > 0.0)

    @property
    def names(self) -> tuple[str, ...]:
        """The record names of the suites, in source order (each name once)."""
        out: dict[str, None] = {}
        for s in self.sources:
            if s is not None:
                out.update(dict.fromkeys(s.names))
        return tuple(out)

    def __getitem__(self, name: str) -> GroundMotion:
        """The record ``name`` from the first suite that holds it."""
        for s in self.sources:
            if s is not None and name in s.names:
                return s[name]
        raise KeyError(f"no record {name!r} in the mix {list(self.labels)}")


def build_source(ground_motions: Any):
    """``ground_motions`` resolved: a ``GroundMotionSuite``, None (synthetic) or a
    :class:`MotionMix`; bad values raise ``ValueError`` or ``TypeError`` naming the key."""
    if not isinstance(ground_motions, Mapping):
        return build_suite(ground_motions)
    unknown = sorted(set(ground_motions) - set(MIX_KEYS), key=str)
    if unknown:
        raise ValueError(
            f"ground_motions has unknown key(s) {unknown}; a mix is "
            "{'mix': [source, ...], 'p': [p_1, ...]}"
        )
    if "mix" not in ground_motions:
        raise ValueError("ground_motions['mix'] is missing: a mix is {'mix': [source, ...], 'p': [...]}")
    mix = ground_motions["mix"]
    if not isinstance(mix, (list, tuple)) or not mix:
        raise ValueError(f"ground_motions['mix'] must be a non-empty list of sources, got {_show(mix)}")
    sources, labels = [], []
    for i, src in enumerate(mix):
        where = f"ground_motions['mix'][{i}]"
        if isinstance(src, Mapping):
            raise ValueError(f"{where} is a mix: mixes do not nest, list their sources instead")
        try:
            suite = build_suite(src, where)
        except (ValueError, TypeError, FileNotFoundError) as exc:
            msg = str(exc)
            raise type(exc)(msg if where in msg else f"{where}: {msg}") from exc
        sources.append(suite)
        labels.append(src if isinstance(src, str) else str(src) if isinstance(src, Path)
                      else suite.name)  # fmt: skip
    return MotionMix(tuple(sources), _probabilities(ground_motions.get("p"), len(mix)), tuple(labels))


def _probabilities(p: Any, n: int) -> tuple[float, ...]:
    """The checked ``ground_motions['p']`` of ``n`` sources (None: equally likely)."""
    if p is None:
        return (1.0 / n,) * n
    bad = f"ground_motions['p'] must be a list of {n} probabilities (one per source, >= 0, sum 1), got {_show(p)}"
    if isinstance(p, (str, bytes, Mapping)) or not hasattr(p, "__len__") or len(p) != n:
        raise ValueError(bad)
    try:
        vals = tuple(float(x) for x in p)
    except (TypeError, ValueError):
        raise ValueError(bad) from None
    if any(isinstance(x, bool) or not math.isfinite(v) or v < 0.0 for x, v in zip(p, vals, strict=True)):
        raise ValueError(bad)
    if abs(math.fsum(vals) - 1.0) > P_TOLERANCE:
        raise ValueError(f"ground_motions['p'] must sum to 1, got {_show(p)} (sum {math.fsum(vals):.12g})")
    return vals
