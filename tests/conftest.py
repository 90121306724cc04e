"""Puts the repository root on ``sys.path``, so that tests import the oracles (test-only
reference implementations, not part of the ``rvd`` package) as ``tests.oracles``, whatever the
folder pytest is started from and whether it is started as ``pytest`` or ``python -m pytest``."""

import sys
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
