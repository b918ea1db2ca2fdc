"""The transverse direction of a bridge as a :class:`~fpb_env.model.structural.StructuralModel`.

:func:`assemble_transverse` builds the transverse (y) model with the pipeline of the 1-D
:func:`~fpb_env.model.assembly.assemble` (``global_matrices``, ``ground_load``, ``excited_dofs``,
``condense``, ``output_maps``, ``damping_matrix``, ``check_matrices``) from a transverse
:class:`~fpb_env.model.mesh.Mesh`. Units: SI, as the 1-D model.

The mesh (the model of the contract, issue 21):

- the deck in plan bending: beam elements of E I_plan along the deck, laid at angle pi/2 in the
  frame routines (:mod:`fpb_env.model.elements`), so that each deck node's ``"ux"`` is the deck's
  transverse translation, ``"rz"`` its plan rotation and ``"uy"`` its axial DOF, which is exactly
  decoupled from the other two and dropped by ``excited_dofs``. Every 1-D label convention then
  holds: ``"deck[k].ux"`` is the transverse translation of deck node k, ``influence`` is 1 on it;
- the piers exactly as in the 1-D mesh (:func:`fpb_env.model.mesh._piers`, the same routine),
  their ``"ux"`` now the transverse deflection of the cantilever bending in the transverse plane
  (``pier.inertia`` of the transverse spec, the mass in the bending block, as the 1-D pier);
- each FPB: the pendulum spring W/R and a friction element between the deck node and the pier
  top, with the same W_i and friction law as the longitudinal bearing (the transverse spec carries
  them, see :attr:`~fpb_env.biaxial.spec.BiaxialBridgeSpec.transverse`); a ``"pinned"`` bearing
  shares the DOF;
- the abutments exactly as in the 1-D mesh (:func:`fpb_env.model.mesh._abutments`): a roller is
  free, a hinge is a shear key (rigid, or gamma x 3 E I_t / h^3 of the adjacent pier), a device a
  friction element of capacity ``device_capacity``. The deck's plan rotation is free at the ends
  (a shear key at the centreline holds the translation only).

- the pier hinges (the spec's ``pier_hinges``: :attr:`~fpb_env.biaxial.spec.BiaxialBridgeSpec.
  hinges_transverse`) exactly as in the 1-D mesh (:func:`fpb_env.model.mesh._hinges`): the base
  rotation ``"pier{i}[0].rz"`` (here the rotation about the longitudinal axis) freed, a slider of
  kind ``"hinge"`` on it with the transverse capacity, the bilinear spring and the Iwan DOFs; the
  sliders come after every other friction element, as in 1-D.

No deck torsion: one bearing per pier under the deck's centreline and the deck's mass taken at
bearing level, so a horizontal ground motion applies no torque about the deck's axis (an
engineering simplification: the mass centre above the bearings would add a small roll coupling).
Damping: the spec's model on this direction's own M and K.

Output labels are the 1-D ones (``"DP1"``, ``"DB1"``, ``"VP1"``, ``"MP1"``, ``"deck_end_left"``,
``"AR_left"``, ...), read in the transverse direction: ``VP1`` is the pier base's transverse shear
[N], ``MP1`` its moment about the longitudinal axis [N m].
"""

from __future__ import annotations

import numpy as np

from .._threads import single_blas
from ..model.assembly import model_from_mesh
from ..model.bridge import BridgeSpec
from ..model.elements import frame_mass, frame_stiffness
from ..model.mesh import Mesh, _abutments, _hinges, _piers
from ..model.structural import StructuralModel

PLAN = np.pi / 2  # the deck elements' angle in the frame routines: their "ux" is then the bending DOF


def build_transverse_mesh(spec: BridgeSpec) -> Mesh:
    """The transverse mesh of ``spec`` (a transverse BridgeSpec): deck, piers and bearings, abutments."""
    if not isinstance(spec, BridgeSpec):
        raise TypeError(f"spec must be a BridgeSpec (the transverse direction), got {type(spec).__name__}")
    mesh = Mesh()
    _plan_deck(mesh, spec)
    _piers(mesh, spec)
    _abutments(mesh, spec)
    _hinges(mesh, spec)
    return mesh


def _plan_deck(mesh: Mesh, spec: BridgeSpec) -> None:
    """Deck nodes ``[ux, uy, rz]`` (transverse, axial, plan rotation) and the plan-bending elements."""
    dofs, deck = mesh.dofs, spec.deck
    rho_deck = deck.density * spec.weight_ratio  # the weight ratio scales the deck mass, as in 1-D
    n_e = spec.elements_per_span
    n_deck = len(spec.spans) * n_e + 1
    for k in range(n_deck):
        ux = dofs.new(f"deck[{k}].ux")
        # the axial DOF, held at the abutments as the 1-D deck's "uy" is (decoupled either way)
        uy = dofs.new(f"deck[{k}].uy", restrained=k in (0, n_deck - 1))
        rz = dofs.new(f"deck[{k}].rz")
        mesh.deck_nodes.append([ux, uy, rz])
    for k, s in enumerate(spec.spans):
        L = s / n_e
        for j in range(n_e):
            a, b = k * n_e + j, k * n_e + j + 1
            mesh.elements.append((
                mesh.deck_nodes[a] + mesh.deck_nodes[b],
                frame_stiffness(deck.elastic_modulus, deck.area, deck.inertia, L, PLAN),
                frame_mass(rho_deck, deck.area, L, PLAN, spec.mass_model),
            ))  # fmt: skip


@single_blas
def assemble_transverse(spec: BridgeSpec) -> StructuralModel:
    """The transverse StructuralModel of ``spec`` (a transverse BridgeSpec, see the module docstring).

    Parameters
    ----------
    spec : BridgeSpec
        The transverse direction, usually :attr:`BiaxialBridgeSpec.transverse
        <fpb_env.biaxial.spec.BiaxialBridgeSpec.transverse>`: ``deck.inertia`` the plan inertia
        [m^4], ``pier.inertia`` the transverse one [m^4], the transverse abutments.

    Returns
    -------
    StructuralModel
        M, C, K, B, E and the output maps of the transverse DOFs, with the 1-D labels (a hinge's
        rotation ``TP{i}`` about the longitudinal axis).
    """
    return model_from_mesh(spec, build_transverse_mesh(spec))
