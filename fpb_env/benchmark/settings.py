"""The env ids and arguments every evaluation shares (single-env and batched alike).

Units: ``tail_duration`` [s].
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from ..motion.ground_motion import GroundMotion

DEVICE_ENV = "fpb_env/FPBBridge-v0"
FRICTION_ENV = "fpb_env/FPBBridgeFriction-v0"
#: the benchmark ids (``reward="benchmark"``, observed peaks, actuator lag 0.02 s)
DEVICE_ENV_V1 = "fpb_env/FPBBridge-v1"
FRICTION_ENV_V1 = "fpb_env/FPBBridgeFriction-v1"
TAIL_DURATION = 5.0  # [s] free vibration after each record
EVAL_KWARGS: dict[str, Any] = {"tail_duration": TAIL_DURATION, "displacement_capacity": math.inf}
#: the env arguments that fix the time window and the stepping (the references use only these)
TIMING = ("tail_duration", "dt", "control_dt", "method", "displacement_capacity")


def unique(records: Iterable[GroundMotion]) -> list[GroundMotion]:
    """The records with the first of each name kept, in order."""
    seen: dict[str, GroundMotion] = {}
    for gm in records:
        seen.setdefault(gm.name, gm)
    return list(seen.values())


def timing_kwargs(env_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """The :data:`TIMING` entries of ``env_kwargs``."""
    return {k: v for k, v in dict(env_kwargs or {}).items() if k in TIMING}
