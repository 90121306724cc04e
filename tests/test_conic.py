r"""Second-order cones on NLPBuilder and the Clarabel back-end (rvd.transcription.conic).

Truths used (none comes from rvd's own output):

* The distance from a point :math:`c` to the line :math:`x_1 + x_2 = \gamma` in the plane,
  :math:`|c_1 + c_2 - \gamma| / \sqrt 2`, attained at :math:`c - (c_1 + c_2 - \gamma)/2\,(1, 1)`;
  by the envelope theorem its multiplier is :math:`-\partial J^*/\partial\gamma`.
* :math:`\min (x - a)^2` on a bound: the bound is active with multiplier
  :math:`-f'(x^*)` (CasADi's sign convention :math:`\nabla f + \lambda_x = 0`).
* The CW (Henderson (2.20)) L2 minimum-fuel transfer with exact zero-order hold, solved by
  an independent cvxpy formulation (tests/oracles/convex.py, its own discretization and
  scaling, Clarabel through cvxpy), and by IPOPT on the builder's smooth NLP form of the same
  cones (:math:`\sigma^2 - a\cdot a \ge 0`).
* Infeasibility by construction (:math:`\|x\| \le t \le 1` with :math:`x_1 = 2`) and
  unboundedness (:math:`\min x_1` over the cone).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from rvd.dynamics.relative_motion import cw_xdot
from rvd.errors import InputError
from rvd.transcription import NLPBuilder, NLPSolveError, transcribe
from rvd.transcription.solvers import SOLVER_TYPES, Clarabel, Ipopt
from tests.oracles.convex import ConvexProblem, solve_cvxpy

# Test-case numbers (not library constants): a 1 km V-bar approach with an out-of-plane and a
# radial offset, LEO mean motion (about 400 km altitude), 2 mm/s^2 thrust limit.
N_MEAN = 1.13e-3  # [rad/s]
DURATION = 3000.0  # [s]
INTERVALS = 40
A_MAX = 2e-3  # [m/s^2]
X0 = np.array([-1000.0, 50.0, 200.0, 0.0, 0.0, 0.0])
XF = np.array([-100.0, 0.0, 0.0, 0.0, 0.0, 0.0])
RANGE = 1000.0  # [m] position scale of the transcription


# --------------------------------------------------------------------------------------------
# (a) A tiny SOCP by hand, and the multiplier convention
# --------------------------------------------------------------------------------------------


def _distance_to_line(sym=ca.SX, gamma: float = 0.0) -> tuple[NLPBuilder, dict]:
    r"""min t  s.t.  ||(x1 - 1, x2 - 2)|| <= t,  x1 + x2 = gamma (a parameter); scaled
    variables and rows so that scaling bookkeeping is exercised."""
    b = NLPBuilder(sym)
    x = b.variable("x", 2, scale=[10.0, 0.5], stage=0)
    t = b.variable("t", 1, lb=0.0, scale=2.0, stage=0)
    gamma_p = b.parameter("gamma", value=gamma)
    d = ca.vertcat(x[0] - 1.0, x[1] - 2.0)
    b.second_order_cone(t, d, nlp_form=t**2 - ca.dot(d, d), group="distance", stage=0)
    b.constraint(x[0] + x[1] - gamma_p, group="line", stage=0, scale=3.0)
    b.minimize(t)
    return b, {"x": x, "t": t}


@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_tiny_socp_matches_closed_form(sym):
    b, e = _distance_to_line(sym)
    sol = b.solver("clarabel").solve()
    assert sol.success and sol.return_status == "Solved"
    # Clarabel's gap tolerances are 1e-9: the optimum to 1e-8
    assert sol.f == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-8)
    assert b.value(e["x"], sol.w) == pytest.approx([-0.5, 0.5], abs=1e-8)
    assert b.value(e["t"], sol.w) == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-8)
    # multiplier of the equality row: -dJ*/dgamma = 1/sqrt(2) physical; the row is scaled by
    # 3 (g = c / 3), so the solver's multiplier is 3 / sqrt(2); the cone row's is zero
    line = [i for i, r in enumerate(b.rows()) if r.group == "line"]
    assert sol.lam_g[line] == pytest.approx([3.0 / math.sqrt(2.0)], rel=1e-6)
    cone = [i for i, r in enumerate(b.rows()) if r.group == "distance"]
    assert sol.lam_g[cone] == pytest.approx([0.0])
    assert sol.stats["iter_count"] > 0 and sol.stats["success"]


def test_multiplier_signs_follow_casadi():
    r"""min (x-2)^2 + (y+2)^2 + (z-5)^2, x <= 1, y >= -1, z = 3 (scaled variables):
    lam_x = -df/dw = -s f'(x*) : +2 s_x, -2 s_y, +4 s_z."""
    b = NLPBuilder()
    x = b.variable("x", ub=1.0, scale=4.0, stage=0)
    y = b.variable("y", lb=-1.0, scale=0.5, stage=0)
    z = b.variable("z", lb=3.0, ub=3.0, stage=0)
    b.minimize((x - 2.0) ** 2 + (y + 2.0) ** 2 + (z - 5.0) ** 2)
    sol = b.solver("clarabel").solve()
    assert sol.success
    assert b.value(ca.vertcat(x, y, z), sol.w) == pytest.approx([1.0, -1.0, 3.0], abs=1e-8)
    assert sol.f == pytest.approx(1.0 + 1.0 + 4.0, rel=1e-8)
    assert sol.lam_x == pytest.approx([2.0 * 4.0, -2.0 * 0.5, 4.0], rel=1e-6)


def test_cone_rows_are_ordinary_rows_for_nlp_solvers():
    """second_order_cone adds exactly the row constraint(nlp_form, lb=0) adds: same rows,
    bounds, values and violations (what IPOPT and fatrop see is unchanged)."""
    def build(cone: bool) -> NLPBuilder:
        b = NLPBuilder()
        u = b.variable("u", 3, scale=2.0, stage=0)
        s = b.variable("s", lb=0.0, stage=1)
        b.constraint(u[0] - s, group="link", stage=1, time=1.0)
        form = s**2 - ca.dot(u, u)
        if cone:
            b.second_order_cone(s, u, nlp_form=form, group="norm", stage=0, time=0.5,
                                scale=4.0, cone_scale=2.0)
        else:
            b.constraint(form, lb=0.0, ub=math.inf, group="norm", stage=0, time=0.5,
                         scale=4.0)
        b.minimize(s)
        return b

    plain, coned = build(False), build(True)
    assert coned.rows() == plain.rows()
    for got, want in zip(coned.bounds(), plain.bounds(), strict=True):
        np.testing.assert_array_equal(got, want)
    w = np.array([0.3, -1.0, 2.0, 0.5])
    assert coned.violations(w) == plain.violations(w)
    assert coned.value(coned.nlp()["g"], w) == pytest.approx(plain.value(plain.nlp()["g"], w))
    (info,) = coned.cones()
    assert (info.row, info.group, info.stage, info.time, info.scale) == (0, "norm", 0, 0.5, 2.0)
    assert plain.cones() == []
    assert "clarabel" in SOLVER_TYPES


# --------------------------------------------------------------------------------------------
# (b) CW L2 minimum fuel: Clarabel against cvxpy and IPOPT
# --------------------------------------------------------------------------------------------


def _cw_sigma_function() -> ca.Function:
    """CW with the control (a_cmd_lvlh, sigma): sigma, the thrust-magnitude bound, does not
    enter the dynamics."""
    x = ca.SX.sym("x_ct_lvlh", 6)
    u = ca.SX.sym("a_sigma", 4)
    n = ca.SX.sym("n")
    return ca.Function("rvd_test_cw_sigma_xdot", [x, u, n], [cw_xdot(x, u[0:3], n)],
                       ["x_ct_lvlh", "a_sigma", "n"], ["xdot_ct_lvlh"])


def _l2_transfer(n: float = N_MEAN, a_max: float = A_MAX, xf=XF):
    r"""min sum_k h sigma_k  s.t.  CW exact-ZOH dynamics, x_0, x_N fixed,
    ||a_k|| <= sigma_k <= a_max (the mean motion and a_max are NLP parameters)."""
    b = NLPBuilder()
    n_p = b.parameter("n", value=n)
    a_max_p = b.parameter("a_max", value=a_max)
    v_scale = RANGE * N_MEAN
    traj = transcribe(b, _cw_sigma_function(), method="exact-zoh", N=INTERVALS, T=DURATION,
                      p=n_p, x_scale=[RANGE] * 3 + [v_scale] * 3, u_scale=[A_MAX] * 4,
                      x_initial=X0, x_final=xf, u_lb=[-math.inf] * 3 + [0.0])
    for k, u in enumerate(traj.U):
        a, sigma = u[0:3], u[3]
        b.second_order_cone(sigma, a, nlp_form=sigma**2 - ca.dot(a, a), group="thrust-norm",
                            stage=k, time=traj.t[k], scale=A_MAX**2, cone_scale=A_MAX)
        b.constraint(a_max_p - sigma, lb=0.0, ub=math.inf, group="thrust-limit", stage=k,
                     time=traj.t[k], scale=A_MAX)
    fuel = traj.quadrature(lambda x, u: u[3])
    b.minimize(fuel, scale=v_scale)
    return b, traj, fuel


def _nodes(b: NLPBuilder, traj, w) -> tuple[np.ndarray, np.ndarray]:
    X = np.array([b.value(x, w) for x in traj.X])
    U = np.array([b.value(u, w) for u in traj.U])
    return X, U


def test_cw_l2_fuel_matches_cvxpy_and_ipopt():
    b, traj, fuel = _l2_transfer()
    assert b.conic_issues() == []
    sol = b.solver(Clarabel()).solve()
    assert sol.success, sol.return_status
    X, U = _nodes(b, traj, sol.w)
    oracle = solve_cvxpy(ConvexProblem.cw(N_MEAN, DURATION, INTERVALS, X0, XF, A_MAX, "norm",
                                          "fuel-l2"))
    assert oracle.status == "optimal"
    # two interior-point solves with gap tolerances 1e-9 (Clarabel) / 1e-10 (cvxpy's)
    assert b.value(fuel, sol.w) == pytest.approx(oracle.objective, rel=1e-8)
    assert sol.f * RANGE * N_MEAN == pytest.approx(oracle.objective, rel=1e-8)
    # the thrust limit binds (on the first intervals), so the test is not the unbounded case
    assert np.max(np.linalg.norm(U[:, :3], axis=1)) == pytest.approx(A_MAX, rel=1e-6)
    # controls and states: this LP-like problem fixes them only to ~sqrt(gap); measured
    # 3e-6 a_max and 6e-4 m
    np.testing.assert_allclose(U[:, :3], oracle.u, atol=2e-5 * A_MAX)
    np.testing.assert_allclose(X[:, :3], oracle.x[:, :3], atol=5e-6 * RANGE)
    # the exact cone: sigma = ||a|| at the optimum (fuel is sum h sigma)
    np.testing.assert_allclose(U[:, 3], np.linalg.norm(U[:, :3], axis=1), atol=1e-8 * A_MAX)

    ipopt = b.solver(Ipopt()).solve()
    assert ipopt.success, ipopt.return_status
    # IPOPT on the smooth form sigma^2 >= a.a stops with complementarity ~2.5e-9 on the
    # degenerate coast rows: measured 5.6e-7 relative excess fuel
    assert b.value(fuel, ipopt.w) == pytest.approx(b.value(fuel, sol.w), rel=1e-6)
    # costates (multipliers of the dynamics rows) agree: checks Clarabel's dual mapping;
    # measured 4e-6 relative
    dyn = np.array([r.group == "dynamics" for r in b.rows()])
    scale = np.max(np.abs(ipopt.lam_g[dyn]))
    np.testing.assert_allclose(sol.lam_g[dyn], ipopt.lam_g[dyn], atol=1e-4 * scale)
    limit = np.array([r.group == "thrust-limit" for r in b.rows()])
    np.testing.assert_allclose(sol.lam_g[limit], ipopt.lam_g[limit], atol=1e-4 * scale)


# --------------------------------------------------------------------------------------------
# (c) infeasible and unbounded
# --------------------------------------------------------------------------------------------


def test_infeasible_socp_is_reported():
    b = NLPBuilder()
    x = b.variable("x", 2, stage=0)
    t = b.variable("t", lb=0.0, ub=1.0, stage=0)
    b.second_order_cone(t, x, nlp_form=t**2 - ca.dot(x, x), group="ball", stage=0)
    b.constraint(x[0], lb=2.0, ub=2.0, group="outside", stage=0)
    b.minimize(t)
    sol = b.solver("clarabel").solve()
    assert not sol.success
    assert "infeasible" in sol.return_status.lower() and sol.stats["infeasible"]
    with pytest.raises(NLPSolveError, match="clarabel did not converge"):
        b.solve("clarabel")
    # the same problem with the equality inside the ball is feasible (the test discriminates)
    b2 = NLPBuilder()
    x2 = b2.variable("x", 2, stage=0)
    t2 = b2.variable("t", lb=0.0, ub=1.0, stage=0)
    b2.second_order_cone(t2, x2, nlp_form=t2**2 - ca.dot(x2, x2), group="ball", stage=0)
    b2.constraint(x2[0], lb=0.5, ub=0.5, group="inside", stage=0)
    b2.minimize(t2)
    assert b2.solve("clarabel").f == pytest.approx(0.5, rel=1e-8)


def test_unbounded_socp_is_reported_dual_infeasible():
    b = NLPBuilder()
    x = b.variable("x", 2, stage=0)
    t = b.variable("t", stage=0)
    b.second_order_cone(t, x, nlp_form=t**2 - ca.dot(x, x), group="cone", stage=0)
    b.minimize(x[0])
    sol = b.solver("clarabel").solve()
    assert not sol.success and sol.return_status == "DualInfeasible"


# --------------------------------------------------------------------------------------------
# (d) one built solver, new parameters and bounds
# --------------------------------------------------------------------------------------------


def test_new_parameters_on_a_built_solver_match_a_fresh_build():
    b, traj, fuel = _l2_transfer()
    solver = b.solver("clarabel")
    first = solver.solve()
    n2, a2 = 1.05 * N_MEAN, 0.8 * A_MAX
    b.set_parameter("n", n2)  # changes the derived exact-ZOH matrices: the values of A
    b.set_parameter("a_max", a2)  # changes b
    second = solver.solve()
    assert second.success and second.stats["data_updated"]  # DefaultSolver.update was used
    fresh_b, _, fresh_fuel = _l2_transfer(n=n2, a_max=a2)
    fresh = fresh_b.solver("clarabel").solve()
    assert fresh.success and not fresh.stats["data_updated"]
    # same problem, two interior-point solves to gap 1e-9 (the update keeps the first
    # problem's equilibration, so the iterates differ)
    assert b.value(fuel, second.w) == pytest.approx(fresh_b.value(fresh_fuel, fresh.w),
                                                    rel=1e-8)
    # the change matters: a stale solve would fail the comparison above
    assert abs(b.value(fuel, second.w) / b.value(fuel, first.w) - 1.0) > 1e-3
    # a bound change with the same pattern is a data update too; a new pattern rebuilds
    xf_name = f"x[{INTERVALS}]"
    xf2 = XF + np.array([-20.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    b.set_bounds(xf_name, lb=xf2, ub=xf2)
    third = solver.solve()
    fresh_b3, _, fresh_fuel3 = _l2_transfer(n=n2, a_max=a2, xf=xf2)
    assert third.stats["data_updated"]
    assert b.value(fuel, third.w) == pytest.approx(
        fresh_b3.value(fresh_fuel3, fresh_b3.solver("clarabel").solve().w), rel=1e-8)
    b.set_bounds(xf_name, lb=np.r_[xf2[:3], [-math.inf] * 3], ub=np.r_[xf2[:3], [math.inf] * 3])
    fourth = solver.solve()
    assert fourth.success and not fourth.stats["data_updated"]
    assert b.value(fuel, fourth.w) <= b.value(fuel, third.w) * (1 + 1e-9)  # a relaxation


# --------------------------------------------------------------------------------------------
# (e) non-conic problems are refused
# --------------------------------------------------------------------------------------------


def test_non_conic_rows_are_refused_by_group():
    b = NLPBuilder()
    x = b.variable("x", 2, stage=0)
    t = b.variable("t", lb=0.0, stage=1)
    b.constraint(x[0] + x[1], lb=-1.0, ub=1.0, group="affine-band", stage=0)
    b.constraint(ca.dot(x, x), lb=1.0, ub=1.0, group="unit-circle", stage=1)
    b.constraint(x[0] * x[1], lb=0.0, ub=math.inf, group="bilinear", stage=1)
    b.minimize(t)
    with pytest.raises(InputError, match="'unit-circle'"):
        b.conic_form()
    with pytest.raises(InputError, match="'unit-circle'.*not affine"):
        b.solver("clarabel")
    issues = b.conic_issues()
    assert len(issues) == 2 and "'bilinear'" in issues[1]
    sol = b.solver("ipopt").solve(x0=[1.0, 0.5, 0.0])  # the NLP solvers still take it
    assert sol.success


def test_non_affine_cone_and_nonconvex_objective_are_refused():
    b = NLPBuilder()
    x = b.variable("x", 2, stage=0)
    t = b.variable("t", stage=0)
    b.second_order_cone(t**2, x, nlp_form=t**4 - ca.dot(x, x), group="squared-cone", stage=0)
    b.minimize(t)
    with pytest.raises(InputError, match="'squared-cone'.*t or v"):
        b.conic_form()

    b = NLPBuilder()
    x = b.variable("x", lb=-1.0, ub=1.0, stage=0)
    k = b.parameter("curvature", value=1.0)
    b.minimize(k * x**2)  # convex for curvature >= 0 only
    assert b.conic_issues() == []
    b.set_parameter("curvature", -1.0)
    with pytest.raises(InputError, match="not convex"):
        b.conic_form()
    b.minimize(ca.exp(x))
    with pytest.raises(InputError, match="objective is not quadratic"):
        b.conic_form()


def test_clarabel_options():
    b, _ = _distance_to_line()
    capped = b.solver(Clarabel(max_iter=2, polish=False)).solve()
    assert not capped.success and capped.return_status == "MaxIterations"
    assert capped.stats["iter_count"] == 2
    # with polish (the default) IPOPT takes over on the NLP form, under the same max_iter
    polished = b.solver(Clarabel(max_iter=2)).solve()
    assert "MaxIterations (clarabel), then" in polished.return_status
    assert polished.stats["iter_count"] > 2
    with pytest.raises(InputError, match="no setting 'not_a_setting'"):
        b.solver(Clarabel(settings={"not_a_setting": 1}))
    sol = b.solve("clarabel", {"clarabel.max_step_fraction": 0.9})  # the generic channel
    assert sol.f == pytest.approx(3.0 / math.sqrt(2.0), rel=1e-7)
