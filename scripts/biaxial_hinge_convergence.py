"""Convergence of the 2-D constant-step solution with yielding pier hinges (``fpb_env.biaxial.
simulate_2d``, the hinge holds of ``fpb_env._compiled.biaxial_held``) to the 2-D event-driven
reference (``fpb_env.analysis.reference.biaxial.simulate_biaxial``), at 30 deg incidence.

The case (per direction, three DOFs): a pier hinge junction (mass ``m_j``, the base "rotation"
of the 1-D hinge as a translation: a rigid-plastic slider of capacity ``F_y`` to the ground,
kind ``"hinge"``), the elastic pier (a spring ``k_p``, 4e8 N/m longitudinal, 2.5e8 N/m
transverse) to the pier top (mass ``m_p``), the FPB (pendulum ``W / R`` and Mokha friction) to
the deck (mass ``m_d``). A Jenkins pier under an isolated deck, the 1-D hinge's structure with a
light DOF behind a stiff spring, small enough for the reference. Interactions:

* ``circular``: the hinge's force vector bounded by ``|F| <= F_y`` (the two hinge columns one
  pair, as the bearing's);
* ``independent``: each direction's hinge its own scalar slider.

The record: El Centro NS as h1 and a delayed (1.5 s), scaled (0.7) copy as h2, at 30 deg. For
each dt: the relative error of the peak resultant bearing sliding |u_b|, of the peak resultant
hinge force (pier shear) and of the peak hinge slip, the history error ``max_t |u_b - u_b,ref| /
max_t |u_b,ref|``, and the observed orders. Timings are not part of the output (the machine is
shared).

Usage: ``python scripts/biaxial_hinge_convergence.py --out FILE.json [--duration 10]
[--interactions circular,independent]``.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from fpb_env.analysis.reference import piecewise_linear
from fpb_env.analysis.reference.biaxial import simulate_biaxial
from fpb_env.biaxial import BiaxialModel, simulate_2d
from fpb_env.model.structural import FrictionElement, StructuralModel
from fpb_env.motion.pairs import GroundMotionPair
from fpb_env.motion.shipped import load_paper_record

G = 9.80665
DTS = (0.01, 0.005, 0.0025)
MU_MAX, MU_MIN, RATE = 0.06, 0.04, 20.0
M_J, M_P, M_D, R = 2.0e3, 2.0e5, 1.0e6, 2.0  # [kg], [kg], [kg], [m]
K_P = {"x": 4.0e8, "y": 2.5e8}  # [N/m]
F_Y = 7.0e5  # [N] the hinge's capacity (yields under this record)
THETA = 30.0  # [deg]


def _direction(k_p: float):
    """(M, C, K, B, E) of one direction: DOFs (junction, pier top, deck), columns (bearing, hinge)."""
    k_b = M_D * G / R
    K = np.array([[k_p, -k_p, 0.0], [-k_p, k_p + k_b, -k_b], [0.0, -k_b, k_b]])
    M = np.diag([M_J, M_P, M_D])
    C = 0.02 * np.sqrt(np.diag(M) * np.diag(K)) * np.eye(3)
    B = np.array([[0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]])
    return M, C, K, B, -np.diag(M)


def hinged_model(interaction: str = "circular") -> tuple[BiaxialModel, dict]:
    """The 2-D model (``BiaxialModel`` from matrices) and the reference's matrices."""
    fr = (FrictionElement("bearing1", "bearing", M_D * G, MU_MAX, MU_MIN, RATE),
          FrictionElement("hinge1", "hinge", F_Y, 1.0, 1.0, 0.0))  # fmt: skip
    mats = {d: _direction(K_P[d]) for d in "xy"}
    sm = {d: StructuralModel.from_matrices(M, K, C, B, E, fr) for d, (M, C, K, B, E) in mats.items()}
    hinge_pairs = ((1, 1),) if interaction == "circular" else ()
    model = BiaxialModel(None, sm["x"], sm["y"], ((0, 0),), "circular", hinge_pairs)
    (Mx, Cx, Kx, Bx, Ex), (My, Cy, Ky, By, Ey) = mats["x"], mats["y"]
    Z3, Z2 = np.zeros((3, 3)), np.zeros((3, 2))
    ref = {"M": np.block([[Mx, Z3], [Z3, My]]), "C": np.block([[Cx, Z3], [Z3, Cy]]),
           "K": np.block([[Kx, Z3], [Z3, Ky]]), "B": np.block([[Bx, Z2], [Z2, By]]),
           "E": np.block([[Ex[:, None], np.zeros((3, 1))], [np.zeros((3, 1)), Ey[:, None]]]),
           "W": np.array([M_D * G, F_Y] * 2), "mu_max": np.array([MU_MAX, 1.0] * 2),
           "mu_min": np.array([MU_MIN, 1.0] * 2), "a": np.array([RATE, 0.0] * 2),
           "pairs": [(0, 2), (1, 3)] if interaction == "circular" else [(0, 2)]}  # fmt: skip
    return model, ref


def record(duration: float) -> GroundMotionPair:
    """El Centro NS and a delayed, scaled copy (the pair of ``scripts/biaxial_convergence.py``)."""
    gm = load_paper_record("el_centro").truncated(duration)
    h1 = np.asarray(gm.acceleration, dtype=float)
    shift = int(round(1.5 / gm.dt))
    h2 = np.concatenate([np.zeros(shift), 0.7 * h1[:-shift]])
    return GroundMotionPair(h1, h2, gm.dt, name="el_centro + 0.7 x delayed copy")


def _measures(ub: np.ndarray, fh: np.ndarray, uh: np.ndarray) -> dict:
    """Peaks of the resultant bearing sliding, hinge force and hinge slip."""
    return {"bearing": float(np.hypot(*ub.T).max()), "hinge_force": float(np.hypot(*fh.T).max()),
            "hinge_slip": float(np.hypot(*uh.T).max())}  # fmt: skip


def _slope(dts, errs) -> tuple[list, float]:
    dts, errs = np.asarray(dts), np.maximum(np.asarray(errs), 1e-300)
    local = list(np.log(errs[:-1] / errs[1:]) / np.log(dts[:-1] / dts[1:]))
    return [float(x) for x in local], float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


def run(interaction: str, duration: float, dts=DTS) -> dict:
    """Errors of ``simulate_2d`` against the reference at each dt, and the observed orders."""
    model, ref = hinged_model(interaction)
    pair = record(duration)
    ax, ay = pair.components(THETA)
    t_rec = np.arange(len(ax)) * pair.dt
    ags = [piecewise_linear(t_rec, np.asarray(ax)), piecewise_linear(t_rec, np.asarray(ay))]
    dt_min = min(dts)
    t_eval = np.arange(int(round(duration / dt_min)) + 1) * dt_min
    r = simulate_biaxial(ref["M"], ref["C"], ref["K"], ref["B"], ref["E"], ags, duration, ref["W"], ref["mu_max"],
                         ref["mu_min"], ref["a"], pairs=ref["pairs"], t_eval=t_eval)  # fmt: skip
    u = r["q"] @ ref["B"]  # (k, 4) column displacements: bearing x, hinge x, bearing y, hinge y
    ub_ref, uh_ref, fh_ref = u[:, [0, 2]], u[:, [1, 3]], r["f"][:, [1, 3]]
    peak_ref = _measures(ub_ref, fh_ref, uh_ref)
    rows = []
    for dt in dts:
        res = simulate_2d(model, pair, dt=dt, duration=duration, incidence_deg=THETA)
        B = (model.x.friction_location, model.y.friction_location)
        ux, uy = res.x.displacement @ B[0], res.y.displacement @ B[1]
        ub, uh = np.column_stack([ux[:, 0], uy[:, 0]]), np.column_stack([ux[:, 1], uy[:, 1]])
        fh = np.column_stack([res.x.friction_force[:, 1], res.y.friction_force[:, 1]])
        peak = _measures(ub, fh, uh)
        stride = int(round(dt / dt_min))
        n = ub.shape[0]
        row = {"dt": dt, **{f"peak_{k}_error": abs(peak[k] / peak_ref[k] - 1.0) for k in peak},
               "history_error": float(np.hypot(*(ub - ub_ref[::stride][:n]).T).max() / peak_ref["bearing"]),
               "hinge_sliding_steps": int((res.x.status[:, 1] != 0).sum() + (res.y.status[:, 1] != 0).sum()),
               "peak_hinge_force_over_capacity": peak["hinge_force"] / F_Y}  # fmt: skip
        rows.append(row)
    out = {"interaction": interaction, "duration_s": duration, "incidence_deg": THETA, "dts": list(dts),
           "reference": {**peak_ref, "events": len(r["events"]), "segments": r["n_segments"]}, "rows": rows}
    for key in ("peak_bearing_error", "peak_hinge_slip_error", "history_error"):
        local, fit = _slope(dts, [rw[key] for rw in rows])
        out[f"order_{key}"] = {"successive": local, "fit": fit}
    return out


def main(argv=None) -> int:
    """Command line: run the interactions, print each, write the JSON."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="JSON file to write")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    p.add_argument("--interactions", default="circular,independent", help="comma-separated: circular, independent")
    a = p.parse_args(argv)
    if not (np.isfinite(a.duration) and 2.0 <= a.duration <= 40.0):
        print(f"error: --duration must be in [2, 40] s, got {a.duration}", file=sys.stderr)
        return 2
    kinds = [c.strip() for c in a.interactions.split(",") if c.strip()]
    if not kinds or any(k not in ("circular", "independent") for k in kinds):
        print(f"error: --interactions must name circular and/or independent, got {a.interactions!r}",
              file=sys.stderr)  # fmt: skip
        return 2
    result = {"hinge_capacity_N": F_Y, "friction": {"mu_max": MU_MAX, "mu_min": MU_MIN, "rate_s_per_m": RATE},
              "convergence": [run(k, a.duration) for k in kinds]}  # fmt: skip
    print(json.dumps(result, indent=1))
    with open(a.out, "w") as fh:
        json.dump(result, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
