"""The 2-D bridge model (issue 21, section 1): BiaxialBridgeSpec, the transverse assembly, BiaxialModel.

Closed forms, as pycba tests: a plan beam simply supported on two shear keys (the one-element
consistent-mass eigenvalues exactly, Euler-Bernoulli's pi^2 sqrt(EI/m)/L^2 as the mesh refines),
a rigid deck on two pier cantilevers 3 E I_t / h^3; the rigid-deck limit in which the modes the
ground excites have the same periods and effective masses in both directions; the same mass in
both directions; bad input refused by name. Units SI.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from fpb_env.biaxial.model import BiaxialModel, assemble_biaxial
from fpb_env.biaxial.spec import (
    DECK_PLAN_INERTIA,
    PIER_INERTIA_TRANSVERSE,
    BiaxialBridgeSpec,
    biaxial_paper_bridge,
)
from fpb_env.biaxial.transverse import assemble_transverse
from fpb_env.model.assembly import assemble
from fpb_env.model.bridge import Abutment, MemberSection
from fpb_env.model.loads import bearing_loads
from fpb_env.model.presets import CONFIGURATIONS, DECK, PIER, paper_bridge

H = 8.0  # [m] the paper's pier height


def _modes(model) -> tuple[np.ndarray, np.ndarray]:
    """Periods [s] and effective mass ratios [-] (scipy directly: modal_analysis zeroes the long
    isolation periods next to a deck made 1e4 times stiffer)."""
    w2, phi = scipy.linalg.eigh(model.stiffness, model.mass)
    r = model.influence
    ratio = (phi.T @ model.mass @ r) ** 2 / (r @ model.mass @ r)
    return 2.0 * np.pi / np.sqrt(w2), ratio


def _rigid_deck(configuration: str, **overrides) -> BiaxialBridgeSpec:
    """The paper's bridge with a deck 500 times stiffer axially and ~1.7e5 times in plan."""
    spec = paper_bridge(configuration, **overrides)
    spec = spec.with_(deck=MemberSection(DECK.area, DECK.inertia, 1.0e13, DECK.density))
    return BiaxialBridgeSpec(spec, deck_plan_inertia=1.0e4, pier_inertia_transverse=None)


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_x_is_the_1d_model_bit_for_bit(configuration):
    x = assemble_biaxial(biaxial_paper_bridge(configuration)).x
    ref = assemble(paper_bridge(configuration))
    for name in ("mass", "damping", "stiffness", "friction_location", "ground_load", "influence", "outputs"):
        assert np.array_equal(getattr(x, name), getattr(ref, name)), name
    assert x.dof_labels == ref.dof_labels and x.output_labels == ref.output_labels
    assert x.friction == ref.friction and x.spec == ref.spec


def test_the_paper_bridge_defaults_are_the_named_rectangles():
    assert DECK_PLAN_INERTIA == pytest.approx(3.57 * 10.0**2 / 12.0, rel=1e-12)  # A b^2/12, b = 10 m
    depth = math.sqrt(12.0 * PIER.inertia / PIER.area)  # along the deck: b d^3/12 = I with b d = A
    width = PIER.area / depth
    assert (round(depth, 2), round(width, 2)) == (1.37, 2.98)
    assert PIER_INERTIA_TRANSVERSE == pytest.approx(depth * width**3 / 12.0, rel=1e-12)
    assert round(PIER_INERTIA_TRANSVERSE, 2) == 3.04
    b = biaxial_paper_bridge()
    t = b.transverse
    assert (t.deck.inertia, t.pier.inertia) == (DECK_PLAN_INERTIA, PIER_INERTIA_TRANSVERSE)
    assert (t.deck.area, t.pier.area, t.spans, t.pier_heights) == (DECK.area, PIER.area, b.longitudinal.spans,
                                                                   b.longitudinal.pier_heights)  # fmt: skip
    assert t.pier_hinges is None and t.damping == b.longitudinal.damping
    assert b.coupling == "circular"


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_transverse_abutments_follow_the_longitudinal_ones(configuration):
    b = biaxial_paper_bridge(configuration, abutment_stiffness_ratio=2.0) if configuration in ("hinged", "device") \
        else biaxial_paper_bridge(configuration)  # fmt: skip
    assert b.left_abutment_transverse == b.longitudinal.left_abutment
    assert b.right_abutment_transverse == b.longitudinal.right_abutment
    assert b.transverse.left_abutment == b.longitudinal.left_abutment


@pytest.mark.parametrize("overrides", [{}, {"vertical_load": "static", "weight_ratio": 1.3},
                                       {"vertical_load": "static", "weight_ratio": 0.7, "scale_bearing_loads": False},
                                       {"friction": "coulomb", "weight_ratio": 1.2}])  # fmt: skip
def test_each_bearing_has_the_same_load_and_law_in_both_directions(overrides):
    b = biaxial_paper_bridge("isolated", **overrides)
    assert np.array_equal(bearing_loads(b.transverse), bearing_loads(b.longitudinal))
    m = assemble_biaxial(b)
    assert m.pairs == ((0, 0), (1, 1))
    for ix, iy in m.pairs:
        assert m.x.friction[ix] == m.y.friction[iy]
        assert m.x.friction[ix].kind == "bearing"
    # the pendulum spring W/R on the bearing in each direction: K's coupling of deck and pier top
    for model in (m.x, m.y):
        i, j = model.dof_labels.index("deck[1].ux"), model.dof_labels.index("pier1[1].ux")
        assert -model.stiffness[i, j] == pytest.approx(m.x.friction[0].normal_load / 0.778, rel=1e-12)


def test_pairs_labels_and_counts():
    m = assemble_biaxial(biaxial_paper_bridge("device", device_capacity=5.0e6))
    assert isinstance(m, BiaxialModel)
    assert m.pairs == ((0, 0), (1, 1)) and m.coupled_pairs == m.pairs and m.n_bearings == 2
    assert m.labels == ("bearing1.x", "bearing2.x", "device_left.x", "bearing1.y", "bearing2.y", "device_left.y")
    assert m.n_friction == 6 == len(m.friction) and m.n_dof == m.x.n_dof + m.y.n_dof
    dev = m.y.friction[m.y.device_index]
    assert (dev.kind, dev.normal_load) == ("device", 5.0e6)
    unc = assemble_biaxial(biaxial_paper_bridge("isolated", coupling="uncoupled"))
    assert unc.coupling == "uncoupled" and unc.coupled_pairs == () and unc.pairs == ((0, 0), (1, 1))
    conv = assemble_biaxial(biaxial_paper_bridge("conventional"))
    assert conv.pairs == () and conv.n_friction == 0


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
def test_transverse_labels_are_the_1d_ones(configuration):
    m = assemble_biaxial(biaxial_paper_bridge(configuration))
    assert m.y.output_labels == m.x.output_labels
    assert set(m.x.dof_labels) <= set(m.y.dof_labels)  # plus the deck's plan rotations
    assert not any(lab.endswith(".uy") for lab in m.y.dof_labels)  # the deck's axial DOFs: dropped
    assert np.array_equal(m.y.influence, [float(lab.endswith(".ux")) for lab in m.y.dof_labels])


def test_a_plan_beam_on_two_shear_keys_one_element_closed_form():
    # one consistent beam element, both ends held transversely, plan rotations free: the 2x2
    # eigenproblem EI/L [4 2; 2 4] = w^2 m L^2/420 [4 -3; -3 4] gives 120 and 2520 EI/(m L^4)
    b = biaxial_paper_bridge("hinged", spans=(30.0,), ground_load="complete",
                             right_abutment_transverse=Abutment("hinge"))  # fmt: skip
    y = assemble_biaxial(b).y
    assert y.dof_labels == ("deck[0].rz", "deck[1].rz")
    w2 = scipy.linalg.eigh(y.stiffness, y.mass, eigvals_only=True)
    EI, m, L = DECK.elastic_modulus * DECK_PLAN_INERTIA, DECK.density * DECK.area, 30.0
    np.testing.assert_allclose(w2, [120.0 * EI / (m * L**4), 2520.0 * EI / (m * L**4)], rtol=1e-12)


@pytest.mark.parametrize("weight_ratio", [1.0, 1.5])
def test_a_plan_beam_converges_to_euler_bernoulli(weight_ratio):
    # simply supported in plan: w_1 = pi^2 / L^2 sqrt(E I_plan / (beta rho A)); the consistent
    # mass converges as h^4 (measured: 2.6e-4 with 4 elements, 1.6e-5 with 8)
    L = 30.0
    b = biaxial_paper_bridge("hinged", spans=(L,), elements_per_span=8, weight_ratio=weight_ratio,
                             right_abutment_transverse=Abutment("hinge"))  # fmt: skip
    T, _ = _modes(assemble_biaxial(b).y)
    w1 = math.pi**2 / L**2 * math.sqrt(DECK.elastic_modulus * DECK_PLAN_INERTIA / (weight_ratio * DECK.density
                                                                                   * DECK.area))  # fmt: skip
    assert 2.0 * math.pi / T[0] / w1 - 1.0 == pytest.approx(0.0, abs=3e-5)
    assert 2.0 * math.pi / T[0] > w1  # consistent mass: from above


def test_a_rigid_deck_on_two_pier_cantilevers_closed_form():
    # pinned bearings, lumped masses (half of each pier at its top), a rigid deck: the first mode
    # the ground excites is the deck on two cantilevers 3 E I / h^3, with I_t across the deck
    spec = paper_bridge("conventional", mass_model="lumped")
    spec = spec.with_(deck=MemberSection(DECK.area, DECK.inertia, 1.0e13, DECK.density))
    m = assemble_biaxial(BiaxialBridgeSpec(spec, 1.0e4, pier_inertia_transverse=PIER_INERTIA_TRANSVERSE))
    mass = spec.deck_mass + PIER.density * PIER.area * H  # [kg]
    for model, inertia in ((m.x, PIER.inertia), (m.y, PIER_INERTIA_TRANSVERSE)):
        T, ratio = _modes(model)
        k = 2.0 * 3.0 * PIER.elastic_modulus * inertia / H**3
        first = int(np.argmax(ratio))
        assert ratio[first] == pytest.approx(1.0, abs=1e-6)
        assert T[first] == pytest.approx(2.0 * math.pi * math.sqrt(mass / k), rel=1e-4)


@pytest.mark.parametrize("configuration", ["isolated", "conventional", "device"])
def test_rigid_deck_limit_the_excited_modes_agree_in_both_directions(configuration):
    # with the same pier section both ways and a rigid deck the two directions differ only by the
    # deck's plan rotation, which a symmetric bridge's ground motion does not excite: the modes
    # the ground excites have the same periods and effective masses (the limit of a deck axially
    # rigid vs rigid in plan; measured 1e-6 here). The transverse model has the extra rotation
    # modes, with zero effective mass.
    m = assemble_biaxial(_rigid_deck(configuration))
    (Tx, ex), (Ty, ey) = _modes(m.x), _modes(m.y)
    kx, ky = ex > 1e-6, ey > 1e-6
    assert kx.sum() == ky.sum() >= 2
    np.testing.assert_allclose(Ty[ky], Tx[kx], rtol=1e-4)
    np.testing.assert_allclose(ey[ky], ex[kx], atol=1e-5)
    assert m.y.n_dof > m.x.n_dof
    # the real deck is not rigid in plan: the same comparison fails by more than 0.5 %
    real = paper_bridge(configuration)
    m = assemble_biaxial(BiaxialBridgeSpec(real, deck_plan_inertia=DECK_PLAN_INERTIA))
    (Tx, ex), (Ty, ey) = _modes(m.x), _modes(m.y)
    assert abs(Ty[np.argmax(ey)] / Tx[np.argmax(ex)] - 1.0) > 5e-3


@pytest.mark.parametrize(("configuration", "overrides"), [
    ("isolated", {}), ("conventional", {}), ("device", {"abutment_stiffness_ratio": 2.0}),
    ("hinged", {"ground_load": "complete"}), ("hinged", {"ground_load": "complete", "elements_per_span": 3}),
    ("isolated", {"mass_model": "lumped", "weight_ratio": 1.4}),
])  # fmt: skip
def test_the_mass_is_the_same_in_both_directions(configuration, overrides):
    b = biaxial_paper_bridge(configuration, **overrides)
    m = assemble_biaxial(b)
    mx, my = -m.x.influence @ m.x.ground_load, -m.y.influence @ m.y.ground_load  # r^T M r [kg]
    assert my == pytest.approx(mx, rel=1e-12)
    if configuration in ("isolated", "conventional"):  # nothing held: the deck and every free pier mass
        pier_top = PIER.density * PIER.area * H * (0.5 if b.longitudinal.mass_model == "lumped" else 156.0 / 420.0)
        assert mx == pytest.approx(b.longitudinal.deck_mass + 2 * pier_top, rel=1e-12)


def test_the_free_ground_load_drops_what_a_shear_key_holds():
    # with the paper's "free" load a held end drops its node's coupling mass, which differs between
    # the axial (1/6 m) and the bending (54/420 m) consistent mass: this is why the masses above
    # agree with "complete" for a held end
    m = assemble_biaxial(biaxial_paper_bridge("hinged"))
    mx, my = -m.x.influence @ m.x.ground_load, -m.y.influence @ m.y.ground_load
    span_mass = DECK.density * DECK.area * 29.7
    assert my - mx == pytest.approx(span_mass * (1.0 / 6.0 - 54.0 / 420.0), rel=1e-9)


@pytest.mark.parametrize("gamma", [2.0, 0.5])
def test_a_flexible_shear_key_is_gamma_times_the_transverse_pier(gamma):
    m = assemble_biaxial(biaxial_paper_bridge("hinged", abutment_stiffness_ratio=gamma))
    for model, inertia in ((m.x, PIER.inertia), (m.y, PIER_INERTIA_TRANSVERSE)):
        row = model.output_row("AR_left")
        k = gamma * 3.0 * PIER.elastic_modulus * inertia / H**3
        assert row[model.dof_labels.index("deck[0].ux")] == pytest.approx(k, rel=1e-12)
        assert np.count_nonzero(row) == 1


def test_a_rigid_shear_key_holds_the_transverse_deck_end():
    m = assemble_biaxial(biaxial_paper_bridge("hinged"))
    assert "deck[0].ux" not in m.y.dof_labels and "deck[0].rz" in m.y.dof_labels  # the plan rotation is free
    assert "AR_left" in m.y.output_labels


def test_transverse_pier_shears_balance_a_static_lateral_load():
    # a uniform lateral acceleration a on the pinned bridge: K q = -E a; the two pier base shears
    # carry the whole inertia force (roller abutments)
    m = assemble_biaxial(biaxial_paper_bridge("conventional")).y
    a = 1.0  # [m/s^2]
    q = np.linalg.solve(m.stiffness, m.ground_load * a)
    VP = np.array([m.output_row(f"VP{i}") @ q for i in (1, 2)])
    assert abs(VP.sum()) == pytest.approx(abs(m.influence @ m.ground_load) * a, rel=1e-9)
    np.testing.assert_allclose(VP[0], VP[1], rtol=1e-9)  # symmetric


def test_the_1d_simulator_runs_the_transverse_model():
    from fpb_env import simulate
    from fpb_env.motion.synthetic import harmonic

    y = assemble_biaxial(biaxial_paper_bridge("isolated")).y
    res = simulate(y, harmonic(3.0, 2.0 * math.pi / 1.0, 4.0, 0.01), dt=0.01)
    n = res.time.size
    assert res.pier_base_shear.shape == (n, 2) and res.bearing_sliding.shape == (n, 2)
    # DB - DP is the bearing's friction element's relative displacement B[:, j] @ q
    for i, j in enumerate(y.bearing_of_pier):
        np.testing.assert_allclose(res.bearing_sliding[:, i], res.displacement @ y.friction_location[:, j],
                                   atol=1e-12)  # fmt: skip
    assert np.abs(res.bearing_sliding).max() > 1e-3  # it slid
    assert res.energy_residual < 1e-6
    assert set(res.peaks()) >= {"VP1", "VP2", "DB1", "S1"}


# --- bad input -----------------------------------------------------------------------------------


def test_pier_hinges_are_taken_in_both_planes():
    # no longer refused (tests/test_biaxial_hinges.py covers the 2-D hinges)
    b = biaxial_paper_bridge("isolated", pier_hinge="modern")
    assert b.transverse.pier_hinges == b.longitudinal.pier_hinges
    assert assemble_transverse(paper_bridge("isolated", pier_hinge="modern")).has_hinges
    no_hinges = paper_bridge("isolated").with_(pier_hinges=(None, None))
    assert BiaxialBridgeSpec(no_hinges, deck_plan_inertia=1.0).longitudinal.pier_hinges == (None, None)


@pytest.mark.parametrize("name", ["deck_plan_inertia", "pier_inertia_transverse"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, True, "3"])
def test_bad_inertias_are_refused_by_name(name, value):
    with pytest.raises(ValueError, match=name):
        biaxial_paper_bridge("isolated", **{name: value})


def test_bad_coupling_abutments_and_specs_are_refused_by_name():
    spec = paper_bridge("isolated")
    with pytest.raises(ValueError, match="coupling"):
        BiaxialBridgeSpec(spec, deck_plan_inertia=1.0, coupling="square")
    with pytest.raises(TypeError, match="left_abutment_transverse"):
        BiaxialBridgeSpec(spec, deck_plan_inertia=1.0, left_abutment_transverse="roller")
    with pytest.raises(TypeError, match="right_abutment_transverse"):
        biaxial_paper_bridge("isolated", right_abutment_transverse=None)
    with pytest.raises(TypeError, match="longitudinal"):
        BiaxialBridgeSpec({"spans": (30.0,)}, deck_plan_inertia=1.0)
    with pytest.raises(TypeError, match="BiaxialBridgeSpec"):
        assemble_biaxial(spec)
    with pytest.raises(TypeError, match="unknown override"):
        biaxial_paper_bridge("isolated", deck_width=10.0)


def test_a_deck_that_would_turn_freely_in_plan_is_refused():
    # one pier and two rollers: a bearing is a point, so nothing holds the deck's plan rotation
    with pytest.raises(ValueError, match="turns freely in plan"):
        biaxial_paper_bridge("isolated", spans=(30.0, 30.0))
    with pytest.raises(ValueError, match="right_abutment_transverse = 'roller'"):
        biaxial_paper_bridge("hinged", spans=(30.0,))
    ok = biaxial_paper_bridge("isolated", spans=(30.0, 30.0), left_abutment_transverse=Abutment("hinge"))
    T, _ = _modes(assemble_biaxial(ok).y)
    assert np.isfinite(T).all()
