"""Checks of the event-driven reference solver (tests/reference_event.py) against closed forms.

The reference is the oracle for the constant-step simulator, so it is itself checked here against
results that do not depend on any time stepping: free vibration of a Coulomb oscillator, sticking
under a sub-capacity load, Den Hartog's (1931) exact steady state, resonance growth, the
closed-form deceleration of a Mokha slider, energy balance and force consistency.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad, simpson

from tests.reference_event import capacity, peak_abs, piecewise_linear, simulate_event_driven

G = 9.81


def _fpb_oscillator(m=1.0, R=2.0):
    """Rigid mass on an FPB: M = m, K = W/R, C = 0, B = 1, e = -m."""
    W = m * G
    return dict(M=[[m]], C=[[0.0]], K=[[W / R]], B=[[1.0]], e=[-m]), W, np.sqrt(G / R)


# ----------------------------------------------------------------------------------------------
# 1. free vibration of a Coulomb oscillator
# ----------------------------------------------------------------------------------------------
def test_free_vibration_coulomb_decay():
    m, R, mu, u0 = 1000.0, 2.0, 0.0015, 0.1
    sysm, W, w = _fpb_oscillator(m, R)
    muR = mu * R
    # closed form: extremum n at t_n = n pi / w with u_n = (-1)^n (u0 - 2 n mu R); the motion
    # stops at the first extremum with |u_n| <= mu R.
    n_stop = int(np.ceil((u0 - muR) / (2 * muR)))
    t_ext = np.arange(n_stop + 1) * np.pi / w
    u_ext = (-1.0) ** np.arange(n_stop + 1) * (u0 - 2 * muR * np.arange(n_stop + 1))
    assert abs(u_ext[-1]) <= muR < abs(u_ext[-2])
    t_end = t_ext[-1] + 5.0
    t_eval = np.sort(np.concatenate([t_ext, np.linspace(0.0, t_end, 2001)]))
    res = simulate_event_driven(
        **sysm,
        ag=lambda t: 0.0,
        t_end=t_end,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
        q0=[u0],
        t_eval=t_eval,
    )
    ev = res["events"]
    kinds = [k for _, _, k in ev]
    assert kinds == ["reverse"] * (n_stop - 1) + ["stick"]
    t_ev = np.array([t for t, _, _ in ev])
    np.testing.assert_allclose(t_ev, t_ext[1:], rtol=1e-9)
    # successive extrema (event states and the samples at the closed-form times)
    np.testing.assert_allclose(res["event_q"][:, 0], u_ext[1:], rtol=1e-6, atol=1e-12)
    idx = np.searchsorted(t_eval, t_ext)
    np.testing.assert_allclose(res["q"][idx, 0], u_ext, rtol=1e-6)
    # the (signed) drop per half cycle is 2 mu R
    alt = (-1.0) ** np.arange(1, n_stop + 1) * res["event_q"][:, 0]
    np.testing.assert_allclose(-np.diff(np.concatenate([[u0], alt])), 2 * muR, rtol=1e-6)
    # at rest afterwards, stuck, holding the spring force below the breakaway capacity
    after = res["t"] > t_ext[-1] + 1e-6
    assert np.all(res["stuck"][after, 0])
    np.testing.assert_allclose(res["q"][after, 0], u_ext[-1], rtol=1e-6)
    np.testing.assert_allclose(res["qd"][after, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(res["f"][after, 0], (W / R) * res["q"][after, 0], rtol=1e-12)
    np.testing.assert_allclose(res["f"][after, 0], (W / R) * u_ext[-1], rtol=1e-6)
    assert np.all(np.abs(res["f"][after, 0]) <= mu * W)
    # while sliding, the friction force opposes the velocity with magnitude mu W
    sl = ~res["stuck"][:, 0] & (np.abs(res["qd"][:, 0]) > 1e-6)
    np.testing.assert_allclose(res["f"][sl, 0], -mu * W * np.sign(res["qd"][sl, 0]), rtol=1e-12)


# ----------------------------------------------------------------------------------------------
# 2. a demand below capacity never slides
# ----------------------------------------------------------------------------------------------
def test_sub_capacity_load_sticks():
    m, mu = 500.0, 0.05
    sysm, W, w = _fpb_oscillator(m, 1.5)
    amp = 0.6 * mu * G  # m |ag|max = 0.6 mu W

    def ag(t):
        return amp * (np.sin(1.3 * t) * 0.7 + 0.3 * np.sin(7.1 * t + 0.4))

    res = simulate_event_driven(
        **sysm,
        ag=ag,
        t_end=20.0,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
        t_eval=np.linspace(0, 20, 4001),
    )
    assert res["events"] == []
    assert np.all(res["stuck"])
    assert peak_abs(res["q"][:, 0]) <= 1e-14  # rounding only
    assert peak_abs(res["qd"][:, 0]) <= 1e-14
    # the stuck force balances the ground load exactly: f = -e ag = m ag
    agv = np.array([ag(t) for t in res["t"]])
    np.testing.assert_allclose(res["f"][:, 0], m * agv, rtol=1e-12, atol=1e-9)
    assert peak_abs(res["f"][:, 0]) < mu * W


def test_demand_just_above_capacity_slides():
    """Counterpart of the stick test: a demand 2 % above the capacity must slide."""
    m, mu = 500.0, 0.05
    sysm, W, _ = _fpb_oscillator(m, 1.5)
    amp = 1.02 * mu * G
    res = simulate_event_driven(
        **sysm,
        ag=lambda t: amp * np.sin(1.3 * t),
        t_end=5.0,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
    )
    assert res["events"][0][2] == "slip"
    t_slip = res["events"][0][0]
    np.testing.assert_allclose(np.sin(1.3 * t_slip), 1 / 1.02, rtol=1e-8)
    assert peak_abs(res["q"][:, 0]) > 0.0


# ----------------------------------------------------------------------------------------------
# 3. Den Hartog's exact steady state (continuous motion, two stops per cycle only at reversal)
# ----------------------------------------------------------------------------------------------
def den_hartog_amplitude(r: float, beta: float) -> float:
    """Den Hartog (1931) exact steady amplitude X / (F0/k) of m u'' + k u + Ff sgn(u') = F0 sin.

    X/X_st = sqrt(V^2 - beta^2 U^2), V = 1/(1 - r^2), U = sin(pi/r) / (r (1 + cos(pi/r)))
    = tan(pi/(2r)) / r, with beta = Ff/F0 and r = Omega/omega. Derivation (checked by
    ``_den_hartog_half_cycle``): in the half cycle 0 < t < pi/Omega with u' > 0,
    u = -Ff/k + P sin(Omega t + phi) + A cos(w t) + B sin(w t), P = (F0/k) V; the four conditions
    u(0) = -X, u'(0) = 0, u(pi/Omega) = X, u'(pi/Omega) = 0 give P cos(phi) = -(Ff/k) U and
    X = -P sin(phi), hence X^2 = P^2 - (Ff/k)^2 U^2.
    """
    V = 1.0 / (1.0 - r * r)
    U = np.sin(np.pi / r) / (r * (1.0 + np.cos(np.pi / r)))
    return float(np.sqrt(V * V - beta * beta * U * U))


def _den_hartog_half_cycle(r, beta, n=20001):
    """The closed-form half cycle (units F0/k = 1, omega = 1): t, u, u'."""
    V = 1.0 / (1.0 - r * r)
    U = np.tan(np.pi / (2 * r)) / r
    X = den_hartog_amplitude(r, beta)
    Pc, Ps = -beta * U, -X  # P cos(phi), P sin(phi)
    th = np.pi / r
    A = -r * Pc * (1 + np.cos(th)) / np.sin(th)
    Bs = -r * Pc
    t = np.linspace(0.0, np.pi / r, n)
    u = -beta + Ps * np.cos(r * t) + Pc * np.sin(r * t) + A * np.cos(t) + Bs * np.sin(t)
    ud = -Ps * r * np.sin(r * t) + Pc * r * np.cos(r * t) - A * np.sin(t) + Bs * np.cos(t)
    assert np.isclose(Pc**2 + Ps**2, V * V)
    return t, u, ud


def den_hartog_continuous(r, beta) -> bool:
    """Validity of the non-stop solution: u' > 0 inside the half cycle and no sticking at the
    reversal (the spring force there, k X r^2 net of inertia-free forcing, exceeds Ff)."""
    _, _, ud = _den_hartog_half_cycle(r, beta)
    X = den_hartog_amplitude(r, beta)
    return bool(np.all(ud[1:-1] > 0) and X * r * r > beta)


def test_den_hartog_closed_form_self_consistent():
    r = 0.6
    for beta in (1 / 2, 1 / 3):
        t, u, ud = _den_hartog_half_cycle(r, beta)
        X = den_hartog_amplitude(r, beta)
        np.testing.assert_allclose([u[0], u[-1], ud[0], ud[-1]], [-X, X, 0, 0], atol=1e-12)
        assert den_hartog_continuous(r, beta)
    # the continuous-motion bound at r = 0.6 is beta < V / sqrt(U^2 + r^-4) = 0.5315 (not pi/4)
    V, U = 1 / (1 - r * r), np.tan(np.pi / (2 * r)) / r
    bound = V / np.sqrt(U * U + r**-4)
    assert 0.53 < bound < 0.533
    assert den_hartog_continuous(r, 0.99 * bound)
    assert not den_hartog_continuous(r, 1.01 * bound)


@pytest.mark.parametrize("ratio", [2.0, 3.0])
def test_den_hartog_steady_state(ratio):
    m, R, mu, r = 1.0, 2.0, 0.05, 0.6
    sysm, W, w = _fpb_oscillator(m, R)
    k = W / R
    Om = r * w
    U = ratio * mu * G  # Ff/F0 = mu g / U = 1/ratio
    F0 = m * U
    Tf = 2 * np.pi / Om
    n_per = 40
    res = simulate_event_driven(
        **sysm,
        ag=lambda t: U * np.sin(Om * t),
        t_end=n_per * Tf,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
        t_eval=np.linspace(0, n_per * Tf, n_per * 200 + 1),
    )
    X_ref = den_hartog_amplitude(r, 1 / ratio) * F0 / k
    late = [i for i, (t, _, _) in enumerate(res["events"]) if t > 25 * Tf]
    # continuous motion in the steady state: reversals only, every half forcing period
    assert [res["events"][i][2] for i in late] == ["reverse"] * len(late)
    assert len(late) >= 2 * 14
    t_rev = np.array([res["events"][i][0] for i in late])
    np.testing.assert_allclose(np.diff(t_rev), Tf / 2, rtol=1e-7)
    # amplitude: the reversal displacements, and the sampled peak
    np.testing.assert_allclose(np.abs(res["event_q"][late, 0]), X_ref, rtol=1e-6)
    last = res["t"] > (n_per - 5) * Tf
    np.testing.assert_allclose(peak_abs(res["q"][last, 0]), X_ref, rtol=1e-3)


def test_den_hartog_stops_beyond_bound():
    """Just beyond the continuous-motion bound (beta = 0.556 > 0.5315) the steady state sticks
    at every reversal, so the formula's validity condition is the right one."""
    m, R, mu, r, ratio = 1.0, 2.0, 0.05, 0.6, 1.8
    sysm, W, w = _fpb_oscillator(m, R)
    Om, U = r * w, ratio * mu * G
    Tf = 2 * np.pi / Om
    res = simulate_event_driven(
        **sysm,
        ag=lambda t: U * np.sin(Om * t),
        t_end=24 * Tf,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
    )
    late = [k for t, _, k in res["events"] if t > 16 * Tf]
    assert "stick" in late and "reverse" not in late


# ----------------------------------------------------------------------------------------------
# 4. resonance: bounded for Ff/F0 > pi/4, linear growth (pi F0 - 4 Ff)/k per cycle otherwise
# ----------------------------------------------------------------------------------------------
def _resonance(ratio, n_cyc=40):
    m, R, mu = 1.0, 2.0, 0.05
    sysm, W, w = _fpb_oscillator(m, R)
    k = W / R
    T = 2 * np.pi / w
    U = ratio * mu * G
    res = simulate_event_driven(
        **sysm,
        ag=lambda t: U * np.sin(w * t),
        t_end=n_cyc * T,
        W=W,
        mu_max=mu,
        mu_min=mu,
        a=0.0,
        t_eval=np.linspace(0, n_cyc * T, n_cyc * 200 + 1),
    )
    q = res["q"][:, 0]
    amps = np.array([peak_abs(q[i * 200 : (i + 1) * 200 + 1]) for i in range(n_cyc)])
    return res, amps, m * U, mu * W, k


def test_resonance_bounded_when_friction_above_pi_over_4():
    res, amps, F0, Ff, k = _resonance(1.2)  # Ff/F0 = 0.833 > pi/4
    assert Ff / F0 > np.pi / 4
    # converged, not growing: the last 20 cycles agree to 1e-6
    np.testing.assert_allclose(amps[20:], amps[-1], rtol=1e-6)
    assert amps[-1] < 0.5 * F0 / k
    # stick-slip: the steady state sticks once per half cycle
    late = [kd for t, _, kd in res["events"] if t > res["t"][-1] / 2]
    assert late.count("stick") >= 30


def test_resonance_grows_linearly_when_friction_below_pi_over_4():
    res, amps, F0, Ff, k = _resonance(1.5)  # Ff/F0 = 0.667 < pi/4
    growth = np.diff(amps[5:])
    np.testing.assert_allclose(growth, (np.pi * F0 - 4 * Ff) / k, rtol=1e-4)
    assert amps[-1] > 15 * F0 / k


# ----------------------------------------------------------------------------------------------
# 5. energy balance of a 2-DOF system (pier + deck, Mokha bearing between them)
# ----------------------------------------------------------------------------------------------
def _energy_terms(res, M, C, K, B, e, ag):
    t, q, qd, f = res["t"], res["q"], res["qd"], res["f"]
    agv = np.array([ag(x) for x in t])
    E_in = simpson(agv * (qd @ e), x=t)
    E_damp = simpson(np.einsum("ki,ij,kj->k", qd, C, qd), x=t)
    E_fric = -simpson(np.einsum("km,km->k", f, qd @ B), x=t)
    E_kin = 0.5 * qd[-1] @ M @ qd[-1]
    E_str = 0.5 * q[-1] @ K @ q[-1]
    E_0 = 0.5 * qd[0] @ M @ qd[0] + 0.5 * q[0] @ K @ q[0]
    return E_in + E_0, E_kin, E_str, E_damp, E_fric


def test_energy_balance_two_dof():
    m1, m2 = 4.0e3, 2.0e4  # pier top, deck [kg]
    k1, R = 4.0e7, 1.0  # pier stiffness [N/m], FPB radius [m]
    W = m2 * G
    k2 = W / R
    M = np.diag([m1, m2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    C = np.array([[2.0e4, 0.0], [0.0, 0.0]])  # pier damping only
    B = np.array([[-1.0], [1.0]])  # bearing slip = deck - pier top
    e = -np.array([m1, m2])

    def ag(t):
        return 2.5 * np.sin(2.1 * t) + 1.5 * np.sin(5.3 * t + 0.3)

    t_end = 8.0
    res = simulate_event_driven(
        M,
        C,
        K,
        B,
        e,
        ag,
        t_end,
        W,
        0.06,
        0.03,
        15.0,
        t_eval=np.linspace(0, t_end, 40001),
    )
    kinds = {k for _, _, k in res["events"]}
    assert {"slip", "stick"} <= kinds or {"slip", "reverse"} <= kinds
    E_in, E_kin, E_str, E_damp, E_fric = _energy_terms(res, M, C, K, B, e, ag)
    assert E_fric > 0.1 * E_in > 0 and E_damp > 0
    np.testing.assert_allclose(E_kin + E_str + E_damp + E_fric, E_in, rtol=1e-6)


# ----------------------------------------------------------------------------------------------
# 6. Mokha slider: closed-form deceleration and stop
# ----------------------------------------------------------------------------------------------
def test_mokha_slider_deceleration():
    m, v0 = 10.0, 0.5
    mu_max, mu_min, a = 0.10, 0.05, 10.0
    W = m * G
    dmu = mu_max - mu_min

    def t_of_v(v):  # time to decelerate from v0 to v: int dv / (g (mu_max - dmu e^{-a v}))
        return (np.log(mu_max * np.exp(a * v0) - dmu) - np.log(mu_max * np.exp(a * v) - dmu)) / (
            a * mu_max * G
        )

    t_stop = float(t_of_v(0.0))
    x_stop = quad(
        lambda v: v / (G * (mu_max - dmu * np.exp(-a * v))), 0, v0, epsabs=0, epsrel=1e-13
    )[0]
    res = simulate_event_driven(
        [[m]],
        [[0.0]],
        [[0.0]],
        [[1.0]],
        [-m],
        lambda t: 0.0,
        2 * t_stop,
        W,
        mu_max,
        mu_min,
        a,
        v0=[v0],
        t_eval=np.linspace(0, 2 * t_stop, 4001),
    )
    assert len(res["events"]) == 1 and res["events"][0][2] == "stick"
    np.testing.assert_allclose(res["events"][0][0], t_stop, rtol=1e-9)
    np.testing.assert_allclose(res["event_q"][0, 0], x_stop, rtol=1e-8)
    v = res["qd"][:, 0]
    sl = v > 1e-4
    np.testing.assert_allclose(res["t"][sl], t_of_v(v[sl]), rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(res["f"][sl, 0], -capacity(v[sl], W, mu_max, mu_min, a), rtol=1e-12)
    after = res["t"] > t_stop * (1 + 1e-9)
    assert np.all(res["stuck"][after, 0]) and np.all(res["f"][after, 0] == 0.0)


# ----------------------------------------------------------------------------------------------
# 7. consistency on random systems (several elements, simultaneous events, parallel elements)
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [1, 10])
def test_random_system_consistency_and_energy(seed):
    rng = np.random.default_rng(seed)
    n, m = 5, 3
    A = rng.standard_normal((n, n))
    M = A @ A.T + n * np.eye(n)
    A = rng.standard_normal((n, n))
    K = (A @ A.T + 0.5 * np.eye(n)) * 20.0
    C = 0.01 * K
    B = rng.standard_normal((n, m))
    e = -M @ rng.standard_normal(n)
    W = rng.uniform(0.5, 2.0, m) * np.trace(M)
    mu_min = rng.uniform(0.02, 0.06, m)
    mu_max = mu_min * rng.uniform(1.0, 1.5, m)
    a = rng.uniform(0.0, 30.0, m)

    def ag(t):
        return 1.5 * np.sin(2.3 * t) + 1.0 * np.sin(4.1 * t + 1.0)

    res = simulate_event_driven(
        M,
        C,
        K,
        B,
        e,
        ag,
        8.0,
        W,
        mu_max,
        mu_min,
        a,
        t_eval=np.linspace(0, 8, 40001),
    )
    kinds = {k for _, _, k in res["events"]}
    assert {"slip", "stick"} <= kinds
    v = res["qd"] @ B
    f, st = res["f"], res["stuck"]
    cap0 = np.broadcast_to(W * mu_min, f.shape)
    assert np.all(np.abs(f[st]) <= cap0[st] * (1 + 3e-9))
    assert np.all(np.abs(v[st]) < 1e-10)
    cap = capacity(v, W, mu_max, mu_min, a)
    np.testing.assert_allclose(np.abs(f[~st]), cap[~st], rtol=1e-12)
    assert np.all(f[~st] * v[~st] <= 0.0)
    E_in, E_kin, E_str, E_damp, E_fric = _energy_terms(res, M, C, K, B, e, ag)
    np.testing.assert_allclose(E_kin + E_str + E_damp + E_fric, E_in, rtol=1e-6)


def test_parallel_elements():
    """Two FPBs in parallel (W/4 and 3W/4, one with reversed column) equal one FPB. Their stuck
    columns of B are linearly dependent: the split of the stuck force is then not unique (the
    pseudo-inverse is used), but the motion and the total force are."""
    mu = 0.05
    sysm, W, w = _fpb_oscillator(1.0, 2.0)

    def ag(t):
        return 2 * mu * G * np.sin(0.6 * w * t)

    kw = dict(t_end=40.0, mu_max=mu, mu_min=mu, a=0.0, t_eval=np.linspace(0, 40, 4001))
    one = simulate_event_driven(**sysm, ag=ag, W=W, **kw)
    two = simulate_event_driven(**dict(sysm, B=[[1.0, -1.0]]), ag=ag, W=[W / 4, 3 * W / 4], **kw)
    assert len(one["events"]) > 10
    np.testing.assert_allclose(two["q"], one["q"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(two["f"] @ np.array([1.0, -1.0]), one["f"][:, 0], atol=1e-8)


def test_symmetric_simultaneous_events():
    """A deck on two identical pier/bearing pairs: both bearings change state at the same
    instants (resolved together) and carry equal forces."""
    md, mp, kp, R = 2.0e4, 3.0e3, 3.0e7, 1.0
    W = md * G / 2
    kb = W / R
    M = np.diag([md, mp, mp])
    K = np.array([[2 * kb, -kb, -kb], [-kb, kp + kb, 0.0], [-kb, 0.0, kp + kb]])
    C = 1e-3 * K
    B = np.array([[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    e = -np.diag(M)

    def ag(t):
        return 2.0 * np.sin(3.0 * t) * np.exp(-0.1 * t)

    res = simulate_event_driven(
        M, C, K, B, e, ag, 6.0, W, 0.05, 0.04, 20.0, t_eval=np.linspace(0, 6, 1201)
    )
    ev = res["events"]
    assert len(ev) >= 10 and len(ev) % 2 == 0
    for (t0, j0, k0), (t1, j1, k1) in zip(ev[::2], ev[1::2], strict=True):
        assert t0 == t1 and k0 == k1 and {j0, j1} == {0, 1}
    np.testing.assert_array_equal(res["stuck"][:, 0], res["stuck"][:, 1])
    np.testing.assert_allclose(res["f"][:, 0], res["f"][:, 1], rtol=1e-9, atol=1e-9 * W)
    np.testing.assert_allclose(res["q"][:, 1], res["q"][:, 2], rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------------------------
# 8. piecewise-linear records: the fast interpolant and the restarts at its samples
# ----------------------------------------------------------------------------------------------
def test_piecewise_linear_record_and_breaks():
    rng = np.random.default_rng(5)
    dt = 0.02
    t_end = 2.0
    t_rec = np.arange(0.0, t_end + dt / 2, dt)
    a_rec = 3.0 * rng.standard_normal(t_rec.size) * np.sin(np.pi * t_rec / t_end) ** 2
    ag = piecewise_linear(t_rec, a_rec)
    tt = np.concatenate([t_rec, rng.uniform(-1.0, 5.0, 500)])
    np.testing.assert_allclose([ag(t) for t in tt], np.interp(tt, t_rec, a_rec), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(ag.t_breaks, t_rec)
    m1, m2, k1 = 4.0e3, 2.0e4, 4.0e7
    W = m2 * G
    k2 = W / 1.0
    M = np.diag([m1, m2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    C = 2e-3 * K
    B = np.array([[-1.0], [1.0]])
    e = -np.array([m1, m2])
    kw = dict(t_eval=np.linspace(0, t_end, 601))
    with_breaks = simulate_event_driven(M, C, K, B, e, ag, t_end, W, 0.06, 0.04, 15.0, **kw)
    assert with_breaks["n_segments"] > t_rec.size - 2  # restarted at the samples
    # without restarts the adaptive steps straddle the kinks: less accurate (~2e-8 relative here,
    # against ~1e-10 with restarts) and slower, but the same solution
    plain = simulate_event_driven(
        M, C, K, B, e, lambda t: np.interp(t, t_rec, a_rec), t_end, W, 0.06, 0.04, 15.0, **kw
    )
    assert plain["n_segments"] < t_rec.size / 4
    assert len(with_breaks["events"]) > 4
    assert [k for _, _, k in with_breaks["events"]] == [k for _, _, k in plain["events"]]
    np.testing.assert_allclose(
        with_breaks["q"], plain["q"], rtol=0, atol=2e-7 * peak_abs(plain["q"]).max()
    )
    np.testing.assert_allclose(with_breaks["f"], plain["f"], rtol=0, atol=1e-7 * W)
