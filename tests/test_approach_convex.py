"""The collocation OCP against an independent convex formulation of the same CW problem:
exact zero-order-hold discretization, solved as an LP (HiGHS) or SOCP (Clarabel)."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rvd.approach import build_model, solve_problem
from rvd.config import load_problem
from tests.oracles.convex import ConvexProblem, solve_cvxpy, solve_scipy_highs

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def vbar():
    """The shipped V-bar problem, with IPOPT (the file's HiGHS needs an LP; each test sets
    the transcription it checks)."""
    return dataclasses.replace(load_problem(ROOT / "ocp" / "vbar_approach.toml"),
                               solver="ipopt")


def convex_twin(problem, N, limit, objective):
    n = build_model(problem).mean_motion
    return ConvexProblem.cw(n, problem.horizon.duration_s, N,
                            np.r_[problem.initial_position_m, problem.initial_velocity_m_s],
                            np.r_[problem.final_position_m, problem.final_velocity_m_s],
                            problem.max_accel_m_s2, limit, objective)


def with_horizon(problem, **changes):
    return dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, **changes))


@pytest.mark.parametrize("N", [50, 100])
@pytest.mark.parametrize(("method", "extra"), [("radau", {"degree": 3}),
                                               ("hermite-simpson", {}),
                                               ("multiple-shooting", {"integrator": "rk4"}),
                                               ("multiple-shooting", {"integrator": "rkg"})])
def test_fuel_l1_equals_exact_zoh_lp(vbar, N, method, extra):
    lp = solve_scipy_highs(convex_twin(vbar, N, "per-axis", "fuel-l1"))
    assert lp.status == "optimal"
    r = solve_problem(with_horizon(vbar, intervals=N, method=method, **extra),
                      verify_solution=False)
    assert r.status == "optimal", r.message
    # 1e-5: the schemes integrate each ZOH interval to O((n h)^4) or better (n h <= 0.06)
    assert r.delta_v_m_s == pytest.approx(lp.delta_v_m_s, rel=1e-5)
    # and the controls are the LP's (the L1 optimum is unique here: bang-coast-bang)
    assert np.abs(r.accel_m_s2 - lp.u).max() <= 1e-3 * vbar.max_accel_m_s2


def test_trapezoidal_converges_to_the_lp_as_n_grows(vbar):
    errors = []
    for N in (25, 50, 100):
        lp = solve_scipy_highs(convex_twin(vbar, N, "per-axis", "fuel-l1"))
        r = solve_problem(with_horizon(vbar, intervals=N, method="trapezoidal"),
                          verify_solution=False)
        errors.append(abs(r.delta_v_m_s - lp.delta_v_m_s) / lp.delta_v_m_s)
    # trapezoidal is O(h^2) on the dynamics: each halving of h cuts the gap ~4x
    assert errors[1] < 0.4 * errors[0] and errors[2] < 0.4 * errors[1], errors


def test_lp_optimum_itself_converges_as_n_grows(vbar):
    dvs = [solve_scipy_highs(convex_twin(vbar, N, "per-axis", "fuel-l1")).delta_v_m_s
           for N in (50, 100, 200, 400)]
    gaps = np.abs(np.diff(dvs))
    assert np.all(np.diff(dvs) <= 1e-12)  # a finer ZOH grid can only do better
    assert gaps[2] < gaps[1] < gaps[0]


@pytest.mark.parametrize("N", [40, 80])
def test_fuel_l2_equals_exact_zoh_socp(vbar, N):
    p = dataclasses.replace(vbar, objective_weights={"fuel-l2": 1.0}, thrust_limit="norm")
    socp = solve_cvxpy(convex_twin(p, N, "norm", "fuel-l2"))
    assert socp.status == "optimal"
    r = solve_problem(with_horizon(p, intervals=N, method="radau", degree=3),
                      verify_solution=False)
    assert r.status == "optimal", r.message
    # 1e-5: Radau d=3 per-interval error O((n h)^5); Clarabel at 1e-10
    assert r.delta_v_m_s == pytest.approx(socp.delta_v_m_s, rel=1e-5)
