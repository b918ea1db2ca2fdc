"""Benchmark: the cost of a vector-env reset per sub-env, and of a vector step, at N = 256.

Best of ``--repeat`` resets (each of all sub-envs, synthetic records) and of ``--repeat`` windows of
20 steps. The machine may be shared: compare trees by interleaving runs.

    python scripts/bench_reset.py [--num-envs 256] [--repeat 30]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import fpb_env  # noqa: F401  (registers the ids)


def main(argv: list[str] | None = None) -> dict:
    """Print and return the best reset time per sub-env [us] and the best step time [us]."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--repeat", type=int, default=30)
    a = p.parse_args(argv)
    n = a.num_envs
    env = gym.make_vec("fpb_env/FPBBridge-v0", num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    reset = step = float("inf")
    for i in range(a.repeat):
        t = time.perf_counter()
        env.reset(seed=i)
        reset = min(reset, time.perf_counter() - t)
    act = np.full((n, 1), 0.3, np.float32)
    for _ in range(a.repeat):
        t = time.perf_counter()
        for _ in range(20):
            env.step(act)
        step = min(step, (time.perf_counter() - t) / 20)
    out = {"reset_us_per_sub_env": reset / n * 1e6, "step_us": step * 1e6, "num_envs": n}
    print(f"N = {n}: reset {out['reset_us_per_sub_env']:.1f} us per sub-env, step {out['step_us']:.1f} us")
    return out


if __name__ == "__main__":
    main()
