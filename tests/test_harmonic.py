"""The paper's harmonic verification (Figures 3-8) on the isolated bridge, Coulomb mu = 0.10."""

from __future__ import annotations

import numpy as np
import pytest

import fpb_env
from fpb_env import CoulombFriction, GroundMotion, MokhaFriction, modal_analysis, paper_bridge, simulate

g = 9.81
MU = 0.10
BRIDGE = paper_bridge("isolated", friction=CoulombFriction(MU))
# omega_1: the isolated bridge with the bearings replaced by their pendulum springs
OMEGA1 = modal_analysis(fpb_env.assemble(BRIDGE)).omega[0]


def _run(r, ratio, dt, n_cycles, bridge=BRIDGE):
    Om = r * OMEGA1
    t = np.arange(0, n_cycles * 2 * np.pi / Om + 1e-9, 0.0005)
    return simulate(bridge, GroundMotion(ratio * MU * g * np.sin(Om * t), 0.0005), dt=dt), Om


def test_first_frequency_is_pendulum_series_pier():
    assert 2 * np.pi / OMEGA1 == pytest.approx(1.80, abs=0.01)


def test_resonance_spectrum_has_odd_harmonics():
    res, Om = _run(1.0, 1.5, 0.005, 30)
    a = res.deck_acceleration[:, 0]
    spec = np.abs(np.fft.rfft(a * np.hanning(a.size)))
    ratio = np.fft.rfftfreq(a.size, res.dt) * 2 * np.pi / Om

    def peak(h):
        i = np.argmin(np.abs(ratio - h))
        return spec[i - 3 : i + 4].max() / spec.max()

    for odd, even in ((3, 2), (5, 4), (7, 6)):
        assert peak(odd) > 100 * peak(even)
    assert peak(3) > peak(5) > peak(7) > 1e-3  # a square-wave-like friction force
    # the friction force is a square wave of +-mu W once sliding has started
    f = res.friction_force[:, 0] / res.model.friction[0].normal_load
    late = res.time > res.time[-1] / 2
    assert np.all(np.isclose(np.abs(f[late]), MU) | (res.status[late, 0] == 0))


@pytest.mark.parametrize("r", [1.0, 3.0, 5.0])
def test_loops_converge_as_dt_falls(r):
    ref, _ = _run(r, 1.5, 0.0005, 10 * r)
    s_ref = ref.bearing_sliding[:, 0]
    errors = []
    for dt in (0.02, 0.01, 0.005, 0.002):
        res, _ = _run(r, 1.5, dt, 10 * r)
        s = np.interp(ref.time, res.time, res.bearing_sliding[:, 0])
        errors.append(np.sqrt(np.mean((s - s_ref) ** 2) / np.mean(s_ref**2)))
    assert all(a > b for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 1e-3


def test_mokha_loop_between_mu_min_and_mu_max():
    bridge = paper_bridge("isolated", friction=MokhaFriction(0.10, 0.072, 20.0))
    res, _ = _run(0.6, 1.5, 0.01, 10, bridge)
    f = np.abs(res.friction_force[:, 0]) / res.model.friction[0].normal_load
    sl = res.status[:, 0] != 0
    assert sl.any()
    assert f[sl].min() >= 0.072 - 1e-12 and f[sl].max() <= 0.10 + 1e-12
    assert f[sl].max() > 0.095  # the loop reaches mu_max at speed
