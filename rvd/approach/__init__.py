"""Fuel-optimal rendezvous and docking approaches by direct collocation.

:class:`ApproachSolver` builds one problem structure once and solves it many times with new
parameter values (boundary states, horizon, thrust limit, target orbit, corridor geometry);
:func:`solve_problem` does both for one :class:`rvd.approach.problem.Problem` (from an
``ocp/*.toml`` file, see :func:`rvd.config.load_problem`) and returns an
:class:`ApproachResult`. Names are imported lazily so that ``rvd.config`` can import the
typed problem objects without importing the OCP machinery.
"""

from importlib import import_module

_EXPORTS = {
    "ApproachModel": "rvd.approach.ocp",
    "ApproachOCP": "rvd.approach.ocp",
    "build_model": "rvd.approach.ocp",
    "build_ocp": "rvd.approach.ocp",
    "SOLVERS": "rvd.approach.solve",
    "ApproachResult": "rvd.approach.solve",
    "ApproachSolver": "rvd.approach.solve",
    "delta_v": "rvd.approach.solve",
    "solve_problem": "rvd.approach.solve",
    "verify": "rvd.approach.solve",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'rvd.approach' has no attribute {name!r}")
