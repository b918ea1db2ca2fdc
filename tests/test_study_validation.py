"""fpb_env.studies.validate: a bad study is refused by name before the references run and before
the out folder exists (issue 19, section 4), and a controller path is judged by what it is."""

from __future__ import annotations

import os
import time

import pytest

pytest.importorskip("pandas")

from fpb_env.studies import ControllerSpec, Ladder, Records, Study, Variant, run, validate  # noqa: E402

CONST = ControllerSpec("const", "agents.passive:ConstantLevel", {"level": 0.1})


def small(**kw) -> Study:
    args = {"records": Records("synthetic", n=2, duration_s=2.0), "ladder": Ladder((0.2,)),
            "controllers": (CONST,), "env_kwargs": {"tail_duration": 1.0}}  # fmt: skip
    return Study(**{**args, **kw})


def controller(path: str, params: dict | None = None, **kw) -> tuple[ControllerSpec, ...]:
    return (ControllerSpec("c", path, params or {}, **kw),)


CASES = {
    "level 5.0": (dict(controllers=controller("agents.passive:ConstantLevel", {"level": 5.0})), "level"),
    "level true": (dict(controllers=controller("agents.passive:ConstantLevel", {"level": True})), "level"),
    "lvl": (dict(controllers=controller("agents.passive:ConstantLevel", {"lvl": 0.1})), "lvl"),
    "colour": (dict(controllers=controller("agents.passive:ConstantLevel", env_kwargs={"colour": 1})), "colour"),
    "study colour": (dict(env_kwargs={"colour": 1}), "colour"),
    "control_dt true": (dict(env_kwargs={"control_dt": True}), "control_dt"),
    "stiffnes": (dict(variants=(Variant("v", {"stiffnes": 2}),)), "stiffnes"),
    "os:system": (dict(controllers=controller("os:system")), "not a controller"),
    "class without predict": (dict(controllers=controller("fractions:Fraction")), "predict"),
    "CartPole": (dict(env_id="CartPole-v1"), "not an fpb_env id"),
    "unregistered": (dict(env_id="fpb_env/Nope-v1"), "not a registered id"),
    "1e9 records": (dict(records=Records("synthetic", n=10**9)), "FPB_ENV_MAX_BYTES"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_studies_are_refused_by_validate(case):
    kw, match = CASES[case]
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        validate(small(**kw))
    assert time.perf_counter() - t0 < 30.0  # no simulation, no records generated


@pytest.mark.parametrize("case", ["level 5.0", "stiffnes", "os:system", "1e9 records"])
def test_run_refuses_before_the_out_folder_exists(case, tmp_path):
    kw, match = CASES[case]
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=match):
        run(small(**kw), out=out)
    assert not out.exists()


def test_os_system_is_never_called(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a))
    with pytest.raises(ValueError, match="not a controller"):
        validate(small(controllers=controller("os:system", {"command": f"touch {tmp_path}/x"})))
    assert not calls and not (tmp_path / "x").exists()


def test_good_studies_still_validate():
    p = validate(small(controllers=(CONST, ControllerSpec("lyap", "agents.semi_active:LyapunovBangBang",
                                                           {"high": 0.2}),
                                    ControllerSpec("iso", "agents.passive:isolated")),
                       variants=(Variant("stiff", {"abutment_stiffness_ratio": 2.0}),)))  # fmt: skip
    assert p.n_runs == 6
