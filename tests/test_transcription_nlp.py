r"""NLPBuilder bookkeeping: stage order, fatrop's structure detection, violation reports.

Truths: the double integrator :math:`\ddot x = u`, :math:`x: 0 \to 1` at rest in 1 s,
:math:`\min \int u^2 dt` has :math:`J^* = 12` (:math:`u^* = 6 - 12t`); under :math:`|u| \le 1`
from rest the farthest reachable position at :math:`t = 1/2` is :math:`\tfrac12 \cdot
\tfrac14 = 0.125`, so a corridor :math:`x(1/2) \ge 1` is violated by exactly 0.875. IPOPT is
the independent solver fatrop is compared against.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from rvd.errors import InputError
from rvd.transcription import FreeTime, NLPBuilder, NLPSolveError, transcribe

IPOPT = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-12,
}
# fatrop's own print_level 0 silences its iteration log; tol matches IPOPT's above
FATROP = {"print_time": False, "fatrop": {"print_level": 0, "tol": 1e-12}}

METHODS = [
    pytest.param("trapezoidal", {}, id="trapezoidal"),
    pytest.param("hermite-simpson", {}, id="hermite-simpson"),
    pytest.param("radau", {"degree": 3}, id="radau-3"),
    pytest.param("multiple-shooting", {"integrator": "rk4", "n_substeps": 2}, id="shooting-rk4"),
    pytest.param("multiple-shooting", {"integrator": "rkg"}, id="shooting-rkg"),
]


def _double_integrator() -> ca.Function:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 0)
    return ca.Function("di", [x, u, p], [ca.vertcat(x[1], u)], ["x", "u", "p"], ["xdot"])


def _rest_to_rest(method, kw, *, control="linear", layout="stagewise", v_max=None, N=12):
    """Builder + trajectory of min int u^2, x: 0 -> 1 at rest, optional closing-speed limit."""
    b = NLPBuilder()
    traj = transcribe(
        b,
        _double_integrator(),
        method=method,
        N=N,
        T=1.0,
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control=control,
        layout=layout,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        **kw,
    )
    if v_max is not None:
        for point in traj.points:
            b.constraint(
                point.x[1],
                lb=-math.inf,
                ub=v_max,
                group="closing-speed",
                stage=point.stage,
                time=point.time,
            )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
    return b, traj


# --------------------------------------------------------------------------------------------
# Stage order
# --------------------------------------------------------------------------------------------


def test_variables_and_rows_are_emitted_in_stage_order():
    """Declared out of order, emitted by stage; continuity targets lead their stage."""
    b = NLPBuilder()
    late = b.variable("late", 1, stage=2)
    slack = b.variable("slack_1", 1, stage=1)  # declared before the state it follows
    state = b.variable("state_1", 2, stage=1)
    first = b.variable("first", 2, stage=0)
    b.constraint(late - slack[0], group="path", stage=2, time=2.0)
    b.constraint(slack - state[0], ub=math.inf, group="path", stage=1, time=1.0)
    b.continuity("state_1", first + 1.0, stage=0, time=1.0)
    b.constraint(first[0], group="path", stage=0, time=0.0)
    names = [str(e) for e in ca.vertsplit(b.nlp()["x"])]
    assert names == ["first_0", "first_1", "state_1_0", "state_1_1", "slack_1", "late"]
    rows = [(r.group, r.stage, r.row, r.continuity) for r in b.rows()]
    assert rows == [
        ("dynamics", 0, 0, True),  # stage 0: gap-closing rows first, in target order
        ("dynamics", 0, 1, True),
        ("path", 0, 0, False),
        ("path", 1, 0, False),
        ("path", 2, 0, False),
    ]
    x, g = b.nlp()["x"], b.nlp()["g"]
    jac = np.asarray(ca.Function("jac_g", [x], [ca.jacobian(g, x)])(np.zeros(6)))
    np.testing.assert_array_equal(jac[:2, 2:4], np.eye(2))  # unit coefficient on x_1
    assert b.equality() == [True, True, True, False, True]
    # the stage-2 row reads the stage-1 slack: legal for IPOPT, reported as fatrop-breaking
    assert b.stage_structure_issues() == [
        "row 4 (group 'path', stage 2, row 0) depends on stages [1]"
    ]


def test_continuity_must_target_the_next_stage():
    b = NLPBuilder()
    x0 = b.variable("x0", 1, stage=0)
    b.variable("x2", 1, stage=2)
    with pytest.raises(InputError, match="must target a variable of stage 1"):
        b.continuity("x2", x0, stage=0)


def test_unit_coefficient_on_scaled_continuity_target():
    """fatrop checks the gap-closing coefficient is exactly 1.0; scales like 49 (1/49*49 != 1
    in doubles) must not spoil it."""
    b = NLPBuilder()
    x0 = b.variable("x0", 3, scale=[49.0, 1e3, 0.1], stage=0)
    b.variable("x1", 3, scale=[49.0, 1e3, 0.1], stage=1)
    b.continuity("x1", 0.5 * x0, stage=0)
    x, g = b.nlp()["x"], b.nlp()["g"]
    jac = np.asarray(ca.Function("jac_g", [x], [ca.jacobian(g, x)])(np.zeros(6)))
    assert np.all(np.diag(jac[:, 3:]) == 1.0)  # bitwise, not approximately


@pytest.mark.parametrize("method, kw", METHODS)
def test_compact_collocation_couples_stages_and_stagewise_does_not(method, kw):
    b_stage, _ = _rest_to_rest(method, kw, layout="stagewise")
    assert b_stage.stage_structure_issues() == []
    b_compact, _ = _rest_to_rest(method, kw, layout="compact")
    issues = b_compact.stage_structure_issues()
    # linear controls: every compact scheme reads u_{k+1}; collocation also reads x_{k+1}
    assert issues and "depends on stages" in issues[0]
    assert not any(i.startswith("objective") for i in b_stage.stage_structure_issues())


# --------------------------------------------------------------------------------------------
# fatrop
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("control", ["zoh", "linear"])
@pytest.mark.parametrize("method, kw", METHODS)
def test_fatrop_matches_ipopt(method, kw, control):
    """Stage-ordered NLP: fatrop's structure detection succeeds and its optimum is IPOPT's.

    The closing-speed limit (active on the cruise) adds inequality path rows at every point.
    """
    b, _ = _rest_to_rest(method, kw, control=control, v_max=1.3)
    reference = b.solve("ipopt", IPOPT)
    sol = b.solve("fatrop", FATROP)
    assert sol.stats["N"] == 12  # fatrop found the 12 intervals (13 stages)
    assert sol.f == pytest.approx(reference.f, abs=1e-6)  # same NLP, both to 1e-12
    np.testing.assert_allclose(sol.w, reference.w, atol=1e-6)
    assert sol.f > 12.0  # the limit binds: more costly than the unconstrained 12


def test_fatrop_unconstrained_reaches_closed_form():
    b, _ = _rest_to_rest("radau", {"degree": 3})
    assert b.solve("fatrop", FATROP).f == pytest.approx(12.0, abs=1e-9)  # exact scheme


@pytest.mark.parametrize("method, kw", METHODS)
def test_fatrop_free_final_time(method, kw):
    """Per-stage copies of a free T keep the structure: fatrop finds T* = 36^(1/4) as IPOPT."""
    b = NLPBuilder()
    traj = transcribe(
        b,
        _double_integrator(),
        method=method,
        N=8,
        T=FreeTime(lb=0.5, ub=5.0, init=1.0),
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        control="linear",
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        **kw,
    )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)) + traj.T)
    reference = b.solve("ipopt", IPOPT)
    sol = b.solve("fatrop", FATROP)
    assert b.value(traj.T, sol.w) == pytest.approx(b.value(traj.T, reference.w), abs=1e-6)
    if method != "trapezoidal":  # the others are exact for the cubic x*: T* itself
        assert b.value(traj.T, sol.w) == pytest.approx(36.0**0.25, abs=1e-6)


@pytest.mark.xfail(
    raises=RuntimeError,
    strict=True,
    reason="fatrop's structure detection needs x_{k+1} - F(x_k, u_k) gap rows; compact "
    "collocation defects read x_{k+1} inside f (and u_{k+1}), so casadi asserts 'specified "
    "structure of A does not correspond to what the interface can handle'. Use layout="
    "'stagewise' (the default) with fatrop.",
)
@pytest.mark.parametrize("method", ["trapezoidal", "hermite-simpson", "radau"])
def test_fatrop_cannot_solve_compact_collocation(method):
    b, _ = _rest_to_rest(method, {}, control="zoh", layout="compact")
    assert b.solve("fatrop", FATROP).f == pytest.approx(b.solve("ipopt", IPOPT).f, abs=1e-6)


def test_fatrop_solves_compact_zoh_shooting():
    """Compact multiple shooting with ZOH is already x_{k+1} - Phi(x_k, u_k): fatrop is fine."""
    b, _ = _rest_to_rest("multiple-shooting", {}, control="zoh", layout="compact")
    assert b.stage_structure_issues() == []
    assert b.solve("fatrop", FATROP).f == pytest.approx(b.solve("ipopt", IPOPT).f, abs=1e-6)


# --------------------------------------------------------------------------------------------
# Violations
# --------------------------------------------------------------------------------------------


def test_violations_report_physical_units_group_stage_time_and_row():
    """Bookkeeping against hand-made points: a 300 m keep-out breach at t = 42 s, stage 3."""
    b = NLPBuilder()
    r = b.variable("r_ct", 3, scale=1e3, stage=3)
    b.constraint(
        r[1:], ub=[500.0, 100.0], lb=-math.inf, group="keep-out", stage=3, time=42.0, scale=1e3
    )
    b.constraint(ca.norm_2(r), lb=2000.0, ub=math.inf, group="range", stage=3, time=42.0, scale=1e3)
    w = np.array([0.0, 0.8, 0.05])  # r = (0, 800, 50) m
    worst = b.worst_by_group(w)
    assert worst["keep-out"] == ("keep-out", 3, 42.0, 0, pytest.approx(300.0, abs=1e-9))
    assert worst["range"].violation == pytest.approx(2000.0 - math.hypot(800.0, 50.0), abs=1e-9)
    assert [v.group for v in b.violations(w)] == ["range", "keep-out"]  # worst first
    assert b.violations(np.array([0.0, 0.1, 0.01]), tol=1e-9)[0].group == "range"
    assert "keep-out" in b.format_worst(w)


@pytest.mark.parametrize("method, kw", METHODS)
def test_infeasible_corridor_is_diagnosed_at_its_time(method, kw):
    """x(0.5) >= 1 from rest with |u| <= 1: IPOPT reports infeasibility and the report names
    the corridor at t = 0.5 s, violated by the reachable-set gap 1 - 0.125 = 0.875."""
    b = NLPBuilder()
    traj = transcribe(
        b,
        _double_integrator(),
        method=method,
        N=10,
        T=1.0,
        x_scale=[1.0, 1.0],
        u_scale=1.0,
        u_lb=-1.0,
        u_ub=1.0,
        x_initial=[0.0, 0.0],
        **kw,
    )
    for point in traj.points:
        if abs(point.time - 0.5) < 1e-12:
            # scale 100: the solver sees the corridor as the cheapest row to give up, so the
            # restoration phase keeps the dynamics and bounds and violates the corridor alone
            b.constraint(
                point.x[0],
                lb=1.0,
                ub=math.inf,
                group="approach-corridor",
                stage=point.stage,
                time=point.time,
                scale=100.0,
            )
    b.minimize(traj.quadrature(lambda x, u: ca.sumsqr(u)))
    with pytest.raises(NLPSolveError, match="approach-corridor") as failure:
        b.solve("ipopt", IPOPT)
    worst = b.worst_by_group(failure.value.solution.w)
    corridor = worst["approach-corridor"]
    assert corridor.time == pytest.approx(0.5, abs=1e-12)
    assert corridor.violation == pytest.approx(0.875, abs=1e-6)  # restoration converges tightly
    assert worst["dynamics"].violation < 1e-8  # the dynamics were kept
    assert failure.value.exit_code == 3


# --------------------------------------------------------------------------------------------
# Scaling bookkeeping
# --------------------------------------------------------------------------------------------


def test_scaling_bookkeeping():
    """Bounds and guesses go in physical, come out scaled; rows are divided by their scale."""
    b = NLPBuilder()
    r = b.variable(
        "r", 2, lb=[-2e3, 0.0], ub=[2e3, 10.0], init=[500.0, 5.0], scale=[1e3, 10.0], stage=0
    )
    b.constraint(r[0] + r[1], lb=-math.inf, ub=100.0, group="g", stage=0, scale=50.0)
    bounds = b.bounds()
    np.testing.assert_array_equal(bounds.lbx, [-2.0, 0.0])
    np.testing.assert_array_equal(bounds.ubx, [2.0, 1.0])
    np.testing.assert_array_equal(bounds.x0, [0.5, 0.5])
    np.testing.assert_array_equal(bounds.ubg, [2.0])
    w = np.array([0.25, 0.5])
    np.testing.assert_allclose(b.unscale(w), [250.0, 5.0])
    assert b.value(r[0] + r[1], w) == pytest.approx(255.0)
    g = ca.Function("g", [b.nlp()["x"]], [b.nlp()["g"]])
    assert float(g(w)) == pytest.approx(255.0 / 50.0)
    assert b.variable_values(w)["r"] == pytest.approx([250.0, 5.0])
    with pytest.raises(InputError, match="already declared"):
        b.variable("r", 1, stage=0)
    with pytest.raises(InputError, match="scale must be finite and positive"):
        b.variable("bad", 1, scale=0.0, stage=0)


def _hill_l1_problem(control: str) -> NLPBuilder:
    """Fuel-optimal (L1, slack form) 1 km Hill-equation transfer, the approach layer's shape.

    Hill-Clohessy-Wiltshire in radial / along-track / cross-track axes with n = 1e-3 rad/s
    (a test LTI system only), |a| <= 5e-3 m/s^2 per axis, |v| <= 1.2 m/s at every point,
    sum_i s_i with s >= |a| per stage.
    """
    n, rng, horizon, nodes = 1.0e-3, 1.0e3, 2000.0, 30
    x = ca.SX.sym("x", 6)
    a = ca.SX.sym("a", 3)
    p = ca.SX.sym("p", 0)
    xdot = ca.vertcat(
        x[3:],
        3 * n**2 * x[0] + 2 * n * x[4] + a[0],
        -2 * n * x[3] + a[1],
        -(n**2) * x[2] + a[2],
    )
    f = ca.Function("hill", [x, a, p], [xdot], ["x", "u", "p"], ["xdot"])
    b = NLPBuilder()
    acc = rng * n**2
    traj = transcribe(
        b,
        f,
        method="multiple-shooting",
        N=nodes,
        T=horizon,
        x_scale=[rng] * 3 + [rng * n] * 3,
        u_scale=acc,
        control=control,
        u_lb=-5e-3,
        u_ub=5e-3,
        x_initial=[rng, -0.5 * rng, 0.2 * rng, 0.0, 0.0, 0.0],
        x_final=np.zeros(6),
    )
    for point in traj.points:
        b.constraint(
            ca.sumsqr(point.x[3:]),
            lb=-math.inf,
            ub=1.2**2,
            group="closing-speed",
            stage=point.stage,
            time=point.time,
        )
    for k, u in enumerate(traj.U):
        slack = b.variable(f"s[{k}]", 3, lb=0.0, scale=acc, stage=k)
        b.constraint(slack - u, ub=math.inf, group="l1", stage=k, time=traj.t[k], scale=acc)
        b.constraint(slack + u, ub=math.inf, group="l1", stage=k, time=traj.t[k], scale=acc)
        b.minimize(ca.sum1(slack) * horizon / len(traj.U), scale=acc * horizon)
    return b


def test_fatrop_solves_l1_slack_problem_with_linear_controls():
    b = _hill_l1_problem("linear")
    assert b.stage_structure_issues() == []
    reference = b.solve("ipopt", IPOPT)
    sol = b.solve("fatrop", FATROP)
    assert sol.f == pytest.approx(reference.f, rel=1e-9)  # both at tol 1e-12


@pytest.mark.xfail(
    raises=NLPSolveError,
    strict=True,
    reason="measured with casadi 3.8.2: on the degenerate (LP-like) L1 slack problem with "
    "ZOH controls fatrop stalls before tol 1e-12 (dual infeasibility ~3e-8 with inertia "
    "regularisation active, 500+ iterations, success False) although the NLP is "
    "stage-structured and IPOPT converges in ~28 iterations; with 'linear' controls (above) "
    "or tol 1e-6 fatrop converges. A solver limitation, not a transcription defect.",
)
def test_fatrop_solves_l1_slack_problem_with_zoh_controls():
    b = _hill_l1_problem("zoh")
    assert b.stage_structure_issues() == []
    reference = b.solve("ipopt", IPOPT)
    sol = b.solve("fatrop", FATROP)
    assert sol.f == pytest.approx(reference.f, rel=1e-9)
