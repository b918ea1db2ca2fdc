"""Elastic response spectra against closed forms and an independent solver."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from fpb_env.motion.ground_motion import GroundMotion
from fpb_env.motion.spectra import oscillator_displacement, response_spectrum
from fpb_env.motion.synthetic import default_motion, harmonic
from fpb_env.units import STANDARD_GRAVITY as G


def test_step_acceleration_peak_is_twice_static():
    a0 = 1.7
    gm = GroundMotion(np.full(4001, a0), 0.005)  # 20 s step starting at t = 0
    periods = np.array([0.1, 0.5, 1.0, 3.0])
    rs = response_spectrum(gm, periods, damping=0.0)
    omega = 2 * np.pi / periods
    np.testing.assert_allclose(rs.sd, 2 * a0 / omega**2, rtol=1e-9)
    u = oscillator_displacement(gm, [1.0], 0.0)[0]
    np.testing.assert_allclose(u, -a0 / (2 * np.pi) ** 2 * (1 - np.cos(2 * np.pi * gm.time)),
                               atol=1e-12)


@pytest.mark.parametrize("zeta", [0.02, 0.2])
def test_harmonic_steady_state_amplitude(zeta):
    big_omega, amp = 4.0, 1.0
    gm = harmonic(amp, big_omega, duration=300.0, dt=0.005)
    period = 2.0
    w = 2 * np.pi / period
    r = big_omega / w
    steady = amp / w**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    u = oscillator_displacement(gm, [period], zeta)[0]
    tail = u[gm.time > 250.0]
    assert np.max(np.abs(tail)) == pytest.approx(steady, rel=2e-4)
    assert response_spectrum(gm, [period], zeta).sd[0] >= np.max(np.abs(tail))


def test_matches_scipy_lsim_first_order_hold():
    gm = default_motion(2)
    for period in (0.05, 0.7, 4.0):
        for zeta in (0.0, 0.05):
            w = 2 * np.pi / period
            sys = signal.StateSpace([[0, 1], [-w * w, -2 * zeta * w]], [[0], [-1]], [[1, 0]], [[0]])
            _, y, _ = signal.lsim(sys, gm.acceleration, gm.time, interp=True)
            u = oscillator_displacement(gm, [period], zeta)[0]
            np.testing.assert_allclose(u, y, atol=1e-9 * np.max(np.abs(y)))


def test_pseudo_quantities_and_zero_period():
    gm = default_motion(0)
    periods = np.array([0.0, 0.2, 1.0, 2.0])
    rs = response_spectrum(gm, periods)
    omega = np.r_[0.0, 2 * np.pi / periods[1:]]
    np.testing.assert_allclose(rs.sv, omega * rs.sd)
    np.testing.assert_allclose(rs.sa[1:], omega[1:] ** 2 * rs.sd[1:])
    assert rs.sd[0] == 0.0 and rs.sa[0] == gm.pga
    np.testing.assert_allclose(rs.sa_g, rs.sa / G)
    assert rs.damping == 0.05 and rs.name == gm.name
    assert periods.flags.writeable  # the caller's array is not frozen
    # very short period: the oscillator follows the ground, Sa -> PGA
    assert response_spectrum(gm, [0.005]).sa[0] == pytest.approx(gm.pga, rel=0.02)


def test_validation():
    gm = default_motion(0)
    with pytest.raises(ValueError, match="damping"):
        response_spectrum(gm, [1.0], damping=-0.1)
    with pytest.raises(ValueError, match="periods"):
        response_spectrum(gm, [-1.0])
    with pytest.raises(ValueError, match="periods"):
        response_spectrum(gm, [])
    with pytest.raises(ValueError, match="periods"):
        oscillator_displacement(gm, [0.0])


def test_kobe_psa_at_half_second():
    from fpb_env.motion.shipped import load_paper_record

    gm = load_paper_record("kobe")
    rs = response_spectrum(gm, [0.5])
    assert rs.sa_g[0] == pytest.approx(2.1, abs=0.1)  # records.json notes: "PSA ~2.1 g at 0.5 s"
