"""Throughput of the native vector env and of its SB3 adapter (see :mod:`fpb_env.bench.vec_env`)."""

import sys

from fpb_env.bench.vec_env import main

if __name__ == "__main__":
    rc = main()
    sys.exit(rc if isinstance(rc, int) else 0)  # main returns the results, or 2 for bad paths
