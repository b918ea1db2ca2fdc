"""Shear balance on a rigid mass on one FPB: closed forms (free vibration, Den Hartog, 4/pi)."""

from __future__ import annotations

import numpy as np
import pytest

from fpb_env import GroundMotion, simulate

from conftest import sdof_fpb

g = 9.81


def _extrema(u):
    d = np.diff(u)
    idx = [k for k in range(1, len(u) - 1) if d[k - 1] * d[k] < 0 and abs(d[k - 1]) > 1e-7]
    return u[idx]


@pytest.mark.parametrize("method", ["exact", "paper"])
def test_free_vibration_loses_4_mu_R_per_cycle(method):
    mu, R, u0 = 0.02, 1.0, 0.51
    res = simulate(sdof_fpb(mu, R), GroundMotion(np.zeros(2), 0.01), dt=0.001, duration=40.0,
                   method=method, initial_state=[u0, 0.0])  # fmt: skip
    u = res.displacement[:, 0]
    ext = np.concatenate([[u0], _extrema(u)])
    # each half cycle is a cosine about -+mu R: the amplitude drops 2 mu R until |u| <= mu R
    n_half = int(np.ceil((u0 - mu * R) / (2 * mu * R)))
    expected = np.array([(u0 - 2 * mu * R * k) * (-1) ** k for k in range(n_half + 1)])
    ext = np.concatenate([ext, [u[-1]]])  # the last half cycle ends where it sticks for good
    assert len(ext) == len(expected)
    np.testing.assert_allclose(ext, expected, atol=2e-5)
    np.testing.assert_allclose(np.diff(np.abs(ext[:-1:2])), -4 * mu * R, atol=4e-5)  # per cycle
    assert abs(u[-1]) <= mu * R and res.stuck[-1, 0]
    assert np.ptp(u[-2000:]) < 1e-7  # it has stopped (a stuck step holds v = 0 at its ends)


@pytest.mark.parametrize("ratio", [2.0, 3.0])
def test_den_hartog_steady_state(ratio):
    # U/(mu g) = ratio at Omega/omega = 0.6: continuous sliding, Den Hartog (1931) exact amplitude
    mu, R = 0.1, 1.0
    w = np.sqrt(g / R)
    r, U = 0.6, ratio * mu * g
    Om = r * w
    T = 2 * np.pi / Om
    dt = 0.002
    t = np.arange(0, 40 * T, dt)
    res = simulate(sdof_fpb(mu, R), GroundMotion(U * np.sin(Om * t), dt), dt=dt)
    u = res.displacement[:, 0]
    X = np.max(np.abs(u[res.time > res.time[-1] - 5 * T])) / (U / w**2)
    V = np.sin(np.pi / r) / (r * (1 + np.cos(np.pi / r)))
    den_hartog = np.sqrt(1 / (1 - r**2) ** 2 - (1 / ratio) ** 2 * V**2)
    assert X == pytest.approx(den_hartog, rel=0.01)


@pytest.mark.parametrize(("ratio", "bounded"), [(1.2, True), (1.5, False)])
def test_resonance_4_over_pi_threshold(ratio, bounded):
    mu, R = 0.1, 1.0
    w = np.sqrt(g / R)
    T = 2 * np.pi / w
    dt = 0.005
    t = np.arange(0, 60 * T, dt)
    res = simulate(sdof_fpb(mu, R), GroundMotion(ratio * mu * g * np.sin(w * t), dt), dt=dt)
    u = np.abs(res.displacement[:, 0])
    amps = [u[(res.time >= k * 10 * T) & (res.time < (k + 1) * 10 * T)].max() for k in range(6)]
    growth = np.diff(amps)
    if bounded:
        assert amps[-1] < 1.05 * amps[1]
    else:
        # grows linearly: energy pi F0 X in, 4 Ff X out per cycle -> dX = (pi F0 - 4 Ff) / k
        assert np.all(growth > 0) and amps[-1] > 4 * amps[0]
        per_cycle = np.mean(growth[1:]) / 10
        assert per_cycle == pytest.approx((np.pi * ratio - 4) * mu * g / w**2, rel=0.02)


@pytest.mark.parametrize("method", ["exact", "paper"])
def test_friction_force_is_capacity_when_sliding(method):
    mu, R = 0.1, 1.0
    w = np.sqrt(g / R)
    dt = 0.01
    t = np.arange(0, 30, dt)
    res = simulate(sdof_fpb(mu, R), GroundMotion(2 * mu * g * np.sin(0.6 * w * t), dt), dt=dt, method=method)
    f = res.friction_force[:, 0]
    sliding = res.status[:, 0] != 0
    assert sliding.sum() > 100 and (~sliding).sum() > 10
    np.testing.assert_allclose(np.abs(f[sliding]), mu * g, rtol=1e-12)  # the rectangular loop
    assert np.all(np.abs(f[~sliding]) <= mu * g * (1 + 1e-12))
    np.testing.assert_array_equal(np.sign(f[sliding]), -np.sign(res.sliding_velocity[:, 0][sliding]))


def test_mokha_capacity_follows_velocity():
    res = simulate(sdof_fpb(0.10, 1.0, mu_min=0.072, rate=20.0),
                   GroundMotion(2.0 * np.sin(2.0 * np.arange(0, 20, 0.005)), 0.005), dt=0.005)  # fmt: skip
    sl = res.status[:, 0] != 0
    v = np.abs(res.sliding_velocity[sl, 0])
    mu = 0.10 - 0.028 * np.exp(-20.0 * v)
    np.testing.assert_allclose(np.abs(res.friction_force[sl, 0]), mu * 9.81, rtol=1e-8)


@pytest.mark.parametrize("config", ["isolated", "hinged", "device"])
def test_all_stuck_fast_path_equals_the_active_set_solve(config, kobe):
    # The kernel's fast path (a step that starts all stuck tries f = K z_hat, K = -D^-1 Cv)
    # gives the active-set solution: the same run with K emptied (no fast path) agrees.
    from fpb_env import Stepper, paper_bridge
    from fpb_env.sim.simulator import _stick_gain

    n = 3000
    ag = np.ascontiguousarray(kobe.sample(np.arange(1, n + 1) * 0.005))
    runs = []
    for fast in (True, False):
        st = Stepper(paper_bridge(config), 0.005, max_block=n)
        if not fast:
            st.step_model = st.step_model._replace(K=np.zeros((0, st.step_model.K.shape[1])))
        st.reset(0.0)
        st.advance(ag, np.ones((n, st.model.n_friction)))
        runs.append((st.Z[:n].copy(), st.F[:n].copy(), st.S[:n].copy(), st.iters[:n].copy()))
    (Z1, F1, S1, it1), (Z0, F0, S0, it0) = runs
    np.testing.assert_array_equal(S1, S0)
    np.testing.assert_allclose(Z1, Z0, rtol=0, atol=1e-9 * np.abs(Z0).max())
    np.testing.assert_allclose(F1, F0, rtol=0, atol=1e-9 * np.abs(F0).max())
    assert (S1 == 0).all(axis=1).any()  # the fast path was taken
    assert _stick_gain(np.zeros((2, 2)), np.ones((2, 3))).shape == (0, 3)  # singular D: none
