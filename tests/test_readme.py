"""The README stays true: its commands, and the environment page (the env's docstring)."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from fpb_env.envs.bridge_env import FPBBridgeEnv

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _norm(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip()


def test_readme_shows_the_env_docstring():
    doc = inspect.cleandoc(FPBBridgeEnv.__doc__)
    body = doc.split("\n", 1)[1]  # after the summary line
    sections = re.split(r"\n(?=## )", body)
    readme = _norm(README)
    for sec in sections:
        if sec.strip():
            assert _norm(sec).replace("## ", "### ") in readme, sec[:80]


def test_readme_commands_match_ci():
    block = README.split("```bash", 1)[1].split("```", 1)[0]
    lines = [ln.split("#")[0].strip() for ln in block.strip().splitlines()]
    assert lines[0].startswith("pip install torch==2.13.0")
    assert lines[1] == "fpb-env compare"
    assert lines[2] == "python -m pytest -q"
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python -m pytest -q" in ci and "torch==2.13.0" in ci
