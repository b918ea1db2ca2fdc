"""GroundMotion: transformations (each a new record) and intensity measures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpb_env.motion.ground_motion import GroundMotion
from fpb_env.units import STANDARD_GRAVITY as G


def ramp_record(n: int = 101, dt: float = 0.02) -> GroundMotion:
    t = np.arange(n) * dt
    return GroundMotion(np.sin(2.0 * t) + 0.3 * t, dt, "ramp", {"source": "test"})


def test_existing_basics_kept():
    gm = GroundMotion([0.0, 1.0, -2.0], 0.5, "x")
    assert gm.n_samples == 3
    assert gm.duration == 1.0
    assert gm.pga == 2.0
    assert gm.pga_g == pytest.approx(2.0 / G)
    np.testing.assert_allclose(gm.sample([0.25, 2.0, -1.0]), [0.5, 0.0, 0.0])
    assert not gm.acceleration.flags.writeable


def test_equality_and_hash_compare_samples_not_metadata():
    a = GroundMotion([0.0, 1.0, 2.0], 0.1, "a", {"k": 1})
    b = GroundMotion(np.array([0.0, 1.0, 2.0]), 0.1, "a", {"k": 2})
    assert a == b and hash(a) == hash(b)
    assert a != GroundMotion([0.0, 1.0, 2.5], 0.1, "a")
    assert a != GroundMotion([0.0, 1.0, 2.0], 0.2, "a")
    assert len({a, b}) == 1


def test_scaled_returns_new_record_and_accumulates_factor():
    gm = ramp_record()
    s = gm.scaled(2.0).scaled(1.5)
    np.testing.assert_allclose(s.acceleration, 3.0 * gm.acceleration)
    assert s.metadata["scale_factor"] == pytest.approx(3.0)
    assert s.metadata["source"] == "test"
    assert "scale_factor" not in gm.metadata  # the original is untouched
    assert s.dt == gm.dt and s.name == gm.name


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "abc"])
def test_scaled_rejects_bad_factor(bad):
    with pytest.raises(ValueError, match="factor"):
        ramp_record().scaled(bad)


def test_scaled_to_pga():
    gm = ramp_record()
    s = gm.scaled_to_pga(0.4)
    assert s.pga_g == pytest.approx(0.4, rel=1e-14)
    assert s.pga == pytest.approx(0.4 * G, rel=1e-14)
    with pytest.raises(ValueError, match=r"pga_g.*-0\.3"):
        gm.scaled_to_pga(-0.3)
    with pytest.raises(ValueError, match="pga_g"):
        gm.scaled_to_pga(float("nan"))
    with pytest.raises(ValueError, match="all zeros"):
        GroundMotion(np.zeros(10), 0.01, "quiet").scaled_to_pga(0.3)


def test_resample_keeps_duration_and_common_samples():
    gm = ramp_record(n=101, dt=0.02)  # 2.0 s
    fine = gm.resample(0.01)
    assert fine.duration == pytest.approx(gm.duration)
    assert fine.n_samples == 201
    np.testing.assert_allclose(fine.acceleration[::2], gm.acceleration, atol=1e-14)
    # linear interpolation: midpoints are means of neighbours
    mid = 0.5 * (gm.acceleration[:-1] + gm.acceleration[1:])
    np.testing.assert_allclose(fine.acceleration[1::2], mid, atol=1e-14)
    coarse = gm.resample(0.04)
    assert coarse.duration == pytest.approx(gm.duration)
    np.testing.assert_allclose(coarse.acceleration, gm.acceleration[::2], atol=1e-14)
    assert coarse.metadata["resampled_from_dt"] == 0.02


def test_resample_non_multiple_step_stops_before_end():
    gm = ramp_record(n=101, dt=0.02)
    r = gm.resample(0.03)
    assert r.duration <= gm.duration + 1e-12
    assert gm.duration - r.duration < 0.03
    np.testing.assert_allclose(r.acceleration, gm.sample(r.time), atol=1e-14)
    with pytest.raises(ValueError, match="dt"):
        gm.resample(0.0)
    with pytest.raises(ValueError, match="longer than the duration"):
        gm.resample(5.0)


def test_with_tail_appends_zeros():
    gm = ramp_record(n=101, dt=0.02)
    t = gm.with_tail(1.0)
    assert t.n_samples == 151
    assert t.duration == pytest.approx(gm.duration + 1.0)
    np.testing.assert_array_equal(t.acceleration[:101], gm.acceleration)
    assert np.all(t.acceleration[101:] == 0.0)
    assert t.metadata["tail_s"] == pytest.approx(1.0)
    assert gm.with_tail(0.0) == gm
    with pytest.raises(ValueError, match="seconds"):
        gm.with_tail(-1.0)


def test_time_scaled_keeps_samples_changes_step():
    gm = ramp_record(n=101, dt=0.02)
    half = gm.time_scaled(0.5)
    np.testing.assert_array_equal(half.acceleration, gm.acceleration)
    assert half.dt == pytest.approx(0.01)
    assert half.duration == pytest.approx(gm.duration / 2)
    assert half.pga == gm.pga
    assert half.metadata["time_scale_factor"] == 0.5
    # velocity scales with the step
    assert half.pgv == pytest.approx(gm.pgv / 2)
    with pytest.raises(ValueError, match="factor"):
        gm.time_scaled(0.0)


def test_truncated():
    gm = ramp_record(n=101, dt=0.02)
    tr = gm.truncated(1.0)
    assert tr.n_samples == 51 and tr.duration == pytest.approx(1.0)
    np.testing.assert_array_equal(tr.acceleration, gm.acceleration[:51])
    assert gm.truncated(100.0) == gm
    with pytest.raises(ValueError, match="t_end"):
        gm.truncated(0.001)


def test_integrals_of_constant_acceleration_are_exact():
    a0, dt, n = 1.5, 0.01, 401  # 4 s
    gm = GroundMotion(np.full(n, a0), dt)
    t_end = gm.duration
    assert gm.pgv == pytest.approx(a0 * t_end, rel=1e-12)
    assert gm.pgd == pytest.approx(0.5 * a0 * t_end**2, rel=1e-12)
    np.testing.assert_allclose(gm.displacement, 0.5 * a0 * gm.time**2, rtol=1e-10, atol=1e-14)
    assert gm.arias_intensity == pytest.approx(math.pi / (2 * G) * a0**2 * t_end, rel=1e-12)
    assert gm.significant_duration() == pytest.approx(0.9 * t_end, rel=1e-9)
    assert gm.significant_duration(0.0, 1.0) == pytest.approx(t_end, rel=1e-9)


def test_integrals_of_a_ramp_are_exact_even_on_a_coarse_grid():
    k, dt = 3.0, 0.5  # a = k t, piecewise linear: the integrals are exact
    gm = GroundMotion(k * np.arange(9) * dt, dt)
    t = gm.time
    np.testing.assert_allclose(gm.velocity, k * t**2 / 2, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(gm.displacement, k * t**3 / 6, rtol=1e-13, atol=1e-13)
    assert gm.arias_intensity == pytest.approx(math.pi / (2 * G) * k**2 * t[-1] ** 3 / 3)


def test_integrals_of_harmonic_acceleration():
    u, w, dt = 2.0, 2.0 * np.pi, 0.001
    t = np.arange(0, 5001) * dt  # 5 periods
    gm = GroundMotion(u * np.sin(w * t), dt)
    # v = U/w (1 - cos wt), peak 2U/w; d = U/w (t - sin(wt)/w)
    assert gm.pgv == pytest.approx(2 * u / w, rel=1e-5)  # trapezoid error ~ (w dt)^2 / 12
    d_exact = u / w * (t - np.sin(w * t) / w)
    np.testing.assert_allclose(gm.displacement, d_exact, rtol=1e-5, atol=1e-7)
    assert gm.pgd == pytest.approx(u / w * t[-1], rel=1e-5)
    # mean of sin^2 over whole periods is 1/2
    assert gm.arias_intensity == pytest.approx(math.pi / (2 * G) * u**2 * t[-1] / 2, rel=2e-5)


def test_significant_duration_of_two_bursts():
    dt = 0.01
    a = np.zeros(1001)
    a[100:201] = 1.0  # 1 s burst at 1-2 s
    a[800:901] = 1.0  # equal burst at 8-9 s
    gm = GroundMotion(a, dt)
    # 5 % of the energy is reached 0.1 s into the first burst, 95 % 0.9 s into the second
    assert gm.significant_duration() == pytest.approx(8.9 - 1.1, abs=0.02)
    with pytest.raises(ValueError, match="lo"):
        gm.significant_duration(0.9, 0.1)
    with pytest.raises(ValueError, match="all zeros"):
        GroundMotion(np.zeros(5), dt).significant_duration()
