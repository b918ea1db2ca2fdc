"""The criteria of yielding piers (issue 20): each new key of ``response_measures`` on a hinged
bridge against a hand computation from the result's histories; J1-J10 unchanged on a bridge
without hinges (bit for bit against the code of main at d67bd0b, when git has it); the batched
measures (the study path) equal the single env's; the study table carries the new columns."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fpb_env import simulate
from fpb_env.analysis.metrics import HINGE_MEASURES, energy_by_element, response_measures
from fpb_env.benchmark import ConstantLevel, run_batch, run_records
from fpb_env.model.hinge import PierHinge
from fpb_env.model.presets import paper_bridge
from fpb_env.motion.synthetic import kanai_tajimi

from conftest import paper_record

ROOT = Path(__file__).resolve().parents[1]
BASE_COMMIT = "d67bd0b"
#: bilinear, with L_p and phi_y: every term of the curvature ductility is exercised
HINGE = PierHinge(yield_drift=0.0003, post_yield_ratio=0.05, plastic_hinge_length=0.6, yield_curvature=0.0025)
ENV = "fpb_env/FPBBridge-v0"

# the tests marked HINGED (here and in tests/test_env_hinges.py) run on one xdist worker (--dist
# loadgroup): the hinged bridge's measured vector kernel (vec_kernel.vec_step_measured_serial, of the
# batched measures and the studies, ~1 min cold), its vector kernel (vec_step_serial) and its
# references compiled once, not by both workers at the same time. A small group, so that it is
# queued after the larger groups and reaches the worker that frees up first, before the single
# tests that use the same kernels (tests/test_learn_device.py, the docs' examples)
HINGED = pytest.mark.xdist_group("hinged")


@pytest.fixture(scope="module")
def hinged():
    gm = paper_record("kobe").with_tail(5.0)
    return simulate(paper_bridge("device", pier_hinge=HINGE), gm, dt=0.005)


def _hand(res) -> dict:
    """The new keys from the histories and the hinge's numbers, written out."""
    spec, m = res.model.spec, res.model
    ei = spec.pier.elastic_modulus * spec.pier.inertia
    h = spec.pier_heights[0]
    my = HINGE.yield_drift * 3.0 * ei / h  # M_y from the yield drift: 3 EI (Delta_y / h) / h
    dy = my * h**2 / (3.0 * ei)
    k_theta = HINGE.post_yield_ratio / (1.0 - HINGE.post_yield_ratio) * 3.0 * ei / h
    mu, mu_phi = [], []
    for i in range(spec.n_piers):
        dp = res.response[f"DP{i + 1}"]
        tp = res.response[f"TP{i + 1}"]
        m_h = res.friction_force[:, list(m.hinge_sliders[i])].sum(axis=1) - k_theta * tp
        mu.append(np.max(np.abs(dp)) / dy)
        mu_phi.append(np.max(np.abs(tp / (HINGE.yield_curvature * HINGE.plastic_hinge_length) - m_h / my)))
    dp_end = np.array([res.response[f"DP{i + 1}"][-1] for i in range(spec.n_piers)])
    db_end = np.array([res.response[f"DB{i + 1}"][-1] for i in range(spec.n_piers)])
    return {"pier_ductility": max(mu), "curvature_ductility": max(mu_phi),
            "residual_pier_drift": np.max(np.abs(dp_end)), "residual_drift_ratio": np.max(np.abs(dp_end) / h),
            "residual_bearing_disp": np.max(np.abs(db_end - dp_end))}  # fmt: skip


def test_new_keys_against_the_histories(hinged):
    got = response_measures(hinged)
    want = _hand(hinged)
    assert set(HINGE_MEASURES) <= set(got) and set(want) == set(HINGE_MEASURES)
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=1e-12), k
    assert got["pier_ductility"] > 1.0  # Kobe yields the piers
    assert got["curvature_ductility"] > 1.0  # past the yield curvature
    assert np.max(np.abs(hinged.response["TP1"])) > 0.0 and got["residual_pier_drift"] > 0.0


def test_hinge_dissipation_is_the_hinges_share(hinged):
    got = response_measures(hinged)
    e_in, e_fr = energy_by_element(hinged)
    kinds = np.array([e.kind for e in hinged.model.friction])
    assert (kinds == "hinge").sum() == 2
    assert got["hinge_dissipation"] == pytest.approx(e_fr[kinds == "hinge"].sum() / e_in, rel=1e-12)
    assert 0.0 < got["hinge_dissipation"] < 1.0
    total = got["J10"] + got["bearing_dissipation"] + got["hinge_dissipation"]
    assert total == pytest.approx(hinged.energy.friction[-1] / e_in, rel=1e-9)  # every element counted once


def test_without_hinges_the_new_keys_are_nan_or_residuals():
    res = simulate(paper_bridge("device"), paper_record("el_centro"), dt=0.01)
    got = response_measures(res)
    assert np.isnan(got["pier_ductility"]) and np.isnan(got["curvature_ductility"])
    assert got["hinge_dissipation"] == 0.0
    dp = np.abs(res.pier_top_displacement[-1])
    assert got["residual_pier_drift"] == np.max(dp)
    assert got["residual_bearing_disp"] == np.max(np.abs(res.bearing_sliding[-1]))


def _main_metrics():
    """``fpb_env/analysis/metrics.py`` as it was at the base commit, as a module (None: no git)."""
    try:
        src = subprocess.run(["git", "show", f"{BASE_COMMIT}:fpb_env/analysis/metrics.py"], cwd=ROOT,
                             capture_output=True, text=True, check=True, timeout=30).stdout  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    spec = importlib.util.spec_from_loader("fpb_env.analysis._metrics_base", loader=None)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = "fpb_env.analysis"
    exec(compile(src, "metrics@base", "exec"), mod.__dict__)  # noqa: S102  (the project's own source)
    sys.modules.pop("fpb_env.analysis._metrics_base", None)
    return mod


@pytest.mark.parametrize("configuration", ["device", "isolated", "hinged"])
def test_j1_j10_bit_identical_to_main(configuration):
    base = _main_metrics()
    if base is None:
        pytest.skip(f"git or the commit {BASE_COMMIT} is not available: no base code to compare with")
    res = simulate(paper_bridge(configuration), paper_record("kobe"), dt=0.01)
    old, new = base.response_measures(res), response_measures(res)
    assert set(old) <= set(new)
    for k, v in old.items():  # J1-J10, bearing_dissipation, input_energy: the same bits
        assert (new[k] == v) or (np.isnan(new[k]) and np.isnan(v)), k


@HINGED
def test_batched_measures_equal_the_single_env():
    recs = [kanai_tajimi(np.random.default_rng(20 + s), 0.8 + 0.3 * s, 5.0, 0.01, name=f"kt{s}") for s in range(2)]
    kw = {"tail_duration": 2.0, "bridge": {"pier_hinge": HINGE}}
    batch = run_batch(ConstantLevel, recs, env_id=ENV, env_kwargs=kw, params={"level": 0.3})
    single = list(run_records(ConstantLevel, recs, env_id=ENV, env_kwargs=kw, params={"level": 0.3}))
    yielded = 0
    for b, ep in zip(batch, single, strict=True):
        raw = response_measures(ep.result)
        # the energies too: the batch's accumulators integrate the hinge holds' bubbles
        # (hinge_hold, MeasureRows.Eg0 ...) as the result does (without them: 1 % on hinge_dissipation)
        for k in ("J1", "J3", "J9", "J10", "bearing_dissipation", "hinge_dissipation", "pier_ductility",
                  "residual_pier_drift", "residual_drift_ratio", "residual_bearing_disp"):  # fmt: skip
            assert b.measures[k] == pytest.approx(raw[k], rel=1e-9, abs=1e-15), k
        # the curvature ductility: the batch samples it at the control steps
        sub = round(0.02 / 0.005)
        sampled = np.nanmax(ep.result.curvature_ductility[sub::sub])
        assert b.measures["curvature_ductility"] == pytest.approx(sampled, rel=1e-9)
        assert b.measures["curvature_ductility"] <= raw["curvature_ductility"] * (1 + 1e-12)
        yielded += raw["pier_ductility"] > 1.0
    assert yielded >= 1


@HINGED
def test_study_table_has_the_new_columns(tmp_path):
    pytest.importorskip("pandas")
    from fpb_env.studies import ControllerSpec, Ladder, Records, Study, Variant, run
    from fpb_env.studies.executors import LocalExecutor

    ctl = (ControllerSpec("const", "fpb_env.benchmark.passive:ConstantLevel", {"level": 0.1}),)
    variants = (Variant("elastic"), Variant("yielding", {"pier_hinge": HINGE}))
    st = Study(Records("synthetic", n=2, duration_s=3.0), Ladder((0.3, 1.2)), ctl, variants=variants,
               env_kwargs={"tail_duration": 1.0}, chunk_steps=2000)  # fmt: skip
    df = run(st, LocalExecutor(workers=1))
    cols = ("pier_ductility", "curvature_ductility", "hinge_dissipation", "residual_pier_drift",
            "residual_drift_ratio", "residual_bearing_disp")  # fmt: skip
    assert set(cols) <= set(df.columns)
    el, y = df[df.variant == "elastic"], df[df.variant == "yielding"]
    assert el["pier_ductility"].isna().all() and el["curvature_ductility"].isna().all()
    assert (el["hinge_dissipation"] == 0.0).all()
    assert y[list(cols)].notna().all().all() and (y["pier_ductility"] > 0).all()
    assert y["pier_ductility"].max() > 1.0 and y["hinge_dissipation"].max() > 0.0
    # the drift ratio is the drift over the paper's 8 m piers; J*_conv of the yielding variant: NaN
    np.testing.assert_allclose(y["residual_drift_ratio"], y["residual_pier_drift"] / 8.0, rtol=1e-12)
    assert y["J1_conv"].isna().all() and el["J1_conv"].notna().all()


def test_a_hinge_override_round_trips_through_the_study_json():
    import json

    from fpb_env.studies import ControllerSpec, Ladder, Records, Study, Variant

    ctl = (ControllerSpec("const", "fpb_env.benchmark.passive:ConstantLevel", {"level": 0.1}),)
    st = Study(Records("synthetic", n=2, duration_s=3.0), Ladder((0.3,)), ctl,
               variants=(Variant("y", {"pier_hinge": HINGE}), Variant("p", {"pier_hinge": "modern"})))  # fmt: skip
    back = Study.from_dict(json.loads(json.dumps(st.to_dict())))
    assert back.variants[0].bridge["pier_hinge"] == HINGE and back.variants[1].bridge["pier_hinge"] == "modern"
    assert back.to_dict() == st.to_dict()


def test_compare_shows_the_new_criteria_when_present():
    from agents.compare.report import new_cols, new_table_text

    nan = float("nan")
    elastic = {"n": 3, "mean": {"pier_ductility": nan, "residual_pier_drift": 2e-4, "hinge_dissipation": 0.0},
               "worst": {"pier_ductility": nan, "residual_pier_drift": 5e-4, "hinge_dissipation": 0.0}}  # fmt: skip
    assert new_cols({"iso": elastic}, ["iso"]) == ["hinge_dissipation", "residual_pier_drift"]
    yielding = {"n": 3, "mean": {"pier_ductility": 2.5, "residual_pier_drift": 3e-3, "hinge_dissipation": 0.2},
                "worst": {"pier_ductility": 4.0, "residual_pier_drift": 7e-3, "hinge_dissipation": 0.3}}  # fmt: skip
    text = new_table_text({"iso": elastic, "y": yielding}, ["iso", "y"], "worst")
    assert text.splitlines()[0].split()[:2] == ["controller", "pier_ductility"]
    assert "4.000" in text and "7.00e-03" in text and "5.00e-04" in text
    assert new_table_text({"iso": {"n": 1, "mean": {}, "worst": {}}}, ["iso"], "mean") == ""


@HINGED
def test_fragility_with_yielding_piers_brackets_the_pier_states(tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    from fpb_env.cli import main

    out = tmp_path / "frag"
    assert main(["fragility", "--pier-hinge", "non_ductile", "--n-boot", "20", "--out", str(out)]) == 0
    fr = pd.read_csv(out / "synthetic" / "stripes.csv")
    iso = fr[(fr.controller == "isolated") & fr.damage_state.str.startswith("pier_drift")]
    frac = iso.pivot_table(index="damage_state", columns="im_g", values="fraction")
    assert (frac.iloc[:, 0] == 0.0).all()  # nothing at the lowest stripe
    assert frac.loc["pier_drift_slight"].iloc[-1] >= 0.9 and frac.loc["pier_drift_moderate"].iloc[-1] >= 0.8
    fits = pd.read_csv(out / "synthetic" / "fragility.csv")
    iso_fits = fits[fits.controller == "isolated"].set_index("damage_state")
    assert (iso_fits.loc[[f"pier_drift_{lv}" for lv in ("slight", "moderate", "extensive")], "status"]
            == "fitted").all()  # fmt: skip
    assert {f"curvature_ductility_{lv}" for lv in ("slight", "complete")} <= set(fits.damage_state)
    table = pd.read_parquet(out / "synthetic" / "study" / "results.parquet")
    assert table["pier_ductility"].notna().all() and (table["variant"] == "pier_hinge_non_ductile").all()


def test_fragility_refuses_rl_with_pier_hinges(tmp_path, capsys):
    from fpb_env.cli import main

    assert main(["fragility", "--msa", "--pier-hinge", "modern", "--rl", "x.zip", "--out", str(tmp_path / "f")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --rl does not apply with --pier-hinge") and err.count("\n") == 1
    assert not (tmp_path / "f" / "nearfield").exists()
    with pytest.raises(SystemExit) as exc:
        main(["fragility", "--pier-hinge", "ductile", "--out", str(tmp_path / "g")])
    assert exc.value.code == 2 and "--pier-hinge" in capsys.readouterr().err


@HINGED
def test_references_of_a_hinged_bridge_are_cached(tmp_path):
    from fpb_env.benchmark import ResultCache, references

    gm = kanai_tajimi(np.random.default_rng(1), 0.5, 3.0, 0.01, name="k")
    kw = {"env_kwargs": {"tail_duration": 1.0}, "bridge": {"pier_hinge": HINGE}}
    first = references([gm], cache=ResultCache(tmp_path), **kw)
    again = references([gm], cache=ResultCache(tmp_path), **kw)  # read back from the JSON cache
    for name in ("isolated", "hinged", "conventional"):
        assert again["k"][name]["pier_ductility"] == first["k"][name]["pier_ductility"] > 0.0
