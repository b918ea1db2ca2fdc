"""The Ray executor of fpb_env.studies on a local 2-CPU Ray: its table equals the local
executor's bit for bit (but ``wall_time_s``), a worker that dies mid-task is retried and
nothing is lost, and an interrupted study resumes to the same table."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

pd = pytest.importorskip("pandas")
ray = pytest.importorskip("ray")

# one xdist worker runs every Ray test (one local Ray at a time; --dist loadgroup)
pytestmark = pytest.mark.xdist_group("ray")

from fpb_env.studies import ControllerSpec, Ladder, Records, Study, run  # noqa: E402
from fpb_env.studies.executors import LocalExecutor, RayExecutor  # noqa: E402

TESTS = Path(__file__).resolve().parent


def small(controllers=None) -> Study:
    ctl = controllers or (ControllerSpec("const", "agents.passive:ConstantLevel", {"level": 0.1}),
                          ControllerSpec("lyap", "agents.semi_active:LyapunovBangBang", {"high": 0.2}))  # fmt: skip
    return Study(Records("synthetic", n=3, duration_s=3.0), Ladder((0.2, 0.6)), ctl,
                 env_kwargs={"tail_duration": 1.0}, chunk_steps=2000)  # fmt: skip


@pytest.fixture(scope="module")
def local_ray():
    run(small(), LocalExecutor(workers=1))  # the numba cache warm before the workers start
    path = os.pathsep.join([str(TESTS), str(TESTS.parent), os.environ.get("PYTHONPATH", "")])
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
             runtime_env={"env_vars": {"PYTHONPATH": path}})  # fmt: skip
    yield
    ray.shutdown()


def without_wall(df):
    return df.drop(columns=["wall_time_s"])


def test_ray_table_equals_local(local_ray):
    local = run(small(), LocalExecutor(workers=1))
    remote = run(small(), RayExecutor())
    pd.testing.assert_frame_equal(without_wall(remote), without_wall(local))  # exact: no tolerance
    assert ray.is_initialized()  # a Ray it joined is not shut down


def test_a_dying_worker_is_retried_and_nothing_is_lost(local_ray, tmp_path):
    marker = tmp_path / "died"
    ctl = (ControllerSpec("const", "agents.passive:ConstantLevel", {"level": 0.1}),
           ControllerSpec("die", "_study_faults:DieOnce", {"level": 0.1, "marker": str(marker),
                                                      "driver": os.getpid()}))  # fmt: skip
    df = run(small(ctl), RayExecutor(max_retries=2), out=tmp_path / "st")
    assert marker.is_file()  # a worker did die
    assert len(df) == 12 and df["J1"].notna().all()
    a = df[df.controller == "const"].drop(columns=["controller", "index", "wall_time_s"]).reset_index(drop=True)
    b = df[df.controller == "die"].drop(columns=["controller", "index", "wall_time_s"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b)  # the retried task's runs equal the same law's


def test_interrupted_ray_study_resumes(local_ray, tmp_path):
    out = tmp_path / "st"
    local = run(small(), LocalExecutor(workers=1))
    n = []

    def stop(info):
        n.append(info)
        if len(n) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(small(), RayExecutor(), out=out, progress=stop)
    df = run(small(), RayExecutor(), out=out)
    assert df.attrs["timing"]["tasks_loaded"] >= 3
    pd.testing.assert_frame_equal(without_wall(df), without_wall(local))
