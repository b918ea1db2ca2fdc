"""The assembled bridge in both horizontal directions: :class:`BiaxialModel` and :func:`assemble_biaxial`.

The linear structure is uncoupled between the two directions: ``.x`` is the 1-D longitudinal
model (:func:`fpb_env.model.assembly.assemble` of the longitudinal spec, bit-identical), ``.y``
the transverse one (:func:`fpb_env.biaxial.transverse.assemble_transverse`). Only the bearings'
friction couples them: bearing i is friction element ``pairs[i][0]`` of ``.x`` and
``pairs[i][1]`` of ``.y``, one 2-D element whose force is bounded by the circle |F| <= mu N when
``coupling == "circular"``. Abutment devices are not paired: a transverse slip-force device is a
device of its own.

Friction ordering of the 2-D stepper: the x elements first, then the y elements (column
``x.n_friction + iy`` for y element ``iy``); :attr:`BiaxialModel.labels` names them in that order.
Pier hinges (:mod:`fpb_env.biaxial.spec`) are sliders of kind ``"hinge"`` in each direction's
model; with the circular interaction each slider pair is one 2-D element (:attr:`BiaxialModel.
hinge_pairs`), as a bearing is.
Units: SI, as the 1-D model.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model.assembly import assemble
from ..model.structural import FrictionElement, StructuralModel
from .spec import BiaxialBridgeSpec
from .transverse import assemble_transverse


@dataclass(frozen=True)
class BiaxialModel:
    """The two directions' linear models and the bearings that couple them.

    Attributes
    ----------
    spec : BiaxialBridgeSpec
        What was assembled.
    x, y : StructuralModel
        The longitudinal and the transverse model (the 1-D class, the 1-D label conventions).
    pairs : tuple of (int, int)
        ``(ix, iy)`` per FPB, in pier order: its friction index in ``x.friction`` and in
        ``y.friction``. Listed whatever the coupling (the resultants are per bearing);
        :attr:`coupled_pairs` is what the circle couples.
    coupling : {"circular", "uncoupled"}
        The spec's coupling.
    hinge_pairs : tuple of (int, int)
        ``(ix, iy)`` per pier-hinge slider pair whose moment vector is bounded by one circle (the
        spec's ``hinge_interaction="circular"``): slider j of pier i in ``x.friction`` and in
        ``y.friction``; ``()`` for independent axes (each slider its own 1-D element) or no hinges.
    """

    spec: BiaxialBridgeSpec
    x: StructuralModel
    y: StructuralModel
    pairs: tuple[tuple[int, int], ...]
    coupling: str
    hinge_pairs: tuple[tuple[int, int], ...] = ()

    @property
    def coupled_pairs(self) -> tuple[tuple[int, int], ...]:
        """The pairs bounded by one circle: :attr:`pairs` if ``coupling == "circular"``, else ``()``."""
        return self.pairs if self.coupling == "circular" else ()

    @property
    def n_friction(self) -> int:
        """Number of friction elements of both directions, ``x.n_friction + y.n_friction``."""
        return self.x.n_friction + self.y.n_friction

    @property
    def n_dof(self) -> int:
        """Number of DOFs of both directions, ``x.n_dof + y.n_dof``."""
        return self.x.n_dof + self.y.n_dof

    @property
    def n_bearings(self) -> int:
        """Number of FPBs (of 2-D friction elements)."""
        return len(self.pairs)

    @property
    def friction(self) -> tuple[FrictionElement, ...]:
        """The friction elements, x first then y (the 2-D stepper's column order)."""
        return self.x.friction + self.y.friction

    @property
    def labels(self) -> tuple[str, ...]:
        """Labels of the friction elements in the stepper's order, suffixed ``".x"`` or ``".y"``
        (``"bearing1.x"``, ..., ``"bearing1.y"``, ...)."""
        return tuple(f"{e.label}.x" for e in self.x.friction) + tuple(f"{e.label}.y" for e in self.y.friction)


def assemble_biaxial(spec: BiaxialBridgeSpec) -> BiaxialModel:
    """Assemble both directions of ``spec``.

    Parameters
    ----------
    spec : BiaxialBridgeSpec
        The bridge.

    Returns
    -------
    BiaxialModel
        ``.x = assemble(spec.longitudinal)`` (the 1-D model, bit for bit),
        ``.y = assemble_transverse(spec.transverse)`` and the bearings' index pairs.

    Raises
    ------
    TypeError
        If ``spec`` is not a BiaxialBridgeSpec.
    """
    if not isinstance(spec, BiaxialBridgeSpec):
        raise TypeError(f"spec must be a BiaxialBridgeSpec, got {type(spec).__name__}")
    x = assemble(spec.longitudinal)
    y = assemble_transverse(spec.transverse)
    pairs = tuple((ix, iy) for ix, iy in zip(x.bearing_of_pier, y.bearing_of_pier, strict=True) if ix is not None)
    # the same bearings in the same order: each pair is one bearing seen from both directions
    assert all(iy is not None for ix, iy in zip(x.bearing_of_pier, y.bearing_of_pier, strict=True) if ix is not None)
    hinge_pairs = ()
    if spec.hinge_interaction == "circular":  # slider j of both planes (the spec checked count and capacities)
        hinge_pairs = tuple(p for sx, sy in zip(x.hinge_sliders, y.hinge_sliders, strict=True)
                            for p in zip(sx, sy, strict=True))  # fmt: skip
    return BiaxialModel(spec, x, y, pairs, spec.coupling, hinge_pairs)
