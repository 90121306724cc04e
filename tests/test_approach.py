"""The approach OCP against independent truths: the minimum-energy closed form (CW
controllability Gramian), the exact-ZOH least-norm solution, convergence in N, the CVODES
re-integration, and the plume and waypoint semantics."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from rvd.approach import solve_problem
from rvd.config import load_problem
from rvd.dynamics import relative_motion as rm
from rvd.orbit import mean_motion

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p for p in (ROOT / "ocp").glob("*.toml") if not p.name.startswith("rocket_"))


def replace(problem, **horizon):
    return dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, **horizon))


@pytest.fixture(scope="module")
def vbar():
    """The shipped V-bar problem transcribed by collocation and solved by IPOPT (the
    shipped file uses the exact-ZOH LP with HiGHS; test_exact_zoh_* covers that path)."""
    p = load_problem(ROOT / "ocp" / "vbar_approach.toml")
    return dataclasses.replace(replace(p, method="radau", degree=3), solver="ipopt")


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_problem_solves_and_verifies(path):
    problem = load_problem(path)
    r = solve_problem(problem)
    assert r.status == "optimal", r.message
    v = r.verification
    assert v["terminal_position_miss_m"] <= problem.position_tolerance_m
    assert v["terminal_velocity_miss_m_s"] <= problem.velocity_tolerance_m_s
    assert all(m["satisfied"] for m in r.margins.values()), r.margins
    # the thrust bound holds (IPOPT runs with bound_relax_factor = 0)
    assert np.max(np.abs(r.accel_m_s2)) <= problem.max_accel_m_s2 * (1 + 1e-9)
    if problem.objective_kind in ("fuel-l1", "fuel-l2"):
        # delta-v recomputed from the controls equals the solver's objective: the slacks are
        # tight at the optimum up to the interior-point residue (~mu per slack: 1e-5 rel)
        assert r.delta_v_m_s == pytest.approx(r.objective, rel=1e-5)
        assert r.delta_v_m_s <= r.objective * (1 + 1e-9)  # the slacks bound |a| from above


def cw_zoh(n, h):
    import casadi as ca

    xs = ca.SX.sym("x", 6)
    us = ca.SX.sym("u", 3)
    f = rm.cw_xdot(xs, us, n)
    A = np.asarray(ca.Function("A", [xs, us], [ca.jacobian(f, xs)])(0, 0))
    B = np.asarray(ca.Function("B", [xs, us], [ca.jacobian(f, us)])(0, 0))
    M = np.zeros((9, 9))
    M[:6, :6], M[:6, 6:] = A, B
    E = expm(M * h)
    return E[:6, :6], E[:6, 6:], A, B


def energy_problem(vbar, **changes):
    p = dataclasses.replace(vbar, objective_weights={"energy": 1.0}, max_accel_m_s2=1.0,
                            **changes)
    return p


def test_min_energy_zoh_equals_exact_least_norm(vbar):
    # Truth: with an exact ZOH discretization x_{k+1} = Phi x_k + Gamma u_k the minimum of
    # sum h |u_k|^2 subject to x_N = xf is a least-norm problem solved by the pseudo-inverse.
    N = 40
    p = replace(energy_problem(vbar), intervals=N)
    r = solve_problem(p, verify_solution=False)
    n = mean_motion(p.target.semi_major_axis_m, 3.986004418e14)
    T = p.horizon.duration_s
    h = T / N
    Phi, Gamma, _, _ = cw_zoh(n, h)
    x0 = np.r_[p.initial_position_m, p.initial_velocity_m_s]
    xf = np.r_[p.final_position_m, p.final_velocity_m_s]
    G = np.hstack([np.linalg.matrix_power(Phi, N - 1 - k) @ Gamma for k in range(N)])
    u = np.linalg.lstsq(G, xf - np.linalg.matrix_power(Phi, N) @ x0, rcond=None)[0]
    J_truth = h * float(u @ u)
    # Radau d=3 integrates each ZOH interval to O((n h)^5) ~ 1e-8: 1e-6 relative
    assert r.objective == pytest.approx(J_truth, rel=1e-6)
    assert np.allclose(r.accel_m_s2.ravel(), u, rtol=0, atol=1e-6 * np.abs(u).max())


def test_min_energy_linear_controls_converge_to_gramian_closed_form(vbar):
    # Continuous-time minimum energy: J* = d^T W(T)^-1 d with the controllability Gramian
    # W(T) = int_0^T e^{A s} B B^T e^{A^T s} ds (Van Loan), d = xf - e^{AT} x0.
    p0 = energy_problem(vbar)
    n = mean_motion(p0.target.semi_major_axis_m, 3.986004418e14)
    T = p0.horizon.duration_s
    _, _, A, B = cw_zoh(n, 1.0)
    M = np.zeros((12, 12))
    M[:6, :6], M[:6, 6:], M[6:, 6:] = -A, B @ B.T, A.T
    E = expm(M * T)
    W = E[6:, 6:].T @ E[:6, 6:]
    x0 = np.r_[p0.initial_position_m, p0.initial_velocity_m_s]
    xf = np.r_[p0.final_position_m, p0.final_velocity_m_s]
    d = xf - expm(A * T) @ x0
    J_star = float(d @ np.linalg.solve(W, d))
    errors = []
    Ns = (8, 16, 32)
    for N in Ns:
        p = replace(p0, intervals=N, control="linear", method="hermite-simpson")
        errors.append(abs(solve_problem(p, verify_solution=False).objective - J_star) / J_star)
    order = np.polyfit(np.log(Ns), np.log(errors), 1)[0]
    # piecewise-linear controls limit the cost error to O(h^4) (transcription tests)
    assert order < -3.5, (errors, order)
    assert errors[-1] < 1e-5  # O(h^4) at N = 32 (n h = 0.1)


def test_fuel_converges_as_n_grows(vbar):
    dvs = [solve_problem(replace(vbar, intervals=N), verify_solution=False).delta_v_m_s
           for N in (25, 50, 100, 200)]
    diffs = np.abs(np.diff(dvs))
    # ZOH controls on a bang-coast-bang optimum: the gap shrinks at least linearly in h
    assert diffs[1] < 0.7 * diffs[0] and diffs[2] < 0.7 * diffs[1], dvs


def test_verification_catches_a_wrong_control(vbar):
    # The CVODES re-integration is independent of the NLP: controls read in a z-up frame
    # (the wrong R-bar sign) must show up as a large terminal miss.
    from rvd.approach import build_model, verify

    r = solve_problem(vbar)
    model = build_model(vbar)
    flipped = r.accel_m_s2 * np.array([1.0, 1.0, -1.0])
    bad = verify(model, r.t_s, flipped, "zoh")
    assert bad["terminal_position_miss_m"] > 100 * r.verification["terminal_position_miss_m"]


def test_waypoint_is_held(vbar):
    from rvd.config import Waypoint

    wp = Waypoint(time_s=1350.0, position_m=(-500.0, 0.0, 100.0), velocity_m_s=(0.0, 0.0, 0.0),
                  index=0)
    p = dataclasses.replace(vbar, waypoints=(wp,))
    r = solve_problem(p)
    assert r.status == "optimal"
    k = int(np.argmin(np.abs(r.t_s - 1350.0)))
    assert np.allclose(r.position_m[k], wp.position_m, atol=1e-6)
    assert np.allclose(r.velocity_m_s[k], 0.0, atol=1e-8)
    assert r.delta_v_m_s > solve_problem(vbar, verify_solution=False).delta_v_m_s


def test_plume_constraint_changes_the_answer_and_holds():
    p = load_problem(ROOT / "ocp" / "final_approach_closing_speed.toml")
    free = dataclasses.replace(p, constraints=tuple(c for c in p.constraints
                                                    if c.kind != "plume-impingement"))
    r_free = solve_problem(free, verify_solution=False)
    r = solve_problem(p, verify_solution=False)
    c = next(c for c in p.constraints if c.kind == "plume-impingement")
    cos_a = np.cos(c.params["half_angle_rad"])

    def worst(res):
        # exhaust (-a) toward the target (-r) within the half angle, inside the range:
        # a . r / (|a||r|) > cos(alpha) with noticeable thrust
        out = 0.0
        for k in range(len(res.accel_m_s2)):
            for rr in (res.position_m[k], res.position_m[k + 1]):
                a = res.accel_m_s2[k]
                if np.linalg.norm(rr) <= c.params["range_m"] and np.linalg.norm(a) > 1e-7:
                    out = max(out, a @ rr / np.linalg.norm(a) / np.linalg.norm(rr) - cos_a)
        return out

    assert worst(r_free) > 0.05  # braking at the target without the constraint
    assert worst(r) <= 1e-6


def test_warm_start_from_previous_solution_cuts_iterations(vbar):
    cold = solve_problem(vbar, verify_solution=False)
    warm = solve_problem(vbar, warm_start=cold, verify_solution=False)
    assert warm.status == "optimal"
    # both within IPOPT's tol 1e-8 on the O(1)-scaled problem: ~1e-7 relative on the fuel
    assert warm.delta_v_m_s == pytest.approx(cold.delta_v_m_s, rel=1e-6)
    # the primal-dual warm start from the problem's own optimum: 1 iteration against 14 cold
    # (casadi 3.8.2); a warm start that were ignored would take the cold count
    assert warm.iterations <= 0.3 * cold.iterations


def test_minimum_time_is_the_feasibility_boundary(vbar):
    p = dataclasses.replace(vbar, objective_weights={"time": 1.0}, max_accel_m_s2=0.002,
                            horizon=dataclasses.replace(vbar.horizon, duration_s=None,
                                                        max_duration_s=3000.0,
                                                        intervals=60))
    r = solve_problem(p, verify_solution=False)
    assert r.status == "optimal", r.message
    T_min = r.duration_s
    fixed = dataclasses.replace(vbar, max_accel_m_s2=0.002)
    below = solve_problem(replace(fixed, duration_s=0.97 * T_min, intervals=60),
                          verify_solution=False)
    above = solve_problem(replace(fixed, duration_s=1.03 * T_min, intervals=60),
                          verify_solution=False)
    assert below.status == "infeasible" and above.status == "optimal"


def test_exact_zoh_condensed_lp_equals_stagewise_and_ipopt(vbar):
    exact = replace(vbar, method="exact-zoh")
    r_lp = solve_problem(exact, solver="highs", verify_solution=False)  # condensed LP
    r_ip = solve_problem(exact, solver="ipopt", verify_solution=False)
    r_fa = solve_problem(exact, solver="fatrop", verify_solution=False)  # stagewise
    r_radau = solve_problem(vbar, verify_solution=False)
    assert r_lp.status == r_ip.status == r_fa.status == "optimal"
    # exact LP vs interior point (tol 1e-8) on the same formulation: 1e-6
    assert r_ip.delta_v_m_s == pytest.approx(r_lp.delta_v_m_s, rel=1e-6)
    assert r_fa.delta_v_m_s == pytest.approx(r_lp.delta_v_m_s, rel=1e-6)
    # Radau d=3 integrates each ZOH interval to O((n h)^5): the same optimum to 1e-6
    assert r_radau.delta_v_m_s == pytest.approx(r_lp.delta_v_m_s, rel=1e-6)
    assert np.allclose(r_lp.position_m, r_radau.position_m, atol=1e-3)


def test_exact_zoh_rejects_what_it_cannot_discretize_exactly(vbar):
    from rvd.errors import InputError

    nonlinear = dataclasses.replace(replace(vbar, method="exact-zoh"), model="nonlinear")
    with pytest.raises(InputError, match="exact-zoh"):
        solve_problem(nonlinear, verify_solution=False)
    linear_controls = replace(vbar, method="exact-zoh", control="linear")
    with pytest.raises(InputError, match="exact-zoh"):
        solve_problem(linear_controls, verify_solution=False)


def test_iteration_limit_is_reported_as_failed(vbar):
    p = dataclasses.replace(vbar, solver_options={"max_iter": 2})
    r = solve_problem(p, verify_solution=False)
    assert r.status == "failed"
    assert "iteration limit" in r.message and r.iterations == 2


def test_weighted_fuel_and_time_lies_between_the_pure_optima(vbar):
    def free(weights):
        hz = dataclasses.replace(vbar.horizon, duration_s=None, max_duration_s=2700.0,
                                 intervals=60)
        return solve_problem(dataclasses.replace(vbar, objective_weights=weights, horizon=hz),
                             verify_solution=False)

    t_min = free({"time": 1.0})
    mixed = free({"fuel-l1": 1.0, "time": 2e-4})
    fuel_only = solve_problem(replace(vbar, intervals=60), verify_solution=False)
    assert t_min.status == mixed.status == fuel_only.status == "optimal"
    # trading fuel for time: faster than the fixed 2700 s, slower than the minimum time,
    # and more fuel than the fuel optimum at 2700 s
    assert t_min.duration_s < mixed.duration_s < 2700.0
    assert mixed.delta_v_m_s > fuel_only.delta_v_m_s
    # the reported objective is the weighted sum of the physical terms
    assert mixed.objective == pytest.approx(mixed.delta_v_m_s + 2e-4 * mixed.duration_s,
                                            rel=1e-5)
