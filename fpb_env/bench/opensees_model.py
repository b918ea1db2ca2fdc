"""OpenSees model of the paper's bridge, for ``fpb-env bench`` section 3 (openseespy, optional).

The same bridge, record and dt as ours: the paper mesh (one element per member, consistent
mass) in 2D (ndm 2, ndf 3); each bearing a ``flatSliderBearing`` (Coulomb or VelDependent,
the Mokha law) with the normal force N = W_i given explicitly, in parallel with a zeroLength W/R
spring, so the pendulum stiffness is the paper's; the ground motion as nodal loads ``E ag(t)``
(openseespy 3.7.1's UniformExcitation applies twice the inertia load of elements with
``-mass``); Rayleigh damping ``0 0 beta 0`` on the beams and the pendulum spring, not on the
slider. ``opensees_checks`` measures the modelling facts these choices rest on. Units SI.
Install: ``pip install "openseespy>=3.7.1.2,<3.8"`` (the 3.8 release needs Python 3.12).
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import BridgeSpec, GroundMotion, paper_bridge, simulate
from fpb_env.model.assembly import bearing_loads

from .opensees_analysis import assembled_mass, static_loads, transient

OPENSEES_YIELD_DISP = 1e-5  # [m] elastic slip at breakaway of flatSliderBearing: kInit = mu_min W / u_y


def import_opensees():
    """``openseespy.opensees``, or raise ImportError.

    The Linux wheel (openseespylinux 3.7.1.x) ships ``libblas.so.3`` in its ``lib/`` folder, but its
    ``liblapack.so.3`` does not find it on a machine without a system BLAS ("Failed to import
    openseespy on Linux"); preloading the bundled copy (RTLD_GLOBAL) first makes the import work
    without any system package.
    """
    import ctypes
    import importlib.util

    try:
        spec = importlib.util.find_spec("openseespylinux")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.origin is not None:
        lib = Path(spec.origin).parent / "lib" / "libblas.so.3"
        if lib.exists():
            try:
                ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            except OSError:
                pass
    try:
        import openseespy.opensees as ops
    except ImportError:
        raise
    except Exception as exc:  # noqa: BLE001  (openseespy raises RuntimeError when its .so fails)
        raise ImportError(f"openseespy failed to load: {exc}") from exc
    return ops


def _os_node(label: str) -> tuple[int, int]:
    """OpenSees (node tag, dof index) of one of our DOF labels (paper mesh: 1 element/member)."""
    node, dof = label.split(".")
    d = {"ux": 0, "uy": 1, "rz": 2}[dof]
    if node.startswith("deck["):
        return 1 + int(node[5:-1]), d
    if node.startswith("pier") and node.endswith("[1]"):
        return 20 + int(node[4 : node.index("[")]), d
    if node.startswith("pier") and node.endswith("[0]") and d == 2:  # a pier hinge's freed base rotation
        return 40 + int(node[4 : node.index("[")]), d
    raise ValueError(f"no OpenSees node for DOF {label!r}")


def os_deck(ops, spec: BridgeSpec) -> tuple[np.ndarray, float]:
    """A fresh 2D model (ndm 2, ndf 3) with the deck of the paper mesh: nodes 1..n+1 (uy, rz fixed; ux fixed
    at a rigid hinge abutment), elasticBeamColumn members 1..n with consistent mass, geomTransf 1.

    Returns the node abscissae [m] and the deck level y [m] (the pier height).
    """
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    xs = np.concatenate([[0.0], np.cumsum(spec.spans)])
    y_deck = float(spec.pier_heights[0])
    for k, x in enumerate(xs):
        ops.node(1 + k, float(x), y_deck)
        ops.fix(1 + k, 0, 1, 1)
    for side, node in (("left", 1), ("right", len(xs))):
        ab = spec.left_abutment if side == "left" else spec.right_abutment
        if ab.kind == "hinge":
            if np.isfinite(ab.stiffness_ratio):
                raise ValueError("flexible hinges are not in the OpenSees comparison")
            ops.fix(node, 1, 0, 0)
        elif ab.kind != "roller":
            raise ValueError(f"abutment {ab.kind!r} is not in the OpenSees comparison")
    ops.geomTransf("Linear", 1)
    dk = spec.deck
    rho_deck = dk.density * spec.weight_ratio
    for k in range(len(spec.spans)):
        ops.element(
            "elasticBeamColumn",
            1 + k,
            1 + k,
            2 + k,
            dk.area,
            dk.elastic_modulus,
            dk.inertia,
            1,
            "-mass",
            rho_deck * dk.area,
            "-cMass",
        )
    return xs, y_deck


def opensees_build(ops, spec: BridgeSpec, with_slider: bool = True, yield_disp: float = OPENSEES_YIELD_DISP):
    """The paper mesh in OpenSees (2D, ndm 2, ndf 3); returns our assembled model.

    Nodes: deck 1..n+1 (abutments and pier tops, y = pier height), pier bases 11.., pier tops 21..,
    bearing slider nodes 31... Elements: elasticBeamColumn with ``-mass rho A -cMass`` (consistent,
    the same matrices as ours: checked by ``opensees_checks``); the pendulum spring W_i/R as a
    zeroLength element (``-doRayleigh 1``, so C = beta K includes it, as ours); the friction as
    ``flatSliderBearing`` (VelDependent friction = the Mokha law: muSlow = mu_min, muFast = mu_max,
    transRate = a; kInit = mu_min W_i / yield_disp; no ``-doRayleigh``, so its stiff elastic branch
    gets no damping).

    Normal load: the bearing connects a slider node above the pier top whose ux follows the deck
    (equalDOF) and whose rz is fixed; a vertical load -W_i on that node is carried only by the
    bearing's axial spring, so N = W_i exactly, and the element's P-Delta moment N * slip goes into
    the fixed rotation, not into the pier (our model has no such moment).

    Decoupled DOFs fixed as in our assembly (which drops them): deck uy and rz everywhere, pier-top
    uy. Deck ux free at rollers, fixed at a rigid hinge.
    """
    if spec.elements_per_span != 1 or spec.elements_per_pier != 1:
        raise ValueError("the OpenSees model is the paper mesh: one element per member")
    model = fpb_env.assemble(spec)
    W = bearing_loads(spec)
    xs, y_deck = os_deck(ops, spec)
    pr = spec.pier
    for i, h in enumerate(spec.pier_heights):
        x = float(xs[i + 1])
        base, top, deck = 11 + i, 21 + i, 2 + i
        ops.node(base, x, y_deck - h)
        ops.fix(base, 1, 1, 1)
        ops.node(top, x, y_deck)
        ops.fix(top, 0, 1, 0)
        ops.element(
            "elasticBeamColumn",
            11 + i,
            base,
            top,
            pr.area,
            pr.elastic_modulus,
            pr.inertia,
            1,
            "-mass",
            pr.density * pr.area,
            "-cMass",
        )
        brg = spec.bearings[i]
        if brg.kind == "pinned":
            ops.equalDOF(deck, top, 1)
            continue
        if np.isfinite(brg.radius):
            ops.uniaxialMaterial("Elastic", 100 + i, float(W[i] / brg.radius))
            ops.element("zeroLength", 21 + i, top, deck, "-mat", 100 + i, "-dir", 1, "-doRayleigh", 1)
        if with_slider:
            slider = 31 + i
            ops.node(slider, x, y_deck)
            ops.fix(slider, 0, 0, 1)
            ops.equalDOF(deck, slider, 1)
            fr = brg.friction
            mu_min, mu_max = (fr.mu_min, fr.mu_max) if hasattr(fr, "mu_min") else (fr.mu, fr.mu)
            rate = getattr(fr, "rate", 0.0)
            ops.frictionModel("VelDependent", 1 + i, mu_min, mu_max, rate)
            ops.uniaxialMaterial("Elastic", 200 + i, 1e13)  # axial: carries N = W_i
            ops.uniaxialMaterial("Elastic", 300 + i, 0.0)  # no rotational coupling
            k0 = mu_min * W[i] / yield_disp
            ops.element(
                "flatSliderBearing",
                31 + i,
                slider,
                top,
                1 + i,
                float(k0),
                "-P",
                200 + i,
                "-Mz",
                300 + i,
                "-orient",
                0.0,
                -1.0,
                0.0,
                1.0,
                0.0,
                0.0,
            )
    return model


def _os_ground_load(ops, model, pattern: int, series: int, ground_load: np.ndarray | None = None) -> None:
    """Nodal loads ``ground_load * ag(t)`` (our E, the free-DOF -M_ff r_f by default)."""
    E = model.ground_load if ground_load is None else ground_load
    loads: dict[int, list[float]] = {}
    for lab, e in zip(model.dof_labels, E, strict=True):
        node, d = _os_node(lab)
        loads.setdefault(node, [0.0, 0.0, 0.0])[d] += float(e)
    ops.pattern("Plain", pattern, series)
    for node, v in loads.items():
        ops.load(node, *v)


def os_analyze(ops, n: int, dt: float) -> tuple[int, bool]:
    """``n`` transient steps of ``dt``; a step that fails is retried with NewtonLineSearch, KrylovNewton
    and ModifiedNewton -initial, then Newton resumes. Returns (steps that needed a fallback, failed)."""
    fallback, failed = 0, False
    while True:
        done = int(round(ops.getTime() / dt))
        if done >= n or ops.analyze(n - done, dt) == 0:
            break
        for alg in (
            ("NewtonLineSearch", "-type", "Bisection"),
            ("KrylovNewton",),
            ("ModifiedNewton", "-initial"),
        ):
            ops.algorithm(*alg)
            ok = ops.analyze(1, dt) == 0
            ops.algorithm("Newton")
            if ok:
                fallback += 1
                break
        else:
            failed = True
            break
    return fallback, failed


def opensees_run(
    ops,
    spec: BridgeSpec,
    gm: GroundMotion,
    dt: float,
    yield_disp: float = OPENSEES_YIELD_DISP,
    tol: float = 1e-10,
) -> dict:
    """One OpenSees run: build, static bearing loads, transient (Newmark average acceleration,
    Newton with ``NormDispIncr tol``; a step that fails is retried with NewtonLineSearch,
    KrylovNewton and ModifiedNewton -initial, then Newton resumes), recorders to files."""
    t0 = time.perf_counter()
    model = opensees_build(ops, spec, True, yield_disp)
    W = bearing_loads(spec)
    n_p = spec.n_piers
    fpb = [i for i in range(n_p) if spec.bearings[i].kind == "fpb"]
    static_loads(ops, {31 + i: W[i] for i in fpb}, "static bearing-load step")
    ops.timeSeries("Path", 2, "-dt", gm.dt, "-values", *gm.acceleration.tolist())
    _os_ground_load(ops, model, 2, 2)
    transient(ops, spec.damping.beta, tol)
    tmp = Path(tempfile.mkdtemp(prefix="fpb_os_"))
    rec = {
        "db": tmp / "db.out",
        "dp": tmp / "dp.out",
        "vp": tmp / "vp.out",
        "ar": tmp / "ar.out",
        "sl": tmp / "sl.out",
    }
    for key, first in (("db", 2), ("dp", 21)):  # deck nodes over the piers, pier tops: ux
        ops.recorder("Node", "-file", str(rec[key]), "-precision", 12, "-node",
                     *[first + i for i in range(n_p)], "-dof", 1, "disp")  # fmt: skip
    ops.recorder(
        "Element",
        "-file",
        str(rec["vp"]),
        "-precision",
        12,
        "-ele",
        *[11 + i for i in range(n_p)],
        "globalForce",
    )
    ops.recorder("Element", "-file", str(rec["ar"]), "-precision", 12, "-ele", 1, "globalForce")
    if fpb:
        ops.recorder(
            "Element",
            "-file",
            str(rec["sl"]),
            "-precision",
            12,
            "-ele",
            *[31 + i for i in fpb],
            "basicForce",
        )
    n = int(np.floor(gm.duration / dt + 1e-9))
    t1 = time.perf_counter()
    fallback, failed = os_analyze(ops, n, dt)
    t2 = time.perf_counter()
    ops.wipe()  # closes the recorders

    def load(k):
        return np.loadtxt(rec[k], ndmin=2)

    db, dp, vp, ar = load("db"), load("dp"), load("vp"), load("ar")
    pk = {}
    for i in range(n_p):
        pk[f"VP{i + 1}"] = float(np.abs(vp[:, 6 * i]).max()) / 1e3
    for i in range(n_p):
        pk[f"MP{i + 1}"] = float(np.abs(vp[:, 6 * i + 2]).max()) / 1e3
    for i in range(n_p):
        pk[f"DP{i + 1}"] = float(np.abs(dp[:, i]).max()) * 100
    for i in range(n_p):
        pk[f"DB{i + 1}"] = float(np.abs(db[:, i]).max()) * 100
    pk["AR"] = float(np.abs(ar[:, 0]).max()) / 1e3 if spec.left_abutment.kind == "hinge" else 0.0
    for i in range(n_p):
        pk[f"S{i + 1}"] = float(np.abs(db[:, i] - dp[:, i]).max()) * 100
    N = load("sl")[:, 0::3] if fpb else np.zeros((1, 0))
    t3 = time.perf_counter()
    for f in rec.values():
        f.unlink(missing_ok=True)
    tmp.rmdir()
    return {
        "peaks": pk,
        "core_s": t2 - t1,
        "whole_s": t3 - t0,
        "steps": n,
        "steps_recorded": len(db),
        "fallback_steps": fallback,
        "failed": failed,
        "normal_force_min": float(-N.max()) if N.size else None,
        "normal_force_max": float(-N.min()) if N.size else None,
    }


def opensees_checks(ops, gm: GroundMotion) -> dict:
    """Is the OpenSees model ours? Mass matrix, periods; what UniformExcitation does."""
    out = {}
    for config in ("isolated", "hinged"):
        spec = paper_bridge(config)
        model = opensees_build(ops, spec, with_slider=False)
        A = assembled_mass(ops, "Plain")
        idx = [ops.nodeDOFs(nd)[d] for nd, d in map(_os_node, model.dof_labels)]
        M_os = A[np.ix_(idx, idx)]
        free = A.shape[0] == model.n_dof
        lam = np.array(ops.eigen("-fullGenLapack", model.n_dof))
        T_os = 2 * np.pi / np.sqrt(lam)
        T_ours = fpb_env.modal_analysis(model).periods
        out[config] = {
            "mass_max_rel_diff": float(np.abs(M_os - model.mass).max() / np.abs(model.mass).max()),
            "same_dof_count": bool(free),
            "periods_opensees": T_os,
            "periods_ours": T_ours,
            "periods_max_rel_diff": float(np.max(np.abs(T_os / T_ours - 1))),
        }
    # UniformExcitation on the linear isolated model (no slider) against ours with capacity 0
    spec = paper_bridge("isolated")
    T, dt = 10.0, 0.005
    g10 = GroundMotion(gm.acceleration[: int(round(T / gm.dt)) + 1], gm.dt, f"{gm.name}[0:{T:g}s]")
    hist = {}
    for mode in ("uniform", "nodal_free"):
        model = opensees_build(ops, spec, with_slider=False)
        ops.timeSeries("Path", 2, "-dt", g10.dt, "-values", *g10.acceleration.tolist())
        if mode == "uniform":
            ops.pattern("UniformExcitation", 2, 1, "-accel", 2)
        else:
            _os_ground_load(ops, model, 2, 2)
        transient(ops, spec.damping.beta)
        ops.algorithm("Linear")
        u = []
        for _ in range(int(round(T / dt))):
            ops.analyze(1, dt)
            u.append(ops.nodeDisp(2, 1))
        hist[mode] = np.array(u)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        free = simulate(spec, g10, dt, capacity=0.0).response["DB1"][1:]
        complete = simulate(paper_bridge("isolated", ground_load="complete"), g10, dt, capacity=0.0).response["DB1"][1:]
    ls = lambda a, b: float(a @ b / (b @ b))  # noqa: E731  least-squares factor a ~ s b
    out["uniform_excitation"] = {
        "note": "linear isolated model without slider, Kobe first 10 s, dt 0.005, DB1 histories; "
        "factor s of "
        "the least-squares fit opensees ~ s * ours",
        "uniform_vs_ours_complete_load": ls(hist["uniform"], complete),
        "uniform_vs_ours_free_load": ls(hist["uniform"], free),
        "nodal_free_vs_ours_free_load": ls(hist["nodal_free"], free),
    }
    ops.wipe()
    return out
