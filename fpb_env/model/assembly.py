"""Assembly of the bridge's finite-element model: BridgeSpec -> StructuralModel.

Units: M [kg], C [N s/m], K [N/m] (rotational DOFs in [rad] with consistent units).

DOF ordering of the returned model: only the DOFs that the horizontal ground motion or a friction
element can excite are kept (deck axial ux at every deck node, pier ux and rz); the deck's vertical
bending and the pier axial DOFs are exactly decoupled from them in this linear model and are
dropped. Massless DOFs (rotations with lumped mass) are condensed statically. ``dof_labels``
names each kept DOF, e.g. ``"deck[3].ux"``, ``"pier1[1].rz"``, ``"abut_left.ux"``. A pier hinge
(``BridgeSpec.pier_hinges``) frees the base rotation ``"pier1[0].rz"`` and, for an Iwan hinge, adds
the internal rotations ``"pier1.hinge2.rz"``, ... (:mod:`~fpb_env.model.mesh`).

Sign conventions: ``q`` is relative to the ground, +x along the deck. Friction element ``j``
(column ``j`` of ``friction_location``, the paper's B) acts with force ``+f_j`` on the deck and
``-f_j`` on the pier cap (or the abutment); its sliding velocity is ``v_j = B[:, j] @ q_dot``
(deck minus pier cap). The ground load is ``ground_load * ag`` (the paper's E w, eq. 8).

Model, eq. 8: ``M q'' + C q' + K q = B f + E ag``; the FPB is the pendulum spring W/R of eq. 3
between the pier cap and the deck, plus a friction element.

The steps, one module each: :mod:`~fpb_env.model.loads` (the bearings' normal loads),
:mod:`~fpb_env.model.mesh` (DOFs, elements, springs, friction elements),
:mod:`~fpb_env.model.reduction` (global matrices, ground load, kept DOFs, condensation, outputs);
the model itself is :class:`~fpb_env.model.structural.StructuralModel` (re-exported here).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .._threads import single_blas
from .bridge import BridgeSpec
from .loads import bearing_loads, static_deck_reactions
from .mesh import build_mesh
from .reduction import condense, excited_dofs, global_matrices, ground_load, output_maps
from .structural import FrictionElement, StructuralModel, check_matrices

__all__ = ["FrictionElement", "StructuralModel", "assemble", "bearing_loads", "check_matrices",
           "damping_matrix", "model_from_mesh", "static_deck_reactions"]  # fmt: skip


@single_blas
def assemble(spec: BridgeSpec) -> StructuralModel:
    """Assemble M, C, K, B, E and the output maps of a bridge (see the module docstring)."""
    return model_from_mesh(spec, build_mesh(spec))  # deck, piers and bearings, abutments


def model_from_mesh(spec: BridgeSpec, mesh) -> StructuralModel:
    """The kept-DOF model of a built mesh (the reduction steps of :func:`assemble`; also the
    transverse model of :mod:`fpb_env.biaxial.transverse`, whose mesh differs)."""
    K, M, B_all = global_matrices(mesh)
    E_all, _restrained, free = ground_load(spec, mesh, M)
    a_idx = excited_dofs(mesh, K, M, E_all, B_all, free)
    T, massive, Kc, Mc, Bc, Ec = condense(K, M, B_all, E_all, a_idx)
    labels = tuple(mesh.dofs.labels[a_idx[i]] for i in massive)
    influence = np.array([lab.endswith(".ux") for lab in labels], dtype=float)
    outputs, out_labels = output_maps(spec, mesh, K, a_idx, T)
    damping = damping_matrix(spec, Mc, Kc)
    check_matrices(Mc, Kc)
    return StructuralModel(
        spec=spec,
        mass=Mc,
        damping=damping,
        stiffness=Kc,
        friction_location=Bc,
        ground_load=Ec,
        influence=influence,
        dof_labels=labels,
        friction=tuple(mesh.friction),
        outputs=outputs,
        output_labels=out_labels,
        bearing_of_pier=tuple(mesh.bearing_of_pier),
        device_index=mesh.device_index,
        hinge_of_pier=tuple(mesh.hinge_of_pier),
        hinges=tuple(spec.pier_hinges or (None,) * spec.n_piers),
        hinge_sliders=tuple(tuple(s) for s in mesh.hinge_sliders),
    )


def damping_matrix(spec: BridgeSpec, M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """C of the spec's damping model on the configuration's M and K [N s/m]."""
    d = spec.damping
    if d.kind == "stiffness":
        return d.beta * K
    if d.kind == "rayleigh":
        return d.alpha * M + d.beta * K
    w2, phi = scipy.linalg.eigh(K, M)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    Mphi = M @ phi
    return Mphi @ np.diag(2.0 * d.ratio * omega) @ Mphi.T
