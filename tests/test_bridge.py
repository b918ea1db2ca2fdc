"""Bridge specs: presets equal bridge_spec.json; bad input names the field and the value."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

import fpb_env
from fpb_env import Bearing, GroundMotion, MemberSection, MokhaFriction, paper_bridge, simulate
from fpb_env.model.assembly import bearing_loads

from conftest import PAPER


def test_paper_defaults_equal_bridge_spec_json():
    path = PAPER / "bridge_spec.json"
    if not path.exists():
        pytest.skip("bridge_spec.json not available")
    ref = json.loads(path.read_text())
    b = paper_bridge("isolated")
    assert b.spans == tuple(ref["deck"]["spans_m"])
    assert b.deck.area == ref["deck"]["area_m2"] and b.deck.inertia == ref["deck"]["inertia_m4"]
    assert b.deck.elastic_modulus == ref["deck"]["E_Pa"] and b.deck.density == ref["deck"]["density_kg_m3"]
    assert b.pier_heights == (ref["piers"]["height_m"],) * ref["piers"]["count"]
    assert b.pier.area == ref["piers"]["area_m2"] and b.pier.inertia == ref["piers"]["inertia_m4"]
    assert b.elements_per_span == ref["discretization"]["elements_per_span"] == b.elements_per_pier
    assert b.mass_model == ref["discretization"]["mass"]
    assert b.damping.kind == "stiffness" and b.damping.beta == ref["damping"]["beta_s"]
    fr = ref["bearings"]["friction"]
    for brg in b.bearings:
        assert brg.radius == ref["bearings"]["radius_m"]
        assert brg.friction == MokhaFriction(fr["mu_max"], fr["mu_min"], fr["a_s_per_m"])
    np.testing.assert_allclose(bearing_loads(b), ref["bearings"]["vertical_load_N"])
    assert b.ground_load == "free" and b.gravity == ref["g"]
    alt = ref["alternatives"]
    c = paper_bridge("isolated", variant="coulomb")
    assert c.bearings[0].friction.mu == alt["coulomb"]["friction"]["mu"]
    assert c.bearings[0].radius == alt["coulomb"]["R_m"] and c.damping.beta == alt["coulomb"]["beta_s"]
    r = paper_bridge("isolated", variant="round_values")
    assert r.spans == tuple(alt["round_values"]["spans_m"]) and r.damping.beta == alt["round_values"]["beta_s"]


def test_configurations():
    conv, iso, hin = (fpb_env.assemble(paper_bridge(c)) for c in ("conventional", "isolated", "hinged"))
    assert conv.n_friction == 0 and iso.n_friction == 2 and hin.n_friction == 2
    assert "AR_left" in hin.output_labels and "AR_left" not in iso.output_labels
    # the paper's horizontal model: deck ux at A1, P1, P2, A2 and pier-top ux, rz
    assert iso.n_dof == 8 and hin.n_dof == 7 and conv.n_dof == 6


def test_static_reaction_and_weight_ratio():
    b = paper_bridge("isolated", vertical_load="static")
    W_deck = b.deck_mass * b.gravity
    np.testing.assert_allclose(bearing_loads(b) / W_deck, [1.1 / 3, 1.1 / 3], rtol=1e-9)  # 3-span beam
    heavy = paper_bridge("isolated", weight_ratio=2.0)
    np.testing.assert_allclose(bearing_loads(heavy), 2 * bearing_loads(paper_bridge("isolated")))
    held = paper_bridge("isolated", weight_ratio=2.0, scale_bearing_loads=False)
    np.testing.assert_allclose(bearing_loads(held), bearing_loads(paper_bridge("isolated")))
    assert heavy.deck_mass == pytest.approx(2 * paper_bridge("isolated").deck_mass)


@pytest.mark.parametrize(
    ("build", "field", "value"),
    [
        (lambda: MemberSection(-1.0, 1.0, 1.0, 1.0), "area", "-1.0"),
        (lambda: MemberSection(1.0, 1.0, 0.0, 1.0), "elastic_modulus", "0.0"),
        (lambda: MemberSection(1.0, 1.0, 1.0, -2400.0), "density", "-2400.0"),
        (lambda: paper_bridge("isolated", spans=(29.7, -1.0, 29.7)), "spans[1]", "-1.0"),
        (lambda: paper_bridge("isolated", pier_height=0.0), "pier_heights[0]", "0.0"),
        (lambda: Bearing(radius=0.0), "radius", "0.0"),
        (lambda: Bearing(radius=-1.0), "radius", "-1.0"),
        (lambda: MokhaFriction(1.2, 0.1, 10.0), "mu_max", "1.2"),
        (lambda: MokhaFriction(0.05, -0.01, 10.0), "mu_min", "-0.01"),
        (lambda: MokhaFriction(0.05, 0.08, 10.0), "mu_min", "0.08"),
        (lambda: fpb_env.CoulombFriction(1.0), "mu", "1.0"),
        (lambda: paper_bridge("isolated", weight_ratio=0.0), "weight_ratio", "0.0"),
        (lambda: paper_bridge("hinged", abutment_stiffness_ratio=-5.0), "stiffness_ratio", "-5.0"),
        (lambda: paper_bridge("hinged", abutment_stiffness_ratio=0.0), "stiffness_ratio", "0.0"),
        (lambda: paper_bridge("isolated", vertical_load=-1.0), "vertical_load", "-1.0"),
        (lambda: GroundMotion([0.0, np.nan, 1.0], 0.01), "acceleration", "nan"),
        (lambda: GroundMotion([0.0, np.inf, 1.0], 0.01), "acceleration", "inf"),
        (lambda: GroundMotion([0.0, 1.0], 0.0), "dt", "0.0"),
        (lambda: fpb_env.Stepper(paper_bridge("isolated"), -0.01), "dt", "-0.01"),
        (lambda: paper_bridge("nonsense"), "configuration", "nonsense"),
        (lambda: paper_bridge("isolated", elements_per_span=0), "elements_per_span", "0"),
    ],
)
def test_bad_input_names_field_and_value(build, field, value):
    with pytest.raises(ValueError) as err:
        build()
    assert field in str(err.value) and value in str(err.value)


def test_unknown_override_is_type_error():
    with pytest.raises(TypeError, match="radiuss"):
        paper_bridge("isolated", radiuss=1.0)


def test_large_dt_warns_once():
    gm = GroundMotion(np.zeros(100), 0.01)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        simulate(paper_bridge("conventional"), gm, dt=0.3)  # conventional first mode 0.45 s
    assert sum("exceeds half the period" in str(w.message) for w in rec) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(paper_bridge("conventional"), gm, dt=0.01)


def test_flat_slider_and_inf_radius():
    b = paper_bridge("isolated", radius=math.inf)
    res = simulate(b, GroundMotion(np.sin(np.linspace(0, 20, 1001)) * 3.0, 0.01), dt=0.01)
    assert np.all(np.isfinite(res.displacement)) and res.peaks()["S1"] > 0
