r"""Collocation schemes: trapezoidal, Hermite-Simpson (separated) and Legendre-Gauss-Radau.

Each ``*_interval(grid, k)`` adds to the builder the defect rows of interval ``k`` (group
``"dynamics"``, stage ``k``) and returns an :class:`Interval` with the interval's end state, its
interior path-constraint points and its quadrature nodes. Defects are state differences divided
by ``x_scale`` (not by ``h``): their Jacobian with respect to the scaled variables is then
:math:`I + O(h)`, O(1) for every ``N``.

Notation: :math:`x_0 = x_k` (start node), :math:`x_e` the end state (:math:`x_{k+1}`, or the
stage-``k`` copy :math:`x^e_k` in the ``"stagewise"`` layout), :math:`f_i = f(x_i, u_i, p)`.

Sources (no seed in ../shared/seeds covers transcription): Betts, *Practical Methods for
Optimal Control Using Nonlinear Programming*, 2nd ed. (SIAM 2010), ch. 4 (trapezoidal and
separated Hermite-Simpson discretisations); Kelly, *An Introduction to Trajectory
Optimization: How to Do Your Own Direct Collocation*, SIAM Review 59(4) 2017, §3 (trapezoidal)
and §4 (Hermite-Simpson); Garg et al., *A unified framework for the numerical solution of
optimal control problems using pseudospectral methods*, Automatica 46(11) 2010 (Radau
collocation); CasADi's ``docs/examples/python/direct_collocation.py`` (Lagrange-basis
coefficients). Each formula below is checked by tests/test_transcription.py (orders of
accuracy, exactness on polynomials, and the flipped-sign Hermite midpoint).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from rvd.errors import InputError
from rvd.transcription.grid import TranscriptionGrid
from rvd.transcription.trajectory import PathPoint, QuadratureNode

__all__ = [
    "Interval",
    "hermite_midpoint",
    "hermite_simpson_interval",
    "radau_coefficients",
    "radau_interval",
    "trapezoidal_interval",
]


@dataclass
class Interval:
    """What a scheme returns for interval ``k``.

    Attributes:
        x_end: end state to tie to :math:`x_{k+1}` by continuity, or ``None`` when the scheme
            used :math:`x_{k+1}` itself (``"compact"`` collocation).
        x_end_point: the end state as a stage-``k`` expression (for the last path point).
        interior: path points strictly inside the interval.
        quadrature: the interval's quadrature nodes.
    """

    x_end: Any
    x_end_point: Any
    interior: list[PathPoint] = field(default_factory=list)
    quadrature: list[QuadratureNode] = field(default_factory=list)


def _defect(grid: TranscriptionGrid, residual, k: int, tau: float) -> None:
    grid.builder.constraint(
        residual, group="dynamics", stage=k, time=grid.time(k, tau), scale=grid.x_scale
    )


def _continuity_end(grid: TranscriptionGrid, k: int, x_end):
    """(x_end for continuity, or None in compact layout)."""
    return None if grid.layout == "compact" else x_end


def trapezoidal_interval(grid: TranscriptionGrid, k: int) -> Interval:
    r"""Trapezoidal collocation (Lobatto IIIA, 2 points; order 2).

    .. math:: x_e - x_0 - \tfrac{h}{2}\,(f_0 + f_e) = 0

    Quadrature :math:`\int l \approx \tfrac{h}{2}(l_0 + l_e)`.

    Source: Betts 2010 ch. 4; Kelly 2017 §3.
    """
    h = grid.h(k)
    x0, xe = grid.X[k], grid.end_state(k)
    u0, ue = grid.control(k, 0.0), grid.control(k, 1.0)
    f0, fe = grid.xdot(x0, u0, grid.time(k, 0.0)), grid.xdot(xe, ue, grid.time(k, 1.0))
    _defect(grid, xe - x0 - h / 2 * (f0 + fe), k, 1.0)
    quad = [
        QuadratureNode(k, grid.time(k, 0.0), h / 2, x0, u0),
        QuadratureNode(k, grid.time(k, 1.0), h / 2, xe, ue),
    ]
    return Interval(_continuity_end(grid, k, xe), xe, [], quad)


def hermite_midpoint(x0, xe, f0, fe, h):
    r"""Cubic-Hermite interpolant of the state at the interval midpoint.

    .. math:: x_m = \tfrac12 (x_0 + x_e) + \tfrac{h}{8}\,(f_0 - f_e)

    Source: Betts 2010 ch. 4 (separated Hermite-Simpson); Kelly 2017 §4.
    """
    return (x0 + xe) / 2 + h / 8 * (f0 - fe)


def hermite_simpson_interval(grid: TranscriptionGrid, k: int) -> Interval:
    r"""Separated Hermite-Simpson collocation (Lobatto IIIA, 3 points; order 4).

    With a midpoint state variable :math:`x_m` (stage ``k``) and :math:`u_m = u(k, 1/2)`:

    .. math::

        x_m - \Big[\tfrac12 (x_0 + x_e) + \tfrac{h}{8}(f_0 - f_e)\Big] = 0, \qquad
        x_e - x_0 - \tfrac{h}{6}\,(f_0 + 4 f_m + f_e) = 0.

    Quadrature (Simpson) :math:`\int l \approx \tfrac{h}{6}(l_0 + 4 l_m + l_e)`.

    Source: Betts 2010 ch. 4 (separated Hermite-Simpson); Kelly 2017 §4.
    """
    h = grid.h(k)
    x0, xe = grid.X[k], grid.end_state(k)
    xm = grid.state_variable(f"x_mid[{k}]", k, k + 0.5)
    u0, um, ue = grid.control(k, 0.0), grid.control(k, 0.5), grid.control(k, 1.0)
    f0 = grid.xdot(x0, u0, grid.time(k, 0.0))
    fm = grid.xdot(xm, um, grid.time(k, 0.5))
    fe = grid.xdot(xe, ue, grid.time(k, 1.0))
    _defect(grid, xm - hermite_midpoint(x0, xe, f0, fe, h), k, 0.5)
    _defect(grid, xe - x0 - h / 6 * (f0 + 4 * fm + fe), k, 1.0)
    interior = [PathPoint(k, grid.time(k, 0.5), xm, um)]
    quad = [
        QuadratureNode(k, grid.time(k, 0.0), h / 6, x0, u0),
        QuadratureNode(k, grid.time(k, 0.5), 4 * h / 6, xm, um),
        QuadratureNode(k, grid.time(k, 1.0), h / 6, xe, ue),
    ]
    return Interval(_continuity_end(grid, k, xe), xe, interior, quad)


def radau_coefficients(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Radau collocation constants for ``degree`` :math:`d` points.

    With :math:`\tau_0 = 0` and :math:`\tau_1..\tau_d` the Legendre-Gauss-Radau points of
    ``casadi.collocation_points(d, "radau")`` (:math:`\tau_d = 1`), and :math:`L_r` the Lagrange
    basis on :math:`\tau_0..\tau_d`:

    .. math::

        D_{jr} = \dot L_r(\tau_j)\ (j = 1..d,\ r = 0..d), \qquad
        b_j = \int_0^1 \ell_j(\tau)\, d\tau\ (j = 1..d),

    where :math:`\ell_j` is the Lagrange basis on :math:`\tau_1..\tau_d` only (the Radau
    quadrature, exact for polynomials of degree :math:`2d - 2`).

    Returns:
        ``(tau, D, b)``: ``tau`` of length ``d+1`` (with 0), ``D`` of shape ``(d, d+1)``,
        ``b`` of length ``d``.
    """
    if isinstance(degree, bool) or int(degree) != degree or degree < 1:
        raise InputError(f"radau degree must be a positive integer, got {degree!r}")
    tau, deriv, weights = _radau_coefficients(int(degree))
    return tau.copy(), deriv.copy(), weights.copy()


@functools.lru_cache(maxsize=16)
def _radau_coefficients(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    tau = np.array([0.0, *ca.collocation_points(d, "radau")])
    deriv = np.zeros((d, d + 1))
    for r in range(d + 1):
        basis = np.poly1d([1.0])
        for s in range(d + 1):
            if s != r:
                basis = basis * np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        slope = np.polyder(basis)
        deriv[:, r] = slope(tau[1:])
    weights = np.zeros(d)
    for j in range(1, d + 1):
        basis = np.poly1d([1.0])
        for s in range(1, d + 1):
            if s != j:
                basis = basis * np.poly1d([1.0, -tau[s]]) / (tau[j] - tau[s])
        antiderivative = np.polyint(basis)
        weights[j - 1] = antiderivative(1.0) - antiderivative(0.0)
    return tau, deriv, weights


def radau_interval(grid: TranscriptionGrid, k: int, degree: int) -> Interval:
    r"""Legendre-Gauss-Radau collocation of degree :math:`d` (Radau IIA; order :math:`2d-1`).

    States :math:`X_1..X_d` at :math:`t(k, \tau_j)` (stage ``k``; :math:`X_0 = x_k`, and
    :math:`X_d` is the end state), controls :math:`u_j = u(k, \tau_j)`:

    .. math:: \sum_{r=0}^{d} D_{jr}\, X_r - h\, f(X_j, u_j, p) = 0,\qquad j = 1..d.

    Quadrature :math:`\int l \approx h \sum_{j=1}^{d} b_j\, l(X_j, u_j)`.

    Source: Garg et al. 2010 (LGR differentiation form, here on :math:`\tau \in [0, 1]` with
    the non-collocated start point :math:`\tau_0 = 0`); coefficients as in CasADi
    ``direct_collocation.py``.
    """
    tau, deriv, weights = radau_coefficients(degree)
    d = len(weights)
    h = grid.h(k)
    states = [grid.X[k]]
    for j in range(1, d):
        states.append(grid.state_variable(f"x_colloc[{k},{j}]", k, k + tau[j]))
    xe = grid.end_state(k)
    states.append(xe)
    controls = [grid.control(k, float(tau[j])) for j in range(d + 1)]
    for j in range(1, d + 1):
        slope = float(deriv[j - 1, 0]) * states[0]
        for r in range(1, d + 1):
            slope = slope + float(deriv[j - 1, r]) * states[r]
        residual = slope - h * grid.xdot(states[j], controls[j], grid.time(k, float(tau[j])))
        _defect(grid, residual, k, float(tau[j]))
    interior = [
        PathPoint(k, grid.time(k, float(tau[j])), states[j], controls[j]) for j in range(1, d)
    ]
    quad = [
        QuadratureNode(
            k, grid.time(k, float(tau[j])), h * float(weights[j - 1]), states[j], controls[j]
        )
        for j in range(1, d + 1)
    ]
    return Interval(_continuity_end(grid, k, xe), xe, interior, quad)
