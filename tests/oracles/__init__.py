"""Test oracles: independent reference implementations that tests, notebooks and benchmarks
check rvd against. Not part of the ``rvd`` package (not in the wheel)."""
