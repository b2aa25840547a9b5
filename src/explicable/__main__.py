"""``python -m explicable``: the command line, the same as the ``explicable`` script."""

from __future__ import annotations

import sys

from explicable.cli import main

if __name__ == "__main__":
    sys.exit(main())
