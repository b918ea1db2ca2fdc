"""Shared fixtures.

Glossary: ``n_dof`` DOFs; ``q``, ``q_dot`` displacements/velocities relative to the ground [m, m/s];
``W`` bearing normal load [N]; ``R`` radius [m]; ``mu`` friction coefficient [-]; ``ag`` ground
acceleration [m/s^2]; ``dt`` step [s]; Table II keys VP [kN], MP [kN-m], DP/DB [cm], AR [kN].
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fpb_env import GroundMotion
from fpb_env.model.assembly import FrictionElement, StructuralModel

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


def paper_record(name: str) -> GroundMotion:
    """One of the paper's records from ../shared/records (skips if absent)."""
    files = {"el_centro": ("elcentro_1940_ns.txt", 0.02), "kobe": ("kobe_1995_jma_ns.txt", 0.01),
             "mexico": ("mexico_1985_sct1_ew.txt", 0.02)}  # fmt: skip
    fname, dt = files[name]
    path = RECORDS / fname
    if not path.exists():
        pytest.skip(f"{path} not available")
    return GroundMotion(np.loadtxt(path) * G, dt, name)


@pytest.fixture(scope="session")
def kobe() -> GroundMotion:
    return paper_record("kobe")


@pytest.fixture(scope="session")
def table2_paper() -> dict:
    path = PAPER / "table2_paper.json"
    if not path.exists():
        pytest.skip("table2_paper.json not available")
    return json.loads(path.read_text())
