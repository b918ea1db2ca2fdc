"""The command-line refusals of issue 19 (section 4), run in-process: each bad value is one
``error: ...`` line on stderr naming the flag and the value, exit status 2, before any work
(nothing on stdout, no run folder, no training, no study started)."""

from __future__ import annotations

import json
import re

import pytest

from fpb_env.commands.outputs import fail, plain

V1 = "fpb_env/FPBBridge-v1"


def _refused(capsys, rc: int, *fragments: str) -> str:
    out, err = capsys.readouterr()
    assert rc == 2, (out[-2000:], err[-2000:])
    err = err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1 and err.startswith("error: "), err[-3000:]
    for f in fragments:
        assert f in err, (f, err)
    assert not re.search(r"np\.\w+\(", err), err  # no numpy reprs
    return err


# --- fpb-env train ----------------------------------------------------------------------------
TRAIN_CASES = [
    (["-n", "0"], ["-n/--n-timesteps", "got 0"]),
    (["-n", "-5"], ["-n/--n-timesteps", "got -5"]),
    (["--n-envs", "0"], ["--n-envs", "got 0"]),
    (["--val-pga", "-1"], ["--val-pga", "-1"]),
    (["--val-pga", "0.3", "nan"], ["--val-pga", "nan"]),
    (["--seed", "-1"], ["--seed", "got -1"]),
    (["--env", "fpb_env/Nope-v1"], ["--env", "'fpb_env/Nope-v1'", "not a registered"]),
    (["--env", "CartPole-v1"], ["--env", "'CartPole-v1'", "not an fpb_env environment"]),
    (["--env-kwargs", "synthetic_duration"], ["--env-kwargs", "'synthetic_duration'", "key:value"]),
    (["--env-kwargs", "pga_range_g:nan"], ["--env-kwargs", "pga_range_g", "nan"]),
    (["--env-kwargs", "colour:1"], ["--env-kwargs", "colour", "takes no argument 'colour'"]),
    (["--env-kwargs", "control_dt:True"], ["--env-kwargs", "control_dt", "True"]),
    (["--env-kwargs", "synthetic_duration:-2"], ["--env-kwargs", "synthetic_duration"]),
    (["-params", "n_steps:0"], ["-params", "n_steps", "got 0"]),
    (["-params", "learning_rate:abc"], ["-params", "learning_rate", "'abc'"]),
    (["-params", "lvl:0.1"], ["-params", "'lvl'", "no hyperparameter"]),
    (["-params", "gamma:True"], ["-params", "gamma", "True"]),
    (["-params", "seed:3"], ["-params", "seed", "--seed"]),
    (["-params", "policy_kwargs:dict(net_arch=["], ["policy_kwargs", "SyntaxError"]),
    (["--device", "gpu9"], ["--device", "'gpu9'"]),
    (["--n-envs", "10000000"], ["rollout buffer", "FPB_ENV_MAX_BYTES"]),  # refused before SB3 allocates
    (["--algo", "sac", "-params", "buffer_size:1000000000"], ["replay buffer", "FPB_ENV_MAX_BYTES"]),
]


@pytest.mark.parametrize(("extra", "fragments"), TRAIN_CASES, ids=[" ".join(c[0]) for c in TRAIN_CASES])
def test_train_refuses_by_name_before_any_work(tmp_path, capsys, extra, fragments):
    pytest.importorskip("stable_baselines3")
    from agents.train import main

    logs = tmp_path / "runs"
    rc = main(["--algo", "ppo", "--env", V1, "-f", str(logs), "--verbose", "0", *extra])
    _refused(capsys, rc, *fragments)
    assert not logs.exists() or not any(logs.rglob("*")), sorted(logs.rglob("*"))


def test_train_resume_with_nothing_to_resume_is_refused(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from agents.train import main

    missing = tmp_path / "nonexistent"
    _refused(capsys, main(["--algo", "ppo", "--env", V1, "--resume", "--run-dir", str(missing)]),
             "--resume", repr(str(missing)), "nothing to resume")  # fmt: skip
    assert not missing.exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    _refused(capsys, main(["--algo", "ppo", "--env", V1, "--resume", "--run-dir", str(empty)]), "nothing to resume")
    logs = tmp_path / "runs"
    _refused(capsys, main(["--algo", "ppo", "--env", V1, "--resume", "-f", str(logs)]), "--resume", "nothing to resume")
    assert not any(logs.rglob("*.json")) if logs.exists() else True


def test_budget_notice_names_the_rollout():
    pytest.importorskip("stable_baselines3")
    from agents.train_checks import budget_notice

    hp = {"n_steps": 128}
    note = budget_notice("ppo", hp, 2048, 64)
    assert note is not None and "-n 2048 runs 8192 steps" in note and "128 x 64" in note
    assert budget_notice("ppo", hp, 8192, 64) is None  # a whole rollout: nothing to say
    assert "-n 16000 runs 16384 steps" in budget_notice("ppo", hp, 16000, 64, start=8192)
    assert "-n 5 runs 8 steps" in budget_notice("sac", {"train_freq": 1}, 5, 4)
    assert budget_notice("sac", {"train_freq": [1, "episode"]}, 5, 4) is None  # episodes vary in length


# --- fpb-env compare --------------------------------------------------------------------------
@pytest.mark.parametrize(("tuned", "fragments"), [
    ([1, 2], ["not an object"]),
    ({"lyapunov": 0.2}, ["'lyapunov'", '"params"']),
    ({"lyapunov": {"params": {"hgh": 0.2}}}, ["'lyapunov'", "'hgh'"]),
    ({"constant": {"params": {"level": "x"}}}, ["'constant'", "level", "'x'"]),
    ({"constant": {"params": {"level": True}}}, ["'constant'", "level", "True"]),
    ({"nope": {"params": {}}}, ["'nope'", "not a tuned controller"]),
])  # fmt: skip
def test_compare_refuses_a_tuned_file_of_the_wrong_shape(tmp_path, capsys, tuned, fragments):
    from agents.compare import main

    path = tmp_path / "tuned.json"
    path.write_text(json.dumps(tuned))
    _refused(capsys, main(["--tuned", str(path), "--out", str(tmp_path / "o"), "--no-cache"]), "--tuned",
             repr(str(path)), *fragments)  # fmt: skip
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(("extra", "fragments"), [
    (["--seeds", "-1"], ["--seeds", "-1"]),
    (["--seeds", "0", str(2**32)], ["--seeds", str(2**32)]),
    (["--n-synthetic", "0"], ["--n-synthetic", "got 0"]),
    (["--clairvoyant-budget", "-3"], ["--clairvoyant-budget", "-3"]),
    (["--n-synthetic", "1000000000"], ["--n-synthetic", "1000000000"]),
    (["--bootstrap", "99999999999999999999"], ["--bootstrap"]),
])  # fmt: skip
def test_compare_refuses_bad_numbers(tmp_path, capsys, extra, fragments):
    from agents.compare import main

    _refused(capsys, main([*extra, "--out", str(tmp_path / "o"), "--no-cache"]), *fragments)


@pytest.mark.parametrize("pga", ["inf", "nan", "1e308", "-0.1", "0"])
def test_compare_refuses_a_pga_that_is_not_a_finite_plausible_one(tmp_path, capsys, pga):
    from agents.compare import main

    with pytest.raises(SystemExit) as exc:  # argparse's type check: its usage, then the error line
        main(["--pga-g", pga, "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"fpb-env compare: error: argument --pga-g: a PGA must be in (0, 10] g, got {pga!r}"


# --- fpb-env fragility and study -------------------------------------------------------------
@pytest.mark.parametrize(("extra", "fragments"), [
    (["--n-boot", "0"], ["--n-boot", "got 0"]),
    (["--n-boot", "-1"], ["--n-boot", "got -1"]),
    (["--stripes", "1"], ["--stripes", "got 1"]),
    (["--stripes", "100000000"], ["--stripes", "100000000"]),
    (["--period-s", "nan"], ["--period-s", "nan"]),
    (["--max-g", "-1"], ["--max-g", "-1"]),
    (["--displacement-capacity-m", "0"], ["--displacement-capacity-m", "0"]),
])  # fmt: skip
def test_fragility_refuses_bad_numbers(tmp_path, capsys, extra, fragments):
    pytest.importorskip("pandas")
    from fpb_env.commands.fragility import main

    out = tmp_path / "frag"
    _refused(capsys, main([*extra, "--out", str(out)]), *fragments)
    assert not out.exists()


def test_error_lines_show_numpy_scalars_as_numbers(capsys):
    import numpy as np

    assert fail(f"control_dt must be positive, got {np.float64(0.015)!r} and {np.int64(3)!r}") == 2
    assert capsys.readouterr().err == "error: control_dt must be positive, got 0.015 and 3\n"
    assert plain("a\n  b np.float32(nan)") == "a b nan"
