"""Throughput of the native vector env and of its SB3 adapter (see :mod:`fpb_env.bench.vec_env`)."""

from fpb_env.bench.vec_env import main

if __name__ == "__main__":
    main()
