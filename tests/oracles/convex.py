r"""Test oracle: convex (LP / SOCP / QP) twins of linear time-invariant approach problems.

Not part of the ``rvd`` package (it is not in the wheel; cvxpy, one of its solvers, is a
dev-only dependency): an independent formulation of the same problem that :mod:`rvd.approach`
solves as an OCP, for testing its fuel optima (``tests/``), for the transcription-error and
impulsive-limit studies of ``notebooks/fuel_optimal_approaches.ipynb`` and for the peers of
``benchmarks/ocp_bench.py``. Import it as ``from tests.oracles import convex`` with the
repository root on ``sys.path``. The continuous dynamics :math:`\dot x = A x + B u` are
discretized *exactly* for a zero-order-hold (piecewise constant) control on ``N`` equal
intervals of length :math:`h = T/N`, by the library's Van Loan step
(:func:`rvd.transcription.exact.zoh_transition`):

.. math::
    x_{k+1} = \Phi x_k + \Gamma u_k,\qquad
    \begin{bmatrix}\Phi & \Gamma\\ 0 & I\end{bmatrix}
    = \exp\!\left(\begin{bmatrix}A & B\\ 0 & 0\end{bmatrix} h\right)

with :math:`x_0` and :math:`x_N` fixed, optional waypoints (position, and optionally
velocity, at a node) and an optional state box at every node. Control bounds are per axis,
:math:`|u_{k,i}| \le u_{max}`, or on the norm, :math:`\|u_k\|_2 \le u_{max}`. Objectives:

.. math::
    J_{\text{fuel-l1}} = \sum_k h \sum_i |u_{k,i}|,\qquad
    J_{\text{fuel-l2}} = \sum_k h \,\|u_k\|_2,\qquad
    J_{\text{energy}} = \sum_k h \,\|u_k\|_2^2

Because the discretization is exact, every discrete solution is an admissible continuous
(piecewise constant) control: the discrete optimum is an upper bound on the continuous one and
does not increase when the grid is refined by an integer factor.

Solvers (each returns a :class:`ConvexSolution`, status ``"infeasible"`` rather than an
exception when the solver proves infeasibility):

* :func:`solve_scipy_highs`: fuel-l1 / per-axis as a sparse LP, ``scipy.optimize.linprog``
  with HiGHS.
* :func:`solve_cvxpy`: every objective and limit (LP, SOCP, QP), default solver Clarabel.
* :func:`solve_casadi_conic`: fuel-l1 LP and energy QP (per-axis) through ``casadi.conic``
  (HiGHS by default), the matrices assembled directly from triplets.

All three solve the same scaled problem: states are divided by a position / velocity scale,
controls by :math:`u_{max}` and the objective by a fuel (or energy) scale, so the solver sees
numbers of order one.

Source: Not in report. Exact ZOH: Van Loan, *Computing integrals involving the matrix
exponential*, IEEE TAC 23(3) 1978; L1 / L2 fuel as LP / SOCP: e.g. Açıkmeşe & Ploen, JGCD
30(5) 2007 (lossless convexification context); CW: henderson_1992_nasa_cr185676 Eq. (2.20).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.sparse

from rvd.dynamics.relative_motion import cw_matrices
from rvd.transcription.exact import zoh_transition
from rvd.validation import vector

__all__ = [
    "ConvexProblem",
    "ConvexSolution",
    "LIMITS",
    "OBJECTIVES",
    "impulsive_two_burn_cw",
    "solve_casadi_conic",
    "solve_cvxpy",
    "solve_scipy_highs",
    "zoh_discretization",
]

LIMITS = ("per-axis", "norm")
OBJECTIVES = ("fuel-l1", "fuel-l2", "energy")

#: Largest condition number of the CW position-from-velocity block accepted by
#: :func:`impulsive_two_burn_cw` (beyond it the two-burn transfer is not unique in practice).
_MAX_CONDITION = 1e12


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------


def zoh_discretization(A, B, h: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Exact zero-order-hold discretization of :math:`\dot x = A x + B u` over a step ``h``.

    One matrix exponential of the augmented matrix (Van Loan 1978), by the library's
    :func:`rvd.transcription.exact.zoh_transition`:

    .. math::
        \exp\!\left(\begin{bmatrix}A & B\\ 0 & 0\end{bmatrix} h\right)
        = \begin{bmatrix}\Phi & \Gamma\\ 0 & I\end{bmatrix},\qquad
        \Phi = e^{Ah},\quad \Gamma = \int_0^h e^{As}\,ds\,B

    Args:
        A: ``(nx, nx)`` state matrix.
        B: ``(nx, nu)`` input matrix.
        h: step [s], positive.

    Returns:
        ``(Phi, Gamma)``, numpy arrays ``(nx, nx)`` and ``(nx, nu)``.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be a square matrix; got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != A.shape[0]:
        raise ValueError(f"B must have {A.shape[0]} rows like A; got shape {B.shape}")
    if not (np.isfinite(h) and h > 0.0):
        raise ValueError(f"h must be a positive finite step [s]; got {h!r}")
    phi, gamma, _ = zoh_transition(A, B, None, h)
    return phi.copy(), gamma.copy()


def impulsive_two_burn_cw(n: float, duration_s: float, x0, xf) -> tuple[np.ndarray, np.ndarray]:
    r"""The two-impulse CW transfer: one burn at ``t = 0`` and one at ``t = duration_s``.

    With the CW transition matrix :math:`\Phi(T) = e^{AT}` partitioned into position/velocity
    blocks, the departure velocity that reaches :math:`r_f` at :math:`T` and the arrival
    velocity are

    .. math::
        v_0^+ = \Phi_{rv}^{-1}(r_f - \Phi_{rr} r_0),\qquad
        v_f^- = \Phi_{vr} r_0 + \Phi_{vv} v_0^+,\qquad
        \Delta v_1 = v_0^+ - v_0,\quad \Delta v_2 = v_f - v_f^-

    This is the "Lambert" solution of CW: the *unique* transfer with impulses exactly at the two
    ends. It is not in general the optimal impulsive transfer: for the L2 cost
    :math:`\|\Delta v_1\| + \|\Delta v_2\|` an optimal fixed-time solution may place impulses at
    interior times or use more of them (two-impulse optimality holds iff the primer vector
    stays within the unit ball, Lion & Handelsman 1968); for the per-axis L1 cost
    :math:`\sum_i |\Delta v_{1,i}| + |\Delta v_{2,i}|` each axis has its own primer and even
    more impulses may pay. So a finite-thrust optimum is bounded below by the *optimal*
    impulsive cost, and by this function's cost only where the two-burn transfer is that
    optimum.

    Args:
        n: mean motion [rad/s].
        duration_s: transfer time [s].
        x0, xf: initial and final states (6,) in LVLH (m, m/s).

    Returns:
        ``(dv1, dv2)``, the two delta-v vectors [m/s] in LVLH.

    Raises:
        ValueError: bad input, or :math:`\Phi_{rv}` singular at this ``n T`` (e.g. the
            out-of-plane block at :math:`nT = k\pi`, the in-plane block at :math:`nT = 2k\pi`),
            where no unique two-burn transfer exists.
    """
    x0 = _vector(x0, 6, "x0")
    xf = _vector(xf, 6, "xf")
    if not (np.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"duration_s must be positive and finite; got {duration_s!r}")
    A, _ = cw_matrices(n)
    phi = scipy.linalg.expm(A * duration_s)
    p_rr, p_rv = phi[:3, :3], phi[:3, 3:]
    p_vr, p_vv = phi[3:, :3], phi[3:, 3:]
    cond = np.linalg.cond(p_rv)
    if not cond < _MAX_CONDITION:
        raise ValueError(
            f"no unique two-burn CW transfer for n*T = {n * duration_s:.6g} rad: the "
            f"position-from-velocity block of the transition matrix is singular "
            f"(condition number {cond:.3g})"
        )
    v0_plus = np.linalg.solve(p_rv, xf[:3] - p_rr @ x0[:3])
    vf_minus = p_vr @ x0[:3] + p_vv @ v0_plus
    return v0_plus - x0[3:], xf[3:] - vf_minus


# --------------------------------------------------------------------------------------------
# Problem and solution
# --------------------------------------------------------------------------------------------


def _vector(value, size: int, name: str) -> np.ndarray:
    """A read-only finite float vector of ``size`` entries (InputError, a ValueError, if not)."""
    arr = vector(value, size, name, broadcast=False)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ConvexProblem:
    """A fixed-time, fixed-endpoint LTI transfer on ``intervals`` equal ZOH intervals.

    Attributes:
        A, B: continuous dynamics ``(nx, nx)``, ``(nx, 3)``; state ``(r (3), v (3))``.
        duration_s: transfer time T [s].
        intervals: number of equal intervals N (nodes 0..N).
        x0, xf: initial and final states (6,) (m, m/s).
        max_accel_m_s2: control bound u_max [m/s^2].
        limit: ``"per-axis"`` (``|u_ki| <= u_max``) or ``"norm"`` (``||u_k|| <= u_max``).
        objective: ``"fuel-l1"``, ``"fuel-l2"`` or ``"energy"`` (module docstring).
        waypoints: tuple of ``(k, position (3,), velocity (3,) or None)``, node ``0 < k < N``:
            the state's position (and velocity, when given) at node k is fixed.
        box: ``None`` or ``(lower (6,), upper (6,))`` state bounds at every node (±inf allowed).
    """

    A: np.ndarray
    B: np.ndarray
    duration_s: float
    intervals: int
    x0: np.ndarray
    xf: np.ndarray
    max_accel_m_s2: float
    limit: str
    objective: str
    waypoints: tuple = ()
    box: tuple | None = None

    def __post_init__(self) -> None:
        A = np.array(self.A, dtype=float)
        B = np.array(self.B, dtype=float)
        if A.shape != (6, 6) or B.shape != (6, 3):
            raise ValueError(f"A must be 6x6 and B 6x3; got {A.shape} and {B.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
            raise ValueError("A and B must be finite")
        A.setflags(write=False)
        B.setflags(write=False)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        if not (np.isfinite(self.duration_s) and self.duration_s > 0.0):
            raise ValueError(f"duration_s must be positive and finite; got {self.duration_s!r}")
        object.__setattr__(self, "duration_s", float(self.duration_s))
        if isinstance(self.intervals, bool) or int(self.intervals) != self.intervals \
                or self.intervals < 1:
            raise ValueError(f"intervals must be a positive integer; got {self.intervals!r}")
        object.__setattr__(self, "intervals", int(self.intervals))
        object.__setattr__(self, "x0", _vector(self.x0, 6, "x0"))
        object.__setattr__(self, "xf", _vector(self.xf, 6, "xf"))
        if not (np.isfinite(self.max_accel_m_s2) and self.max_accel_m_s2 > 0.0):
            raise ValueError(
                f"max_accel_m_s2 must be positive and finite; got {self.max_accel_m_s2!r}")
        object.__setattr__(self, "max_accel_m_s2", float(self.max_accel_m_s2))
        if self.limit not in LIMITS:
            raise ValueError(f"limit must be one of {LIMITS}; got {self.limit!r}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}; got {self.objective!r}")

        waypoints = []
        for i, wp in enumerate(self.waypoints):
            if len(wp) != 3:
                raise ValueError(f"waypoints[{i}] must be (k, position, velocity or None)")
            k, r, v = wp
            if isinstance(k, bool) or int(k) != k or not 0 < k < self.intervals:
                raise ValueError(
                    f"waypoints[{i}]: node index must be an integer in 1..{self.intervals - 1}"
                    f" (nodes 0 and N are x0 and xf); got {k!r}")
            r = _vector(r, 3, f"waypoints[{i}] position")
            v = None if v is None else _vector(v, 3, f"waypoints[{i}] velocity")
            waypoints.append((int(k), r, v))
        object.__setattr__(self, "waypoints", tuple(waypoints))

        if self.box is not None:
            if len(self.box) != 2:
                raise ValueError("box must be (lower (6,), upper (6,)) or None")
            lo = np.array(self.box[0], dtype=float).reshape(-1)
            hi = np.array(self.box[1], dtype=float).reshape(-1)
            if lo.size != 6 or hi.size != 6 or np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
                raise ValueError("box bounds must each have 6 entries, none NaN")
            if np.any(lo > hi):
                raise ValueError(f"box lower bound exceeds upper bound: {lo} > {hi}")
            for name, x in (("x0", self.x0), ("xf", self.xf)):
                if np.any(x < lo) or np.any(x > hi):
                    raise ValueError(f"{name} = {x} lies outside the box [{lo}, {hi}]")
            for k, r, v in self.waypoints:
                if np.any(r < lo[:3]) or np.any(r > hi[:3]) or (
                        v is not None and (np.any(v < lo[3:]) or np.any(v > hi[3:]))):
                    raise ValueError(f"waypoint at node {k} lies outside the box")
            lo.setflags(write=False)
            hi.setflags(write=False)
            object.__setattr__(self, "box", (lo, hi))

    @classmethod
    def cw(cls, n: float, duration_s: float, intervals: int, x0, xf, max_accel_m_s2: float,
           limit: str, objective: str, waypoints=(), box=None) -> ConvexProblem:
        """The problem with Clohessy-Wiltshire dynamics of mean motion ``n`` [rad/s]
        (:func:`rvd.dynamics.relative_motion.cw_matrices`)."""
        A, B = cw_matrices(n)
        return cls(A, B, duration_s, intervals, x0, xf, max_accel_m_s2, limit, objective,
                   tuple(waypoints), box)

    @property
    def step_s(self) -> float:
        """Interval length h = T / N [s]."""
        return self.duration_s / self.intervals


@dataclass
class ConvexSolution:
    """Result of one convex solve.

    Attributes:
        status: ``"optimal"``, ``"infeasible"`` or ``"failed"``.
        objective: optimal cost in the problem's objective (module docstring; m/s for fuel,
            m^2/s^3 for energy); NaN unless optimal.
        delta_v_m_s: recomputed from ``u``: :math:`\\sum_k h \\|u_k\\|_1` for fuel-l1,
            :math:`\\sum_k h \\|u_k\\|_2` for fuel-l2 and energy; NaN unless optimal.
        u: ``(N, 3)`` controls [m/s^2], row k held on interval k; None unless optimal.
        x: ``(N + 1, 6)`` states at the nodes; None unless optimal.
        solve_time_s: wall time of the solver call alone [s].
        build_time_s: wall time of discretization and problem assembly [s].
        solver: e.g. ``"scipy-highs"``, ``"cvxpy-clarabel"``, ``"casadi-highs"``.
        message: the solver's own status text.
    """

    status: str
    objective: float
    delta_v_m_s: float
    u: np.ndarray | None
    x: np.ndarray | None
    solve_time_s: float
    build_time_s: float
    solver: str
    message: str = ""


# --------------------------------------------------------------------------------------------
# Shared scaled assembly
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _Scaled:
    """The problem in scaled variables ``xs = x / s_x``, ``w = u / u_max``."""

    s_x: np.ndarray  # (6,) state scale
    phi: np.ndarray  # scaled Phi
    gamma: np.ndarray  # scaled Gamma (includes u_max)
    lbx: np.ndarray  # (N + 1, 6) node bounds, scaled
    ubx: np.ndarray
    weight: float  # objective weight of each |w_ki| (fuel) or w_ki^2 (energy)
    cost_scale: float  # objective [SI] = cost_scale * scaled objective


def _scale(problem: ConvexProblem) -> _Scaled:
    """Discretize and scale.

    Position scale: the largest fixed position component, capped at :math:`u_{max} T^2` (the
    reach of the control; so that an unreachable target still gives O(1) numbers); velocity
    scale: the position scale over T, or the largest fixed velocity (capped at
    :math:`u_{max} T`) if larger. Fuel is scaled by the velocity scale :math:`s_v`, energy by
    :math:`s_v^2 / T`.
    """
    phi, gamma = zoh_discretization(problem.A, problem.B, problem.step_s)
    T, umax, N = problem.duration_s, problem.max_accel_m_s2, problem.intervals
    fixed = [problem.x0, problem.xf] + [
        np.concatenate([r, np.zeros(3) if v is None else v]) for _, r, v in problem.waypoints]
    fixed = np.abs(np.array(fixed))
    reach = umax * T * T
    pos = min(fixed[:, :3].max(), reach) or reach
    vel = max(pos / T, min(fixed[:, 3:].max(), umax * T))
    s_x = np.array([pos] * 3 + [vel] * 3)

    lbx = np.full((N + 1, 6), -np.inf)
    ubx = np.full((N + 1, 6), np.inf)
    if problem.box is not None:
        lbx[:] = problem.box[0]
        ubx[:] = problem.box[1]
    lbx[0] = ubx[0] = problem.x0
    lbx[N] = ubx[N] = problem.xf
    for k, r, v in problem.waypoints:
        lbx[k, :3] = ubx[k, :3] = r
        if v is not None:
            lbx[k, 3:] = ubx[k, 3:] = v
    h = problem.step_s
    if problem.objective == "energy":
        cost_scale = vel * vel / T
        weight = h * umax * umax / cost_scale
    else:
        cost_scale = vel
        weight = h * umax / cost_scale
    return _Scaled(s_x=s_x, phi=phi * (1.0 / s_x)[:, None] * s_x[None, :],
                   gamma=gamma * (umax / s_x)[:, None], lbx=lbx / s_x, ubx=ubx / s_x,
                   weight=weight, cost_scale=cost_scale)


def _sparse_dynamics(problem: ConvexProblem, sc: _Scaled, split: bool):
    """Sparse equality ``xs_{k+1} - Phi xs_k - Gamma w_k = 0`` (6N rows).

    Variables ``z = [xs_0 .. xs_N, w_0 .. w_{N-1}]``, or with ``split`` the control as
    ``w = w+ - w-``: ``z = [xs, w+, w-]``. Returns ``(rows, cols, vals, n_var)``.
    """
    N = problem.intervals
    n_x = 6 * (N + 1)
    k, i, j = np.meshgrid(np.arange(N), np.arange(6), np.arange(6), indexing="ij")
    kg, ig, jg = np.meshgrid(np.arange(N), np.arange(6), np.arange(3), indexing="ij")
    # +I on xs_{k+1}
    r_id = (6 * k[:, :, 0] + i[:, :, 0]).ravel()
    c_id = r_id + 6
    v_id = np.ones(r_id.size)
    # -Phi on xs_k
    r_phi = (6 * k + i).ravel()
    c_phi = (6 * k + j).ravel()
    v_phi = np.broadcast_to(-sc.phi, (N, 6, 6)).ravel()
    # -Gamma on w_k (and +Gamma on w-_k)
    r_g = (6 * kg + ig).ravel()
    c_g = (n_x + 3 * kg + jg).ravel()
    v_g = np.broadcast_to(-sc.gamma, (N, 6, 3)).ravel()
    rows = [r_id, r_phi, r_g]
    cols = [c_id, c_phi, c_g]
    vals = [v_id, v_phi, v_g]
    if split:
        rows.append(r_g)
        cols.append(c_g + 3 * N)
        vals.append(-v_g)
    keep = [v != 0.0 for v in vals]
    rows = np.concatenate([r[m] for r, m in zip(rows, keep, strict=True)])
    cols = np.concatenate([c[m] for c, m in zip(cols, keep, strict=True)])
    vals = np.concatenate([v[m] for v, m in zip(vals, keep, strict=True)])
    n_var = n_x + 3 * N * (2 if split else 1)
    return rows, cols, vals, n_var


def _solution(problem: ConvexProblem, sc: _Scaled, xs: np.ndarray, w: np.ndarray,
              scaled_cost: float, solve_time: float, build_time: float, solver: str,
              message: str) -> ConvexSolution:
    u = w * problem.max_accel_m_s2
    x = xs * sc.s_x
    h = problem.step_s
    if problem.objective == "fuel-l1":
        dv = h * np.abs(u).sum()
    else:
        dv = h * np.linalg.norm(u, axis=1).sum()
    return ConvexSolution("optimal", float(scaled_cost * sc.cost_scale), float(dv), u, x,
                          solve_time, build_time, solver, message)


def _not_solved(status: str, solve_time: float, build_time: float, solver: str,
                message: str) -> ConvexSolution:
    return ConvexSolution(status, float("nan"), float("nan"), None, None, solve_time,
                          build_time, solver, message)


def _require(problem: ConvexProblem, objectives: tuple[str, ...], limits: tuple[str, ...],
             solver: str) -> None:
    if problem.objective not in objectives or problem.limit not in limits:
        raise ValueError(
            f"{solver} handles objective in {objectives} with limit in {limits}; got "
            f"objective={problem.objective!r}, limit={problem.limit!r} (use solve_cvxpy)")


# --------------------------------------------------------------------------------------------
# scipy / HiGHS
# --------------------------------------------------------------------------------------------


#: Message prefix when HiGHS is re-run with its interior-point method. The HiGHS bundled with
#: scipy 1.17 and casadi 3.8 (1.13) sometimes stops its dual simplex at iteration 0 with model
#: status "Not Set" when the matrix holds entries near its small-value threshold (CW with
#: n ~ 1e-9, where the Coriolis entries of Phi are ~1e-9); HiGHS 1.16 (highspy) solves the same
#: LPs, and so does the bundled interior-point method (with crossover).
_RETRY = "HiGHS dual simplex returned no model status"


def solve_scipy_highs(problem: ConvexProblem) -> ConvexSolution:
    r"""Fuel-l1, per-axis limit, as a sparse LP in ``scipy.optimize.linprog`` (HiGHS).

    Variables: all node states and :math:`u = u^+ - u^-`, :math:`0 \le u^\pm \le u_{max}`;
    cost :math:`h \sum (u^+ + u^-)` (equal to the L1 fuel at the optimum, where
    :math:`u^+_{ki} u^-_{ki} = 0`); dynamics as sparse equalities; endpoints, waypoints and box
    as variable bounds. If HiGHS ends without a model status, the LP is solved once more with
    ``method="highs-ipm"`` (said in ``message``; both solves count in ``solve_time_s``).

    Raises:
        ValueError: objective other than fuel-l1 or a norm limit.
    """
    from scipy.optimize import linprog

    _require(problem, ("fuel-l1",), ("per-axis",), "solve_scipy_highs")
    t0 = time.perf_counter()
    N = problem.intervals
    sc = _scale(problem)
    rows, cols, vals, n_var = _sparse_dynamics(problem, sc, split=True)
    a_eq = scipy.sparse.csc_matrix((vals, (rows, cols)), shape=(6 * N, n_var))
    n_x = 6 * (N + 1)
    c = np.zeros(n_var)
    c[n_x:] = sc.weight
    lb = np.concatenate([sc.lbx.ravel(), np.zeros(6 * N)])
    ub = np.concatenate([sc.ubx.ravel(), np.ones(6 * N)])
    bounds = np.column_stack([lb, ub])
    t1 = time.perf_counter()
    res = linprog(c, A_eq=a_eq, b_eq=np.zeros(6 * N), bounds=bounds, method="highs")
    message = res.message
    if res.status == 4:  # "numerical difficulties", which includes HiGHS' "Not Set"
        res = linprog(c, A_eq=a_eq, b_eq=np.zeros(6 * N), bounds=bounds, method="highs-ipm")
        message = f"{_RETRY} {message!r}; interior point: {res.message}"
    t2 = time.perf_counter()
    name = "scipy-highs"
    if res.status == 0:
        z = res.x
        xs = z[:n_x].reshape(N + 1, 6)
        w = z[n_x:n_x + 3 * N].reshape(N, 3) - z[n_x + 3 * N:].reshape(N, 3)
        return _solution(problem, sc, xs, w, res.fun, t2 - t1, t1 - t0, name, message)
    status = "infeasible" if res.status == 2 else "failed"
    return _not_solved(status, t2 - t1, t1 - t0, name, message)


# --------------------------------------------------------------------------------------------
# cvxpy
# --------------------------------------------------------------------------------------------

#: Clarabel tolerances used by :func:`solve_cvxpy` unless overridden: tighter than the defaults
#: (1e-8) so that LP optima agree with simplex (HiGHS) solutions to ~1e-9 relative.
CLARABEL_TIGHT = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


def solve_cvxpy(problem: ConvexProblem, solver: str = "CLARABEL", formulation: str = "auto",
                **solver_options) -> ConvexSolution:
    r"""Any objective and limit through cvxpy: fuel-l1 (LP), fuel-l2 (SOCP), energy (QP).

    ``formulation="sparse"`` keeps every node state as a variable (like the OCP: banded
    dynamics equalities); ``"condensed"`` eliminates the states,
    :math:`x_k = \Phi^k x_0 + \sum_{j<k} \Phi^{k-1-j}\Gamma u_j`, keeping only the controls and
    dense rows for the constrained nodes (endpoint, waypoints, and every node when a box is
    given). ``"auto"`` (default) takes the condensed form without a box and the sparse form
    with one: measured on the CW V-bar case (Clarabel, N = 50-400) the condensed form is
    about 1.3-1.5x faster end to end without a box, while with a box its dense rows make it
    10-100x slower. The norm limit is a second-order cone per interval,
    :math:`\|u_k\| \le u_{max}`.
    ``solver_options`` go to ``cvxpy.Problem.solve``; for Clarabel the defaults are
    :data:`CLARABEL_TIGHT`. ``build_time_s`` includes cvxpy's compilation (canonicalization),
    ``solve_time_s`` is the solver's own reported time.
    """
    import cvxpy as cp

    if formulation not in ("auto", "sparse", "condensed"):
        raise ValueError(
            f"formulation must be 'auto', 'sparse' or 'condensed'; got {formulation!r}")
    if formulation == "auto":
        formulation = "sparse" if problem.box is not None else "condensed"
    if solver.upper() == "CLARABEL":
        solver_options = {**CLARABEL_TIGHT, **solver_options}
    t0 = time.perf_counter()
    N = problem.intervals
    sc = _scale(problem)
    w = cp.Variable((N, 3), name="w")
    cons = []
    if formulation == "sparse":
        xs = cp.Variable((N + 1, 6), name="xs")
        cons.append(xs[1:] == xs[:-1] @ sc.phi.T + w @ sc.gamma.T)
        fixed = np.isfinite(sc.lbx) & (sc.lbx == sc.ubx)
        cons.append(xs[fixed] == sc.lbx[fixed])
        lower = np.isfinite(sc.lbx) & ~fixed
        upper = np.isfinite(sc.ubx) & ~fixed
        if lower.any():
            cons.append(xs[lower] >= sc.lbx[lower])
        if upper.any():
            cons.append(xs[upper] <= sc.ubx[upper])
    else:
        xs_free, m_all = _condensed(sc, N)
        # x_k (flattened 6(N+1)) = xs_free + m_all @ vec(w), rows for constrained entries only
        lbx, ubx = sc.lbx.ravel(), sc.ubx.ravel()
        fixed = np.isfinite(lbx) & (lbx == ubx)
        fixed[:6] = False  # node 0 holds by construction
        lower = np.isfinite(lbx) & ~fixed
        upper = np.isfinite(ubx) & ~fixed
        lower[:6] = upper[:6] = False
        wv = cp.vec(w, order="C")
        cons.append(m_all[fixed] @ wv == lbx[fixed] - xs_free[fixed])
        if lower.any():
            cons.append(m_all[lower] @ wv >= lbx[lower] - xs_free[lower])
        if upper.any():
            cons.append(m_all[upper] @ wv <= ubx[upper] - xs_free[upper])
        xs = None
    if problem.limit == "per-axis":
        cons.append(cp.abs(w) <= 1.0)
    else:
        cons.append(cp.norm(w, 2, axis=1) <= 1.0)
    if problem.objective == "fuel-l1":
        cost = sc.weight * cp.sum(cp.abs(w))
    elif problem.objective == "fuel-l2":
        cost = sc.weight * cp.sum(cp.norm(w, 2, axis=1))
    else:
        cost = sc.weight * cp.sum_squares(w)
    prob = cp.Problem(cp.Minimize(cost), cons)
    t1 = time.perf_counter()
    name = f"cvxpy-{solver.lower()}"
    try:
        prob.solve(solver=solver, **solver_options)
    except cp.error.SolverError as exc:
        t2 = time.perf_counter()
        return _not_solved("failed", t2 - t1, t1 - t0, name, str(exc))
    t2 = time.perf_counter()
    stats_time = prob.solver_stats.solve_time if prob.solver_stats is not None else None
    solve_time = stats_time if stats_time is not None else t2 - t1 - prob.compilation_time
    build_time = t1 - t0 + prob.compilation_time
    if prob.status == cp.OPTIMAL:
        w_val = np.asarray(w.value)
        if xs is not None:
            xs_val = np.asarray(xs.value)
        else:
            xs_val = (xs_free + m_all @ w_val.ravel()).reshape(N + 1, 6)
        return _solution(problem, sc, xs_val, w_val, prob.value, solve_time, build_time, name,
                         f"{prob.status} ({formulation})")
    status = "infeasible" if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) \
        else "failed"
    return _not_solved(status, solve_time, build_time, name, f"{prob.status} ({formulation})")


def _condensed(sc: _Scaled, N: int) -> tuple[np.ndarray, np.ndarray]:
    """Free response (6(N+1),) and the dense lower block-triangular map of vec(w) (row-major
    (N, 3)) to all node states, in scaled variables."""
    powers = [np.eye(6)]
    for _ in range(N):
        powers.append(sc.phi @ powers[-1])
    free = np.concatenate([p @ sc.lbx[0] for p in powers])
    blocks = np.array([p @ sc.gamma for p in powers[:N]])  # (N, 6, 3): Phi^j Gamma
    m = np.zeros((N + 1, 6, N, 3))
    k, j = np.tril_indices(N + 1, -1)  # node k > interval j
    m[k, :, j, :] = blocks[k - 1 - j]
    m = m.reshape(6 * (N + 1), 3 * N)
    return free, m


# --------------------------------------------------------------------------------------------
# casadi conic
# --------------------------------------------------------------------------------------------


def solve_casadi_conic(problem: ConvexProblem, solver: str = "highs",
                       solver_options: dict | None = None) -> ConvexSolution:
    r"""Fuel-l1 (LP) or energy (QP), per-axis limit, through ``casadi.conic``.

    The LP is :func:`solve_scipy_highs`' (split control :math:`u = u^+ - u^-`); the QP has the
    control itself as variable and a diagonal Hessian on it. Matrices are built as sparse
    ``casadi.DM`` from triplets (no symbolic expressions), so ``build_time_s`` is the
    discretization, the assembly and the creation of the conic solver. ``solver_options`` are
    merged over the defaults that silence HiGHS (a ``"highs"`` dict key by key).

    Two HiGHS (1.13, as bundled with casadi 3.8) weaknesses are handled, each said in
    ``message`` and each extra solve counted in ``solve_time_s``: an LP that ends without a
    model status is solved once more with HiGHS' interior-point method; a QP that ends without
    one is checked for feasibility by the fuel-l1 LP with the same constraints (HiGHS' QP
    solver reports "Solve error" rather than infeasibility, and a zero-cost LP sometimes
    "Unknown").

    Raises:
        ValueError: fuel-l2 (an SOCP) or a norm limit.
    """
    _require(problem, ("fuel-l1", "energy"), ("per-axis",), "solve_casadi_conic")
    t0 = time.perf_counter()
    N = problem.intervals
    n_x = 6 * (N + 1)
    sc = _scale(problem)
    split = problem.objective == "fuel-l1"
    rows, cols, vals, n_var = _sparse_dynamics(problem, sc, split=split)
    a_dm = ca.DM.triplet(rows.tolist(), cols.tolist(), ca.DM(vals), 6 * N, n_var)
    g = np.zeros(n_var)
    if split:
        g[n_x:] = sc.weight
        h_dm = ca.DM(n_var, n_var)
        lbw, ubw = np.zeros(6 * N), np.ones(6 * N)
    else:
        idx = list(range(n_x, n_var))
        h_dm = ca.DM.triplet(idx, idx, ca.DM(np.full(3 * N, 2.0 * sc.weight)), n_var, n_var)
        lbw, ubw = -np.ones(3 * N), np.ones(3 * N)
    opts: dict = {"error_on_fail": False}
    if solver == "highs":
        # Silenced through log_to_console, not output_flag: with output_flag False, HiGHS 1.13
        # reported some infeasible LPs (zero cost) as "Unknown" instead of "Infeasible".
        opts["highs"] = {"output_flag": True, "log_to_console": False}
    for key, value in (solver_options or {}).items():
        if key == "highs" and "highs" in opts:
            opts["highs"] = {**opts["highs"], **value}
        else:
            opts[key] = value
    fname = "rvd_convex_" + problem.objective.replace("-", "_")
    conic = ca.conic(fname, solver, {"h": h_dm.sparsity(), "a": a_dm.sparsity()}, opts)
    args = {
        "h": h_dm, "g": g, "a": a_dm, "lba": 0.0, "uba": 0.0,
        "lbx": np.concatenate([sc.lbx.ravel(), lbw]),
        "ubx": np.concatenate([sc.ubx.ravel(), ubw]),
    }
    t1 = time.perf_counter()
    out = conic(**args)
    stats = conic.stats()
    message = str(stats.get("return_status", ""))
    no_status = (solver == "highs" and not stats.get("success", False)
                 and message in ("Not Set", "Unknown"))
    feasibility_status = None
    if no_status and split:
        retry_opts = {**opts, "highs": {**opts.get("highs", {}), "solver": "ipm"}}
        conic = ca.conic(fname, solver, {"h": h_dm.sparsity(), "a": a_dm.sparsity()},
                         retry_opts)
        out = conic(**args)
        stats = conic.stats()
        message = f"{_RETRY} ({message}); interior point: {stats['return_status']}"
    elif no_status:
        lp = solve_casadi_conic(dataclasses.replace(problem, objective="fuel-l1"), solver,
                                solver_options)
        feasibility_status = lp.status
        message = (f"HiGHS QP solver returned no model status ({message}); the fuel-l1 LP "
                   f"with the same constraints: {lp.status} ({lp.message})")
    t2 = time.perf_counter()
    name = f"casadi-{solver}"
    if stats.get("success", False):
        z = np.asarray(out["x"]).ravel()
        xs = z[:n_x].reshape(N + 1, 6)
        if split:
            w = z[n_x:n_x + 3 * N].reshape(N, 3) - z[n_x + 3 * N:].reshape(N, 3)
        else:
            w = z[n_x:].reshape(N, 3)
        return _solution(problem, sc, xs, w, float(out["cost"]), t2 - t1, t1 - t0, name,
                         message)
    unified = str(stats.get("unified_return_status", ""))
    if feasibility_status is not None:
        infeasible = feasibility_status == "infeasible"
    else:
        infeasible = "infeasible" in message.lower() or "INFEASIBLE" in unified
    if unified and feasibility_status is None:
        message = f"{message} ({unified})"
    return _not_solved("infeasible" if infeasible else "failed", t2 - t1, t1 - t0, name,
                       message)
