"""Assembly of the bridge's finite-element model: BridgeSpec -> StructuralModel.

Units: M [kg], C [N s/m], K [N/m] (rotational DOFs in [rad] with consistent units).

DOF ordering of the returned model: only the DOFs that the horizontal ground motion or a friction
element can excite are kept (deck axial ux at every deck node, pier ux and rz); the deck's vertical
bending and the pier axial DOFs are exactly decoupled from them in this linear model and are
dropped. Massless DOFs (rotations with lumped mass) are condensed statically. ``dof_labels``
names each kept DOF, e.g. ``"deck[3].ux"``, ``"pier1[1].rz"``, ``"abut_left.ux"``.

Sign conventions: ``q`` is relative to the ground, +x along the deck. Friction element ``j``
(column ``j`` of ``friction_location``, the paper's B) acts with force ``+f_j`` on the deck and
``-f_j`` on the pier cap (or the abutment); its sliding velocity is ``v_j = B[:, j] @ q_dot``
(deck minus pier cap). The ground load is ``ground_load * ag`` (the paper's E w, eq. 8).

Model, eq. 8: ``M q'' + C q' + K q = B f + E ag``; the FPB is the pendulum spring W/R of eq. 3
between the pier cap and the deck, plus a friction element.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .._threads import single_blas
from .bridge import BridgeSpec
from .elements import beam_uniform_load, frame_mass, frame_stiffness


@dataclass(frozen=True)
class FrictionElement:
    """One friction element (a bearing interface or an abutment device).

    ``capacity = multiplier * mu(|v|) * normal_load`` with ``mu = mu_max - (mu_max - mu_min)
    exp(-rate |v|)``; a device has ``mu_max = mu_min = 1`` and ``normal_load`` its slip force [N].
    """

    label: str
    kind: str  # "bearing" or "device"
    normal_load: float  # [N]
    mu_max: float
    mu_min: float
    rate: float  # [s/m]


@dataclass(frozen=True)
class StructuralModel:
    """Assembled linear model with friction and ground-load locations.

    Attributes
    ----------
    mass, damping, stiffness : ndarray (n_dof, n_dof)
        M, C, K of the kept DOFs.
    friction_location : ndarray (n_dof, n_friction)
        B of eq. 8.
    ground_load : ndarray (n_dof,)
        E of eq. 8 per unit ground acceleration [kg].
    influence : ndarray (n_dof,)
        1 on horizontal translations: absolute acceleration = q'' + influence * ag.
    outputs : ndarray (n_out, n_dof)
        Linear maps from q to the reported quantities named in ``output_labels`` (displacements
        [m], elastic support reactions [N] and moments [N m]).
    """

    spec: BridgeSpec | None
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    friction_location: np.ndarray
    ground_load: np.ndarray
    influence: np.ndarray
    dof_labels: tuple[str, ...]
    friction: tuple[FrictionElement, ...]
    outputs: np.ndarray
    output_labels: tuple[str, ...]
    bearing_of_pier: tuple[int | None, ...]  # friction index of pier i's bearing (None if pinned)
    device_index: int | None  # friction index of the abutment device, if any

    @property
    def n_dof(self) -> int:
        """Number of DOFs."""
        return self.mass.shape[0]

    @property
    def n_friction(self) -> int:
        """Number of friction elements."""
        return len(self.friction)

    @classmethod
    def from_matrices(
        cls,
        mass: np.ndarray,
        stiffness: np.ndarray,
        damping: np.ndarray,
        friction_location: np.ndarray,
        ground_load: np.ndarray,
        friction: tuple[FrictionElement, ...],
        influence: np.ndarray | None = None,
    ) -> StructuralModel:
        """A model from given matrices (no bridge spec), e.g. a rigid block on an FPB.

        ``outputs`` then holds ``u{i}`` for every DOF [m].
        """
        M = np.atleast_2d(np.asarray(mass, dtype=float))
        n = M.shape[0]
        K = np.atleast_2d(np.asarray(stiffness, dtype=float))
        C = np.atleast_2d(np.asarray(damping, dtype=float))
        B = np.asarray(friction_location, dtype=float).reshape(n, -1)
        E = np.asarray(ground_load, dtype=float).reshape(n)
        for name, X in (("stiffness", K), ("damping", C)):
            if X.shape != (n, n):
                raise ValueError(f"{name} must have shape ({n}, {n}), got {X.shape}")
        if B.shape[1] != len(friction):
            raise ValueError(f"friction_location has {B.shape[1]} columns for {len(friction)} elements")
        check_matrices(M, K)
        r = np.ones(n) if influence is None else np.asarray(influence, dtype=float)
        labels = tuple(f"u{i + 1}" for i in range(n))
        return cls(None, M, C, K, B, E, r, labels, tuple(friction), np.eye(n), labels,
                   (), None)  # fmt: skip

    def output_row(self, label: str) -> np.ndarray:
        """The row of ``outputs`` named ``label``."""
        return self.outputs[self.output_labels.index(label)]


class _Dofs:
    """Global DOF numbering with shared DOFs and supports."""

    def __init__(self) -> None:
        self.labels: list[str] = []
        self.restrained: set[int] = set()

    def new(self, label: str, restrained: bool = False) -> int:
        self.labels.append(label)
        if restrained:
            self.restrained.add(len(self.labels) - 1)
        return len(self.labels) - 1


def static_deck_reactions(spec: BridgeSpec) -> np.ndarray:
    """Vertical reactions [N] of the deck under its own weight (weight ratio included), as a
    continuous beam on rigid supports at the abutments and piers; returns the pier reactions."""
    n_e = spec.elements_per_span
    lengths = [s / n_e for s in spec.spans for _ in range(n_e)]
    n_nodes = len(lengths) + 1
    K = np.zeros((2 * n_nodes, 2 * n_nodes))
    f = np.zeros(2 * n_nodes)
    w = -spec.weight_ratio * spec.deck.density * spec.deck.area * spec.gravity
    EI = spec.deck.elastic_modulus * spec.deck.inertia
    for e, L in enumerate(lengths):
        b = EI / L**3
        k = b * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L**2, -6 * L, 4 * L**2],
            ]
        )
        idx = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(idx, idx)] += k
        f[idx] += beam_uniform_load(w, L)
    supports = [2 * (i * n_e) for i in range(len(spec.spans) + 1)]
    free = np.setdiff1d(np.arange(2 * n_nodes), supports)
    u = np.zeros(2 * n_nodes)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    reactions = K[supports] @ u - f[supports]
    return reactions[1:-1]


def bearing_loads(spec: BridgeSpec) -> np.ndarray:
    """Normal load W_i of each pier's bearing [N], the weight ratio applied as the spec says."""
    static = None
    loads = []
    for i, b in enumerate(spec.bearings):
        if b.vertical_load is None:
            if static is None:
                static = static_deck_reactions(spec)
            w = static[i] if spec.scale_bearing_loads else static[i] / spec.weight_ratio
        else:
            w = b.vertical_load * (spec.weight_ratio if spec.scale_bearing_loads else 1.0)
        loads.append(float(w))
    return np.array(loads)


@single_blas
def assemble(spec: BridgeSpec) -> StructuralModel:
    """Assemble M, C, K, B, E and the output maps of a bridge (see the module docstring)."""
    dofs = _Dofs()
    elements: list[tuple[list[int], np.ndarray, np.ndarray]] = []
    deck, pier = spec.deck, spec.pier
    rho_deck = deck.density * spec.weight_ratio  # the weight ratio scales the deck mass

    # Deck nodes; support nodes at the abutments (index 0, -1) and piers.
    n_e = spec.elements_per_span
    deck_nodes: list[list[int]] = []
    n_deck = len(spec.spans) * n_e + 1
    for k in range(n_deck):
        at_abut = k in (0, n_deck - 1)
        ux = dofs.new(f"deck[{k}].ux")
        uy = dofs.new(f"deck[{k}].uy", restrained=at_abut)  # abutments carry the deck vertically
        rz = dofs.new(f"deck[{k}].rz")
        deck_nodes.append([ux, uy, rz])
    for k, s in enumerate(spec.spans):
        L = s / n_e
        for j in range(n_e):
            a, b = k * n_e + j, k * n_e + j + 1
            idx = deck_nodes[a] + deck_nodes[b]
            elements.append(
                (
                    idx,
                    frame_stiffness(deck.elastic_modulus, deck.area, deck.inertia, L, 0.0),
                    frame_mass(rho_deck, deck.area, L, 0.0, spec.mass_model),
                )
            )

    # Piers, base fixed; the top shares uy with the deck (and ux too when pinned).
    W = bearing_loads(spec)
    springs: list[tuple[int, int | None, float]] = []  # (dof_a, dof_b or ground, k)
    friction_cols: list[tuple[int, int | None]] = []
    friction: list = []
    bearing_of_pier: list[int | None] = []
    pier_base: list[tuple[int, int]] = []
    pier_top_ux: list[int] = []
    deck_at_pier: list[int] = []
    for i, (h, brg) in enumerate(zip(spec.pier_heights, spec.bearings, strict=True)):
        top_deck = deck_nodes[(i + 1) * n_e]
        deck_at_pier.append(top_deck[0])
        n_p = spec.elements_per_pier
        nodes = []
        for k in range(n_p + 1):
            base = k == 0
            if k == n_p:
                ux = top_deck[0] if brg.kind == "pinned" else dofs.new(f"pier{i + 1}[{k}].ux")
                uy = top_deck[1]
            else:
                ux = dofs.new(f"pier{i + 1}[{k}].ux", restrained=base)
                uy = dofs.new(f"pier{i + 1}[{k}].uy", restrained=base)
            rz = dofs.new(f"pier{i + 1}[{k}].rz", restrained=base)
            nodes.append([ux, uy, rz])
        pier_base.append((nodes[0][0], nodes[0][2]))
        pier_top_ux.append(nodes[-1][0])
        L = h / n_p
        for k in range(n_p):
            elements.append(
                (
                    nodes[k] + nodes[k + 1],
                    frame_stiffness(pier.elastic_modulus, pier.area, pier.inertia, L, np.pi / 2),
                    frame_mass(pier.density, pier.area, L, np.pi / 2, spec.mass_model),
                )
            )
        if brg.kind == "fpb":
            if np.isfinite(brg.radius):
                springs.append((top_deck[0], nodes[-1][0], W[i] / brg.radius))  # eq. 3
            law = brg.friction
            bearing_of_pier.append(len(friction))
            friction_cols.append((top_deck[0], nodes[-1][0]))
            friction.append(
                FrictionElement(f"bearing{i + 1}", "bearing", W[i], law.mu_max, law.mu_min, law.rate)
            )
        else:
            bearing_of_pier.append(None)

    # Abutments.
    reactions: list[tuple[str, int, float | None]] = []  # (label, dof, spring k or None: rigid)
    device_index = None
    extra_mass: dict[int, float] = {}
    for side, abut, node in (("left", spec.left_abutment, 0), ("right", spec.right_abutment, -1)):
        ux = deck_nodes[node][0]
        pier_idx = 0 if side == "left" else spec.n_piers - 1
        if spec.n_piers:
            h = spec.pier_heights[pier_idx]
            k_pier = 3 * pier.elastic_modulus * pier.inertia / h**3
        else:
            k_pier = np.nan
        k_abut = abut.stiffness_ratio * k_pier
        if abut.kind in ("hinge", "device") and np.isfinite(abut.stiffness_ratio) and not spec.n_piers:
            raise ValueError("a flexible abutment needs a pier to define 3EI/h^3")
        if abut.kind == "hinge":
            if np.isfinite(abut.stiffness_ratio):
                springs.append((ux, None, k_abut))
                reactions.append((f"AR_{side}", ux, k_abut))
            else:
                dofs.restrained.add(ux)
                reactions.append((f"AR_{side}", ux, None))
        elif abut.kind == "device":
            device_index = len(friction)
            if np.isfinite(abut.stiffness_ratio):
                a_node = dofs.new(f"abut_{side}.ux")
                extra_mass[a_node] = abut.node_mass
                springs.append((a_node, None, k_abut))
                reactions.append((f"AR_{side}", a_node, k_abut))
                friction_cols.append((ux, a_node))
            else:
                friction_cols.append((ux, None))
                # the elastic force of the deck's end element: what a rigid hinge's AR measures
                reactions.append((f"deck_end_force_{side}", ux, None))
            friction.append(
                FrictionElement(f"device_{side}", "device", abut.device_capacity, 1.0, 1.0, 0.0)
            )

    # Global matrices.
    n_all = len(dofs.labels)
    K = np.zeros((n_all, n_all))
    M = np.zeros((n_all, n_all))
    for idx, ke, me in elements:
        K[np.ix_(idx, idx)] += ke
        M[np.ix_(idx, idx)] += me
    for a, b, k in springs:
        K[a, a] += k
        if b is not None:
            K[b, b] += k
            K[a, b] -= k
            K[b, a] -= k
    for a, m in extra_mass.items():
        M[a, a] += m
    B_all = np.zeros((n_all, len(friction)))
    for j, (a, b) in enumerate(friction_cols):
        B_all[a, j] = 1.0
        if b is not None:
            B_all[b, j] = -1.0
    is_ux = np.array([lab.endswith(".ux") for lab in dofs.labels], dtype=float)

    restrained = np.array(sorted(dofs.restrained), dtype=int)
    free = np.setdiff1d(np.arange(n_all), restrained)
    # Ground load on the free DOFs (eq. 8); "complete" adds the supports' coupling.
    E_all = np.zeros(n_all)
    E_all[free] = -M[np.ix_(free, free)] @ is_ux[free]
    if spec.ground_load == "complete":
        E_all[free] -= M[np.ix_(free, restrained)] @ is_ux[restrained]

    # Keep the DOFs connected to the excitation (drop exactly decoupled vertical/bending DOFs).
    pattern = (np.abs(K) + np.abs(M)) > 0
    seeds = set(np.flatnonzero((np.abs(E_all) > 0) | (np.abs(B_all).sum(axis=1) > 0)))
    keep = set()
    stack = [d for d in seeds if d not in dofs.restrained]
    free_set = set(free.tolist())
    while stack:
        d = stack.pop()
        if d in keep:
            continue
        keep.add(d)
        stack.extend(j for j in np.flatnonzero(pattern[d]) if j in free_set and j not in keep)
    a_idx = np.array(sorted(keep), dtype=int)

    # Static condensation of massless DOFs (lumped rotations): q_a = T q_m.
    Kaa = K[np.ix_(a_idx, a_idx)]
    Maa = M[np.ix_(a_idx, a_idx)]
    massless = np.flatnonzero(np.abs(Maa).sum(axis=1) == 0.0)
    massive = np.setdiff1d(np.arange(a_idx.size), massless)
    T = np.zeros((a_idx.size, massive.size))
    T[massive, np.arange(massive.size)] = 1.0
    if massless.size:
        if np.abs(B_all[a_idx[massless]]).sum() > 0 or np.abs(E_all[a_idx[massless]]).sum() > 0:
            raise ValueError("a friction element or ground load acts on a massless DOF")
        Kss = Kaa[np.ix_(massless, massless)]
        Ksm = Kaa[np.ix_(massless, massive)]
        T[massless] = -np.linalg.solve(Kss, Ksm)
    Kc = T.T @ Kaa @ T
    Mc = T.T @ Maa @ T
    Kc, Mc = 0.5 * (Kc + Kc.T), 0.5 * (Mc + Mc.T)
    Bc = T.T @ B_all[a_idx]
    Ec = T.T @ E_all[a_idx]
    labels = tuple(dofs.labels[a_idx[i]] for i in massive)
    influence = np.array([lab.endswith(".ux") for lab in labels], dtype=float)

    # Output maps: displacements, and elastic reactions K_ra q_a at the supports.
    select = np.zeros((n_all, a_idx.size))
    select[a_idx, np.arange(a_idx.size)] = 1.0
    to_all = select @ T  # (n_all, n_kept): q_all = to_all q
    rows, out_labels = [], []
    for i in range(spec.n_piers):
        rows.append(to_all[pier_top_ux[i]])
        out_labels.append(f"DP{i + 1}")
        rows.append(to_all[deck_at_pier[i]])
        out_labels.append(f"DB{i + 1}")
        rows.append(K[pier_base[i][0]] @ to_all)
        out_labels.append(f"VP{i + 1}")
        rows.append(K[pier_base[i][1]] @ to_all)
        out_labels.append(f"MP{i + 1}")
    for side, node in (("left", 0), ("right", -1)):
        rows.append(to_all[deck_nodes[node][0]])
        out_labels.append(f"deck_end_{side}")
    for label, dof, k in reactions:
        rows.append(k * to_all[dof] if k is not None else K[dof] @ to_all)
        out_labels.append(label)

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
        friction=tuple(friction),
        outputs=np.array(rows).reshape(len(rows), -1),
        output_labels=tuple(out_labels),
        bearing_of_pier=tuple(bearing_of_pier),
        device_index=device_index,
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


def check_matrices(M: np.ndarray, K: np.ndarray) -> None:
    """Check that M is symmetric positive definite and K symmetric positive semi-definite."""
    scale_m, scale_k = np.abs(M).max(), np.abs(K).max()
    if not np.allclose(M, M.T, atol=1e-12 * scale_m) or not np.allclose(K, K.T, atol=1e-12 * scale_k):
        raise AssertionError("mass or stiffness matrix is not symmetric")
    if np.linalg.eigvalsh(M).min() <= 0.0:
        raise AssertionError("mass matrix is not positive definite")
    if np.linalg.eigvalsh(K).min() < -1e-9 * scale_k:
        raise AssertionError("stiffness matrix is not positive semi-definite")
