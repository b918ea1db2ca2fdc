"""Convergence of the 2-D constant-step solution (``fpb_env.biaxial.simulate_2d``) to the 2-D
event-driven reference (``fpb_env.analysis.reference.biaxial``).

Cases (both under El Centro NS as h1 and a delayed, scaled copy as h2):

* ``rigid``: a rigid mass on one FPB (R = 2 m, Mokha friction 0.06 / 0.04, rate 20 s/m);
* ``pier_deck``: one pier (top mass, a cantilever spring per direction) and a deck on one FPB,
  2 DOFs per direction, one coupled pair.

For each dt: the relative error of the peak resultant bearing sliding |u_b| and of the peak
resultant bearing force |k_b u_b + f| (pendulum plus friction), the history error
``max_t |u_b - u_b,ref| / max_t |u_b,ref|`` on the step grid, and the observed order (log-log
slope between successive dt and the least-squares slope). Also the zero-transverse check: with
h2 = 0 the 2-D reference against the 1-D reference (``simulate_event_driven``).

Usage: ``python scripts/biaxial_convergence.py --out FILE.json [--duration 15]``. Timings are not
part of the output (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from fpb_env.analysis.reference import piecewise_linear, simulate_event_driven
from fpb_env.analysis.reference.biaxial import simulate_biaxial
from fpb_env.biaxial import BiaxialModel, simulate_2d
from fpb_env.model.structural import FrictionElement, StructuralModel
from fpb_env.motion.pairs import GroundMotionPair
from fpb_env.motion.shipped import load_paper_record

G = 9.80665
DTS = (0.02, 0.01, 0.005, 0.0025, 0.00125)
MU_MAX, MU_MIN, RATE = 0.06, 0.04, 20.0


def _case(name: str):
    """(M, C, K) per direction (equal here but for the pier stiffness), B column, E, W, k_b."""
    if name == "rigid":
        m, R = 1.0e5, 2.0
        W = m * G
        k_b = W / R
        mats = {d: (np.array([[m]]), np.array([[0.02 * 2 * np.sqrt(k_b * m)]]), np.array([[k_b]])) for d in "xy"}
        return mats, np.array([1.0]), np.array([-m]), W, k_b
    m_p, m_d, R = 2.0e5, 1.0e6, 2.0
    W = m_d * G
    k_b = W / R
    mats = {}
    for d, k_p in (("x", 4.0e8), ("y", 2.5e8)):
        K = np.array([[k_p + k_b, -k_b], [-k_b, k_b]])
        M = np.diag([m_p, m_d])
        C = 0.02 * np.sqrt(np.diag(M) * np.diag(K)) * np.eye(2)
        mats[d] = (M, C, K)
    return mats, np.array([-1.0, 1.0]), -np.array([m_p, m_d]), W, k_b


def _models(name: str):
    mats, b, e, W, k_b = _case(name)
    fe = FrictionElement("bearing1", "bearing", W, MU_MAX, MU_MIN, RATE)
    sm = {d: StructuralModel.from_matrices(M, K, C, b[:, None], e, (fe,)) for d, (M, C, K) in mats.items()}
    return BiaxialModel(None, sm["x"], sm["y"], ((0, 0),), "circular"), mats, b, e, W, k_b


def _full(mats, b, e):
    """The (x, y) block-diagonal matrices of the reference, the pair's columns and E (n, 2)."""
    (Mx, Cx, Kx), (My, Cy, Ky) = mats["x"], mats["y"]
    nx = Mx.shape[0]
    Z = np.zeros((nx, nx))
    M, C, K = (np.block([[A, Z], [Z, Bm]]) for A, Bm in ((Mx, My), (Cx, Cy), (Kx, Ky)))
    B = np.zeros((2 * nx, 2))
    B[:nx, 0], B[nx:, 1] = b, b
    E = np.zeros((2 * nx, 2))
    E[:nx, 0], E[nx:, 1] = e, e
    return M, C, K, B, E


def _record(duration: float):
    gm = load_paper_record("el_centro").truncated(duration)
    h1 = np.asarray(gm.acceleration, dtype=float)
    shift = int(round(1.5 / gm.dt))
    h2 = np.concatenate([np.zeros(shift), 0.7 * h1[:-shift]])  # delayed 1.5 s, scaled 0.7
    return gm.time, h1, h2, gm.dt


def _slope(dts, errs) -> tuple[list, float]:
    dts, errs = np.asarray(dts), np.asarray(errs)
    local = list(np.log(errs[:-1] / errs[1:]) / np.log(dts[:-1] / dts[1:]))
    fit = float(np.polyfit(np.log(dts), np.log(errs), 1)[0])
    return [float(x) for x in local], fit


def run_case(name: str, duration: float) -> dict:
    """Errors of ``simulate_2d`` against the 2-D reference at each dt, and the observed orders."""
    model, mats, b, e, W, k_b = _models(name)
    M, C, K, B, E = _full(mats, b, e)
    t_rec, h1, h2, rec_dt = _record(duration)
    ags = [piecewise_linear(t_rec, h1), piecewise_linear(t_rec, h2)]
    dt_min = min(DTS)
    t_eval = np.arange(int(round(duration / dt_min)) + 1) * dt_min
    ref = simulate_biaxial(M, C, K, B, E, ags, duration, W, MU_MAX, MU_MIN, RATE, pairs=[(0, 1)], t_eval=t_eval)
    ub_ref = ref["q"] @ B  # (k, 2) bearing sliding
    fb_ref = k_b * ub_ref + ref["f"]  # bearing force on the deck side, pendulum + friction
    peak_u_ref = float(np.hypot(*ub_ref.T).max())
    peak_f_ref = float(np.hypot(*fb_ref.T).max())
    pair = GroundMotionPair(h1, h2, rec_dt, name="el_centro + 0.7 x delayed copy")
    rows = []
    for dt in DTS:
        r = simulate_2d(model, pair, dt=dt, duration=duration)
        ub = np.column_stack([r.x.displacement @ model.x.friction_location[:, 0],
                              r.y.displacement @ model.y.friction_location[:, 0]])  # fmt: skip
        fb = k_b * ub + np.column_stack([r.x.friction_force[:, 0], r.y.friction_force[:, 0]])
        stride = int(round(dt / dt_min))
        ur = ub_ref[::stride][: ub.shape[0]]
        rows.append({
            "dt": dt,
            "peak_sliding_resultant_m": float(np.hypot(*ub.T).max()),
            "peak_sliding_error": float(abs(np.hypot(*ub.T).max() / peak_u_ref - 1)),
            "peak_force_error": float(abs(np.hypot(*fb.T).max() / peak_f_ref - 1)),
            "history_error": float(np.hypot(*(ub - ur).T).max() / peak_u_ref),
        })  # fmt: skip
    out = {"case": name, "duration_s": duration, "n_dof": int(M.shape[0]),
           "reference": {"peak_sliding_resultant_m": peak_u_ref, "peak_force_resultant_N": peak_f_ref,
                         "events": len(ref["events"]), "segments": ref["n_segments"]},
           "rows": rows}  # fmt: skip
    for key in ("peak_sliding_error", "peak_force_error", "history_error"):
        errs = [max(rw[key], 1e-300) for rw in rows]
        local, fit = _slope(DTS, errs)
        out[f"order_{key}"] = {"successive": local, "fit": fit}
    return out


def zero_transverse(name: str, duration: float) -> dict:
    """The 2-D reference with h2 = 0 against the 1-D reference on the x matrices."""
    model, mats, b, e, W, k_b = _models(name)
    M, C, K, B, E = _full(mats, b, e)
    t_rec, h1, _, _ = _record(duration)
    ag = piecewise_linear(t_rec, h1)
    t_eval = np.arange(0.0, duration + 1e-12, 0.005)
    r2 = simulate_biaxial(M, C, K, B, E, [ag, lambda t: 0.0], duration, W, MU_MAX, MU_MIN, RATE, pairs=[(0, 1)],
                          t_eval=t_eval)  # fmt: skip
    Mx, Cx, Kx = mats["x"]
    r1 = simulate_event_driven(Mx, Cx, Kx, b[:, None], e, ag, duration, W, MU_MAX, MU_MIN, RATE, t_eval=t_eval)
    nx = Mx.shape[0]
    dq = float(np.abs(r2["q"][:, :nx] - r1["q"]).max() / np.abs(r1["q"]).max())
    df = float(np.abs(r2["f"][:, 0] - r1["f"][:, 0]).max() / np.abs(r1["f"][:, 0]).max())
    return {"case": name, "max_rel_displacement_difference": dq, "max_rel_force_difference": df,
            "transverse_peak_m": float(np.abs(r2["q"][:, nx:]).max()),
            "same_events": [k for _, _, k in r2["events"]] == [k for _, _, k in r1["events"]]}  # fmt: skip


def main(argv=None) -> int:
    """Command line: run the cases, print each, write the JSON."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="JSON file to write")
    p.add_argument("--duration", type=float, default=15.0, help="simulated time [s] (default 15)")
    p.add_argument("--cases", default="rigid,pier_deck", help="comma-separated: rigid, pier_deck")
    a = p.parse_args(argv)
    if not (np.isfinite(a.duration) and 2.0 <= a.duration <= 40.0):
        print(f"error: --duration must be in [2, 40] s, got {a.duration}", file=sys.stderr)
        return 2
    cases = [c.strip() for c in a.cases.split(",") if c.strip()]
    bad = [c for c in cases if c not in ("rigid", "pier_deck")]
    if bad or not cases:
        print(f"error: --cases must name rigid and/or pier_deck, got {a.cases!r}", file=sys.stderr)
        return 2
    result = {"dts": list(DTS), "friction": {"mu_max": MU_MAX, "mu_min": MU_MIN, "rate_s_per_m": RATE},
              "convergence": [], "zero_transverse": []}  # fmt: skip
    for c in cases:
        result["convergence"].append(run_case(c, a.duration))
        result["zero_transverse"].append(zero_transverse(c, a.duration))
        print(json.dumps(result["convergence"][-1], indent=1))
        print(json.dumps(result["zero_transverse"][-1], indent=1))
    with open(a.out, "w") as fh:
        json.dump(result, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
