"""The optimal ascent (rvd.rocket.ascent) in vacuum, over a flat Earth, with constant thrust:
the collocation optimum against the linear-tangent law tan(pitch) = a + b t solved independently
(Pontryagin's necessary conditions reduce the problem to the three unknowns a, b, T, found here
by single shooting with scipy on the equations written out below, started from a generic
guess), its convergence with the mesh, and its verification on the 19-state rigid rocket."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from rvd.rocket import ascent

ROOT = Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "ocp" / "rocket_linear_tangent.toml"

#: rocket_stage in vacuum: F = mdot V_e + p_e A_e, and the target of the shipped problem
M0, MDOT, G0 = 12000.0, 60.0, 9.80665
THRUST = 60.0 * 2900.0 + 60000.0 * 0.5
TARGET = (100e3, 3000.0, 0.0)


def linear_tangent_shooting():
    """(a, b, T) of tan(pitch) = a + b t reaching TARGET from rest (flat Earth, vacuum)."""
    def rhs(t, s, a, b):
        th = np.arctan(a + b * t)
        acc = THRUST / (M0 - MDOT * t)
        return [s[2], s[3], acc * np.cos(th), acc * np.sin(th) - G0]

    def miss(z):
        a, b, T = z
        sol = solve_ivp(rhs, (0, T), [0, 0, 0, 0], args=(a, b), rtol=1e-12, atol=1e-9)
        y, vx, vy = sol.y[1, -1], sol.y[2, -1], sol.y[3, -1]
        return [(y - TARGET[0]) / 1e4, (vx - TARGET[1]) / 1e2, (vy - TARGET[2]) / 1e2]

    z, info, ok, msg = fsolve(miss, [np.tan(np.radians(70)), -0.02, 130.0], full_output=True)
    assert ok == 1, msg
    assert np.max(np.abs(miss(z))) < 1e-6  # 1 cm, 0.1 mm/s: solve_ivp at rtol 1e-12
    return z


@pytest.fixture(scope="module")
def shooting():
    return linear_tangent_shooting()


@pytest.fixture(scope="module")
def solved():
    problem = ascent.load_ascent_problem(PROBLEM)
    return {n: ascent.solve_ascent(problem.with_intervals(n)) for n in (30, 60)}


def test_the_optimal_pitch_is_the_linear_tangent_law(solved, shooting):
    a, b, T = shooting
    r = solved[30]
    assert abs(r.final_time_s - T) < 1e-3  # s; collocation cost error O(h^2) ~ 1e-5 s here
    assert abs(r.states[-1, 4] - (M0 - MDOT * T)) < 0.1
    closed = np.arctan(a + b * r.t_s)
    # 0.2 deg at N = 30: the piecewise-linear control's O(h^2) interpolation of a curved law
    assert np.max(np.abs(r.pitch_rad - closed)) < np.radians(0.2)
    # the fit of the code's pitch is linear in tan, with the independent coefficients
    lt = r.linear_tangent
    assert abs(lt["a"] - a) < 0.01 * abs(a) and abs(lt["b_per_s"] - b) < 0.01 * abs(b)
    # discriminate: a linear-in-time pitch (not in tan) misses by degrees
    lin = np.polyval(np.polyfit(r.t_s, r.pitch_rad, 1), r.t_s)
    assert np.max(np.abs(lin - closed)) > np.radians(3)


def test_the_pitch_error_falls_at_second_order_with_the_mesh(solved, shooting):
    a, b, _ = shooting
    err = {n: np.max(np.abs(r.pitch_rad - np.arctan(a + b * r.t_s))) for n, r in solved.items()}
    ratio = err[30] / err[60]
    assert 3.0 < ratio < 5.5, err  # h^2: 4


def test_the_optimum_reintegrated_on_the_point_mass_and_flown_by_the_rigid_rocket(solved):
    v = solved[30].verification
    pm, rr = v["point_mass_cvodes"], v["rigid_rocket"]
    # CVODES on the same controls: collocation defects only (Radau degree 3, 30 intervals)
    assert abs(pm["altitude_error_m"]) < 0.1
    assert abs(pm["horizontal_velocity_error_m_s"]) < 1e-3
    assert abs(pm["vertical_velocity_error_m_s"]) < 1e-3
    # the rigid rocket tracks the pitch through its gimbal loop (omega_n = 3 rad/s, rate feed-
    # forward): tracking lag and jet damping leave tens of metres and ~1 m/s
    assert rr["status"] == "burnout"
    assert abs(rr["altitude_error_m"]) < 100.0
    assert abs(rr["horizontal_velocity_error_m_s"]) < 2.0
    assert abs(rr["vertical_velocity_error_m_s"]) < 2.0
    assert abs(rr["final_mass_kg"] - solved[30].states[-1, 4]) < 1e-6


def test_another_target_is_solved_on_the_same_build_as_a_fresh_build_solves_it():
    """The target state is an NLP parameter: the built solver re-solves a 90 km, 2.8 km/s
    target (warm-started from the shipped one's optimum) to the optimum a fresh build finds,
    and a problem of another structure is refused."""
    import dataclasses

    from rvd.errors import InputError

    problem = ascent.load_ascent_problem(PROBLEM)
    built = ascent.AscentSolver(problem)
    first = built.solve()
    other = dataclasses.replace(problem, altitude_m=90e3, v_horizontal_m_s=2800.0)
    again = built.solve(other)
    fresh = ascent.solve_ascent(other)
    assert built.builds == 1
    assert abs(again.final_time_s - fresh.final_time_s) <= 1e-6 * fresh.final_time_s
    assert abs(again.objective - fresh.objective) <= 1e-6 * fresh.objective
    assert np.max(np.abs(again.pitch_rad - fresh.pitch_rad)) <= 1e-6
    assert again.final_time_s < first.final_time_s  # a lower, slower target: a shorter burn
    assert again.states[-1, 1] == pytest.approx(90e3, abs=1e-3)
    assert again.states[-1, 2] == pytest.approx(2800.0, abs=1e-6)
    with pytest.raises(InputError, match="structure"):
        built.solve(problem.with_intervals(40))
