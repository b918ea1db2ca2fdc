"""simulate(): energy balance, both methods, result shapes, capacity input, Table II entries."""

from __future__ import annotations

import numpy as np
import pytest

import fpb_env
from fpb_env import GroundMotion, paper_bridge, simulate

from conftest import paper_record


@pytest.mark.parametrize("config", ["conventional", "isolated", "hinged", "device"])
def test_energy_balance_kobe(kobe, config):
    res = simulate(paper_bridge(config), kobe, dt=0.005)
    assert res.energy_residual < 0.005
    e = res.energy
    assert e.friction[-1] >= 0 and e.damping[-1] > 0 and np.all(np.diff(e.damping) >= -1e-9)


@pytest.mark.parametrize("config", ["isolated", "hinged"])
def test_exact_and_paper_methods_agree(kobe, config):
    a = simulate(paper_bridge(config), kobe, dt=0.005, method="exact").peaks()
    b = simulate(paper_bridge(config), kobe, dt=0.005, method="paper").peaks()
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=1e-6, abs=1e-9), k


def test_shapes_and_keys():
    t = np.arange(0, 5, 0.01)
    gm = GroundMotion(3 * np.sin(4 * t), 0.01, "sine")
    res = simulate(paper_bridge("hinged"), gm, dt=0.005)
    n = res.time.size
    assert n == 1 + int(round(gm.duration / 0.005))
    assert res.displacement.shape == (n, res.model.n_dof) and res.friction_force.shape == (n, 2)
    assert res.deck_displacement.shape == (n, 2) and res.pier_base_shear.shape == (n, 2)
    pk = res.peaks()
    assert set(pk) == {"VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "AR", "S1", "S2"}
    assert pk["AR"] > 0 and simulate(paper_bridge("isolated"), gm).peaks()["AR"] == 0.0
    np.testing.assert_allclose(res.bearing_sliding, res.deck_displacement - res.pier_top_displacement)


def test_capacity_schedule_and_errors():
    t = np.arange(0, 5, 0.01)
    gm = GroundMotion(3 * np.sin(4 * t), 0.01)
    b = paper_bridge("isolated")
    high = simulate(b, gm, capacity=4.0).peaks()
    low = simulate(b, gm, capacity=0.5).peaks()
    assert high["S1"] < low["S1"]
    per_step = simulate(b, gm, capacity=np.full((499, 2), 4.0)).peaks()
    assert per_step == high
    with pytest.raises(ValueError, match="capacity"):
        simulate(b, gm, capacity=np.ones((3, 2)))
    with pytest.raises(ValueError, match="non-negative"):
        simulate(b, gm, capacity=-1.0)
    with pytest.raises(ValueError, match="method"):
        simulate(b, gm, method="rk4")
    with pytest.raises(TypeError, match="GroundMotion"):
        simulate(b, np.zeros(10))


def test_table2_kobe_within_3_percent(table2_paper):
    # the identified model reproduces the paper's Kobe column (bridge_spec.json: 73/75 within 3 %)
    gm = paper_record("kobe")
    for config in ("conventional", "isolated", "hinged"):
        pk = simulate(paper_bridge(config), gm, dt=0.01).peaks()
        for key, ref in table2_paper["kobe"][config].items():
            if ref:
                assert pk[key] == pytest.approx(ref, rel=0.03), (config, key)


def test_hinged_bearings_stick(table2_paper):
    # bridge_spec.json: with the identified friction the hinged bearings never slip (DB = DP)
    pk = simulate(paper_bridge("hinged"), paper_record("kobe"), dt=0.01).peaks()
    assert pk["S1"] < 0.01 and pk["S2"] < 0.01  # [cm]


def test_lumped_and_fine_mesh_run(kobe):
    for kw in ({"mass_model": "lumped"}, {"elements_per_span": 4, "elements_per_pier": 4},
               {"ground_load": "complete"}):  # fmt: skip
        res = simulate(paper_bridge("hinged", **kw), kobe, dt=0.005)
        assert res.energy_residual < 0.005
        assert np.all(np.isfinite(list(res.peaks().values())))
    m = fpb_env.assemble(paper_bridge("hinged", abutment_stiffness_ratio=2.0))
    assert "AR_left" in m.output_labels


@pytest.mark.parametrize("config", ["conventional", "isolated", "hinged", "device"])
def test_modal_and_full_paths_agree(kobe, config):
    a = simulate(paper_bridge(config), kobe, dt=0.005, linear="modal")
    b = simulate(paper_bridge(config), kobe, dt=0.005, linear="full")
    np.testing.assert_allclose(a.displacement, b.displacement, rtol=1e-7, atol=1e-10)
    np.testing.assert_array_equal(a.status[a.status != 0].size > 0, b.status[b.status != 0].size > 0)
    for k, v in a.peaks().items():
        assert b.peaks()[k] == pytest.approx(v, rel=1e-7, abs=1e-9), k


def test_non_classical_damping_uses_full_path():
    from conftest import sdof_fpb

    base = sdof_fpb(0.05)
    M = np.diag([1.0, 2.0])
    K = np.array([[30.0, -10.0], [-10.0, 10.0]])
    C = np.array([[0.5, 0.0], [0.0, 0.0]])  # a dashpot on one DOF only: not classical
    model = fpb_env.StructuralModel.from_matrices(M, K, C, [[1.0], [0.0]], [-1.0, -2.0], base.friction)
    assert fpb_env.Stepper(model, 0.01).linear == "full"
    with pytest.raises(ValueError, match="classical"):
        fpb_env.Stepper(model, 0.01, linear="modal")
    assert fpb_env.Stepper(paper_bridge("isolated"), 0.01).linear == "modal"


def _coarse_record(seed: int = 3) -> GroundMotion:
    """A random record sampled at 0.02 s: piecewise linear on that grid."""
    from fpb_env.motion.synthetic import kanai_tajimi

    return kanai_tajimi(np.random.default_rng(seed), 0.3, 6.0, 0.02)


def test_in_step_states_are_the_exact_trajectory():
    # A linear bridge under a load linear within each 0.02 s step: the in-step states at the
    # half step are the states of the same simulation at dt = 0.01 (which sees the same
    # piecewise-linear record), so peaks(within_steps=2) at 0.02 are the peaks at 0.01.
    gm = _coarse_record()
    coarse = simulate(paper_bridge("conventional"), gm, dt=0.02)
    fine = simulate(paper_bridge("conventional"), gm, dt=0.01)
    (mid,) = list(coarse._in_step_displacements(2))
    scale = np.abs(fine.displacement).max()
    np.testing.assert_allclose(mid, fine.displacement[1::2][: mid.shape[0]], rtol=0, atol=1e-9 * scale)
    pk, ref = coarse.peaks(within_steps=2), fine.peaks()
    for key in ref:
        assert pk[key] == pytest.approx(ref[key], rel=1e-8, abs=1e-12), key


@pytest.mark.parametrize("config", ["isolated", "hinged"])
def test_in_step_peaks_bound_and_approach_the_fine_step(config):
    gm = _coarse_record(5)
    coarse = simulate(paper_bridge(config), gm, dt=0.02)
    ref = simulate(paper_bridge(config), gm, dt=0.001).peaks()
    grid, inside = coarse.peaks(), coarse.peaks(within_steps=True)
    assert inside.keys() == grid.keys()
    assert all(inside[k] >= grid[k] for k in grid)
    keys = [k for k in ref if ref[k] > 0 and k[0] in "VMD"]
    err = lambda pk: sum(abs(pk[k] / ref[k] - 1) for k in keys)  # noqa: E731
    assert err(inside) < err(grid)  # peaks between the steps are no longer cut to a step time


@pytest.mark.parametrize("bad", [1, 0, -3, 2.5, "yes", None])
def test_in_step_peaks_reject_bad_counts(bad):
    res = simulate(paper_bridge("isolated"), _coarse_record(), dt=0.02)
    with pytest.raises(ValueError, match="within_steps"):
        res.peaks(within_steps=bad)
