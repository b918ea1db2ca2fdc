"""Property-based fuzzing of the command line: ``fpb-env train``, ``compare``, ``study`` and
``fragility`` with random argument lists (wrong types, negative, NaN, huge, empty, bools, unknown
``--env-kwargs`` / ``-params`` keys).

Every draw must end in exit status 0 or 2; a 2 has an ``error:`` line on stderr (argparse's
``prog: error: ...`` or the commands' own ``error: ...``) and nothing on stderr says
``Traceback``. Each command's real ``main(argv)`` runs in-process, up to the first step that would
do work: that step (the run folder of ``train``, the record sets of ``compare``, the study of
``study`` and ``fragility``) is replaced by a sentinel that ends the draw as "accepted" (status
0). So no training, study or compilation starts, and the draws cost milliseconds (the first
``train`` draw builds an env once, as the command's own check does).

Budget: the ``ci`` hypothesis profile of ``tests/test_fuzz.py`` style (derandomised, 60 draws per
command), ``FPB_FUZZ_PROFILE=long`` for more.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import alarm

_SUPPRESS = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much]
settings.register_profile("cli-ci", max_examples=60, deadline=None, derandomize=True, database=None,
                          suppress_health_check=_SUPPRESS)  # fmt: skip
settings.register_profile("cli-long", max_examples=400, deadline=None, database=None, suppress_health_check=_SUPPRESS)
PROFILE = settings.get_profile("cli-long" if os.environ.get("FPB_FUZZ_PROFILE") == "long" else "cli-ci")
ALARM_S = 60  # [s] a draw longer than this is a hang
COUNTS: Counter = Counter()  # (command, "accepted" | "refused") -> draws, printed at the end (-s)


@pytest.fixture(scope="module", autouse=True)
def _summary():
    yield
    print("\ncli fuzz counts:", json.dumps({" ".join(k): v for k, v in sorted(COUNTS.items())}))

NASTY = ["-1", "0", "1", "2", "3", "64", "0.5", "-0.3", "nan", "inf", "-inf", "1e308", "1e-308", "True", "False",
         "", " ", "abc", "1000000000", "99999999999999999999", "[1, 2]", "(0.1, True)", "None", "{}", "'x'", "1,2",
         "0x10", "--", "-", "lin_3e-4", "lin_abc", "auto", "dict(net_arch=[8])", "dict(",
         "__import__('os')"]  # fmt: skip
VALUES = st.one_of(st.sampled_from(NASTY), st.integers(-(2**70), 2**70).map(str), st.floats(allow_nan=True).map(repr),
                   st.text(max_size=5))  # fmt: skip
ENV_KEYS = ["control_dt", "dt", "obs_noise_std", "actuator_tau", "rate_limit", "synthetic_duration", "tail_duration",
            "displacement_capacity", "termination_penalty", "pga_range_g", "friction_multiplier_range",
            "ground_motions", "reward", "control", "observe_peaks", "colour", "", "weight_shear",
            "render_mode"]  # fmt: skip
HP_KEYS = ["n_steps", "batch_size", "n_epochs", "learning_rate", "gamma", "gae_lambda", "clip_range", "ent_coef",
           "vf_coef", "max_grad_norm", "n_envs", "n_timesteps", "normalize", "policy_kwargs", "buffer_size",
           "learning_starts", "tau", "train_freq", "gradient_steps", "noise_type", "noise_std", "frame_stack",
           "seed", "device", "lvl", "", "target_kl", "use_sde"]  # fmt: skip


class _Accepted(Exception):
    """Raised where the command would start its work: the draw's flags were all accepted."""


def _stop(*args, **kwargs):
    raise _Accepted


def _call(main, argv: list[str]) -> tuple[int, str]:
    """``main(argv)`` as the console script runs it: (exit status, stderr)."""
    err = io.StringIO()
    with alarm(ALARM_S), contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse
            rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        except _Accepted:
            rc = 0
    return rc, err.getvalue()


def _non_finite(text: str) -> bool:
    """``text`` (a flag value, or the value of a ``key:value``) reads as NaN or an infinity."""
    try:
        return not math.isfinite(float(text.rsplit(":", 1)[-1]))
    except ValueError:
        return False


def _check(rc: int, err: str, argv: list[str], command: str) -> None:
    COUNTS[(command, "accepted" if rc == 0 else "refused")] += 1
    assert "Traceback" not in err, (argv, err[-3000:])
    assert rc in (0, 2), (argv, rc, err[-3000:])
    if rc == 2:
        lines = err.strip().splitlines()
        assert lines and "error:" in lines[-1], (argv, err[-3000:])
        assert not any("np.float" in line or "np.int" in line for line in lines), (argv, err)
    else:  # accepted: no number of the command line was NaN or infinite
        assert not any(_non_finite(a) for a in argv), (argv, err[-3000:])


def _flags(data, table: dict[str, st.SearchStrategy], label: str) -> list[str]:
    names = data.draw(st.lists(st.sampled_from(sorted(table)), min_size=1, max_size=4, unique=True), label=label)
    argv: list[str] = []
    for name in names:
        value = data.draw(table[name], label=name)
        argv += [name, *value] if isinstance(value, list) else ([name] if value is None else [name, value])
    return argv


def _pairs(keys: list[str]) -> st.SearchStrategy:
    pair = st.builds(lambda k, v: f"{k}:{v}", st.sampled_from(keys), VALUES)
    return st.lists(st.one_of(pair, st.sampled_from(keys)), min_size=1, max_size=3)


# --- fpb-env train ----------------------------------------------------------------------------
TRAIN = {"-n": VALUES, "--n-envs": VALUES, "--seed": VALUES, "--val-pga": st.lists(VALUES, min_size=1, max_size=2),
         "--eval-freq": VALUES, "--eval-episodes": VALUES, "--save-freq": VALUES, "--num-threads": VALUES,
         "--device": st.sampled_from(["cpu", "cuda:99", "gpu9", "", "auto"]), "--verbose": VALUES,
         "--vec-env": st.sampled_from(["native", "dummy", "bogus"]),
         "--env": st.sampled_from(["fpb_env/FPBBridge-v1", "fpb_env/FPBBridge-v0", "fpb_env:fpb_env/FPBBridge-v1",
                                   "fpb_env/FPBBridgeFriction-v1", "CartPole-v1", "fpb_env/Nope-v1", ""]),
         "--env-kwargs": _pairs(ENV_KEYS), "-params": _pairs(HP_KEYS), "--resume": st.none()}  # fmt: skip


@given(data=st.data())
@PROFILE
def test_train_flags(data, tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    from agents import train

    monkeypatch.chdir(tmp_path)  # -f runs: relative, inside tmp_path
    monkeypatch.setattr(train, "_resume_state", _stop)  # the first step that makes a run folder
    monkeypatch.setenv("FPB_ENV_MAX_BYTES", "256M")
    algo = data.draw(st.sampled_from(["ppo", "sac", "td3", "bogus"]), label="algo")
    argv = ["--algo", algo, *_flags(data, TRAIN, "train flags")]
    rc, err = _call(train.main, argv)
    _check(rc, err, argv, "train")
    assert not any(tmp_path.rglob("config.json"))


# --- fpb-env compare --------------------------------------------------------------------------
TUNED = {"good": {"constant": {"params": {"level": 0.1}}}, "list": [1], "flat": {"lyapunov": 0.2},
         "unknown": {"nope": {"params": {}}}, "badkey": {"lyapunov": {"params": {"hgh": 1}}},
         "nan": {"constant": {"params": {"level": float("nan")}}}, "bool": {"constant": {"params": {"level": True}}}}
COMPARE = {"--seeds": st.lists(VALUES, min_size=1, max_size=2), "--n-synthetic": VALUES, "--bootstrap": VALUES,
           "--pga-g": st.lists(VALUES, min_size=1, max_size=2), "--clairvoyant-budget": VALUES,
           "--tuned": st.sampled_from([*TUNED, "missing", "notjson"]), "--fema": st.sampled_from(["nearfield", "x"]),
           "--records": st.sampled_from(["missing", "."]), "--no-oracle": st.none(), "--quick": st.none()}  # fmt: skip


@given(data=st.data())
@PROFILE
def test_compare_flags(data, tmp_path, monkeypatch):
    import importlib

    compare_main = importlib.import_module("agents.compare.main")  # the module (the package exports main())
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(compare_main, "test_sets", _stop)  # the first step that loads or runs anything
    for name, content in TUNED.items():
        (tmp_path / name).write_text(json.dumps(content))
    (tmp_path / "notjson").write_text("{")
    argv = [*_flags(data, COMPARE, "compare flags"), "--out", "o", "--cache", "cache", "--no-figures"]
    rc, err = _call(compare_main.main, argv)
    _check(rc, err, argv, "compare")


# --- fpb-env study and fragility --------------------------------------------------------------
STUDY = {"--out": st.sampled_from(["o", "", "spec.json", "/proc/nope"]),
         "--executor": st.sampled_from(["local", "ray", "x"]),
         "--address": st.sampled_from(["auto", ""]), "--max-retries": VALUES, "--csv": st.none(),
         "--overwrite": st.none(), "--example": st.none()}  # fmt: skip


@given(data=st.data())
@PROFILE
def test_study_flags(data, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    import fpb_env.studies
    from fpb_env.commands import study

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(fpb_env.studies, "run", _stop)  # the study itself (validated inside run)
    (tmp_path / "spec.json").write_text(json.dumps(study.EXAMPLE))
    (tmp_path / "list.json").write_text("[1, 2]")
    (tmp_path / "broken.json").write_text("{")
    spec = data.draw(st.sampled_from(["spec.json", "list.json", "broken.json", "missing.json", ".", "/dev/null"]))
    argv = [spec, *_flags(data, STUDY, "study flags")]
    rc, err = _call(study.main, argv)
    _check(rc, err, argv, "study")


FRAGILITY = {"--stripes": VALUES, "--max-g": VALUES, "--period-s": VALUES, "--n-boot": VALUES,
             "--displacement-capacity-m": VALUES, "--im": st.sampled_from(["sa", "pga", "x"]), "--msa": st.none(),
             "--sets": st.lists(st.sampled_from(["nearfield", "farfield", "x"]), min_size=1, max_size=2),
             "--executor": st.sampled_from(["local", "ray", "x"]), "--address": st.sampled_from(["auto", ""]),
             "--out": st.sampled_from(["frag", "", "/proc/nope"]), "--overwrite": st.none()}  # fmt: skip


@given(data=st.data())
@PROFILE
def test_fragility_flags(data, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    from fpb_env.commands import fragility

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(fragility, "run_set", _stop)  # the study and the fits
    argv = _flags(data, FRAGILITY, "fragility flags")
    rc, err = _call(fragility.main, argv)
    _check(rc, err, argv, "fragility")
