"""Cold-cache order check: the vector env first, then ``BatchStepper``, then ``simulate``.

Run it in a fresh clone (no ``fpb_env/_compiled/__pycache__``) and again warm: both runs must print
the same result digest, the first after the one-line compile notice.

    python scripts/cold_cache_check.py
"""

from __future__ import annotations

import hashlib
import time

import gymnasium as gym
import numpy as np

import fpb_env
from fpb_env import BatchStepper, paper_bridge, simulate
from fpb_env.motion.synthetic import default_motion


def main() -> str:
    """Run the three front ends in that order; print and return the digest of their results."""
    h = hashlib.sha256()
    t0 = time.perf_counter()
    env = gym.make_vec("fpb_env/FPBBridge-v0", num_envs=4, vectorization_mode="vector_entry_point")
    env.reset(seed=3)
    for _ in range(50):
        obs, reward, *_ = env.step(np.full((4, 1), 0.3, dtype=np.float32))
        h.update(obs.tobytes())
        h.update(np.asarray(reward).tobytes())
    t1 = time.perf_counter()
    gm, spec = default_motion(), paper_bridge("isolated")
    bs = BatchStepper(spec, 0.005, n_bridges=3)
    bs.reset()
    ag = np.tile(gm.sample(np.arange(1, 401) * 0.005), (3, 1)) * np.array([[0.5], [1.0], [1.5]])
    bs.advance(np.ascontiguousarray(ag), np.ones((3, 400, bs.model.n_friction)))
    h.update(bs.z.tobytes())
    t2 = time.perf_counter()
    h.update(repr(sorted(simulate(spec, gm, dt=0.01).peaks().items())).encode())
    t3 = time.perf_counter()
    digest = h.hexdigest()[:16]
    print(f"digest {digest}  vector env {t1 - t0:.1f} s, batch {t2 - t1:.1f} s, simulate {t3 - t2:.1f} s "
          f"({fpb_env.__file__})")
    return digest


if __name__ == "__main__":
    main()
