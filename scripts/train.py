"""``fpb-env train``: see :mod:`agents.train` (needs the ``[rl]`` extra)."""

import sys

from agents.train import main

if __name__ == "__main__":
    sys.exit(main())
