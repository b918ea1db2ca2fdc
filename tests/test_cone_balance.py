"""The coupled shear balance ``cone_balance.solve_cone`` on its own: the optimality conditions on
random problems (pairs and scalars, every start), and the stuck-set cache across kernels."""

from __future__ import annotations

import numpy as np
import pytest

from fpb_env import load_paper_record
from fpb_env._compiled.biaxial_kernel import work_2d
from fpb_env._compiled.cone_balance import NEWTON_ITERS, solve_cone
from fpb_env.biaxial import Stepper2D, biaxial_paper_bridge
from fpb_env.biaxial.vertical import run_vertical

pytestmark = pytest.mark.xdist_group("biaxial")


def _problem(rng, nx=3):
    """Two directions of ``nx`` elements each; elements 0, 1 of each direction pair up (bearings),
    the last is a scalar (a device). ``D`` SPD, block diagonal over the directions."""
    q = 2 * nx
    D = np.zeros((q, q))
    for lo in (0, nx):
        M = rng.normal(size=(nx, nx))
        D[lo:lo + nx, lo:lo + nx] = M @ M.T + 0.3 * np.eye(nx)
    partner = np.full(q, -1, dtype=np.int64)
    for i in range(nx - 1):
        partner[i], partner[nx + i] = nx + i, i
    cap = np.repeat(rng.uniform(0.2, 2.0, nx), 2)  # a pair's two entries share the radius
    cap[nx - 1], cap[q - 1] = rng.uniform(0.2, 2.0, 2)
    return D, partner, cap


def _solve(D, partner, cap, vhat, status, f):
    q = D.shape[0]
    w = work_2d(q, 2)
    v, lam = np.zeros(q), np.zeros(q)
    solve_cone(vhat, D, cap, partner, status, f, v, lam, w.mask, w.cmask, w.cm, w.lu, w.piv, w.Sc, w.rhs, w.y,
               w.w, w.J, w.r, w.x, w.pl, NEWTON_ITERS, w.ok)  # fmt: skip
    return v


@pytest.mark.parametrize("seed", range(40))
def test_the_solution_meets_the_optimality_conditions(seed):
    rng = np.random.default_rng(seed)
    D, partner, cap = _problem(rng)
    q = D.shape[0]
    vhat = rng.normal(0.0, 3.0, q)
    status = rng.choice(np.array([0, 1], dtype=np.int8), q)  # any warm start
    for i in range(q):
        if partner[i] > i:
            status[partner[i]] = status[i]
    f = rng.normal(size=q)
    v = _solve(D, partner, cap, vhat, status, f)
    assert np.allclose(vhat + D @ f, v, atol=1e-9 * np.abs(vhat).max())
    tol = 1e-9 * max(1.0, np.abs(vhat).max())
    for i in range(q):
        j = partner[i]
        if 0 <= j < i:
            continue
        if j < 0:
            if status[i] == 0:
                assert abs(v[i]) <= tol and abs(f[i]) <= cap[i] * (1 + 1e-12)
            else:
                assert f[i] == status[i] * cap[i] and status[i] * v[i] <= tol
            continue
        fp, vp = np.array([f[i], f[j]]), np.array([v[i], v[j]])
        if status[i] == 0:
            assert np.abs(vp).max() <= tol and np.hypot(*fp) <= cap[i] * (1 + 1e-12)
        else:  # on the circle, against the sliding velocity
            assert abs(np.hypot(*fp) - cap[i]) <= 1e-12 * cap[i]
            assert abs(fp[0] * vp[1] - fp[1] * vp[0]) <= tol * cap[i]
            assert fp @ vp <= tol * cap[i]
    # the unique solution: every start ends at the same forces
    f2 = np.zeros(q)
    _solve(D, partner, cap, vhat, np.zeros(q, dtype=np.int8), f2)
    assert np.allclose(f, f2, rtol=0, atol=1e-9 * cap.max())


def test_the_stuck_set_cache_does_not_outlive_the_vertical_path():
    """The vertical path's D' changes every step; a plain run on the same stepper after it must
    not reuse its factorisation: it equals a fresh stepper's run bit for bit."""
    dt, n = 0.005, 1600
    a = load_paper_record("kobe").sample(np.arange(1, n + 1) * dt)
    ag = np.ascontiguousarray(np.column_stack([np.cos(0.5) * a, np.sin(0.5) * a]))
    b = biaxial_paper_bridge("isolated")
    fresh = Stepper2D(b, dt, max_block=n)
    fresh.advance(ag)
    used = Stepper2D(b, dt, max_block=n)
    m = n + 600  # the record, then 3 s of rest: the run ends stuck (the all-stuck set cached)
    agv = np.ascontiguousarray(np.vstack([[0.0, 0.0], ag, np.zeros((600, 2))]))
    run_vertical(used, np.full(m + 1, 4.9), agv, np.ones((m, used.n_friction)))  # N = 1.5 W throughout
    assert np.any(used.S[:m] != 0) and not np.any(used.S[m - 1])  # it slid, and it ends stuck
    used.reset()
    used.advance(ag)
    assert np.array_equal(used.F[:n], fresh.F[:n]) and np.array_equal(used.Z[:n], fresh.Z[:n])
