"""A causal adaptive law: the device level rises with the intensity measured so far.

The best constant level of a record grows with its intensity (on the 59 test records the
per-record optimum rises with the PGA, log-log correlation 0.62; ``conventions.md`` 9.1). A
causal law cannot know a record's PGA in advance, but it can ratchet the level up with the
running peak ground acceleration it has seen:

    s = clip(level_ref * (a_max / pga_ref)^exponent, 0, level_max)

with ``a_max`` the running maximum of ``|ag|`` [g] since the episode started (the
``ground_acc`` observation entry, kept per row). ``a_max`` never decreases, so neither does
``s``: a ratchet. ``exponent = 0`` is the constant ``level_ref``; the parameters are tuned on the
training suite only (``fpb-env compare``).

Levels [-]; accelerations [g].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fpb_env.model import _validate as check
from fpb_env.units import STANDARD_GRAVITY

from .base import Controller


class IntensityRatchet(Controller):
    """Device level ``level_ref (a_max / pga_ref)^exponent``, ``a_max`` the running peak |ag|.

    Parameters
    ----------
    env : gymnasium.Env, optional
        An env with an abutment device and the ``ground_acc`` observation entry.
    level_ref : float
        Level [-] at ``a_max = pga_ref``, in [0, 1].
    exponent : float
        Power of the intensity (>= 0) [-].
    pga_ref : float
        Reference intensity [g] (> 0).
    level_max : float
        Highest level [-], in [0, 1].
    """

    drives = ("device",)
    requires = ("ground_acc",)
    state_fields = {"a_max": 0.0}

    def __init__(self, env: Any = None, level_ref: float = 0.1, exponent: float = 0.5, pga_ref: float = 0.3,
                 level_max: float = 1.0, **layout: Any) -> None:  # fmt: skip
        # a bool or a string is refused by name (True is not a level)
        self.params = {"level_ref": check.number("level_ref", level_ref, low=0.0, high=1.0),
                       "exponent": check.number("exponent", exponent, low=0.0),
                       "pga_ref": check.positive("pga_ref", pga_ref),
                       "level_max": check.number("level_max", level_max, low=0.0, high=1.0)}  # fmt: skip
        super().__init__(env, **layout)

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        p = self.params
        a = self._state["a_max"]
        np.maximum(a, np.abs(self.value(obs, "ground_acc")) / STANDARD_GRAVITY, out=a)
        if p["exponent"] == 0.0:
            s = np.full(a.shape, p["level_ref"])
        else:
            s = p["level_ref"] * (a / p["pga_ref"]) ** p["exponent"]
        return {"device": np.minimum(s, p["level_max"])}
