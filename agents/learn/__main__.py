"""``python -m agents.learn``: :func:`agents.learn.cli.main`."""

import sys

from .cli import main

sys.exit(main())
