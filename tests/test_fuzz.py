"""Property-based fuzzing of every front door: specs, records, simulate, envs, actions, the CLI.

Every draw must end in a ``ValueError`` or ``TypeError`` whose message names the offending
argument (for single-argument draws), or in a finite result. A crash, a hang (a per-draw alarm),
another exception type, a NaN, or an allocation past ``FPB_ENV_MAX_BYTES`` (set to 256M here)
fails the draw.

Budgets: the ``ci`` hypothesis profile (the default here) keeps the file well under a minute on
a warm cache; ``-m expensive`` runs the ``*_long`` variants with many more examples. Outcome
counts (draws, refusals by class, finite results) are gathered in :data:`COUNTS` and printed by
the last test (visible with ``-s``) and written to ``$FPB_FUZZ_COUNTS`` (JSON) if set.

Draws whose buffers would exceed the memory budget run too: every front end calls
``sim.limits.check_buffers`` before it allocates (the budget is 256 MiB here, and an address-space
ceiling turns a missed guard into a ``MemoryError`` failure instead of the OOM killer).
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import os
import warnings
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fpb_env
from fpb_env import GroundMotion, paper_bridge
from fpb_env.model._validate import ArgumentTypeError
from fpb_env.motion.synthetic import default_motion

from conftest import alarm

settings.register_profile("ci", max_examples=50, deadline=None, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                 HealthCheck.filter_too_much])  # fmt: skip
settings.register_profile("long", max_examples=300, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                 HealthCheck.filter_too_much])  # fmt: skip
CI = settings.get_profile(os.environ.get("FPB_FUZZ_PROFILE", "ci"))
LONG = settings.get_profile("long")
BUDGET = 256 * 2**20  # [bytes] FPB_ENV_MAX_BYTES in these tests
ALARM_S = 60  # [s] one draw longer than this is a hang
COUNTS: Counter = Counter()


def _emit_counts() -> dict:
    summary = dict(sorted(COUNTS.items()))
    print("\nfuzz counts:", json.dumps(summary, indent=1))
    path = os.environ.get("FPB_FUZZ_COUNTS")
    if path:
        with open(path, "w") as f:
            json.dump(summary, f, indent=1)
    return summary


@pytest.fixture(scope="module", autouse=True)
def _summary():
    """Emit the counts when the module ends, whichever tests (or markers) ran."""
    yield
    _emit_counts()


@pytest.fixture(scope="module", autouse=True)
def _memory_ceiling():
    """Cap the address space (current size + 4 GiB) while this module runs, so that a draw that
    allocates past the budget fails with MemoryError instead of waking the OOM killer."""
    try:
        import resource

        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        with open("/proc/self/statm") as f:
            vm = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (ImportError, OSError, ValueError):
        yield
        return
    limit = vm + 4 * 2**30
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@pytest.fixture(autouse=True)
def _budget(monkeypatch):
    monkeypatch.setenv("FPB_ENV_MAX_BYTES", "256M")


def finite(x) -> bool:
    """True if every number in ``x`` (arrays, dicts, tuples, scalars) is finite."""
    if isinstance(x, dict):
        return all(finite(v) for v in x.values())
    if isinstance(x, list | tuple):
        return all(finite(v) for v in x)
    if isinstance(x, np.ndarray) and x.dtype.kind in "fc":
        return bool(np.all(np.isfinite(x)))
    if isinstance(x, float | np.floating):
        return math.isfinite(x)
    return True


def outcome(area: str, fn, names: tuple[str, ...] = ()):
    """Run one draw; count and check how it ends (see the module docstring)."""
    COUNTS["draws"] += 1
    COUNTS[f"draws:{area}"] += 1
    try:
        with alarm(ALARM_S), warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            result = fn()
    except (ValueError, TypeError) as exc:
        if type(exc) not in (ValueError, TypeError, ArgumentTypeError):  # the project's own refusal class
            COUNTS[f"other:{type(exc).__name__}"] += 1
            raise AssertionError(f"{area}: a {type(exc).__name__} subclass, not a plain refusal: {exc}") from exc
        COUNTS[f"refused:{type(exc).__name__}"] += 1
        if names:
            assert any(n in str(exc) for n in names), f"{area}: the message does not name {names}: {exc}"
        return None
    except SystemExit as exc:  # argparse's refusal of a bad command line
        COUNTS["refused:SystemExit"] += 1
        assert exc.code in (0, 2), f"{area}: exit code {exc.code!r}"
        return None
    except Exception as exc:
        COUNTS[f"other:{type(exc).__name__}"] += 1
        raise
    assert finite(result), f"{area}: non-finite result {result!r}"
    COUNTS["finite"] += 1
    return result


# --- strategies -----------------------------------------------------------------------------
EXTREME = st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e-12, 1e-6, 1e6, 1e12, 1e300, math.inf, -math.inf,
                           math.nan, 5e-324])  # fmt: skip
NUMBER = st.one_of(st.floats(allow_nan=True, allow_infinity=True), EXTREME, st.integers(-10**20, 10**20))
JUNK = st.one_of(st.text(max_size=5), st.booleans(), st.none(), st.lists(st.floats(), max_size=3),
                 st.just(object()), st.just({"a": 1}))  # fmt: skip
VALUE = st.one_of(NUMBER, JUNK)
OVERRIDES = {
    "radius": st.floats(0.05, 100.0), "weight_ratio": st.floats(0.1, 10.0),
    "scale_bearing_loads": st.booleans(), "vertical_load": st.floats(1e5, 1e8),
    "elements_per_span": st.integers(1, 3), "elements_per_pier": st.integers(1, 3),
    "mass_model": st.sampled_from(["consistent", "lumped"]), "damping": st.floats(0.0, 0.01),
    "ground_load": st.sampled_from(["free", "complete"]), "pier_height": st.floats(2.0, 40.0),
    "gravity": st.floats(5.0, 15.0), "friction": st.sampled_from(["mokha", "coulomb"]),
    "variant": st.sampled_from(["identified", "round_values", "coulomb"]),
    "spans": st.lists(st.floats(5.0, 100.0), min_size=1, max_size=4).map(tuple),
}  # fmt: skip
CONFIG = st.sampled_from(["conventional", "isolated", "hinged", "device"])


@functools.lru_cache(maxsize=4)
def short_record(seed: int = 0, duration: float = 1.0) -> GroundMotion:
    return default_motion(seed).truncated(duration)


def run_simulate(bridge, record, **kwargs):
    r = fpb_env.simulate(bridge, record, **kwargs)
    return (r.displacement, r.velocity, r.friction_force, r.peaks())


# --- specs ---------------------------------------------------------------------------------
def _spec_one_bad(data, simulate: bool = False):
    config = data.draw(CONFIG, label="configuration")
    key = data.draw(st.sampled_from(sorted(OVERRIDES)), label="override")
    value = data.draw(VALUE, label="value")
    names = ("pier_height",) if key == "pier_height" else (key,)
    spec = outcome("spec", lambda: paper_bridge(config, **{key: value}), names)
    if spec is not None and simulate:
        outcome("spec-simulate", lambda: run_simulate(spec, short_record()))


def _spec_many_good(data):
    config = data.draw(CONFIG, label="configuration")
    keys = data.draw(st.sets(st.sampled_from(sorted(OVERRIDES)), max_size=4), label="keys")
    over = {k: data.draw(OVERRIDES[k], label=k) for k in sorted(keys)}
    spec = outcome("spec", lambda: paper_bridge(config, **over))
    if spec is not None:
        outcome("spec-simulate", lambda: run_simulate(spec, short_record()))


def _spec_field(data):
    import dataclasses

    base = paper_bridge(data.draw(CONFIG, label="configuration"))
    field = data.draw(st.sampled_from(["spans", "pier_heights", "weight_ratio", "gravity", "scale_bearing_loads",
                                       "elements_per_span", "mass_model", "name", "deck", "damping"]),
                      label="field")  # fmt: skip
    value = data.draw(VALUE, label="value")
    outcome("BridgeSpec", lambda: dataclasses.replace(base, **{field: value}), (field,))


@given(st.data())
@CI
def test_spec_single_bad_override(data):
    _spec_one_bad(data)


@given(st.data())
@CI
def test_spec_good_overrides_simulate_finite(data):
    _spec_many_good(data)


@given(st.data())
@CI
def test_spec_extreme_override_simulates_finite_or_refuses(data):
    _spec_one_bad(data, simulate=True)


@given(st.data())
@CI
def test_bridgespec_field(data):
    _spec_field(data)


# --- records -------------------------------------------------------------------------------
ACC = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=40),
    st.lists(st.floats(-100.0, 100.0), min_size=2, max_size=40),
    st.integers(2, 30).map(lambda n: np.linspace(-1.0, 1.0, n)),
    st.lists(st.floats(-1e300, 1e300), min_size=2, max_size=40),
    st.lists(st.sampled_from([0.0, 1e300, -1e300, 5e-324]), min_size=2, max_size=10),
    JUNK,
)
DT = st.one_of(st.floats(allow_nan=True, allow_infinity=True), EXTREME, JUNK, st.floats(1e-4, 1.0))


GOOD_ACC = st.lists(st.floats(-1e300, 1e300), min_size=2, max_size=40)


def _record(data):
    bad = data.draw(st.sampled_from(["acceleration", "dt", "none"]), label="bad argument")
    acc = data.draw(ACC if bad == "acceleration" else GOOD_ACC, label="acceleration")
    dt = data.draw(DT if bad == "dt" else st.floats(1e-4, 1.0), label="dt")
    names = (bad,) if bad != "none" else ()
    gm = outcome("GroundMotion", lambda: GroundMotion(acc, dt, "fuzz"), names)
    if gm is not None:
        outcome("GroundMotion-props", lambda: (gm.pga, gm.duration, gm.time[-1]))
        factor = data.draw(VALUE, label="factor")
        outcome("GroundMotion.scaled", lambda: gm.scaled(factor).pga, ("factor", "acceleration"))


@given(st.data())
@CI
def test_ground_motion(data):
    _record(data)


def _synthetic(data):
    from fpb_env.motion import synthetic

    name = data.draw(st.sampled_from(["pga_g", "duration", "dt", "omega_g", "zeta_g", "site",
                                      "baseline_correction"]), label="argument")  # fmt: skip
    value = data.draw(VALUE, label="value")
    kw = {"duration": 2.0, "dt": 0.01, name: value}
    outcome("kanai_tajimi", lambda: synthetic.kanai_tajimi(np.random.default_rng(0), **kw).acceleration, (name,))


@given(st.data())
@CI
def test_synthetic(data):
    _synthetic(data)


# --- simulate -------------------------------------------------------------------------------
def _simulate(data):
    key = data.draw(st.sampled_from(["dt", "method", "capacity", "duration", "initial_state", "linear",
                                     "record"]), label="argument")  # fmt: skip
    value = data.draw(st.one_of(VALUE, st.lists(NUMBER, min_size=1, max_size=8).map(np.array)), label="value")
    record = short_record()
    kw = {}
    if key == "record":
        acc = data.draw(st.lists(st.floats(-1e300, 1e300), min_size=2, max_size=30), label="acc")
        record = GroundMotion(acc, data.draw(st.floats(1e-3, 0.05), label="record_dt"), "fuzz")
    else:
        kw[key] = value
    names = (key,) if key != "record" else ()

    def call():
        out = run_simulate(paper_bridge("isolated"), record, **kw)
        if key == "dt" and float(kw["dt"]) > record.duration:
            raise AssertionError(f"dt = {kw['dt']!r} s longer than the record ({record.duration} s) was accepted")
        return out

    outcome("simulate", call, names)


@given(st.data())
@CI
def test_simulate_arguments(data):
    _simulate(data)


# --- envs and actions -----------------------------------------------------------------------
ENV_IDS = ("fpb_env/FPBBridge-v0", "fpb_env/FPBBridgeFriction-v0", "fpb_env/FPBBridgeCombined-v0")
ENV_ARGS = ["control_dt", "dt", "obs_noise_std", "pga_range_g", "synthetic_duration", "tail_duration",
            "friction_multiplier_range", "actuator_tau", "rate_limit", "weight_shear", "disp_scale",
            "displacement_capacity", "per_bearing", "observation", "method", "bridge", "synthetic_site",
            "termination_penalty"]  # fmt: skip
SMALL_ENV = {"synthetic_duration": 1.0, "tail_duration": 0.2}


def _env_rollout(env_id, kw, actions):
    env = gym.make(env_id, **{**SMALL_ENV, **kw})
    try:
        obs, info = env.reset(seed=0)
        out = [obs]
        for a in actions:
            obs, r, term, trunc, info = env.step(a)
            out += [obs, float(r)]
            if term or trunc:
                break
        return out
    finally:
        env.close()


def _env(data):
    env_id = data.draw(st.sampled_from(ENV_IDS), label="id")
    key = data.draw(st.sampled_from(ENV_ARGS), label="argument")
    value = data.draw(st.one_of(VALUE, st.tuples(NUMBER, NUMBER)), label="value")
    outcome(f"env:{key}", lambda: _env_rollout(env_id, {key: value}, [np.zeros(1, np.float32)] * 0), (key,))


ACTION = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=4).map(
        lambda v: np.array(v, dtype=np.float32)),
    st.sampled_from([np.nan, np.inf, -np.inf, 1e30, -1e30, 0.5]).map(lambda x: np.array([x], np.float32)),
    st.sampled_from([np.nan, np.inf, 1e30]).map(lambda x: np.full(3, x)),
    st.sampled_from([(1, 1), (2,), (0,), (1, 2), (2, 1), (3,)]).map(lambda s: np.zeros(s, np.float32)),
    JUNK,
)


def _checked_rollout(env_id, kw, actions):
    """A rollout that also fails if the env accepts an action of the wrong shape."""
    env = gym.make(env_id, **{**SMALL_ENV, **kw})
    try:
        obs, info = env.reset(seed=0)
        out = [obs]
        shape = env.action_space.shape
        for a in actions:
            # a scalar for a one-channel env is that channel (nothing broadcast); else the exact shape
            wrong = np.shape(a) != shape and not (shape == (1,) and np.shape(a) == ())
            obs, r, term, trunc, info = env.step(a)
            if wrong:
                raise AssertionError(f"an action of shape {np.shape(a)} was accepted for {shape}: {a!r}")
            out += [obs, float(r)]
            if term or trunc:
                break
        return out
    finally:
        env.close()


def _actions(data):
    env_id = data.draw(st.sampled_from(ENV_IDS), label="id")
    actions = data.draw(st.lists(ACTION, min_size=1, max_size=3), label="actions")
    outcome("env-actions", lambda: _checked_rollout(env_id, {}, actions), ("action",))


@given(st.data())
@CI
def test_env_arguments(data):
    _env(data)


@given(st.data())
@CI
def test_env_actions(data):
    _actions(data)


# --- the CLI ---------------------------------------------------------------------------------
def _cli(data, tmp_path):
    from fpb_env.cli import main

    argv = ["simulate", "--config", data.draw(st.sampled_from(["isolated", "hinged", "bogus"]), label="config")]
    flag = data.draw(st.sampled_from(["--dt", "--pga-g", "--seed", "--record", "--json", "--method"]), label="flag")
    raw = data.draw(st.one_of(NUMBER.map(str), st.text(max_size=6), st.sampled_from(
        [str(tmp_path), str(tmp_path / "none.AT2"), "/dev/null", "-1", "nan", "1e-9", "100", "30"])), label="value")
    argv += [flag, raw]
    if flag == "--json":  # only inside tmp_path (or the sampled special paths): never the working tree
        special = {str(tmp_path), str(tmp_path / "none.AT2"), "/dev/null"}
        argv[-1] = raw if raw in special else str(tmp_path / (raw.replace("/", "_").replace("\0", "_") or "empty"))
    if data.draw(st.booleans(), label="--overwrite"):
        argv.append("--overwrite")
    buf = io.StringIO()

    def call():
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            code = main(argv)
        assert code in (0, 2), code
        assert "nan" not in buf.getvalue().lower(), buf.getvalue()
        if flag == "--dt" and code == 0 and float(raw) > 20.0:  # the default record lasts 20 s
            raise AssertionError(f"--dt {raw} longer than the record was accepted")
        return float(code)

    outcome("cli", call, (flag.lstrip("-").replace("-", "_"), flag))


@given(data=st.data())
@CI
def test_cli(data, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative path drawn for --json or --record stays in tmp_path
    _cli(data, tmp_path)


# --- longer runs (``-m expensive``) ----------------------------------------------------------
@pytest.mark.expensive
@given(st.data())
@LONG
def test_spec_long(data):
    _spec_one_bad(data)
    _spec_many_good(data)
    _spec_field(data)


@pytest.mark.expensive
@given(st.data())
@LONG
def test_spec_simulate_long(data):
    _spec_one_bad(data, simulate=True)
    _spec_many_good(data)
    _spec_field(data)


@pytest.mark.expensive
@given(st.data())
@LONG
def test_records_long(data):
    _record(data)
    _synthetic(data)


@pytest.mark.expensive
@given(st.data())
@LONG
def test_simulate_long(data):
    _simulate(data)


@pytest.mark.expensive
@given(st.data())
@settings(LONG, max_examples=100)
def test_env_arguments_long(data):
    _env(data)


@pytest.mark.expensive
@given(st.data())
@settings(LONG, max_examples=100)
def test_env_actions_long(data):
    _actions(data)


@pytest.mark.expensive
@given(data=st.data())
@LONG
def test_cli_long(data, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative path drawn for --json or --record stays in tmp_path
    _cli(data, tmp_path)


def test_zz_fuzz_summary():
    """No draw so far ran out of memory (the counts themselves are emitted at module end)."""
    assert COUNTS.get("other:MemoryError", 0) == 0
