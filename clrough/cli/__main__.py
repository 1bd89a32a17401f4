"""``python -m clrough.cli``: the same as ``clrough``."""

import sys

from . import main

sys.exit(main())
