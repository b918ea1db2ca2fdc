"""Property-based fuzzing of the study specs and of whole env-argument dicts (issue 19).

Random JSON-ish study dicts (a valid base with one to three entries replaced by wrong types,
bools, strings, negative, huge or NaN numbers, or unknown keys) go through
``Study.from_dict`` and ``fpb_env.studies.validate``; random dicts of env arguments build the
single and the vector env (no reset: nothing is compiled per draw). Each draw must build, or end
in a ``ValueError`` / ``TypeError`` whose message names one of the keys drawn, never another
exception and never a hang (``test_fuzz.outcome``: the per-draw alarm, the 256 MiB budget).
"""

from __future__ import annotations

import copy

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz import CI, ENV_ARGS, NUMBER, VALUE, outcome

pytest.importorskip("pandas")

from fpb_env.envs.bridge_env import FPBBridgeEnv  # noqa: E402
from fpb_env.envs.vector_env import FPBBridgeVectorEnv  # noqa: E402
from fpb_env.studies import Study, validate  # noqa: E402


@pytest.fixture(autouse=True)
def _budget(monkeypatch):
    monkeypatch.setenv("FPB_ENV_MAX_BYTES", "256M")


BASE = {
    "records": {"source": "synthetic", "n": 2, "duration_s": 1.0},
    "ladder": {"values_g": [0.2]},
    "controllers": [{"name": "c", "controller": "agents.passive:ConstantLevel", "params": {"level": 0.1}}],
    "env_kwargs": {"tail_duration": 0.5},
}
#: where a draw may put a value: a path into the study dict, and the names its refusal may give
PATHS = {
    ("records", "source"): ("source",), ("records", "n"): ("n",), ("records", "seed"): ("seed",),
    ("records", "duration_s"): ("duration_s",), ("records", "site"): ("site",),
    ("records", "path"): ("path", "source"), ("ladder", "values_g"): ("values_g",),
    ("ladder", "im"): ("im",), ("ladder", "period_s"): ("period_s",), ("ladder", "damping"): ("damping",),
    ("controllers",): ("controllers",), ("controllers", 0, "name"): ("name",),
    ("controllers", 0, "controller"): ("controller",), ("controllers", 0, "params", "level"): ("level",),
    ("controllers", 0, "params", "lvl"): ("lvl",), ("controllers", 0, "env_kwargs"): ("env_kwargs",),
    ("variants",): ("variants", "variant", "bridge"), ("seeds",): ("seeds",), ("env_id",): ("env_id",),
    ("name",): ("name",),
    ("chunk_steps",): ("chunk_steps",), ("env_kwargs",): ("env_kwargs",), ("colour",): ("colour",),
    ("records", "colour"): ("colour",),
    **{("env_kwargs", k): (k,) for k in ENV_ARGS},
}  # fmt: skip
SPECIAL = {
    ("controllers", 0, "controller"): st.sampled_from(["os:system", "os:getcwd", "agents.passive:nope",
                                                       "nomodule_x:X", "fractions:Fraction", "agents.passive:isolated",
                                                       "agents.semi_active:LyapunovBangBang", "a:b:c", ""]),
    ("env_id",): st.sampled_from(["CartPole-v1", "fpb_env/Nope-v1", "fpb_env/FPBBridge-v0", ""]),
    ("records", "source"): st.sampled_from(["synthetic", "folder", "nope", "fema-p695"]),
    ("records", "n"): st.one_of(st.integers(-3, 4), st.just(10**9), VALUE),
    ("variants",): st.lists(st.fixed_dictionaries({"name": st.sampled_from(["v", "w"]),
                                                   "bridge": st.one_of(VALUE, st.just({"stiffnes": 2}),
                                                                       st.just({"radius": True}))}),
                            max_size=2),
}  # fmt: skip


def _put(d, path, value):
    for k in path[:-1]:
        d = d[k] if isinstance(d, dict) and k in d or isinstance(d, list) and isinstance(k, int) and k < len(d) \
            else None  # fmt: skip
        if d is None:
            return
        if not isinstance(d, dict | list):
            return
    if isinstance(d, dict):
        d[path[-1]] = value
    elif isinstance(d, list) and isinstance(path[-1], int) and path[-1] < len(d):
        d[path[-1]] = value


def _study(data):
    d = copy.deepcopy(BASE)
    paths = data.draw(st.lists(st.sampled_from(sorted(PATHS, key=str)), min_size=1, max_size=3, unique=True),
                      label="paths")  # fmt: skip
    names: list[str] = []
    for path in paths:
        strategy = SPECIAL.get(path, st.one_of(VALUE, st.tuples(NUMBER, NUMBER).map(list)))
        _put(d, path, data.draw(strategy, label=str(path)))
        names += PATHS[path]

    def build():
        validate(Study.from_dict(d))

    # a valid study can be refused by a key the draw did not touch only through one it did
    outcome("study", build, tuple(names) + ("records", "ladder", "controllers", "study"))


@given(st.data())
@CI
def test_study_specs(data):
    _study(data)


ENV_VALUE = st.one_of(VALUE, st.tuples(NUMBER, NUMBER), st.tuples(NUMBER, st.booleans()))


def _env_kwargs(data):
    keys = data.draw(st.lists(st.sampled_from(ENV_ARGS + ["colour"]), min_size=1, max_size=4, unique=True),
                     label="keys")  # fmt: skip
    kw = {k: data.draw(ENV_VALUE, label=k) for k in keys}
    outcome("env-kwargs", lambda: FPBBridgeEnv(**kw), tuple(keys))
    outcome("vec-env-kwargs", lambda: FPBBridgeVectorEnv(2, **kw), tuple(keys))


@given(st.data())
@CI
def test_env_kwargs_dicts(data):
    _env_kwargs(data)
