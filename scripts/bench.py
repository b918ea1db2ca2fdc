"""Benchmarks of fpb_env (``fpb-env bench``; see :mod:`fpb_env.bench`)."""

import sys

from fpb_env.bench import main

if __name__ == "__main__":
    rc = main()
    sys.exit(rc if isinstance(rc, int) else 0)  # main returns the results, or 2 for bad paths
