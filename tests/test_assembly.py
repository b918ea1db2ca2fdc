"""Assembly: symmetry, definiteness, closed-form periods, meshes, many spans."""

from __future__ import annotations

import numpy as np
import pytest

import fpb_env
from fpb_env import Bearing, BridgeSpec, GroundMotion, modal_analysis, paper_bridge, simulate
from fpb_env.model.assembly import bearing_loads
from fpb_env.model.presets import DECK, PIER


@pytest.mark.parametrize("config", ["conventional", "isolated", "hinged", "device"])
@pytest.mark.parametrize("mesh", [(1, 1, "consistent"), (4, 4, "consistent"), (3, 2, "lumped")])
def test_matrices_symmetric_definite(config, mesh):
    m = fpb_env.assemble(paper_bridge(config, elements_per_span=mesh[0], elements_per_pier=mesh[1],
                                      mass_model=mesh[2]))  # fmt: skip
    for X in (m.mass, m.stiffness, m.damping):
        np.testing.assert_allclose(X, X.T, atol=1e-9 * np.abs(X).max())
    assert np.linalg.eigvalsh(m.mass).min() > 0
    assert np.linalg.eigvalsh(m.stiffness).min() > -1e-9 * np.abs(m.stiffness).max()
    modes = modal_analysis(m)
    assert modes.effective_mass_ratio.sum() == pytest.approx(1.0, rel=1e-9)


def _k_pier(b):
    h = b.pier_heights[0]
    return 3 * b.pier.elastic_modulus * b.pier.inertia / h**3


@pytest.mark.parametrize("mesh", [1, 4])
def test_conventional_period(mesh):
    b = paper_bridge("conventional", elements_per_span=mesh, elements_per_pier=mesh)
    T = modal_analysis(fpb_env.assemble(b)).periods[0]
    closed = 2 * np.pi * np.sqrt(b.deck_mass / (2 * _k_pier(b)))  # pier mass neglected
    assert T == pytest.approx(closed, rel=0.03)


@pytest.mark.parametrize("mesh", [1, 4])
def test_isolated_period(mesh):
    b = paper_bridge("isolated", elements_per_span=mesh, elements_per_pier=mesh)
    kb = bearing_loads(b) / b.bearings[0].radius
    k = 1.0 / (1.0 / kb + 1.0 / _k_pier(b))  # pendulum in series with the pier
    closed = 2 * np.pi * np.sqrt(b.deck_mass / k.sum())
    T = modal_analysis(fpb_env.assemble(b)).periods[0]
    assert T == pytest.approx(closed, rel=0.01)
    assert T == pytest.approx(1.80, abs=0.01)


def test_lumped_mass_condenses_rotations():
    m = fpb_env.assemble(paper_bridge("isolated", mass_model="lumped"))
    assert not any(lab.endswith(".rz") for lab in m.dof_labels)
    assert np.all(np.diag(m.mass) > 0)


def _viaduct(n_spans: int, config: str = "isolated") -> BridgeSpec:
    base = paper_bridge(config)
    return BridgeSpec(
        spans=(30.0,) * n_spans, deck=DECK, pier_heights=tuple(6.0 + 0.5 * i for i in range(n_spans - 1)),
        pier=PIER, bearings=tuple(Bearing("fpb", 0.8 + 0.1 * i, base.bearings[0].friction)
                                  for i in range(n_spans - 1)), damping=base.damping,
    )  # fmt: skip


def test_five_span_viaduct_bearings_independent():
    b = _viaduct(5)
    m = fpb_env.assemble(b)
    assert m.n_friction == 4
    t = np.arange(0, 8, 0.01)
    gm = GroundMotion(6.0 * np.sin(2 * np.pi * t / 0.9) * np.exp(-0.2 * t), 0.01)
    res = simulate(b, gm, dt=0.01)
    pk = res.peaks()
    assert {f"VP{i}" for i in range(1, 5)} <= set(pk)
    # bearings slide and stick independently: their status histories are not all equal
    S = res.status
    assert (S != 0).any(axis=0).all()
    assert any(not np.array_equal(S[:, 0], S[:, j]) for j in range(1, 4))
    assert res.energy_residual < 1e-3


def test_output_maps_match_closed_form():
    # One element per pier: VP = k_e u at the base of a cantilever with a free top rotation;
    # for the conventional bridge, MP / VP is close to the pier height.
    m = fpb_env.assemble(paper_bridge("hinged"))
    q = np.zeros(m.n_dof)
    i_p1 = m.dof_labels.index("deck[1].ux")
    q[i_p1] = 0.01
    # AR = (EA/L1) u(P1) for one element per span (bridge_spec.json, hinged_variant)
    EA_L = DECK.elastic_modulus * DECK.area / 29.7
    assert abs(m.output_row("AR_left") @ q) == pytest.approx(EA_L * 0.01, rel=1e-12)


@pytest.mark.parametrize("kind", ["stiffness", "rayleigh", "modal"])
def test_damping_models_give_their_modal_ratios(kind):
    d = {"stiffness": fpb_env.Damping("stiffness", beta=0.002),
         "rayleigh": fpb_env.Damping("rayleigh", alpha=0.3, beta=0.002),
         "modal": fpb_env.Damping("modal", ratio=0.03)}[kind]  # fmt: skip
    m = fpb_env.assemble(paper_bridge("isolated", damping=d))
    modes = modal_analysis(m)
    zeta = np.diag(modes.shapes.T @ m.damping @ modes.shapes) / (2 * modes.omega)
    expected = {"stiffness": 0.002 * modes.omega / 2, "rayleigh": 0.3 / (2 * modes.omega) + 0.002 * modes.omega / 2,
                "modal": np.full_like(modes.omega, 0.03)}[kind]  # fmt: skip
    np.testing.assert_allclose(zeta, expected, rtol=1e-8)
    # the identified beta K gives the ratios bridge_spec.json quotes (0.26 % in the 1.80 s mode)
    iso = modal_analysis(fpb_env.assemble(paper_bridge("isolated")))
    assert 0.00148 * iso.omega[0] / 2 == pytest.approx(0.0026, abs=1e-4)
