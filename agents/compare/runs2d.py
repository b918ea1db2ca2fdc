"""The runs of the bidirectional comparison (``fpb-env compare --task fpb_env/FPBBridge2D-v0``):
the controllers, the training pairs, the tuning and the rows.

Controllers (:func:`specs_2d`), all on the env's two abutment devices:

* passive -- both devices at one constant level (the levels of :data:`LEVELS_2D`), and the best
  setting on the training pairs of the x levels :data:`LEVELS_2D` by the y levels
  :data:`LEVELS_Y_2D` (``constant_<x>_<y>`` when they differ: the best constant); the isolated
  (both at 0) and the hinged bridge (both at 1) are the references themselves (their rows are
  computed from the reference runs: ratios 1, 1, 0 for the isolated bridge exactly), and the
  conventional bridge is a baseline;
* semi-active -- the classical 1-D laws applied per direction
  (:class:`agents.control2d.PerDirection`: each device's law on its own direction's deck-end
  motion): the Lyapunov bang-bang law, Inaudi's modulated friction, the intensity ratchet (on
  each direction's running peak ``|ag|``) and clipped-optimal control on each direction's
  design model, each tuned on a small grid on the training pairs;
* non-causal -- the per-pair best of the passive levels (a bound, not a controller).

The grids are small on purpose: a 2-D episode costs several times a 1-D one (``fpb-env bench``,
section ``biaxial``), and the issue asks for a task's comparison in about 3 minutes.

Rows: as the 1-D comparison's, with the ratios of :mod:`fpb_env.benchmark.batch2d`
(``J1_iso``: peak resultant pier shear / the isolated bridge's, ``J3_iso``: peak resultant
bearing sliding / the isolated's, ``J9``: peak resultant device force / W, ``J9_hinged``: over
the hinged bridge's, ``J1_conv``: pier shear / the conventional bridge's) and ``score``.

Units: levels [-]; the laws' parameters in their units; seconds [s].
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fpb_env.benchmark.batch2d import BatchRunner2D, Episode2D, specs_of

from ..adaptive import IntensityRatchet
from ..control2d import ConstantLevels, per_direction
from ..semi_active import ClippedOptimal, LyapunovBangBang, ModulatedFriction

#: the passive levels run on the test pairs (both devices); the training grid of ``constant``
LEVELS_2D = (0.025, 0.05, 0.075, 0.1, 0.15)
#: the y device's levels of the ``constant`` training grid (with each of :data:`LEVELS_2D` in x): the
#: best passive setting need not be the same in both directions (the headroom table found
#: x 0.05, y 0.025 best on the training and the test pairs)
LEVELS_Y_2D = (0.025, 0.05)
#: the per-pair oracle's name (non-causal)
ORACLE_2D = "oracle_constant (non-causal)"


@dataclass(frozen=True)
class Spec2D:
    """One controller of the 2-D comparison: ``factory(env, **params)``, its group and its
    tuning grid (None: not tuned)."""

    name: str
    group: str
    factory: Callable[..., Any]
    params: dict = field(default_factory=dict)
    grid: dict | None = None
    quick_grid: dict | None = None


def specs_2d() -> list[Spec2D]:
    """The controllers (module doc), in the table's order."""
    levels = [Spec2D(f"constant_{lv:g}", "passive", ConstantLevels, {"level": lv}) for lv in LEVELS_2D]
    return [
        Spec2D("constant", "passive", ConstantLevels, {}, {"level": list(LEVELS_2D), "level_y": list(LEVELS_Y_2D)},
               {"level": [0.05, 0.1], "level_y": [0.05]}),
        *levels,
        Spec2D("lyapunov", "semi-active", per_direction(LyapunovBangBang), {}, {"high": [0.05, 0.1]},
               {"high": [0.1]}),
        Spec2D("modulated_friction", "semi-active", per_direction(ModulatedFriction), {}, {"gain": [0.5, 2.0]},
               {"gain": [1.0]}),
        Spec2D("intensity_ratchet", "semi-active", per_direction(IntensityRatchet), {},
               {"level_ref": [0.05, 0.1], "exponent": [0.5]}, {"level_ref": [0.1], "exponent": [0.5]}),
        Spec2D("clipped_optimal", "semi-active", per_direction(ClippedOptimal), {"mode": "continuous"},
               {"r": [3.0, 30.0], "level_max": [0.2]}, {"r": [3.0], "level_max": [0.2]}),
    ]  # fmt: skip


def synthetic_training_pairs(n: int = 8, duration: float = 20.0) -> list:
    """``n`` synthetic pairs for training: two independent Clough-Penzien components
    (``synthetic.kanai_tajimi``, 0.01 s) from seed ``1000 + i`` each, the sites and PGAs of
    the 1-D training suite (firm, soft, rock in turn; 0.2-0.6 g, each component)."""
    from fpb_env.motion.pairs import GroundMotionPair
    from fpb_env.motion.synthetic import kanai_tajimi

    sites, pgas = ("firm", "soft", "rock"), np.linspace(0.2, 0.6, n)
    out = []
    for i in range(n):
        rng, site = np.random.default_rng(1000 + i), sites[i % 3]
        name = f"train_cp_pair_{site}_{1000 + i}"
        a, b = (kanai_tajimi(rng, float(pgas[i]), duration, 0.01, site=site, name=f"{name}{c}") for c in "ab")
        out.append(GroundMotionPair.from_motions(a, b, name=name))
    return out


def _grid_points(grid: dict) -> list[dict]:
    import itertools

    keys = list(grid)
    return [dict(zip(keys, v, strict=True)) for v in itertools.product(*grid.values())]


def tune_2d(all_specs: list[Spec2D], train: list, incidence: tuple[float, ...], quick: bool, refs: dict,
            runner: BatchRunner2D, log=print) -> dict:  # fmt: skip
    """``{name: {"params", "score", "grid", "seconds"}}`` of every spec with a grid: its mean
    score on the training pairs (all grid points of all specs in one batched run)."""
    env = runner.env.single_env
    jobs, where = [], []
    for sp in all_specs:
        grid = sp.quick_grid if quick else sp.grid
        if grid is None:
            continue
        for p in _grid_points(grid):
            jobs.append((sp.factory(env, **{**sp.params, **p}), specs_of(train, incidence)))
            where.append((sp.name, p))
    t0 = time.perf_counter()
    res = runner.run_many(jobs, refs)
    secs = time.perf_counter() - t0
    out: dict[str, dict] = {}
    for (name, p), eps in zip(where, res, strict=True):
        e = out.setdefault(name, {"grid": []})
        e["grid"].append({"params": p, "score": float(np.mean([ep.score for ep in eps]))})
    for name, e in out.items():
        best = min(e["grid"], key=lambda g: g["score"])  # ties: the first point
        e.update(params=best["params"], score=best["score"], seconds=secs * len(e["grid"]) / len(jobs))
        log(f"tuned {name:<22} {json.dumps(best['params']):<40} train score {best['score']:.4f} "
            f"({len(e['grid'])} points)")
    return out


def runs_2d(all_specs: list[Spec2D], tuned: dict) -> tuple[list[tuple[str, str, Any, dict]], str]:
    """``[(name, group, factory, params)]`` of the test runs with their tuned parameters, and the
    best constant's name (the swept level equal to the tuned one, else ``constant_<level>``)."""
    runs, best = [], "isolated"
    p = tuned.get("constant", {}).get("params", {})
    level = p.get("level")
    level_y = p.get("level_y", level)
    for sp in all_specs:
        if sp.name == "constant":
            continue
        runs.append((sp.name, sp.group, sp.factory, {**sp.params, **tuned.get(sp.name, {}).get("params", {})}))
        if sp.factory is ConstantLevels and level is not None and sp.params.get("level") == level == level_y:
            best = sp.name
    if level is not None and best == "isolated" and (level, level_y) != (0.0, 0.0):
        best = f"constant_{level:g}" if level == level_y else f"constant_{level:g}_{level_y:g}"
        runs.insert(0, (best, "passive", ConstantLevels, {"level": level, "level_y": level_y}))
    return runs, best


def row_2d(name: str, group: str, set_name: str, ep: Episode2D, ref: dict, seconds: float) -> dict:
    """A row of ``per_record.csv`` (module doc)."""
    conv = ref.get("conventional", {}).get("J1", math.nan)
    return {"controller": name, "group": group, "record": ep.record, "set": set_name, "seed": ep.seed,
            "pga_g": ep.pga_g, "incidence_deg": ep.incidence_deg, "J1_iso": ep.criteria["J1_iso"],
            "J3_iso": ep.criteria["J3_iso"], "J9": ep.measures["J9"], "J9_hinged": ep.criteria["J9_hinged"],
            "J1_conv": ep.measures["J1"] / conv if conv > 0 else math.nan, "score": ep.criteria["score"],
            "VPR_kN": ep.measures["J1"] / 1e3, "DBR_cm": ep.measures["J3"] / 1e-2,
            "FDR_kN": ep.peaks["FDR"],
            "steps": ep.steps, "seconds": seconds}  # fmt: skip


def reference_rows(keys: list[tuple[str, str, int | None]], refs: dict, pga_g: float | None) -> list[dict]:
    """The conventional, isolated and hinged bridges' rows from their reference runs
    (``keys``: (episode key, set, seed)); the isolated bridge scores (1 + 1 + 0) / 3 exactly."""
    from fpb_env.benchmark.batch2d import criteria_of

    out = []
    for bridge, group in (("conventional", "baseline"), ("isolated", "passive"), ("hinged", "passive")):
        for key, set_name, seed in keys:
            ref = refs[key]
            raw = ref[bridge]
            crit = criteria_of(raw, ref)
            conv = ref["conventional"]["J1"]
            out.append({"controller": bridge, "group": group, "record": key, "set": set_name, "seed": seed,
                        "pga_g": pga_g, "J1_iso": crit["J1_iso"], "J3_iso": crit["J3_iso"], "J9": raw["J9"],
                        "J9_hinged": crit["J9_hinged"], "J1_conv": raw["J1"] / conv if conv > 0 else math.nan,
                        "score": crit["score"], "VPR_kN": raw["J1"] / 1e3, "DBR_cm": raw["J3"] / 1e-2,
                        "steps": math.nan, "seconds": math.nan})  # fmt: skip
    return out


def oracle_rows(rows: list[dict]) -> list[dict]:
    """Per (record, seed), the passive level row with the lowest score (non-causal: it knows the
    record), renamed :data:`ORACLE_2D`; the isolated and the hinged bridges count as levels 0, 1."""
    best: dict[tuple, dict] = {}
    for r in rows:
        if r["group"] != "passive":
            continue
        k = (r["record"], r["seed"])
        if k not in best or r["score"] < best[k]["score"]:
            best[k] = r
    return [{**r, "controller": ORACLE_2D, "group": "non-causal", "level_of": r["controller"]}
            for r in best.values()]  # fmt: skip
