"""Both horizontal directions: the bidirectional bridge with coupled (circular) bearing friction.

Directions: x longitudinal (along the deck, the 1-D model's direction), y transverse. The two
directions' linear structures are uncoupled; a friction pendulum bearing couples them through
its friction, a vector bounded by a circle, ``|F| <= mu N`` (:mod:`fpb_env._compiled.cone_balance`).
Data flow as in 1-D: :class:`BiaxialBridgeSpec` -> :func:`assemble_biaxial` (:class:`BiaxialModel`)
-> :class:`Stepper2D` / :class:`BatchStepper2D` -> :func:`simulate_2d` (:class:`BiaxialResult`).
Units: SI.
"""

from .model import BiaxialModel, assemble_biaxial
from .results import BiaxialResult
from .simulate import simulate_2d
from .spec import BiaxialBridgeSpec, biaxial_paper_bridge
from .stepper import BatchStepper2D, Stepper2D, as_biaxial_model

__all__ = ["BatchStepper2D", "BiaxialBridgeSpec", "BiaxialModel", "BiaxialResult", "Stepper2D", "as_biaxial_model",
           "assemble_biaxial", "biaxial_paper_bridge", "simulate_2d"]  # fmt: skip
