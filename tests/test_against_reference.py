"""The constant-step exact method against the independent event-driven reference (solve_ivp)."""

from __future__ import annotations

import numpy as np
import pytest

import fpb_env
from fpb_env import GroundMotion, paper_bridge, simulate

from conftest import paper_record, sdof_fpb
from reference_event import piecewise_linear, simulate_event_driven


def _reference(model, gm: GroundMotion, t_end: float):
    fr = model.friction
    ag = piecewise_linear(gm.time, gm.acceleration)
    t_eval = np.arange(0.0, t_end + 1e-12, 0.001)
    return simulate_event_driven(
        model.mass, model.damping, model.stiffness, model.friction_location, model.ground_load, ag,
        t_end, np.array([e.normal_load for e in fr]), np.array([e.mu_max for e in fr]),
        np.array([e.mu_min for e in fr]), np.array([e.rate for e in fr]), t_eval=t_eval,
    )  # fmt: skip


def _peak_errors(model, gm, ref, dt, t_end):
    res = simulate(model, gm, dt=dt, duration=t_end)
    rows = model.outputs
    ours = np.abs(res.displacement @ rows.T).max(axis=0)
    theirs = np.abs(ref["q"] @ rows.T).max(axis=0)
    keep = theirs > 1e-6 * theirs.max()
    f_err = np.abs(np.abs(res.friction_force).max(0) / np.abs(ref["f"]).max(0) - 1)
    return np.max(np.abs(ours[keep] / theirs[keep] - 1)), float(f_err.max())


def test_single_bearing_strong_record():
    kobe = paper_record("kobe").truncated(20.0)
    model = sdof_fpb(0.05, R=1.5, mu_min=0.035, rate=20.0)
    ref = _reference(model, kobe, 20.0)
    errs = [_peak_errors(model, kobe, ref, dt, 20.0)[0] for dt in (0.02, 0.01, 0.005)]
    assert errs[2] < 0.01
    assert errs[0] > errs[2]


@pytest.mark.parametrize("config", ["isolated", "hinged"])
def test_two_bearing_bridge_kobe(config):
    kobe = paper_record("kobe").truncated(15.0)
    model = fpb_env.assemble(paper_bridge(config))
    ref = _reference(model, kobe, 15.0)
    e05, f05 = _peak_errors(model, kobe, ref, 0.005, 15.0)
    e20, _ = _peak_errors(model, kobe, ref, 0.02, 15.0)
    assert e05 < 0.01, e05
    assert e20 > e05
