"""Both horizontal directions: the bidirectional bridge with coupled (circular) bearing friction.

Directions: x longitudinal (along the deck, the 1-D model's direction), y transverse. The two
directions' linear structures are uncoupled; a friction pendulum bearing couples them through
its friction, a vector bounded by a circle, ``|F| <= mu N`` (:mod:`fpb_env._compiled.cone_balance`).
Units: SI.
"""

from .stepper import BatchStepper2D, Stepper2D, as_biaxial_model

__all__ = ["BatchStepper2D", "Stepper2D", "as_biaxial_model"]
