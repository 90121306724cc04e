"""Docking-port control parameters (Henderson §5, §6) against independent truths: the inertial
vector loop, CasADi's automatic time derivatives of the position form, quaternion algebra,
Rodrigues rotations, an attitude propagation and an impulse applied in inertial space."""

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rvd import frames
from rvd.dynamics import docking
from rvd.dynamics import relative_motion as rm

# Round-off of a few dozen products of O(1) numbers (rotation matrices, unit quaternions).
TOL = 1e-12
SEEDS = range(12)


def npv(x):
    """A CasADi or array value as a flat float vector."""
    return np.asarray(ca.DM(x), dtype=float).ravel()


def npm(x):
    return np.asarray(ca.DM(x), dtype=float)


def rand_rot(rng):
    return Rotation.random(random_state=rng).as_matrix()


def rand_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def skew_np(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def vee_np(M):
    return np.array([M[2, 1], M[0, 2], M[1, 0]])


def rel_err(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


# --------------------------------------------------------------------------------------------
# §5.2 position: the inertial vector loop
# --------------------------------------------------------------------------------------------


# Relative to |X_o|: some 40 ulp of the orbit radius that cancels in X_i - X_o.
LOOP_TOL = 1e-14


def _loop_geometry(rng):
    a_o, a1, a2 = (frames.dcm_from_quat(rand_quat(rng)) for _ in range(3))
    a_o, a1, a2 = npm(a_o), npm(a1), npm(a2)
    X_o = rng.normal(size=3) * 7e6 / np.sqrt(3)  # an orbit-sized geodesic point
    r_o1 = rng.normal(size=3) * 30.0
    d1, d2 = rng.normal(size=3) * 3.0, rng.normal(size=3) * 3.0
    c1, c2 = rand_rot(rng), rand_rot(rng)
    return a_o, a1, a2, X_o, r_o1, d1, d2, c1, c2


@pytest.mark.parametrize("seed", SEEDS)
def test_control_vector_zero_exactly_when_ports_coincide_5_8(seed):
    rng = np.random.default_rng(seed)
    a_o, a1, a2, X_o, r_o1, d1, d2, c1, c2 = _loop_geometry(rng)
    X1 = a_o @ r_o1 + X_o
    port1_eci = a1 @ d1 + X1
    X2 = port1_eci - a2 @ d2  # place vehicle 2 so that its port centre is port 1's (5.8)
    r_o2 = a_o.T @ (X2 - X_o)
    rho_port1, rho_body1 = docking.port_position(r_o1, r_o2, a_o.T @ a1, a_o.T @ a2, c1, d1, d2)
    # X_o ~ 7e6 m cancels in X2 - X_o: the round-off is a few ulp (2.2e-16) of |X_o|
    assert np.linalg.norm(npv(rho_port1)) <= LOOP_TOL * np.linalg.norm(X_o)
    assert np.linalg.norm(npv(rho_body1)) <= LOOP_TOL * np.linalg.norm(X_o)


@pytest.mark.parametrize("seed", SEEDS)
def test_control_vector_equals_inertial_vector_loop_5_13(seed):
    # henderson.md §5.2 check: rho_port1 = c1^T a1^T [(a2 d2 + X2) - (a1 d1 + X1)].
    rng = np.random.default_rng(100 + seed)
    a_o, a1, a2, X_o, r_o1, d1, d2, c1, c2 = _loop_geometry(rng)
    r_o2 = rng.normal(size=3) * 30.0
    X1, X2 = a_o @ r_o1 + X_o, a_o @ r_o2 + X_o
    expected = c1.T @ a1.T @ ((a2 @ d2 + X2) - (a1 @ d1 + X1))
    rho_port1, rho_body1 = docking.port_position(r_o1, r_o2, a_o.T @ a1, a_o.T @ a2, c1, d1, d2)
    # as above: the loop's X_o cancels with an error of a few ulp of |X_o|
    assert np.linalg.norm(npv(rho_port1) - expected) <= LOOP_TOL * np.linalg.norm(X_o)
    assert np.linalg.norm(npv(rho_body1) - c1 @ expected) <= LOOP_TOL * np.linalg.norm(X_o)
    # the port-1 and body-1 forms differ by c1 (a wrong-frame output would fail the above)
    assert np.linalg.norm(npv(rho_port1) - c1 @ expected) > 1e-3 * np.linalg.norm(expected)


# --------------------------------------------------------------------------------------------
# §5.4-5.5: hand-derived rates against automatic time derivatives of (5.13)
# --------------------------------------------------------------------------------------------


def _kinematic_check_function():
    """rho(s) from (5.13) with a_i = R(q_i); its first and second total time derivatives by
    ca.jtimes along sdot(s, u), next to the hand forms (5.19)-(5.23) and two wrong variants."""
    s = ca.SX.sym("s", 33)
    u = ca.SX.sym("u", 15)  # (a_o1, omegadot1, a_o2, omegadot2, omegadot_lvlh)
    c1 = ca.SX.sym("c1", 3, 3)
    d1 = ca.SX.sym("d1", 3)
    d2 = ca.SX.sym("d2", 3)
    r1, v1, q1, w1 = s[0:3], s[3:6], s[6:10], s[10:13]
    r2, v2, q2, w2 = s[13:16], s[16:19], s[19:23], s[23:26]
    q_o, w_o = s[26:30], s[30:33]
    acc1, wd1, acc2, wd2, wd_o = u[0:3], u[3:6], u[6:9], u[9:12], u[12:15]
    sdot = ca.vertcat(v1, acc1, frames.quat_kinematics(q1, w1), wd1,
                      v2, acc2, frames.quat_kinematics(q2, w2), wd2,
                      frames.quat_kinematics(q_o, w_o), wd_o)
    a_o = frames.dcm_from_quat(q_o)
    b1 = a_o.T @ frames.dcm_from_quat(q1)
    b2 = a_o.T @ frames.dcm_from_quat(q2)
    rho_port1, rho_body1 = docking.port_position(r1, r2, b1, b2, c1, d1, d2)
    rhodot_auto = ca.jtimes(rho_body1, s, sdot)
    # rho depends on (r, q) only, so rhodot_auto = J(s) sdot does not contain u: its total
    # derivative is again J sdot, with u (the accelerations) as the independent inputs.
    assert not ca.depends_on(rhodot_auto, u)
    rhoddot_auto = ca.jtimes(rhodot_auto, s, sdot)
    rhodot_port_auto = ca.jtimes(rho_port1, s, sdot)
    rhoddot_port_auto = ca.jtimes(rhodot_port_auto, s, sdot)
    rhodot_port1, rhodot_body1 = docking.port_velocity(r1, r2, v1, v2, b1, b2, c1, d1, d2,
                                                       w_o, w1, w2)
    rhoddot_port1, rhoddot_body1 = docking.port_acceleration(
        r1, r2, v1, v2, acc1, acc2, b1, b2, c1, d1, d2, w_o, wd_o, w1, wd1, w2, wd2)
    # deliberately wrong variants: (5.20) without the W_o term; (5.23) with W_1 rhodot once
    wrong_v = rhodot_body1 - b1.T @ frames.skew(w_o) @ (r2 - r1)
    wrong_a = rhoddot_body1 + frames.skew(w1) @ rhodot_body1
    return ca.Function(
        "kinematic_check", [s, u, c1, d1, d2],
        [rhodot_auto, rhodot_body1, rhodot_port_auto, rhodot_port1,
         rhoddot_auto, rhoddot_body1, rhoddot_port_auto, rhoddot_port1, wrong_v, wrong_a])


@pytest.fixture(scope="module")
def kinematic_check():
    return _kinematic_check_function()


def _random_kinematic_state(rng):
    parts = []
    for _ in range(2):  # vehicles 1 and 2
        parts += [rng.normal(size=3) * 20.0, rng.normal(size=3) * 0.5, rand_quat(rng),
                  rng.normal(size=3) * 0.3]
    parts += [rand_quat(rng), rng.normal(size=3) * 0.3]  # LVLH: q_o and omega_lvlh
    s = np.concatenate(parts)
    u = rng.normal(size=15) * 0.1
    return s, u, rand_rot(rng), rng.normal(size=3) * 3.0, rng.normal(size=3) * 3.0


@pytest.mark.parametrize("seed", SEEDS)
def test_hand_rates_5_19_5_22_equal_automatic_derivatives_of_5_13(kinematic_check, seed):
    rng = np.random.default_rng(200 + seed)
    out = [npv(o) for o in kinematic_check(*_random_kinematic_state(rng))]
    (rhodot_auto, rhodot_body1, rhodot_port_auto, rhodot_port1, rhoddot_auto, rhoddot_body1,
     rhoddot_port_auto, rhoddot_port1, wrong_v, wrong_a) = out
    # Both sides are exact closed forms of the same derivative evaluated in double precision
    # (unit quaternions to 1 ulp, so ortho-normality holds to ~1e-16): only round-off differs.
    assert rel_err(rhodot_body1, rhodot_auto) <= TOL
    assert rel_err(rhodot_port1, rhodot_port_auto) <= TOL
    assert rel_err(rhoddot_body1, rhoddot_auto) <= TOL
    assert rel_err(rhoddot_port1, rhoddot_port_auto) <= TOL
    # The check discriminates: dropping W_o (r_o2 - r_o1) from (5.19), or the factor 2 of
    # the Coriolis term of (5.22), is off by O(|omega| |r|), far beyond round-off.
    assert rel_err(wrong_v, rhodot_auto) > 1e-3
    assert rel_err(wrong_a, rhoddot_auto) > 1e-3


def test_port_functions_agree_in_sx_mx_and_dm():
    rng = np.random.default_rng(7)
    args = ([rng.normal(size=3) * 20, rng.normal(size=3) * 20]
            + [rng.normal(size=3) for _ in range(4)]  # v_o1, v_o2, a_o1, a_o2
            + [rand_rot(rng), rand_rot(rng), rand_rot(rng)]  # b1, b2, c1
            + [rng.normal(size=3) for _ in range(8)])  # d1, d2, six rates
    f_sx = docking.port_acceleration_function(ca.SX)
    f_mx = docking.port_acceleration_function(ca.MX)
    direct = docking.port_acceleration(*args)  # numpy in, DM out
    for k in range(2):
        ref = npv(f_sx(*args)[k])
        # the same operations in the same order: equal to round-off
        assert rel_err(npv(f_mx(*args)[k]), ref) <= 1e-14
        assert rel_err(npv(direct[k]), ref) <= 1e-14


# --------------------------------------------------------------------------------------------
# §5.3 commanded rate, delta-V and the chaser impulse
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_chaser_impulse_applied_in_inertial_space_gives_the_commanded_rate(seed):
    rng = np.random.default_rng(300 + seed)
    a_o, a1, a2 = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    omega_lvlh = np.array([0.0, -1.1e-3, 0.0]) + rng.normal(size=3) * 1e-4
    x_tgt_eci = np.concatenate([rng.normal(size=3) * 4e6, rng.normal(size=3) * 4e3])
    r_o1, r_o2 = rng.normal(size=3) * 30, rng.normal(size=3) * 30
    v_o1, v_o2 = rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.3
    w1, w2 = rng.normal(size=3) * 0.02, rng.normal(size=3) * 0.02
    c1, d1, d2 = rand_rot(rng), rng.normal(size=3) * 3, rng.normal(size=3) * 3
    b1, b2 = a_o.T @ a1, a_o.T @ a2
    geometry = (b1, b2, c1, d1, d2)
    _, rho = docking.port_position(r_o1, r_o2, *geometry)
    _, rhodot = docking.port_velocity(r_o1, r_o2, v_o1, v_o2, *geometry, omega_lvlh, w1, w2)
    gain_k = 0.05
    rhodot_c = docking.commanded_rate(rho, gain_k)
    # K_R = -k < 0: the command closes the gap, d|rho|^2/dt = 2 rho . rhodot_c < 0
    assert float(ca.dot(rho, rhodot_c)) < 0

    def rate_after(dv_body1):
        # fire dv (body-1 axes) in inertial space: V1 += a1 dv; back to LVLH with (2.3)-(2.4)
        x1 = npv(rm.inertial_from_lvlh(np.concatenate([r_o1, v_o1]), x_tgt_eci, a_o,
                                       omega_lvlh))
        x1[3:6] += a1 @ npv(dv_body1)
        v_o1_new = npv(rm.lvlh_from_inertial(x1, x_tgt_eci, a_o, omega_lvlh))[3:6]
        return npv(docking.port_velocity(r_o1, r_o2, v_o1_new, v_o2, *geometry, omega_lvlh, w1,
                                         w2)[1])

    after = rate_after(docking.chaser_impulse(rhodot_c, rhodot))
    # V_o ~ 7e3 m/s is added and removed in the round trip: some 40 ulp of |V_o|
    assert np.linalg.norm(after - npv(rhodot_c)) <= LOOP_TOL * np.linalg.norm(x_tgt_eci[3:6])
    # the impulse is -DeltaV_c: firing DeltaV_c itself (the report's symbol) goes the wrong way
    wrong = rate_after(docking.delta_v_command(rhodot_c, rhodot))
    assert np.linalg.norm(wrong - npv(rhodot_c)) > 0.5 * np.linalg.norm(
        npv(docking.delta_v_command(rhodot_c, rhodot)))
    # the unambiguous form of henderson.md §5.3: dv = k rho + rhodot
    assert rel_err(npv(docking.chaser_impulse(rhodot_c, rhodot)),
                   gain_k * npv(rho) + npv(rhodot)) <= TOL


def test_commanded_rate_limiter():
    f = docking.translation_command_function()
    rho = ca.SX.sym("rho", 3)
    rhodot_c_of_rho = f(rho, ca.DM.zeros(3), 0.1, 0.2)[0]
    jac = ca.Function("limiter_jacobian", [rho], [ca.jacobian(rhodot_c_of_rho, rho)])
    rng = np.random.default_rng(11)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    gain_k, max_speed = 0.1, 0.2
    # inside the limit (k |rho| = 0.1 < 0.2): the linear law -k rho, untouched
    small = 1.0 * direction
    got = npv(docking.commanded_rate_limited(small, gain_k, max_speed))
    assert rel_err(got, -gain_k * small) <= 1e-15  # a multiplication by exactly 1.0
    # beyond it (k |rho| = 10): speed max_speed, direction -rho (one sqrt and a division)
    big = 100.0 * direction
    got = npv(docking.commanded_rate_limited(big, gain_k, max_speed))
    assert np.linalg.norm(got) == pytest.approx(max_speed, rel=TOL)
    assert rel_err(got / np.linalg.norm(got), -direction) <= TOL
    # at rho = 0: value 0 and a finite Jacobian (-k I), no sqrt(0) or 0/0
    assert np.all(npv(docking.commanded_rate_limited(np.zeros(3), gain_k, max_speed)) == 0)
    J0 = npm(jac(np.zeros(3)))
    assert np.all(np.isfinite(J0)) and np.allclose(J0, -gain_k * np.eye(3), atol=1e-15)
    # and the Function's delta-V and impulse are the two signs of the same change
    rhodot = rng.normal(size=3)
    rhodot_c, delta_v, dv = (npv(o) for o in f(big, rhodot, gain_k, max_speed))
    assert np.allclose(delta_v, rhodot_c - rhodot, atol=1e-15)
    assert np.allclose(dv, -delta_v, atol=0)


# --------------------------------------------------------------------------------------------
# §6.1-6.2: attitude control matrix, quaternion, eigen axis and angle
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def attitude_control():
    return docking.attitude_control_function()


EPS = 1e-9  # axis guard on sin(theta/2); far below every angle tested here


@pytest.mark.parametrize("seed", SEEDS)
def test_control_matrix_identity_and_zero_angle_when_ports_aligned(attitude_control, seed):
    rng = np.random.default_rng(400 + seed)
    a2, c1, c2 = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    a1 = a2 @ c2 @ c1.T  # ports aligned: a1 c1 = a2 c2
    C_N, q_N, theta, e_hat = attitude_control(a1, a2, c1, c2, EPS)
    assert np.abs(npm(C_N) - np.eye(3)).max() <= TOL  # products of orthonormal matrices
    assert float(theta) <= TOL
    assert np.all(np.isfinite(npv(e_hat)))  # guarded axis at theta = 0
    # a misaligned pair is not the identity (the check can fail)
    C_off = npm(docking.attitude_control_matrix(rand_rot(rng), a2, c1, c2))
    assert np.abs(C_off - np.eye(3)).max() > 1e-3


@pytest.mark.parametrize("seed", SEEDS)
def test_control_quaternion_is_q1_conjugate_times_q1d(attitude_control, seed):
    # henderson.md §6.1 "Meaning", in quaternion algebra only: q_1d = q2 (x) q_c2 (x) q_c1^*
    rng = np.random.default_rng(500 + seed)
    q1, q2, qc1, qc2 = (rand_quat(rng) for _ in range(4))
    a1, a2, c1, c2 = (npm(frames.dcm_from_quat(q)) for q in (q1, q2, qc1, qc2))
    C_N, q_N, _, _ = attitude_control(a1, a2, c1, c2, EPS)
    C_N, q_N = npm(C_N), npv(q_N)
    a_1d = npm(docking.desired_attitude(a2, c1, c2))
    assert np.abs(C_N - a1.T @ a_1d).max() <= TOL
    assert np.abs(npm(frames.dcm_from_quat(q_N)) - C_N).max() <= TOL
    assert np.linalg.norm(q_N) == pytest.approx(1.0, abs=TOL) and q_N[0] >= 0
    q_1d = npv(frames.quat_multiply(frames.quat_multiply(q2, qc2), frames.quat_conjugate(qc1)))
    expected = npv(frames.quat_multiply(frames.quat_conjugate(q1), q_1d))
    expected = expected if expected[0] >= 0 else -expected
    assert np.abs(q_N - expected).max() <= TOL
    assert np.abs(npv(docking.control_quaternion(C_N)) - npv(frames.quat_from_dcm(C_N))).max() \
        == 0


@pytest.mark.parametrize("seed", SEEDS)
def test_eigen_angle_and_axis_recover_a_known_rotation(attitude_control, seed):
    rng = np.random.default_rng(600 + seed)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(0.05, np.pi - 0.05)
    a1, c1, c2 = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    a_1d = a1 @ Rotation.from_rotvec(angle * axis).as_matrix()  # active Rodrigues rotation
    a2 = a_1d @ c1 @ c2.T  # target attitude whose port demands a_1d (6.3)
    C_N, q_N, theta, e_hat = attitude_control(a1, a2, c1, c2, EPS)
    # Shepperd's pivot >= 1/2 and atan2 keep the extraction at round-off level everywhere
    assert float(theta) == pytest.approx(angle, abs=TOL)
    assert np.abs(npv(e_hat) - axis).max() <= TOL
    assert np.abs(npv(q_N) - npv(frames.quat_from_axis_angle(axis, angle))).max() <= TOL


@pytest.mark.parametrize("gap", [1e-9, 0.0])
def test_extraction_near_180_deg_stays_unit(attitude_control, gap):
    rng = np.random.default_rng(42)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.pi - gap
    a1, c1, c2 = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    a2 = a1 @ Rotation.from_rotvec(angle * axis).as_matrix() @ c1 @ c2.T
    C_N, q_N, theta, e_hat = attitude_control(a1, a2, c1, c2, EPS)
    q_N = npv(q_N)
    assert np.linalg.norm(q_N) == pytest.approx(1.0, abs=TOL)  # Shepperd pivot on a diagonal
    assert np.abs(npm(frames.dcm_from_quat(q_N)) - npm(C_N)).max() <= TOL
    assert float(theta) == pytest.approx(angle, abs=1e-8)  # q0 ~ 5e-10: rounding of C_N
    assert abs(abs(float(np.dot(npv(e_hat), axis))) - 1) <= TOL  # +-axis: both are pi turns


def test_eigen_axis_guard_is_smooth_at_zero_angle():
    q = ca.SX.sym("q", 4)
    f = ca.Function("axis", [q], [ca.jacobian(docking.eigen_axis_angle(q, EPS)[1], q)])
    J = npm(f([1.0, 0.0, 0.0, 0.0]))
    assert np.all(np.isfinite(J))  # the guard: q_vec / sqrt(fmax(|q_vec|^2, eps^2))
    assert np.allclose(J[:, 1:], np.eye(3) / EPS, rtol=1e-15)


# --------------------------------------------------------------------------------------------
# §6.3: the sign of the commanded body rate (6.8)
# --------------------------------------------------------------------------------------------


def _theta_history(a2, c1, c2, q1_0, closing_rate, h, steps, conjugate):
    """RK4 propagation of q1 with omega_1 = omega_1d (target at rest); theta at each step."""
    q1 = ca.SX.sym("q1", 4)

    def theta_and_rate(q):
        C_N = docking.attitude_control_matrix(frames.dcm_from_quat(q), a2, c1, c2)
        q_N = docking.control_quaternion(C_N)
        if conjugate:  # the JPL / "passive" extraction of the digest's warning
            q_N = frames.quat_conjugate(q_N)
        theta = docking.eigen_axis_angle(docking.control_quaternion(C_N), EPS)[0]
        return theta, docking.commanded_body_rate(q_N, closing_rate, EPS)

    def qdot(q):
        return frames.quat_kinematics(q, theta_and_rate(q)[1])

    k1 = qdot(q1)
    k2 = qdot(q1 + h / 2 * k1)
    k3 = qdot(q1 + h / 2 * k2)
    k4 = qdot(q1 + h * k3)
    q_next = q1 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("step", [q1], [q_next, theta_and_rate(q_next)[0]])
    q_hist, theta_hist = step.mapaccum(steps)(q1_0)
    return npv(theta_hist)


def test_commanded_rate_6_8_closes_the_angle_at_exactly_omega():
    rng = np.random.default_rng(8)
    a2, c1, c2 = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    theta0 = 2.0
    a1_0 = a2 @ c2 @ c1.T @ Rotation.from_rotvec(theta0 * axis).as_matrix().T
    q1_0 = npv(frames.quat_from_dcm(a1_0))
    closing_rate, h, steps = 0.2, 0.01, 400
    t = h * np.arange(1, steps + 1)
    theta = _theta_history(a2, c1, c2, q1_0, closing_rate, h, steps, conjugate=False)
    assert theta[0] < theta0  # (sanity) it starts at the built misalignment and falls
    # RK4 at Omega h = 2e-3 about a fixed eigen axis: truncation (Omega h)^4 / 120 per unit
    # angle ~1e-13, plus 400 steps of round-off
    assert np.abs(theta - (theta0 - closing_rate * t)).max() <= 1e-11
    slope = np.polyfit(t, theta, 1)[0]
    assert slope == pytest.approx(-closing_rate, rel=1e-10)  # same error over a 0.8 rad fall
    # the conjugate (JPL) extraction commands rotation away from the target attitude
    theta_jpl = _theta_history(a2, c1, c2, q1_0, closing_rate, h, steps, conjugate=True)
    assert np.polyfit(t, theta_jpl, 1)[0] == pytest.approx(closing_rate, rel=1e-10)


# --------------------------------------------------------------------------------------------
# §6.4: the rate-command matrix (6.13), corrected
# --------------------------------------------------------------------------------------------


def _locked_rates(q2, omega2, c1, c2):
    """True body-1 rate when vehicle 1 is locked in port alignment, a1(t) = a2(t) c2 c1^T,
    by the automatic derivative of that product along q2's kinematics: W1 = a1^T a1dot."""
    q = ca.SX.sym("q2", 4)
    a1_of_q2 = frames.dcm_from_quat(q) @ c2 @ c1.T
    a1dot = ca.jtimes(a1_of_q2, q, frames.quat_kinematics(q, omega2))
    W1 = ca.Function("W1", [q], [a1_of_q2.T @ a1dot])(q2)
    return npm(W1)


@pytest.mark.parametrize("seed", SEEDS)
def test_rate_command_6_13_corrected_reproduces_locked_rate(seed):
    rng = np.random.default_rng(700 + seed)
    q2, c1, c2 = rand_quat(rng), rand_rot(rng), rand_rot(rng)
    a_o = rand_rot(rng)
    omega_lvlh, omega2 = rng.normal(size=3) * 0.5, rng.normal(size=3) * 0.5
    a2 = npm(frames.dcm_from_quat(q2))
    a1 = a2 @ c2 @ c1.T
    a_1d = npm(docking.desired_attitude(a2, c1, c2))
    W1_true = _locked_rates(q2, omega2, c1, c2)
    assert np.abs(W1_true + W1_true.T).max() <= TOL  # a true rate matrix is skew
    omega1_true = vee_np(W1_true)
    W_1c, omega_1c = docking.rate_command_function()(a_o, omega_lvlh, a1, a_1d, a2, omega2,
                                                     c1, c2)
    scale = np.linalg.norm(omega2)
    assert np.abs(npm(W_1c) - W1_true).max() <= TOL * scale
    assert np.abs(npv(omega_1c) - omega1_true).max() <= TOL * scale
    ff = npv(docking.feedforward_body_rate(a1, a2, omega2, c1, c2))
    assert np.abs(ff - omega1_true).max() <= TOL * scale
    # the printed form a_o^T {...} is off by O(|omega|) (henderson.md §11 item 2)
    Omega_eci = a_o @ skew_np(omega_lvlh) @ a_o.T
    W_printed = a_o.T @ (Omega_eci @ (a1 - a_1d) + a2 @ skew_np(omega2) @ c2 @ c1.T)
    assert np.linalg.norm(vee_np(0.5 * (W_printed - W_printed.T)) - omega1_true) > 1e-2 * scale


def _control_matrix_rate(q1, q2, omega1, omega2, c1, c2):
    """dC_N/dt by the automatic derivative of C_N(q1, q2) along both attitude kinematics."""
    q = ca.SX.sym("q", 8)
    C_N = docking.attitude_control_matrix(frames.dcm_from_quat(q[0:4]),
                                          frames.dcm_from_quat(q[4:8]), c1, c2)
    qdot = ca.vertcat(frames.quat_kinematics(q[0:4], omega1),
                      frames.quat_kinematics(q[4:8], omega2))
    return npm(ca.Function("CNdot", [q], [ca.jtimes(C_N, q, qdot)])(np.concatenate([q1, q2])))


@pytest.mark.parametrize("seed", SEEDS)
def test_relative_rate_zero_holds_the_attitude_error_and_6_13_does_not(seed):
    # Off alignment: C_N is constant exactly when omega_1 = a1^T a2 omega_2 (the relative
    # rate vanishes); the skew part of (6.13) and its feed-forward hold C_N only at alignment.
    rng = np.random.default_rng(800 + seed)
    q1, q2 = rand_quat(rng), rand_quat(rng)
    c1, c2, a_o = rand_rot(rng), rand_rot(rng), rand_rot(rng)
    omega_lvlh, omega2 = rng.normal(size=3) * 0.5, rng.normal(size=3) * 0.5
    a1, a2 = npm(frames.dcm_from_quat(q1)), npm(frames.dcm_from_quat(q2))
    scale = np.linalg.norm(omega2)
    # the relative rate of an arbitrary omega_1 generates C_N's motion: dC_N = -[w_rel] C_N
    omega1 = rng.normal(size=3) * 0.5
    w_rel = npv(docking.relative_angular_velocity_body1(a1, a2, omega1, omega2))
    C_N = npm(docking.attitude_control_matrix(a1, a2, c1, c2))
    CNdot = _control_matrix_rate(q1, q2, omega1, omega2, c1, c2)
    assert np.abs(CNdot + skew_np(w_rel) @ C_N).max() <= TOL * scale
    hold = a1.T @ a2 @ omega2  # the rate with zero relative rate
    assert np.abs(_control_matrix_rate(q1, q2, hold, omega2, c1, c2)).max() <= TOL * scale
    a_1d = npm(docking.desired_attitude(a2, c1, c2))
    omega_1c = npv(docking.rate_command_vector(
        docking.rate_command_matrix(a_o, omega_lvlh, a1, a_1d, a2, omega2, c1, c2)))
    assert np.abs(_control_matrix_rate(q1, q2, omega_1c, omega2, c1, c2)).max() > 1e-3 * scale
    ff = npv(docking.feedforward_body_rate(a1, a2, omega2, c1, c2))
    assert np.abs(_control_matrix_rate(q1, q2, ff, omega2, c1, c2)).max() > 1e-3 * scale
    # the docstring's closed form of the feed-forward off alignment: (tr C_N I - C_N) hold / 2
    assert np.abs(ff - 0.5 * (np.trace(C_N) * np.eye(3) - C_N) @ hold).max() <= TOL * scale


def test_rate_error_6_9():
    rng = np.random.default_rng(9)
    w_d, w_1 = rng.normal(size=3), rng.normal(size=3)
    assert np.array_equal(npv(docking.rate_error(w_d, w_1)), w_d - w_1)


# --------------------------------------------------------------------------------------------
# Registry entries and documentation
# --------------------------------------------------------------------------------------------

UNIT_STRINGS = {"m", "m/s", "m/s^2", "rad", "rad/s", "rad/s^2", "1", "1/s"}


def test_registry_entries_build_named_functions_with_units_for_every_io():
    entries = docking.registry_entries()
    names = [e[0] for e in entries]
    assert len(set(names)) == len(names)
    assert all(n.startswith("rvd_docking_") for n in names)
    for name, build, description, source, model_name, units in entries:
        f = build()
        assert isinstance(f, ca.Function) and f.name() == name
        assert model_name is None and description and source
        io = list(f.name_in()) + list(f.name_out())
        assert set(units) == set(io), name
        assert set(units.values()) <= UNIT_STRINGS, name


PUBLIC = ["port_position", "port_velocity", "port_acceleration", "commanded_rate",
          "commanded_rate_limited", "delta_v_command", "chaser_impulse", "desired_attitude",
          "attitude_control_matrix", "control_quaternion", "eigen_axis_angle",
          "commanded_body_rate", "rate_error", "rate_command_matrix", "rate_command_vector",
          "feedforward_body_rate", "relative_angular_velocity_body1"]


@pytest.mark.parametrize("name", PUBLIC)
def test_equation_docstrings_cite_the_seed_and_show_the_formula(name):
    doc = getattr(docking, name).__doc__
    assert "Source: henderson_1992_nasa_cr185676" in doc and ".. math::" in doc
