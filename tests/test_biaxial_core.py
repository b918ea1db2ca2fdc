"""The bidirectional stepping core: the 1-D reduction, rotational invariance, the friction circle,
the uncoupled model, batch = single, refusals (fpb_env.biaxial, fpb_env._compiled.cone_balance)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from fpb_env import load_paper_record, paper_bridge, simulate
from fpb_env.biaxial import BatchStepper2D, Stepper2D, biaxial_paper_bridge, simulate_2d
from fpb_env.model.assembly import assemble
from fpb_env.motion.ground_motion import GroundMotion

pytestmark = pytest.mark.xdist_group("biaxial")
DT = 0.005


@dataclass(frozen=True)
class _Twin:
    """A model whose transverse direction is a copy of the longitudinal one: isotropic."""

    x: object
    y: object
    pairs: tuple
    coupling: str

    @property
    def n_friction(self) -> int:
        return self.x.n_friction + self.y.n_friction


def _twin(configuration: str = "isolated", coupling: str = "circular", **overrides) -> _Twin:
    m = assemble(paper_bridge(configuration, **overrides))
    pairs = tuple((i, i) for i, e in enumerate(m.friction) if e.kind == "bearing")
    return _Twin(m, m, pairs, coupling)


@pytest.fixture(scope="module")
def kobe() -> GroundMotion:
    return load_paper_record("kobe").truncated(20.0)


@pytest.mark.parametrize("configuration", ["isolated", "device", "conventional", "hinged"])
def test_zero_transverse_input_gives_the_1d_results(kobe, configuration):
    r2 = simulate_2d(biaxial_paper_bridge(configuration), kobe, DT)
    r1 = simulate(paper_bridge(configuration), kobe, DT)
    for a, b in ((r2.x.displacement, r1.displacement), (r2.x.velocity, r1.velocity),
                 (r2.x.friction_force, r1.friction_force)):  # fmt: skip
        if b.size:
            assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max()
    assert np.array_equal(r2.x.status != 0, r1.status != 0)
    p2, p1 = r2.peaks(), r1.peaks()
    for k, v in p1.items():
        assert abs(p2[f"{k}_x"] - v) <= 1e-9 * max(abs(v), 1e-6), k
    assert np.abs(r2.y.displacement).max() == 0.0 and not np.any(r2.y.friction_force)


@pytest.mark.parametrize("theta", [30.0, 45.0, 120.0])
def test_an_isotropic_bridge_responds_along_the_record_direction(kobe, theta):
    """With the transverse model a copy of the longitudinal one, a record at angle theta gives the
    1-D response rotated by theta (coupled friction is isotropic): to round-off."""
    r1 = simulate(paper_bridge("isolated"), kobe, DT)
    r2 = simulate_2d(_twin(), kobe, DT, incidence_deg=theta)
    c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    scale = np.abs(r1.displacement).max()
    assert np.abs(r2.x.displacement - c * r1.displacement).max() <= 1e-9 * scale
    assert np.abs(r2.y.displacement - s * r1.displacement).max() <= 1e-9 * scale
    assert np.abs(r2.bearing_sliding_resultant - np.abs(r1.bearing_sliding)).max() <= 1e-9 * scale


def test_the_uncoupled_model_is_two_independent_1d_runs(kobe):
    # Coulomb friction: with the velocity-dependent law the capacities' iteration runs until both
    # directions converge, which moves one direction's forces by up to MU_TOL (1e-10) from its
    # own 1-D run's, and a stick/slip near-tie can grow that to 1e-5 of the peak
    theta = 40.0
    c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    r2 = simulate_2d(_twin(coupling="uncoupled", friction="coulomb"), kobe, DT, incidence_deg=theta)
    for comp, res in ((c, r2.x), (s, r2.y)):
        r1 = simulate(paper_bridge("isolated", friction="coulomb"), kobe.scaled(comp), DT)
        assert np.abs(res.displacement - r1.displacement).max() <= 1e-9 * np.abs(r1.displacement).max()


def test_the_friction_vector_stays_in_its_circle_and_opposes_sliding(kobe):
    r = simulate_2d(biaxial_paper_bridge("isolated"), kobe, DT, incidence_deg=35.0)
    m = r.model
    for ix, iy in m.pairs:
        fx, fy = r.x.friction_force[:, ix], r.y.friction_force[:, iy]
        vx, vy = r.x.sliding_velocity[:, ix], r.y.sliding_velocity[:, iy]
        e = m.x.friction[ix]
        speed = np.hypot(vx, vy)
        cap = e.normal_load * (e.mu_max - (e.mu_max - e.mu_min) * np.exp(-e.rate * speed))
        F = np.hypot(fx, fy)
        sliding = r.x.status[:, ix] != 0
        assert sliding.sum() > 100 and (~sliding).sum() > 100  # both phases occur
        assert np.allclose(F[sliding], cap[sliding], rtol=1e-8)
        # stuck: within the circle of mu_max (the step that sticks keeps its sliding capacity, as
        # the 1-D kernel does), and within mu_min's once stuck for a step
        assert np.all(F[~sliding] <= e.normal_load * e.mu_max * (1 + 1e-9))
        held = ~sliding & np.concatenate([[True], ~sliding[:-1]])
        assert np.all(F[held] <= e.normal_load * e.mu_min * (1 + 1e-9))
        moving = sliding & (speed > 1e-6)
        cosine = (fx * vx + fy * vy)[moving] / (F * speed)[moving]
        assert cosine.max() <= -1 + 1e-9
        assert np.all(speed[~sliding] == 0.0)
    assert r.energy_residual < 1e-6


def test_the_batch_and_the_single_stepper_agree_bit_for_bit(kobe):
    b = biaxial_paper_bridge("device")
    n, m = 3, 400
    rng = np.random.default_rng(0)
    ag = np.ascontiguousarray(rng.normal(0.0, 3.0, (n, m, 2)))
    cap = np.ascontiguousarray(rng.uniform(0.0, 2.0, (n, m, 1)) * np.ones((1, 1, 6)))
    batch = BatchStepper2D(b, DT, n)
    assert batch.n_friction == 6
    for half in (slice(0, m // 2), slice(m // 2, m)):
        batch.advance(np.ascontiguousarray(ag[:, half]), np.ascontiguousarray(cap[:, half]))
    for i in range(n):
        single = Stepper2D(b, DT, max_block=m)
        single.advance(ag[i], cap[i])
        assert np.array_equal(single.Z[m - 1], batch.z[i])
        assert np.array_equal(single.F[m - 1], batch.f[i])
        zx, zy = single.physical(m)  # a matrix product of other shapes: equal to round-off
        assert np.allclose(zx[-1], batch.zx[i], rtol=1e-12, atol=1e-15)
        assert np.allclose(zy[-1], batch.zy[i], rtol=1e-12, atol=1e-15)


def test_the_parallel_batch_agrees_with_the_serial_one():
    b = biaxial_paper_bridge("isolated")
    n, m = 33, 60
    rng = np.random.default_rng(1)
    ag = np.ascontiguousarray(rng.normal(0.0, 4.0, (n, m, 2)))
    par, ser = BatchStepper2D(b, DT, n), BatchStepper2D(b, DT, 1)
    assert par.parallel and not ser.parallel
    # the capacity as a full array (all 1, the default's value), as the env and the bench give theirs: the
    # signatures they compile, not a second parallel compile for the default's own array (1-2 min cold)
    cap = np.ones((n, m, par.n_friction))
    par.advance(ag, cap)
    for i in (0, 17, 32):
        ser.reset()
        ser.advance(ag[i : i + 1], cap[i : i + 1])
        assert np.array_equal(ser.z[0], par.z[i]) and np.array_equal(ser.f[0], par.f[i])


def test_a_stepper_pickles_and_goes_on_identically(kobe):
    import pickle

    s = Stepper2D(biaxial_paper_bridge("device"), DT, max_block=50)
    ag = np.ascontiguousarray(np.column_stack([kobe.acceleration[:100], kobe.acceleration[100:200]]))
    s.advance(ag[:50])
    t = pickle.loads(pickle.dumps(s))
    s.advance(ag[50:])
    t.advance(ag[50:])
    assert np.array_equal(s.Z[:50], t.Z[:50]) and np.array_equal(s.F[:50], t.F[:50])


def test_bad_input_is_refused_by_name(kobe):
    b = biaxial_paper_bridge("isolated")
    with pytest.raises(ValueError, match="incidence_deg"):
        simulate_2d(b, kobe, DT, incidence_deg=float("nan"))
    with pytest.raises(ValueError, match="incidence_deg"):
        simulate_2d(b, kobe, DT, incidence_deg=math.inf)
    with pytest.raises(TypeError, match="motion"):
        simulate_2d(b, np.zeros(10), DT)
    with pytest.raises(ValueError, match="vertical"):
        simulate_2d(b, kobe, DT, vertical="yes")
    s = Stepper2D(b, DT)
    with pytest.raises(ValueError, match="ag must be"):
        s.advance(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="ag must be finite"):
        s.advance(np.full((4, 2), np.nan))
    with pytest.raises(ValueError, match="capacity"):
        s.advance(np.zeros((4, 2)), -1.0)
    with pytest.raises(ValueError, match="ag0"):
        s.reset((0.0, math.nan))


def _with_vertical(gm: GroundMotion, factor: float = 0.5) -> GroundMotion:
    return GroundMotion(gm.acceleration, gm.dt, "kv", vertical=factor * np.roll(gm.acceleration, 37))


@pytest.mark.parametrize("configuration", ["isolated", "device"])
def test_the_vertical_path_with_zero_transverse_input_is_the_1d_vertical_path(kobe, configuration):
    gv = _with_vertical(kobe)
    r1 = simulate(paper_bridge(configuration), gv, DT)
    r2 = simulate_2d(biaxial_paper_bridge(configuration), gv, DT)
    assert r1.vertical is not None and r2.x.vertical is not None
    assert np.abs(r2.x.displacement - r1.displacement).max() <= 1e-9 * np.abs(r1.displacement).max()
    assert np.abs(r2.x.friction_force - r1.friction_force).max() <= 1e-9 * np.abs(r1.friction_force).max()
    assert np.array_equal(r2.x.normal_force, r1.normal_force)
    if configuration == "isolated":  # the vertical shaking changes the response (the test can fail)
        r0 = simulate_2d(biaxial_paper_bridge(configuration), kobe, DT)
        assert np.abs(r2.x.displacement - r0.x.displacement).max() > 1e-3 * np.abs(r0.x.displacement).max()


def test_the_vertical_path_balances_energy_and_reduces_to_the_horizontal_one(kobe):
    b = biaxial_paper_bridge("isolated")
    r = simulate_2d(b, _with_vertical(kobe), DT, incidence_deg=30.0)
    assert r.energy_residual < 1e-6
    assert np.abs(r.x.vertical.pendulum_force).max() > 0 and np.abs(r.y.vertical.pendulum_force).max() > 0
    zero = GroundMotion(kobe.acceleration, kobe.dt, "k0", vertical=0.0 * kobe.acceleration)
    a, h = simulate_2d(b, zero, DT, incidence_deg=30.0), simulate_2d(b, kobe, DT, incidence_deg=30.0)
    for d in ("x", "y"):
        ref = getattr(h, d).displacement
        assert np.abs(getattr(a, d).displacement - ref).max() <= 1e-12 * np.abs(ref).max()
    ignored = simulate_2d(b, _with_vertical(kobe), DT, incidence_deg=30.0, vertical=False)
    assert np.array_equal(ignored.y.displacement, h.y.displacement)
    # the friction circle follows N(t): |F| = mu N while sliding
    ix, iy = r.model.pairs[0]
    F = np.hypot(r.x.friction_force[:, ix], r.y.friction_force[:, iy])
    e, vr = r.model.x.friction[ix], r.x.vertical
    speed = np.hypot(r.x.sliding_velocity[:, ix], r.y.sliding_velocity[:, iy])
    mx, mn = vr.mu_max[:, ix], vr.mu_min[:, ix]
    cap = vr.normal_force[:, ix] * (mx - (mx - mn) * np.exp(-e.rate * speed))
    sliding = r.x.status[:, ix] != 0
    assert np.allclose(F[sliding], cap[sliding], rtol=1e-8)
