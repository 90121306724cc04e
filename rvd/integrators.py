"""One-step integrators as symbolic CasADi Functions, and a CVODES truth propagator.

Two families live here:

* **Fixed-step explicit Runge-Kutta steps** (Runge-Kutta-Gill, classical RK4, explicit Euler),
  written once for SX, MX and DM. :func:`step_function` freezes one step of length ``h`` into a
  named ``casadi.Function`` ``(x0, u, p, h) -> xf`` that can sit inside an NLP or be exported to C;
  :func:`rk_step_expr` returns the same step as an expression, for transcription code that
  inlines it; :func:`rk_stages`, the one tableau engine both use, also gives the stage states
  (the quadrature nodes of multiple shooting) and takes a control that varies over the step.
* **Variable-step truth propagation** with SUNDIALS CVODES (:func:`propagate`,
  :func:`truth_step_function`), the independent reference that tests and simulations compare the
  fixed-step schemes against.

Dynamics are autonomous ``casadi.Function`` objects with exactly three inputs and one output,
``f(x, u, p) -> xdot``: ``x`` the state (dense column, size ``nx``), ``u`` the control (held
constant over a step: zero-order hold), ``p`` parameters (either may have size 0).

Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951, as in
../shared/equations/henderson.md §8). Deviation: the report integrates the 26/32-state vector with
RKG only; the generic tableau step, RK4 and the CVODES propagator are additions (Not in report).
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from decimal import Decimal, localcontext
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from rvd.errors import InputError
from rvd.validation import vector

__all__ = [
    "ButcherTableau",
    "EULER",
    "RK4",
    "RKG",
    "RKStage",
    "TABLEAUS",
    "check_dynamics",
    "rk_stages",
    "rk_step_expr",
    "step_function",
    "truth_step_function",
    "propagate",
]


# --------------------------------------------------------------------------------------------
# Butcher tableaus
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ButcherTableau:
    r"""Coefficients of an explicit Runge-Kutta method with ``s`` stages.

    .. math::

        k_i = f\Big(x + h \sum_{j<i} a_{ij} k_j,\; u,\; p\Big), \qquad
        x_f = x + h \sum_{i=1}^{s} b_i k_i

    ``c`` (the stage times, :math:`c_i = \sum_j a_{ij}`): the autonomous zero-order-hold step
    never reads it; :func:`rk_stages` passes it to a control or parameters that vary over the
    step (multiple shooting).

    Attributes:
        name: short identifier (``"rkg"``), used in Function names.
        a: ``s`` rows of ``s`` floats, strictly lower triangular (explicit method).
        b: ``s`` weights.
        c: ``s`` nodes.
        order: classical order of accuracy.
    """

    name: str
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    order: int

    def __post_init__(self) -> None:
        a = tuple(tuple(float(v) for v in row) for row in self.a)
        b = tuple(float(v) for v in self.b)
        c = tuple(float(v) for v in self.c)
        s = len(b)
        if s == 0:
            raise ValueError(f"ButcherTableau {self.name!r}: b must have at least one weight")
        if len(c) != s or len(a) != s or any(len(row) != s for row in a):
            raise ValueError(
                f"ButcherTableau {self.name!r}: a must be {s}x{s} and c of length {s} "
                f"to match b (got a with {len(a)} rows, c of length {len(c)})"
            )
        if any(a[i][j] != 0.0 for i in range(s) for j in range(i, s)):
            raise ValueError(
                f"ButcherTableau {self.name!r}: a must be strictly lower triangular "
                "(only explicit methods are supported)"
            )
        if not all(math.isfinite(v) for v in (*b, *c, *(v for row in a for v in row))):
            raise ValueError(f"ButcherTableau {self.name!r}: coefficients must be finite")
        if not isinstance(self.order, int) or self.order < 1:
            raise ValueError(f"ButcherTableau {self.name!r}: order must be a positive int")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)

    @property
    def stages(self) -> int:
        """Number of stages ``s``."""
        return len(self.b)


EULER = ButcherTableau(name="euler", a=((0.0,),), b=(1.0,), c=(0.0,), order=1)
r"""Explicit ("Cauchy-") Euler, :math:`x_f = x + h\,f(x, u, p)`.

Source: henderson_1992_nasa_cr185676 Appendix A (the "Cauchy-Euler" alternative for small steps,
../shared/equations/henderson.md §8).
"""

RK4 = ButcherTableau(
    name="rk4",
    a=(
        (0.0, 0.0, 0.0, 0.0),
        (0.5, 0.0, 0.0, 0.0),
        (0.0, 0.5, 0.0, 0.0),
        (0.0, 0.0, 1.0, 0.0),
    ),
    b=(1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0),
    c=(0.0, 0.5, 0.5, 1.0),
    order=4,
)
"""Classical 4-stage Runge-Kutta (Kutta 1901). Not in report; kept as the familiar reference."""


def _gill_coefficients() -> dict[str, float]:
    """Gill's sqrt(2)-coefficients, each the double nearest to its exact value.

    Evaluated in 40-digit decimal arithmetic and rounded once, so no coefficient carries the
    rounding of ``math.sqrt(2)`` amplified by cancellation (``(sqrt2 - 1) / 2`` computed in
    doubles is 1.7 ulp off).
    """
    with localcontext() as ctx:
        ctx.prec = 40
        s2 = Decimal(2).sqrt()
        exact = {
            "a31": (s2 - 1) / 2,
            "a32": (2 - s2) / 2,
            "a42": -s2 / 2,
            "a43": (2 + s2) / 2,
            "b2": (2 - s2) / 6,
            "b3": (2 + s2) / 6,
        }
    return {key: float(value) for key, value in exact.items()}  # float(Decimal) rounds once


_GILL = _gill_coefficients()

RKG = ButcherTableau(
    name="rkg",
    a=(
        (0.0, 0.0, 0.0, 0.0),
        (0.5, 0.0, 0.0, 0.0),
        (_GILL["a31"], _GILL["a32"], 0.0, 0.0),
        (0.0, _GILL["a42"], _GILL["a43"], 0.0),
    ),
    b=(1.0 / 6.0, _GILL["b2"], _GILL["b3"], 1.0 / 6.0),
    c=(0.0, 0.5, 0.5, 1.0),
    order=4,
)
r"""Runge-Kutta-Gill, 4th order (Gill 1951), the report's recommended integrator.

.. math::

    \begin{aligned}
    k_1 &= h\,f(x) \\
    k_2 &= h\,f\big(x + \tfrac12 k_1\big) \\
    k_3 &= h\,f\big(x + (-\tfrac12 + \tfrac1{\sqrt2})k_1 + (1 - \tfrac1{\sqrt2})k_2\big) \\
    k_4 &= h\,f\big(x - \tfrac1{\sqrt2}k_2 + (1 + \tfrac1{\sqrt2})k_3\big) \\
    x_f &= x + \tfrac16\big[k_1 + (2-\sqrt2)k_2 + (2+\sqrt2)k_3 + k_4\big]
    \end{aligned}

Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951, as in
../shared/equations/henderson.md §8). Gill's register (round-off accumulator) form is not used: it
gives the same numbers in exact arithmetic.
"""

TABLEAUS: dict[str, ButcherTableau] = {"euler": EULER, "rk4": RK4, "rkg": RKG}
"""The fixed-step methods accepted by :func:`step_function`, by name."""


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------

_SIGNATURE = "f(x, u, p) -> xdot with x a dense (nx, 1) column and xdot of the same shape"


def check_dynamics(f: ca.Function, *, extra_outputs: bool = False) -> tuple[int, int, int]:
    """Validate the dynamics signature ``f(x, u, p) -> xdot``; return ``(nx, nu, np)``.

    ``x`` must be a dense non-empty column, ``u`` and ``p`` dense columns or empty, and the
    first output ``xdot`` of ``x``'s shape. With ``extra_outputs`` ``f`` may return more
    outputs after ``xdot`` (a transcription reads the first only); without, exactly one.

    Raises:
        InputError: (a ``ValueError``) naming ``f`` and what is wrong with it.
    """
    if not isinstance(f, ca.Function):
        raise InputError(f"f must be a casadi.Function {_SIGNATURE}; got {type(f).__name__}")
    if f.n_in() != 3 or (f.n_out() < 1 if extra_outputs else f.n_out() != 1):
        outputs = "return xdot first" if extra_outputs else "1 output (xdot)"
        raise InputError(
            f"f {f.name()!r} must have exactly 3 inputs (x, u, p) and {outputs}, "
            f"i.e. {_SIGNATURE}; it has {f.n_in()} inputs {f.name_in()} and "
            f"{f.n_out()} outputs {f.name_out()}. Wrap it, e.g. with a size-0 p, if needed."
        )
    nx = f.size1_in(0)
    if f.size2_in(0) != 1 or nx == 0 or not f.sparsity_in(0).is_dense():
        raise InputError(
            f"f {f.name()!r}: input 0 ({f.name_in(0)!r}) must be a dense non-empty column, "
            f"{_SIGNATURE}; it is {f.size_in(0)}"
        )
    if f.size_out(0) != (nx, 1):
        raise InputError(
            f"f {f.name()!r}: output {f.name_out(0)!r} has shape {f.size_out(0)}, expected "
            f"{(nx, 1)} to match x; {_SIGNATURE}"
        )
    for i in (1, 2):
        if f.numel_in(i) and (f.size2_in(i) != 1 or not f.sparsity_in(i).is_dense()):
            raise InputError(
                f"f {f.name()!r}: input {i} ({f.name_in(i)!r}) must be a dense column vector "
                f"(or empty); it is {f.size_in(i)}"
            )
    return nx, f.numel_in(1), f.numel_in(2)


def _tableau(method: str | ButcherTableau) -> ButcherTableau:
    if isinstance(method, ButcherTableau):
        return method
    try:
        return TABLEAUS[method]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown integration method {method!r}; allowed: {sorted(TABLEAUS)}"
        ) from None


def _c_identifier(name: str) -> str:
    """Map ``name`` to a valid C identifier (non-alphanumerics -> ``_``)."""
    ident = re.sub(r"[^0-9A-Za-z_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = "f_" + ident
    return ident


def _symbols(f: ca.Function, sym: type, names: tuple[str, str, str]) -> list:
    """Symbols of ``sym`` (SX or MX) with f's input shapes."""
    return [sym.sym(names[i], f.size1_in(i), 1) for i in range(3)]


# --------------------------------------------------------------------------------------------
# Fixed-step Runge-Kutta
# --------------------------------------------------------------------------------------------


class RKStage(NamedTuple):
    """One stage of an explicit Runge-Kutta step (see :func:`rk_stages`)."""

    c: float  #: stage time, a fraction of the step
    b: float  #: quadrature weight of the stage
    state: Any  #: stage state Y_i
    control: Any  #: control at the stage time, u(c_i)
    slope: Any  #: K_i = xdot(Y_i, u_i, c_i)


def rk_stages(xdot: Callable, x, control: Callable, h, tableau: ButcherTableau | str):
    r"""One explicit Runge-Kutta step with a control that may vary over it; the one RK engine.

    .. math::

        Y_i = x + h \sum_{j<i} a_{ij} K_j,\qquad
        K_i = \dot x\big(Y_i,\ u(c_i),\ c_i\big),\qquad
        x_f = x + h \sum_i b_i K_i

    Zero coefficients are skipped (Euler costs one evaluation of ``xdot``, RK4/RKG four), and
    the sums are accumulated in the order of ``j`` (``i``), so the same tableau gives the same
    expression wherever it is used. :func:`rk_step_expr` is the zero-order-hold case;
    :mod:`rvd.transcription.shooting` also reads the stage states and controls, the nodes of
    its running-cost quadrature.

    Args:
        xdot: ``(y, u, c) -> slope``: the dynamics at state ``y`` and control ``u`` at fraction
            ``c`` of the step (the stage time, for time-varying parameters).
        x: state at the start of the step (SX, MX, DM or array-like).
        control: ``c -> u``, the control at fraction ``c`` of the step.
        h: step length [s] (symbolic or numeric).
        tableau: a :class:`ButcherTableau` or a key of :data:`TABLEAUS`.

    Returns:
        ``(x_f, stages)``: the state after the step and the list of its :class:`RKStage`.

    Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951,
    as in ../shared/equations/henderson.md §8), written for a general tableau.
    """
    tab = _tableau(tableau)
    stages: list[RKStage] = []
    for i in range(tab.stages):
        terms = [a_ij * stages[j].slope for j, a_ij in enumerate(tab.a[i][:i]) if a_ij != 0.0]
        y = x + h * sum(terms[1:], terms[0]) if terms else x
        u = control(tab.c[i])
        stages.append(RKStage(tab.c[i], tab.b[i], y, u, xdot(y, u, tab.c[i])))
    weighted = [st.b * st.slope for st in stages if st.b != 0.0]
    return x + h * sum(weighted[1:], weighted[0]), stages


def rk_step_expr(f: ca.Function, x, u, p, h, tableau: ButcherTableau | str):
    r"""One explicit Runge-Kutta step of ``f`` as an expression (SX, MX or DM alike).

    .. math::

        k_i = f\Big(x + h \sum_{j<i} a_{ij} k_j,\; u,\; p\Big),\quad i = 1..s, \qquad
        x_f = x + h \sum_{i=1}^{s} b_i k_i

    ``u`` is held constant over the step (zero-order hold): :func:`rk_stages` with a constant
    control. Zero coefficients are skipped, so Euler costs one evaluation of ``f`` and RK4/RKG
    four.

    Args:
        f: dynamics ``f(x, u, p) -> xdot`` (see module docstring).
        x, u, p: state, control and parameters (SX, MX, DM or array-like).
        h: step length [s] (symbolic or numeric).
        tableau: a :class:`ButcherTableau` or a key of :data:`TABLEAUS`.

    Returns:
        The state after one step, same type family as the arguments.

    Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951,
    as in ../shared/equations/henderson.md §8), written for a general tableau.
    """
    check_dynamics(f)
    x_f, _ = rk_stages(lambda y, u_c, c: f(y, u_c, p), x, lambda c: u, h, tableau)
    return x_f


def step_function(
    f: ca.Function,
    method: str | ButcherTableau = "rk4",
    n_substeps: int = 1,
    name: str | None = None,
) -> ca.Function:
    r"""Freeze a fixed-step integrator step of ``f`` into a named ``casadi.Function``.

    The step of length ``h`` is made of ``n_substeps`` equal sub-steps of the chosen method:

    .. math::

        x_{j+1} = \Phi_{\text{method}}\big(x_j, u, p, h / n\big),\quad j = 0..n-1, \qquad
        x_f = x_n

    with :math:`\Phi` the tableau step of :func:`rk_step_expr` and ``u`` held constant
    (zero-order hold).

    Args:
        f: dynamics ``f(x, u, p) -> xdot``, exactly 3 inputs and 1 output of shape ``(nx, 1)``.
        method: ``"rkg"`` (Runge-Kutta-Gill), ``"rk4"`` or ``"euler"`` (keys of
            :data:`TABLEAUS`), or any explicit :class:`ButcherTableau` (its ``name`` is used).
        n_substeps: number of equal sub-steps per call (positive int).
        name: base of the Function name; defaults to ``f.name()``.

    Returns:
        ``casadi.Function`` named ``f"{name or f.name()}_{method}_step"`` (made a C identifier),
        inputs ``["x0", "u", "p", "h"]`` (``h`` in s), output ``["xf"]``. Built in SX by calling
        ``f`` on SX symbols; if ``f`` cannot be called on SX, built in MX.

    Raises:
        ValueError: unknown ``method``, bad ``n_substeps`` or a wrong signature of ``f``.

    Source: henderson_1992_nasa_cr185676 Appendix A (Runge-Kutta-Gill; coefficients: Gill 1951,
    as in ../shared/equations/henderson.md §8).
    """
    tab = _tableau(method)
    check_dynamics(f)
    if isinstance(n_substeps, bool) or not isinstance(n_substeps, int | np.integer):
        raise ValueError(f"n_substeps must be a positive int; got {n_substeps!r}")
    if n_substeps < 1:
        raise ValueError(f"n_substeps must be a positive int; got {n_substeps}")
    fname = _c_identifier(f"{name or f.name()}_{tab.name}_step")
    error: Exception | None = None
    for sym in (ca.SX, ca.MX):
        x0, u, p = _symbols(f, sym, ("x0", "u", "p"))
        h = sym.sym("h")
        try:
            h_sub = h / int(n_substeps)
            x = x0
            for _ in range(int(n_substeps)):
                x = rk_step_expr(f, x, u, p, h_sub, tab)
        except (RuntimeError, NotImplementedError, TypeError) as err:  # f rejects SX
            error = err
            continue
        return ca.Function(fname, [x0, u, p, h], [x], ["x0", "u", "p", "h"], ["xf"])
    raise RuntimeError(f"step_function: cannot evaluate {f.name()!r} on SX or MX: {error}")


# --------------------------------------------------------------------------------------------
# CVODES truth propagation
# --------------------------------------------------------------------------------------------

# Adams-Moulton (non-stiff) rather than the CVODES default BDF: on a circular LEO orbit at
# rtol = atol = 1e-12 it takes ~185 steps instead of ~730 and ends ~15x closer to the closed
# form (1.7e-10 vs 2.6e-9 relative position error after one orbit); orbital and relative-motion
# problems are smooth and non-stiff.
CVODES_METHOD = "adams"
_TRUTH_CACHE: OrderedDict[tuple, tuple[ca.Function, ca.Function]] = OrderedDict()
_TRUTH_CACHE_SIZE = 32


def _check_tolerances(rtol: float, atol: float, max_num_steps: int) -> None:
    for label, tol in (("rtol", rtol), ("atol", atol)):
        if not (isinstance(tol, int | float | np.floating) and math.isfinite(tol) and tol > 0):
            raise ValueError(f"{label} must be a positive finite number; got {tol!r}")
    if isinstance(max_num_steps, bool) or not isinstance(max_num_steps, int | np.integer):
        raise ValueError(f"max_num_steps must be a positive int; got {max_num_steps!r}")
    if max_num_steps < 1:
        raise ValueError(f"max_num_steps must be a positive int; got {max_num_steps}")


def time_scaled_cvodes(f: ca.Function, tout, rtol: float, atol: float, max_num_steps: int,
                       name: str, caller: str = "time_scaled_cvodes"):
    r"""CVODES (Adams) on :math:`dx/d\tau = h\,f(x, u, p)`, :math:`\tau \in [0, 1]`, with
    the parameter vector ``[u; p; h]`` and output at ``tout`` (fractions of the step): the
    one recipe of the truth propagations (:func:`truth_step_function`,
    :func:`rvd.approach.dense.fly_dense`). ``f`` is called with SX, or MX if it refuses SX."""
    nx, nu, n_p = check_dynamics(f)
    opts = {
        "reltol": float(rtol),
        "abstol": float(atol),
        "max_num_steps": int(max_num_steps),
        "linear_multistep_method": CVODES_METHOD,
    }
    error: Exception | None = None
    for sym in (ca.SX, ca.MX):
        x = sym.sym("x", nx)
        theta = sym.sym("u_p_h", nu + n_p + 1)  # one symbolic parameter vector: [u; p; h]
        try:
            xdot = f(x, theta[:nu], theta[nu : nu + n_p])
        except (RuntimeError, NotImplementedError, TypeError) as err:  # f rejects SX
            error = err
            continue
        dae = {"x": x, "p": theta, "ode": theta[nu + n_p] * xdot}
        return ca.integrator(name, "cvodes", dae, 0.0, tout, opts)
    raise RuntimeError(f"{caller}: cannot evaluate {f.name()!r}: {error}")


def truth_step_function(
    f: ca.Function, rtol: float = 1e-12, atol: float = 1e-12, max_num_steps: int = 100_000
) -> ca.Function:
    r"""Variable-step CVODES integration of ``f`` over one interval, as a ``casadi.Function``.

    The interval :math:`[0, h]` is mapped to the unit interval, :math:`t = h\tau`, so one
    integrator serves every step length:

    .. math::

        \frac{dx}{d\tau} = h\, f(x, u, p),\quad \tau \in [0, 1],\qquad
        x(0) = x_0,\quad x_f = x(1)

    (``u`` constant over the interval: zero-order hold). CVODES runs its Adams-Moulton method
    (variable order, up to 12) with Newton iteration, ``reltol = rtol`` and ``abstol = atol``
    on ``x``; time scaling leaves the state, so the tolerances mean what they do unscaled.

    Args:
        f: dynamics ``f(x, u, p) -> xdot``.
        rtol, atol: CVODES relative and absolute tolerances.
        max_num_steps: CVODES step limit per interval.

    Returns:
        ``casadi.Function`` named ``f"{f.name()}_cvodes_step"`` with inputs
        ``["x0", "u", "p", "h"]`` and output ``["xf"]``; it can be ``map``-ped over intervals.
        Calls raise ``RuntimeError`` (CasADi's, carrying CVODES' message) when CVODES fails.
        Results are cached per (f, tolerances, max_num_steps).

    Source: Not in report (the reference solution against which henderson_1992_nasa_cr185676
    Appendix A integrators are checked); SUNDIALS CVODES via ``casadi.integrator``.
    """
    nx, nu, n_p = check_dynamics(f)
    _check_tolerances(rtol, atol, max_num_steps)
    key = (f.name(), id(f), float(rtol), float(atol), int(max_num_steps))
    hit = _TRUTH_CACHE.get(key)
    if hit is not None and hit[0] is f:
        _TRUTH_CACHE.move_to_end(key)
        return hit[1]

    base = _c_identifier(f.name())
    integ = time_scaled_cvodes(f, 1.0, rtol, atol, max_num_steps, f"{base}_cvodes",
                               "truth_step_function")

    x0, u, p = _symbols(f, ca.MX, ("x0", "u", "p"))
    h = ca.MX.sym("h")
    xf = integ(x0=x0, p=ca.vertcat(u, p, h))["xf"]
    fun = ca.Function(f"{base}_cvodes_step", [x0, u, p, h], [xf], ["x0", "u", "p", "h"], ["xf"])

    _TRUTH_CACHE[key] = (f, fun)
    while len(_TRUTH_CACHE) > _TRUTH_CACHE_SIZE:
        _TRUTH_CACHE.popitem(last=False)
    return fun


def propagate(
    f: ca.Function,
    x0,
    t_grid,
    u=None,
    p=None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    max_num_steps: int = 100_000,
) -> np.ndarray:
    r"""High-accuracy truth propagation of ``f`` with CVODES, reported on ``t_grid``.

    .. math::

        \dot x = f(x, u_k, p),\quad t \in [t_k, t_{k+1}),\qquad x(t_0) = x_0

    Each interval is one call of :func:`truth_step_function` (CVODES restarted at every
    ``t_k``, which is where a zero-order-hold control may jump).

    Args:
        f: dynamics ``f(x, u, p) -> xdot``.
        x0: initial state, length ``nx``.
        t_grid: strictly increasing times [s], length ``N + 1 >= 1``.
        u: zero-order-hold control: array ``(N, nu)`` with row ``k`` applied on
            ``[t_k, t_{k+1})``, or one ``(nu,)`` vector held throughout; ``None`` means zeros.
        p: constant parameters, length ``np`` (may be omitted when ``np == 0``).
        rtol, atol: CVODES relative and absolute tolerances.
        max_num_steps: CVODES step limit per interval.

    Returns:
        ``numpy`` array ``(N + 1, nx)``; row ``k`` is the state at ``t_grid[k]``.

    Raises:
        ValueError: bad ``f`` signature or a bad ``x0``, ``t_grid``, ``u``, ``p`` or tolerance
            (the message names the argument).
        RuntimeError: CVODES failed (the message gives the interval and CVODES' own text).

    Source: Not in report (the reference solution against which henderson_1992_nasa_cr185676
    Appendix A integrators are checked); SUNDIALS CVODES via ``casadi.integrator``.
    """
    nx, nu, n_p = check_dynamics(f)
    _check_tolerances(rtol, atol, max_num_steps)
    x_init = vector(x0, nx, "x0", broadcast=False)

    t = np.asarray(t_grid, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t_grid must be a non-empty 1-D array; got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError("t_grid must be finite")
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0))
        raise ValueError(
            f"t_grid must be strictly increasing; t_grid[{k}] = {t[k]!r} >= "
            f"t_grid[{k + 1}] = {t[k + 1]!r}"
        )
    n_int = dt.size

    if u is None:
        u_rows = np.zeros((n_int, nu))
    else:
        u_arr = np.asarray(u, dtype=float)
        if u_arr.ndim <= 1 and u_arr.size == nu:
            u_rows = np.tile(u_arr.reshape(1, nu), (n_int, 1))
        elif u_arr.shape == (n_int, nu):
            u_rows = u_arr
        else:
            raise ValueError(
                f"u must have shape ({n_int}, {nu}) (one row per interval of t_grid) or "
                f"({nu},); got shape {u_arr.shape}"
            )
        if not np.all(np.isfinite(u_rows)):
            raise ValueError("u must be finite")

    if p is None:
        if n_p:
            raise ValueError(f"p is required: f {f.name()!r} takes {n_p} parameters")
        p_vec = np.zeros(0)
    else:
        p_vec = vector(p, n_p, "p", broadcast=False)

    step = truth_step_function(f, rtol=rtol, atol=atol, max_num_steps=max_num_steps)
    out = np.empty((n_int + 1, nx))
    out[0] = x_init
    x = ca.DM(x_init)
    p_dm = ca.DM(p_vec)
    for k in range(n_int):
        try:
            x = step(x, ca.DM(u_rows[k]), p_dm, dt[k])
        except RuntimeError as err:
            raise RuntimeError(
                f"propagate: CVODES failed on interval {k} [{t[k]!r}, {t[k + 1]!r}] s of "
                f"{f.name()!r} (rtol={rtol}, atol={atol}, max_num_steps={max_num_steps}): {err}"
            ) from err
        out[k + 1] = np.asarray(x).reshape(nx)
        if not np.all(np.isfinite(out[k + 1])):
            raise RuntimeError(
                f"propagate: non-finite state at t = {t[k + 1]!r} s on interval {k} of "
                f"{f.name()!r}: {out[k + 1]}"
            )
    return out
