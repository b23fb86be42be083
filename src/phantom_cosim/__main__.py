"""``python -m phantom_cosim``: the command line."""

import sys

from .cli import main

sys.exit(main())
