"""``python -m phantom_cosim``: the command line."""

import sys

from .app.cli import main

sys.exit(main())
