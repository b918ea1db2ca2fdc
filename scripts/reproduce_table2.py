"""``fpb-env reproduce table2``: see :mod:`fpb_env.commands.table2`."""

import sys

from fpb_env.commands.table2 import main

if __name__ == "__main__":
    sys.exit(main())
