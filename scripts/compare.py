"""Compare every controller on the same test records: ``python scripts/compare.py --help``.

    python scripts/compare.py --records ../shared/records --fema nearfield --out /tmp/compare

A thin wrapper of :func:`agents.compare.main` (also ``fpb-env compare``).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from anywhere

from agents.compare import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
