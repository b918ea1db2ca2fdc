"""``python -m agents.compare``: the ``fpb-env compare`` command."""

import sys

from .main import main

sys.exit(main())
