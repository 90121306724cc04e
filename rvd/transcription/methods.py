r"""Transcription methods as objects carrying their own options.

``Trapezoidal()``, ``HermiteSimpson()``, ``Radau(degree=3)``,
``MultipleShooting(integrator="rk4", substeps=4)`` and ``ExactZOH()`` each build one interval
of a :class:`~rvd.transcription.grid.TranscriptionGrid` (its defect rows on the builder, its
interior path-constraint points and its quadrature nodes); :func:`rvd.transcription.transcribe`
loops over the intervals. :data:`METHOD_TYPES` is the one enumeration of methods (the problem
files' ``[horizon] method`` names); :func:`method_from` makes an object from a name and
options.

Orders of accuracy and the equations: :mod:`rvd.transcription.collocation` (trapezoidal,
Hermite-Simpson, Radau), :mod:`rvd.transcription.shooting` (RK4 / Runge-Kutta-Gill),
:mod:`rvd.transcription.exact` (Van Loan exact zero-order hold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from rvd.errors import InputError
from rvd.transcription.collocation import (
    Interval,
    hermite_simpson_interval,
    radau_coefficients,
    radau_interval,
    trapezoidal_interval,
)
from rvd.transcription.exact import exact_zoh_interval
from rvd.transcription.shooting import INTEGRATORS, multiple_shooting_interval

__all__ = ["METHOD_TYPES", "ExactZOH", "HermiteSimpson", "Method", "MultipleShooting", "Radau",
           "Trapezoidal", "method_from"]


@dataclass(frozen=True)
class Method:
    """A transcription scheme; subclasses set ``name`` and implement :meth:`interval`."""

    name: ClassVar[str] = ""
    #: only this layout's condensed form is possible (exact ZOH)
    condensable: ClassVar[bool] = False

    def interval(self, grid, k: int) -> Interval:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> str:
        return self.name


@dataclass(frozen=True)
class Trapezoidal(Method):
    name: ClassVar[str] = "trapezoidal"

    def interval(self, grid, k: int) -> Interval:
        return trapezoidal_interval(grid, k)


@dataclass(frozen=True)
class HermiteSimpson(Method):
    name: ClassVar[str] = "hermite-simpson"

    def interval(self, grid, k: int) -> Interval:
        return hermite_simpson_interval(grid, k)


@dataclass(frozen=True)
class Radau(Method):
    """Legendre-Gauss-Radau collocation with ``degree`` points per interval."""

    degree: int = 3
    name: ClassVar[str] = "radau"

    def __post_init__(self) -> None:
        radau_coefficients(self.degree)  # validates the degree

    def interval(self, grid, k: int) -> Interval:
        return radau_interval(grid, k, self.degree)

    def describe(self) -> str:
        return f"radau (degree {self.degree})"


@dataclass(frozen=True)
class MultipleShooting(Method):
    """Multiple shooting with ``substeps`` explicit RK steps (``"rk4"`` or ``"rkg"``)."""

    integrator: str = "rk4"
    substeps: int = 1
    name: ClassVar[str] = "multiple-shooting"

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise InputError(f"integrator must be one of {INTEGRATORS}, got "
                             f"{self.integrator!r}")
        if isinstance(self.substeps, bool) or int(self.substeps) != self.substeps or \
                self.substeps < 1:
            raise InputError(f"substeps must be a positive integer, got {self.substeps!r}")

    def interval(self, grid, k: int) -> Interval:
        return multiple_shooting_interval(grid, k, self.integrator, int(self.substeps))

    def describe(self) -> str:
        return f"multiple shooting ({self.integrator}, {self.substeps} substep(s))"


@dataclass(frozen=True)
class ExactZOH(Method):
    """Exact zero-order hold of linear time-invariant dynamics (no discretization error)."""

    name: ClassVar[str] = "exact-zoh"
    condensable: ClassVar[bool] = True

    def interval(self, grid, k: int) -> Interval:
        return exact_zoh_interval(grid, k)


#: name -> method class: the one enumeration of transcription methods
METHOD_TYPES: dict[str, type[Method]] = {
    cls.name: cls for cls in (Trapezoidal, HermiteSimpson, Radau, MultipleShooting, ExactZOH)
}


def method_from(method, *, degree: int = 3, integrator: str = "rk4",
                substeps: int = 1) -> Method:
    """A method object from an object or a name (with the options that name takes)."""
    if isinstance(method, Method):
        return method
    cls = METHOD_TYPES.get(method) if isinstance(method, str) else None
    if cls is None:
        raise InputError(f"method must be one of {tuple(METHOD_TYPES)}, got {method!r}")
    if cls is Radau:
        return Radau(degree=degree)
    if cls is MultipleShooting:
        return MultipleShooting(integrator=integrator, substeps=substeps)
    return cls()
