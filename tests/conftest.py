"""Shared fixtures.

Glossary: ``n_dof`` DOFs; ``q``, ``q_dot`` displacements/velocities relative to the ground [m, m/s];
``W`` bearing normal load [N]; ``R`` radius [m]; ``mu`` friction coefficient [-]; ``ag`` ground
acceleration [m/s^2]; ``dt`` step [s]; Table II keys VP [kN], MP [kN-m], DP/DB [cm], AR [kN].
"""

from __future__ import annotations

import contextlib
import signal
from pathlib import Path

import pytest

from fpb_env import GroundMotion
from fpb_env.analysis.table2 import load_paper_table2
from fpb_env.model.assembly import FrictionElement, StructuralModel
from fpb_env.motion.shipped import load_paper_record

# the project's data folder beside the checkout: optional (the paper's three records and Table II
# ship with the package); a test that needs more of it skips with its reason when it is absent
SHARED = Path(__file__).resolve().parents[2] / "shared"
RECORDS = SHARED / "records"
PAPER = SHARED / "paper"
G = 9.80665


def sdof_fpb(mu: float, R: float = 1.0, m: float = 1.0, g: float = 9.81, mu_min: float | None = None,
             rate: float = 0.0, c: float = 0.0) -> StructuralModel:
    """A rigid mass m on one FPB: k = W/R, friction mu W, base-excited (E = -m)."""
    W = m * g
    fe = FrictionElement("b", "bearing", W, mu, mu if mu_min is None else mu_min, rate)
    return StructuralModel.from_matrices([[m]], [[W / R]], [[c]], [[1.0]], [-m], (fe,))


@contextlib.contextmanager
def alarm(seconds: int):
    """Fail a draw that runs longer than ``seconds`` (a hang) instead of blocking CI."""

    def handler(signum, frame):
        raise TimeoutError(f"draw took longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, handler)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def paper_record(name: str) -> GroundMotion:
    """One of the paper's records (``"el_centro"``, ``"kobe"``, ``"mexico"``), shipped with the package."""
    gm = load_paper_record(name)
    return GroundMotion(gm.acceleration, gm.dt, name)


@pytest.fixture(scope="session")
def kobe() -> GroundMotion:
    return paper_record("kobe")


@pytest.fixture(scope="session")
def table2_paper() -> dict:
    """The paper's Table II, shipped with the package."""
    return load_paper_table2()
