"""Checks of the 2-D event-driven reference (``fpb_env.analysis.reference.biaxial``) and of the
closed form of steady circular sliding (``fpb_env.analysis.reference.circular``).

The 2-D reference is checked against results that do not depend on it: the 1-D reference
(zero transverse input, and a rotated input on an isotropic bearing), the closed-form circular
orbit, an energy balance along a curved free-vibration path that ends stuck, a constant vertical
acceleration (a scaled 1-D problem), and the friction law sample by sample.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

from fpb_env.analysis.reference import piecewise_linear, simulate_event_driven
from fpb_env.analysis.reference.biaxial import simulate_biaxial
from fpb_env.analysis.reference.circular import circular_orbit

from conftest import paper_record

G = 9.81


def _zero(t):
    return 0.0


def _rigid(m=1.0, R=2.0, c=0.0):
    """A rigid mass on one FPB, DOFs (x, y): M, C, K, B, E."""
    M = np.eye(2) * m
    return M, np.eye(2) * c, np.eye(2) * m * G / R, np.eye(2), -M


def _pier_deck(m_p=2.0e5, m_d=1.0e6, k_px=4.0e8, k_py=2.5e8, R=2.0):
    """One pier (top mass m_p, cantilever stiffness per direction) and a deck on one FPB.

    DOFs (px, dx, py, dy) relative to the ground; bearing columns deck minus pier top; the
    pendulum spring W / R (W the deck's weight) between them. Returns M, C, K, B, E, W, k_b.
    """
    W = m_d * G
    k_b = W / R
    M = np.diag([m_p, m_d, m_p, m_d])
    K = np.zeros((4, 4))
    for (ip, idd), kp in (((0, 1), k_px), ((2, 3), k_py)):
        K[np.ix_([ip, idd], [ip, idd])] = [[kp + k_b, -k_b], [-k_b, k_b]]
    C = 0.02 * 2.0 * np.sqrt(np.diag(M) * np.diag(K)) * np.eye(4) * 0.5
    B = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    E = -np.array([[m_p, 0.0], [m_d, 0.0], [0.0, m_p], [0.0, m_d]])
    return M, C, K, B, E, W, k_b


@pytest.fixture(scope="module")
def el_centro():
    gm = paper_record("el_centro").truncated(8.0)
    return gm, piecewise_linear(gm.time, gm.acceleration)


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_zero_transverse_rigid_mass_equals_the_1d_reference(el_centro):
    gm, ag = el_centro
    m, R, mu = 1.0, 2.0, 0.05
    M, C, K, B, E = _rigid(m, R, c=0.02)
    t_eval = np.arange(0.0, 8.0 + 1e-12, 0.01)
    r2 = simulate_biaxial(M, C, K, B, E, [ag, _zero], 8.0, m * G, mu, mu, 0.0, pairs=[(0, 1)], t_eval=t_eval)
    r1 = simulate_event_driven([[m]], [[0.02]], [[m * G / R]], [[1.0]], [-m], ag, 8.0, m * G, mu, mu, 0.0,
                               t_eval=t_eval)  # fmt: skip
    assert len(r1["events"]) > 10
    # the 2-D reference stops a slow pair at v_small (about 1e-8 m/s here) and integrates slow
    # pairs with Radau: it agrees with the exact 1-D stops to ~1e-7 (measured), not to rounding.
    # A reversal with the needed force within ~1e-9 of the capacity may become a stick + slip.
    assert _rel(r2["q"][:, 0], r1["q"][:, 0]) < 1e-6
    assert _rel(r2["f"][:, 0], r1["f"][:, 0]) < 1e-6
    n_stick = [sum(k == "stick" for _, _, k in r["events"]) for r in (r1, r2)]
    assert n_stick[0] > 3 and abs(n_stick[1] - n_stick[0]) <= 2
    assert np.all(r2["q"][:, 1] == 0.0) and np.all(r2["f"][:, 1] == 0.0)


def test_zero_transverse_pier_deck_equals_the_1d_reference(el_centro):
    gm, ag = el_centro
    M, C, K, B, E, W, _ = _pier_deck()
    mu_max, mu_min, rate = 0.06, 0.04, 20.0
    t_eval = np.arange(0.0, 8.0 + 1e-12, 0.01)
    r2 = simulate_biaxial(M, C, K, B, E, [ag, _zero], 8.0, W, mu_max, mu_min, rate, pairs=[(0, 1)],
                          t_eval=t_eval)  # fmt: skip
    x = [0, 1]
    r1 = simulate_event_driven(M[np.ix_(x, x)], C[np.ix_(x, x)], K[np.ix_(x, x)], B[x, :1], E[x, 0], ag, 8.0,
                               W, mu_max, mu_min, rate, t_eval=t_eval)  # fmt: skip
    assert any(k == "stick" for _, _, k in r1["events"])
    assert _rel(r2["q"][:, x], r1["q"]) < 1e-6  # measured 1.3e-7 (see the rigid-mass test)
    # forces: 1.5e-4 at one sample, in the creep just after a breakaway (|v| ~ 1e-10 m/s) where the
    # slow pair's smoothed direction shortens the force by (v_reg / |v|)^2 / 2; 7e-7 elsewhere
    assert _rel(r2["f"][:, 0], r1["f"][:, 0]) < 1e-3
    creep = np.abs(r1["qd"] @ B[x, :1])[:, 0] < 1e-8
    assert _rel(r2["f"][~creep, 0], r1["f"][~creep, 0]) < 1e-5
    assert np.abs(r2["q"][:, 2:]).max() == 0.0


def test_rotated_input_on_an_isotropic_bearing_is_the_rotated_1d_solution(el_centro):
    # the motion stays on the line of the input, so every stop and breakaway of the pair happens
    # along a skew direction; velocity-dependent friction included
    gm, ag = el_centro
    m, R, mu_max, mu_min, rate = 1.0, 2.0, 0.05, 0.03, 30.0
    th = np.deg2rad(30.0)
    M, C, K, B, E = _rigid(m, R, c=0.02)
    t_eval = np.arange(0.0, 8.0 + 1e-12, 0.01)
    r2 = simulate_biaxial(M, C, K, B, E, [lambda t: np.cos(th) * ag(t), lambda t: np.sin(th) * ag(t)], 8.0,
                          m * G, mu_max, mu_min, rate, pairs=[(0, 1)], t_eval=t_eval, t_breaks=gm.time)  # fmt: skip
    r1 = simulate_event_driven([[m]], [[0.02]], [[m * G / R]], [[1.0]], [-m], ag, 8.0, m * G, mu_max, mu_min, rate,
                               t_eval=t_eval)  # fmt: skip
    d = np.array([np.cos(th), np.sin(th)])
    assert any(k == "stick" for _, _, k in r1["events"])
    assert _rel(r2["q"], r1["q"][:, :1] * d) < 1e-6  # measured 3e-8
    assert _rel(r2["f"], r1["f"][:, :1] * d) < 1e-6


def test_free_vibration_on_a_curved_path_balances_energy_and_ends_stuck():
    m, R, mu = 1.0, 2.0, 0.05
    M, C, K, B, E = _rigid(m, R)
    k, W = m * G / R, m * G
    u0, v0 = np.array([0.2, 0.0]), np.array([0.0, 0.4])
    t_eval = np.arange(0.0, 6.0 + 1e-12, 0.0005)
    r = simulate_biaxial(M, C, K, B, E, [_zero, _zero], 6.0, W, mu, mu, 0.0, pairs=[(0, 1)], q0=u0, v0=v0,
                         t_eval=t_eval)  # fmt: skip
    assert [kind for _, _, kind in r["events"]] == ["stick"]
    assert r["n_reanchors"] >= 2  # the velocity turned by more than 120 degrees before the stop
    speed = np.hypot(r["qd"][:, 0], r["qd"][:, 1])
    path = simpson(speed, x=t_eval)
    q_end = r["q"][-1]
    e0 = 0.5 * k * u0 @ u0 + 0.5 * m * v0 @ v0
    e1 = 0.5 * k * q_end @ q_end
    assert abs(e0 - e1 - mu * W * path) < 1e-7 * e0
    assert k * np.hypot(*q_end) < mu * W  # held by friction
    assert r["stuck"][-1].all() and np.abs(r["qd"][-1]).max() < 1e-12
    # sliding: the friction force is mu W against the velocity (power -mu W |v|)
    sl = speed > 1e-6
    np.testing.assert_allclose(-np.sum(r["f"][sl] * r["qd"][sl], axis=1), mu * W * speed[sl], rtol=1e-9)


def test_two_component_run_obeys_the_circular_friction_law(el_centro):
    gm, ag = el_centro
    h2 = piecewise_linear(gm.time, 0.7 * np.roll(gm.acceleration, 150))
    M, C, K, B, E, W, _ = _pier_deck()
    mu_max, mu_min, rate = 0.06, 0.04, 20.0
    r = simulate_biaxial(M, C, K, B, E, [ag, h2], 8.0, W, mu_max, mu_min, rate, pairs=[(0, 1)],
                         t_eval=np.arange(0.0, 8.0 + 1e-12, 0.005))  # fmt: skip
    v = r["qd"] @ B
    f = r["f"]
    speed, fn = np.hypot(*v.T), np.hypot(*f.T)
    cap = W * (mu_max - (mu_max - mu_min) * np.exp(-rate * speed))
    assert np.all(fn <= cap * (1 + 1e-8))
    st = r["stuck"][:, 0]
    assert st.any() and (~st).any()
    assert np.abs(v[st]).max() < 1e-9
    moving = ~st & (speed > 1e-5)
    np.testing.assert_allclose(fn[moving], cap[moving], rtol=1e-9)
    cosang = np.sum(f[moving] * v[moving], axis=1) / (fn[moving] * speed[moving])
    assert cosang.max() < -1 + 1e-9


def test_constant_vertical_acceleration_is_the_scaled_1d_problem(el_centro):
    gm, ag = el_centro
    M, C, K, B, E, W, k_b = _pier_deck()
    s = 0.3
    mu = 0.05
    t_eval = np.arange(0.0, 8.0 + 1e-12, 0.01)
    r2 = simulate_biaxial(M, C, K, B, E, [ag, _zero], 8.0, W, mu, mu, 0.0, pairs=[(0, 1)], pendulum=k_b,
                          agz=lambda t: s * G, gravity=G, t_eval=t_eval)  # fmt: skip
    x = [0, 1]
    Kx = K[np.ix_(x, x)] + s * k_b * np.outer(B[x, 0], B[x, 0])
    r1 = simulate_event_driven(M[np.ix_(x, x)], C[np.ix_(x, x)], Kx, B[x, :1], E[x, 0], ag, 8.0, (1 + s) * W,
                               mu, mu, 0.0, t_eval=t_eval)  # fmt: skip
    # measured 2.8e-6 (displacement), 1.6e-5 (force) at rtol 1e-10; 3.6e-9 at rtol 1e-12: solver
    # tolerance, not the vertical terms
    assert _rel(r2["q"][:, x], r1["q"]) < 1e-5
    assert _rel(r2["f"][:, 0], r1["f"][:, 0]) < 1e-4
    np.testing.assert_allclose(r2["normal_factor"], 1 + s)


@pytest.mark.parametrize("zeta, rate", [(0.05, 0.0), (0.0, 0.0), (0.02, 10.0)])
def test_reference_converges_to_the_circular_orbit(zeta, rate):
    m, R, mu, w, a = 1.0, 2.0, 0.05, 3.0, 0.1
    M, _, K, B, E = _rigid(m, R)
    k = m * G / R
    c = 2 * zeta * np.sqrt(k * m)
    mu_min = 0.6 * mu if rate else mu
    orb = circular_orbit(m, k, mu, w, a, c=c, g=G, mu_min=mu_min, rate=rate)
    t_end = 60.0 if zeta else 120.0  # undamped, only friction removes the transient
    t_eval = np.linspace(t_end - 2 * np.pi / w, t_end, 101)
    r = simulate_biaxial(M, c * np.eye(2), K, B, E, [lambda t: -a * w * w * np.cos(w * t),
                                                     lambda t: -a * w * w * np.sin(w * t)],
                         t_end, m * G, mu, mu_min, rate, pairs=[(0, 1)], t_eval=t_eval)  # fmt: skip
    u = r["q"]
    np.testing.assert_allclose(np.hypot(*u.T), orb.radius, rtol=1e-6)
    np.testing.assert_allclose(u, orb.displacement(t_eval), atol=1e-6 * orb.radius)
    np.testing.assert_allclose(np.hypot(*r["f"].T), orb.friction_force, rtol=1e-6)
    np.testing.assert_allclose(np.hypot(*r["qd"].T), orb.speed, rtol=1e-6)


def test_simulate_2d_converges_to_the_circular_orbit():
    # the library's constant-step 2-D solution on a rigid mass on one FPB (a model per direction
    # from matrices, one coupled pair) against the closed form; second order in dt (measured
    # 7.5e-5, 1.9e-5, 4.7e-6 at dt = 0.01, 0.005, 0.0025)
    from fpb_env.biaxial import BiaxialModel, simulate_2d
    from fpb_env.model.structural import FrictionElement, StructuralModel
    from fpb_env.motion.pairs import GroundMotionPair

    m, R, mu, w, a, zeta = 1.0e3, 2.0, 0.05, 3.0, 0.1, 0.05
    W, k = m * G, m * G / R
    c = 2 * zeta * np.sqrt(k * m)
    fe = FrictionElement("b", "bearing", W, mu, mu, 0.0)
    sm = StructuralModel.from_matrices([[m]], [[k]], [[c]], [[1.0]], [-m], (fe,))
    model = BiaxialModel(None, sm, sm, ((0, 0),), "circular")
    orb = circular_orbit(m, k, mu, w, a, c=c, g=G)
    errs = []
    for dt in (0.01, 0.005):
        t = np.arange(int(round(60.0 / dt)) + 1) * dt
        ag = orb.ground_acceleration(t)
        r = simulate_2d(model, GroundMotionPair(ag[:, 0], ag[:, 1], dt, name="circle"), dt=dt)
        u = np.column_stack([r.x.displacement[:, 0], r.y.displacement[:, 0]])
        last = t > 60.0 - 2 * np.pi / w
        errs.append(np.abs(u[last] - orb.displacement(t[last])).max() / orb.radius)
        np.testing.assert_allclose(np.hypot(r.x.friction_force[last, 0], r.y.friction_force[last, 0]),
                                   orb.friction_force, rtol=1e-9)  # fmt: skip
    assert errs[1] < 5e-5
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_circular_closed_form_relations():
    m, k, mu, w, a, c = 2.0, 9.0, 0.05, 3.0, 0.1, 0.3
    orb = circular_orbit(m, k, mu, w, a, c=c, g=G)
    rho, phi = orb.radius, orb.phase
    # the complex balance (k - m w^2) rho + i (c w rho + mu m g) = m w^2 a exp(i phi)
    lhs = (k - m * w**2) * rho + 1j * (c * w * rho + mu * m * G)
    assert abs(lhs - m * w**2 * a * np.exp(1j * phi)) < 1e-12 * m * w**2 * a
    assert 0 < phi < np.pi and orb.speed == pytest.approx(w * rho)
    # bearing force = m |absolute acceleration| = m w^2 |u + u_g|
    t = np.array([0.3])
    ug = a * np.array([np.cos(w * t[0]), np.sin(w * t[0])])
    assert orb.bearing_force == pytest.approx(m * w**2 * np.hypot(*(orb.displacement(t)[0] + ug)), rel=1e-12)
    # undamped: ((k - m w^2) rho)^2 + (mu m g)^2 = (m w^2 a)^2; below resonance u is in phase-ish
    o0 = circular_orbit(m, k, mu, w, a, g=G)
    assert ((k - m * w**2) * o0.radius) ** 2 + (mu * m * G) ** 2 == pytest.approx((m * w**2 * a) ** 2, rel=1e-12)
    stiff = circular_orbit(m, 100.0, mu, w, a, g=G)
    assert 0 < stiff.phase < np.pi / 2 < o0.phase
    # the velocity-dependent law at the orbit's speed
    ov = circular_orbit(m, k, mu, w, a, g=G, mu_min=0.03, rate=10.0)
    assert ov.mu == pytest.approx(mu - 0.02 * np.exp(-10.0 * ov.speed), rel=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(amplitude=0.01), "does not exceed the breakaway force"),
    (dict(k=2.0 * 9.0), "undamped resonance"),
    (dict(omega=-3.0), "omega must be a positive number"),
    (dict(m=True), "m must be a positive number"),
    (dict(mu_min=0.1), "mu_min must not exceed mu"),
])  # fmt: skip
def test_circular_orbit_refusals(kwargs, match):
    args = dict(m=2.0, k=9.0, mu=0.05, omega=3.0, amplitude=0.1) | kwargs
    with pytest.raises(ValueError, match=match):
        circular_orbit(**args)


def test_biaxial_reference_refusals():
    M, C, K, B, E = _rigid()
    base = dict(M=M, C=C, K=K, B=B, E=E, ag=[_zero, _zero], t_end=1.0, W=G, mu_max=0.05, mu_min=0.05, a=0.0)
    with pytest.raises(ValueError, match="pairs must be distinct columns"):
        simulate_biaxial(**base, pairs=[(0, 0)])
    with pytest.raises(ValueError, match="same W, mu_max"):
        simulate_biaxial(**(base | dict(W=[G, 2 * G])), pairs=[(0, 1)])
    with pytest.raises(ValueError, match="ag must be 2 callable"):
        simulate_biaxial(**(base | dict(ag=_zero)), pairs=[(0, 1)])
    with pytest.raises(ValueError, match="uplift"):
        simulate_biaxial(**base, pairs=[(0, 1)], agz=lambda t: -1.2 * 9.80665)


def test_convergence_script_refuses_bad_arguments(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "biaxial_convergence.py"
    spec = importlib.util.spec_from_file_location("biaxial_convergence", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "c.json"
    assert mod.main(["--out", str(out), "--duration", "1"]) == 2
    assert "error: --duration must be in [2, 40] s, got 1.0" in capsys.readouterr().err
    assert mod.main(["--out", str(out), "--cases", "bridge"]) == 2
    assert "error: --cases must name rigid and/or pier_deck" in capsys.readouterr().err
    assert not out.exists()
