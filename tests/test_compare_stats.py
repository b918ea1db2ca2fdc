"""The statistics and the new options of ``fpb-env compare``: recordings as bootstrap clusters,
the cluster bootstrap and the paired difference, several intensities, RL agents as folders of
seed runs, non-causal rows never goal candidates."""

from __future__ import annotations

import numpy as np
import pytest

from agents.compare import cluster_bootstrap, expand_paths, goal_checks, paired, parse, recording_of, score_stats
from fpb_env import GroundMotion


def _gm(name, **md):
    return GroundMotion(np.array([0.0, 1.0, 0.0]), 0.01, name, md or None)


def test_recordings_pair_the_components_of_a_fema_recording():
    a = _gm("p695_nearfield_pulse_01a", source="fema-p695", set="nearfield", record_id=1, component="a")
    b = _gm("p695_nearfield_pulse_01b", source="fema-p695", set="nearfield", record_id=1, component="b")
    c = _gm("p695_nearfield_pulse_02a", source="fema-p695", set="nearfield", record_id=2, component="a")
    assert recording_of(a) == recording_of(b) != recording_of(c)
    assert recording_of(_gm("p695_farfield_07b")) == recording_of(_gm("p695_farfield_07a"))  # by name
    assert len({recording_of(_gm(n)) for n in ("elcentro_1940_ns", "kobe_1995_jma_ns", "mexico_1985_sct1_ew")}) == 3


def test_cluster_bootstrap_interval():
    rng = np.random.default_rng(1)
    v = rng.normal(0.4, 0.05, 40)
    one = cluster_bootstrap(v, [f"r{i}" for i in range(40)])
    assert one["lo"] < v.mean() < one["hi"] and one["clusters"] == 40
    se = v.std(ddof=1) / np.sqrt(40)
    assert one["hi"] - one["lo"] == pytest.approx(2 * 1.96 * se, rel=0.2)
    # identical pairs: clustering them leaves 20 independent draws, a wider interval than 40
    pairs = np.repeat(v[:20], 2)
    naive = cluster_bootstrap(pairs, [f"r{i}" for i in range(40)])
    clustered = cluster_bootstrap(pairs, [f"r{i // 2}" for i in range(40)])
    assert clustered["hi"] - clustered["lo"] > 1.2 * (naive["hi"] - naive["lo"])
    assert clustered["clusters"] == 20
    with pytest.raises(ValueError, match="clusters"):
        cluster_bootstrap([1.0, 2.0], ["a"])
    assert np.isnan(cluster_bootstrap([], [])["mean"])


def test_paired_difference_cancels_the_common_part():
    rng = np.random.default_rng(2)
    base = rng.uniform(0.2, 0.8, 30)
    a = {(f"r{i}", 0): x for i, x in enumerate(base)}
    b = {(f"r{i}", 0): x - 0.01 for i, x in enumerate(base)}
    d = paired(b, a, {k: k[0] for k in a})
    assert d["mean"] == pytest.approx(-0.01) and d["hi"] - d["lo"] < 1e-9


def _rows(name, group, scores):
    return [{"controller": name, "group": group, "record": f"r{i}", "seed": 0, "score": s, "J1_iso": 0.5,
             "J3_iso": 0.1, "J9": 0.1} for i, s in enumerate(scores)]  # fmt: skip


def test_score_stats_and_non_causal_rows_are_not_candidates():
    rows = (_rows("hinged", "passive", [0.5, 0.5, 0.5]) + _rows("constant_0.1", "passive", [0.3, 0.4, 0.35])
            + _rows("lyapunov", "semi-active", [0.32, 0.41, 0.36])
            + _rows("oracle_constant (non-causal)", "non-causal", [0.2, 0.3, 0.3])
            + _rows("rl:x:seed0", "rl-seed", [0.9, 0.9, 0.9]))  # fmt: skip
    st = score_stats(rows, "constant_0.1", {f"r{i}": f"r{i}" for i in range(3)}, n_boot=200)
    assert "rl:x:seed0" not in st
    assert st["lyapunov"]["diff_best_constant"]["mean"] == pytest.approx(0.0133333, abs=1e-6)
    g = goal_checks([r for r in rows if r["group"] != "rl-seed"], "constant_0.1")
    assert g["best"] == "lyapunov" and "oracle_constant (non-causal)" not in g["candidates"]


def test_intensities_and_rl_folders(tmp_path):
    args = parse(["--pga-g", "unscaled", "0.3", "0.6"])
    assert args.pga_g == [None, 0.3, 0.6]
    assert parse([]).pga_g == [None] and parse(["--pga-g", "0.5"]).pga_g == [0.5]
    with pytest.raises(SystemExit):
        parse(["--pga-g", "-1"])
    for s in (0, 1):
        (tmp_path / "agent" / f"seed{s}").mkdir(parents=True)
        (tmp_path / "agent" / f"seed{s}" / "model.zip").write_bytes(b"")
    got = expand_paths([str(tmp_path / "agent"), str(tmp_path / "agent" / "seed0")])
    assert got == [(str(tmp_path / "agent" / "seed0"), "agent"), (str(tmp_path / "agent" / "seed1"), "agent"),
                   (str(tmp_path / "agent" / "seed0"), None)]  # fmt: skip
