"""Synthetic ground motions: determinism, PGA, spectral shape, pulses, validation, speed."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy import signal

from fpb_env.motion.synthetic import (
    SITE_PRESETS,
    default_motion,
    harmonic,
    jennings_envelope,
    kanai_tajimi,
    near_fault_pulse,
)
from fpb_env.units import STANDARD_GRAVITY as G


def test_harmonic():
    gm = harmonic(2.0, 3.0, 10.0, 0.01)
    assert gm.n_samples == 1001 and gm.dt == 0.01
    np.testing.assert_allclose(gm.acceleration, 2.0 * np.sin(3.0 * gm.time))
    with pytest.raises(ValueError, match="omega"):
        harmonic(1.0, -1.0, 10.0, 0.01)
    with pytest.raises(ValueError, match="dt"):
        harmonic(1.0, 1.0, 10.0, 0.0)
    with pytest.raises(ValueError, match="amplitude"):
        harmonic(float("nan"), 1.0, 10.0, 0.01)


def test_kanai_tajimi_is_deterministic_per_seed():
    a = kanai_tajimi(np.random.default_rng(5))
    b = kanai_tajimi(np.random.default_rng(5))
    c = kanai_tajimi(np.random.default_rng(6))
    np.testing.assert_array_equal(a.acceleration, b.acceleration)
    assert a == b
    assert np.max(np.abs(a.acceleration - c.acceleration)) > 0.1 * a.pga


@pytest.mark.parametrize("site", sorted(SITE_PRESETS))
def test_kanai_tajimi_pga_length_and_baseline(site):
    gm = kanai_tajimi(np.random.default_rng(1), pga_g=0.3, duration=15.0, dt=0.005, site=site)
    assert gm.pga_g == pytest.approx(0.3, rel=1e-13)
    assert gm.n_samples == 3001 and gm.dt == 0.005
    assert gm.metadata["omega_g"] == SITE_PRESETS[site]["omega_g"]
    # baseline correction: velocity and displacement end at zero
    assert abs(gm.velocity[-1]) < 1e-9 * gm.pgv
    assert abs(gm.displacement[-1]) < 1e-9 * gm.pgd
    assert abs(gm.acceleration[0]) < 1e-3 * gm.pga  # the envelope starts at zero


def test_kanai_tajimi_without_baseline_correction_drifts():
    raw = kanai_tajimi(np.random.default_rng(1), baseline_correction=False)
    assert raw.pga_g == pytest.approx(0.4)
    assert abs(raw.velocity[-1]) > 1e-3  # [m/s]; corrected records end at ~1e-15


def clough_penzien_psd(w, wg, zg, wf, zf):
    """|H(i w)|^2 of the Clough-Penzien filter (white-noise input)."""
    s = 1j * w
    h = (2 * zg * wg * s + wg**2) / (s**2 + 2 * zg * wg * s + wg**2)
    h *= s**2 / (s**2 + 2 * zf * wf * s + wf**2)
    return np.abs(h) ** 2


@pytest.mark.parametrize("site", ["firm", "soft"])
def test_stationary_spectrum_follows_clough_penzien(site):
    dt, dur = 0.01, 400.0
    gm = kanai_tajimi(np.random.default_rng(2), duration=dur, dt=dt, site=site,
                      envelope=(0.0, dur, 0.0), baseline_correction=False)
    f, p = signal.welch(gm.acceleration, fs=1 / dt, nperseg=4096)
    w = 2 * np.pi * f
    m = gm.metadata
    th = clough_penzien_psd(w, m["omega_g"], m["zeta_g"], m["omega_f"], m["zeta_f"])
    band = (f > 0.05) & (f < 10.0)
    centroid = np.sum(w[band] * p[band]) / np.sum(p[band])
    assert centroid == pytest.approx(np.sum(w[band] * th[band]) / np.sum(th[band]), rel=0.03)
    fb = f[band]
    ratio = (p[band] / np.sum(p[band])) / (th[band] / np.sum(th[band]))
    for lo, hi in [(0.1, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 4.0), (4.0, 8.0)]:
        assert 0.85 < np.mean(ratio[(fb >= lo) & (fb < hi)]) < 1.15, (lo, hi)


def test_soft_site_is_slower_than_rock():
    def mean_freq(site):
        gm = kanai_tajimi(np.random.default_rng(3), duration=100.0, site=site)
        f, p = signal.welch(gm.acceleration, fs=100.0, nperseg=2048)
        return np.sum(f * p) / np.sum(p)

    assert mean_freq("soft") < 0.6 * mean_freq("rock")


def test_envelope_shape():
    t = np.array([0.0, 1.0, 2.0, 5.0, 10.0, 11.0])
    e = jennings_envelope(t, 2.0, 10.0, 0.5)
    np.testing.assert_allclose(e, [0.0, 0.25, 1.0, 1.0, 1.0, np.exp(-0.5)])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"pga_g": -0.4}, "pga_g"),
        ({"pga_g": float("nan")}, "pga_g"),
        ({"duration": 0.0}, "duration"),
        ({"dt": -0.01}, "dt"),
        ({"site": "mud"}, "site"),
        ({"omega_g": 0.0}, "omega_g"),
        ({"zeta_g": float("inf")}, "zeta_g"),
        ({"zeta_f": -0.1}, "zeta_f"),
        ({"envelope": (5.0, 2.0, 0.1)}, "envelope"),
        ({"envelope": (1.0, 2.0)}, "envelope"),
        ({"envelope": (1.0, 2.0, -1.0)}, "envelope c"),
    ],
)
def test_kanai_tajimi_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        kanai_tajimi(np.random.default_rng(0), **kwargs)


def test_kanai_tajimi_needs_a_generator():
    with pytest.raises(TypeError, match="Generator"):
        kanai_tajimi(0)


def test_kanai_tajimi_is_fast():
    rng = np.random.default_rng(0)
    kanai_tajimi(rng, duration=30.0)  # warm up imports/caches
    best = min(
        (lambda t0: (kanai_tajimi(rng, duration=30.0, dt=0.01), time.perf_counter() - t0)[1])(
            time.perf_counter()
        )
        for _ in range(5)
    )
    assert best < 0.020


def mp_velocity(t, t0, tp, gamma, nu):
    fp = 1.0 / tp
    tau = t - t0
    v = 0.5 * (1 + np.cos(2 * np.pi * fp * tau / gamma)) * np.cos(2 * np.pi * fp * tau + nu)
    return np.where(np.abs(tau) <= gamma / (2 * fp), v, 0.0)


def test_near_fault_pulse_is_the_derivative_of_the_mp_velocity():
    gm = near_fault_pulse(None, 0.5, period=1.2, gamma=2.5, nu=0.4, t_peak=4.0,
                          duration=10.0, dt=0.001)
    assert gm.pga_g == pytest.approx(0.5, rel=1e-13)
    v_shape = mp_velocity(gm.time, 4.0, 1.2, 2.5, 0.4)
    v = gm.velocity
    k = np.dot(v, v_shape) / np.dot(v_shape, v_shape)  # the pulse amplitude A [m/s]
    np.testing.assert_allclose(v, k * v_shape, atol=1e-5 * abs(k))
    assert abs(v[-1]) < 1e-5 * gm.pgv
    assert np.all(gm.acceleration[gm.time < 4.0 - 1.5 - 1e-9] == 0.0)
    assert gm.metadata["period"] == 1.2


def test_near_fault_pulse_with_noise():
    a = near_fault_pulse(np.random.default_rng(4), 0.6, 2.0, noise_ratio=0.5)
    b = near_fault_pulse(np.random.default_rng(4), 0.6, 2.0, noise_ratio=0.5)
    clean = near_fault_pulse(None, 0.6, 2.0)
    np.testing.assert_array_equal(a.acceleration, b.acceleration)
    assert a.pga_g == pytest.approx(0.6)
    assert np.max(np.abs(a.acceleration - clean.acceleration)) > 0.05 * G
    with pytest.raises(ValueError, match="rng"):
        near_fault_pulse(None, 0.6, 2.0, noise_ratio=0.5)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"period": 0.0}, "period"),
        ({"gamma": 1.0}, "gamma"),
        ({"pga_g": 0.0}, "pga_g"),
        ({"t_peak": 0.5}, "pulse"),
        ({"noise_ratio": -1.0}, "noise_ratio"),
    ],
)
def test_near_fault_pulse_validation(kwargs, field):
    args = {"pga_g": 0.5, "period": 2.0, **kwargs}
    with pytest.raises(ValueError, match=field):
        near_fault_pulse(None, **args)


def test_default_motion():
    gm = default_motion()
    assert gm == default_motion(0)
    assert gm.pga_g == pytest.approx(0.4, rel=1e-13)
    assert gm.dt == 0.01 and gm.duration == pytest.approx(20.0) and gm.n_samples == 2001
    assert gm.metadata["site"] == "firm"
    assert default_motion(1) != gm
