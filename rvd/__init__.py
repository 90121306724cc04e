"""rvd: spacecraft rendezvous, proximity operations and docking guidance.

Every equation set is written once as CasADi expressions (SX/MX/DM alike) and frozen into a
named ``casadi.Function`` whose name is its C symbol (``rvd_<model>_<output>``).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rvd")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
