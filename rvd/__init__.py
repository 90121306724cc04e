"""rvd: spacecraft rendezvous, proximity operations and docking guidance.

Every equation set is written once as CasADi expressions (SX/MX/DM alike) and frozen into a
named ``casadi.Function`` whose name is its C symbol (``rvd_<model>_<output>``);
``rvd.function(name)`` returns any of them and ``rvd.functions()`` lists them
(:mod:`rvd.registry`), ``rvd.model(name)`` / ``rvd.models()`` the model descriptions.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rvd")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__", "function", "functions", "model", "models"]

#: Names served by :mod:`rvd.registry`, imported on first use so that ``import rvd`` stays cheap.
_REGISTRY_NAMES = ("function", "functions", "model", "models")


def __getattr__(name: str):
    if name in _REGISTRY_NAMES:
        from rvd import registry

        return getattr(registry, name)
    raise AttributeError(f"module 'rvd' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_REGISTRY_NAMES})
