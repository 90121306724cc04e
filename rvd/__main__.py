"""``python -m rvd ...``: the ``rvd`` command."""

import sys

from rvd.cli import main

if __name__ == "__main__":
    sys.exit(main())
