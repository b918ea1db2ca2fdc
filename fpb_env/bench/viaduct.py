"""Section 5 of ``fpb-env bench``: step cost against n_dof and the number of bearings q."""

from __future__ import annotations

import numpy as np

import fpb_env
from fpb_env import BridgeSpec, GroundMotion, Stepper, paper_bridge

from .common import best_of


def viaduct(n_spans: int) -> BridgeSpec:
    """An n-span viaduct with one FPB per pier (as ``tests/test_assembly.py::_viaduct``)."""
    from fpb_env import Bearing
    from fpb_env.model.presets import DECK, PIER

    base = paper_bridge("isolated")
    return BridgeSpec(
        spans=(30.0,) * n_spans,
        deck=DECK,
        pier_heights=tuple(6.0 + 0.5 * i for i in range(n_spans - 1)),
        pier=PIER,
        bearings=tuple(Bearing("fpb", 0.8 + 0.1 * i, base.bearings[0].friction) for i in range(n_spans - 1)),
        damping=base.damping,
    )


def bench_viaduct(gm: GroundMotion, dt: float, spans, repeat: int) -> dict:
    """Section 5: step cost of viaducts of ``spans`` spans, modal and full paths, and the fitted exponents."""
    print(f"\n[5] viaduct scaling: {gm.name} {gm.duration:.1f} s, dt = {dt} s, exact method, best of {repeat}")
    print(f"{'spans':>5} {'n_dof':>5} {'q':>3} {'linear':>6} {'us/step':>9} {'ns/(n q)':>9} {'slip %':>7}")
    n = int(np.floor(gm.duration / dt + 1e-9))
    ag = np.ascontiguousarray(gm.sample(np.arange(1, n + 1) * dt))
    rows = []
    for s in spans:
        model = fpb_env.assemble(viaduct(s))
        for linear in ("modal", "full"):
            st = Stepper(model, dt, max_block=n, linear=linear)
            cap = np.ones((n, model.n_friction))

            def run(st=st, cap=cap):
                st.reset(0.0)
                st.advance(ag, cap)

            run()
            t = best_of(run, repeat)
            slip = float((st.S[:n] != 0).mean())
            r = {
                "spans": s,
                "n_dof": model.n_dof,
                "q": model.n_friction,
                "linear": linear,
                "us_per_step": 1e6 * t / n,
                "sliding_fraction": slip,
            }
            r["ns_per_nq"] = 1e3 * r["us_per_step"] / (model.n_dof * model.n_friction)
            rows.append(r)
            print(
                f"{s:>5} {model.n_dof:>5} {model.n_friction:>3} {linear:>6} "
                f"{r['us_per_step']:>9.3f} "
                f"{r['ns_per_nq']:>9.3f} {100 * slip:>7.1f}"
            )
    fits = {}
    for linear in ("modal", "full"):
        rr = [r for r in rows if r["linear"] == linear]
        x_n = np.log([r["n_dof"] for r in rr])
        x_nq = np.log([r["n_dof"] * r["q"] for r in rr])
        y = np.log([r["us_per_step"] for r in rr])
        p_n = float(np.polyfit(x_n, y, 1)[0])
        p_nq = float(np.polyfit(x_nq, y, 1)[0])
        # local exponent between the two largest viaducts (the asymptotic regime)
        p_top = float((y[-1] - y[-2]) / (x_nq[-1] - x_nq[-2]))
        fits[linear] = {
            "exponent_vs_n_dof": p_n,
            "exponent_vs_n_q": p_nq,
            "exponent_vs_n_q_largest_pair": p_top,
            "goal_no_worse_than_n_q": max(p_nq, p_top) <= 1.1,  # 10 % slack for timing noise
        }
        print(
            f"    {linear}: cost ~ n_dof^{p_n:.2f}; ~ (n_dof q)^{p_nq:.2f} over all sizes, "
            f"(n_dof q)^{p_top:.2f} between the two largest (goal: exponent <= 1 in n_dof q)"
        )
    return {"rows": rows, "fits": fits}
