"""The bidirectional studies (issue 21, "Studies"): a ladder on RotD50 Sa(T) and an incidence
sweep, each row one simulate_2d run, on short synthetic pairs (no record file needed)."""

from __future__ import annotations

import numpy as np
import pytest

from fpb_env.motion.pairs import GroundMotionPair
from fpb_env.studies.biaxial import incidence_sweep, rotd50_ladder

pd = pytest.importorskip("pandas", reason="the studies extra (pandas) is not installed")

DT = 0.01
DURATION = 3.0  # [s]: short records keep the runs cheap


def _pair(seed: int, name: str, h2_scale: float = 0.7) -> GroundMotionPair:
    rng = np.random.default_rng(seed)
    n = int(DURATION / DT) + 1
    t = np.arange(n) * DT
    env = np.sin(np.pi * t / DURATION) ** 2
    h1 = 3.0 * env * np.convolve(rng.normal(size=n), np.ones(4) / 4, mode="same")
    h2 = h2_scale * 3.0 * env * np.convolve(rng.normal(size=n), np.ones(4) / 4, mode="same")
    return GroundMotionPair(h1, h2, DT, name)


@pytest.fixture(scope="module")
def bridge():
    from fpb_env.biaxial import assemble_biaxial, biaxial_paper_bridge

    return assemble_biaxial(biaxial_paper_bridge("isolated"))


def test_the_ladder_scales_each_pair_to_each_rotd50_level_and_runs_it(bridge):
    from fpb_env.biaxial import simulate_2d

    pairs = [_pair(0, "p0"), _pair(1, "p1")]
    df = rotd50_ladder(bridge, pairs, 1.0, [0.2, 0.5], dt=DT)
    assert isinstance(df, pd.DataFrame) and len(df) == 4
    assert list(df["record"]) == ["p0", "p0", "p1", "p1"] and list(df["level_g"]) == [0.2, 0.5, 0.2, 0.5]
    for key in ("DBR1", "VPR1", "DDR", "S1_x", "S1_y", "scale_factor", "rotd50_unscaled_g"):
        assert key in df.columns, key
    np.testing.assert_allclose(df["scale_factor"] * df["rotd50_unscaled_g"], df["level_g"], rtol=1e-12)
    # a row is the run of the scaled pair, bit for bit
    row = df.iloc[3]
    direct = simulate_2d(bridge, pairs[1].scaled_to_rotd50(1.0, 0.5), DT).peaks()
    assert {k: row[k] for k in direct} == direct
    # a larger intensity moves the bearings further
    for name in ("p0", "p1"):
        sub = df[df["record"] == name]
        assert sub["DBR1"].iloc[1] > sub["DBR1"].iloc[0]


def test_the_incidence_sweep_rotates_the_record(bridge):
    uni = GroundMotionPair.unidirectional(_pair(2, "x").component(0))
    df = incidence_sweep(bridge, uni, [0.0, 90.0, 180.0], dt=DT)
    assert list(df["incidence_deg"]) == [0.0, 90.0, 180.0] and set(df["record"]) == {uni.name}
    at0, at90, at180 = (df.iloc[i] for i in range(3))
    # h2 = 0: at 0 deg the record acts along x only, at 90 deg along y only
    # (S1: the 1-D bearing sliding, deck minus pier top, as the resultant DBR1)
    assert at0["S1_y"] == 0.0 and at0["S1_x"] > 0.0 and at0["DBR1"] == pytest.approx(at0["S1_x"], rel=1e-12)
    assert at90["S1_x"] == 0.0 and at90["S1_y"] > 0.0 and at90["DBR1"] == pytest.approx(at90["S1_y"], rel=1e-12)
    # 180 deg is the record reversed in sign: the same peaks on the symmetric bridge
    for key in ("DBR1", "VPR1", "DDR"):
        assert at180[key] == pytest.approx(at0[key], rel=1e-9), key


def test_workers_give_the_same_rows(bridge):
    pair = _pair(3, "w").truncated(1.5)
    one = incidence_sweep(bridge, pair, [0.0, 30.0, 60.0], dt=DT, workers=1)
    two = incidence_sweep(bridge, pair, [0.0, 30.0, 60.0], dt=DT, workers=2)
    pd.testing.assert_frame_equal(one, two, check_exact=True)


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"pairs": []}, ValueError, "pairs must hold at least one GroundMotionPair"),
    ({"pairs": ["a"]}, TypeError, r"pairs\[0\] must be a GroundMotionPair, got str"),
    ({"pairs": "p"}, TypeError, "pairs must be a GroundMotionPair or a sequence of them, got str"),
    ({"pairs": [_pair(0, "same"), _pair(1, "same")]}, ValueError, r"duplicate pair names \['same'\]"),
    ({"period": -1.0}, ValueError, "period must be non-negative"),
    ({"levels_g": []}, ValueError, "levels_g must be a non-empty sequence of numbers"),
    ({"levels_g": [0.2, 0.0]}, ValueError, r"levels_g\[1\] must be positive"),
    ({"levels_g": [float("nan")]}, ValueError, r"levels_g\[0\] must be a finite number, got nan"),
    ({"levels_g": [True]}, TypeError, r"levels_g\[0\] must be a real number, got True"),
    ({"dt": 0.0}, ValueError, "dt must be positive"),
    ({"incidence_deg": float("inf")}, ValueError, "incidence_deg must be a finite number, got inf"),
    ({"workers": 0}, ValueError, "workers must be an integer >= 1"),
    ({"pairs": [GroundMotionPair(np.zeros(50), np.zeros(50), DT, "z")]}, ValueError,
     r"pair 'z' has RotD50 Sa\(1 s\) = 0"),
])  # fmt: skip
def test_the_ladder_refuses_bad_input_by_name_before_any_run(kwargs, exc, match):
    args = {"bridge": None, "pairs": [_pair(0, "p")], "period": 1.0, "levels_g": [0.3], "dt": DT} | kwargs
    with pytest.raises(exc, match=match):
        rotd50_ladder(args.pop("bridge"), args.pop("pairs"), args.pop("period"), args.pop("levels_g"), **args)


@pytest.mark.parametrize("pair, angles, exc, match", [
    (None, [0.0], TypeError, "pair must be a GroundMotionPair, got NoneType"),
    (_pair(0, "p"), [], ValueError, "angles_deg must be a non-empty sequence"),
    (_pair(0, "p"), [0.0, float("nan")], ValueError, r"angles_deg\[1\] must be a finite number, got nan"),
    (_pair(0, "p"), "90", ValueError, "angles_deg must be a non-empty sequence of numbers, got '90'"),
])  # fmt: skip
def test_the_sweep_refuses_bad_input_by_name_before_any_run(pair, angles, exc, match):
    with pytest.raises(exc, match=match):
        incidence_sweep(None, pair, angles, dt=DT)



def test_a_unidirectional_pair_runs_as_the_1d_record(bridge):
    from fpb_env.biaxial import simulate_2d

    gm = _pair(5, "one").component(0)
    for theta in (0.0, 30.0):
        as_pair = simulate_2d(bridge, GroundMotionPair.unidirectional(gm), DT, incidence_deg=theta).peaks()
        assert as_pair == simulate_2d(bridge, gm, DT, incidence_deg=theta).peaks(), theta
