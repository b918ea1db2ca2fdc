"""Pier hinges in the bidirectional model: the 1-D reduction, a hinge that never yields, the
circular interaction's invariance and circle, the independent axes' boxes, the convergence to the
event-driven reference, batch = single, refusals (fpb_env.biaxial, fpb_env._compiled.biaxial_held)."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from fpb_env import load_paper_record, paper_bridge, simulate
from fpb_env.biaxial import (
    BatchStepper2D,
    BiaxialBridgeSpec,
    Stepper2D,
    assemble_biaxial,
    biaxial_paper_bridge,
    simulate_2d,
)
from fpb_env.model.assembly import assemble
from fpb_env.model.hinge import PierHinge
from fpb_env.motion.ground_motion import GroundMotion

pytestmark = pytest.mark.xdist_group("biaxial")
DT = 0.005
M_Y = 2.5e6  # [N m] yields under Kobe on the isolated bridge (the elastic base moment peaks near 6e6)
HINGE = PierHinge(yield_moment=M_Y, post_yield_ratio=0.05)


@dataclass(frozen=True)
class _Twin:
    """A model whose transverse direction is a copy of the longitudinal one: isotropic."""

    x: object
    y: object
    pairs: tuple
    coupling: str
    hinge_pairs: tuple

    @property
    def n_friction(self) -> int:
        return self.x.n_friction + self.y.n_friction


@pytest.fixture(scope="module")
def kobe() -> GroundMotion:
    return load_paper_record("kobe").truncated(10.0)


@pytest.fixture(scope="module")
def one_d(kobe):
    return simulate(paper_bridge("isolated", pier_hinge=HINGE), kobe, DT)


def _hinge_columns(model) -> list[int]:
    return [j for j, e in enumerate(model.friction) if e.kind == "hinge"]


def test_zero_transverse_input_gives_the_1d_hinged_results(kobe, one_d):
    b = biaxial_paper_bridge("isolated", pier_hinge=HINGE)
    r2 = simulate_2d(b, kobe, DT)
    hx = _hinge_columns(r2.model.x)
    assert len(hx) == 2 and (one_d.status[:, hx] != 0).sum() > 20  # the hinges yield
    for a, ref in ((r2.x.displacement, one_d.displacement), (r2.x.velocity, one_d.velocity),
                   (r2.x.friction_force, one_d.friction_force), (r2.x.hold_force, one_d.hold_force)):  # fmt: skip
        assert np.abs(a - ref).max() <= 1e-9 * np.abs(ref).max()
    for i in (1, 2):  # the hinge rotations
        tp = one_d.response[f"TP{i}"]
        assert np.abs(tp).max() > 0 and np.abs(r2.x.response[f"TP{i}"] - tp).max() <= 1e-9 * np.abs(tp).max()
    assert np.array_equal(r2.x.status != 0, one_d.status != 0)
    assert np.abs(r2.y.displacement).max() == 0.0 and not np.any(r2.y.friction_force)


def test_a_hinge_that_never_yields_gives_the_unhinged_2d_results(kobe):
    """M_y far above any demand (the elastic base moment peaks near 6e6 N m): the hinged bridge
    (base rotations freed, their sliders held) against the fixed-base one, at 30 deg. Measured
    (Kobe 10 s, dt 0.005, max history difference over the peak): VP1 4.7e-4 (x) and 8.7e-4 (y),
    DP1 1.1e-4 and 6.7e-4, DB1 3e-6 and 1.9e-5; the 1-D hinged bridge's own difference is 5.4e-4 on
    VP1, and both fall about 12x at dt 0.0025 (the holds' bubble is a polynomial within the step)."""
    rigid = biaxial_paper_bridge("isolated")
    hinged = biaxial_paper_bridge("isolated", pier_hinge=PierHinge(yield_moment=2.0e8))
    r0 = simulate_2d(rigid, kobe, DT, incidence_deg=30.0)
    r1 = simulate_2d(hinged, kobe, DT, incidence_deg=30.0)
    assert not np.any(r1.x.status[:, _hinge_columns(r1.model.x)])
    assert not np.any(r1.y.status[:, _hinge_columns(r1.model.y)])
    for d in ("x", "y"):
        a, b = getattr(r0, d), getattr(r1, d)
        for key, tol in (("DB1", 1e-4), ("VP1", 2e-3), ("DP1", 2e-3)):
            ref = a.response[key]
            assert np.abs(b.response[key] - ref).max() <= tol * np.abs(ref).max(), (d, key)


@pytest.mark.parametrize("theta", [0.0, 30.0])
def test_a_circular_hinge_on_an_isotropic_bridge_responds_along_the_record(kobe, one_d, theta):
    m = assemble(paper_bridge("isolated", pier_hinge=HINGE))
    pairs = tuple((i, i) for i, e in enumerate(m.friction) if e.kind == "bearing")
    hinges = tuple((i, i) for i in _hinge_columns(m))
    r2 = simulate_2d(_Twin(m, m, pairs, "circular", hinges), kobe, DT, incidence_deg=theta)
    c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    scale = np.abs(one_d.displacement).max()
    assert np.abs(r2.x.displacement - c * one_d.displacement).max() <= 1e-9 * scale
    assert np.abs(r2.y.displacement - s * one_d.displacement).max() <= 1e-9 * scale
    fscale = np.abs(one_d.friction_force).max()
    assert np.abs(r2.x.friction_force - c * one_d.friction_force).max() <= 1e-9 * fscale
    for j in hinges:  # the moment resultant stays within the circle
        M = np.hypot(r2.x.friction_force[:, j[0]], r2.y.friction_force[:, j[1]])
        assert M.max() <= m.friction[j[0]].normal_load * (1 + 1e-9)


def test_circular_hinges_yield_on_the_circle_at_30_degrees(kobe):
    b = biaxial_paper_bridge("isolated", pier_hinge=HINGE, hinge_interaction="circular")
    r = simulate_2d(b, kobe, DT, incidence_deg=30.0)
    assert len(r.model.hinge_pairs) == 2
    for ix, iy in r.model.hinge_pairs:
        M = np.hypot(r.x.friction_force[:, ix], r.y.friction_force[:, iy])
        sliding = r.x.status[:, ix] != 0
        assert sliding.sum() > 10 and np.array_equal(sliding, r.y.status[:, iy] != 0)
        assert M.max() <= M_Y * (1 + 1e-9)
        assert np.allclose(M[sliding], M_Y, rtol=1e-9)
    assert r.energy_residual < 1e-6  # the plastic work and the holds' bubbles accounted for


def test_independent_hinges_stay_in_their_own_boxes(kobe):
    hy = PierHinge(yield_moment=1.5 * M_Y)
    b = biaxial_paper_bridge("isolated", pier_hinge=HINGE, pier_hinges_transverse=(hy, hy))
    r = simulate_2d(b, kobe, DT, incidence_deg=30.0)
    assert r.model.hinge_pairs == ()
    for res, cap in ((r.x, M_Y), (r.y, 1.5 * M_Y)):
        cols = _hinge_columns(res.model)
        f = res.friction_force[:, cols]
        assert np.abs(f).max() <= cap * (1 + 1e-12)
        sliding = res.status[:, cols] != 0
        assert sliding.sum() > 10 and np.allclose(np.abs(f[sliding]), cap, rtol=1e-12)


def _script():
    path = Path(__file__).resolve().parents[1] / "scripts" / "biaxial_hinge_convergence.py"
    spec = importlib.util.spec_from_file_location("biaxial_hinge_convergence", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_hinged_solution_converges_to_the_event_driven_reference():
    out = _script().run("circular", 3.0, dts=(0.01, 0.005))  # measured: history error 1.7e-2, 2.3e-3 (order 2.9)
    rows = out["rows"]
    assert all(rw["hinge_sliding_steps"] > 0 for rw in rows)  # the hinges yield
    assert all(rw["peak_hinge_force_over_capacity"] <= 1 + 1e-9 for rw in rows)
    assert rows[-1]["history_error"] < 0.02
    assert out["order_history_error"]["fit"] > 1.0


@pytest.mark.expensive  # compiles the held _chunk_2d (56 s cold in CI); the held single step is in the default suite
def test_the_batch_and_the_single_stepper_agree_bit_for_bit_with_hinges():
    b = biaxial_paper_bridge("isolated", pier_hinge=HINGE, hinge_interaction="circular")
    n, m = 2, 300
    rng = np.random.default_rng(0)
    ag = np.ascontiguousarray(rng.normal(0.0, 6.0, (n, m, 2)))
    batch = BatchStepper2D(b, DT, n)
    assert not batch.parallel
    for half in (slice(0, m // 2), slice(m // 2, m)):
        batch.advance(np.ascontiguousarray(ag[:, half]))
    yielded = False
    for i in range(n):
        single = Stepper2D(b, DT, max_block=m)
        single.advance(ag[i])
        yielded |= bool(np.any(single.S[:m, _hinge_columns(single.model.x)]))
        assert np.array_equal(single.Z[m - 1], batch.z[i]) and np.array_equal(single.F[m - 1], batch.f[i])
        assert np.array_equal(single.S[m - 1], batch.status[i])
    assert yielded


def test_bad_hinge_input_is_refused_by_name(kobe):
    with pytest.raises(ValueError, match="hinge_interaction='circular' needs equal yield moments"):
        biaxial_paper_bridge("isolated", pier_hinge=PierHinge(yield_drift=0.004), hinge_interaction="circular")
    with pytest.raises(ValueError, match="pier 2 hinged in both planes"):
        biaxial_paper_bridge("isolated", pier_hinge=HINGE, pier_hinges_transverse=(HINGE, None),
                             hinge_interaction="circular")  # fmt: skip
    with pytest.raises(ValueError, match="hinge_interaction"):
        biaxial_paper_bridge("isolated", pier_hinge=HINGE, hinge_interaction="square")
    with pytest.raises(ValueError, match="pier_hinges must have one entry per pier"):
        biaxial_paper_bridge("isolated", pier_hinges_transverse=(HINGE,))
    with pytest.raises(TypeError, match=r"pier_hinges\[0\]"):
        biaxial_paper_bridge("isolated", pier_hinges_transverse=(2e6, None))
    m = assemble_biaxial(biaxial_paper_bridge("isolated", pier_hinge=PierHinge(yield_drift=0.004)))
    with pytest.raises(ValueError, match="hinge_pairs: .* equal capacity"):
        Stepper2D(type(m)(m.spec, m.x, m.y, m.pairs, m.coupling, ((2, 2),)), DT)
    from fpb_env.envs._env2d_config import build_model2d

    with pytest.raises(ValueError, match="bridge: the 2-D env has no pier hinges"):
        build_model2d({"pier_hinge": HINGE})
    shaken = GroundMotion(kobe.acceleration, kobe.dt, "kobe", vertical=0.3 * kobe.acceleration)
    with pytest.raises(ValueError, match="pier hinges are not supported on the vertical path"):
        simulate_2d(biaxial_paper_bridge("isolated", pier_hinge=HINGE), shaken, DT)


def test_the_hinges_of_both_planes_and_the_default_transverse_hinge():
    b = biaxial_paper_bridge("isolated", pier_hinge=PierHinge(yield_drift=0.004))
    assert isinstance(b, BiaxialBridgeSpec) and b.hinges_transverse == b.longitudinal.pier_hinges
    m = assemble_biaxial(b)
    x1 = assemble(b.longitudinal)
    for a in ("mass", "stiffness", "damping", "friction_location", "ground_load"):
        assert np.array_equal(getattr(m.x, a), getattr(x1, a))
    assert m.x.friction == x1.friction
    hx, hy = _hinge_columns(m.x), _hinge_columns(m.y)
    assert [m.y.friction[j].label for j in hy] == ["hinge1", "hinge2"]
    # the same drift ratio in both planes: M_y scales with the plane's inertia
    ratio = b.pier_inertia_transverse / b.longitudinal.pier.inertia
    assert m.y.friction[hy[0]].normal_load == pytest.approx(ratio * m.x.friction[hx[0]].normal_load, rel=1e-12)
    assert "pier1[0].rz" in m.y.dof_labels and m.y.hinge_of_pier == tuple(hy)


def test_the_steppers_pass_their_models_hold_flag():
    from fpb_env._compiled.layout import HELD

    plain_b = Stepper2D(biaxial_paper_bridge("isolated"), DT).layout
    hinged = Stepper2D(biaxial_paper_bridge("isolated", pier_hinge=HINGE), DT).layout
    assert plain_b.held is None and plain_b.holds == 0 and type(plain_b.record).__name__ == "StepModel2D"
    assert hinged.held is HELD and hinged.holds == 4 and type(hinged.record).__name__ == "HeldModel2D"
    assert hinged.record.Dx.shape == (hinged.q + 4, hinged.q + 4) and hinged.record.Kx.shape[0] == hinged.q + 4


@pytest.mark.expensive
@pytest.mark.parametrize("hinged", [False, True])
def test_each_2d_entry_point_keeps_only_its_models_loop(hinged):
    """numba's untyped passes (inlining, branch pruning) on ``run_steps_2d`` and ``_chunk_2d``:
    a bridge without hinges reads the plain loop's stick gain ``K`` and none of the holds' fields,
    a hinged one the reverse (the helper of tests/test_kernel_pruning.py)."""
    from test_kernel_pruning import attributes_read

    from fpb_env._compiled import biaxial_kernel

    kw = {"pier_hinge": HINGE} if hinged else {}
    s = Stepper2D(biaxial_paper_bridge("isolated", **kw), DT, max_block=4)
    lay = s.layout
    single = (lay.plain, lay.held, s._z, s._f, s._w, s._status, s._v, s._lam, np.zeros((4, 2)), np.ones((4, lay.q)),
              tuple(s._hist), tuple(s._work))  # fmt: skip
    b = BatchStepper2D(biaxial_paper_bridge("isolated", **kw), DT, 2)
    chunk = (0, 2, 0, lay.plain, lay.held, b.z, b.f, b.w_prev, b.status, b.v, b.lam, np.zeros((2, 4, 2)),
             np.ones((2, 4, lay.q)), b.iters, tuple(b._hist), tuple(b._work))  # fmt: skip
    held_only, plain_only = {"Kx", "Dx", "Bq"}, {"K"}
    for dispatcher, args in ((biaxial_kernel.run_steps_2d, single), (biaxial_kernel._chunk_2d, chunk)):
        read = attributes_read(dispatcher, args)
        if hinged:
            assert held_only <= read and not plain_only & read, dispatcher
        else:
            assert plain_only <= read and not held_only & read, dispatcher
