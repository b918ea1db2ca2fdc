"""Range guards and strict validation of specs, presets, friction laws and ground motions."""

from __future__ import annotations

import dataclasses
import math
import pickle
import warnings

import numpy as np
import pytest

import fpb_env
from fpb_env import Bearing, BridgeSpec, CoulombFriction, Damping, GroundMotion, MokhaFriction, paper_bridge
from fpb_env.motion import synthetic
from fpb_env.motion.synthetic import default_motion
from fpb_env.sim.energy import EnergyTerms


@pytest.fixture(scope="module")
def short():
    return default_motion(0).truncated(2.0)


# --- energy residual -----------------------------------------------------------------------
def test_overflowing_record_stops_the_run_or_reports_a_non_finite_residual(short):
    # the stepping core now stops a state out of range (sim.simulator); the residual is the last line
    huge = GroundMotion(short.acceleration / short.pga * 9.81e300, short.dt, "huge")
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = fpb_env.simulate(paper_bridge("isolated"), huge)
        except ValueError as exc:
            assert "step" in str(exc) and "t = " in str(exc), exc
            return
        res = r.energy_residual
    assert not math.isfinite(res), f"an overflowed energy balance reported {res!r}"


@pytest.mark.parametrize("bad, expect", [(np.nan, "nan"), (np.inf, "inf")])
def test_residual_of_non_finite_terms(bad, expect):
    z = np.zeros(3)
    e = EnergyTerms(np.array([0.0, 1.0, bad]), z, z, z, z)
    assert repr(e.residual) == expect
    assert EnergyTerms(z, z, z, z, z).residual == 0.0


def test_degenerate_bridge_warns_with_the_suspect_fields():
    from fpb_env.sim.checks import check_energy_balance

    with pytest.warns(UserWarning, match=r"spans\[0\]"):
        spec = paper_bridge("isolated", spans=(1e-6, 1e-6, 1e-6))
    with pytest.warns(UserWarning, match=r"energy balance .* fails.*suspect parameters: spans\[0\] = 1e-06"):
        res = check_energy_balance(fpb_env.assemble(spec))
    assert res > 1e3


def test_sound_bridge_passes_the_check_once_and_is_cached():
    from fpb_env.sim.checks import check_energy_balance

    model = fpb_env.assemble(paper_bridge("isolated"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check_energy_balance(model) < 1e-6
        assert check_energy_balance(model) < 1e-6  # cached: no second run


@pytest.mark.parametrize("field, value", [("density", 1e-6), ("elastic_modulus", 1e3)])
def test_extreme_section_values_warn_by_name(field, value):
    with pytest.warns(UserWarning, match=field):
        dataclasses.replace(fpb_env.model.presets.DECK, **{field: value})


def test_presets_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for config in ("conventional", "isolated", "hinged", "device"):
            paper_bridge(config)


def test_huge_mesh_is_refused_before_assembly():
    with pytest.raises(ValueError, match="elements_per_span"):
        paper_bridge("isolated", elements_per_span=10**6)


# --- booleans must be bool, numbers must be numbers, each named -----------------------------
@pytest.mark.parametrize("value", ["no", "False", 0, 1, None])
def test_scale_bearing_loads_must_be_bool(value):
    with pytest.raises(TypeError, match="scale_bearing_loads"):
        paper_bridge("isolated", scale_bearing_loads=value)


def test_spec_bool_field_must_be_bool():
    spec = paper_bridge("isolated")
    with pytest.raises(TypeError, match="scale_bearing_loads"):
        dataclasses.replace(spec, scale_bearing_loads="yes")


def test_kanai_tajimi_baseline_correction_must_be_bool():
    with pytest.raises(TypeError, match="baseline_correction"):
        synthetic.kanai_tajimi(np.random.default_rng(0), baseline_correction="no")


@pytest.mark.parametrize("name, value", [
    ("radius", "big"), ("radius", True), ("weight_ratio", "1"), ("vertical_load", [1.0]),
    ("abutment_stiffness_ratio", "stiff"), ("abutment_node_mass", -1.0), ("device_capacity", "x"),
    ("damping", "x"), ("damping", -1.0), ("gravity", True), ("spans", 3.0), ("spans", "abc"),
    ("variant", ["identified"]), ("friction", 0.05),
])  # fmt: skip
def test_preset_overrides_are_named(name, value):
    config = "device" if name.startswith(("abutment", "device")) else "isolated"
    with pytest.raises((TypeError, ValueError), match=name):
        paper_bridge(config, **{name: value})


@pytest.mark.parametrize("make, name", [
    (lambda: CoulombFriction(True), "mu"),
    (lambda: CoulombFriction(1.0), "mu"),
    (lambda: CoulombFriction(-0.1), "mu"),
    (lambda: MokhaFriction(0.05, 0.03, "fast"), "rate"),
    (lambda: MokhaFriction(1.2, 0.03, 1.0), "mu_max"),
    (lambda: Damping("stiffness", beta="x"), "beta"),
    (lambda: Bearing("fpb", radius="r"), "radius"),
    (lambda: GroundMotion([0.0, 1.0], True), "dt"),
    (lambda: GroundMotion([True, False], 0.01), "acceleration"),
    (lambda: GroundMotion([1j, 2j], 0.01), "acceleration"),
    (lambda: GroundMotion(np.zeros(3), 1.7e308), "dt"),
    (lambda: GroundMotion([0.0, 1.0], 0.01, metadata=3), "metadata"),
    (lambda: GroundMotion([0.0, 1.0], 0.01).scaled(True), "factor"),
    (lambda: synthetic.kanai_tajimi(np.random.default_rng(0), pga_g=1e308), "pga_g"),
    (lambda: synthetic.kanai_tajimi(np.random.default_rng(0), zeta_g=1e-300), "zeta_g"),
    (lambda: synthetic.kanai_tajimi(np.random.default_rng(0), duration=1e9, dt=1e-6), "dt"),
    (lambda: synthetic.kanai_tajimi(np.random.default_rng(0), site=["firm"]), "site"),
    (lambda: synthetic.harmonic(1.0, True, 1.0, 0.01), "omega"),
    (lambda: fpb_env.model.friction.friction_from_dict({"law": "coulomb"}), "mu"),
    (lambda: fpb_env.model.friction.friction_from_dict("coulomb"), "friction"),
])  # fmt: skip
def test_numeric_arguments_are_named(make, name):
    with pytest.raises((TypeError, ValueError), match=name):
        make()


def test_spec_fields_are_type_checked():
    spec = paper_bridge("isolated")
    for field, value in (("deck", 3.0), ("damping", 0.01), ("bearings", (1, 2)), ("name", 5)):
        with pytest.raises(TypeError, match=field):
            dataclasses.replace(spec, **{field: value})
    with pytest.raises(TypeError, match="spans"):
        BridgeSpec(spans=30.0, deck=spec.deck, pier_heights=(), pier=spec.pier, bearings=())


# --- frozen records stay frozen through pickle ---------------------------------------------
def test_unpickled_ground_motion_is_frozen(short):
    back = pickle.loads(pickle.dumps(short))
    assert back == short and back.metadata == short.metadata
    assert not back.acceleration.flags.writeable
    with pytest.raises(ValueError):
        back.acceleration[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        back.dt = 0.02


def test_specs_round_trip_pickle_frozen():
    spec = paper_bridge("device")
    back = pickle.loads(pickle.dumps(spec))
    assert back == spec
    with pytest.raises(dataclasses.FrozenInstanceError):
        back.weight_ratio = 2.0
    assert pickle.loads(pickle.dumps(MokhaFriction(0.05, 0.03, 1.0))) == MokhaFriction(0.05, 0.03, 1.0)


def test_check_wired_into_stepper_does_not_recurse(monkeypatch, short):
    """The lead's one-line wiring (``check_energy_balance(self.model)`` in ``Stepper.__init__``)."""
    from fpb_env.sim import checks, simulator

    calls = []
    original = simulator.Stepper.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        calls.append(checks.check_energy_balance(self.model))

    monkeypatch.setattr(simulator.Stepper, "__init__", init)
    spec = paper_bridge("isolated", radius=0.9123)  # a spec not checked before
    r = fpb_env.simulate(spec, short)
    assert np.isfinite(r.displacement).all()
    assert len(calls) == 2 and math.isnan(calls[0]) and calls[1] < 1e-6  # the check's own run, then ours
    fpb_env.simulate(spec, short)
    assert calls[2] == calls[1]  # cached by the spec


def test_simulation_result_round_trips_pickle(short):
    r = fpb_env.simulate(paper_bridge("isolated"), short)
    back = pickle.loads(pickle.dumps(r))
    assert np.array_equal(back.displacement, r.displacement) and back.peaks() == r.peaks()
    with pytest.raises(dataclasses.FrozenInstanceError):
        back.dt = 0.02


@pytest.mark.parametrize("kw, name", [
    ({"omega_g": 5e-324}, "omega_g"), ({"omega_g": 1e300}, "omega_g"), ({"zeta_g": 1e300}, "zeta_g"),
    ({"omega_g": 1e-6}, "omega_g"), ({"omega_f": 1e6}, "omega_f"),
])  # fmt: skip
def test_kanai_tajimi_filter_extremes_are_named(kw, name):
    with pytest.raises(ValueError, match=name):
        synthetic.kanai_tajimi(np.random.default_rng(0), duration=2.0, **kw)


@pytest.mark.parametrize("name, value", [("pier_height", 1e-300), ("pier_height", 5.6e102), ("pier_height", 1e7),
                                         ("spans", (1e-9, 30.0, 30.0)), ("spans", (30.0, 1e7, 30.0)),
                                         ("weight_ratio", 8.4e301)])  # fmt: skip
def test_lengths_beyond_float64_assembly_are_refused(name, value):
    # found by the fuzz suite: a ZeroDivisionError, an OverflowError, an asymmetric matrix
    with pytest.raises(ValueError, match=name):
        paper_bridge("conventional", **{name: value})
