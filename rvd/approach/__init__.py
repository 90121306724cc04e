"""Fuel-optimal rendezvous and docking approaches by direct collocation.

:func:`solve_problem` takes a :class:`rvd.config.Problem` (from an ``ocp/*.toml`` file, see
:func:`rvd.config.load_problem`) and returns an :class:`ApproachResult`.
"""

from rvd.approach.ocp import ApproachModel, ApproachOCP, build_model, build_ocp
from rvd.approach.solve import SOLVERS, ApproachResult, delta_v, solve_problem, verify

__all__ = ["SOLVERS", "ApproachModel", "ApproachOCP", "ApproachResult", "build_model",
           "build_ocp", "delta_v", "solve_problem", "verify"]
