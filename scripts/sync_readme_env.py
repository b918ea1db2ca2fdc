"""Copy FPBBridgeEnv's docstring (the env's documentation page) into README.md.

    python scripts/sync_readme_env.py        # rewrites the block between the ENV-DOC markers

``tests/test_readme.py`` fails when the README and the docstring drift apart.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from fpb_env.envs.bridge_env import FPBBridgeEnv

START, END = "<!-- ENV-DOC-START -->", "<!-- ENV-DOC-END -->"


def section() -> str:
    """The README's environment section, generated from the env's docstring."""
    doc = inspect.cleandoc(FPBBridgeEnv.__doc__)
    summary, body = doc.split("\n", 1)
    body = re.sub(r"^## ", "### ", body.strip(), flags=re.M)
    return f"{START}\n{summary}\n\n{body}\n{END}"


def main() -> None:
    """Rewrite the README's environment section."""
    path = Path(__file__).resolve().parents[1] / "README.md"
    text = path.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"README.md has no {START} ... {END} block")
    head, rest = text.split(START, 1)
    tail = rest.split(END, 1)[1]
    path.write_text(head + section() + tail)


if __name__ == "__main__":
    main()
