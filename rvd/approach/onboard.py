r"""Onboard guidance solver: a shrinking-horizon MPC of a CW approach problem as one
``casadi.Function`` with a fixed amount of work (generated C friendly, no solver plugin).

**The problem solved at every call.** Given the current relative state ``x0`` (LVLH, m and
m/s), the time to go :math:`t_{go}` and the final state :math:`x_f`, the horizon is cut into
``N`` intervals: interval 0 lasts the sample period :math:`h_0 = \min(T_s, t_{go})` (the
control applied now, held until the next call), intervals :math:`1..N-1` share the rest,
:math:`h = \max(t_{go} - T_s, 0)/(N-1)` (a *stretched* grid: fine where the control acts now,
coarse further out; intervals of zero length carry no control). With the scaled per-axis
control :math:`v_k = u_k/a_{max}`, :math:`|v_{k,i}| \le 1`, and the exact zero-order hold of
the CW equations (Henderson (2.20)) over each interval,

.. math::
    \min_{|v|\le 1}\ \sum_{k=0}^{N-1} h_k\Big(\|v_k\|_1 + \tfrac{\beta}{2}\|v_k\|_2^2\Big)
    + \frac{1}{2\varepsilon}\big\|S\,(x_N - x_f)\big\|_2^2,\qquad
    x_N = \Phi_N x_0 + E\,v,

with :math:`S = \operatorname{diag}(s_r, s_r, s_r, s_v, s_v, s_v)` (1, and 1000 s by
default: 1 m of position miss weighs as 1 mm/s of velocity miss). The :math:`L_1` term is the
delta-v per-axis thrusters fly (the problem's ``fuel-l1`` objective); the small quadratic
term (:math:`\beta`) makes the control a unique, Lipschitz function of the terminal
multiplier; the terminal condition is *soft* (:math:`\varepsilon`) so that every state has a
solution, also one from which :math:`x_f` cannot be reached.

**The solver: dual semismooth Newton on 6 multipliers.** With :math:`C = S E` (6 x 3N),
:math:`b = S(x_f - \Phi_N x_0)` and :math:`g = C^\top\lambda / h` (per control component),
the minimization over :math:`v` separates into one closed form per component, a soft
threshold and a clip,

.. math::
    v_i(\lambda) = -\operatorname{sign}(g_i)\,\min\big(\max(|g_i| - 1, 0)/\beta,\ 1\big),

and the dual function :math:`d(\lambda) = \sum_i h_i(|v_i| + \tfrac\beta2 v_i^2 + g_i v_i)
- \lambda^\top b - \tfrac\varepsilon2\|\lambda\|^2` is concave and piecewise quadratic with
gradient :math:`\nabla d = C v(\lambda) - b - \varepsilon\lambda` (the KKT residual: zero at the
optimum, where :math:`S(x_N - x_f) = \varepsilon\lambda`). Each iteration takes the
semismooth Newton step :math:`p = (C\,W C^\top + \varepsilon I)^{-1}\nabla d`,
:math:`W = \operatorname{diag}((\phi_i + \delta)/(\beta h_i))` (:math:`\phi_i = 1` where
:math:`v_i` is strictly between its dead zone and its bound; :math:`\delta = 0` by default),
by a 6 x 6 Cholesky factorization, then a line search on :math:`\varphi(t) = d(\lambda + t p)`
by the sign of :math:`\varphi'` (:func:`_line_search`: the full range :math:`t \in [10^{-12},
4]` by bisection at geometric means, then a secant step). The start is the better (larger
:math:`d`) of the warm start and the best multiple :math:`s\lambda_E` of the minimum-energy
multiplier :math:`\lambda_E` (the solution without the :math:`L_1` term and the bounds; the
multiple by the same line search along the ray). The iterations are one Function looped by
``mapaccum`` (a C ``for`` loop, not unrolled): the same work on every call. Inside it the line
search calls one SX Function of :math:`\varphi'(t)` (the 60 closed forms) instead of
inlining ``trials + 1`` copies of it: the generated C is a third smaller (270 against 413 kB
of machine code at -O2) and a third faster (30 against 43 us per call, measured at export),
its hot loop running from the instruction cache; the numbers are the same to the last bit.

Why not the prototype's settings (:math:`\delta = 10^{-3}`, 4 halving trials with Armijo,
:math:`\lambda_E` as the start, 10 iterations): where few components are free the dual is flat
(curvature :math:`\varepsilon` only) and the step it needs is :math:`10^{-3}` to
:math:`10^{-12}` of the Newton step, which halving cannot reach, and the curvature floor
:math:`\delta` shortens exactly the steps that must be long; :math:`\lambda_E` is about 20 times
too small (every :math:`|g_i| < 1`, all controls zero). From a cold start at the initial state
of ``ocp/vbar_approach.toml`` those settings end with a KKT residual of 4e4 (status 1, a wrong
first control, 0.005 m/s^2 on x where the optimum has none). These converge (status 0,
within 12 iterations) there in 3; warm started, at every call of the nominal closed loop;
cold started, at 300 states near the nominal approach in development and the 100 of
tests/test_onboard.py, and at 97 of the 100 states of the nominal closed loop (the other
three end at a residual of about 1 m, their first control within 3e-3 a_max of the optimum).

Where the final state cannot be reached within :math:`t_{go}` with the thrust available (the
terminal penalty then dominates, almost every control saturates, the dual is nearly
polyhedral) 12 iterations are often not enough: status 1 says so and the control is that of
the last iterate.

Source: not in the seeds. CW: henderson_1992_nasa_cr185676 Eq. (2.20); its closed-form
transition: Clohessy & Wiltshire (1960), Vallado (2013) Eq. (6-66), mapped into Henderson's
LVLH. The dual (semismooth) Newton method for elastic-net problems: e.g. Li, Sun & Toh, *A
highly efficient semismooth Newton augmented Lagrangian method for solving Lasso problems*,
SIAM J. Optim. 28(1), 2018; the shrinking-horizon MPC: e.g. Weiss, Baldwin, Erwin &
Kolmanovsky, *Model predictive control for spacecraft rendezvous and docking*, IEEE TCST
23(4), 2015.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from rvd.approach.problem import Problem
from rvd.dynamics.relative_motion import cw_zoh, cw_zoh_function
from rvd.errors import InputError

__all__ = ["GUIDANCE_INPUTS", "GUIDANCE_OUTPUTS", "STATUS_WORDS", "ClosedLoopResult",
           "OnboardSpec", "ReferenceSolution", "closed_loop", "cw_zoh", "cw_zoh_function",
           "guidance_function", "guidance_info", "guidance_name", "onboard_spec",
           "planned_trajectory", "reference_solution"]

#: ``status`` output -> word (``rvd guidance`` prints ``status: <code> <word>``).
STATUS_WORDS = ("converged", "max_iter", "bad_time")

_STATE_UNIT = "m (0:3), m/s (3:6)"
#: The Function's inputs: (name, (rows, cols), unit, description). Pinned.
GUIDANCE_INPUTS = (
    ("x0", (6, 1), _STATE_UNIT,
     "current chaser state relative to the target, LVLH (x along V-bar, y = -orbit normal, "
     "z toward the Earth centre)"),
    ("t_go", (1, 1), "s", "time to go to the final time"),
    ("x_f", (6, 1), _STATE_UNIT, "final (hold-point) relative state, LVLH"),
    ("lam_ws", (6, 1), "s/m",
     "warm-start terminal multiplier: the previous call's lam, zeros for a cold start"),
)
#: The Function's outputs (``N`` = the horizon's intervals). Pinned.
GUIDANCE_OUTPUTS = (
    ("u0", (3, 1), "m/s^2", "the control to apply now, held over the sample period, LVLH"),
    ("U", (3, None), "m/s^2", "the planned controls, one column per interval, LVLH"),
    ("lam", (6, 1), "s/m",
     "the final terminal multiplier (of S (x_N - x_f) [m]): feed back as lam_ws at the next "
     "call"),
    ("status", (1, 1), "1", "0 converged (KKT residual <= kkt_tol), 1 iteration cap reached "
     "without convergence (also: x0 or x_f not finite, then u0 = U = 0, lam = 0), 2 t_go <= 0 "
     "or not finite (u0 = U = 0, lam = 0)"),
    ("miss", (6, 1), _STATE_UNIT, "planned terminal miss x_N - x_f (status 2: x0 - x_f)"),
)


# --------------------------------------------------------------------------------------------
# The specification
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OnboardSpec:
    """Everything the onboard solver of one problem is generated from (SI units).

    ``a_max`` [m/s^2]: the per-axis thrust acceleration limit; ``n`` [rad/s]: the target
    orbit's mean motion; ``duration`` [s]: the problem's fixed final time; ``x0``, ``x_f``:
    its initial and final relative states (LVLH, m and m/s); ``sample_period`` :math:`T_s`
    [s]; ``intervals`` ``N`` of the horizon; ``beta`` [1], ``eps`` [m^2/s] and
    ``terminal_weights`` (the diagonal of ``S``: 1 for the position rows, seconds for the
    velocity rows) of the objective (whose unit is s: :math:`h\\|v\\|_1` with :math:`v` in
    units of ``a_max``); ``iterations`` Newton iterations, each with a line search of
    ``line_search_trials`` bisections over ``step_range`` (the start's along the energy
    multiplier over ``start_range``), curvature floor ``delta``; ``kkt_tol`` [m, S-scaled]:
    status 0 when :math:`\\|C v - b - \\varepsilon\\lambda\\|_\\infty` is at most this (1 um
    of position, 1 nm/s of velocity by default); ``float_kkt_rel`` [1]: the single-precision
    build's tolerance is ``kkt_tol + float_kkt_rel * || |C| |v| + |b| ||_inf`` instead (its
    residual cannot fall below the rounding of ``C v - b``, which that size of its terms
    bounds: :func:`guidance_function` with ``precision="float"``); ``min_interval`` [s]: the
    interval weights :math:`h` are floored at it where they divide.
    ``position_tolerance_m`` / ``velocity_tolerance_m_s``: the problem's verification
    tolerances (what :func:`closed_loop` judges its miss by). ``problem``: the problem the spec
    came from (its target orbit gives :func:`closed_loop` the truth model), or None.
    """

    name: str
    a_max: float
    n: float
    duration: float
    x0: tuple[float, ...]
    x_f: tuple[float, ...]
    sample_period: float
    intervals: int = 20
    beta: float = 1.0
    eps: float = 1e-4
    terminal_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1000.0, 1000.0, 1000.0)
    iterations: int = 12
    line_search_trials: int = 8
    step_range: tuple[float, float] = (1e-12, 4.0)
    start_range: tuple[float, float] = (1e-2, 1e4)
    delta: float = 0.0
    kkt_tol: float = 1e-6
    float_kkt_rel: float = 1e-4
    min_interval: float = 1e-9
    position_tolerance_m: float = math.inf
    velocity_tolerance_m_s: float = math.inf
    source: str = "<spec>"
    problem: Problem | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        def positive(name, low=0.0):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > low):
                raise InputError(f"onboard spec: {name} must be a finite number > {low:g}, "
                                 f"got {value!r}")

        for name in ("a_max", "n", "duration", "sample_period", "beta", "eps", "kkt_tol",
                     "float_kkt_rel", "min_interval"):
            positive(name)
        for name in ("position_tolerance_m", "velocity_tolerance_m_s"):
            if not getattr(self, name) > 0:
                raise InputError(f"onboard spec: {name} must be > 0")
        for name in ("step_range", "start_range"):
            low, high = (float(v) for v in getattr(self, name))
            if not (0 < low < high < math.inf):
                raise InputError(f"onboard spec: {name} must be (low, high) with "
                                 f"0 < low < high < inf, got {getattr(self, name)!r}")
            object.__setattr__(self, name, (low, high))
        if not (math.isfinite(self.delta) and self.delta >= 0):
            raise InputError("onboard spec: delta must be finite and >= 0")
        for name, low in (("intervals", 2), ("iterations", 1), ("line_search_trials", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InputError(f"onboard spec: {name} must be an integer >= {low}, "
                                 f"got {value!r}")
        for name in ("x0", "x_f", "terminal_weights"):
            value = tuple(float(v) for v in getattr(self, name))
            if len(value) != 6 or not all(math.isfinite(v) for v in value):
                raise InputError(f"onboard spec: {name} must be 6 finite numbers")
            object.__setattr__(self, name, value)
        if min(self.terminal_weights) <= 0:
            raise InputError("onboard spec: terminal_weights must be positive")

    @property
    def N(self) -> int:  # noqa: N802 - the MPC literature's name
        """Horizon intervals."""
        return self.intervals

    @property
    def T_s(self) -> float:  # noqa: N802
        """Sample period [s]."""
        return self.sample_period

    @property
    def steps(self) -> int:
        """Calls of a closed loop over the whole problem (the last may be shorter)."""
        return max(1, math.ceil(self.duration / self.sample_period - 1e-9))

    def grid(self, t_go: float) -> np.ndarray:
        """The interval lengths ``h`` (N,) [s] at time to go ``t_go`` (> 0)."""
        h0 = min(self.sample_period, t_go)
        h = max(t_go - self.sample_period, 0.0) / (self.intervals - 1)
        return np.r_[h0, np.full(self.intervals - 1, h)]


#: What the onboard solver represents, for the refusal message.
_SCOPE = "the onboard guidance solver handles CW problems with thrust bounds only"


def onboard_spec(problem: Problem, **changes: Any) -> OnboardSpec:
    """The :class:`OnboardSpec` of ``problem`` (an ``ocp/*.toml`` problem), with ``changes``
    to its fields (e.g. ``intervals=30``, ``beta=0.5``).

    Accepted: CW dynamics, the ``fuel-l1`` objective with per-axis thrust bounds, a fixed
    final time, no path constraints and no waypoints. Anything else is refused with one
    :class:`InputError` line naming what cannot be generated (``rvd codegen FILE.toml`` and
    ``rvd guidance FILE.toml`` exit 2 on it). ``T_s`` defaults to the problem's
    ``duration / intervals``; ``a_max`` is its ``thrust.max_accel_m_s2``; ``n`` the mean
    motion of its target orbit (as :func:`rvd.approach.ocp.build_model` computes it).
    """
    from rvd.approach.ocp import build_model

    where = problem.source
    refusals = []
    if problem.model != "cw":
        refusals.append(f"[dynamics] model = {problem.model!r}")
    kinds = sorted(problem.objective_weights)
    if kinds != ["fuel-l1"]:
        refusals.append("[objective] " + (f"kind = {kinds[0]!r}" if len(kinds) == 1 else
                                          f"weights {', '.join(kinds)}"))
    if problem.thrust_limit != "per-axis":
        refusals.append(f"[thrust] limit = {problem.thrust_limit!r}")
    if problem.horizon.free:
        refusals.append("free final time (no [horizon] duration_s)")
    if problem.constraints:
        refusals.append("[[constraint]] " + ", ".join(c.kind for c in problem.constraints))
    if problem.waypoints:
        refusals.append(f"[[waypoint]] ({len(problem.waypoints)})")
    if refusals:
        raise InputError(f"{where}: {'; '.join(refusals)}: {_SCOPE}")
    model = build_model(problem)
    duration = float(problem.horizon.duration_s)
    values = dict(
        name=problem.name, a_max=float(problem.max_accel_m_s2), n=float(model.mean_motion),
        duration=duration,
        x0=(*problem.initial_position_m, *problem.initial_velocity_m_s),
        x_f=(*problem.final_position_m, *problem.final_velocity_m_s),
        sample_period=duration / problem.horizon.intervals,
        position_tolerance_m=problem.position_tolerance_m,
        velocity_tolerance_m_s=problem.velocity_tolerance_m_s,
        source=where, problem=problem)
    unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(OnboardSpec)})
    if unknown:
        raise InputError(f"onboard spec: unknown field(s) {', '.join(unknown)}")
    values.update(changes)
    return OnboardSpec(**values)


def guidance_name(name: str) -> str:
    """``rvd_guidance_<name>`` with every run of characters of ``name`` that may not stand in
    a C identifier (anything but ASCII letters and digits; ``_`` too, since CasADi refuses a
    Function name with two ``_`` in a row) replaced by one ``_``, none at either end."""
    stem = re.sub(r"[^0-9A-Za-z]+", "_", name).strip("_")
    return f"rvd_guidance_{stem}" if stem else "rvd_guidance"


def _spec_of(problem_or_spec) -> OnboardSpec:
    if isinstance(problem_or_spec, OnboardSpec):
        return problem_or_spec
    if isinstance(problem_or_spec, Problem):
        return onboard_spec(problem_or_spec)
    raise InputError(f"expected an OnboardSpec or a Problem, got "
                     f"{type(problem_or_spec).__name__}")


# --------------------------------------------------------------------------------------------
# The guidance Function
# --------------------------------------------------------------------------------------------


def _triangular_solves(R, r):
    """``(R^T R)^{-1} r`` for an upper triangular SX ``R`` (a list of rows), by the two
    triangular solves (forward with ``R^T``, back with ``R``)."""
    n = len(R)
    y = [None] * n
    for i in range(n):
        y[i] = (r[i] - sum((R[k][i] * y[k] for k in range(i)), ca.SX(0))) / R[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((R[i][k] * x[k] for k in range(i + 1, n)), ca.SX(0))) / R[i][i]
    return x


def _householder_r(A):
    """The upper triangular factor ``R`` (a list of rows) of the QR factorization of the
    SX matrix ``A`` (m x n, m >= n), by unrolled Householder reflections (``Q`` not formed)."""
    m, n = A.shape
    cols = [[A[i, j] for i in range(m)] for j in range(n)]
    R = [[ca.SX(0)] * n for _ in range(n)]
    for j in range(n):
        a = cols[j][j:]
        norm = ca.sqrt(sum((e * e for e in a), ca.SX(0)))
        alpha = ca.if_else(a[0] >= 0, -norm, norm)  # the sign that avoids cancellation
        v = [a[0] - alpha, *a[1:]]
        vv = sum((e * e for e in v), ca.SX(0))  # = 2 norm (norm + |a0|) > 0: norm >= sqrt(eps)
        R[j][j] = alpha
        for k in range(j + 1, n):
            c = cols[k][j:]
            f = 2 * sum((vi * ci for vi, ci in zip(v, c, strict=True)), ca.SX(0)) / vv
            c = [ci - f * vi for vi, ci in zip(v, c, strict=True)]
            R[j][k] = c[0]
            cols[k][j:] = c
    return R


def _regularized_solve(C, w, eps, r, blocks):
    r""":math:`(C\,\mathrm{diag}(w)\,C^\top + \varepsilon I)^{-1} r` without forming the
    matrix: the QR factorization of :math:`[\mathrm{diag}(\sqrt{w})\,C^\top;\ \sqrt
    {\varepsilon} I]` gives its Cholesky factor :math:`R` (:math:`R^\top R` is the matrix),
    then two triangular solves. The normal matrix itself cannot be formed in single precision:
    its entries reach 1e6 where :math:`\varepsilon` = 1e-4, below float resolution, so the float
    build's Cholesky met non-positive pivots; the stacked matrix keeps :math:`\sqrt
    {\varepsilon}` against column norms of 1e3 (the square root of the condition number).
    ``blocks``: ``[(rows of C, columns of C)]`` that decouple (in-plane and cross-track), each
    factored on its own."""
    x = [None] * C.shape[0]
    sw = ca.sqrt(w)
    for rows, cols in blocks:
        Ct = C[rows, cols].T * ca.repmat(sw[cols], 1, len(rows))
        A = ca.vertcat(Ct, math.sqrt(eps) * ca.SX.eye(len(rows)))
        for i, xi in zip(rows, _triangular_solves(_householder_r(A), [r[i] for i in rows]),
                         strict=True):
            x[i] = xi
    return ca.vertcat(*x)


def _blocks(sparsity: ca.Sparsity) -> list[tuple[list[int], list[int]]]:
    """The decoupled ``(rows, columns)`` blocks of a matrix sparsity (connected components of
    its row-column graph): for CW, the in-plane (x, z) and cross-track (y) motions."""
    m, n = sparsity.shape
    parent = list(range(m + n))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in zip(*sparsity.get_triplet(), strict=True):
        parent[root(i)] = root(m + j)
    groups: dict[int, tuple[list[int], list[int]]] = {}
    for k in range(m + n):
        rows, cols = groups.setdefault(root(k), ([], []))
        (rows if k < m else cols).append(k if k < m else k - m)
    return [(rows, cols) for rows, cols in groups.values() if rows]


class _Dual:
    """The per-component closed forms and the dual function (SX), for one spec."""

    def __init__(self, spec: OnboardSpec):
        self.beta, self.eps, self.h_min = spec.beta, spec.eps, spec.min_interval

    def controls(self, g):
        """The minimizer over :math:`|v| \\le 1` of :math:`|v| + \\beta v^2/2 + g v`, in
        comparisons and products only (``fmin``/``fmax`` are library calls in C on x86-64,
        and this runs 60 times per line-search trial); exactly +0 in the dead zone."""
        s = (g > 1) * (g - 1) + (g < -1) * (g + 1)  # soft threshold of g at 1
        return (s < -self.beta) - (s > self.beta) - (ca.fabs(s) <= self.beta) * (s / self.beta)

    def free(self, g):
        """1 where the control is strictly between its dead zone and its bound."""
        a = ca.fabs(g)
        return (a > 1) * (a < 1 + self.beta)

    def value(self, lam, g, v, hw, b):
        return (ca.dot(hw, ca.fabs(v) + self.beta / 2 * v**2 + g * v) - ca.dot(lam, b)
                - self.eps / 2 * ca.dot(lam, lam))


def _line_search(dphi, slope, t_min: float, t_max: float, trials: int):
    r"""A step :math:`t \in [0, t_{max}]` near the maximizer of a concave
    :math:`\varphi(t)` from the sign of :math:`\varphi'` (monotone; :math:`\varphi'(0) =`
    ``slope`` > 0): :math:`t_{max}` if :math:`\varphi'(t_{max}) \ge 0`, else ``trials``
    bisections of :math:`[t_{min}, t_{max}]` at geometric means (so that steps over many
    decades are found: the Newton step is too long by up to :math:`1/\varepsilon` where the
    dual is flat), then the secant root of :math:`\varphi'` in the last bracket (exact where
    :math:`\varphi'` is linear there). Fixed work: ``trials + 1`` evaluations of ``dphi``,
    no evaluation of :math:`\varphi` itself (whose differences round off near the optimum).
    SX or MX alike (``slope``'s type): with MX, ``dphi`` calls a Function (its body once in
    generated C)."""
    sym = ca.MX if isinstance(slope, ca.MX) else ca.SX
    f_max = dphi(t_max)
    lo, f_lo = sym(0), slope  # the largest step known to ascend (phi' >= 0)
    hi, f_hi = sym(t_max), f_max  # the smallest step known to descend (phi' < 0)
    a, b = sym(t_min), sym(t_max)
    for _ in range(trials):
        m = ca.sqrt(a * b)
        f_m = dphi(m)
        up = f_m >= 0
        a, b = ca.if_else(up, m, a), ca.if_else(up, b, m)
        lo, f_lo = ca.if_else(up, m, lo), ca.if_else(up, f_m, f_lo)
        hi, f_hi = ca.if_else(up, hi, m), ca.if_else(up, f_hi, f_m)
    den = f_lo - f_hi
    usable = den > 0  # always, unless slope <= 0 (a step at rounding level, near the optimum)
    t = lo + ca.if_else(usable, f_lo * (hi - lo) / ca.if_else(usable, den, 1), 0)
    return ca.if_else(f_max >= 0, t_max, ca.if_else(t > 0, t, 0))  # a nan step: none


def _pieces(spec: OnboardSpec, name: str, precision: str = "double"):
    """The Functions of the solver: grid data, start, one Newton iteration, result (SX; the
    start and the iteration MX graphs of SX pieces around their line searches; ``precision``:
    the arithmetic the status tolerance is set for)."""
    N, n = spec.intervals, spec.n
    nv = 3 * N
    S = ca.DM(spec.terminal_weights)
    dual = _Dual(spec)

    # --- problem data on the stretched grid -------------------------------------------------
    x0 = ca.SX.sym("x0", 6)
    t_go = ca.SX.sym("t_go")
    x_f = ca.SX.sym("x_f", 6)
    good = ca.logic_and(t_go > 0, t_go < ca.inf)  # False for nan and +-inf too
    t_safe = ca.if_else(good, t_go, spec.sample_period)
    h0 = ca.fmin(t_safe, spec.sample_period)
    h = ca.fmax(t_safe - spec.sample_period, 0) / (N - 1)
    phi0, gamma0 = cw_zoh(h0, n)
    phi, gamma = cw_zoh(h, n)
    cols = [None] * N
    power = ca.SX.eye(6)  # Phi(h)^(N-1-j) for column block j
    for j in range(N - 1, 0, -1):
        cols[j] = power @ gamma
        power = power @ phi
    cols[0] = power @ gamma0
    E = ca.horzcat(*cols) * spec.a_max
    C = ca.diag(S) @ E
    b = S * (x_f - power @ (phi0 @ x0))
    # interval weights (floored where they divide), per control component
    w0, w = ca.fmax(h0, spec.min_interval), ca.fmax(h, spec.min_interval)
    hh = ca.vertcat(ca.repmat(w0, 3, 1), ca.repmat(w, 3 * (N - 1), 1))
    hinv = ca.vertcat(ca.repmat(1 / w0, 3, 1), ca.repmat(1 / w, 3 * (N - 1), 1))
    grid = ca.Function(f"{name}_grid", [x0, t_go, x_f], [C, b, hh, hinv, good],
                       ["x0", "t_go", "x_f"], ["C", "b", "h", "h_inv", "good"])

    lam = ca.SX.sym("lam", 6)
    Cs = ca.SX.sym("C", C.sparsity())  # in-plane and cross-track blocks only
    bs = ca.SX.sym("b", 6)
    hw = ca.SX.sym("h", nv)
    hinv = ca.SX.sym("h_inv", nv)

    def directional(origin, direction, g_origin):
        r"""The data of :math:`t \mapsto \frac{d}{dt} d(\lambda + t p)` along ``direction``
        from ``origin`` (SX): ``(g_origin, c_dir, g_dir, offset, curv)``, the arguments of
        ``slope_along`` after ``t``, and its value at t = 0."""
        c_dir = Cs.T @ direction
        g_dir = c_dir * hinv
        offset = ca.dot(direction, bs) + spec.eps * ca.dot(direction, origin)
        curv = spec.eps * ca.dot(direction, direction)
        at_zero = ca.dot(c_dir, dual.controls(g_origin)) - offset
        return [g_origin, c_dir, g_dir, offset, curv], at_zero

    # phi'(t) along a direction as one SX Function, called (not inlined) by the line searches
    # of the MX pieces below: generated C holds its body once, so that the trials * iterations
    # evaluations run from the instruction cache instead of 100 kB of unrolled copies
    t_s, off_s, cu_s = ca.SX.sym("t"), ca.SX.sym("offset"), ca.SX.sym("curv")
    g0_s, cd_s, gd_s = (ca.SX.sym(k, nv) for k in ("g_origin", "c_dir", "g_dir"))
    slope_along = ca.Function(
        f"{name}_slope", [t_s, g0_s, cd_s, gd_s, off_s, cu_s],
        [ca.dot(cd_s, dual.controls(g0_s + t_s * gd_s)) - off_s - t_s * cu_s],
        ["t", "g_origin", "c_dir", "g_dir", "offset", "curv"], ["dphi"])

    def searched(data, slope0, step_range):
        """The line-search step (MX) along ``data`` (MX results of a ``directional``)."""
        return _line_search(lambda t: slope_along(t, *data), slope0, *step_range,
                            spec.line_search_trials)

    def mx_args():
        return (ca.MX.sym("C", Cs.sparsity()), ca.MX.sym("b", 6), ca.MX.sym("h", nv),
                ca.MX.sym("h_inv", nv))

    # --- start: the better of the warm start and the best multiple of the energy multiplier -
    lam_ws = ca.SX.sym("lam_ws", 6)
    blocks = _blocks(C.sparsity())
    lam_energy = -_regularized_solve(Cs, hinv / spec.beta, spec.eps, bs, blocks)
    ray, ray0 = directional(ca.SX.zeros(6), lam_energy, ca.SX.zeros(nv))
    energy = ca.Function(f"{name}_energy", [Cs, bs, hinv], [lam_energy, *ray, ray0])
    lam_ray = ca.SX.sym("lam_ray", 6)
    g_ws, g_ray = (Cs.T @ lam_ws) * hinv, (Cs.T @ lam_ray) * hinv
    better = (dual.value(lam_ws, g_ws, dual.controls(g_ws), hw, bs)
              >= dual.value(lam_ray, g_ray, dual.controls(g_ray), hw, bs))
    lam_start = ca.if_else(better, lam_ws, lam_ray)  # a nan warm start is never better
    choose = ca.Function(f"{name}_choose", [lam_ws, lam_ray, Cs, bs, hw, hinv], [lam_start])
    lam_ws_m, (C_m, b_m, h_m, hinv_m) = ca.MX.sym("lam_ws", 6), mx_args()
    lam_e, *ray_m, ray0_m = energy(C_m, b_m, hinv_m)
    scale = searched(ray_m, ray0_m, spec.start_range)
    start = ca.Function(f"{name}_start", [lam_ws_m, C_m, b_m, h_m, hinv_m],
                        [choose(lam_ws_m, scale * lam_e, C_m, b_m, h_m, hinv_m)],
                        ["lam_ws", "C", "b", "h", "h_inv"], ["lam"])

    # --- one semismooth Newton iteration with its line search ------------------------------
    g = (Cs.T @ lam) * hinv
    v = dual.controls(g)
    ascent = Cs @ v - bs - spec.eps * lam
    curvature = (dual.free(g) + spec.delta) * hinv / spec.beta
    step = _regularized_solve(Cs, curvature, spec.eps, ascent, blocks)
    along, _ = directional(lam, step, g)
    direction = ca.Function(f"{name}_direction", [lam, Cs, bs, hinv],
                            [step, ca.dot(ascent, step), *along])
    lam_m, (C_m, b_m, h_m, hinv_m) = ca.MX.sym("lam", 6), mx_args()
    step_m, slope0, *along_m = direction(lam_m, C_m, b_m, hinv_m)
    t = searched(along_m, slope0, spec.step_range)
    newton = ca.Function(f"{name}_newton", [lam_m, C_m, b_m, h_m, hinv_m], [lam_m + t * step_m],
                         ["lam", "C", "b", "h", "h_inv"], ["lam_next"])

    # --- result ------------------------------------------------------------------------------
    ok = ca.SX.sym("good")
    x0s = ca.SX.sym("x0", 6)
    x_fs = ca.SX.sym("x_f", 6)
    residual = ca.norm_inf(ascent)  # fmax drops a nan: finiteness is checked on its own
    finite = ca.sum1(ca.fabs(ascent)) + ca.sum1(ca.fabs(lam)) < ca.inf  # False for nan, inf
    apply = ca.logic_and(ok, finite)
    U = ca.if_else(apply, spec.a_max * ca.reshape(v, 3, N), ca.SX.zeros(3, N))
    miss = ca.if_else(ok, (Cs @ v - bs) / S, x0s - x_fs)
    # float: the rounding of C v - b, bounded by the sizes of its terms (|C| |v| + |b|)
    magnitude = ca.norm_inf(ca.fabs(Cs) @ ca.fabs(v) + ca.fabs(bs))
    tol = spec.kkt_tol + (spec.float_kkt_rel * magnitude if precision == "float" else 0)
    status = ca.if_else(ok, ca.if_else(ca.logic_and(residual <= tol, finite), 0, 1), 2)
    lam_out = ca.if_else(apply, lam, ca.SX.zeros(6))
    result = ca.Function(f"{name}_result", [lam, Cs, bs, hw, hinv, ok, x0s, x_fs],
                         [U[:, 0], U, lam_out, status, miss, residual],
                         ["lam", "C", "b", "h", "h_inv", "good", "x0", "x_f"],
                         ["u0", "U", "lam_out", "status", "miss", "kkt"])
    return grid, start, newton, result


@functools.lru_cache(maxsize=16)
def _build(spec: OnboardSpec, with_kkt: bool, precision: str) -> ca.Function:
    name = guidance_name(spec.name)
    grid, start, newton, result = _pieces(spec, name, precision)
    K = spec.iterations
    x0 = ca.MX.sym("x0", 6)
    t_go = ca.MX.sym("t_go")
    x_f = ca.MX.sym("x_f", 6)
    lam_ws = ca.MX.sym("lam_ws", 6)
    C, b, h, h_inv, good = grid(x0, t_go, x_f)
    lam = start(lam_ws, C, b, h, h_inv)
    loop = newton.mapaccum(f"{name}_newton_loop", K)
    lams = loop(lam, *(ca.repmat(m, 1, K) for m in (C, b, h, h_inv)))
    u0, U, lam_out, status, miss, kkt = result(lams[:, K - 1], C, b, h, h_inv, good, x0, x_f)
    names_in = [n for n, *_ in GUIDANCE_INPUTS]
    names_out = [n for n, *_ in GUIDANCE_OUTPUTS]
    outs = [u0, U, lam_out, status, miss]
    if with_kkt:
        outs.append(kkt)
        names_out.append("kkt")
        name += "_kkt"
    return ca.Function(name, [x0, t_go, x_f, lam_ws], outs, names_in, names_out)


def guidance_function(problem_or_spec: Problem | OnboardSpec, *, with_kkt: bool = False,
                      precision: str = "double") -> ca.Function:
    """The onboard guidance solver of a problem (or spec) as one ``casadi.Function``.

    Name ``rvd_guidance_<problem name as a C identifier>`` (:func:`guidance_name`); inputs
    ``x0`` (6,1), ``t_go`` (1,1), ``x_f`` (6,1), ``lam_ws`` (6,1), outputs ``u0`` (3,1),
    ``U`` (3,N), ``lam`` (6,1), ``status`` (1,1), ``miss`` (6,1): :data:`GUIDANCE_INPUTS`
    and :data:`GUIDANCE_OUTPUTS` give their units and meaning. Pure CasADi: SX pieces inside
    an MX wrapper, the Newton iterations looped by ``mapaccum``; the same work on every call
    (``spec.iterations`` iterations, ``spec.line_search_trials`` trials each), no branch in
    Python on a symbol, only ``+ - * /``, ``sqrt``, ``sin``, ``cos``, ``fabs``, ``fmin``,
    ``fmax`` and comparisons in generated C. Built once per spec (cached).

    ``with_kkt=True`` (diagnostics, not for export): a sixth output ``kkt``, the KKT residual
    :math:`\\|C v - b - \\varepsilon\\lambda\\|_\\infty` that ``status`` compares with
    ``spec.kkt_tol``; the Function is then named ``..._kkt``.

    ``precision="float"``: the Function the single-precision C build is generated from, the
    same but for the status tolerance (``kkt_tol + float_kkt_rel * || |C| |v| + |b| ||_inf``,
    see :class:`OnboardSpec`); same name and interface.
    """
    if precision not in ("double", "float"):
        raise InputError(f"precision must be 'double' or 'float', got {precision!r}")
    return _build(_spec_of(problem_or_spec), bool(with_kkt), precision)


def guidance_info(problem_or_spec: Problem | OnboardSpec):
    """The :class:`rvd.registry.FunctionInfo` of :func:`guidance_function` (names, sizes,
    units), for headers of generated C."""
    from rvd.registry import FunctionInfo

    spec = _spec_of(problem_or_spec)
    N = spec.intervals

    def rows(items):
        return tuple((n, (r, N if c is None else c), u) for n, (r, c), u, _ in items)

    return FunctionInfo(
        guidance_name(spec.name),
        f"onboard guidance solver of {spec.name}: shrinking-horizon MPC, {N} intervals, "
        f"T_s = {spec.sample_period:g} s, dual semismooth Newton ({spec.iterations} "
        "iterations)",
        "henderson_1992_nasa_cr185676 Eq. (2.20), exact ZOH in closed form (rvd.approach."
        "onboard)",
        rows(GUIDANCE_INPUTS), rows(GUIDANCE_OUTPUTS))


def _evaluate(step_function, x0, t_go, x_f, lam_ws) -> tuple[np.ndarray, ...]:
    """``(u0 (3,), U (3,N), lam (6,), status (int), miss (6,))`` of one call of a guidance
    Function or of a callable with its signature (returning the five outputs in order)."""
    out = step_function(np.asarray(x0, float), float(t_go), np.asarray(x_f, float),
                        np.asarray(lam_ws, float))
    if isinstance(out, dict):
        out = [out[n] for n, *_ in GUIDANCE_OUTPUTS]
    u0, U, lam, status, miss = (np.asarray(o, float) for o in list(out)[:5])
    return u0.reshape(3), U.reshape(3, -1, order="F") if U.ndim < 2 else U, lam.reshape(6), \
        int(status.reshape(-1)[0]), miss.reshape(6)


def planned_trajectory(spec: OnboardSpec, x0, t_go: float, U) -> tuple[np.ndarray, np.ndarray]:
    """``(t, x)``: the node times (N+1,) [s from now] and CW states (N+1, 6) of the planned
    controls ``U`` (3, N) [m/s^2] from ``x0`` at time to go ``t_go`` (exact ZOH)."""
    if not (math.isfinite(t_go) and t_go > 0):
        raise InputError(f"t_go must be finite and > 0, got {t_go!r}")
    zoh = cw_zoh_function()
    h = spec.grid(t_go)
    U = np.asarray(U, float)
    U = U.reshape(3, spec.intervals, order="F" if U.ndim == 1 else "C")
    x = [np.asarray(x0, float).reshape(6)]
    for k in range(spec.intervals):
        phi, gamma = (np.asarray(m) for m in zoh(h[k], spec.n))
        x.append(phi @ x[-1] + gamma @ U[:, k])
    return np.r_[0.0, np.cumsum(h)], np.array(x)


# --------------------------------------------------------------------------------------------
# Reference solution (Clarabel, sparse formulation)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceSolution:
    """:func:`reference_solution`: ``u0`` (3,), ``U`` (3, N) [m/s^2], ``lam`` (6,) (the
    terminal multiplier in the Function's convention), ``miss`` (6,) planned :math:`x_N -
    x_f`, ``t`` (N+1,) [s from now], ``x`` (N+1, 6) planned states, ``objective`` (the
    scaled cost), ``status`` (Clarabel's)."""

    u0: np.ndarray
    U: np.ndarray
    lam: np.ndarray
    miss: np.ndarray
    t: np.ndarray
    x: np.ndarray
    objective: float
    status: str


def reference_solution(spec: OnboardSpec, x0, t_go: float, x_f=None, *,
                       tol: float = 1e-12) -> ReferenceSolution:
    r"""An independent solution of the convex problem :func:`guidance_function` solves: the
    sparse (state) formulation, each interval's ZOH by a matrix exponential
    (:func:`rvd.transcription.exact.zoh_transition`, Van Loan), the :math:`L_1` term as
    slacks :math:`p \ge |v|`, solved by Clarabel (an interior-point method) to ``tol``.

    Variables :math:`z = (x_0..x_N, v, p, r)`; :math:`\min \sum_i h_i(p_i + \tfrac\beta2
    v_i^2) + \tfrac1{2\varepsilon}\|r\|^2` s.t. :math:`x_0` given, :math:`x_{k+1} = \Phi_k
    x_k + \Gamma_k a_{max} v_k`, :math:`S(x_N - x_f) - r = 0`, :math:`-p \le v \le p`,
    :math:`|v| \le 1` (weights :math:`h_i` floored at ``spec.min_interval``, as in the
    Function; a zero-length interval's control is fixed at 0). ``lam`` is :math:`r/\varepsilon`.
    """
    import clarabel
    import scipy.sparse as sp

    from rvd.dynamics.relative_motion import cw_matrices
    from rvd.transcription.exact import zoh_transition

    if not (math.isfinite(t_go) and t_go > 0):
        raise InputError(f"t_go must be finite and > 0, got {t_go!r}")
    N = spec.intervals
    x0 = np.asarray(x0, float).reshape(6)
    x_f = np.asarray(spec.x_f if x_f is None else x_f, float).reshape(6)
    h = spec.grid(t_go)
    hw = np.maximum(np.repeat(h, 3), spec.min_interval)
    A, B = cw_matrices(spec.n)
    S = np.asarray(spec.terminal_weights)
    nX, nv = 6 * (N + 1), 3 * N
    iX, iv, ip, ir = 0, nX, nX + nv, nX + 2 * nv
    nz = ir + 6

    P = sp.diags(np.r_[np.zeros(nX), spec.beta * hw, np.zeros(nv), np.full(6, 1 / spec.eps)])
    q = np.r_[np.zeros(nX + nv), hw, np.zeros(6)]
    rows, cols, vals, rhs = [], [], [], []

    def add(r, c, v):
        rows.append(r)
        cols.append(c)
        vals.append(v)

    row = 0
    for i in range(6):  # x_0 = x0
        add(row, iX + i, 1.0)
        rhs.append(x0[i])
        row += 1
    transitions = {}  # h -> (Phi, Gamma): the stretched grid has two lengths
    for k in range(N):  # x_{k+1} - Phi x_k - Gamma a_max v_k = 0
        if h[k] not in transitions:
            transitions[h[k]] = zoh_transition(A, B, None, h[k])[:2] if h[k] > 0 else \
                (np.eye(6), np.zeros((6, 3)))
        phi, gamma = transitions[h[k]]
        for i in range(6):
            add(row + i, iX + 6 * (k + 1) + i, 1.0)
            for j in range(6):
                if phi[i, j] != 0:
                    add(row + i, iX + 6 * k + j, -phi[i, j])
            for j in range(3):
                if gamma[i, j] != 0:
                    add(row + i, iv + 3 * k + j, -gamma[i, j] * spec.a_max)
            rhs.append(0.0)
        row += 6
    for i in range(6):  # S (x_N - x_f) - r = 0
        add(row, iX + 6 * N + i, S[i])
        add(row, ir + i, -1.0)
        rhs.append(S[i] * x_f[i])
        row += 1
    for k in range(N):  # a zero-length interval carries no control
        if h[k] <= 0:
            for j in range(3):
                add(row, iv + 3 * k + j, 1.0)
                rhs.append(0.0)
                row += 1
    n_eq = row
    for i in range(nv):  # s = b - A z >= 0: p - v, p + v, 1 - v, 1 + v
        for sign_v, sign_p, bound in ((1.0, -1.0, 0.0), (-1.0, -1.0, 0.0), (1.0, 0.0, 1.0),
                                      (-1.0, 0.0, 1.0)):
            add(row, iv + i, sign_v)
            if sign_p:
                add(row, ip + i, sign_p)
            rhs.append(bound)
            row += 1
    Acl = sp.csc_matrix((vals, (rows, cols)), shape=(row, nz))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = tol
    settings.tol_ktratio = 1e-10
    settings.max_iter = 400
    cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(row - n_eq)]
    sol = clarabel.DefaultSolver(sp.triu(P).tocsc(), q, Acl, np.asarray(rhs), cones,
                                 settings).solve()
    z = np.asarray(sol.x)
    v = z[iv:iv + nv]
    U = spec.a_max * v.reshape(N, 3).T
    r = z[ir:ir + 6]
    return ReferenceSolution(u0=U[:, 0].copy(), U=U, lam=r / spec.eps, miss=r / S,
                             t=np.r_[0.0, np.cumsum(h)], x=z[:nX].reshape(N + 1, 6),
                             objective=float(sol.obj_val), status=str(sol.status))


# --------------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ClosedLoopResult:
    """:func:`closed_loop`: per call ``k`` (``steps`` calls): ``t`` (steps+1,) [s], the
    truth states ``x`` (steps+1, 6) (LVLH, m, m/s), ``t_go`` (steps,), ``u`` (steps, 3)
    [m/s^2] applied, ``status`` (steps,), ``lam`` (steps, 6), ``planned_miss`` (steps, 6);
    ``miss`` (6,) the final :math:`x - x_f`, its position and velocity norms, the delta-v
    flown :math:`\\sum_k h_k \\|u_k\\|_1` [m/s], ``within_tolerance`` (the spec's
    tolerances) and the truth model's name."""

    t: np.ndarray
    x: np.ndarray
    t_go: np.ndarray
    u: np.ndarray
    status: np.ndarray
    lam: np.ndarray
    planned_miss: np.ndarray
    miss: np.ndarray
    miss_position_m: float
    miss_velocity_m_s: float
    delta_v_m_s: float
    within_tolerance: bool
    truth: str


def closed_loop(spec: OnboardSpec, step_function: ca.Function | Callable | None = None,
                x0: Sequence[float] | None = None, *, x_f: Sequence[float] | None = None,
                truth: str = "nonlinear", warm_start: bool = True, rtol: float = 1e-10,
                atol: float = 1e-9) -> ClosedLoopResult:
    """Fly the problem from ``x0`` (default: the problem's initial state) to its final time:
    every sample period call ``step_function(x, t_go, x_f, lam_ws)`` (default the
    :func:`guidance_function` of ``spec``; a ctypes-wrapped C export with the same signature
    returning the five outputs works too), apply ``u0`` over the sample period (the last one
    up to the final time) on the truth model, feed ``lam`` back as the next warm start
    (``warm_start=False``: zeros every call).

    ``truth``: ``"nonlinear"``, the exact relative motion (Henderson (2.9), 13-state
    augmented form about the problem's target orbit, its gravity field) by CVODES at
    ``rtol``/``atol``, as :func:`rvd.approach.solve.verify` checks a plan (needs
    ``spec.problem``); or ``"cw"``, the exact ZOH of CW (the solver's own model).
    """
    from rvd.approach.ocp import build_model
    from rvd.integrators import truth_step_function

    if step_function is None:
        step_function = guidance_function(spec)
    x_f = np.asarray(spec.x_f if x_f is None else x_f, float).reshape(6)
    x = np.asarray(spec.x0 if x0 is None else x0, float).reshape(6)
    if truth == "nonlinear":
        if spec.problem is None:
            raise InputError("closed_loop with truth = 'nonlinear' needs the spec's problem "
                             "(its target orbit); make the spec with onboard_spec(problem)")
        model = build_model(spec.problem)
        d = model.truth_model
        x_aug = np.asarray(model.truth_x0(), float).reshape(-1)
        x_aug[d.slice("r_ct_lvlh")] = x[0:3]
        x_aug[d.slice("v_ct_lvlh")] = x[3:6]
        step_truth = truth_step_function(model.truth, rtol, atol)
        p_truth = np.zeros(model.truth.size1_in(2))
        rel = np.r_[np.arange(6)[d.slice("r_ct_lvlh")], np.arange(6)[d.slice("v_ct_lvlh")]]

        def fly(state, u, h):
            return np.asarray(step_truth(state, u, p_truth, h), float).reshape(-1)
        label = f"nonlinear (2.9), {model.field.name} gravity, CVODES rtol {rtol:g}"
    elif truth == "cw":
        zoh = cw_zoh_function()
        x_aug, rel = x.copy(), np.arange(6)

        def fly(state, u, h):
            phi, gamma = (np.asarray(m) for m in zoh(h, spec.n))
            return phi @ state + gamma @ u
        label = "CW (2.20), exact ZOH"
    else:
        raise InputError(f"truth must be 'nonlinear' or 'cw', got {truth!r}")

    steps = spec.steps
    t = np.zeros(steps + 1)
    xs = np.zeros((steps + 1, 6))
    xs[0] = x_aug[rel]
    t_go = np.zeros(steps)
    us = np.zeros((steps, 3))
    status = np.zeros(steps, int)
    lams = np.zeros((steps, 6))
    planned = np.zeros((steps, 6))
    lam = np.zeros(6)
    dv = 0.0
    for k in range(steps):
        t_go[k] = spec.duration - t[k]
        u0, _, lam_out, status[k], planned[k] = _evaluate(
            step_function, xs[k], t_go[k], x_f, lam if warm_start else np.zeros(6))
        lam = lams[k] = lam_out
        us[k] = u0
        hold = min(spec.sample_period, t_go[k])
        x_aug = fly(x_aug, u0, hold)
        xs[k + 1] = x_aug[rel]
        t[k + 1] = t[k] + hold
        dv += hold * float(np.sum(np.abs(u0)))
    miss = xs[-1] - x_f
    miss_r, miss_v = float(np.linalg.norm(miss[:3])), float(np.linalg.norm(miss[3:]))
    return ClosedLoopResult(
        t=t, x=xs, t_go=t_go, u=us, status=status, lam=lams, planned_miss=planned, miss=miss,
        miss_position_m=miss_r, miss_velocity_m_s=miss_v, delta_v_m_s=dv,
        within_tolerance=bool(miss_r <= spec.position_tolerance_m
                              and miss_v <= spec.velocity_tolerance_m_s),
        truth=label)
