"""RotD0 / RotD50 / RotD100 and geometric-mean spectra of two horizontal components (Boore 2010):
closed forms, exactness of the pruning, rotation invariance, and agreement with pyrotd where it is
installed. Synthetic pairs only: the tests need no record file."""

from __future__ import annotations

import numpy as np
import pytest

from fpb_env import GroundMotion
from fpb_env.motion.pairs import GroundMotionPair
from fpb_env.motion.rotd import ROTD_ANGLES_DEG, RotDSpectrum, geomean_spectrum, rotated_peaks, rotd, rotd_spectrum
from fpb_env.motion.spectra import oscillator_displacement, response_spectrum

DT = 0.01
PERIODS = np.array([0.05, 0.2, 0.5, 1.0, 2.0, 3.0])


def _noise(n: int = 1500, seed: int = 0) -> np.ndarray:
    """Enveloped, smoothed white noise [m/s^2]: a record-like component."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    env = np.minimum(1.0, t / 2.0) * np.exp(-np.maximum(0.0, t - 6.0) / 3.0)
    x = np.convolve(rng.normal(0.0, 1.0, n), np.ones(5) / 5.0, mode="same")
    return 3.0 * env * x


def _motions(seed: int = 0) -> tuple[GroundMotion, GroundMotion]:
    return GroundMotion(_noise(seed=seed), DT, "a"), GroundMotion(_noise(seed=seed + 1), DT, "b")


def test_pruned_rotated_peaks_equal_the_brute_force():
    a, b = _motions()
    u1, u2 = oscillator_displacement(a, PERIODS), oscillator_displacement(b, PERIODS)
    polarised = 0.3 * u1 + 1e-3 * u2  # most angles' peaks below the pruning level
    rad = np.deg2rad(ROTD_ANGLES_DEG)
    for x, y in ((u1, u2), (u1, polarised), (u1, np.zeros_like(u1))):
        brute = np.abs(np.cos(rad)[None, :, None] * x[:, None, :] + np.sin(rad)[None, :, None] * y[:, None, :]).max(2)
        np.testing.assert_allclose(rotated_peaks(x, y), brute, rtol=1e-13, atol=0.0)
    assert rotated_peaks(u1[0], u2[0]).shape == (180,)


def test_rotd100_of_a_pair_with_h2_zero_is_the_1d_spectrum():
    a, _ = _motions()
    zero = GroundMotion(np.zeros(a.n_samples), DT, "zero")
    sa1 = response_spectrum(a, PERIODS).sa
    np.testing.assert_array_equal(rotd(a, zero, PERIODS, percentile=100), sa1)
    # the median of |cos(theta)| over theta = 0..179 deg is cos(45 deg)
    np.testing.assert_allclose(rotd(a, zero, PERIODS), sa1 / np.sqrt(2.0), rtol=1e-13)


def test_rotd_of_a_pair_with_h2_equal_h1_has_a_closed_form():
    # a_theta = h1 (cos theta + sin theta) = sqrt(2) h1 cos(theta - 45 deg): the peaks are
    # sqrt(2) |cos(theta - 45)| Sa1, whose median over the 180 whole degrees is sqrt(2) cos(45) Sa1 = Sa1,
    # largest sqrt(2) Sa1 (theta = 45), smallest 0 (theta = 135)
    a, _ = _motions()
    sa1 = response_spectrum(a, PERIODS).sa
    r0, r50, r100 = rotd(a, a, PERIODS, percentile=[0, 50, 100])
    np.testing.assert_allclose(r50, sa1, rtol=1e-13)
    np.testing.assert_allclose(r100, np.sqrt(2.0) * sa1, rtol=1e-13)
    assert np.all(r0 <= 1e-13 * sa1)


def test_rotd50_does_not_depend_on_the_sensor_orientation():
    # rotating the pair by a whole number of degrees permutes the 180 angles (mod 180 deg)
    a, b = _motions()
    pair = GroundMotionPair.from_motions(a, b)
    ref = pair.rotd_spectrum(PERIODS)
    for theta in (37.0, 90.0, 211.0):
        x, y = pair.components(theta)
        turned = rotd_spectrum(GroundMotion(x, DT, "x"), GroundMotion(y, DT, "y"), PERIODS)
        for key in ("rotd0", "rotd50", "rotd100"):
            np.testing.assert_allclose(getattr(turned, key), getattr(ref, key), rtol=1e-11, err_msg=f"{key} {theta}")
    # the geometric mean does depend on it (it is of the components as recorded)
    x, y = pair.components(37.0)
    assert not np.allclose(geomean_spectrum(GroundMotion(x, DT), GroundMotion(y, DT), PERIODS), ref.geomean, rtol=1e-3)


def test_geomean_is_the_root_of_the_product_and_the_rotds_are_ordered():
    a, b = _motions()
    sa1, sa2 = response_spectrum(a, PERIODS).sa, response_spectrum(b, PERIODS).sa
    np.testing.assert_allclose(geomean_spectrum(a, b, PERIODS), np.sqrt(sa1 * sa2), rtol=1e-15)
    spec = rotd_spectrum(a, b, PERIODS, name="ab")
    assert isinstance(spec, RotDSpectrum) and spec.name == "ab" and not spec.rotd50.flags.writeable
    np.testing.assert_array_equal(spec.rotd50, rotd(a, b, PERIODS))
    np.testing.assert_allclose(spec.geomean, np.sqrt(sa1 * sa2), rtol=1e-15)
    assert np.all(spec.rotd0 <= spec.rotd50) and np.all(spec.rotd50 <= spec.rotd100)
    assert np.all(spec.rotd100 >= np.maximum(sa1, sa2)) and np.all(spec.rotd0 <= np.minimum(sa1, sa2))
    np.testing.assert_allclose(spec.rotd50_g * 9.80665, spec.rotd50)


def test_period_zero_gives_the_rotated_pga():
    a, b = _motions()
    r0, r50, r100 = rotd(a, b, [0.0], percentile=[0, 50, 100])[:, 0]
    assert r100 >= max(a.pga, b.pga) and r0 <= min(a.pga, b.pga) and r0 <= r50 <= r100
    assert GroundMotionPair.from_motions(a, b).pga_rotd50 == r50


def test_damping_changes_the_spectrum():
    a, b = _motions()
    assert np.all(rotd(a, b, PERIODS[1:], damping=0.02) > rotd(a, b, PERIODS[1:], damping=0.10))


@pytest.mark.parametrize("args, kwargs, exc, match", [
    ((GroundMotion(np.zeros(10), DT), GroundMotion(np.zeros(11), DT), [1.0]), {}, ValueError, "same dt and length"),
    ((GroundMotion(np.zeros(10), DT), GroundMotion(np.zeros(10), 0.02), [1.0]), {}, ValueError, "same dt and length"),
    ((np.zeros(10), GroundMotion(np.zeros(10), DT), [1.0]), {}, TypeError, "a must be a GroundMotion"),
    ((GroundMotion(np.zeros(10), DT), GroundMotion(np.zeros(10), DT), [1.0]), {"percentile": 101}, ValueError,
     "percentile must be a number in"),
    ((GroundMotion(np.zeros(10), DT), GroundMotion(np.zeros(10), DT), [-1.0]), {}, ValueError, "periods must be"),
    ((GroundMotion(np.zeros(10), DT), GroundMotion(np.zeros(10), DT), [1.0]), {"damping": -0.1}, ValueError,
     "damping must be"),
])  # fmt: skip
def test_bad_input_is_refused_by_name(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        rotd(*args, **kwargs)


def test_agrees_with_pyrotd_within_one_percent():
    # pyrotd works in the frequency domain: the record must end in a long zero tail (no wrap-around)
    # and be finely sampled (its band-limited interpolation then approaches the piecewise-linear one)
    pyrotd = pytest.importorskip("pyrotd", reason="pyrotd (optional) is not installed")
    a, b = _motions()
    a, b = a.resample(DT / 4).with_tail(60.0), b.resample(DT / 4).with_tail(60.0)
    periods = np.array([0.1, 0.3, 1.0, 3.0])
    ours = rotd(a, b, periods, percentile=[0, 50, 100])
    theirs = pyrotd.calc_rotated_spec_accels(a.dt, a.acceleration, b.acceleration, 1.0 / periods, 0.05,
                                             method="rigorous")  # fmt: skip
    theirs = np.asarray(theirs.spec_accel).reshape(periods.size, 3).T
    np.testing.assert_allclose(theirs, ours, rtol=0.01)
