r"""The convex oracle (tests/oracles/convex.py) and rvd's CW matrices against independent truths.

Truths used (none comes from the module's own output):

* CVODES propagation of CW (:func:`rvd.integrators.propagate`) for the exact zero-order hold,
  and the textbook closed-form CW transition matrix (Vallado 2013, Eq. 6-66 form, mapped into
  Henderson's LVLH) for :math:`\Phi`.
* Henderson (2.20) written out by hand for :func:`rvd.dynamics.relative_motion.cw_matrices`.
* Three solvers (HiGHS simplex through scipy and casadi, Clarabel interior point through cvxpy)
  on the same LP.
* Double integrator (the :math:`n \to 0` limit), rest to rest over ``D`` in ``T`` with
  :math:`|a| \le a_{max}`, minimum :math:`\int |a|\,dt`: bang-coast-bang. Accelerating for
  :math:`t_1` to the coast speed :math:`v_c = a t_1` and braking for :math:`t_1` covers
  :math:`D = a t_1^2 + v_c (T - 2 t_1) = a t_1 T - a t_1^2`, so
  :math:`t_1 = (T - \sqrt{T^2 - 4D/a})/2` (the smaller root; feasible iff :math:`aT^2 \ge 4D`),
  :math:`v_c = (aT - \sqrt{a^2T^2 - 4aD})/2` and :math:`\Delta v^* = 2 v_c`. It is optimal
  because the fuel is at least twice the peak speed, and no profile with
  :math:`|a| \le a_{max}` reaching a lower peak speed covers ``D`` in ``T``.
  The ZOH optimum on N intervals is bracketed: below by :math:`\Delta v^*` (a piecewise-constant
  control is an admissible continuous one, and the discretization is exact) and above by
  :math:`\Delta v^* + a h^2 / (2(T - 2t_1 - 2h))`: replacing the optimal control by its interval
  averages keeps the final velocity and the fuel and moves the final position by at most
  :math:`a h^2/8` in each of the two switching intervals; moving that :math:`a h^2/4` back with
  a coast-speed change between two coast intervals costs :math:`2 (a h^2/4) / (T - 2t_1 - 2h)`.
  With a small CW :math:`n`, the Coriolis term :math:`\ddot z = -2n\dot x` leaves
  :math:`\dot z(T) = -2nD` to cancel, which costs exactly :math:`2nD` of z-fuel (one burn at
  :math:`T/2` also cancels :math:`z(T) = -nDT`), up to :math:`O(n^2)` terms.
* The CW two-impulse transfer, checked by CVODES; its optimality among impulsive transfers by
  the primer vector (Lion & Handelsman 1968: :math:`\|p(t)\| \le 1` on :math:`[0, T]`), which
  makes it a lower bound for the finite-burn L2 optimum.
* The discrete minimum-energy control in closed form (minimum-norm solution of
  :math:`\sum_k \Phi^{N-1-k}\Gamma u_k = x_f - \Phi^N x_0`), with :math:`\Phi` from the
  closed-form STM and :math:`\Gamma` from CVODES.
"""

from __future__ import annotations

import numpy as np
import pytest
from references import cw_stm_closed_form
from scipy.linalg import expm

from rvd.dynamics import relative_motion as rm
from rvd.integrators import propagate
from tests.oracles import convex as cv

# Test-case numbers (not library constants): the V-bar approach of the issue, 400 km circular.
MU = 3.986004418e14
R_ORBIT = 6378136.3 + 400e3
N_MEAN = np.sqrt(MU / R_ORBIT**3)
X0_VBAR = np.array([-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0])
XF_VBAR = np.array([-10.0, 0.0, 0.0, 0.0, 0.0, 0.0])
T_VBAR = 2700.0
UMAX_VBAR = 0.005


def vbar(intervals=100, umax=UMAX_VBAR, limit="per-axis", objective="fuel-l1", **kw):
    return cv.ConvexProblem.cw(N_MEAN, T_VBAR, intervals, X0_VBAR, XF_VBAR, umax, limit,
                               objective, **kw)


def cw_hand(n):
    """Henderson (2.20) written out: x'' = 2n z' + ax, y'' = -n^2 y + ay,
    z'' = 3n^2 z - 2n x' + az."""
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 5] = 2 * n
    A[4, 1] = -n * n
    A[5, 2] = 3 * n * n
    A[5, 3] = -2 * n
    B = np.vstack([np.zeros((3, 3)), np.eye(3)])
    return A, B


def assert_consistent(problem, sol, rtol_state=1e-7):
    """The returned controls really solve the problem: CVODES propagation of u from x0 passes
    the nodes and the waypoints and ends at xf; bounds hold; objective and delta-v recomputed."""
    assert sol.status == "optimal", sol.message
    N, h = problem.intervals, problem.step_s
    assert sol.u.shape == (N, 3) and sol.x.shape == (N + 1, 6)
    xs = propagate(rm.cw_autonomous_function(), problem.x0, np.linspace(0, problem.duration_s,
                   N + 1), u=sol.u, p=[N_MEAN], rtol=1e-12, atol=1e-10)
    scale = np.abs(xs).max()
    # rtol_state: solver equality/feasibility tolerance (scaled ~1e-9) times the state scale
    assert np.abs(xs - sol.x).max() <= rtol_state * scale
    assert np.abs(xs[-1] - problem.xf).max() <= rtol_state * scale
    for k, r, v in problem.waypoints:
        assert np.abs(xs[k, :3] - r).max() <= rtol_state * scale
        if v is not None:
            assert np.abs(xs[k, 3:] - v).max() <= rtol_state * scale
    umax = problem.max_accel_m_s2
    # 1e-7 of u_max: solver bound tolerance in scaled controls (|w| <= 1)
    if problem.limit == "per-axis":
        assert np.abs(sol.u).max() <= umax * (1 + 1e-7)
    else:
        assert np.linalg.norm(sol.u, axis=1).max() <= umax * (1 + 1e-7)
    cost = {"fuel-l1": h * np.abs(sol.u).sum(),
            "fuel-l2": h * np.linalg.norm(sol.u, axis=1).sum(),
            "energy": h * (sol.u**2).sum()}[problem.objective]
    # 1e-7: the reported optimum and the cost of the returned point differ by the solver's
    # optimality/feasibility tolerance only
    assert sol.objective == pytest.approx(cost, rel=1e-7)
    l_norm = 1 if problem.objective == "fuel-l1" else 2
    dv = h * np.linalg.norm(sol.u, ord=l_norm, axis=1).sum()
    assert sol.delta_v_m_s == pytest.approx(dv, rel=1e-12)  # same sum, rounding only
    assert sol.solve_time_s > 0 and sol.build_time_s > 0


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("h", [27.0, 600.0])
def test_zoh_discretization_matches_cvodes(h):
    A, B = rm.cw_matrices(N_MEAN)
    phi, gamma = cv.zoh_discretization(A, B, h)
    rng = np.random.default_rng(3)
    f = rm.cw_autonomous_function()
    for _ in range(3):
        x0 = rng.normal(size=6) * [1e3, 1e3, 1e3, 1.0, 1.0, 1.0]
        u = rng.normal(size=3) * 1e-2
        x_cvodes = propagate(f, x0, [0.0, h], u=u, p=[N_MEAN], rtol=1e-13, atol=1e-12)[-1]
        # 1e-10 relative: CVODES at rtol 1e-13 over one interval, expm to ~1e-14
        assert np.abs(phi @ x0 + gamma @ u - x_cvodes).max() <= 1e-10 * np.abs(x_cvodes).max()


def test_zoh_phi_matches_closed_form_cw_stm_and_flipped_coriolis_fails():
    A, B = rm.cw_matrices(N_MEAN)
    h = 900.0
    phi, _ = cv.zoh_discretization(A, B, h)
    ref = cw_stm_closed_form(N_MEAN, h)
    # 1e-12 relative: expm of a 7x7 with |A h| ~ 1 against a closed form, both near round-off
    assert np.abs(phi - ref).max() <= 1e-12 * np.abs(ref).max()
    A_flip = A.copy()
    A_flip[3, 5], A_flip[5, 3] = -A[3, 5], -A[5, 3]
    phi_flip, _ = cv.zoh_discretization(A_flip, B, h)
    assert np.abs(phi_flip - ref).max() > 1e-3 * np.abs(ref).max()


def test_cw_matrices_match_henderson_2_20_and_flipped_coriolis_differs():
    A, B = rm.cw_matrices(N_MEAN)
    A_ref, B_ref = cw_hand(N_MEAN)
    # exact up to rounding: the Jacobian entries are the products 2n, n*n, 3*n*n themselves
    np.testing.assert_allclose(A, A_ref, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(B, B_ref)
    A_flip = A_ref.copy()
    A_flip[3, 5], A_flip[5, 3] = -A_flip[3, 5], -A_flip[5, 3]
    assert np.abs(A - A_flip).max() == pytest.approx(4 * N_MEAN, rel=1e-15)


def test_zoh_discretization_rejects_bad_input():
    A, B = cw_hand(N_MEAN)
    with pytest.raises(ValueError, match="h must be"):
        cv.zoh_discretization(A, B, 0.0)
    with pytest.raises(ValueError, match="B must have"):
        cv.zoh_discretization(A, B[:5], 1.0)


# --------------------------------------------------------------------------------------------
# LP: three solvers on the same problem
# --------------------------------------------------------------------------------------------


def test_fuel_l1_lp_agrees_across_scipy_cvxpy_casadi_on_vbar():
    p = vbar()
    sols = [cv.solve_scipy_highs(p), cv.solve_casadi_conic(p),
            cv.solve_cvxpy(p, formulation="sparse"), cv.solve_cvxpy(p, formulation="condensed")]
    for sol in sols:
        assert_consistent(p, sol)
    ref = sols[0].objective
    for sol in sols[1:]:
        # 1e-7 relative: the requirement; simplex is exact to ~1e-12, Clarabel's gap
        # tolerance is 1e-10
        assert sol.objective == pytest.approx(ref, rel=1e-7), sol.solver


def test_waypoints_and_box_are_honoured_by_every_solver():
    box = ([-1100.0, -1.0, -30.0, -2.0, -2.0, -2.0], [0.0, 1.0, 30.0, 2.0, 2.0, 2.0])
    A, B = rm.cw_matrices(N_MEAN)
    p = cv.ConvexProblem(A, B, T_VBAR, 30, X0_VBAR, XF_VBAR, UMAX_VBAR, "per-axis", "fuel-l1",
                         waypoints=((10, [-700.0, 0.0, 10.0], None),
                                    (20, [-300.0, 0.0, 0.0], [0.2, 0.0, 0.0])),
                         box=box)
    sols = [cv.solve_scipy_highs(p), cv.solve_casadi_conic(p), cv.solve_cvxpy(p),
            cv.solve_cvxpy(p, formulation="condensed")]
    for sol in sols:
        assert_consistent(p, sol)
        # 1e-6 of the box size: solver bound tolerance on the scaled states
        assert np.all(sol.x >= np.array(box[0]) - 1e-6 * 1100)
        assert np.all(sol.x <= np.array(box[1]) + 1e-6 * 1100)
        # 1e-7: as in the V-bar agreement test
        assert sol.objective == pytest.approx(sols[0].objective, rel=1e-7), sol.solver
    # the box is active: without it the optimum is strictly cheaper
    free = cv.ConvexProblem(A, B, T_VBAR, 30, X0_VBAR, XF_VBAR, UMAX_VBAR, "per-axis",
                            "fuel-l1", waypoints=p.waypoints)
    assert cv.solve_scipy_highs(free).objective < sols[0].objective * (1 - 1e-3)


# --------------------------------------------------------------------------------------------
# Double-integrator limit (n -> 0): bang-coast-bang
# --------------------------------------------------------------------------------------------

D_DI, T_DI, A_DI = 100.0, 1000.0, 1e-3
N_TINY = 1e-9


def test_fuel_l1_converges_to_bang_coast_bang_in_the_double_integrator_limit():
    v_c = (A_DI * T_DI - np.sqrt(A_DI**2 * T_DI**2 - 4 * A_DI * D_DI)) / 2
    t1 = v_c / A_DI
    dv_star = 2 * v_c
    coriolis = 2 * N_TINY * D_DI  # z-fuel to cancel zdot(T) = -2 n D
    previous = np.inf
    for N in (10, 20, 40, 80, 160, 320):
        h = T_DI / N
        sols = {}
        for n in (0.0, N_TINY):
            p = cv.ConvexProblem.cw(n, T_DI, N, [-D_DI, 0, 0, 0, 0, 0], np.zeros(6), A_DI,
                                    "per-axis", "fuel-l1")
            sols[n] = cv.solve_scipy_highs(p)
            assert sols[n].status == "optimal", sols[n].message
        dv0, dv = sols[0.0].delta_v_m_s, sols[N_TINY].delta_v_m_s
        upper = dv_star + A_DI * h**2 / (2 * (T_DI - 2 * t1 - 2 * h))
        # 1e-10 relative: HiGHS vertex solutions are exact to ~1e-12; the bracket is rigorous
        assert dv_star * (1 - 1e-10) <= dv0 <= upper * (1 + 1e-10), N
        # nested grids: the N/2 solution is feasible on N (1e-10: as above)
        assert dv0 <= previous * (1 + 1e-10)
        previous = dv0
        # the CW coupling at n = 1e-9 adds 2 n D = 2e-7 m/s; O(n^2) terms are ~1e-13, so 1e-2
        # of it leaves room for 1e-8-relative solver error only
        assert dv - dv0 == pytest.approx(coriolis, rel=1e-2), N
    # the bracket's width falls as h^2, so it is also the convergence test: at N = 320 it pins
    # the ZOH optimum within 3e-5 relative of the continuous one
    assert (upper - dv_star) / dv_star < 3e-5


# --------------------------------------------------------------------------------------------
# Infeasible problems
# --------------------------------------------------------------------------------------------


def test_tiny_thrust_bound_is_reported_infeasible_by_every_solver():
    umax = 1e-5
    # premise: from x0 (an equilibrium) the control can move the final position by at most
    # sqrt(3) u_max int_0^T ||Phi_rv(s)|| ds; that is well short of the 990 m needed
    s = np.linspace(0.0, T_VBAR, 4001)
    norms = [np.linalg.norm(cw_stm_closed_form(N_MEAN, si)[:3, 3:], 2) for si in s]
    reach = np.sqrt(3) * umax * np.trapezoid(norms, s)
    assert reach < 0.5 * 990.0  # factor 2 margin covers the trapezoid error many times over
    cases = [
        (cv.solve_scipy_highs, "per-axis", "fuel-l1"),
        (cv.solve_casadi_conic, "per-axis", "fuel-l1"),
        (cv.solve_casadi_conic, "per-axis", "energy"),
        (cv.solve_cvxpy, "per-axis", "fuel-l1"),
        (cv.solve_cvxpy, "norm", "fuel-l2"),
        (cv.solve_cvxpy, "per-axis", "energy"),
    ]
    for solve, limit, objective in cases:
        sol = solve(vbar(umax=umax, limit=limit, objective=objective))
        assert sol.status == "infeasible", (sol.solver, objective, sol.message)
        assert sol.u is None and sol.x is None and np.isnan(sol.objective)
        assert sol.message


def test_solvers_refuse_problems_they_cannot_state():
    with pytest.raises(ValueError, match="solve_scipy_highs"):
        cv.solve_scipy_highs(vbar(objective="fuel-l2"))
    with pytest.raises(ValueError, match="solve_scipy_highs"):
        cv.solve_scipy_highs(vbar(limit="norm"))
    with pytest.raises(ValueError, match="solve_casadi_conic"):
        cv.solve_casadi_conic(vbar(objective="fuel-l2"))
    with pytest.raises(ValueError, match="solve_casadi_conic"):
        cv.solve_casadi_conic(vbar(limit="norm", objective="energy"))


def test_problem_validation():
    with pytest.raises(ValueError, match="node index"):
        vbar(waypoints=((100, [0, 0, 0], None),))
    with pytest.raises(ValueError, match="limit"):
        vbar(limit="box")
    with pytest.raises(ValueError, match="outside the box"):
        A, B = cw_hand(N_MEAN)
        cv.ConvexProblem(A, B, T_VBAR, 10, X0_VBAR, XF_VBAR, UMAX_VBAR, "per-axis", "fuel-l1",
                         box=([-500.0] * 6, [500.0] * 6))


# --------------------------------------------------------------------------------------------
# SOCP and QP
# --------------------------------------------------------------------------------------------


def test_energy_qp_equals_closed_form_minimum_norm_control():
    N = 60
    h = T_VBAR / N
    umax = 1.0  # far above the unconstrained optimum (checked below), so the bound is inactive
    phi = cw_stm_closed_form(N_MEAN, h)
    f = rm.cw_autonomous_function()
    gamma = np.column_stack([propagate(f, np.zeros(6), [0.0, h], u=np.eye(3)[i], p=[N_MEAN],
                                       rtol=1e-13, atol=1e-14)[-1] for i in range(3)])
    G = np.hstack([np.linalg.matrix_power(phi, N - 1 - k) @ gamma for k in range(N)])
    d = XF_VBAR - np.linalg.matrix_power(phi, N) @ X0_VBAR
    u_star = G.T @ np.linalg.solve(G @ G.T, d)
    j_star = h * u_star @ u_star
    assert np.abs(u_star).max() < 0.01 * umax
    p = vbar(intervals=N, umax=umax, objective="energy")
    for sol in (cv.solve_casadi_conic(p), cv.solve_cvxpy(p), cv.solve_cvxpy(p, "CLARABEL",
                                                                             "sparse")):
        assert_consistent(p, sol)
        # 1e-9 relative: Gamma from CVODES (rtol 1e-13) and cond(G G^T) ~ 1e8 leave the closed
        # form ~1e-12 accurate; HiGHS' QP stops at a 1e-7 (scaled) gradient tolerance, which
        # is second order (~1e-12) in the minimum
        assert sol.objective == pytest.approx(j_star, rel=1e-9), sol.solver
        # 1e-5 of the peak control: the same 1e-7 gradient tolerance, first order in the
        # minimiser, with a factor 100 for the Hessian's scaling
        assert np.abs(sol.u.ravel() - u_star).max() <= 1e-5 * np.abs(u_star).max()


def test_fuel_l2_socp_is_between_its_bounds():
    l1 = cv.solve_scipy_highs(vbar())
    l2_box = cv.solve_cvxpy(vbar(objective="fuel-l2"))
    l2_ball = cv.solve_cvxpy(vbar(limit="norm", objective="fuel-l2"))
    assert_consistent(vbar(objective="fuel-l2"), l2_box)
    assert_consistent(vbar(limit="norm", objective="fuel-l2"), l2_ball)
    # ||u||_2 <= ||u||_1 at every point, and the ball is inside the box (1e-9: solver gaps)
    assert l2_box.objective <= l1.objective * (1 + 1e-9)
    assert l2_box.objective <= l2_ball.objective * (1 + 1e-9)


# --------------------------------------------------------------------------------------------
# Impulsive limit
# --------------------------------------------------------------------------------------------


def primer_max(n, T, dv1, dv2, samples=2001):
    """max_t ||p(t)|| of the two-impulse primer: lambda(t) = expm(-A^T t) lambda_0, p = lambda_v,
    with p(0) = dv1/|dv1| and p(T) = dv2/|dv2| fixing lambda_0 (hand-written A)."""
    A, _ = cw_hand(n)
    M = np.vstack([np.eye(6)[3:], expm(-A.T * T)[3:]])
    lam0 = np.linalg.solve(M, np.concatenate([dv1 / np.linalg.norm(dv1),
                                              dv2 / np.linalg.norm(dv2)]))
    step = expm(-A.T * (T / (samples - 1)))  # one step, iterated: lambda(t_k) = step^k lam0
    lam, peak = lam0, np.linalg.norm(lam0[3:])
    for _ in range(samples - 1):
        lam = step @ lam
        peak = max(peak, np.linalg.norm(lam[3:]))
    return peak


def test_impulsive_two_burn_reaches_xf():
    f = rm.cw_autonomous_function()
    cases = [(X0_VBAR, XF_VBAR, T_VBAR),
             (np.array([-2000.0, 30.0, 150.0, 0.5, -0.02, 0.1]),
              np.array([-50.0, 0.0, 0.0, 0.05, 0.0, 0.0]), 1500.0)]
    for x0, xf, T in cases:
        dv1, dv2 = cv.impulsive_two_burn_cw(N_MEAN, T, x0, xf)
        x_start = x0 + np.concatenate([np.zeros(3), dv1])
        x_end = propagate(f, x_start, [0.0, T], p=[N_MEAN], rtol=1e-13, atol=1e-12)[-1]
        # 1e-9 relative: CVODES at rtol 1e-13 over half an orbit
        scale = np.abs(x0).max()
        assert np.abs(x_end[:3] - xf[:3]).max() <= 1e-9 * scale
        assert np.abs(x_end[3:] + dv2 - xf[3:]).max() <= 1e-9 * scale / T


def test_impulsive_two_burn_is_singular_after_one_orbit():
    with pytest.raises(ValueError, match="no unique two-burn"):
        cv.impulsive_two_burn_cw(N_MEAN, 2 * np.pi / N_MEAN, X0_VBAR, XF_VBAR)


def test_finite_burn_l2_optimum_approaches_the_impulsive_cost_from_above():
    dv1, dv2 = cv.impulsive_two_burn_cw(N_MEAN, T_VBAR, X0_VBAR, XF_VBAR)
    impulsive = np.linalg.norm(dv1) + np.linalg.norm(dv2)
    # premise: the primer stays in the unit ball, so two end burns are the optimal impulsive
    # transfer (1e-9: the primer equals 1 at both ends up to round-off)
    assert primer_max(N_MEAN, T_VBAR, dv1, dv2) <= 1 + 1e-9
    gaps = []
    for umax, N in ((0.005, 100), (0.05, 200), (0.5, 400)):
        p = vbar(intervals=N, umax=umax, limit="norm", objective="fuel-l2")
        sol = cv.solve_cvxpy(p)
        assert_consistent(p, sol)
        # 1e-8: Clarabel's gap tolerance; the inequality itself is rigorous
        assert sol.objective >= impulsive * (1 - 1e-8)
        # upper bound: two single-interval burns, in the first and the last interval, that
        # meet xf exactly (6 equations, 6 unknowns); feasible when within u_max
        phi, gamma = cv.zoh_discretization(*cw_hand(N_MEAN), p.step_s)
        M = np.hstack([np.linalg.matrix_power(phi, N - 1) @ gamma, gamma])
        u_ends = np.linalg.solve(M, XF_VBAR - np.linalg.matrix_power(phi, N) @ X0_VBAR)
        upper = p.step_s * (np.linalg.norm(u_ends[:3]) + np.linalg.norm(u_ends[3:]))
        if umax >= 0.05:  # the end burns fit the norm bound from here on
            assert max(np.linalg.norm(u_ends[:3]), np.linalg.norm(u_ends[3:])) <= umax
            assert sol.objective <= upper * (1 + 1e-8)  # 1e-8: as above
        gaps.append(sol.objective / impulsive - 1)
    assert gaps[0] > gaps[1] > gaps[2]
    # the last bracket, impulsive <= optimum <= end-burn bound, pins the optimum within 1 %
    assert upper / impulsive - 1 < 1e-2

