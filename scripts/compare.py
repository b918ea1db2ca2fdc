"""Compare every controller on the same test records (``fpb-env compare``; see :mod:`agents.compare`).

python scripts/compare.py --records ../shared/records --fema nearfield --out /tmp/compare
"""

import sys

from agents.compare import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
