"""OpenSees model of the paper's bridge with yielding piers, load-dependent friction and vertical input.

The extension of :mod:`fpb_env.bench.opensees_model` (same mesh, nodes, mass, damping and nodal
ground load ``E ag(t)``) to the issue-20 features, for the OpenSees side by side of ``fpb-env bench``:

- **Pier hinge** (bilinear, the contract's Jenkins element): a zeroLength rotational element between
  the fixed base node ``11+i`` and a hinge node ``41+i`` (ux, uy fixed, rz free: our freed DOF
  ``pier{i}[0].rz``) at which the pier element now starts. Its material is an ``ElasticPP`` of
  yield moment M_y and a stiff elastic stiffness ``E0 = OPENSEES_HINGE_RIGIDITY x 4 E I / h``
  (our slider is rigid while stuck; E0 adds h^2/E0 to the cantilever's flexibility h^3/(3 E I),
  0.75 % of it at the default: a stiffer one makes Newton unreliable, see below), in parallel
  with an ``Elastic`` k_theta = alpha / (1 - alpha) 3 E I / h
  (a separate zeroLength with ``-doRayleigh 1``: ours has k_theta in K, so C = beta K damps it; the
  near-rigid branch gets no damping, as the slider has none). The lateral force-drift curve of
  the cantilever is then elastic-perfectly-plastic (alpha = 0) or bilinear with post-yield
  stiffness alpha 3 E I / h^3 (``opensees_pushover`` measures both).
- **Bearing**: ``flatSliderBearing`` (kInit = mu_slow W / yield_disp, as in
  :mod:`fpb_env.bench.opensees_model`) with the friction model ``VelPressureDep`` (muSlow, muFast0,
  A, deltaMu, alpha, transRate: our :class:`~fpb_env.model.friction.VelPressureDepFriction`) or
  ``VelDependent`` (the Mokha law); its friction follows its axial force N. The pendulum stiffness
  N(t)/R (the contract's, not a constant W/R spring) is a *hanger*: an elasticBeamColumn of length
  R with a linear ``PDelta`` transformation (EA/L = 1e13 N/m, I ~ 0, end rotations fixed) from a
  pivot node ``71+i`` above the pier top (ux tied to it) down to a massless node ``61+i`` (ux tied
  to the deck) loaded by the same -N(t) as the slider: its P-Delta shear is N(t) u_b / R, linear
  in u_b as ours. (``singleFPBearing``, whose restoring force also follows N, did not converge:
  "did not find the shear force after 25 iterations" at 10.8 s of Kobe, with +29 % pier shear
  before that, measured on this model; the constant W/R spring cannot follow N.) Our C = beta K
  damps W/R; OpenSees's Rayleigh damping would also damp the stiff elastic branch of the slider
  (a dashpot beta kInit) and the hanger's axial spring (filtering N(t)), so neither has Rayleigh
  damping (``region ... -rayleigh 0 0 0 0`` for the hangers) and a zeroLength dashpot beta W/R
  (``Elastic`` E = 0, eta = beta W/R) between pier top and deck carries it.
- **Normal force**: the bearing hangs from a slider node ``31+i`` (ux tied to the deck, rz fixed, uy
  free, no mass) loaded by -W_i in a static gravity step, so the bearing's axial force is N = W_i,
  then by -W_i a_gz(t)/g during the transient with a vertical component: N(t) = W_i (1 + a_gz/g)
  exactly, as ours (no overturning term, no vertical deck dynamics: deck and pier-top uy stay
  fixed, as in our assembly). A UniformExcitation in direction 2 would load nothing (no free
  vertical DOF with mass) and doubles the inertia of ``-mass`` elements in openseespy 3.7.1 (see
  :mod:`fpb_env.bench.opensees_model`). Uplift (N <= 0): flatSliderBearing drops its shear, as ours,
  but the massless slider node is then held only by the element's DBL_EPSILON-scaled stiffness and
  the hanger pushes instead of pulling, so cases with uplift are not in the comparison (the run
  reports the minimum N).

**Time step and hinge rigidity** (measured on Kobe with the case bridge of
:mod:`fpb_env.bench.opensees_cases`, ours at dt = 0.005 s as the yardstick). A step Newton does not
converge in is retried (``_analyze``). With a near-rigid hinge (rigidity 1e4, E0 =
6.6e13 N m/rad) the results depend on the step: peak pier drift -5.7 % at dt (44 retried steps),
-0.01 % at dt / 2 (8), -4.2 % at dt / 4 (173): not converged. With ``OPENSEES_HINGE_RIGIDITY`` =
1e2 (E0 = 6.6e11 N m/rad) OpenSees at dt / 2, dt / 4 and dt / 8 agrees with itself within 0.03 %
(Kobe with vertical input: 3, 0, 0 retried steps), while at dt itself it is still off (drift -5.9 %,
sliding +14 %, 37 retried steps): hence ``OPENSEES_SUBSTEPS`` = 2 (OpenSees steps of dt / 2,
recorded every dt). That hinge's compliance h^2 / E0 is 0.75 % of the cantilever's flexibility
h^3 / 3EI; it shows as +0.2 % peak drift (Kobe, horizontal). A softer slider (yield_disp 1e-4 m
instead of 1e-5) would add 7 % flexibility to the stuck pier (-4.6 % drift).

Units SI. Needs openseespy (``pip install "openseespy>=3.7.1.2,<3.8"``).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import BridgeSpec, GroundMotion
from fpb_env.model.assembly import bearing_loads

from .opensees_analysis import static_loads, transient
from .opensees_model import OPENSEES_YIELD_DISP, _os_ground_load, os_deck

HANGER_AXIAL_STIFFNESS = 1e13  # [N/m] EA/L of the pendulum hanger (as the bearing's axial spring)
OPENSEES_HINGE_RIGIDITY = 1e2  # [-] E0 of the hinge's ElasticPP over the pier's base rotational stiffness 4EI/h
OPENSEES_SUBSTEPS = 2  # OpenSees steps per step of ours (see the module docstring)


def hinge_parameters(spec: BridgeSpec, model=None) -> list[tuple[float, float] | None]:
    """(M_y [N m], k_theta [N m/rad]) of each pier's hinge (None: a fixed base).

    M_y is the capacity of our hinge friction element (``normal_load``), so both models yield at the
    same moment however the :class:`~fpb_env.model.hinge.PierHinge` was given; k_theta is
    :meth:`~fpb_env.model.hinge.PierHinge.spring_stiffness` (alpha / (1 - alpha) 3 E I / h).
    """
    hinges = getattr(spec, "pier_hinges", None)
    if hinges is None:
        return [None] * spec.n_piers
    model = fpb_env.assemble(spec) if model is None else model
    ei = spec.pier.elastic_modulus * spec.pier.inertia
    out: list[tuple[float, float] | None] = []
    for i, hg in enumerate(hinges):
        if hg is None:
            out.append(None)
            continue
        if hg.n_sliders != 1:
            raise ValueError(f"pier {i + 1}: Iwan hinges (n_sliders={hg.n_sliders}) are not in the OpenSees comparison")
        m_y = float(model.friction[model.hinge_of_pier[i]].normal_load)
        out.append((m_y, hg.spring_stiffness(float(spec.pier_heights[i]), ei)))
    return out


def _friction_model(ops, tag: int, fr) -> float:
    """Define OpenSees frictionModel ``tag`` for our law ``fr``; returns its breakaway mu (at v = 0)."""
    name = type(fr).__name__
    if name == "VelPressureDepFriction":
        ops.frictionModel("VelPressureDep", tag, fr.mu_slow, fr.mu_fast0, fr.contact_area, fr.delta_mu, fr.alpha,
                          fr.rate)  # fmt: skip
        return float(fr.mu_slow)
    if name in ("MokhaFriction", "CoulombFriction"):
        ops.frictionModel("VelDependent", tag, fr.mu_min, fr.mu_max, fr.rate)
        return float(fr.mu_min)
    raise ValueError(f"friction law {name} is not in the OpenSees comparison")


def nonlinear_build(
    ops,
    spec: BridgeSpec,
    with_slider: bool = True,
    yield_disp: float = OPENSEES_YIELD_DISP,
    hinge_rigidity: float = OPENSEES_HINGE_RIGIDITY,
):
    """The paper mesh with pier hinges, flatSliderBearings and pendulum hangers in OpenSees.

    Returns our assembled model.

    Tags: deck nodes/elements 1.. (``os_deck``), pier bases 11.., pier tops 21.., slider nodes 31..,
    hinge nodes 41.., hanger nodes 61.. (lower) and 71.. (pivot); pier elements 11.., dashpots 21..,
    bearings 31.., hinges 41.. (ElasticPP) and 51.. (k_theta), hangers 61... ``with_slider=False``:
    no bearings (the piers alone, for the push-over).
    """
    if spec.elements_per_span != 1 or spec.elements_per_pier != 1:
        raise ValueError("the OpenSees model is the paper mesh: one element per member")
    model = fpb_env.assemble(spec)
    W = bearing_loads(spec)
    hinges = hinge_parameters(spec, model)
    xs, y_deck = os_deck(ops, spec)
    ops.geomTransf("PDelta", 2)
    pr = spec.pier
    for i, h in enumerate(spec.pier_heights):
        x = float(xs[i + 1])
        base, top, deck = 11 + i, 21 + i, 2 + i
        ops.node(base, x, y_deck - h)
        ops.fix(base, 1, 1, 1)
        start = base
        if hinges[i] is not None:
            m_y, k_theta = hinges[i]
            start = 41 + i
            ops.node(start, x, y_deck - h)
            ops.fix(start, 1, 1, 0)
            e0 = hinge_rigidity * 4.0 * pr.elastic_modulus * pr.inertia / h
            ops.uniaxialMaterial("ElasticPP", 400 + i, float(e0), float(m_y / e0))
            ops.element("zeroLength", 41 + i, base, start, "-mat", 400 + i, "-dir", 3)
            if k_theta > 0.0:
                ops.uniaxialMaterial("Elastic", 500 + i, float(k_theta))
                ops.element("zeroLength", 51 + i, base, start, "-mat", 500 + i, "-dir", 3, "-doRayleigh", 1)
        ops.node(top, x, y_deck)
        ops.fix(top, 0, 1, 0)
        ops.element("elasticBeamColumn", 11 + i, start, top, pr.area, pr.elastic_modulus, pr.inertia, 1,
                    "-mass", pr.density * pr.area, "-cMass")  # fmt: skip
        brg = spec.bearings[i]
        if brg.kind == "pinned":
            ops.equalDOF(deck, top, 1)
            continue
        if not with_slider:
            continue
        if not np.isfinite(brg.radius):
            raise ValueError("a flat slider (radius inf) is not in the nonlinear OpenSees comparison")
        slider = 31 + i
        ops.node(slider, x, y_deck)
        ops.fix(slider, 0, 0, 1)
        ops.equalDOF(deck, slider, 1)
        c = spec.damping.beta * W[i] / brg.radius  # [N s/m] beta W/R, our C = beta K's pendulum part
        if c > 0.0:
            ops.uniaxialMaterial("Elastic", 100 + i, 0.0, float(c))
            ops.element("zeroLength", 21 + i, top, deck, "-mat", 100 + i, "-dir", 1)
        mu0 = _friction_model(ops, 1 + i, brg.friction)
        ops.uniaxialMaterial("Elastic", 200 + i, 1e13)  # axial: carries N
        ops.uniaxialMaterial("Elastic", 300 + i, 0.0)  # no rotational coupling
        ops.element("flatSliderBearing", 31 + i, slider, top, 1 + i, float(mu0 * W[i] / yield_disp),
                    "-P", 200 + i, "-Mz", 300 + i, "-orient", 0.0, -1.0, 0.0, 1.0, 0.0, 0.0)  # fmt: skip
        # the pendulum N(t)/R: a linear P-Delta hanger of length R from a pivot on the pier top
        pivot, low = 71 + i, 61 + i
        ops.node(pivot, x, y_deck + float(brg.radius))
        ops.fix(pivot, 0, 1, 1)
        ops.equalDOF(top, pivot, 1)
        ops.node(low, x, y_deck)
        ops.fix(low, 0, 0, 1)
        ops.equalDOF(deck, low, 1)
        area = HANGER_AXIAL_STIFFNESS * brg.radius / pr.elastic_modulus
        ops.element("elasticBeamColumn", 61 + i, pivot, low, float(area), pr.elastic_modulus, 1e-12, 2)
    return model


def _recorders(ops, tmp: Path, n_p: int, fpb: list[int], hinged: list[int]) -> dict:
    rec = {k: tmp / f"{k}.out" for k in ("db", "dp", "vp", "n", "th")}
    for key, first in (("db", 2), ("dp", 21)):  # deck nodes over the piers, pier tops: ux
        ops.recorder("Node", "-file", str(rec[key]), "-precision", 12, "-time", "-node",
                     *[first + i for i in range(n_p)], "-dof", 1, "disp")  # fmt: skip
    ops.recorder("Element", "-file", str(rec["vp"]), "-precision", 12, "-time", "-ele", *[11 + i for i in range(n_p)],
                 "globalForce")  # fmt: skip
    if fpb:
        ops.recorder("Element", "-file", str(rec["n"]), "-precision", 12, "-time", "-ele", *[31 + i for i in fpb],
                     "basicForce")  # fmt: skip
    if hinged:
        ops.recorder("Node", "-file", str(rec["th"]), "-precision", 12, "-time", "-node", *[41 + i for i in hinged],
                     "-dof", 3, "disp")  # fmt: skip
    return rec


# the retries, in order: Newton in sub-steps, then the other algorithms with an equilibrium test
_ALGORITHMS = (("Newton",), ("ModifiedNewton", "-initial"), ("NewtonLineSearch", "-type", "Bisection"),
               ("KrylovNewton",))  # fmt: skip
UNBALANCE_TOL = 1.0  # [N, N m] NormUnbalance, the test of the non-Newton retries


def _analyze(ops, n: int, dt: float, tol: float) -> tuple[dict, bool]:
    """``n`` transient steps of ``dt`` (Newton, ``NormDispIncr tol``). A step Newton does not converge
    in (its iterates cycle between the stick/slip states of a slider and the elastic/plastic states
    of a hinge) is retried in 2, 4, ..., 64 sub-steps, still with full Newton steps; only then with
    ModifiedNewton -initial, NewtonLineSearch and KrylovNewton (in 1 or 4 sub-steps), and with the
    test ``NormUnbalance UNBALANCE_TOL``, not ``NormDispIncr``: their shortened or initial-stiffness
    increments pass ``NormDispIncr`` far from equilibrium (measured on Kobe with the case bridge and
    :func:`~fpb_env.bench.opensees_model.os_analyze`'s fallbacks: +72 % bearing sliding after 75
    such steps, against 0.1 % with sub-steps). Returns the retried steps by algorithm and whether a
    step failed anyway.
    """
    retried = {alg[0]: 0 for alg in _ALGORITHMS}
    while True:
        done = int(round(ops.getTime() / dt))
        if done >= n or ops.analyze(n - done, dt) == 0:
            return retried, False
        t_end = (int(round(ops.getTime() / dt)) + 1) * dt  # the failed step's end (the domain is at its start)
        ok = False
        for alg in _ALGORITHMS:
            ops.algorithm(*alg)
            if alg != ("Newton",):  # equilibrium, not a small increment, decides
                ops.test("NormUnbalance", UNBALANCE_TOL, 2000)
            for k in (2, 4, 8, 16, 32, 64) if alg == ("Newton",) else (1, 4):
                m = int(round((t_end - ops.getTime()) / (dt / k)))
                if m > 0 and ops.analyze(m, dt / k) == 0:
                    ok = True
                    break
            ops.algorithm("Newton")
            ops.test("NormDispIncr", tol, 50)
            if ok:
                retried[alg[0]] += 1
                break
        if not ok:
            return retried, True


def nonlinear_run(
    ops,
    spec: BridgeSpec,
    gm: GroundMotion,
    dt: float,
    vertical: bool = True,
    yield_disp: float = OPENSEES_YIELD_DISP,
    hinge_rigidity: float = OPENSEES_HINGE_RIGIDITY,
    tol: float = 1e-10,
    substeps: int = OPENSEES_SUBSTEPS,
) -> dict:
    """One OpenSees run of ``spec`` under ``gm`` (its vertical component too, if any and ``vertical``).

    Static gravity step (-W_i on the slider nodes), then the transient (Newmark average acceleration,
    Newton, ``NormDispIncr tol``, the fallbacks of ``os_analyze``) with recorders to files. Returns
    the histories on the step grid t_k = k dt, k = 0..n (SI: ``DP``, ``DB``, ``VP`` pier base shear,
    ``MP`` pier base moment, ``N`` bearing axial force, ``TH`` hinge rotation, columns per pier), the
    wall times (``whole_s``: build to loaded results; ``core_s``: the transient) and the step counts.
    ``substeps``: OpenSees steps of ``dt / substeps``, recorded every ``dt``.
    """
    t0 = time.perf_counter()
    model = nonlinear_build(ops, spec, True, yield_disp, hinge_rigidity)
    W = bearing_loads(spec)
    n_p = spec.n_piers
    fpb = [i for i in range(n_p) if spec.bearings[i].kind == "fpb"]
    hinged = [i for i, hg in enumerate(hinge_parameters(spec, model)) if hg is not None]
    # W on the slider (friction N) and on the hanger (pendulum N / R) of each bearing
    static_loads(ops, {node: W[i] for i in fpb for node in (31 + i, 61 + i)})
    ops.timeSeries("Path", 2, "-dt", gm.dt, "-values", *gm.acceleration.tolist())
    _os_ground_load(ops, model, 2, 2)
    av = getattr(gm, "vertical", None) if vertical else None
    if av is not None and fpb:
        # N(t) = W (1 + a_gz / g): the extra -W a_gz / g on each slider node (positive a_gz: up)
        ops.timeSeries("Path", 3, "-dt", gm.dt, "-values", *(np.asarray(av) / spec.gravity).tolist())
        ops.pattern("Plain", 3, 3)
        for i in fpb:
            for node in (31 + i, 61 + i):
                ops.load(node, 0.0, -float(W[i]), 0.0)
    transient(ops, spec.damping.beta, tol)
    if fpb:  # no Rayleigh damping on the hangers: beta EA/L would filter N(t) (the bearings have none either)
        ops.region(1, "-ele", *[61 + i for i in fpb], "-rayleigh", 0.0, 0.0, 0.0, 0.0)
    tmp = Path(tempfile.mkdtemp(prefix="fpb_osnl_"))
    rec = _recorders(ops, tmp, n_p, fpb, hinged)
    n = int(np.floor(gm.duration / dt + 1e-9))
    t1 = time.perf_counter()
    retried_by, failed = _analyze(ops, n * substeps, dt / substeps, tol)
    t2 = time.perf_counter()
    ops.wipe()  # closes the recorders

    def load(k, cols):
        if not rec[k].exists():
            return np.zeros((1, cols))
        a = np.loadtxt(rec[k], ndmin=2)
        k_step = a[:, 0] / dt
        on_grid = np.abs(k_step - np.round(k_step)) < 1e-6  # drop the sub-steps of a retried step
        a = a[on_grid, 1:]
        return np.vstack([np.zeros((1, a.shape[1])), a])  # the recorders start at t_1: prepend t_0 = 0

    dp, db, vp = load("dp", n_p), load("db", n_p), load("vp", 6 * n_p)
    N = np.full((len(dp), n_p), np.nan)
    if fpb:
        N[:, fpb] = -load("n", 3 * len(fpb))[:, 0::3]
        N[0, fpb] = W[fpb]
    th = np.zeros((len(dp), n_p))
    if hinged:
        th[:, hinged] = load("th", len(hinged))
    out = {
        "time": np.arange(len(dp)) * dt,
        "DP": dp,
        "DB": db,
        "VP": vp[:, 0::6],  # globalForce at the base node: the support reaction
        "MP": vp[:, 2::6],
        "N": N,
        "TH": th,
        "core_s": t2 - t1,
        "steps": n,
        "steps_recorded": len(dp) - 1,
        "retried_steps": sum(retried_by.values()),
        "retried_by": retried_by,
        "failed": failed,
    }
    for f in rec.values():
        f.unlink(missing_ok=True)
    tmp.rmdir()
    out["whole_s"] = time.perf_counter() - t0
    return out


def opensees_pushover(ops, spec: BridgeSpec, pier: int = 0, drift: float = 0.03, n: int = 300,
                      hinge_rigidity: float = OPENSEES_HINGE_RIGIDITY) -> dict:  # fmt: skip
    """Static push-over of pier ``pier`` (0-based) alone: its top pushed to ``drift`` x h in ``n``
    steps of an imposed displacement, no bearing. Returns the top displacement [m] and the lateral force
    [N] histories, and the initial / final secant-of-step stiffnesses [N/m] and the force at the
    last step, against 3 E I / h^3 and M_y / h."""
    if spec.bearings[pier].kind != "fpb":
        raise ValueError(f"the push-over needs a bearing on pier {pier + 1} (a pinned pier top moves with the deck)")
    nonlinear_build(ops, spec, with_slider=False, hinge_rigidity=hinge_rigidity)
    for k, ab in ((0, spec.left_abutment), (len(spec.spans), spec.right_abutment)):
        if ab.kind == "roller":
            ops.fix(1 + k, 1, 0, 0)  # the deck alone would float in ux
    for k in range(1, len(spec.spans)):
        ops.fix(1 + k, 1, 0, 0)
    h = float(spec.pier_heights[pier])
    top = 21 + pier
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.sp(top, 1, drift * h)  # imposed top displacement: works on the EPP plateau (zero tangent) too
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 50)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 1.0 / n)
    ops.analysis("Static")
    u, f = [0.0], [0.0]
    for _ in range(n):
        if ops.analyze(1) != 0:
            raise RuntimeError("OpenSees push-over step failed")
        ops.reactions()
        u.append(ops.nodeDisp(top, 1))
        f.append(ops.nodeReaction(top, 1))  # the force that holds the top there: the pier's lateral force
    ops.wipe()
    u_arr, f_arr = np.array(u), np.array(f)
    k = np.diff(f_arr) / np.diff(u_arr)
    return {"u": u_arr, "force": f_arr, "k_initial": float(k[0]), "k_final": float(k[-1]), "force_final": float(f[-1])}
