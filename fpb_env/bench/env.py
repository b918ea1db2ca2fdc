"""Section 4 of ``fpb-env bench``: env steps per second through ``make_vec`` and the SB3 adapter."""

from __future__ import annotations

import numpy as np


def bench_vector_env(sizes, quick: bool, repeat: int) -> dict:
    """Env steps per second through ``gymnasium.make_vec(..., vectorization_mode=
    "vector_entry_point")`` (``FPBBridgeVectorEnv``) and through the SB3 adapter (with and
    without the per-step infos), as :mod:`fpb_env.bench.vec_env` times them: default env
    arguments (control_dt 0.02 s, dt 0.005 s: 4 exact steps per env step), random actions, the
    reset outside the timed windows (a window with an episode end includes its autoresets);
    plus, for make_vec, one whole episode of every sub-env and the step that resets them all.
    Any failure is reported as ``{"skipped": reason}``."""
    from . import vec_env as bv
    print(f"\n[4] vector env through make_vec and the SB3 adapter, random actions, best of {repeat}")
    print(f"{'front end':32s} {'N':>5s} {'us/step':>9s} {'env-steps/s':>12s} {'bridge-steps/s':>15s}")
    rows = []
    kwargs = {"control_dt": 0.02, "dt": 0.005}
    try:
        for N in sizes:
            steps = int(np.clip((2e3 if quick else 1e5) / N, 20, 200))
            runs = [bv.bench_gymnasium(N, steps, repeat, not quick, kwargs)]
            if not quick:
                runs += [bv.bench_sb3(N, steps, repeat, kwargs, step_info=si) for si in (True, False)]
            for r in runs:
                rows.append(r)
                print(f"{r['front_end']:32s} {N:5d} {r['us_per_vector_step']:9.1f} "
                      f"{r['env_steps_per_s']:12,.0f} {r['bridge_steps_per_s']:15,.0f}")  # fmt: skip
                if "episode_bridge_steps_per_s" in r:
                    print(f"{'  whole episode incl. resets':32s} {N:5d} {'':9s} {'':12s} "
                          f"{r['episode_bridge_steps_per_s']:15,.0f}")  # fmt: skip
    except Exception as exc:  # noqa: BLE001  (an optional front end may be missing)
        return {"skipped": f"vector env benchmark failed: {type(exc).__name__}: {exc}", "rows": rows}
    at256 = [r["bridge_steps_per_s"] for r in rows if r["num_envs"] == 256 and "make_vec" in r["front_end"]]
    if at256:
        ok = at256[0] >= 5e6
        print(f"    goal >= 5,000,000 bridge-steps/s at N = 256 through make_vec: "
              f"{'met' if ok else 'NOT met'} ({at256[0]:,.0f})")  # fmt: skip
    return {"rows": rows}
