"""The bridge in both horizontal directions: :class:`BiaxialBridgeSpec` and the paper's bridge in 2-D.

Directions: x is longitudinal (along the deck, the 1-D model's direction), y transverse
(horizontal, perpendicular to the deck). Units: SI; second moments [m^4].

A :class:`BiaxialBridgeSpec` is the existing longitudinal :class:`~fpb_env.model.bridge.BridgeSpec`
plus what the transverse direction needs and the longitudinal one does not say: the deck's
second moment about the vertical axis (plan bending), the piers' second moment in the transverse
plane, the transverse abutments (roller, shear key, slip-force device) and how the two friction
directions of each bearing are coupled. :attr:`BiaxialBridgeSpec.transverse` describes the
transverse direction as a ``BridgeSpec`` of its own, which :func:`fpb_env.biaxial.transverse.
assemble_transverse` turns into a ``StructuralModel`` with the 1-D label conventions.

The paper's bridge (Wang, Chung & Liao 1998) gives the longitudinal sections only. The two
transverse second moments are engineering choices, named here:

- :data:`DECK_PLAN_INERTIA` = A b^2 / 12 = 29.75 m^4: a solid rectangle of the paper's area
  A = 3.57 m^2 and an assumed width b = 10 m (:data:`DECK_WIDTH`, a two-lane deck);
- :data:`PIER_INERTIA_TRANSVERSE` = A^4 / (144 I) = 3.04 m^4: the rectangle that has the
  paper's A = 4.09 m^2 and I = 0.64 m^4 (1.37 m along the deck, 2.98 m across it), bent about
  its other axis.

Pier hinges in 2-D (issue 21): a hinged pier has a hinge at its base in **both** planes, each the
1-D :class:`~fpb_env.model.hinge.PierHinge` law (sliders on the base rotation of that plane, the
elastic pier above as the spring in series). The longitudinal hinges are ``longitudinal.
pier_hinges`` (so ``.x`` is the 1-D hinged model bit for bit); the transverse ones are
``pier_hinges_transverse``, by default the same ``PierHinge`` objects (a choice: the section's
transverse capacity is not in the paper; a hinge given by ``yield_drift`` then yields at the same
drift ratio in both planes, so at ``M_y = 3 E I_t (Delta_y / h) / h`` with the transverse inertia).
Their interaction (:data:`HINGE_INTERACTIONS`):

- ``"independent"``: each plane's hinge yields on its own moment, ``|M_x| <= M_y,x`` and
  ``|M_y| <= M_y,y`` (a square yield surface): the uncoupled-springs practice of frame programs
  whose hinges are one uniaxial law per bending axis (e.g. a ``zeroLength`` element with one
  uniaxial material per direction in OpenSees; stated from practice, not a single source);
- ``"circular"``: the moment vector is bounded by a circle, ``sqrt(M_x^2 + M_y^2) <= M_y``, the
  yield surface of a circular column, whose section has the same capacity in every direction
  (Priestley, Seible & Calvi 1996, *Seismic Design and Retrofit of Bridges*, on circular columns
  under biaxial bending; cited from memory). Each slider pair (slider j of both planes) is then one
  2-D friction element, exactly as a bearing's friction (``cone_balance.solve_cone``); the two
  planes' slider capacities must be equal (refused by name otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from ..model import _validate as check
from ..model._validate import show as _show
from ..model.bridge import Abutment, Bearing, BridgeSpec, MemberSection
from ..model.hinge import PierHinge
from ..model.loads import bearing_loads
from ..model.presets import DECK, PIER, paper_bridge

DECK_WIDTH = 10.0  # [m] assumed (the paper gives none): a two-lane deck
DECK_PLAN_INERTIA = DECK.area * DECK_WIDTH**2 / 12.0  # [m^4] 29.75, A b^2 / 12
PIER_INERTIA_TRANSVERSE = PIER.area**4 / (144.0 * PIER.inertia)  # [m^4] 3.04, the rectangle with A and I
COUPLINGS = ("circular", "uncoupled")
HINGE_INTERACTIONS = ("independent", "circular")


@dataclass(frozen=True)
class BiaxialBridgeSpec:
    """A straight bridge in both horizontal directions.

    Parameters
    ----------
    longitudinal : BridgeSpec
        The 1-D spec (spans, deck, piers, bearings, damping, weight ratio, mesh ...): the x
        direction exactly, and everything the y direction shares with it.
    deck_plan_inertia : float
        Second moment of the deck section about the vertical axis (bending in plan) [m^4].
        The paper's bridge: :data:`DECK_PLAN_INERTIA` (an engineering choice, see the module).
    pier_inertia_transverse : float or None
        Second moment of the pier section for bending in the transverse plane [m^4]; None takes
        the longitudinal ``pier.inertia`` (a circular column). The paper's bridge:
        :data:`PIER_INERTIA_TRANSVERSE`.
    left_abutment_transverse, right_abutment_transverse : Abutment
        Transverse support of each deck end, with the 1-D semantics: ``"roller"`` free,
        ``"hinge"`` a shear key (rigid, or gamma x 3 E I_t / h^3 of the adjacent pier with
        ``stiffness_ratio``), ``"device"`` a transverse slip-force device.
    coupling : {"circular", "uncoupled"}
        ``"circular"``: each FPB's friction is a vector with |F| <= mu N (the real bearing);
        ``"uncoupled"``: the bearing as two independent 1-D friction elements (for comparison).
    pier_hinges_transverse : tuple of (PierHinge or None), optional
        The hinge at each pier base in the transverse plane (moments about the longitudinal
        axis); None (default) takes ``longitudinal.pier_hinges`` (a choice, see the module). A
        pier hinged in one plane only is allowed with ``"independent"``.
    hinge_interaction : {"independent", "circular"}
        How a pier's two hinges interact (see the module): independent axes (default) or the
        circular yield surface of a round column. Irrelevant without hinges.

    Raises
    ------
    ValueError
        A non-positive or non-finite inertia, an unknown coupling or hinge interaction, a
        ``"circular"`` interaction whose two planes' hinges differ in capacity or slider count
        (or a pier hinged in one plane only), or a deck with fewer than two transverse supports
        (it would turn freely in plan).
    TypeError
        If ``longitudinal`` is not a BridgeSpec or an abutment not an Abutment.
    """

    longitudinal: BridgeSpec
    deck_plan_inertia: float
    pier_inertia_transverse: float | None = None
    left_abutment_transverse: Abutment = field(default_factory=Abutment)
    right_abutment_transverse: Abutment = field(default_factory=Abutment)
    coupling: str = "circular"
    pier_hinges_transverse: tuple[PierHinge | None, ...] | None = None
    hinge_interaction: str = "independent"

    def __post_init__(self) -> None:
        spec = self.longitudinal
        if not isinstance(spec, BridgeSpec):
            raise TypeError(f"longitudinal must be a BridgeSpec, got {_show(spec)}")
        check.choice("hinge_interaction", self.hinge_interaction, HINGE_INTERACTIONS)
        if self.pier_hinges_transverse is not None:  # validated as a BridgeSpec's pier_hinges
            hinges = spec.with_(pier_hinges=self.pier_hinges_transverse).pier_hinges
            object.__setattr__(self, "pier_hinges_transverse", hinges)
        object.__setattr__(self, "deck_plan_inertia", check.positive("deck_plan_inertia", self.deck_plan_inertia))
        if self.pier_inertia_transverse is not None:
            object.__setattr__(self, "pier_inertia_transverse",
                               check.positive("pier_inertia_transverse", self.pier_inertia_transverse))  # fmt: skip
        for name in ("left_abutment_transverse", "right_abutment_transverse"):
            if not isinstance(getattr(self, name), Abutment):
                raise TypeError(f"{name} must be an Abutment, got {_show(getattr(self, name))}")
        check.choice("coupling", self.coupling, COUPLINGS)
        held = sum(a.kind != "roller" for a in (self.left_abutment_transverse, self.right_abutment_transverse))
        if spec.n_piers + held < 2:
            # a bearing is a point: one support (a pier or a held end) leaves the plan rotation free
            raise ValueError(
                "the deck needs at least two transverse supports (piers, or abutments that are not rollers) "
                f"or it turns freely in plan: got {spec.n_piers} pier(s), left_abutment_transverse = "
                f"{self.left_abutment_transverse.kind!r}, right_abutment_transverse = "
                f"{self.right_abutment_transverse.kind!r}"
            )
        if self.hinge_interaction == "circular":
            self._check_circular()

    @property
    def hinges_transverse(self) -> tuple[PierHinge | None, ...]:
        """The transverse hinge of each pier (None: an elastic fixed base): ``pier_hinges_transverse``,
        or the longitudinal ``pier_hinges`` by default."""
        spec = self.longitudinal
        hinges = spec.pier_hinges if self.pier_hinges_transverse is None else self.pier_hinges_transverse
        return tuple(hinges or (None,) * spec.n_piers)

    def _check_circular(self) -> None:
        """A circular interaction pairs slider j of both planes: the same count and capacities."""
        spec = self.longitudinal
        E = spec.pier.elastic_modulus
        It = spec.pier.inertia if self.pier_inertia_transverse is None else self.pier_inertia_transverse
        for i, (h, hx, hy) in enumerate(zip(spec.pier_heights, spec.pier_hinges or (None,) * spec.n_piers,
                                            self.hinges_transverse, strict=True)):  # fmt: skip
            if hx is None and hy is None:
                continue
            if hx is None or hy is None or hx.n_sliders != hy.n_sliders:
                raise ValueError(f"hinge_interaction='circular' needs pier {i + 1} hinged in both planes with the "
                                 f"same n_sliders, got longitudinal {_show(hx)} and transverse {_show(hy)}")
            mx, my = hx.moment(h, E * spec.pier.inertia), hy.moment(h, E * It)
            if not math.isclose(mx, my, rel_tol=1e-12):
                raise ValueError(f"hinge_interaction='circular' needs equal yield moments in both planes (a round "
                                 f"column): pier {i + 1} has M_y = {mx:.6g} N m longitudinal and {my:.6g} N m "
                                 "transverse (a yield_drift hinge on unequal inertias differs: give yield_moment, "
                                 "or use hinge_interaction='independent')")  # fmt: skip

    @property
    def n_piers(self) -> int:
        """Number of piers."""
        return self.longitudinal.n_piers

    @property
    def transverse(self) -> BridgeSpec:
        """The transverse direction as a BridgeSpec.

        The longitudinal spec with ``deck.inertia`` the plan inertia, ``pier.inertia`` the
        transverse one, the transverse abutments and :attr:`hinges_transverse`. The bearings carry the
        longitudinal spec's normal loads W_i explicitly (``vertical_load = W_i`` and
        ``scale_bearing_loads = False``, so that :func:`~fpb_env.model.loads.bearing_loads` gives
        the same W_i, bit for bit, in both directions: the static deck reactions would otherwise be
        solved again with the plan inertia).
        """
        spec = self.longitudinal
        W = bearing_loads(spec)
        deck = MemberSection(spec.deck.area, self.deck_plan_inertia, spec.deck.elastic_modulus, spec.deck.density)
        inertia = spec.pier.inertia if self.pier_inertia_transverse is None else self.pier_inertia_transverse
        pier = MemberSection(spec.pier.area, inertia, spec.pier.elastic_modulus, spec.pier.density)
        bearings = tuple(Bearing(b.kind, b.radius, b.friction, float(w)) for b, w in zip(spec.bearings, W, strict=True))
        return spec.with_(deck=deck, pier=pier, bearings=bearings, scale_bearing_loads=False,
                          left_abutment=self.left_abutment_transverse, right_abutment=self.right_abutment_transverse,
                          pier_hinges=self.hinges_transverse if any(self.hinges_transverse) else None,
                          name=f"{spec.name}-transverse" if spec.name else "transverse")  # fmt: skip

    def with_(self, **changes: Any) -> BiaxialBridgeSpec:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


_BIAXIAL_OVERRIDES = ("deck_plan_inertia", "pier_inertia_transverse", "coupling", "left_abutment_transverse",
                      "right_abutment_transverse", "pier_hinges_transverse", "hinge_interaction")  # fmt: skip


def biaxial_paper_bridge(configuration: str = "isolated", **overrides: Any) -> BiaxialBridgeSpec:
    """The paper's three-span bridge in both horizontal directions.

    Parameters
    ----------
    configuration : {"conventional", "isolated", "hinged", "device"}
        As :func:`~fpb_env.model.presets.paper_bridge`. The transverse abutments follow the
        longitudinal ones: roller -> roller, hinge -> hinge (a shear key, rigid or with the same
        gamma), device -> device (the same slip force and node mass).
    **overrides
        ``deck_plan_inertia`` [m^4] (default :data:`DECK_PLAN_INERTIA`),
        ``pier_inertia_transverse`` [m^4] or None (default :data:`PIER_INERTIA_TRANSVERSE`),
        ``coupling`` ("circular" or "uncoupled"), ``left_abutment_transverse``,
        ``right_abutment_transverse`` (Abutment objects, replacing the followed ones),
        ``pier_hinges_transverse``, ``hinge_interaction``; every other key goes to
        :func:`~fpb_env.model.presets.paper_bridge` (e.g. ``pier_hinge``: then the hinge of both
        planes, unless ``pier_hinges_transverse`` says otherwise).

    Returns
    -------
    BiaxialBridgeSpec
    """
    own = {k: overrides.pop(k) for k in _BIAXIAL_OVERRIDES if k in overrides}
    spec = paper_bridge(configuration, **overrides)
    own.setdefault("deck_plan_inertia", DECK_PLAN_INERTIA)
    own.setdefault("pier_inertia_transverse", PIER_INERTIA_TRANSVERSE)
    own.setdefault("left_abutment_transverse", spec.left_abutment)
    own.setdefault("right_abutment_transverse", spec.right_abutment)
    return BiaxialBridgeSpec(spec, **own)
