"""OpenSees 3-D models with ``singleFPBearing`` (circular friction), for the bidirectional side by side.

The bridge model in openseespy (ndm 3, ndf 6; X = longitudinal x, Y = transverse y, Z up; SI) and the
pieces it shares with the rigid mass of :mod:`fpb_env.bench.opensees_rigid_mass` (the bearing, the
gravity step, the stepping loop):

- **The bridge** (:func:`bridge_build`, :func:`bridge_run`): the paper mesh (one element per
  member) of a :class:`~fpb_env.biaxial.BiaxialBridgeSpec` in 3-D:

  - deck nodes 1..n+1 along X at the deck level; elasticBeamColumn deck members (``-cMass``) with
    ``Iz`` = the plan inertia (bending in the horizontal plane) and ``Iy`` = the longitudinal
    spec's ``deck.inertia`` (vertical bending, not excited: uz, rx, ry fixed at the deck nodes, as
    in our assembly, which drops the decoupled DOFs; no torsion, as ours);
  - pier bases 11.. (fixed), pier tops 21.. (uz and the torsion rz fixed); elasticBeamColumn piers
    with ``Iy`` = ``pier.inertia`` (bending in X-Z, longitudinal) and ``Iz`` =
    ``pier_inertia_transverse`` (bending in Y-Z);
  - each FPB a ``singleFPBearing`` (Coulomb or VelDependent, the Mokha law; R; kInit = mu_min W /
    yield_disp, as :mod:`fpb_env.bench.opensees_model`) between a massless slider node 31.. (X and
    Y tied to the deck node by ``equalDOF``, rotations fixed, Z loaded by -W_i) and the pier top,
    so N = W_i exactly and the element's P-Delta moment goes into the slider's fixed rotations, not
    into the pier (ours has no such moment; the element puts it on its first node);
  - the pendulum (``PENDULUMS``): ``"element"``, the element's own, whose normal force is
    ``N = -q_axial + q . u / R`` (the shear's component normal to the dish) and whose radii are
    ``sqrt(R^2 - u_other^2)``: the large-displacement pendulum, a model difference to ours of order
    (F/W)(u/R); or ``"spring"``, the element at radius ``FLAT_RADIUS_FACTOR`` x R (so it gives the
    circular friction with N = W alone) beside a linear zeroLength W_i / R spring in X and Y:
    exactly our model. Our C = beta K damps W/R: the spring has ``-doRayleigh``; with
    ``"element"`` a zeroLength dashpot beta W_i / R stands beside it. The bearing itself has no
    Rayleigh damping (it would turn the stiff elastic branch into a dashpot beta kInit);
  - abutments in each direction: roller (free) or a rigid hinge / shear key (the deck end fixed in
    that direction); flexible hinges and devices are not in the comparison (refused by name);
  - the ground motion as nodal loads ``-M_ff r_f ag`` per direction (our ``ground_load="free"``,
    the paper's), computed from OpenSees' own consistent mass matrix (``GimmeMCK``) of the model,
    so no DOF-sign convention is needed; :func:`bridge_checks` compares its periods with ours.

Time stepping: Newmark average acceleration, Newton, ``NormDispIncr``; OpenSees at dt / substeps
(recorded every dt); a step Newton does not converge in is retried in sub-steps
(:func:`fpb_env.bench.opensees_nonlinear._analyze`). Needs openseespy (``pip install
"openseespy>=3.7.1.2,<3.8"``).
"""

from __future__ import annotations

import time

import numpy as np

from fpb_env.model.assembly import bearing_loads

from .opensees_analysis import TOL, assembled_mass, static_loads, transient
from .opensees_model import OPENSEES_YIELD_DISP
from .opensees_nonlinear import _analyze, _friction_model

PENDULUMS = ("element", "spring")
FLAT_RADIUS_FACTOR = 1e6  # [-] the "spring" variant's element radius over R: its N/R and N u/R terms vanish
AXIAL_STIFFNESS = 1e13  # [N/m] the bearings' axial spring (carries N)


def _bearing(ops, tag: int, node_i: int, node_j: int, fr, radius: float, W: float, yield_disp: float,
             pendulum: str, beta: float = 0.0) -> None:  # fmt: skip
    """``singleFPBearing`` ``tag`` from the slider ``node_i`` down to ``node_j`` (local x = -Z, y = X), and
    its pendulum: the element's own (``"element"``, radius R; a dashpot beta W/R beside it) or a
    linear W/R spring beside a near-flat element (``"spring"``, see ``PENDULUMS``); element tag
    ``tag``, the spring or dashpot ``tag + 500``, both from ``node_j`` to ``node_i``."""
    if pendulum not in PENDULUMS:
        raise ValueError(f"pendulum must be one of {PENDULUMS}, got {pendulum!r}")
    k_p = W / radius
    if pendulum == "spring":
        ops.uniaxialMaterial("Elastic", 3000 + tag, float(k_p))
        ops.element("zeroLength", 500 + tag, node_j, node_i, "-mat", 3000 + tag, 3000 + tag, "-dir", 1, 2,
                    "-doRayleigh", 1)  # fmt: skip
        radius = radius * FLAT_RADIUS_FACTOR
    elif beta > 0.0:
        ops.uniaxialMaterial("Elastic", 3000 + tag, 0.0, float(beta * k_p))
        ops.element("zeroLength", 500 + tag, node_j, node_i, "-mat", 3000 + tag, 3000 + tag, "-dir", 1, 2)
    mu0 = _friction_model(ops, tag, fr)
    ops.uniaxialMaterial("Elastic", 1000 + tag, AXIAL_STIFFNESS)
    ops.uniaxialMaterial("Elastic", 2000 + tag, 0.0)  # torsion and moments: no coupling (rotations fixed)
    ops.element("singleFPBearing", tag, node_i, node_j, tag, float(radius), float(mu0 * W / yield_disp),
                "-P", 1000 + tag, "-T", 2000 + tag, "-My", 2000 + tag, "-Mz", 2000 + tag,
                "-orient", 0.0, 0.0, -1.0, 1.0, 0.0, 0.0)  # fmt: skip


def _vertical_pattern(ops, tag: int, a_gz: np.ndarray, record_dt: float, gravity: float, loads: dict) -> None:
    """-W a_gz(t) / g on each slider node: N(t) = W (1 + a_gz / g)."""
    ops.timeSeries("Path", tag, "-dt", float(record_dt), "-values", *(np.asarray(a_gz) / gravity).tolist())
    ops.pattern("Plain", tag, tag)
    for node, w in loads.items():
        ops.load(node, 0.0, 0.0, -float(w), 0.0, 0.0, 0.0)


def _steps(ops, n: int, dt: float, substeps: int, read) -> tuple[np.ndarray, dict, bool]:
    """``n`` steps of dt (each ``substeps`` OpenSees steps, retried in sub-steps if Newton fails);
    ``read()`` after each: rows t_1..t_n. Returns (rows, retried steps by algorithm, failed)."""
    rows, retried, failed = [], {}, False
    h = dt / substeps
    for k in range(n):
        by, failed = _analyze(ops, (k + 1) * substeps, h, TOL)
        for a, c in by.items():
            retried[a] = retried.get(a, 0) + c
        if failed:
            break
        rows.append(read())
    return np.array(rows), retried, failed


def _spec_parts(spec):
    """(longitudinal BridgeSpec, plan inertia, transverse pier inertia, transverse abutments) of a
    BiaxialBridgeSpec."""
    long = spec.longitudinal
    it = spec.pier_inertia_transverse
    it = long.pier.inertia if it is None else it
    return long, float(spec.deck_plan_inertia), float(it), (spec.left_abutment_transverse,
                                                            spec.right_abutment_transverse)  # fmt: skip


def _abutment_fix(ab, direction: str) -> int:
    """1 if an abutment fixes the deck end in this direction (a rigid hinge / shear key), 0 (roller)."""
    if ab.kind == "roller":
        return 0
    if ab.kind == "hinge" and not np.isfinite(ab.stiffness_ratio):
        return 1
    raise ValueError(f"{direction} abutment {ab.kind!r} (stiffness_ratio {ab.stiffness_ratio}) is not in the "
                     "OpenSees 3-D comparison: rollers and rigid hinges only")  # fmt: skip


def bridge_build(ops, spec, with_slider: bool = True, yield_disp: float = OPENSEES_YIELD_DISP,
                 pendulum: str = "element") -> dict:  # fmt: skip
    """The 3-D paper mesh of a BiaxialBridgeSpec (see the module docstring); returns its tags.

    ``with_slider=False``: the bearings as linear zeroLength W/R springs in X and Y (the linear
    model of our K, for the periods and the mass matrix). Returns ``{"deck": [...], "piers":
    [...], "tops": [...], "sliders": {pier index: node}, "W": W_i [N]}``.
    """
    long, i_plan, i_t, (ab_l, ab_r) = _spec_parts(spec)
    if long.elements_per_span != 1 or long.elements_per_pier != 1:
        raise ValueError("the OpenSees 3-D model is the paper mesh: one element per member")
    if getattr(long, "pier_hinges", None) is not None and any(h is not None for h in long.pier_hinges):
        raise ValueError("pier_hinges are not in the OpenSees 3-D comparison")
    W = bearing_loads(long)
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    xs = np.concatenate([[0.0], np.cumsum(long.spans)])
    z_deck = float(long.pier_heights[0])
    n = len(xs)
    for k, x in enumerate(xs):
        ops.node(1 + k, float(x), 0.0, z_deck)
        fx = fy = 0
        if k == 0:
            fx, fy = _abutment_fix(long.left_abutment, "left longitudinal"), _abutment_fix(ab_l, "left transverse")
        elif k == n - 1:
            fx, fy = _abutment_fix(long.right_abutment, "right longitudinal"), _abutment_fix(ab_r, "right transverse")
        ops.fix(1 + k, fx, fy, 1, 1, 1, 0)
    dk, pr = long.deck, long.pier
    g_mod = dk.elastic_modulus / 2.4  # torsion is fixed (rx): G J only needs to be positive
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)  # deck along X: local z = Z, y = Y, so Iz is in plan
    ops.geomTransf("Linear", 2, 1.0, 0.0, 0.0)  # piers along Z: local z = X, y = -Y: Iz bends in Y-Z
    rho_deck = dk.density * long.weight_ratio
    for k in range(n - 1):
        ops.element("elasticBeamColumn", 1 + k, 1 + k, 2 + k, dk.area, dk.elastic_modulus, g_mod, 1.0,
                    dk.inertia, i_plan, 1, "-mass", rho_deck * dk.area, "-cMass")  # fmt: skip
    tags: dict = {"deck": list(range(1, n + 1)), "piers": [], "tops": [], "sliders": {}, "W": W}
    beta = long.damping.beta
    for i, h in enumerate(long.pier_heights):
        x = float(xs[i + 1])
        base, top, deck = 11 + i, 21 + i, 2 + i
        ops.node(base, x, 0.0, z_deck - float(h))
        ops.fix(base, 1, 1, 1, 1, 1, 1)
        ops.node(top, x, 0.0, z_deck)
        ops.fix(top, 0, 0, 1, 0, 0, 1)
        ops.element("elasticBeamColumn", 11 + i, base, top, pr.area, pr.elastic_modulus, pr.elastic_modulus / 2.4,
                    1.0, pr.inertia, i_t, 2, "-mass", pr.density * pr.area, "-cMass")  # fmt: skip
        tags["piers"].append(11 + i)
        tags["tops"].append(top)
        brg = long.bearings[i]
        if brg.kind == "pinned":
            ops.equalDOF(deck, top, 1, 2)
            continue
        if not np.isfinite(brg.radius):
            raise ValueError("a flat slider (radius inf) is not in the OpenSees 3-D comparison")
        k_p = float(W[i] / brg.radius)
        if not with_slider:
            ops.uniaxialMaterial("Elastic", 100 + i, k_p)
            ops.element("zeroLength", 21 + i, top, deck, "-mat", 100 + i, 100 + i, "-dir", 1, 2, "-doRayleigh", 1)
            continue
        slider = 31 + i
        ops.node(slider, x, 0.0, z_deck)
        ops.fix(slider, 0, 0, 0, 1, 1, 1)
        ops.equalDOF(deck, slider, 1, 2)
        _bearing(ops, 31 + i, slider, top, brg.friction, brg.radius, float(W[i]), yield_disp, pendulum, beta)
        tags["sliders"][i] = slider
    return tags


def _mass_matrix(ops) -> tuple[np.ndarray, dict]:
    """OpenSees' assembled mass matrix of the current model and the equation of each (node, dof)."""
    A = assembled_mass(ops)
    eqs = {}
    for nd in ops.getNodeTags():
        for d, e in enumerate(ops.nodeDOFs(nd)):
            if e >= 0:
                eqs[(nd, d)] = e
    ops.wipeAnalysis()
    return A, eqs


def ground_loads(ops, spec) -> dict[int, np.ndarray]:
    """``-M_ff r_f`` per direction (0: X, 1: Y) as {node: 6 loads [kg]} of the linear 3-D model."""
    bridge_build(ops, spec, with_slider=False)
    M, eqs = _mass_matrix(ops)
    out = {}
    for d in range(2):
        r = np.zeros(len(M))
        for (_, dof), e in eqs.items():
            if dof == d:
                r[e] = 1.0
        E = -M @ r
        loads: dict[int, np.ndarray] = {}
        for (nd, dof), e in eqs.items():
            if E[e] != 0.0:
                loads.setdefault(nd, np.zeros(6))[dof] += E[e]
        out[d] = loads
    ops.wipe()
    return out


def bridge_checks(ops, spec, model=None) -> dict:
    """The linear 3-D model against ours: the periods of both directions (sorted together) and the
    total mass in each direction (the sum of -E)."""
    bridge_build(ops, spec, with_slider=False)
    M, eqs = _mass_matrix(ops)
    n_eq = len(M)
    lam = np.array(ops.eigen("-fullGenLapack", n_eq))
    ops.wipe()
    T_os = np.sort(2 * np.pi / np.sqrt(lam))[::-1]
    import fpb_env
    from fpb_env.biaxial import assemble_biaxial

    model = assemble_biaxial(spec) if model is None else model
    T_ours = np.sort(np.concatenate([fpb_env.modal_analysis(model.x).periods,
                                     fpb_env.modal_analysis(model.y).periods]))[::-1]  # fmt: skip
    loads = ground_loads(ops, spec)
    mass_os = [-sum(v[d] for v in loads[d].values()) for d in range(2)]
    mass_ours = [-sum(float(e) for e, lab in zip(m.ground_load, m.dof_labels, strict=True) if lab.endswith(".ux"))
                 for m in (model.x, model.y)]  # the translations: E on a rotation is a coupling term of M
    same = len(T_os) == len(T_ours)
    return {
        "n_dof_opensees": n_eq,
        "n_dof_ours": len(T_ours),
        "periods_opensees": T_os,
        "periods_ours": T_ours,
        "periods_max_rel_diff": float(np.max(np.abs(T_os / T_ours - 1))) if same else float("nan"),
        "mass_opensees": mass_os,
        "mass_ours": mass_ours,
        "mass_max_rel_diff": float(max(abs(a / b - 1) for a, b in zip(mass_os, mass_ours, strict=True))),
    }


def bridge_run(ops, spec, ag: np.ndarray, record_dt: float, dt: float, n_steps: int, substeps: int = 1,
               yield_disp: float = OPENSEES_YIELD_DISP, vertical: np.ndarray | None = None,
               pendulum: str = "element") -> dict:  # fmt: skip
    """The 3-D bridge under the two horizontal components ``ag`` (n_samples, 2) [m/s^2] (X, Y), and
    optionally a vertical ``vertical`` (n_samples,) [m/s^2, up] on the bearings' normal forces.

    Returns the histories on the step grid t_k = k dt, k = 0..n (SI): ``DB`` (n + 1, n_piers, 2)
    the deck over each pier (X, Y), ``DP`` the pier tops, ``VP`` the pier base shears (X, Y) [N],
    ``N`` (n + 1, n_piers) the bearings' normal forces [N]; wall times and retried steps.
    """
    t0 = time.perf_counter()
    ag = np.asarray(ag, dtype=float)
    long = spec.longitudinal
    loads = ground_loads(ops, spec)
    tags = bridge_build(ops, spec, True, yield_disp, pendulum)
    n_p = long.n_piers
    W = tags["W"]
    sliders = tags["sliders"]
    static_loads(ops, {nd: W[i] for i, nd in sliders.items()})
    for d in range(2):
        ops.timeSeries("Path", 2 + d, "-dt", float(record_dt), "-values", *ag[:, d].tolist())
        ops.pattern("Plain", 2 + d, 2 + d)
        for nd, v in loads[d].items():
            ops.load(nd, *v.tolist())
    if vertical is not None and sliders:
        _vertical_pattern(ops, 4, vertical, record_dt, long.gravity, {nd: W[i] for i, nd in sliders.items()})
    transient(ops, long.damping.beta)
    deck = [2 + i for i in range(n_p)]

    def read():
        row = []
        for nd in deck + tags["tops"]:
            row += [ops.nodeDisp(nd, 1), ops.nodeDisp(nd, 2)]
        for e in tags["piers"]:
            f = ops.eleResponse(e, "globalForce")
            row += [f[0], f[1]]
        for i in range(n_p):
            row.append(-ops.eleResponse(31 + i, "basicForce")[0] if i in sliders else np.nan)
        return row

    t1 = time.perf_counter()
    rows, retried, failed = _steps(ops, n_steps, dt, substeps, read)
    t2 = time.perf_counter()
    ops.wipe()
    first = [0.0] * (6 * n_p) + [W[i] if i in sliders else np.nan for i in range(n_p)]
    rows = np.vstack([first, rows]) if len(rows) else np.array([first])
    m = len(rows)
    return {
        "t": np.arange(m) * dt,
        "DB": rows[:, : 2 * n_p].reshape(m, n_p, 2),
        "DP": rows[:, 2 * n_p : 4 * n_p].reshape(m, n_p, 2),
        "VP": rows[:, 4 * n_p : 6 * n_p].reshape(m, n_p, 2),
        "N": rows[:, 6 * n_p :],
        "core_s": t2 - t1,
        "whole_s": time.perf_counter() - t0,
        "retried_by": retried,
        "failed": failed,
    }
