"""Flat-Earth strapdown INS / aircraft model (Lovren & Pieper 1997, issue 10): the nonlinear
equations against independent forms, the trims against the digest's table and closed forms,
the automatic linearization against central differences and against the paper's hand-derived
model (41)-(89) (rvd.sins.paper, written out separately), the high-alpha difference term by
term (items S1, S6, S7 of the digest §4), the Navion's modes against Nelson, a flipped-sign
mutation, and the linear covariance of the INS errors against a Monte Carlo.

Independent truths: the body-axis equations (1) and Euler's (77) in numpy; the expanded (58);
the closed-form zero-alpha trim speed and the turn's specific force; the digest's trim and
Jacobian tables (its own numpy scripts); central differences; the paper's hand derivation;
Nelson's published eigenvalues; a Monte Carlo of the nonlinear mechanization.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy import stats
from scipy.optimize import brentq

from rvd import registry
from rvd.errors import InputError, SolveError
from rvd.sins import budget, paper
from rvd.sins import equations as eq
from rvd.sins.aircraft import G0, load_aircraft, parse_aircraft
from rvd.sins.linearize import jacobian_function, linearize, trim

RHO0 = 1.225


@pytest.fixture(scope="module")
def navion():
    return load_aircraft("navion")


@pytest.fixture(scope="module")
def synthetic():
    return load_aircraft("synthetic_all_terms")


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def dcm_body_from_ned(roll, pitch, yaw):
    def r1(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])

    def r2(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])

    def r3(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])

    return r1(roll) @ r2(pitch) @ r3(yaw)


def rel_err(X, Y):
    return float(np.max(np.abs(X - Y)) / max(np.max(np.abs(Y)), 1e-300))


def random_state(rng, V=45.0):
    return np.r_[V, rng.uniform(-0.15, 0.15), rng.uniform(-0.1, 0.25),
                 rng.uniform(-0.4, 0.4, 3), rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3),
                 rng.uniform(-3, 3), 0.0, 0.0, -500.0]


# --------------------------------------------------------------------------------------------
# Nonlinear equations
# --------------------------------------------------------------------------------------------


def test_C_wind_from_body_is_the_printed_matrix_and_48_is_its_small_angle_form():
    C = registry.function("rvd_sins_C_wind_from_body")
    a, b = 0.2, -0.1
    ca_, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    printed = np.array([[ca_ * cb, sb, sa * cb], [-ca_ * sb, cb, -sa * sb], [-sa, 0, ca_]])
    got = np.asarray(C(a, b))
    assert np.allclose(got, printed, atol=1e-15)
    assert np.allclose(got @ got.T, np.eye(3), atol=1e-15)
    # v^b = C_w^b [V, 0, 0] has alpha = atan2(w, u), beta = asin(v / V) (signs of §1.1)
    vb = got.T @ np.array([50.0, 0, 0])
    assert math.isclose(math.atan2(vb[2], vb[0]), a) and math.isclose(math.asin(vb[1] / 50), b)
    # (48) differs by second-order terms only: halving the angles quarters the error
    sa48 = lambda a, b: np.array([[1, b, a], [-b, 1, 0], [-a, 0, 1]])  # noqa: E731
    e1 = np.max(np.abs(np.asarray(C(a, b)) - sa48(a, b)))
    e2 = np.max(np.abs(np.asarray(C(a / 2, b / 2)) - sa48(a / 2, b / 2)))
    assert 3.5 < e1 / e2 < 4.5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wind_axis_model_16_gives_the_body_axis_equations_1(synthetic, seed):
    # (16a)-(16d) (V, beta, alpha rates with the implicit alpha-dot / beta-dot solved) must give
    # the v^b-dot of the body-axis equation (1): -omega x v + F/m + C_i^b g^i.
    rng = np.random.default_rng(seed)
    x = random_state(rng)
    u = np.array([0.05, -0.08, 0.03, 0.6])
    p = synthetic.parameters(1.1, G0)
    xdot = np.asarray(registry.function("rvd_aircraft_xdot")(x, u, p)).ravel()
    terms = registry.function("rvd_aircraft_terms")(x, u, p)
    F_aero_wind, F_thrust = np.asarray(terms[4]).ravel(), np.asarray(terms[5]).ravel()
    V, beta, alpha, omega = x[0], x[1], x[2], x[3:6]
    C_bw = np.asarray(eq.C_wind_from_body(alpha, beta), float)
    vb = V * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                       math.sin(alpha) * math.cos(beta)])
    gb = dcm_body_from_ned(*x[6:9]) @ np.array([0, 0, G0])
    vbdot_1 = -np.cross(omega, vb) + (C_bw.T @ F_aero_wind + F_thrust) / synthetic.mass + gb
    # dv^b/d(V, beta, alpha), digest §3.8
    J = np.column_stack([vb / V,
                         V * np.array([-math.cos(alpha) * math.sin(beta), math.cos(beta),
                                       -math.sin(alpha) * math.sin(beta)]),
                         V * np.array([-math.sin(alpha) * math.cos(beta), 0,
                                       math.cos(alpha) * math.cos(beta)])])
    vbdot_16 = J @ xdot[0:3]
    assert np.allclose(vbdot_16, vbdot_1, rtol=0, atol=1e-12 * np.max(np.abs(vbdot_1)) + 1e-13)
    # the registered force equations: (1) gives the same v^b-dot, and (7) holds exactly
    fe = registry.function("rvd_aircraft_force_equations")
    vdot_fn, residual = (np.asarray(m).ravel() for m in fe(x, u, p, xdot))
    assert np.allclose(vdot_fn, vbdot_1, atol=1e-12)
    assert np.max(np.abs(residual)) < 1e-12
    wrong = xdot.copy()
    wrong[2] += 1e-3  # discriminate: another alpha-dot breaks (7)
    assert np.max(np.abs(np.asarray(fe(x, u, p, wrong)[1]))) > 1e-3
    # the alpha-dot, beta-dot used in the coefficients are the model's own rates
    assert math.isclose(float(terms[0]), xdot[2], rel_tol=1e-12)
    assert math.isclose(float(terms[1]), xdot[1], rel_tol=1e-12)
    # and the position rate is C_b^i v^b
    assert np.allclose(xdot[9:12], dcm_body_from_ned(*x[6:9]).T @ vb, atol=1e-12)


def test_omegadot_78_equals_eulers_equation_77_with_jxz():
    rng = np.random.default_rng(5)
    f = registry.function("rvd_aircraft_omegadot")
    Jx, Jy, Jz, Jxz = 1420.9, 4067.45, 4786.04, 450.0
    J = np.array([[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]])  # (2), xz symmetry
    for _ in range(3):
        w, M = rng.normal(size=3), rng.normal(size=3) * 1e3
        expect = np.linalg.solve(J, M - np.cross(w, J @ w))
        got = np.asarray(f(w, M, [Jx, Jy, Jz, Jxz])).ravel()
        assert np.allclose(got, expect, rtol=1e-12, atol=1e-14)
    # discriminate: the sign of the product of inertia matters
    bad = np.linalg.solve(np.array([[Jx, 0, Jxz], [0, Jy, 0], [Jxz, 0, Jz]]),
                          M - np.cross(w, J @ w))
    assert not np.allclose(got, bad, rtol=1e-3)


def test_gravity_wind_is_the_expanded_58():
    f = registry.function("rvd_sins_gravity_wind")
    a, b, ph, th, ps, g = 0.15, -0.07, 0.4, 0.12, 2.0, G0
    ca_, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    cph, sph, cth, sth = math.cos(ph), math.sin(ph), math.cos(th), math.sin(th)
    expanded = g * np.array([
        -ca_ * cb * sth + sb * sph * cth + sa * cb * cph * cth,
        ca_ * sb * sth + cb * sph * cth - sa * sb * cph * cth,
        sa * sth + ca_ * cph * cth])
    assert np.allclose(np.asarray(f(a, b, [ph, th, ps], g)).ravel(), expanded, atol=1e-14)


def test_gyro_28_and_accelerometer_67_error_models_term_by_term():
    fb = np.array([1.5, -2.0, -9.0])
    gyro = registry.function("rvd_sins_gyro_error")
    accel = registry.function("rvd_sins_accel_error")
    # gyro y: input y, output z, spin x; one coefficient at a time
    fi, fo, fs = fb[1], fb[2], fb[0]
    expect = [fi, fo, fs, fi * fi, fi * fo, fi * fs, fo * fs, fs * fs]
    for j, e in enumerate(expect):
        K = np.zeros((3, 8))
        K[1, j] = 1.0
        assert np.allclose(np.asarray(gyro(fb, K)).ravel(), [0, e, 0], atol=1e-15), j
    # accelerometer z: input z, output x, pendulous y; a mixed set adds up
    K = np.zeros((3, 8))
    K[2] = [1e-4, 2e-4, 3e-4, 1e-5, 2e-5, 3e-5, 4e-5, 5e-5]
    fi, fo, fp = fb[2], fb[0], fb[1]
    e = (1e-4 * fi + 2e-4 * fo + 3e-4 * fp + 1e-5 * fi**2 + 2e-5 * fi * fo + 3e-5 * fi * fp
         + 4e-5 * fo * fp + 5e-5 * fp**2)
    assert np.allclose(np.asarray(accel(fb, K)).ravel(), [0, 0, e], rtol=1e-14)


# --------------------------------------------------------------------------------------------
# Trim
# --------------------------------------------------------------------------------------------


def zero_alpha_speed(ac, rho=RHO0):
    """Closed form: at alpha = 0 (q = 0) the elevator cancels C_M0 + C_MV nu and the lift
    q S C_L balances the weight (the thrust is along the velocity)."""
    a = ac.aero

    def lift_minus_weight(V):
        nu = V / ac.speed_ref - 1
        de = -(a["CM0"] + a["CM_V"] * nu) / a["CM_de"]
        CL = a["CL0"] + a["CL_V"] * nu + a["CL_de"] * de
        return 0.5 * rho * V**2 * ac.wing_area * CL - ac.mass * G0

    return brentq(lift_minus_weight, 20, 200, xtol=1e-14)


@pytest.mark.parametrize("V, alpha_deg, de_deg, dth", [
    (53.6448, -0.0544, 0.0403, 0.37427), (40.0, 4.3145, -3.1926, 0.31437),
    (32.0, 9.7745, -7.2329, 0.28911)])
def test_navion_straight_level_trims_match_the_digest_table(navion, V, alpha_deg, de_deg, dth):
    tr = trim(navion, V, rho=RHO0)
    # the digest's table (its own numpy model) to its printed digits
    assert abs(math.degrees(tr.x[2]) - alpha_deg) < 1e-4
    assert abs(math.degrees(tr.u[1]) - de_deg) < 1e-4
    assert abs(tr.u[3] - dth) < 1e-5
    assert tr.x[7] == pytest.approx(tr.x[2], abs=1e-14)  # level: pitch = alpha
    xdot = np.asarray(registry.function("rvd_aircraft_xdot")(tr.x, tr.u, tr.p)).ravel()
    assert np.max(np.abs(xdot[0:9])) < 1e-10 and abs(xdot[11]) < 1e-10


def test_zero_alpha_trim_is_at_the_closed_form_speed(navion):
    V = zero_alpha_speed(navion)
    assert V == pytest.approx(math.sqrt(2 * navion.mass * G0 / (RHO0 * navion.wing_area * 0.41)))
    assert V == pytest.approx(53.3815, abs=1e-4)  # the digest's V*
    tr = trim(navion, V, rho=RHO0)
    assert abs(tr.x[2]) < 1e-12 and abs(tr.u[1]) < 1e-12


def test_steady_turn_trim(navion):
    V, rate = 50.0, math.radians(8.0)
    tr = trim(navion, V, 500.0, turn_rate=rate)
    xdot = np.asarray(registry.function("rvd_aircraft_xdot")(tr.x, tr.u, tr.p)).ravel()
    assert np.max(np.abs(xdot[0:6])) < 1e-10
    assert np.allclose(xdot[6:9], [0, 0, rate], atol=1e-12)  # roll, pitch steady; yaw turning
    # the accelerometers read f = a - g with a the centripetal V * rate, horizontal
    f_body = np.asarray(registry.function("rvd_aircraft_terms")(tr.x, tr.u, tr.p)[7]).ravel()
    assert np.linalg.norm(f_body) == pytest.approx(math.hypot(G0, V * rate), rel=1e-10)
    # banked to the right for a right turn, beta = 0 by construction
    assert tr.x[6] > 0 and tr.x[1] == 0


def test_trim_refuses_stall_and_unreachable_and_reports_non_convergence(navion, synthetic):
    with pytest.raises(InputError, match="below the stall speed 28.8"):
        trim(navion, 25.0, rho=RHO0)
    with pytest.raises(InputError, match="throttle 1.29"):
        trim(navion, 150.0, rho=RHO0)
    with pytest.raises(SolveError, match="did not converge"):
        trim(navion, 50.0, rho=RHO0, max_iter=1)
    # no elevator authority and a pitching moment to cancel: Newton cannot converge
    with pytest.raises(SolveError):
        trim(synthetic.with_aero(CM_de=0.0, CM_alpha=0.0), 50.0, rho=RHO0)


# --------------------------------------------------------------------------------------------
# Automatic linearization
# --------------------------------------------------------------------------------------------


def central_differences(x, u, p):
    f = registry.function("rvd_aircraft_xdot")

    def F(xx, uu):
        return np.asarray(f(xx, uu, p)).ravel()[0:9]

    A, B = np.zeros((9, 9)), np.zeros((9, 4))
    for j in range(9):
        h = 1e-5 * max(1.0, abs(x[j]))
        d = np.zeros(12)
        d[j] = h
        A[:, j] = (F(x + d, u) - F(x - d, u)) / (2 * h)
    for j in range(4):
        h = 1e-6
        d = np.zeros(4)
        d[j] = h
        B[:, j] = (F(x, u + d) - F(x, u - d)) / (2 * h)
    return A, B


def euler_jacobians(x, u, p):
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", 4)
    xdot = eq.aircraft_xdot(xs, us, ca.DM(p))[0:9]
    J = ca.Function("J", [xs, us], [ca.jacobian(xdot, xs[0:9]), ca.jacobian(xdot, us)])
    return (np.asarray(m) for m in J(x, u))


@pytest.mark.parametrize("case", ["zero_alpha", "high_alpha", "turn", "untrimmed"])
def test_automatic_A_B_equal_central_differences(navion, synthetic, case):
    if case == "untrimmed":
        rng = np.random.default_rng(7)
        x, u, p = random_state(rng), np.array([0.02, -0.05, 0.04, 0.5]), synthetic.parameters(1.0)
    else:
        ac = synthetic if case == "turn" else navion
        V = {"zero_alpha": zero_alpha_speed(navion), "high_alpha": 32.0, "turn": 45.0}[case]
        rate = math.radians(10.0) if case == "turn" else 0.0
        tr = trim(ac, V, rho=RHO0, turn_rate=rate)
        x, u, p = tr.x, tr.u, tr.p
    A_E, B_E = euler_jacobians(x, u, p)
    A_fd, B_fd = central_differences(x, u, p)
    # 1e-7 relative: central differences with h ~ 1e-5 are accurate to ~h^2 and ~eps/h ~ 1e-11
    assert np.allclose(A_E, A_fd, rtol=1e-7, atol=1e-7 * np.max(np.abs(A_fd)))
    assert np.allclose(B_E, B_fd, rtol=1e-7, atol=1e-7 * np.max(np.abs(B_fd)))
    # the registered linear model is this Jacobian mapped to the paper's coordinates (1.2b)
    A, B, _, _ = (np.asarray(m) for m in jacobian_function()(x, u, p))
    T = np.eye(9)
    T[6:9, 6:9] = np.asarray(eq.euler_rate_matrix(ca.DM(x[6:9])))
    assert np.allclose(A, T @ A_fd @ np.linalg.inv(T), rtol=1e-7,
                       atol=1e-7 * np.max(np.abs(A_fd)))
    assert np.allclose(B, T @ B_fd, rtol=1e-7, atol=1e-7 * np.max(np.abs(B_fd)))


def test_attitude_rows_are_89_in_a_steady_turn(synthetic):
    # (89): phi-dot = -Omega_ib^b phi + d omega (+ eps_g): exact to first order, and the
    # Euler-angle Jacobian mapped by H must reproduce it in a rotating reference
    tr = trim(synthetic, 45.0, rho=RHO0, turn_rate=math.radians(10.0))
    lin = linearize(tr)
    w0 = tr.x[3:6]
    assert np.linalg.norm(w0) > 0.1
    assert np.allclose(lin.A[6:9, 6:9], -skew(w0), atol=1e-12)
    assert np.allclose(lin.A[6:9, 3:6], np.eye(3), atol=1e-12)
    assert np.allclose(lin.A[6:9, 0:3], 0, atol=1e-12) and np.allclose(lin.B[6:9], 0)
    assert np.allclose(lin.E_g[6:9], np.eye(3), atol=1e-12)
    # the sensor errors do not enter the moment equations (R13)
    assert np.all(lin.E_g[3:6] == 0) and np.all(lin.E_a[3:6] == 0)


def test_psi_and_theta_of_table_I_against_the_frames_themselves(synthetic):
    # Table I: C_b'^w' = (I - [psi x]) C_b^w, C_i^w' = (I - [theta x]) C_i^w; perturb the
    # flow angles and the body attitude (C_i^b' = exp(-[phi x]) C_i^b) and read psi, theta off
    # the rotation matrices; the linear maps (42) exact and (1.2a) must agree to O(eps^2).
    from scipy.linalg import expm

    from rvd.frames import euler321_from_dcm

    tr = trim(synthetic, 45.0, rho=RHO0, turn_rate=math.radians(10.0))
    lin = linearize(tr)
    x0 = tr.x.copy()
    x0[1] = 0.05  # a sideslipping reference, so that psi_x = -dalpha sin(beta0) shows
    lin_b = linearize(type(tr)(**{**tr.__dict__, "x": x0}))
    C_bw = lambda x: np.asarray(eq.C_wind_from_body(x[2], x[1]), float)  # noqa: E731
    C_ib = lambda x: dcm_body_from_ned(*x[6:9])  # noqa: E731

    def vee_err(E):  # [v x] ~ I - E
        W = 0.5 * (E.T - E)
        return np.array([W[2, 1], W[0, 2], W[1, 0]])

    errs = []
    for eps in (1e-3, 5e-4):
        z = eps * np.array([0, 0.7, -0.4, 0, 0, 0, 0.3, -0.8, 0.5])
        x = x0.copy()
        x[1] += z[1]
        x[2] += z[2]
        C_new = expm(-skew(z[6:9])) @ C_ib(x0)
        yaw, pitch, roll = np.asarray(euler321_from_dcm(ca.DM(C_new)), float).ravel()
        x[6:9] = [roll, pitch, yaw]
        assert np.allclose(C_ib(x), C_new, atol=1e-14)
        psi = vee_err(C_bw(x) @ C_bw(x0).T)
        theta = vee_err((C_bw(x) @ C_ib(x)) @ (C_bw(x0) @ C_ib(x0)).T)
        errs.append((np.linalg.norm(psi - lin_b.psi_map @ z), np.linalg.norm(
            theta - lin_b.theta_map @ z), np.linalg.norm(lin_b.theta_map @ z)))
    (p1, t1, size), (p2, t2, _) = errs
    assert p1 < 1e-2 * size and t1 < 1e-2 * size  # second order: ~eps of the first
    assert 3.0 < p1 / p2 < 5.0 and 3.0 < t1 / t2 < 5.0  # errors quarter when eps halves
    # the small-angle (42) (psi_x = 0) is only first-order right at beta0 != 0
    assert abs(lin_b.psi_map[0, 2]) == pytest.approx(math.sin(0.05))
    assert lin.psi_map[0, 2] == 0.0


# --------------------------------------------------------------------------------------------
# Against the paper's hand-derived model (41)-(89)
# --------------------------------------------------------------------------------------------


def hand(ac, tr, approx):
    return paper.hand_model(ac, tr.speed, tr.x[2], tr.x[7], tr.u, tr.rho, approx)


#: sins_flat_earth.md §5: the linear model at the alpha0 = 0 trim (Navion, V = 53.3815 m/s)
DIGEST_A = np.array([
    [-0.04481, 0, 1.91349, 0, 0, 0, 0, -9.80665, 0],
    [0, -0.27512, 0, 0, 0, -1, 0.18371, 0, 0],
    [-0.00688, 0, -2.01184, 0, 0.97229, 0, 0, 0, 0],
    [0, -15.81852, 0, -8.35716, 0, 2.18101, 0, 0, 0],
    [0.00622, 0, -6.88501, 0, -2.94466, 0, 0, 0, 0],
    [0, 4.50587, 0, -0.34796, 0, -0.75643, 0, 0, 0],
    [0, 0, 0, 1, 0, 0, 0, 0, 0],
    [0, 0, 0, 0, 1, 0, 0, 0, 0],
    [0, 0, 0, 0, 0, 1, 0, 0, 0]])
DIGEST_B = np.array([
    [0, 0, 0, 3.20672], [0, 0, 0.07035, 0], [0, -0.15906, 0, 0], [-28.64434, 0, 22.87272, 0],
    [0, -11.6188, 0, 0], [-0.22212, 0, -4.56934, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])


def test_paper_model_equals_the_jacobian_at_the_zero_alpha_trim(navion):
    tr = trim(navion, zero_alpha_speed(navion), rho=RHO0)
    lin, h = linearize(tr), hand(navion, tr, paper.PAPER)
    for M, H in ((lin.A, h.A), (lin.B, h.B), (lin.E_g, h.E_g), (lin.E_a, h.E_a)):
        assert rel_err(H, M) < 1e-9
    # and the digest's printed matrices (its own numpy derivation), to their 5 decimals
    assert np.allclose(lin.A, DIGEST_A, rtol=0, atol=6e-6)
    assert np.allclose(lin.B, DIGEST_B, rtol=0, atol=6e-6)


def test_paper_model_with_every_term_at_zero_alpha(synthetic):
    # the synthetic set has C_Dq, C_Dadot != 0: (69) drops f_xb^q, f_xb^adot (item S6) even at
    # alpha0 = 0, so the paper's model equals the Jacobian once S6 is restored, and differs by
    # exactly those two terms otherwise
    tr = trim(synthetic, zero_alpha_speed(synthetic), rho=RHO0)
    assert abs(tr.x[2]) < 1e-12
    lin = linearize(tr)
    h = hand(synthetic, tr, paper.Approximations(S1=True, S6=False, S7=False))
    for M, H in ((lin.A, h.A), (lin.B, h.B), (lin.E_g, h.E_g), (lin.E_a, h.E_a)):
        assert rel_err(H, M) < 1e-9
    D = hand(synthetic, tr, paper.PAPER).A - lin.A
    a = synthetic.aero
    Q = 0.5 * RHO0 * tr.speed**2 * synthetic.wing_area / synthetic.mass
    hc = synthetic.chord / (2 * tr.speed)
    # predicted: -(f_xb^q e_q + f_xb^adot * alpha-dot row), f_xb^q = -Q hc C_Dq at alpha0 = 0
    predicted = np.zeros(9)
    predicted[4] = Q * hc * a["CD_q"]
    predicted += Q * hc * a["CD_adot"] * lin.A[2]
    assert np.allclose(D[0], predicted, rtol=1e-9, atol=1e-12)
    assert np.allclose(D[1:], 0, atol=1e-12)


def test_exact_hand_model_equals_the_jacobian_at_high_alpha_and_in_a_climb(navion, synthetic):
    for ac, V, gamma in ((navion, 32.0, 0.0), (synthetic, 36.0, math.radians(6.0))):
        tr = trim(ac, V, rho=RHO0, flight_path_angle=gamma)
        assert math.degrees(tr.x[2]) > 6
        lin, h = linearize(tr), hand(ac, tr, paper.EXACT)
        assert rel_err(h.A, lin.A) < 1e-9 and rel_err(h.B, lin.B) < 1e-9
        assert rel_err(h.E_a, lin.E_a) < 1e-9 and rel_err(h.E_g, lin.E_g) < 1e-9


def test_high_alpha_difference_is_exactly_the_named_dropped_terms(navion):
    tr = trim(navion, 32.0, rho=RHO0)
    a0, V = tr.x[2], tr.speed
    lin = linearize(tr)
    exact = hand(navion, tr, paper.EXACT)
    D = hand(navion, tr, paper.PAPER).A - lin.A
    DB = hand(navion, tr, paper.PAPER).B - lin.B
    parts = {k: hand(navion, tr, paper.EXACT.only(k)) for k in ("S1", "S6")}
    D1, D6 = parts["S1"].A - exact.A, parts["S6"].A - exact.A
    aero, m = navion.aero, navion.mass
    Q = 0.5 * RHO0 * V**2 * navion.wing_area / m
    hc, T = navion.chord / (2 * V), navion.max_thrust
    ca_, sa = math.cos(a0), math.sin(a0)
    # the total is the sum of the two items and their cross term (alpha0^2 / 2 of S6):
    # rows 1 and 3 of (48) multiply the dropped f_xb^q by 1 and -alpha0 instead of cos(alpha0)
    # and -sin(alpha0); the alpha-dot of row 3 reaches the pitch row through M^alpha-dot
    fxq = Q * hc * aero["CL_q"] * sa
    M_adot = 0.5 * RHO0 * V**2 * navion.wing_area * navion.chord**2 / (2 * V * navion.Jy) \
        * aero["CM_adot"]
    cross = np.zeros_like(D)
    cross[0, 4] = -(1 - ca_) * fxq
    cross[2, 4] = (a0 - sa) * fxq / V
    cross[4, 4] = M_adot * cross[2, 4]
    assert np.allclose(D - D1 - D6, cross, rtol=0, atol=1e-12)
    assert abs(cross[0, 4]) < 0.6 * a0**2 * abs(D[0, 4])  # (1 - cos a0) ~ a0^2 / 2 of S6
    # S6: (69) drops f_xb^q = Q hc C_Lq sin(alpha0), which cancels alpha0 f_zb^q in (74)
    assert D6[0, 4] == pytest.approx(-ca_ * Q * hc * aero["CL_q"] * sa, rel=1e-10)
    # S1: (48) instead of the exact C_b^w, entry by entry (digest §4 table)
    assert D1[0, 7] == pytest.approx(G0 * (1 - ca_ - a0 * sa), rel=1e-9)  # dV/dphi_y
    assert D1[1, 5] == pytest.approx(-1 + ca_, rel=1e-9)  # dbeta/dr
    assert D1[1, 3] == pytest.approx(a0 - sa, rel=1e-9)  # dbeta/dp
    DB1 = parts["S1"].B - exact.B
    assert DB1[0, 3] == pytest.approx((1 - ca_) * T / m, rel=1e-9)  # dV/ddth
    assert DB1[2, 3] == pytest.approx(-(a0 - sa) * T / (m * V), rel=1e-9)  # dalpha/ddth
    # the digest's table of the two models at V = 32 m/s (its own numpy scripts)
    for (i, j), jac, pap in (((0, 4), 0.0, -0.1491), ((0, 2), 6.8128, 6.9757),
                             ((0, 7), -9.8067, -9.9483), ((1, 5), -0.9855, -1.0),
                             ((2, 2), -1.2211, -1.2384), ((4, 2), -2.4659, -2.4566)):
        assert lin.A[i, j] == pytest.approx(jac, abs=6e-4)
        assert lin.A[i, j] + D[i, j] == pytest.approx(pap, abs=6e-4)
    assert lin.B[0, 3] == pytest.approx(3.1602, abs=1e-4)
    assert lin.B[0, 3] + DB[0, 3] == pytest.approx(3.2067, abs=1e-4)
    # S7: the alpha0 -> 0 derivative forms add a spurious dV/ddelta_e = -alpha0 Q C_Lde (the
    # digest's -0.52), and dV/dalpha collapses to 0.147
    s7 = hand(navion, tr, paper.PAPER_STABILITY_AXIS)
    assert lin.B[0, 1] == pytest.approx(0.0, abs=1e-12)
    assert s7.B[0, 1] == pytest.approx(-a0 * Q * aero["CL_de"], rel=1e-9)
    assert s7.B[0, 1] == pytest.approx(-0.52, abs=5e-3)
    assert s7.A[0, 2] == pytest.approx(0.147, abs=1e-3)
    only7 = hand(navion, tr, paper.EXACT.only("S7"))
    assert only7.B[0, 1] - exact.B[0, 1] == pytest.approx(-sa * Q * aero["CL_de"], rel=1e-9)
    # and each item shrinks as alpha0^2 (S1) or alpha0 (S6) toward the alpha0 = 0 trim
    tr40 = trim(navion, 40.0, rho=RHO0)
    e40 = hand(navion, tr40, paper.EXACT)
    d1_40 = hand(navion, tr40, paper.EXACT.only("S1")).A[0, 7] - e40.A[0, 7]
    assert d1_40 / D1[0, 7] == pytest.approx((tr40.x[2] / a0) ** 2, rel=0.05)


def test_a_flipped_sign_in_one_derivative_is_caught(navion):
    tr = trim(navion, zero_alpha_speed(navion), rho=RHO0)
    lin = linearize(tr)
    assert rel_err(hand(navion, tr, paper.PAPER).A, lin.A) < 1e-9
    flipped = navion.with_aero(CN_r=-navion.aero["CN_r"])
    bad = hand(flipped, tr, paper.PAPER)
    err = np.abs(bad.A - lin.A)
    assert err.max() / np.abs(lin.A).max() > 1e-2
    i, j = np.unravel_index(np.argmax(err), err.shape)
    assert (i, j) == (5, 5)  # d(r-dot)/d(r): exactly where C_Nr enters
    # and the modes move visibly: the Dutch roll turns unstable
    assert np.max(np.linalg.eigvals(bad.A).real) > 0 > np.max(np.linalg.eigvals(lin.A).real[
        np.abs(np.linalg.eigvals(lin.A)) > 1e-9])


#: Nelson (1998) worked examples for the Navion at 176 ft/s, sea level, as the digest §5 gives
#: them ("about"): mode -> (real, imag), and the tolerance with its reason
NELSON_MODES = {
    "short_period": ((-2.5, 2.6), 0.05),  # 2 significant digits
    "phugoid": ((-0.017, 0.21), 0.05),  # 2 digits; constant-thrust model
    "roll": ((-8.4, 0.0), 0.05),  # 2 digits
    "dutch_roll": ((-0.49, 2.3), 0.05),  # 2 digits; R17: C_Ybeta read as a wind-axis slope
    "spiral": ((-0.009, 0.0), 0.15),  # 1 digit: -0.0082 vs about -0.009
}


def test_navion_modes_against_nelson(navion):
    tr = trim(navion, 176 * 0.3048, rho=RHO0)
    modes = {m["mode"]: m for m in linearize(tr).modes()}
    assert set(NELSON_MODES) <= set(modes) and "heading" in modes
    for name, ((re, im), tol) in NELSON_MODES.items():
        got = complex(modes[name]["real"], modes[name]["imag"])
        assert abs(got - complex(re, im)) <= tol * abs(complex(re, im)), (name, got)
    assert abs(modes["heading"]["real"]) < 1e-9
    # discriminate: without the beta-dot rows' -C_D (a body-axis C_Ybeta) the Dutch roll moves
    # but stays inside Nelson's rounding, while a flipped C_Mq sign leaves it
    flipped = navion.with_aero(CM_q=-navion.aero["CM_q"])
    sp = {m["mode"]: m for m in linearize(trim(flipped, 176 * 0.3048, rho=RHO0)).modes()}
    got = complex(sp["short_period"]["real"], sp["short_period"]["imag"])
    assert abs(got - complex(-2.5, 2.6)) > 0.05 * abs(complex(-2.5, 2.6))


# --------------------------------------------------------------------------------------------
# Error budget: linear covariance against a Monte Carlo of the nonlinear mechanization
# --------------------------------------------------------------------------------------------


def test_linear_covariance_agrees_with_a_monte_carlo_of_the_nonlinear_mechanization(navion):
    tr = trim(navion, 50.0, 1000.0)
    spec = budget.SensorSpec()
    runs, duration = 400, 60.0
    _, P = budget.covariance(tr, spec, duration, 0.1)
    var = np.diag(P[-1])[:6]
    err = budget.monte_carlo(tr, spec, duration, 0.1, runs=runs, seed=11)
    s2 = err.var(axis=0, ddof=1)
    # (N-1) s^2 / sigma^2 ~ chi^2(N-1) for a Gaussian error: two-sided 99.9 % per component
    # (with 6 components, a false alarm below 0.6 % for an arbitrary seed; the seed is fixed)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], runs - 1) / (runs - 1)
    ratio = s2 / var
    assert np.all((lo < ratio) & (ratio < hi)), ratio
    # the mean is zero within 4 standard errors
    assert np.all(np.abs(err.mean(axis=0)) < 4 * np.sqrt(var / runs))
    # discriminate: leaving out the error coefficients (noise only) fails the same bound
    _, Pn = budget.covariance(tr, budget.SensorSpec(gyro_unbalance=0, gyro_compliance=0,
                                                    accel_unbalance=0, accel_compliance=0),
                              duration, 0.1)
    assert not np.all((lo < s2 / np.diag(Pn[-1])[:6]) & (s2 / np.diag(Pn[-1])[:6] < hi))


def test_error_budget_rows_add_up_to_the_covariance(navion):
    tr = trim(navion, 50.0, 1000.0)
    spec = budget.SensorSpec()
    rows = budget.error_budget(tr, spec, 30.0)
    _, P = budget.covariance(tr, spec, 30.0, 0.1)
    total = {e: sum(r[e] ** 2 for r in rows) for e in budget.ERROR_NAMES}
    for i, e in enumerate(budget.ERROR_NAMES):
        assert total[e] == pytest.approx(P[-1][i, i], rel=1e-6)
    # the pitch error of level flight is driven by the y gyro's g-sensitivity along z
    top = max(rows, key=lambda r: r["phi_y"])
    assert top["source"] in ("gyro_y_K_o", "gyro_noise")


# --------------------------------------------------------------------------------------------
# Aircraft files
# --------------------------------------------------------------------------------------------


def navion_doc():
    import tomllib

    from rvd.sins.aircraft import aircraft_dir

    return tomllib.loads((aircraft_dir() / "navion.toml").read_text())


def test_aircraft_file_errors_name_the_key():
    doc = navion_doc()
    del doc["aero"]["CM_q"]
    with pytest.raises(InputError, match=r"missing aerodynamic derivative aero\.CM_q"):
        parse_aircraft(doc)
    doc = navion_doc()
    doc["aero"]["CM_qq"] = 1.0
    with pytest.raises(InputError, match="aero.CM_qq"):
        parse_aircraft(doc)
    doc = navion_doc()
    doc["mass"]["Jxz_kg_m2"] = 5000.0
    with pytest.raises(InputError, match="Jxz"):
        parse_aircraft(doc)
    doc = navion_doc()
    doc["geometry"]["span_m"] = -1.0
    with pytest.raises(InputError, match="geometry.span_m must be positive"):
        parse_aircraft(doc)
    with pytest.raises(InputError, match="no shipped aircraft 'nav1on'"):
        load_aircraft("nav1on")


def test_registered_sins_functions_and_models():
    names = [n for n in registry.function_names() if n.startswith(("rvd_sins", "rvd_aircraft"))]
    assert len(names) == 10
    for n in names:
        info = registry.function_info(n)
        assert all(u.strip() for _, _, u in (*info.inputs, *info.outputs))
        assert "lovren_pieper_1997" in info.source
    model = registry.model("aircraft_flat_earth")
    assert model.f is registry.function("rvd_aircraft_xdot")
    assert model.slice("euler_body_from_ned") == slice(6, 9)
    assert registry.function("rvd_sins_linear_model") is jacobian_function()
    assert eq.STATE_NAMES[3:6] == ("omega_body_ned_body_p", "omega_body_ned_body_q",
                                   "omega_body_ned_body_r")
