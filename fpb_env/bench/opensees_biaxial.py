"""The OpenSees 3-D side by side of the bidirectional model (``fpb-env bench``, section "opensees-3d").

OpenSees (:mod:`fpb_env.bench.opensees_3d`, ``singleFPBearing``: the circular friction surface
with return mapping) against ours (:func:`fpb_env.biaxial.simulate_2d`) at dt = 0.005 s, two
kinds of case:

- **Rigid mass on one bearing** under a 3-component record: the paper's bearing (W = 3850 kN, R =
  0.778 m, the Mokha law mu 0.0281-0.0374, rate 13.5 s/m), no damping, the FEMA P695 far-field
  pair ``RIGID_MASS_PAIR`` (components a, b) and the synthetic vertical of component a
  (:func:`fpb_env.motion.vertical.synthetic_vertical`, seed 0: the FEMA sets have no vertical), so
  N(t) = W (1 + a_gz/g) in both models. Ours: a :class:`~fpb_env.biaxial.BiaxialModel` of two
  one-DOF models (``StructuralModel.from_matrices``) whose bearing is one coupled pair.
- **The bridge**: ``biaxial_paper_bridge("isolated")`` under the three far-field pairs
  ``BRIDGE_PAIRS`` (the records of the 1-D comparison, :mod:`fpb_env.bench.opensees_cases`),
  component a along x, b along y (incidence 0), unscaled, no vertical.

Figures per case: the peak resultant bearing displacement (sliding, deck minus pier top) ``DBR``
[cm] and the peak resultant pier base shear ``VPR`` [kN] (for the rigid mass: the bearing force on
the mass), per bearing / pier, and their relative deviation OpenSees / ours - 1; the case's
largest |deviation| (goal 3 %). Also the peaks of each direction, for information.

The pendulum: ``singleFPBearing``'s own pendulum force is the large-displacement one (its normal
force is ``N = W + q . u / R``, its radii ``sqrt(R^2 - u_other^2)``), while ours (the paper's) is
linear, W u / R. The comparison therefore runs OpenSees with ``pendulum="spring"`` (the element's
radius 1e6 R, so it contributes only the circular friction with N = W, beside a linear W/R
spring): the same model as ours. ``pendulum="element"`` is the published element as it is;
the difference between the two is a model difference of order (F/W)(u/R) (measured in the docs).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from fpb_env.units import STANDARD_GRAVITY

from .opensees_3d import bridge_checks, bridge_run
from .opensees_rigid_mass import rigid_mass_run

DT = 0.005  # [s]
SUBSTEPS = 2  # OpenSees steps per step of ours (dt / 2: its peaks move < 0.3 % from dt)
PENDULUM = "spring"
GOAL = 0.03
BRIDGE_PAIRS = ("p695_farfield_01", "p695_farfield_03", "p695_farfield_14")
RIGID_MASS_PAIR = "p695_farfield_14"
RIGID_MASS_WEIGHT = 3.85e6  # [N] the paper's bearing load
QUICK_S = 10.0  # [s] the --quick record length


def fema_pairs(set_name: str = "nearfield") -> list:
    """Every pair of a FEMA P695 set (components a, b; ``fpb_env.motion.pair_loading.load_fema_p695_pairs``)."""
    from fpb_env.motion.pair_loading import load_fema_p695_pairs

    return list(load_fema_p695_pairs(set_name))


def fema_pair(name: str, set_name: str = "farfield"):
    """The FEMA P695 pair ``name`` (e.g. ``"p695_farfield_01"``: components a, b)."""
    by_name = {p.name: p for p in fema_pairs(set_name)}
    if name not in by_name:
        raise ValueError(f"no FEMA P695 {set_name} pair named {name!r}")
    return by_name[name]


def _truncated(pair, seconds: float | None):
    return pair if seconds is None else pair.truncated(seconds)


def rigid_mass_model(mass: float, radius: float, friction):
    """Ours: the rigid mass on one bearing as a :class:`~fpb_env.biaxial.BiaxialModel` (one DOF per
    direction, the bearing one coupled pair; no damping)."""
    from fpb_env.biaxial import BiaxialModel
    from fpb_env.model.friction import at_bearing
    from fpb_env.model.structural import FrictionElement, StructuralModel

    W = mass * STANDARD_GRAVITY
    law, mu_max, mu_min = at_bearing(friction, W)
    elem = FrictionElement("bearing1", "bearing", W, mu_max, mu_min, law.rate, law)
    one = StructuralModel.from_matrices([[mass]], [[W / radius]], [[0.0]], [[1.0]], [-mass], (elem,))
    return BiaxialModel(None, one, one, ((0, 0),), "circular")


def _dev(os_v: np.ndarray, ours_v: np.ndarray) -> list[float]:
    return [float(a / b - 1.0) for a, b in zip(os_v, ours_v, strict=True)]


def _peaks_2d(h: np.ndarray) -> np.ndarray:
    """Peak resultant over time of (n, k, 2) histories: (k,)."""
    return np.hypot(h[..., 0], h[..., 1]).max(axis=0)


def compare_rigid_mass(ops, quick: bool = False, dt: float = DT, substeps: int = SUBSTEPS,
                       pendulum: str = PENDULUM) -> dict:  # fmt: skip
    """The rigid-mass case: OpenSees and ours, the figures and deviations."""
    from fpb_env import paper_bridge
    from fpb_env.biaxial import simulate_2d
    from fpb_env.motion.vertical import synthetic_vertical

    brg = paper_bridge("isolated").bearings[0]
    mass = RIGID_MASS_WEIGHT / STANDARD_GRAVITY
    pair = _truncated(fema_pair(RIGID_MASS_PAIR), QUICK_S if quick else None)
    av = synthetic_vertical(pair.component(0), seed=0).vertical
    pair_v = type(pair)(pair.h1, pair.h2, pair.dt, name=pair.name, metadata=pair.metadata, vertical=av)
    model = rigid_mass_model(mass, brg.radius, brg.friction)
    vertical_skipped = None
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            res = simulate_2d(model, pair_v, dt, pendulum_stiffness=[RIGID_MASS_WEIGHT / brg.radius] * 2)
        except ValueError as exc:  # a 2-D core without the vertical path: both models horizontal
            if "vertical" not in str(exc):
                raise
            vertical_skipped = str(exc)
            t0 = time.perf_counter()
            res = simulate_2d(model, pair, dt)
    ours_s = time.perf_counter() - t0
    ag = np.column_stack(pair.components(0.0) if vertical_skipped else [*pair.components(0.0), av])
    n = int(np.floor(pair.duration / dt + 1e-9))
    os_ = rigid_mass_run(ops, mass, brg.radius, brg.friction, ag, pair.dt, dt, n, substeps=substeps,
                         pendulum=pendulum)  # fmt: skip
    m = min(len(os_["u"]), len(res.time))
    u_ours = np.column_stack([res.x.displacement[:m, 0], res.y.displacement[:m, 0]])

    def column(r, varying: bool):  # friction, and (varying) the vertical path's pendulum part (N - W) u / R
        h = 0.0 if (r.vertical is None or not varying) else r.vertical.pendulum_force[:m, 0]
        return r.friction_force[:m, 0] + h

    # the bearing force on the mass: that, and the pendulum's constant part W u / R (in K). The
    # force compared is friction + W u / R, what OpenSees's "spring" pendulum (a linear W/R spring
    # beside the friction-only element) can carry; ours also has the part (N - W) u / R of the
    # pendulum that follows N(t), reported beside it ("VPR_with_varying_pendulum")
    kw = RIGID_MASS_WEIGHT / brg.radius
    f_ours = np.column_stack([column(res.x, False), column(res.y, False)]) - kw * u_ours
    f_full = np.column_stack([column(res.x, True), column(res.y, True)]) - kw * u_ours
    ours = {"DBR": [float(np.hypot(*u_ours.T).max()) * 100], "VPR": [float(np.hypot(*f_ours.T).max()) / 1e3],
            "VPR_with_varying_pendulum": [float(np.hypot(*f_full.T).max()) / 1e3],
            "DB_x": float(np.abs(u_ours[:, 0]).max()) * 100, "DB_y": float(np.abs(u_ours[:, 1]).max()) * 100}
    u_os, f_os = os_["u"][:m], os_["f"][:m]
    os_f = {"DBR": [float(np.hypot(*u_os.T).max()) * 100], "VPR": [float(np.hypot(*f_os.T).max()) / 1e3],
            "DB_x": float(np.abs(u_os[:, 0]).max()) * 100, "DB_y": float(np.abs(u_os[:, 1]).max()) * 100}  # fmt: skip
    return _case("rigid mass", pair, vertical_skipped is None, ours, os_f, os_, ours_s, m - 1,
                 {"N_opensees_kN": [float(os_["N"].min()) / 1e3, float(os_["N"].max()) / 1e3],
                  "pga_v_g": float(np.abs(av).max()) / STANDARD_GRAVITY if vertical_skipped is None else 0.0,
                  "vertical_skipped": vertical_skipped})  # fmt: skip


def _case(kind: str, pair, vertical: bool, ours: dict, os_f: dict, os_run: dict, ours_s: float, steps: int,
          extra: dict | None = None) -> dict:  # fmt: skip
    dev = {k: _dev(np.array(os_f[k]), np.array(ours[k])) for k in ("DBR", "VPR")}
    largest = max(abs(d) for v in dev.values() for d in v)
    return {
        "case": kind,
        "record": pair.name,
        "vertical": vertical,
        "pga_g": [float(np.abs(pair.h1).max()) / STANDARD_GRAVITY, float(np.abs(pair.h2).max()) / STANDARD_GRAVITY],
        "duration_s": pair.duration,
        "ours": ours,
        "opensees": os_f,
        "rel_dev": dev,
        "largest_rel_dev": largest,
        "goal_met": bool(largest <= GOAL),
        "steps_compared": steps,
        "ours_simulate_s": ours_s,
        "opensees_whole_s": os_run["whole_s"],
        "opensees_retried_by": os_run["retried_by"],
        "opensees_failed": os_run["failed"],
        **(extra or {}),
    }


def compare_bridge(ops, spec, pair, dt: float = DT, substeps: int = SUBSTEPS, pendulum: str = PENDULUM) -> dict:
    """One bridge case: OpenSees and ours under ``pair`` (a along x, b along y), the figures."""
    from fpb_env.biaxial import simulate_2d

    ag = np.column_stack(pair.components(0.0))
    n = int(np.floor(pair.duration / dt + 1e-9))
    os_ = bridge_run(ops, spec, ag, pair.dt, dt, n, substeps=substeps, pendulum=pendulum)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate_2d(spec, pair, dt)
    ours_s = time.perf_counter() - t0
    m = min(len(os_["DB"]), len(res.time))
    S = os_["DB"][:m] - os_["DP"][:m]
    n_p = S.shape[1]
    os_f = {"DBR": (_peaks_2d(S) * 100).tolist(), "VPR": (_peaks_2d(os_["VP"][:m]) / 1e3).tolist()}
    ours = {"DBR": (np.abs(res.bearing_sliding_resultant[:m]).max(axis=0) * 100).tolist(),
            "VPR": (np.abs(res.pier_shear_resultant[:m]).max(axis=0) / 1e3).tolist()}  # fmt: skip
    for d, r in (("x", res.x), ("y", res.y)):
        ours[f"S_{d}"] = [float(np.abs(r.response[f"DB{i + 1}"][:m] - r.response[f"DP{i + 1}"][:m]).max()) * 100
                          for i in range(n_p)]  # fmt: skip
        ours[f"VP_{d}"] = [float(np.abs(r.response[f"VP{i + 1}"][:m]).max()) / 1e3 for i in range(n_p)]
    for j, d in enumerate("xy"):
        os_f[f"S_{d}"] = (np.abs(S[..., j]).max(axis=0) * 100).tolist()
        os_f[f"VP_{d}"] = (np.abs(os_["VP"][:m, :, j]).max(axis=0) / 1e3).tolist()
    return _case("bridge", pair, False, ours, os_f, os_, ours_s, m - 1)


def print_table(cases: list[dict]) -> None:
    """The side-by-side table: per case the peaks (ours / OpenSees) and the deviations in %."""
    print(f"    {'case':<11} {'record':<18} {'DBR ours':>9} {'DBR OS':>9} {'dev %':>7} {'VPR ours':>10} "
          f"{'VPR OS':>10} {'dev %':>7} {'largest %':>9}  OS retried")  # fmt: skip
    for c in cases:
        for i in range(len(c["ours"]["DBR"])):
            o, s, d = c["ours"], c["opensees"], c["rel_dev"]
            tag = c["case"] + ("" if len(o["DBR"]) == 1 else f" {i + 1}")
            rt = sum(c["opensees_retried_by"].values())
            print(f"    {tag:<11} {c['record']:<18} {o['DBR'][i]:>9.3f} {s['DBR'][i]:>9.3f} {100 * d['DBR'][i]:>+7.2f} "
                  f"{o['VPR'][i]:>10.1f} {s['VPR'][i]:>10.1f} {100 * d['VPR'][i]:>+7.2f} "
                  f"{100 * c['largest_rel_dev']:>9.2f}  {rt}{' FAILED' if c['opensees_failed'] else ''}")  # fmt: skip


def markdown_table(out: dict) -> str:
    """The docs' table of :func:`bench_opensees_3d`'s result (deviations in %)."""
    rows = ["| case | record | DBR ours / OS [cm] | dev | VPR ours / OS [kN] | dev | largest |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for c in out["cases"]:
        o, s, d = c["ours"], c["opensees"], c["rel_dev"]
        for i in range(len(o["DBR"])):
            tag = c["case"] + ("" if len(o["DBR"]) == 1 else f", bearing / pier {i + 1}")
            rows.append(f"| {tag} | {c['record']} | {o['DBR'][i]:.3f} / {s['DBR'][i]:.3f} | {100 * d['DBR'][i]:+.2f} | "
                        f"{o['VPR'][i]:.1f} / {s['VPR'][i]:.1f} | {100 * d['VPR'][i]:+.2f} | "
                        f"{100 * c['largest_rel_dev']:.2f} |")  # fmt: skip
    return "\n".join(rows)


def bench_opensees_3d(quick: bool = False, dt: float = DT) -> dict:
    """The section: the rigid mass, then the bridge under the three pairs (``quick``: their first
    ``QUICK_S`` s, one pair); ``{"skipped": reason}`` without openseespy or the 2-D core."""
    from .opensees_model import import_opensees

    try:
        ops = import_opensees()
        from fpb_env.biaxial import biaxial_paper_bridge, simulate_2d  # noqa: F401
        from fpb_env.motion.pair_loading import load_fema_p695_pairs  # noqa: F401
    except ImportError as exc:
        print(f"\n[3c] OpenSees 3-D: skipped ({exc})")
        return {"skipped": str(exc)}
    try:
        from fpb_env.motion.suites import load_fema_p695

        load_fema_p695("farfield")
    except ImportError as exc:
        print(f"\n[3c] OpenSees 3-D: skipped ({exc})")
        return {"skipped": str(exc)}
    import tempfile
    from pathlib import Path

    log = Path(tempfile.mkdtemp(prefix="fpb_os3d_log_")) / "opensees.log"
    ops.logFile(str(log), "-noEcho")
    print(f"\n[3c] OpenSees 3-D (singleFPBearing, pendulum {PENDULUM!r}) vs ours simulate_2d, dt = {dt} s, "
          f"OpenSees at dt / {SUBSTEPS}" + (f"; quick: the first {QUICK_S:g} s" if quick else ""))  # fmt: skip
    spec = biaxial_paper_bridge("isolated")
    checks = bridge_checks(ops, spec)
    print(f"    linear 3-D bridge: {checks['n_dof_opensees']} DOFs (ours {checks['n_dof_ours']}), periods max "
          f"rel diff {checks['periods_max_rel_diff']:.1e}, mass max rel diff "
          f"{checks['mass_max_rel_diff']:.1e}")  # fmt: skip
    cases = [compare_rigid_mass(ops, quick, dt)]
    for name in BRIDGE_PAIRS[:1] if quick else BRIDGE_PAIRS:
        cases.append(compare_bridge(ops, spec, _truncated(fema_pair(name), QUICK_S if quick else None), dt))
    print_table(cases)
    out = {
        "settings": {"dt": dt, "substeps": SUBSTEPS, "pendulum": PENDULUM, "goal": GOAL},
        "checks": checks,
        "cases": cases,
        "largest_rel_dev": {f"{c['case']}/{c['record']}": c["largest_rel_dev"] for c in cases},
        "all_goals_met": all(c["goal_met"] for c in cases),
        "opensees_log": str(log),
    }
    print(f"    goal <= {100 * GOAL:.0f} %: {'met' if out['all_goals_met'] else 'NOT met'} in "
          f"{sum(c['goal_met'] for c in cases)} of {len(cases)} cases")  # fmt: skip
    return out
