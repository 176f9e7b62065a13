"""``python -m pyrobocop``: the command line, as the ``pyrobocop`` console script runs it."""

import sys

from .cli.main import main

sys.exit(main())
