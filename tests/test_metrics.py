"""fpb_env.analysis.metrics on closed-form histories and against the simulator's own energy balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fpb_env import paper_bridge, simulate
from fpb_env.analysis.metrics import (
    energy_by_element,
    normalise,
    peak,
    response_measures,
    rms,
    summarise,
)  # fmt: skip
from fpb_env.motion.synthetic import kanai_tajimi


@pytest.fixture(scope="module")
def gm():
    return kanai_tajimi(np.random.default_rng(4), 0.5, 8.0, 0.01, name="kt4")


def test_sine_rms_and_peak():
    t = np.linspace(0.0, 3.0, 30001)  # three whole periods of 1 s
    x = 2.5 * np.sin(2 * np.pi * t)
    assert peak(x) == pytest.approx(2.5, rel=1e-8)
    assert rms(x, t) == pytest.approx(2.5 / math.sqrt(2.0), rel=1e-7)
    # max over columns; a constant's RMS is itself
    two = np.column_stack([x, np.full_like(t, -4.0)])
    assert rms(two, t) == pytest.approx(4.0, rel=1e-12)
    assert peak(two) == 4.0


def test_rms_triangle_wave():
    t = np.linspace(0.0, 1.0, 4001)
    x = 1.0 - 2.0 * np.abs(t - 0.5) * 2.0  # a triangle from -1 to 1 and back: RMS = 1/sqrt(3)
    assert rms(x, t) == pytest.approx(1.0 / math.sqrt(3.0), rel=1e-5)


def test_measures_match_the_result(gm):
    res = simulate(paper_bridge("hinged", ground_load="complete"), gm, dt=0.005)
    j = response_measures(res)
    pk = res.peaks()
    assert j["J1"] == pytest.approx(1e3 * max(pk["VP1"], pk["VP2"]))
    assert j["J2"] == pytest.approx(1e3 * max(pk["MP1"], pk["MP2"]))
    assert j["J3"] == pytest.approx(1e-2 * max(pk["DB1"], pk["DB2"]))
    assert j["J9"] == pytest.approx(1e3 * pk["AR"] / 7.7e6)
    assert j["J4"] == pytest.approx(np.abs(res.deck_acceleration).max())
    assert 0.0 < j["J5"] < j["J1"] and 0.0 < j["J7"] < j["J3"]
    assert j["J10"] == 0.0  # no device on the hinged bridge


def test_energy_by_element_matches_the_energy_balance(gm):
    res = simulate(paper_bridge("device", ground_load="complete"), gm, dt=0.005, capacity=[1, 1, 0.05])
    e_in, e_fr = energy_by_element(res)
    assert e_in == pytest.approx(res.energy.input[-1], rel=1e-10)
    assert e_fr.sum() == pytest.approx(res.energy.friction[-1], rel=1e-10)
    assert np.all(e_fr >= 0.0)
    # the device slides at its capacity: dissipation = capacity x travel (closed form)
    dev = res.model.device_index
    cap = 0.05 * res.model.friction[dev].normal_load
    travel = np.abs(np.diff(res.response["deck_end_left"])).sum()
    assert e_fr[dev] == pytest.approx(cap * travel, rel=0.02)
    j = response_measures(res)
    assert 0.0 < j["J10"] < 1.0 and j["J10"] == pytest.approx(e_fr[dev] / e_in)
    assert j["J10"] + j["bearing_dissipation"] <= 1.0 + 1e-9


def test_normalise_and_summarise():
    a = {f"J{k}": float(k) for k in range(1, 11)}
    ref = {f"J{k}": 2.0 * k for k in range(1, 9)}
    out = normalise(a, conventional=ref, isolated=a)
    assert out["J3_conv"] == pytest.approx(0.5) and out["J3_iso"] == 1.0
    assert "J9_iso" not in out and out["J9"] == 9.0
    zero = normalise({**a, "J1": 0.0}, isolated={**ref, "J1": 0.0})
    assert zero["J1_iso"] == 0.0
    assert normalise(a, isolated={**ref, "J1": 0.0})["J1_iso"] == math.inf
    s = summarise([{"J1": 1.0, "x": 0.5}, {"J1": 3.0, "x": 0.25}])
    assert s["mean"] == {"J1": 2.0, "x": 0.375} and s["worst"]["J1"] == 3.0 and s["n"] == 2
