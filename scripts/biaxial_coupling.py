"""Coupled against uncoupled bearings on the FEMA P695 near-field pairs: the error of two 1-D bearings.

Usage::

    python scripts/biaxial_coupling.py [--out coupling.json] [--figure docs/_static/biaxial/coupling.png]
        [--set nearfield] [--incidence 0] [--limit N]

The 2-D paper bridge (``biaxial_paper_bridge("isolated")``) under each near-field pair (components
a along x, b along y at ``--incidence`` degrees, unscaled), solved by
:func:`fpb_env.biaxial.simulate_2d` twice: with the FPB's circular friction (``coupling="circular"``,
|F| <= mu N) and with each bearing as two independent 1-D friction elements (``"uncoupled"``,
|F_x|, |F_y| <= mu N each: up to sqrt(2) mu N in resultant). Per record: the peak resultant bearing
displacement (the larger of the two bearings, ``DBR``) and the peak resultant pier shear (``VPR``)
of each model, and the ratio uncoupled / coupled (< 1: the uncoupled model underestimates).
Summary: mean, min, max and the count below 1. The figure: the ratios per record and the coupled
against the uncoupled peaks.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from fpb_env.bench.common import jsonable
from fpb_env.bench.opensees_biaxial import fema_pairs


def peak(res, prefix: str) -> float:
    """The largest resultant peak ``prefix{i}`` over bearings / piers (``BiaxialResult.peaks`` units: cm, kN)."""
    pk = res.peaks()
    return max(v for k, v in pk.items() if k.startswith(prefix) and k[len(prefix):].isdigit())


def study(set_name: str = "nearfield", incidence_deg: float = 0.0, limit: int | None = None,
          dt: float = 0.005) -> dict:  # fmt: skip
    """Both models on every pair of the set; the per-record rows and the summary."""
    from fpb_env.biaxial import biaxial_paper_bridge, simulate_2d

    coupled = biaxial_paper_bridge("isolated")
    uncoupled = coupled.with_(coupling="uncoupled")
    pairs = fema_pairs(set_name)[:limit]
    rows = []
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for pair in pairs:
            rc = simulate_2d(coupled, pair, dt, incidence_deg=incidence_deg)
            ru = simulate_2d(uncoupled, pair, dt, incidence_deg=incidence_deg)
            row = {"record": pair.name, "pga_g": [float(np.abs(h).max()) / 9.80665 for h in (pair.h1, pair.h2)]}
            for key in ("DBR", "VPR"):  # [cm], [kN]
                c, u = peak(rc, key), peak(ru, key)
                row[f"{key}_coupled"], row[f"{key}_uncoupled"] = c, u
                row[f"{key}_ratio"] = u / c
            rows.append(row)
            print(f"  {pair.name:<26} DBR coupled {row['DBR_coupled']:7.2f} cm, uncoupled {row['DBR_uncoupled']:7.2f}"
                  f" cm, ratio {row['DBR_ratio']:.3f}; VPR ratio {row['VPR_ratio']:.3f}", flush=True)  # fmt: skip
    summary = {}
    for key in ("DBR", "VPR"):
        r = np.array([row[f"{key}_ratio"] for row in rows])
        summary[key] = {"mean": float(r.mean()), "min": float(r.min()), "max": float(r.max()),
                        "median": float(np.median(r)), "n_below_1": int((r < 1).sum()), "n": len(r)}  # fmt: skip
    return {"set": set_name, "incidence_deg": incidence_deg, "dt": dt, "rows": rows, "summary": summary,
            "wall_s": time.perf_counter() - t0}  # fmt: skip


def figure(out: dict, path: Path) -> None:
    """Ratios per record (left) and coupled against uncoupled peak DBR (right), as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = out["rows"]
    ratio = np.array([r["DBR_ratio"] for r in rows])
    c = np.array([r["DBR_coupled"] for r in rows])
    u = np.array([r["DBR_uncoupled"] for r in rows])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    k = np.arange(len(rows))
    a1.bar(k, ratio, color=np.where(ratio < 1, "tab:red", "tab:blue"))
    a1.axhline(1.0, color="k", lw=0.8)
    a1.set_ylim(min(0.8, ratio.min() - 0.05), max(1.1, ratio.max() + 0.05))
    a1.axhline(ratio.mean(), color="tab:gray", ls="--", lw=0.8, label=f"mean {ratio.mean():.3f}")
    a1.set_xticks(k, [r["record"].replace("p695_", "") for r in rows], rotation=90, fontsize=7)
    a1.set_ylabel("peak resultant bearing displacement,\nuncoupled / coupled [-] (red: < 1)")
    a1.set_title(f"FEMA P695 {out['set']} pairs, incidence {out['incidence_deg']:g} deg")
    a1.legend(fontsize=8)
    lim = [0, 1.05 * max(c.max(), u.max())]
    a2.plot(lim, lim, "k", lw=0.8)
    a2.scatter(c, u, s=14)
    a2.set_xlim(lim)
    a2.set_ylim(lim)
    a2.set_xlabel("coupled (circular friction) [cm]")
    a2.set_ylabel("uncoupled (two 1-D bearings) [cm]")
    a2.set_title("peak resultant bearing displacement")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    """Run the study, print the summary, write the JSON and the figure."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, help="write the results as JSON")
    p.add_argument("--figure", type=Path, default=None, help="write the figure (PNG)")
    p.add_argument("--set", default="nearfield", help="FEMA P695 set (default nearfield)")
    p.add_argument("--incidence", type=float, default=0.0, help="incidence angle of component a from x [deg]")
    p.add_argument("--limit", type=int, default=None, help="only the first N pairs")
    a = p.parse_args(argv)
    if not np.isfinite(a.incidence):
        print(f"error: --incidence must be a finite angle in degrees, got {a.incidence}", file=sys.stderr)
        return 2
    if a.limit is not None and a.limit < 1:
        print(f"error: --limit must be a positive integer, got {a.limit}", file=sys.stderr)
        return 2
    out = study(a.set, a.incidence, a.limit)
    for key, s in out["summary"].items():
        print(f"{key} uncoupled / coupled: mean {s['mean']:.3f}, median {s['median']:.3f}, min {s['min']:.3f}, "
              f"max {s['max']:.3f}; below 1 in {s['n_below_1']} of {s['n']}")  # fmt: skip
    print(f"{len(out['rows'])} pairs x 2 models in {out['wall_s']:.1f} s")
    if a.out is not None:
        a.out.write_text(json.dumps(jsonable(out), indent=1))
    if a.figure is not None:
        figure(out, a.figure)
    return 0


if __name__ == "__main__":
    sys.exit(main())
