"""Benchmarks of fpb_env (``fpb-env bench``; see :mod:`fpb_env.bench`)."""

from fpb_env.bench import main

if __name__ == "__main__":
    main()
