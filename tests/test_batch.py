"""BatchStepper: N bridges at once give, bridge by bridge, the single Stepper's results."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from fpb_env import Stepper, paper_bridge
from fpb_env.motion.synthetic import kanai_tajimi
from fpb_env.sim.batch import BatchStepper

# one xdist worker runs the module (--dist loadgroup): the batch kernels (kernel.run_batch, _batch_chunk,
# ~50 s cold) compiled once, not by both workers at the same time
pytestmark = pytest.mark.xdist_group("batch")

DT = 0.005


def motions(n_bridges: int, n_steps: int, seed: int = 0) -> np.ndarray:
    """(N, n_steps + 1) ground accelerations on the step grid, one record per bridge."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_steps + 1) * DT
    return np.array([kanai_tajimi(rng, rng.uniform(0.2, 0.8), 4.0, 0.01).sample(t) for _ in range(n_bridges)])


def single(config: str, ag: np.ndarray, cap: np.ndarray, block: int) -> tuple:
    """One Stepper per bridge, ``block`` steps per advance: final z, f, status, v."""
    out = []
    for b in range(ag.shape[0]):
        st = Stepper(paper_bridge(config), DT, max_block=block)
        st.reset(ag[b, 0])
        for k in range(1, ag.shape[1], block):
            st.advance(np.ascontiguousarray(ag[b, k : k + block]), np.ascontiguousarray(cap[b, k - 1 : k - 1 + block]))
        out.append((st.z, st.f, st.status, st.v))
    return tuple(np.array(x) for x in zip(*out, strict=True))


def batched(config: str, ag: np.ndarray, cap: np.ndarray, block: int) -> BatchStepper:
    bs = BatchStepper(paper_bridge(config), DT, ag.shape[0])
    bs.reset(ag0=ag[:, 0])
    for k in range(1, ag.shape[1], block):
        bs.advance(np.ascontiguousarray(ag[:, k : k + block]), np.ascontiguousarray(cap[:, k - 1 : k - 1 + block]))
    return bs


@pytest.mark.parametrize("config", ["conventional", "isolated", "device"])
def test_batch_equals_single_bridge_by_bridge(config):
    n_b, n_steps, block = 5, 400, 4
    ag = motions(n_b, n_steps)
    q = Stepper(paper_bridge(config), DT).model.n_friction
    rng = np.random.default_rng(1)
    cap = rng.uniform(0.3, 2.0, (n_b, n_steps, q))  # each bridge its own capacity multipliers
    bs = batched(config, ag, cap, block)
    z, f, status, v = single(config, ag, cap, block)
    np.testing.assert_array_equal(bs.z, z)  # the same compiled core: bit for bit
    np.testing.assert_array_equal(bs.f, f)
    np.testing.assert_array_equal(bs.status, status)
    np.testing.assert_array_equal(bs.v, v)
    if q:
        assert (bs.iterations > 0).all()
        assert np.abs(z).max() > 0


def test_batch_thread_count_does_not_change_results():
    ag = motions(7, 200, seed=3)
    cap = np.ones((7, 200, 2))
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = batched("isolated", ag, cap, 4).z
    finally:
        numba.set_num_threads(threads)
    np.testing.assert_array_equal(batched("isolated", ag, cap, 4).z, one)


def test_batch_reset_of_some_bridges():
    ag = motions(3, 100, seed=4)
    cap = np.ones((3, 100, 2))
    bs = batched("isolated", ag, cap, 4)
    before = bs.z
    bs.reset(index=np.array([1]))
    after = bs.z
    np.testing.assert_array_equal(after[[0, 2]], before[[0, 2]])
    assert not after[1].any() and not bs.f[1].any() and not bs.status[1].any()
    assert bs.iterations[1] == 0


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "4"])
def test_batch_rejects_bad_sizes(bad):
    with pytest.raises(ValueError, match="n_bridges"):
        BatchStepper(paper_bridge("isolated"), DT, bad)
