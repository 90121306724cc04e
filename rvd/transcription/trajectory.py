r"""What a transcription hands back: the discretised trajectory as NLP expressions.

A :class:`Trajectory` holds physical CasADi expressions (functions of the
:class:`~rvd.transcription.nlp.NLPBuilder` decision variables): node times ``t``, node states
``X``, controls ``U``, every point where path constraints must hold (``points``) and the
scheme's own quadrature rule (``quadrature_nodes``), so that the OCP layer can add costs and
constraints without knowing which scheme produced them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from rvd.errors import InputError

__all__ = ["FreeTime", "PathPoint", "QuadratureNode", "Trajectory"]


@dataclass(frozen=True)
class FreeTime:
    r"""A free final time :math:`T \in [lb, ub]` [s], decided by the solver.

    In the ``"stagewise"`` layout every stage ``k`` gets its own copy :math:`T_k` with the
    continuity rows :math:`T_{k+1} = T_k` (fatrop needs every row and the Hessian to be
    stage-local, so a single global :math:`T` would break its structure); in ``"compact"`` one
    variable ``T`` (stage 0) is shared by all intervals.

    Attributes:
        lb, ub: bounds on :math:`T` [s], ``0 < lb <= ub``.
        init: initial guess [s]; also the time used to evaluate guess and bound callables.
        scale: physical size of one solver unit [s]; ``None`` means ``init``.
    """

    lb: float
    ub: float
    init: float
    scale: float | None = None

    def __post_init__(self) -> None:
        if not (0.0 < self.lb <= self.init <= self.ub):
            raise InputError(
                f"FreeTime needs 0 < lb <= init <= ub, got lb={self.lb}, init={self.init}, "
                f"ub={self.ub}"
            )
        if self.scale is not None and not self.scale > 0.0:
            raise InputError(f"FreeTime scale must be positive, got {self.scale}")


class PathPoint(NamedTuple):
    """A point where path constraints must hold: ``(stage, time, x, u)``.

    ``x`` and ``u`` are physical expressions of quantities of ``stage`` only (in the
    ``"stagewise"`` layout), so a constraint ``c(x, u)`` added at ``stage`` keeps fatrop's
    structure. ``time`` is a float or, for a free final time, an expression [s].
    """

    stage: int
    time: Any
    x: Any
    u: Any


class QuadratureNode(NamedTuple):
    r"""One term :math:`w_i\, l(x_i, u_i)` of the scheme's quadrature of a running cost."""

    stage: int
    time: Any
    weight: Any
    x: Any
    u: Any


@dataclass(frozen=True)
class Trajectory:
    r"""A transcribed trajectory on ``N`` intervals of :math:`[t_0, t_0 + T]`.

    Attributes:
        method: ``"trapezoidal"``, ``"hermite-simpson"``, ``"radau"`` or
            ``"multiple-shooting"``.
        control: ``"zoh"`` (piecewise constant per interval) or ``"linear"`` (node values,
            linear inside an interval).
        layout: ``"stagewise"`` (fatrop-compatible) or ``"compact"`` (fewest variables).
        N: number of intervals.
        T: final-time length :math:`T` [s] (float, or the stage-0 copy of a free time).
        t: ``N+1`` node times [s] (floats or expressions).
        h: ``N`` interval lengths [s].
        X: ``N+1`` physical node states (column expressions, :math:`x_k` is stage ``k``).
        U: controls: ``N`` interval values for ``"zoh"``, ``N+1`` node values for ``"linear"``.
        points: every point where path constraints must hold, nodes and interior
            collocation/midpoint/sub-step points, each once, in time order.
        quadrature_nodes: the scheme's quadrature rule, :math:`\int l\,dt \approx
            \sum_i w_i\, l(x_i, u_i)`.
        x_scale, u_scale: the state and control scales the variables were declared with.
        degree: collocation degree (``"radau"``), else ``None``.
        integrator: one-step method (``"multiple-shooting"``), else ``None``.
        n_substeps: steps per interval (``"multiple-shooting"``), else 1.
    """

    method: str
    control: str
    layout: str
    N: int
    T: Any
    t: tuple
    h: tuple
    X: tuple
    U: tuple
    points: tuple[PathPoint, ...]
    quadrature_nodes: tuple[QuadratureNode, ...]
    x_scale: np.ndarray
    u_scale: np.ndarray
    degree: int | None = None
    integrator: str | None = None
    n_substeps: int = 1
    #: the grid that declared the variables (re-sets boundary states, guesses and bounds of
    #: a built NLP)
    grid: Any = field(default=None, repr=False, compare=False)

    def quadrature(self, running_cost: Callable[[Any, Any], Any]):
        r"""The scheme's quadrature of :math:`\int_{t_0}^{t_0+T} l(x, u)\, dt`.

        .. math:: \int l\,dt \approx \sum_i w_i\, l(x_i, u_i)

        with the nodes and weights of the transcription: trapezoid (:math:`h/2, h/2`),
        Simpson (:math:`h/6, 4h/6, h/6`), Radau (:math:`h\,b_j`) or the Runge-Kutta weights
        of each shooting sub-step (:math:`h_s b_i` at the stage states), so the cost is
        integrated to the same order as the dynamics.

        Args:
            running_cost: ``l(x, u) -> scalar expression`` of physical state and control.
        """
        terms = [q.weight * running_cost(q.x, q.u) for q in self.quadrature_nodes]
        total = terms[0]
        for term in terms[1:]:
            total = total + term
        return total
