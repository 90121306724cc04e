"""Build once, solve many: a parametric re-solve against a fresh build of the same problem (an
independent path through transcription and solver construction), warm starts that must cut
iterations, and ``method = "auto"`` against explicit Radau + IPOPT on every shipped problem."""

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rvd.approach import ApproachSolver, solve_problem
from rvd.approach.auto import resolve
from rvd.config import load_problem, parse_problem
from rvd.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted(p for p in (ROOT / "ocp").glob("*.toml") if not p.name.startswith("rocket_"))


def replace(problem, **changes):
    horizon = {k: changes.pop(k) for k in list(changes) if k in ("duration_s", "intervals",
                                                                 "method", "degree")}
    if horizon:
        changes["horizon"] = dataclasses.replace(problem.horizon, **horizon)
    return dataclasses.replace(problem, **changes)


@pytest.fixture(scope="module")
def vbar():
    return load_problem(ROOT / "ocp" / "vbar_approach.toml")


def test_lp_resolve_with_new_parameters_equals_a_fresh_build(vbar):
    """Exact-ZOH LP (HiGHS): horizon length, mean motion (altitude), thrust limit and both
    boundary states changed; the transition matrices are derived parameters."""
    solver = ApproachSolver(vbar)
    base = solver.solve(verify_solution=False)
    target = dataclasses.replace(vbar.target, semi_major_axis_m=vbar.target.semi_major_axis_m
                                 + 50e3)
    other = replace(vbar, duration_s=2200.0, max_accel_m_s2=0.004, target=target,
                    initial_position_m=(-1500.0, 20.0, 30.0), final_position_m=(-20.0, 0, 0))
    again = solver.solve(other, verify_solution=False)
    fresh = solve_problem(other, verify_solution=False)
    assert again.status == fresh.status == "optimal"
    assert abs(again.delta_v_m_s - base.delta_v_m_s) > 1e-3  # the parameters did change it
    assert again.delta_v_m_s == pytest.approx(fresh.delta_v_m_s, rel=1e-9)
    assert np.allclose(again.position_m, fresh.position_m, rtol=0, atol=1e-6)


def test_nlp_resolve_with_new_geometry_equals_a_fresh_build():
    """IPOPT on the R-bar cone problem: cone half angle and horizon changed (both at IPOPT's
    tol 1e-8, so the optima agree to ~1e-8 relative)."""
    p = load_problem(ROOT / "ocp" / "rbar_cone_approach.toml")
    cone = next(c for c in p.constraints if c.kind == "approach-cone")
    narrower = dataclasses.replace(cone, half_angle_rad=cone.half_angle_rad * 0.8)
    other = replace(p, duration_s=p.horizon.duration_s * 1.1,
                    constraints=tuple(narrower if c is cone else c for c in p.constraints))
    solver = ApproachSolver(p)
    base = solver.solve(verify_solution=False)
    again = solver.solve(other, verify_solution=False)
    fresh = solve_problem(other, verify_solution=False)
    assert solver.builds == 1 and again.status == fresh.status == "optimal"
    assert abs(again.delta_v_m_s / base.delta_v_m_s - 1) > 1e-4
    assert again.delta_v_m_s == pytest.approx(fresh.delta_v_m_s, rel=1e-7)
    assert again.margins[narrower.label]["min_margin"] >= -1e-6


def test_a_build_refuses_another_structure(vbar):
    solver = ApproachSolver(vbar)
    with pytest.raises(InputError, match="structure"):
        solver.solve(replace(vbar, intervals=50))
    assert not solver.accepts(replace(vbar, intervals=50))
    assert solver.accepts(replace(vbar, duration_s=2000.0))


def test_warm_start_from_a_neighbour_cuts_iterations():
    """The primal-dual warm start (IPOPT, small barrier) on a neighbouring problem (2 % longer
    horizon) of the final approach: measured 40 iterations against 167 cold (casadi 3.8.2);
    ignoring the warm start gives the cold count and fails the bound."""
    p = load_problem(ROOT / "ocp" / "final_approach_closing_speed.toml")
    solver = ApproachSolver(p)
    first = solver.solve(verify_solution=False)
    neighbour = replace(p, duration_s=p.horizon.duration_s * 1.02)
    cold = solver.solve(neighbour, verify_solution=False)
    warm = solver.solve(neighbour, warm_start=first, verify_solution=False)
    assert cold.status == warm.status == "optimal"
    assert warm.delta_v_m_s == pytest.approx(cold.delta_v_m_s, rel=1e-6)
    assert warm.iterations <= 0.5 * cold.iterations


def _without(path: Path, *keys: str) -> dict:
    data = tomllib.loads(path.read_text())
    for dotted in keys:
        table, key = dotted.split(".")
        data.get(table, {}).pop(key, None)
    return data


def test_default_method_is_auto_and_picks_the_lp_for_vbar():
    p = parse_problem(_without(ROOT / "ocp" / "vbar_approach.toml", "horizon.method",
                               "solver.name"))
    assert p.horizon.method == "auto" and p.solver == "auto"
    resolved, reason = resolve(p)
    assert (resolved.horizon.method, resolved.solver) == ("exact-zoh", "highs")
    assert "LP" in reason
    r = solve_problem(p)
    assert r.status == "optimal" and r.to_json()["method"] == "exact-zoh"
    assert r.solver == "highs" and "LP" in r.to_json()["method_reason"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_auto_equals_explicit_radau_ipopt(path):
    """Acceptance: with no method/solver keys every shipped problem solves and verifies, and
    its optimum equals explicit Radau (degree 3) + IPOPT to 1e-5 relative (exact ZOH has no
    discretization error, Radau's is far below that for held thrust)."""
    auto = parse_problem(_without(path, "horizon.method", "solver.name"), str(path))
    r_auto = solve_problem(auto)
    explicit = dataclasses.replace(replace(auto, method="radau"), solver="ipopt")
    r_radau = solve_problem(explicit)  # verified: both tightened alike for enforce = "dense"
    assert r_auto.status == "optimal", r_auto.message
    assert r_auto.verification["within_tolerance"]
    assert r_auto.delta_v_m_s == pytest.approx(r_radau.delta_v_m_s, rel=1e-5)


def test_auto_reason_names_the_nonlinear_rows():
    p = load_problem(ROOT / "ocp" / "final_approach_closing_speed.toml")
    p = dataclasses.replace(replace(p, method="auto"), solver="auto")
    resolved, reason = resolve(p)
    assert (resolved.horizon.method, resolved.solver) == ("radau", "ipopt")
    assert re.search("closing-speed", reason) and math.isfinite(resolved.horizon.degree)


@pytest.mark.parametrize("N", [100, 200])
def test_radau_ipopt_solves_the_l2_out_of_plane_problem(N):
    """Issue 6 part 8: with IPOPT's default mu_init (0.1) Radau + IPOPT reported this feasible
    L2 problem infeasible at N = 200 (Infeasible_Problem_Detected). The optimum is checked
    against Clarabel on the exact cone form of the same NLP (an independent algorithm)."""
    p = load_problem(ROOT / "ocp" / "out_of_plane_correction.toml")
    q = replace(p, method="radau", intervals=N)
    r_ipopt = solve_problem(dataclasses.replace(q, solver="ipopt"), verify_solution=False)
    r_conic = solve_problem(dataclasses.replace(q, solver="clarabel"), verify_solution=False)
    assert r_ipopt.status == "optimal", r_ipopt.message
    assert r_conic.status == "optimal", r_conic.message
    # IPOPT on the smooth sigma^2 >= a.a form at tol 1e-8: ~1e-7 relative on the fuel
    assert r_ipopt.delta_v_m_s == pytest.approx(r_conic.delta_v_m_s, rel=1e-6)


def test_clarabel_short_of_tolerance_is_polished_by_ipopt():
    """Clarabel stops 'AlmostSolved' on the R-bar cone problem at N = 200 (casadi 3.8.2,
    clarabel 0.11.1, tolerances 1e-9); IPOPT then finishes on the NLP form of the same rows,
    so the optimum equals IPOPT's own on the same NLP (an independent start)."""
    p = replace(load_problem(ROOT / "ocp" / "rbar_cone_approach.toml"), intervals=200)
    conic = solve_problem(dataclasses.replace(p, solver="clarabel"), verify_solution=False)
    nlp = solve_problem(dataclasses.replace(p, solver="ipopt"), verify_solution=False)
    assert conic.status == nlp.status == "optimal", conic.message
    assert conic.delta_v_m_s == pytest.approx(nlp.delta_v_m_s, rel=1e-6)
