"""Benchmark: env steps per second of one FPBBridgeEnv on one core.

Prints, for the same work (control_dt = 0.02 s, dt = 0.005 s: 4 simulation steps per env step;
random actions, the default synthetic records):

* the simulator alone (``Stepper.advance`` of 4 steps per call, the env's stepping core,
  replaying the env's records and capacity multipliers, reading the block's ``Stepper.Z``),
* the env unwrapped (``FPBBridgeEnv.step``),
* the env through ``gymnasium.make`` (OrderEnforcing, PassiveEnvChecker, TimeLimit),

and the time the env adds per step over the simulator. Each call is timed on its own, so the
median per step is given beside the mean: on a shared machine the mean includes the time
slices other processes take, the median does not. Resets are not timed. Run from the root:

    python scripts/bench_env.py [--steps 20000] [--control abutment] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import fpb_env
from fpb_env.envs import FPBBridgeEnv

IDS = {"abutment": "fpb_env/FPBBridge-v0", "friction": "fpb_env/FPBBridgeFriction-v0",
       "both": "fpb_env/FPBBridgeCombined-v0"}  # fmt: skip


def run_env(env: gym.Env, actions: np.ndarray, episodes: list | None = None) -> np.ndarray:
    """Seconds of each of ``len(actions)`` steps, resetting at episode ends (not timed).

    If ``episodes`` is a list, each episode's ground acceleration and capacity multipliers on
    the simulation grid are appended to it (for :func:`run_stepper`).
    """
    base = env.unwrapped
    clock = time.perf_counter
    times = np.empty(len(actions))
    env.reset(seed=0)
    start = 0
    for i in range(len(actions)):
        t0 = clock()
        _, _, term, trunc, _ = env.step(actions[i])
        times[i] = clock() - t0
        if term or trunc or i == len(actions) - 1:
            if episodes is not None:
                rows = (i + 1 - start) * base.substeps
                q = base.model.n_friction
                episodes.append((base._ag[: rows + 1].copy(), base._X[1 : rows + 1, -q:].copy()))
            env.reset()
            start = i + 1
    return times


def run_stepper(env: FPBBridgeEnv, episodes: list) -> np.ndarray:
    """Seconds of each ``Stepper.advance`` of ``substeps`` steps replaying the env's episodes
    (the same records and capacities: the same work), reading ``Stepper.Z`` of each block as
    any consumer of the stepper does."""
    st = env.stepper
    sub = env.substeps
    clock = time.perf_counter
    c = np.ascontiguousarray
    times = []
    for ag, cap in episodes:
        blocks = [(c(ag[k * sub + 1 : (k + 1) * sub + 1]), c(cap[k * sub : (k + 1) * sub]))
                  for k in range(cap.shape[0] // sub)]  # fmt: skip
        st.reset(ag[0])
        for g, cp in blocks:
            t0 = clock()
            st.advance(g, cp)
            _ = st.Z  # the physical states of the block (the modal path converts on access)
            times.append(clock() - t0)
    return np.array(times)


def main() -> None:
    """Parse the options, warm up (numba compilation), time and print."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--control", default="abutment", choices=sorted(IDS))
    p.add_argument("--repeats", type=int, default=5, help="best of this many runs")
    args = p.parse_args()
    env = FPBBridgeEnv(control=args.control, control_dt=0.02, dt=0.005)
    made = gym.make(IDS[args.control], control_dt=0.02, dt=0.005)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(args.steps, env.action_space.shape[0])).astype(np.float32)
    warm: list = []
    run_env(env, actions[:2000], warm)  # warm-up: numba compilation / cache load
    run_env(made, actions[:2000])
    run_stepper(env, warm)
    res = {"sim": [], "env": [], "make": []}
    for _ in range(args.repeats):
        episodes: list = []
        res["env"].append(run_env(env, actions, episodes))
        res["sim"].append(run_stepper(env, episodes))
        res["make"].append(run_env(made, actions))
    mean = {k: min(t.mean() for t in v) for k, v in res.items()}
    med = {k: min(np.median(t) for t in v) for k, v in res.items()}
    print(f"fpb_env {fpb_env.__version__}, control={args.control}, {env.substeps} simulation steps "
          f"per env step, {args.steps} steps, best of {args.repeats}")  # fmt: skip
    print(f"{'':34s}{'steps/s (mean)':>16s}{'us/step mean':>14s}{'median':>9s}")
    rows = (("simulator only (Stepper.advance)", "sim"), ("env unwrapped", "env"),
            ("env via gymnasium.make", "make"))  # fmt: skip
    for label, k in rows:
        print(f"{label:34s}{1 / mean[k]:16.0f}{1e6 * mean[k]:14.2f}{1e6 * med[k]:9.2f}")
    for label, k in rows[1:]:
        d_mean, d_med = 1e6 * (mean[k] - mean["sim"]), 1e6 * (med[k] - med["sim"])
        print(f"overhead over the simulator, {label[4:]:22s}: mean {d_mean:6.2f} us/step, "
              f"median {d_med:6.2f} us/step")  # fmt: skip


if __name__ == "__main__":
    main()
