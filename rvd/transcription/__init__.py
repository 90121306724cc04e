"""Direct transcription of optimal-control problems into scaled, stage-ordered NLPs.

Methods are objects with their own options (:mod:`rvd.transcription.methods`:
``Radau(degree=3)``, ``MultipleShooting(integrator="rk4", substeps=4)``, ``ExactZOH()``);
:func:`transcribe` turns any dynamics ``casadi.Function`` ``f(x, u, p) -> xdot`` into NLP
pieces on an :class:`NLPBuilder`: trapezoidal, Hermite-Simpson (separated), Legendre-Gauss-Radau
collocation of selectable degree, and multiple shooting with RK4 / Runge-Kutta-Gill steps;
piecewise-constant ("zoh", the default) or piecewise-linear controls; variables and defects
scaled to O(1); every variable and row tagged with its stage so fatrop can detect the
optimal-control structure.
"""

from rvd.transcription.methods import (
    METHOD_TYPES,
    ExactZOH,
    HermiteSimpson,
    Method,
    MultipleShooting,
    Radau,
    Trapezoidal,
    method_from,
)
from rvd.transcription.nlp import NLPBounds, NLPBuilder, NLPSolution, NLPSolveError, Violation
from rvd.transcription.trajectory import FreeTime, PathPoint, QuadratureNode, Trajectory
from rvd.transcription.transcribe import METHODS, transcribe

__all__ = [
    "METHODS",
    "METHOD_TYPES",
    "ExactZOH",
    "HermiteSimpson",
    "Method",
    "MultipleShooting",
    "Radau",
    "Trapezoidal",
    "method_from",
    "FreeTime",
    "NLPBounds",
    "NLPBuilder",
    "NLPSolution",
    "NLPSolveError",
    "PathPoint",
    "QuadratureNode",
    "Trajectory",
    "Violation",
    "transcribe",
]
