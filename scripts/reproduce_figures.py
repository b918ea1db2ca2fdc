"""``fpb-env reproduce figures``: see :mod:`fpb_env.commands.figures`."""

import sys

from fpb_env.commands.figures import main

if __name__ == "__main__":
    sys.exit(main())
