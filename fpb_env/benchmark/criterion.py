"""The benchmark's criterion, defined once: the score of an evaluation and the v1 reward.

**Mean criterion** (the single number the tuning minimises and the comparison ranks by), per
record, then averaged over records:

    score = (J1 / J1_iso + J3 / J3_iso + J9 / J9_hinged) / 3

the peak pier shear and the peak deck displacement relative to the isolated bridge, and the peak
abutment force relative to the hinged bridge (device level 1) on the same record (:data:`TERMS`).
The isolated bridge scores 2/3 (1, 1, 0); the hinged bridge about (0.2 + 0.01 + 1) / 3. Lower is
better.

Zero references (:func:`inverse`): a zero isolated peak gives a zero term, and so does a zero
device force in the episode. A zero hinged force on a record whose device carries force makes
the force term infinite (:func:`record_score`); the v1 reward, which must know its weights at
reset, refuses that record instead (:func:`reward_inverses`).

The v1 reward (``reward="benchmark"``, ``fpb_env.envs._benchmark``) telescopes to ``-score``:
its step terms are the increments of the running peaks times :func:`reward_inverses`, over
:data:`N_TERMS` (``_compiled.env_kernels._reward_terms``, in the term order ``TERM_SHEAR``,
``TERM_DISP``, ``TERM_FORCE`` of :data:`TERMS`); ``tests/test_benchmark_reward.py`` checks
the identity.

Units: the ratios are [-]; peaks in SI (N, m).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["N_TERMS", "TERMS", "inverse", "record_score", "reward_inverses"]

#: the criterion's terms ``(raw criterion, reference bridge)``, in the v1 reward's term order
#: (``_compiled.layout.TERM_SHEAR``, ``TERM_DISP``, ``TERM_FORCE`` are 0, 1, 2)
TERMS: tuple[tuple[str, str], ...] = (("J1", "isolated"), ("J3", "isolated"), ("J9", "hinged"))
N_TERMS = len(TERMS)  # the criterion is the mean of its terms


def inverse(reference: float) -> float:
    """``1 / reference``, or 0 for a zero reference (the term is then absent)."""
    return 1.0 / reference if reference > 0.0 else 0.0


def record_score(row: Mapping[str, float], ref: Mapping[str, Mapping[str, float]]) -> float:
    """The per-record mean criterion of the raw criteria ``row`` (``J1``, ``J3``, ``J9``, as
    :func:`fpb_env.analysis.metrics.response_measures`) against the record's references
    ``ref`` (``{"isolated": raw, "hinged": raw}``; the hinged one is read only where the
    episode's ``J9`` is positive)."""
    total = 0.0
    for name, bridge in TERMS:
        value = row[name]
        if bridge == "hinged":  # a zero device force needs no hinged reference
            if value > 0.0:
                r = ref[bridge][name]
                total += value / r if r > 0 else math.inf
        else:
            r = ref[bridge][name]
            total += value / r if r > 0 else 0.0
    return total / N_TERMS


def reward_inverses(isolated: Sequence[float], hinged: Sequence[float], *, device_can_carry: bool,
                    name: str = "") -> np.ndarray:  # fmt: skip
    """The v1 reward's weights ``[1 / VP_iso, 1 / DB_iso, 1 / F_hinged]`` (term order) of one
    episode, from the reference peaks ``(VP, DB, F)`` [N, m, N] of the isolated and the hinged
    bridge (0 for a zero reference, as :func:`inverse`).

    Raises ``ValueError`` for a zero hinged force on a record that moves the bridge when the
    device can carry force (``device_can_carry``): the force term would be infinite as soon
    as the device carries any force (``name``: the record, for the message).
    """
    vp, db = float(isolated[0]), float(isolated[1])
    fh = float(hinged[2])
    if device_can_carry and fh == 0.0 and (vp > 0 or db > 0):
        raise ValueError(
            f"the hinged reference's peak device force F_hinged is 0 on record {name!r} while the "
            "bridge moves: the benchmark reward's force term would be infinite"
        )
    weights = {"J1": inverse(vp), "J3": inverse(db), "J9": inverse(fh)}
    return np.array([weights[t] for t, _ in TERMS])
