"""Exact discretisation (eq. 15): Van Loan blocks vs the paper's closed forms and references."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fpb_env
from fpb_env import continuous_system, discretize, paper_bridge
from fpb_env.sim.state_space import paper_closed_form

from conftest import sdof_fpb


@pytest.mark.parametrize("config", ["conventional", "isolated", "hinged"])
@pytest.mark.parametrize("dt", [0.002, 0.01, 0.02])
def test_augmented_equals_paper_closed_form(config, dt):
    sys = continuous_system(fpb_env.assemble(paper_bridge(config)))
    a, b = discretize(sys, dt), paper_closed_form(sys, dt)
    for name in ("A", "B0", "B1", "E0", "E1"):
        X, Y = getattr(a, name), getattr(b, name)
        if X.size:
            np.testing.assert_allclose(X, Y, rtol=1e-6, atol=1e-9 * np.abs(Y).max(), err_msg=name)


def test_flat_slider_singular_A_closed_form():
    # rigid mass on a flat slider: A* singular; loads linear in the step
    m, dt = 2.0, 0.01
    sys = continuous_system(sdof_fpb(0.05, R=math.inf, m=m))
    assert np.linalg.matrix_rank(sys.A) < 2
    d = discretize(sys, dt)
    np.testing.assert_allclose(d.A, [[1.0, dt], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(d.B0[:, 0], [dt**2 / (3 * m), dt / (2 * m)], rtol=1e-12)
    np.testing.assert_allclose(d.B1[:, 0], [dt**2 / (6 * m), dt / (2 * m)], rtol=1e-12)


def test_discrete_matches_ode_with_linear_loads():
    model = fpb_env.assemble(paper_bridge("isolated"))
    sys = continuous_system(model)
    dt = 0.01
    d = discretize(sys, dt)
    rng = np.random.default_rng(1)
    z0 = rng.normal(size=sys.A.shape[0]) * 1e-3
    f0, f1 = rng.normal(size=2) * 1e5, rng.normal(size=2) * 1e5
    w0, w1 = 2.0, -3.0

    def rhs(t, z):
        s = t / dt
        return sys.A @ z + sys.B_f @ ((1 - s) * f0 + s * f1) + sys.B_g * ((1 - s) * w0 + s * w1)

    ref = solve_ivp(rhs, (0, dt), z0, method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    z1 = d.A @ z0 + d.B0 @ f0 + d.B1 @ f1 + d.E0 * w0 + d.E1 * w1
    np.testing.assert_allclose(z1, ref, rtol=1e-7, atol=1e-10 * np.abs(ref).max())


def test_bad_dt():
    sys = continuous_system(fpb_env.assemble(paper_bridge("isolated")))
    for dt in (0.0, -0.01, float("nan")):
        with pytest.raises(ValueError, match="dt"):
            discretize(sys, dt)
