"""``python -m vhwalkgen``: the command line, as the ``vhwalkgen`` script."""

import sys

from vhwalkgen.cli import main

sys.exit(main())
