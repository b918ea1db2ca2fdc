"""Throughput of the native vector env and of its SB3 adapter.

For N = 1, 16, 256 and 1024 bridges (paper bridge, abutment control, control_dt = 0.02 s with
dt = 0.005 s: 4 substeps), random actions drawn beforehand:

* ``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``
  (``FPBBridgeVectorEnv``, NEXT_STEP autoreset);
* ``fpb_env.envs.sb3_vec.make_sb3_vec_env(id, N)`` (SB3 ``VecEnv`` semantics), with the full
  per-step infos and with ``step_info=False``.

Each timing is the best of ``--repeat`` windows of ``--steps`` vector steps (a window with an
episode end includes its resets); "cpu" is the process CPU time of the best wall-clock window.
Env steps/s = N x vector steps/s; bridge-steps/s = env steps/s x substeps, the simulated exact
steps. The goal is >= 5,000,000 bridge-steps/s at N = 256. The machine is shared, so the load
average is recorded. ``--episode`` also times one whole episode of every sub-env plus the step
that resets them all (the amortised rate, resets included). Run from the repository root:

    python scripts/bench_vec_env.py [--sizes 1,16,256,1024] [--steps 200] [--repeat 7]
        [--episode] [--env-ids fpb_env/FPBBridge-v0,fpb_env/FPBBridge-v1] [--out bench_vec_env.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import gymnasium as gym
import numba
import numpy as np

import fpb_env  # noqa: F401  (registers the ids)
from fpb_env._threads import openmp_wait_defaults
from fpb_env.commands.outputs import UsageError, check_output_file, fail

ENV_ID = "fpb_env/FPBBridge-v0"
GOAL = 5_000_000  # [bridge-steps/s] at N = 256


def _time(step, actions: np.ndarray, steps: int, repeat: int) -> tuple[float, float]:
    """Best wall time of ``repeat`` windows of ``steps`` calls, and that window's CPU time."""
    best, cpu = np.inf, np.inf
    k = 0
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            step(actions[k % len(actions)])
            k += 1
        wall, c = time.perf_counter() - t0, time.process_time() - c0
        if wall < best:
            best, cpu = wall, c
    return best, cpu


def bench_gymnasium(n: int, steps: int, repeat: int, episode: bool, kwargs: dict,
                    env_id: str = ENV_ID) -> dict:  # fmt: skip
    """Rates of ``gymnasium.make_vec(env_id)`` (the native vector env) with ``n`` sub-envs."""
    envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (64, *envs.action_space.shape)).astype(np.float32)
    for a in actions[:3]:  # warm-up (compiles on a cold cache)
        envs.step(a)
    wall, cpu = _time(envs.step, actions, steps, repeat)
    name = "gymnasium make_vec" + ("" if env_id == ENV_ID else f" {env_id.split('-')[-1]}")
    out = _rates(name, n, steps, wall, cpu, envs.unwrapped.substeps)
    out["env_id"] = env_id
    if episode:
        envs.reset(seed=1)
        n_ctrl = int(envs.unwrapped.get_attr("n_steps")[0])
        t0 = time.perf_counter()
        for k in range(n_ctrl + 1):  # the last step resets every sub-env (NEXT_STEP)
            envs.step(actions[k % len(actions)])
        t = time.perf_counter() - t0
        out["episode_steps"] = n_ctrl
        out["episode_bridge_steps_per_s"] = n * n_ctrl * envs.unwrapped.substeps / t
    envs.close()
    return out


def bench_sb3(n: int, steps: int, repeat: int, kwargs: dict, step_info: bool) -> dict:
    """Rates of the SB3 adapter with ``n`` sub-envs (with or without the per-step infos)."""
    from fpb_env.envs.sb3_vec import make_sb3_vec_env

    venv = make_sb3_vec_env(ENV_ID, n, seed=0, step_info=step_info, **kwargs)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (64, n, *venv.action_space.shape)).astype(np.float32)
    for a in actions[:3]:
        venv.step(a)
    wall, cpu = _time(venv.step, actions, steps, repeat)
    name = "sb3 adapter" + ("" if step_info else " (step_info=False)")
    out = _rates(name, n, steps, wall, cpu, venv.venv.substeps)
    venv.close()
    return out


def _rates(name: str, n: int, steps: int, wall: float, cpu: float, substeps: int) -> dict:
    env_steps = n * steps / wall
    return {"front_end": name, "num_envs": n, "substeps": substeps,
            "us_per_vector_step": 1e6 * wall / steps, "env_steps_per_s": env_steps,
            "bridge_steps_per_s": env_steps * substeps, "cpu_over_wall": cpu / wall,
            "bridge_steps_per_cpu_s": n * steps * substeps / cpu if cpu > 0 else float("nan")}  # fmt: skip


def main(argv: list[str] | None = None) -> dict | int:
    """The command; returns the results, or the exit status 2 for an unusable ``--out``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="1,16,256,1024", help="comma-separated N")
    p.add_argument("--steps", type=int, default=200, help="vector steps per timing window")
    p.add_argument("--repeat", type=int, default=7, help="timing windows (best is kept)")
    p.add_argument("--episode", action="store_true", help="also time whole episodes with resets")
    p.add_argument("--skip-sb3", action="store_true", help="only the Gymnasium vector env")
    p.add_argument("--env-ids", default=ENV_ID,
                   help="comma-separated ids of the Gymnasium rows (e.g. fpb_env/FPBBridge-v0,"
                        "fpb_env/FPBBridge-v1: with --episode, the v1/v0 ratio of whole episodes)")
    p.add_argument("--out", help="write the results as JSON")
    p.add_argument("--overwrite", action="store_true", help="overwrite an existing --out file")
    args = p.parse_args(argv)
    try:
        if args.out:
            check_output_file(args.out, "--out", args.overwrite)
    except UsageError as exc:
        return fail(exc)
    # Spin briefly, then sleep, between parallel regions: on a loaded machine endlessly spinning
    # OpenMP workers lose the CPU and every region waits a scheduler time slice (set before
    # numba's first parallel launch).
    openmp_wait_defaults()
    sizes = [int(s) for s in args.sizes.split(",") if s]
    kwargs = {"control_dt": 0.02, "dt": 0.005}
    rows = []
    load0 = os.getloadavg()
    for n in sizes:
        steps = max(20, min(args.steps, 200_000 // n))
        for env_id in [e for e in args.env_ids.split(",") if e]:
            rows.append(bench_gymnasium(n, steps, args.repeat, args.episode, kwargs, env_id))
        if not args.skip_sb3:
            rows.append(bench_sb3(n, steps, args.repeat, kwargs, step_info=True))
            rows.append(bench_sb3(n, steps, args.repeat, kwargs, step_info=False))
    head = (f"{'front end':32s} {'N':>5s} {'us/step':>9s} {'env-steps/s':>12s} "
            f"{'bridge-steps/s':>15s} {'cpu/wall':>8s} {'per cpu-s':>11s}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['front_end']:32s} {r['num_envs']:5d} {r['us_per_vector_step']:9.1f} "
              f"{r['env_steps_per_s']:12,.0f} {r['bridge_steps_per_s']:15,.0f} "
              f"{r['cpu_over_wall']:8.2f} {r['bridge_steps_per_cpu_s']:11,.0f}")  # fmt: skip
        if "episode_bridge_steps_per_s" in r:
            print(f"{'  whole episode incl. resets':32s} {r['num_envs']:5d} {'':9s} {'':12s} "
                  f"{r['episode_bridge_steps_per_s']:15,.0f}")  # fmt: skip
    at256 = [r for r in rows if r["num_envs"] == 256 and r["front_end"] == "gymnasium make_vec"]
    verdict = None
    if at256:
        rate = at256[0]["bridge_steps_per_s"]
        verdict = rate >= GOAL
        print(f"\ngoal >= {GOAL:,} bridge-steps/s at N = 256: {'MET' if verdict else 'NOT met'} "
              f"({rate:,.0f})")  # fmt: skip
    for n in sizes:  # issue 11: v1 whole episodes (resets and references included) >= 1/3 of v0
        ep = {r["env_id"]: r.get("episode_bridge_steps_per_s") for r in rows
              if r["num_envs"] == n and "env_id" in r}  # fmt: skip
        v0, v1 = ep.get(ENV_ID), ep.get("fpb_env/FPBBridge-v1")
        if v0 and v1:
            print(f"whole episodes at N = {n}: v1 / v0 = {v1 / v0:.3f} (goal >= 1/3: "
                  f"{'MET' if v1 / v0 >= 1 / 3 else 'NOT met'})")  # fmt: skip
    load1 = os.getloadavg()
    print(f"load average {load0[0]:.2f} -> {load1[0]:.2f} on {os.cpu_count()} CPUs; numba "
          f"{numba.__version__}, {numba.get_num_threads()} threads, layer "
          f"{numba.threading_layer()}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, "
          f"GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT')}")  # fmt: skip
    result = {"rows": rows, "goal_bridge_steps_per_s": GOAL, "goal_met_at_256": verdict,
              "loadavg_before": load0, "loadavg_after": load1, "cpus": os.cpu_count(),
              "numba": numba.__version__, "numba_threads": numba.get_num_threads(),
              "threading_layer": numba.threading_layer(),
              "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
              "python": platform.python_version(), "machine": platform.machine(),
              "env_id": ENV_ID, "kwargs": kwargs}  # fmt: skip
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(result, fh, indent=2)
    return result


if __name__ == "__main__":
    main()
