"""``python -m qcsnet``: the command-line tool."""

import sys

from qcsnet.cli import main

sys.exit(main())
