"""The regularised Newmark baseline (fpb_env.sim.newmark): second-order convergence on the linear
bridge, convergence to the exact stick/slip result with friction, and the peak bookkeeping."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import fpb_env
from fpb_env import GroundMotion, paper_bridge, simulate
from fpb_env.sim.newmark import peaks_from_response, simulate_newmark

from conftest import paper_record

TABLE2 = ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "AR")


def _smooth_motion(h: float = 0.0005, T: float = 4.0) -> GroundMotion:
    """A smooth windowed two-tone ground acceleration [m/s^2] sampled finely at ``h``."""
    t = np.arange(0.0, T + h / 2, h)
    w = np.sin(np.pi * t / T) ** 2
    ag = w * (3.0 * np.sin(2 * np.pi * 1.7 * t) + 1.5 * np.sin(2 * np.pi * 4.1 * t + 0.3))
    return GroundMotion(ag, h, "smooth")


def _peak_error(pk: dict, ref: dict) -> float:
    return max(abs(pk[k] / ref[k] - 1.0) for k in TABLE2 if ref[k] > 0)


def test_linear_second_order_convergence():
    # Conventional bridge (no friction): Newmark average acceleration converges at order 2 to the
    # exact solution, with the known phase error of the dominant mode, omega t (omega dt)^2 / 12.
    gm = _smooth_motion()
    model = fpb_env.assemble(paper_bridge("conventional"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = simulate(model, gm, dt=gm.dt).displacement  # exact for the sampled record
    scale = np.abs(exact).max()
    omega1 = 2 * np.pi / fpb_env.modal_analysis(model).periods[0]
    errs = []
    for dt in (0.004, 0.002, 0.001):
        r = simulate_newmark(model, gm, dt)
        assert r["not_converged"] == 0 and np.all(
            r["iterations"][1:] == 1
        )  # linear: one Newton step
        stride = int(round(dt / gm.dt))
        e = np.abs(r["q"] - exact[::stride]).max() / scale
        assert e <= 1.5 * omega1 * gm.duration * (omega1 * dt) ** 2 / 12, dt
        errs.append(e)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(orders, 2.0, atol=0.15)


@pytest.mark.parametrize(
    "config, tol",
    [("isolated", 1e-3), ("hinged", 3e-3)],
)
@pytest.mark.parametrize(
    "reg, kw", [("elastoplastic", {"yield_disp": 1e-5}), ("tanh", {"v_eps": 1e-4})]
)
def test_friction_converges_to_exact(config, tol, reg, kw):
    # Kobe, first 10 s: the peaks approach the exact stick/slip result as dt falls (to a floor set
    # by the regularisation); the displacement history agrees too.
    kobe = paper_record("kobe")
    gm = GroundMotion(kobe.acceleration[:1001], kobe.dt, "kobe10")
    model = fpb_env.assemble(paper_bridge(config))
    ref = simulate(model, gm, dt=0.0005)
    errs = []
    for dt in (0.01, 0.005, 0.002, 0.001):
        r = simulate_newmark(model, gm, dt, reg, **kw)
        assert r["not_converged"] == 0
        errs.append(_peak_error(r["peaks"], ref.peaks()))
    assert all(b <= a * 1.05 for a, b in zip(errs, errs[1:], strict=False)), errs
    assert errs[-1] < tol and errs[-1] < errs[0] / 4, errs
    q_ref = ref.displacement[::2]
    assert np.abs(r["q"] - q_ref).max() <= 10 * tol * np.abs(q_ref).max()


def test_stiffer_elastic_branch_is_closer_to_stick():
    # Hinged bridge (bearings stuck): the elastic slip k0 = mu_min W / yield_disp is the error.
    kobe = paper_record("kobe")
    gm = GroundMotion(kobe.acceleration[:801], kobe.dt, "kobe8")
    model = fpb_env.assemble(paper_bridge("hinged"))
    ref = simulate(model, gm, dt=0.001).peaks()
    e = [
        _peak_error(simulate_newmark(model, gm, 0.001, yield_disp=u)["peaks"], ref)
        for u in (1e-4, 1e-5)
    ]
    assert e[1] < e[0] / 2


def test_peaks_match_simulation_result_keys_and_units(kobe):
    for config in ("isolated", "hinged"):
        res = simulate(paper_bridge(config), kobe, dt=0.01)
        pk = peaks_from_response(res.model, res.displacement)
        assert pk == pytest.approx(res.peaks(), rel=1e-12, abs=1e-12)
    r = simulate_newmark(paper_bridge("hinged"), GroundMotion(kobe.acceleration[:300], 0.01), 0.01)
    assert set(r["peaks"]) == set(res.peaks())
    n = r["time"].size
    assert r["q"].shape == r["qd"].shape == (n, res.model.n_dof) and r["f"].shape == (n, 2)


def test_sdof_friction_sign_and_sliding():
    # A rigid block on an FPB under a strong pulse slides, and the friction force opposes the
    # sliding velocity with the Mokha capacity.
    from conftest import sdof_fpb

    model = sdof_fpb(0.06, R=2.0, mu_min=0.04, rate=20.0, m=1000.0)
    t = np.arange(0, 3.0, 0.001)
    gm = GroundMotion(4.0 * np.sin(2 * np.pi * t) * (t < 1.0), 0.001)
    r = simulate_newmark(model, gm, 0.001, "tanh", v_eps=1e-5)
    v = r["qd"][:, 0]
    fe = model.friction[0]
    cap = fe.normal_load * (fe.mu_max - (fe.mu_max - fe.mu_min) * np.exp(-fe.rate * np.abs(v)))
    fast = np.abs(v) > 1e-3
    assert fast.sum() > 100
    np.testing.assert_allclose(r["f"][fast, 0], -cap[fast] * np.sign(v[fast]), rtol=1e-6)


def test_errors():
    gm = GroundMotion(np.zeros(10), 0.01)
    b = paper_bridge("isolated")
    with pytest.raises(ValueError, match="regularisation"):
        simulate_newmark(b, gm, 0.01, "coulomb")
    with pytest.raises(ValueError, match="dt"):
        simulate_newmark(b, gm, 0.0)
    with pytest.raises(TypeError, match="GroundMotion"):
        simulate_newmark(b, np.zeros(10), 0.01)
    with pytest.raises(ValueError, match="positive"):
        simulate_newmark(b, gm, 0.01, yield_disp=0.0)
