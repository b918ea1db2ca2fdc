"""The headroom table of the bidirectional task (``fpb-env compare --headroom --task
fpb_env/FPBBridge2D-v0``): the four rows of :mod:`agents.headroom.table` on record pairs.

The same rows, intervals and verdict as the 1-D table (:func:`agents.headroom.table.headroom`),
run through :mod:`fpb_env.benchmark.batch2d` at the task's incidence angle:

* passive grid (:data:`PASSIVE_2D`) -- both devices at one level, and four settings with a
  stiffer device in one direction, so that the passive ceiling is not beaten by a causal law only
  because it is asymmetric;
* causal grid (:func:`causal_2d`) -- 1-D laws per direction (:class:`agents.control2d.PerDirection`):
  the intensity ratchet on each direction's running peak ``|ag|`` (level_ref 0.05, 0.1 x
  exponent 0.5, 1), the Lyapunov bang-bang law (high 0.05) and :class:`agents.headroom.laws.DeviceLaw`'s
  release after the strong shaking (0.05, 0.075 while shaking, then 0); and the ratchet on the
  **resultant** peak ground acceleration, both devices at one level
  (:class:`agents.control2d.ResultantRatchet`, level_ref 0.05, 0.1 x exponent 0.5, 1 at 0.3 g):
  11 laws;
* the oracle -- each pair's best passive setting of the grid.

Units: levels [-]; scores [-].
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..adaptive import IntensityRatchet
from ..compare.stats import N_BOOT, cluster_bootstrap, paired
from ..control2d import ConstantLevels, ResultantRatchet, per_direction
from ..semi_active import LyapunovBangBang
from .grids import Candidate, _product
from .laws import DeviceLaw
from .table import ROWS

PASSIVE_2D: list[Candidate] = [
    *[Candidate(ConstantLevels, {"level": lv}) for lv in (0.0, 0.025, 0.05, 0.075, 0.1, 0.15)],
    *[Candidate(ConstantLevels, {"level": a, "level_y": b}) for a, b in ((0.05, 0.025), (0.025, 0.05))],
]


def causal_2d() -> list[Candidate]:
    """The causal laws of the 2-D table (module doc)."""
    return [
        *_product(per_direction(IntensityRatchet), level_ref=(0.05, 0.1), exponent=(0.5, 1.0)),
        Candidate(per_direction(LyapunovBangBang), {"high": 0.05}),
        *_product(per_direction(DeviceLaw), signal=("ground_acc_peak",), level_ref=(0.05, 0.075), exponent=(0.0,),
                  release=(0.0,), quiet=(3.0,)),
        *_product(ResultantRatchet, level_ref=(0.05, 0.1), exponent=(0.5, 1.0), pga_ref=(0.3,)),
    ]  # fmt: skip


def headroom_2d(task: Any, train: Sequence, test: Sequence, passive: Sequence[Candidate] = PASSIVE_2D,
                causal: Sequence[Candidate] | None = None, *, cache: Any = None, n_boot: int = N_BOOT,
                log: Callable[[str], None] = print) -> dict[str, Any]:  # fmt: skip
    """The headroom table of a bidirectional ``task`` on the ``train`` and ``test`` pairs (the
    dict of :func:`agents.headroom.table.headroom`; :func:`agents.headroom.table_text` prints it)."""
    from fpb_env.benchmark.batch2d import MAX_ROWS_2D, BatchRunner2D, references_2d, specs_of

    causal = causal_2d() if causal is None else list(causal)
    if not passive or not causal:
        raise ValueError("the passive and the causal grids must not be empty")
    th = task.incidence_deg
    secs: dict[str, float] = {}
    t0 = time.perf_counter()
    refs = references_2d([*train, *test], th, conventional=False, cache=cache)
    secs["references"] = time.perf_counter() - t0
    tr_specs, te_specs = specs_of(train, th), specs_of(test, th)
    names = [s.key for s in te_specs]
    cluster = {s.key: s.pair.name for s in te_specs}
    n_eps = len(passive) * (len(tr_specs) + len(te_specs)) + len(causal) * len(te_specs)
    runner = BatchRunner2D(None, max(1, min(MAX_ROWS_2D, n_eps)))
    env = runner.env.single_env
    t0 = time.perf_counter()
    jobs = [(c.factory(env, **c.params), tr_specs + te_specs) for c in passive]
    jobs += [(c.factory(env, **c.params), te_specs) for c in causal]
    res = runner.run_many(jobs, refs)
    secs["passive and causal grids"] = time.perf_counter() - t0
    n_tr = len(tr_specs)
    pas = [(c, float(np.mean([e.score for e in eps[:n_tr]])) if n_tr else float("nan"),
            {e.record: e.score for e in eps[n_tr:]}) for c, eps in zip(passive, res, strict=False)]  # fmt: skip
    cau = [(c, {e.record: e.score for e in eps}) for c, eps in zip(causal, res[len(passive):], strict=True)]
    for c, tr, te in pas:
        log(f"  passive {c.label}: train {tr:.4f}, test {np.mean(list(te.values())):.4f}")
    for c, te in cau:
        log(f"  causal {c.label}: test {np.mean(list(te.values())):.4f}")

    def mean(d):
        return float(np.mean([d[n] for n in names]))

    a = min(pas, key=lambda r: r[1]) if n_tr else None
    b = min(pas, key=lambda r: mean(r[2]))
    c = min(cau, key=lambda r: mean(r[1]))
    oracle = {n: min(r[2][n] for r in pas) for n in names}
    choice = {n: min(pas, key=lambda r: r[2][n])[0].label for n in names}
    per = {ROWS[1]: b[2], ROWS[2]: c[1], ROWS[3]: oracle}
    settings = {ROWS[1]: b[0].describe(), ROWS[2]: c[0].describe(), ROWS[3]: "each pair's best setting of the grid"}
    if a is not None:
        per, settings = {ROWS[0]: a[2], **per}, {ROWS[0]: a[0].describe(), **settings}
    cl = {(n,): cluster[n] for n in names}

    def keyed(d):
        return {(n,): v for n, v in d.items()}

    rows = {name: {"setting": settings[name], "terms": None,
                   "score": cluster_bootstrap([d[n] for n in names], [cluster[n] for n in names], n_boot),
                   "diff_train_passive": paired(keyed(d), keyed(per[ROWS[0]]), cl, n_boot) if a else None}
            for name, d in per.items()}  # fmt: skip
    gap = paired(keyed(per[ROWS[2]]), keyed(per[ROWS[1]]), cl, n_boot)
    return {"task": task.env_id, "criterion": task.criterion, "rows": rows, "causal_minus_passive_ceiling": gap,
            "has_room": bool(gap["mean"] < 0.0 and gap["hi"] < 0.0), "per_record": per, "oracle_settings": choice,
            "passive_grid": [{"setting": r[0].describe(), "train": r[1], "test": mean(r[2])} for r in pas],
            "causal_grid": [{"setting": r[0].describe(), "test": mean(r[1])} for r in cau],
            "n_train": len(train), "n_test": len(test), "recordings": len(set(cluster.values())),
            "n_boot": int(n_boot), "seconds": secs, "incidence_deg": list(th)}  # fmt: skip
