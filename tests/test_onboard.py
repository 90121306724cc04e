"""The onboard guidance solver (rvd.approach.onboard, rvd guidance) against independent truths:
the textbook CW transition matrix and a Van Loan matrix exponential for its exact ZOH; an
interior-point solution (Clarabel, sparse state formulation, matrix-exponential ZOH) of the same
convex problem for its controls; the KKT conditions checked from its outputs with those
independent matrices; and a closed loop on the exact nonlinear relative motion (CVODES) judged
by the problem's own verification tolerances and the LP optimum of `rvd solve`."""

import dataclasses
import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from references import cw_stm_closed_form
from scipy.linalg import expm

from rvd.approach import onboard as ob
from rvd.approach import solve_problem
from rvd.approach.problem import Waypoint
from rvd.cli import main
from rvd.config import load_problem
from rvd.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
MU_EARTH = 3.986004418e14  # EGM96 GM [m^3/s^2] (Lemoine et al. 1998), the point-mass field
R_EARTH = 6378136.3  # EGM96 reference radius [m]: what an altitude is measured from


@pytest.fixture(scope="module")
def problem():
    return load_problem(VBAR)


@pytest.fixture(scope="module")
def spec(problem):
    return ob.onboard_spec(problem)


@pytest.fixture(scope="module")
def solver(spec):
    return ob.guidance_function(spec, with_kkt=True)


@pytest.fixture(scope="module")
def nominal(spec):
    """The closed loop from the problem's initial state on the exact nonlinear motion."""
    return ob.closed_loop(spec)


def henderson_cw_a(n):
    """Henderson (2.20) written out by hand: x'' = 2n z' , y'' = -n^2 y, z'' = 3n^2 z - 2n x'."""
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 5] = 2 * n
    A[4, 1] = -n * n
    A[5, 2] = 3 * n * n
    A[5, 3] = -2 * n
    return A


def van_loan(A, h):
    """(Phi, Gamma) of a zero-order hold, B = [0; I], by one matrix exponential."""
    M = np.zeros((9, 9))
    M[:6, :6] = A
    M[3:6, 6:9] = np.eye(3)
    E = expm(M * h)
    return E[:6, :6], E[:6, 6:9]


def independent_condensed(spec, x0, t_go, x_f):
    """C = S E, b = S (x_f - Phi_N x0), per-component weights h: from van_loan, not rvd."""
    A = henderson_cw_a(spec.n)
    N = spec.intervals
    h0 = min(spec.sample_period, t_go)
    h = max(t_go - spec.sample_period, 0.0) / (N - 1)
    steps = [van_loan(A, h0)] + [van_loan(A, h)] * (N - 1)
    E = np.zeros((6, 3 * N))
    phi_total = np.eye(6)
    for k in reversed(range(N)):
        E[:, 3 * k:3 * k + 3] = phi_total @ steps[k][1] * spec.a_max
        phi_total = phi_total @ steps[k][0]
    S = np.asarray(spec.terminal_weights)
    weights = np.maximum(np.repeat(np.r_[h0, np.full(N - 1, h)], 3), spec.min_interval)
    return S[:, None] * E, S * (np.asarray(x_f) - phi_total @ np.asarray(x0)), weights


def call(f, x0, t_go, x_f, lam_ws=None):
    """u0 (3,), U (3, N), lam (6,), status (int), miss (6,) [, kkt (float)]."""
    out = [np.asarray(o, float) for o in f(np.asarray(x0, float), float(t_go),
                                           np.asarray(x_f, float),
                                           np.zeros(6) if lam_ws is None
                                           else np.asarray(lam_ws, float))]
    result = [out[0].ravel(), out[1], out[2].ravel(), int(out[3].item()), out[4].ravel()]
    return result + [out[5].item()] if len(out) > 5 else result


# --------------------------------------------------------------------------------------------
# Exact ZOH of CW in closed form
# --------------------------------------------------------------------------------------------


def test_cw_zoh_matches_the_textbook_stm_and_van_loan(spec):
    f = ob.cw_zoh_function()
    A = henderson_cw_a(spec.n)
    for h in (0.0, 1e-3, 27.0, 142.1, 2700.0, 2 * math.pi / spec.n, 4.0e4):
        phi, gamma = (np.asarray(m) for m in f(h, spec.n))
        scale_phi = np.abs(phi).max()
        # the textbook form in its own frame, mapped: 1e-13 of the largest entry (rounding of
        # the secular terms 6(s - nh), 3nh)
        assert np.abs(phi - cw_stm_closed_form(spec.n, h)).max() <= 1e-13 * scale_phi, h
        if h > 3e4:
            continue  # expm of |A h| ~ 50 keeps only ~1e-11 of the largest entry
        phi_ref, gamma_ref = van_loan(A, h)
        # 1e-12: expm over up to 2 orbits (|A h| <~ 15) loses a few digits; small steps are
        # exact to rounding in the closed form (o = 2 sin^2(nh/2), no cancellation)
        assert np.abs(phi - phi_ref).max() <= 1e-12 * scale_phi, h
        if h > 0:
            assert np.abs(gamma - gamma_ref).max() <= 1e-12 * np.abs(gamma_ref).max(), h
        else:
            assert np.all(gamma == 0) and np.all(phi == np.eye(6))


def test_cw_zoh_discriminates_a_frame_mix_up(spec):
    """The same closed form read in the radial/along-track frame (no mapping into Henderson's
    LVLH) or with the Coriolis sign flipped (n -> -n) fails the check above by far."""
    phi, _ = (np.asarray(m) for m in ob.cw_zoh_function()(1000.0, spec.n))
    phi_flipped, _ = (np.asarray(m) for m in ob.cw_zoh_function()(1000.0, -spec.n))
    truth = van_loan(henderson_cw_a(spec.n), 1000.0)[0]
    M3 = np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float)
    M = np.kron(np.eye(2), M3)
    unmapped = M @ cw_stm_closed_form(spec.n, 1000.0) @ M.T  # the textbook matrix itself
    assert np.abs(phi - truth).max() < 1e-10
    assert np.abs(unmapped - truth).max() > 1.0
    assert np.abs(phi_flipped - truth).max() > 1.0


# --------------------------------------------------------------------------------------------
# The spec, the Function and its pinned signature
# --------------------------------------------------------------------------------------------


def test_spec_is_read_from_the_problem(problem, spec):
    assert spec.sample_period == pytest.approx(2700.0 / 100)  # duration / intervals
    assert spec.intervals == 20 and spec.a_max == 0.005 and spec.duration == 2700.0
    a = R_EARTH + 400e3  # the file's altitude_m
    assert spec.n == pytest.approx(math.sqrt(MU_EARTH / a**3), rel=1e-12)
    assert spec.x0 == (-1000.0, 0, 0, 0, 0, 0) and spec.x_f == (-10.0, 0, 0, 0, 0, 0)
    assert (spec.position_tolerance_m, spec.velocity_tolerance_m_s) == (2.0, 2e-3)
    assert ob.onboard_spec(problem, intervals=30).intervals == 30
    with pytest.raises(InputError, match="unknown field"):
        ob.onboard_spec(problem, horizon=3)
    with pytest.raises(InputError, match="intervals"):
        ob.onboard_spec(problem, intervals=1)


def test_guidance_function_signature_is_pinned(problem, spec):
    f = ob.guidance_function(problem)
    assert f.name() == "rvd_guidance_vbar_approach"
    assert f.name_in() == ["x0", "t_go", "x_f", "lam_ws"]
    assert [f.size_in(i) for i in range(4)] == [(6, 1), (1, 1), (6, 1), (6, 1)]
    assert f.name_out() == ["u0", "U", "lam", "status", "miss"]
    assert [f.size_out(i) for i in range(5)] == [(3, 1), (3, 20), (6, 1), (1, 1), (6, 1)]
    assert all(f.sparsity_in(i).is_dense() for i in range(4))
    assert not f.has_free()
    assert ob.guidance_function(spec) is ob.guidance_function(spec)  # built once per spec
    info = ob.guidance_info(spec)
    assert [i[0] for i in info.inputs] == f.name_in() and info.outputs[1][1] == (3, 20)
    odd = dataclasses.replace(spec, name="V-bar approach #2")
    assert ob.guidance_function(odd).name() == "rvd_guidance_V_bar_approach_2"
    assert ob.guidance_name("__a__b__") == "rvd_guidance_a_b"


def test_generated_c_uses_only_libm(spec, tmp_path):
    gen = ca.CodeGenerator("guidance.c", {"with_header": False})
    gen.add(ob.guidance_function(spec))
    gen.generate(f"{tmp_path}/")
    source = (tmp_path / "guidance.c").read_text()
    includes = set(re.findall(r"#include\s*<([^>]+)>", source))
    assert includes <= {"math.h", "stdio.h", "string.h"}, includes
    called = set(re.findall(r"\b(sin|cos|sqrt|fabs|fmin|fmax|exp|log|pow|atan2)\(", source))
    assert called <= {"sin", "cos", "sqrt", "fabs", "fmin", "fmax"}, called
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", source)


def test_float_variant_differs_in_the_status_tolerance_only(spec, nominal):
    """The Function the float build is generated from: the same outputs, evaluated in double,
    but for status (a looser tolerance: 0 wherever the double one is 0, and 1 where the
    residual exceeds even that)."""
    f64, f32 = ob.guidance_function(spec), ob.guidance_function(spec, precision="float")
    assert f32.name() == f64.name() and f32.name_in() == f64.name_in()
    for x0 in (spec.x0, (-5000.0, 200.0, 1500.0, 2.0, 0.1, -1.0)):
        for t_go in (spec.duration, 300.0):
            a = f64(x0, t_go, spec.x_f, np.zeros(6))
            b = f32(x0, t_go, spec.x_f, np.zeros(6))
            for k in (0, 1, 2, 4):
                assert np.array_equal(np.asarray(a[k]), np.asarray(b[k]))
            assert int(b[3]) <= int(a[3])
    unreachable = f32((-5000.0, 200.0, 1500.0, 2.0, 0.1, -1.0), 300.0, spec.x_f, np.zeros(6))
    assert int(unreachable[3]) == 1  # its residual is metres, not rounding
    with pytest.raises(InputError, match="precision"):
        ob.guidance_function(spec, precision="half")


# --------------------------------------------------------------------------------------------
# The controls against an independent solution of the same convex problem
# --------------------------------------------------------------------------------------------

#: |u - u_ref| / a_max: the two agree to 5e-9 on these states (Clarabel at tol 1e-12; at 1e-11
#: it is off by up to 2e-7 and moves towards the Newton solution as its tolerance tightens)
U_TOL = 1e-6


def test_first_control_equals_clarabel_at_the_initial_state(spec, solver):
    u0, U, lam, status, miss, kkt = call(solver, spec.x0, spec.duration, spec.x_f)
    ref = ob.reference_solution(spec, spec.x0, spec.duration)
    assert ref.status == "Solved"
    assert int(status) == 0 and float(kkt) <= spec.kkt_tol
    assert np.abs(u0.ravel() - ref.u0).max() <= U_TOL * spec.a_max
    assert np.abs(U - ref.U).max() <= U_TOL * spec.a_max
    # the reference's optimum is not a bang-bang guess: a small burn toward the Earth now
    assert ref.u0[2] > 0.1 * spec.a_max and abs(ref.u0[0]) < 1e-9


def test_first_control_equals_clarabel_near_the_nominal_trajectory(spec, solver, nominal):
    rng = np.random.default_rng(20240611)
    errors, statuses = [], []
    for _ in range(100):
        k = int(rng.integers(0, spec.steps))
        x, t_go, lam_nominal = nominal.x[k], nominal.t_go[k], nominal.lam[k]
        span = max(np.linalg.norm(x[:3] - np.asarray(spec.x_f[:3])), 1.0)
        x = x + np.r_[rng.normal(0, 0.05 * span, 3), rng.normal(0, 5e-5 * span, 3)]
        ref = ob.reference_solution(spec, x, t_go)
        assert ref.status in ("Solved", "AlmostSolved")
        for lam_ws in (None, lam_nominal):  # cold start, and warm from the nominal multiplier
            u0, U, _, status, _, _ = call(solver, x, t_go, spec.x_f, lam_ws)
            statuses.append(int(status))
            errors.append(max(np.abs(u0.ravel() - ref.u0).max(), np.abs(U - ref.U).max()))
    assert statuses == [0] * len(statuses)
    assert max(errors) <= U_TOL * spec.a_max


def test_planned_controls_respect_the_thrust_bound(spec, solver):
    rng = np.random.default_rng(7)
    for _ in range(60):  # anywhere, reachable or not
        x = np.r_[rng.uniform(-2000, 2000, 3), rng.uniform(-1, 1, 3)]
        u0, U, *_ = call(solver, x, rng.uniform(1.0, 2700.0), spec.x_f)
        assert np.abs(U).max() <= spec.a_max  # exactly: a_max times a clipped |v| <= 1
        assert np.array_equal(u0.ravel(), U[:, 0])


# --------------------------------------------------------------------------------------------
# Closed loop: the problem from its initial state, exact nonlinear truth
# --------------------------------------------------------------------------------------------


def test_nominal_closed_loop_converges_and_satisfies_kkt(spec, solver, nominal):
    assert nominal.status.tolist() == [0] * spec.steps
    S = np.asarray(spec.terminal_weights)
    for k in (0, 30, 60, 90, 98, 99):
        x, t_go, lam_ws = nominal.x[k], nominal.t_go[k], nominal.lam[k - 1] if k else None
        u0, U, lam, status, miss, kkt = call(solver, x, t_go, spec.x_f, lam_ws)
        lam = lam.ravel()
        C, b, w = independent_condensed(spec, x, t_go, spec.x_f)
        v = U.T.ravel() / spec.a_max
        # stationarity in v: each v_i minimizes w_i (|v| + beta/2 v^2) + (C^T lam)_i v on [-1, 1]
        g = C.T @ lam / w
        s = np.sign(g) * np.maximum(np.abs(g) - 1.0, 0.0)
        assert np.abs(v - np.clip(-s / spec.beta, -1, 1)).max() <= 1e-9
        # the terminal condition: S (x_N - x_f) = eps lam, x_N by the independent ZOH
        residual = C @ v - b
        assert np.abs(residual - spec.eps * lam).max() <= 1e-6  # kkt_tol, S-scaled metres
        assert np.abs(miss.ravel() - residual / S).max() <= 1e-9 * max(1.0, np.abs(b).max())
        assert int(status) == 0 and float(kkt) <= spec.kkt_tol


def test_closed_loop_reaches_the_final_state_on_the_nonlinear_model(problem, spec, nominal):
    assert nominal.truth.startswith("nonlinear (2.9)")
    assert nominal.miss_position_m <= problem.position_tolerance_m
    assert nominal.miss_velocity_m_s <= problem.velocity_tolerance_m_s
    assert nominal.within_tolerance
    assert nominal.t[-1] == pytest.approx(problem.horizon.duration_s)
    lp = solve_problem(problem)  # rvd solve's LP optimum (100 intervals, exact ZOH)
    assert lp.status == "optimal"
    # the shrinking horizon pays for its 20 intervals and the beta/2 |v|^2 term (+9 %
    # measured); a closed loop cannot beat the open-loop optimum by more than the CW model
    # error of the arc is worth
    assert 0.98 * lp.delta_v_m_s <= nominal.delta_v_m_s <= 1.10 * lp.delta_v_m_s
    flown = float(np.sum(np.diff(nominal.t)[:, None] * np.abs(nominal.u)))
    assert nominal.delta_v_m_s == pytest.approx(flown, rel=1e-12)


def test_closed_loop_takes_any_callable_with_the_signature(spec, solver):
    f = ob.guidance_function(spec)

    def wrapped(x0, t_go, x_f, lam_ws):  # what a ctypes wrapper of the C export returns
        return [np.asarray(o, float).ravel(order="F") for o in f(x0, t_go, x_f, lam_ws)]

    direct = ob.closed_loop(spec, f, truth="cw")
    through = ob.closed_loop(spec, wrapped, truth="cw")
    assert np.array_equal(direct.u, through.u)
    assert direct.status.tolist() == [0] * spec.steps
    # on its own model the loop ends where the last 27 s burn can put it: mm and um/s
    assert direct.miss_position_m < 0.02 and direct.miss_velocity_m_s < 1e-5


# --------------------------------------------------------------------------------------------
# Bad inputs of the Function
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("t_go", [0.0, -10.0, math.nan, math.inf, -math.inf])
def test_bad_time_to_go_gives_status_2_and_no_thrust(spec, solver, t_go):
    u0, U, lam, status, miss, _ = call(solver, spec.x0, t_go, spec.x_f, np.ones(6))
    assert int(status) == 2 and ob.STATUS_WORDS[2] == "bad_time"
    assert np.all(u0 == 0) and np.all(U == 0) and np.all(lam == 0)
    assert np.allclose(miss.ravel(), np.asarray(spec.x0) - np.asarray(spec.x_f))


def test_non_finite_state_or_warm_start(spec, solver):
    u0, U, lam, status, *_ = call(solver, [math.nan, 0, 0, 0, 0, 0], 1000.0, spec.x_f)
    assert int(status) == 1 and np.all(u0 == 0) and np.all(U == 0) and np.all(lam == 0)
    cold = call(solver, spec.x0, spec.duration, spec.x_f)
    for bad in (np.full(6, math.nan), np.full(6, math.inf), np.full(6, 1e300)):
        got = call(solver, spec.x0, spec.duration, spec.x_f, bad)
        assert np.array_equal(got[0], cold[0]) and int(got[3]) == 0  # the start ignores it


def test_short_time_to_go(spec, solver):
    """Below one sample period the plan is one interval of t_go; at zero length it is empty."""
    x = np.asarray(spec.x_f) + np.r_[0.5, 0.0, 0.2, 0.0, 0.0, 0.0]
    for t_go in (1e-6, 10.0, 27.0, 40.0):
        u0, U, _, status, miss, _ = call(solver, x, t_go, spec.x_f)
        assert int(status) == 0
        ref = ob.reference_solution(spec, x, t_go)
        assert np.abs(U - ref.U).max() <= U_TOL * spec.a_max
        t, xs = ob.planned_trajectory(spec, x, t_go, U)
        assert t[-1] == pytest.approx(t_go)
        assert np.abs(xs[-1] - np.asarray(spec.x_f) - miss.ravel()).max() <= 1e-9


# --------------------------------------------------------------------------------------------
# Problems the solver cannot represent
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "what"), [
    ("rbar_cone_approach", r"\[\[constraint\]\] approach-cone"),
    ("elliptic_nonlinear", r"\[dynamics\] model = 'nonlinear'"),
    ("out_of_plane_correction", r"\[objective\] kind = 'fuel-l2'"),
    ("final_approach_closing_speed", "approach-cone, closing-speed, plume-impingement"),
])
def test_problems_it_cannot_represent_are_refused(name, what):
    path = f"ocp/{name}.toml"
    problem = load_problem(ROOT / path)
    problem = dataclasses.replace(problem, source=path)
    with pytest.raises(InputError, match=what) as info:
        ob.onboard_spec(problem)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    assert message.endswith("the onboard guidance solver handles CW problems with thrust "
                            "bounds only")
    with pytest.raises(InputError):
        ob.guidance_function(problem)


def test_waypoints_free_time_and_other_objectives_are_refused(problem):
    waypoint = Waypoint(1000.0, (-500.0, 0.0, 0.0), None, 0)
    free = dataclasses.replace(problem.horizon, duration_s=None, max_duration_s=3000.0)
    for changes, what in [({"waypoints": (waypoint,)}, r"\[\[waypoint\]\]"),
                          ({"horizon": free}, "free final time"),
                          ({"objective_weights": {"energy": 1.0}}, "kind = 'energy'"),
                          ({"objective_weights": {"fuel-l1": 1.0, "time": 0.1}},
                           "weights fuel-l1, time")]:
        with pytest.raises(InputError, match=what):
            ob.onboard_spec(dataclasses.replace(problem, **changes))


# --------------------------------------------------------------------------------------------
# rvd guidance
# --------------------------------------------------------------------------------------------

NUMBER = r"-?\d\.\d{12}e[+-]\d{2,3}"


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_prints_the_pinned_two_lines(spec, capsys):
    code, out, err = run(["guidance", VBAR, "--state", "-1e3", "0", "0", "0", "0", "0"], capsys)
    assert code == 0 and err == ""
    lines = out.split("\n")
    assert len(lines) == 3 and lines[2] == ""  # exactly two lines
    assert re.fullmatch(f"{NUMBER} {NUMBER} {NUMBER}", lines[0]), lines[0]
    assert lines[1] == "status: 0 converged"
    u0 = call(ob.guidance_function(spec), spec.x0, spec.duration, spec.x_f)[0].ravel()
    assert lines[0] == " ".join(f"{v:.12e}" for v in u0)  # C's printf %.12e
    ref = ob.reference_solution(spec, spec.x0, spec.duration)
    assert np.abs(np.array(lines[0].split(), float) - ref.u0).max() <= U_TOL * spec.a_max


def test_cli_time_to_go_and_bad_time(spec, capsys):
    x = [-500.0, 10.0, 20.0, 0.1, 0.0, -0.05]
    code, out, _ = run(["guidance", VBAR, "--state", *x, "--time-to-go", "1350"], capsys)
    u0 = call(ob.guidance_function(spec), x, 1350.0, spec.x_f)[0].ravel()
    assert code == 0 and out.splitlines()[0] == " ".join(f"{v:.12e}" for v in u0)
    code, out, _ = run(["guidance", VBAR, "--state", *x, "--time-to-go", "0"], capsys)
    assert code == 0
    assert out == " ".join([f"{0.0:.12e}"] * 3) + "\nstatus: 2 bad_time\n"


@pytest.mark.parametrize(("args", "match"), [
    (["nothere.toml", "--state", "1", "2", "3", "4", "5", "6"], "does not exist"),
    ([ROOT / "ocp" / "rbar_cone_approach.toml", "--state", "0", "0", "500", "0", "0", "0"],
     "approach-cone: the onboard guidance solver handles CW problems"),
    ([ROOT / "ocp" / "elliptic_nonlinear.toml", "--state", "0", "0", "0", "0", "0", "0"],
     "model = 'nonlinear'"),
    ([VBAR, "--state", "-1000", "0", "0", "0", "0"], "needs 6 numbers"),
    ([VBAR, "--state", "-1000", "0", "0", "0", "0", "0", "0"], "needs 6 numbers"),
    ([VBAR, "--state", "nan", "0", "0", "0", "0", "0"], "not a finite number"),
    ([VBAR, "--state", "-inf", "0", "0", "0", "0", "0"], "not a finite number"),
    ([VBAR, "--state", "1e999", "0", "0", "0", "0", "0"], "not a finite number"),
    ([VBAR, "--state", "x", "0", "0", "0", "0", "0"], "not a number"),
    ([VBAR, "--state", "-1000", "0", "0", "0", "0", "0", "--time-to-go", "inf"],
     "--time-to-go: 'inf' is not a finite number"),
    ([VBAR], "--state X Y Z VX VY VZ is required"),
])
def test_cli_bad_input_is_exit_2_with_one_line(args, match, capsys):
    code, out, err = run(["guidance", *args], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("rvd guidance: error: ")
    assert match in err, err
