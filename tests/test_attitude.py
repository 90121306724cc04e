"""Rotational dynamics (Henderson §3, rvd.dynamics.attitude) against independent truths:
conservation laws of the torque-free body, the closed-form nutation of an axisymmetric body,
the gravity-gradient pitch libration frequency, a point-mass sum for the gravity-gradient
torque, the logistic decay of the quaternion norm error, and numpy linear algebra."""

import casadi as ca
import numpy as np
import pytest

from rvd import frames, gravity
from rvd.dynamics import attitude as att
from rvd.dynamics import sixdof as sd
from rvd.dynamics.atmosphere import default_table
from rvd.integrators import step_function

RNG_SEED = 20240611
# A non-principal inertia: diag(100, 200, 300) with products of inertia (positive definite).
I_ASYM = np.array([[100.0, -6.0, 4.0], [-6.0, 200.0, -9.0], [4.0, -9.0, 300.0]])
OMEGA0 = np.array([0.3, -0.2, 0.25])  # [rad/s] a tumbling, non-principal spin


def unit_quaternion(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def np_dcm(q):
    """Hamilton, scalar-first quaternion -> rotation matrix (numpy, written out here: the
    Rodrigues form (q0^2 - v.v) E + 2 v v^T + 2 q0 [v]x of a unit q)."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    q0, v = q[0], q[1:]
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return (q0 * q0 - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * q0 * vx


def rkg_trajectory(f, x0, u, p, h, n_steps):
    """States after each of ``n_steps`` RKG steps of ``f`` (rows), x0 first."""
    run = step_function(f, "rkg").mapaccum(n_steps)
    xs = np.asarray(run(x0, u, p, h)).T
    return np.vstack([x0, xs])


def energy_and_momentum(xs, inertia):
    """Kinetic energy 0.5 w.Iw and inertial angular momentum a I w along a trajectory."""
    energy = np.array([0.5 * x[4:7] @ inertia @ x[4:7] for x in xs])
    momentum = np.array([np_dcm(x[0:4]) @ inertia @ x[4:7] for x in xs])
    return energy, momentum


def wrong_gyroscopic_sign_function():
    """Euler's equation with +W I w instead of -W I w (the convention test's wrong variant)."""
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("u", 3)
    p = ca.SX.sym("p", 9)
    inertia = ca.reshape(p, 3, 3)
    w = x[4:7]
    wdot = att.inertia_inverse(inertia) @ (u + ca.cross(w, inertia @ w))
    return ca.Function("wrong", [x, u, p],
                       [ca.vertcat(att.quat_rate(x[0:4], w, 0.0), wdot)])


# --------------------------------------------------------------------------------------------
# Torque-free rigid body
# --------------------------------------------------------------------------------------------


def test_torque_free_body_conserves_energy_and_inertial_momentum_at_order_4():
    rng = np.random.default_rng(RNG_SEED)
    x0 = np.r_[unit_quaternion(rng), OMEGA0]
    f = att.rigid_body_function()
    duration = 60.0  # [s] ~ 3 tumbling periods at |w| ~ 0.44 rad/s
    errors = []
    for h in (0.2, 0.1):
        xs = rkg_trajectory(f, x0, np.zeros(3), I_ASYM.ravel(order="F"), h,
                            int(round(duration / h)))
        energy, momentum = energy_and_momentum(xs, I_ASYM)
        errors.append((np.abs(energy / energy[0] - 1).max(),
                       np.abs(momentum - momentum[0]).max() / np.linalg.norm(momentum[0])))
    (e_coarse, l_coarse), (e_fine, l_fine) = errors
    # |w| h ~ 0.09: RKG's local error ~ (|w| h)^5 / 120 per step, below 1e-7 over 60 s
    assert l_coarse < 1e-6 and e_coarse < 1e-6
    # order 4: halving h divides the momentum error by 2^4 = 16 ([12, 20]: pre-asymptotic
    # terms at |w| h ~ 0.09); the energy error falls at least as fast (its h^4 coefficient is
    # small here, the ratio is nearer 2^5)
    assert 12 < l_coarse / l_fine < 20
    assert e_coarse / e_fine > 12


def test_wrong_gyroscopic_sign_breaks_inertial_momentum_but_not_energy():
    rng = np.random.default_rng(RNG_SEED)
    x0 = np.r_[unit_quaternion(rng), OMEGA0]
    xs = rkg_trajectory(wrong_gyroscopic_sign_function(), x0, np.zeros(3),
                        I_ASYM.ravel(order="F"), 0.1, 600)
    energy, momentum = energy_and_momentum(xs, I_ASYM)
    # +W I w still leaves w.Iw constant (w . (w x Iw) = 0): energy cannot tell the signs
    # apart, so the discriminating check is the inertial vector a I w
    assert np.abs(energy / energy[0] - 1).max() < 1e-6
    # d(a I w)/dt = 2 a (w x I w) != 0: an O(1) change, far above the 1e-6 of the right sign
    assert np.abs(momentum - momentum[0]).max() / np.linalg.norm(momentum[0]) > 0.1


@pytest.mark.parametrize("i3_over_i1", [2.0, 0.4])  # oblate and prolate
def test_axisymmetric_body_nutates_at_the_closed_form_rate(i3_over_i1):
    i1 = 150.0
    inertia = np.diag([i1, i1, i3_over_i1 * i1])
    w0 = np.array([0.05, 0.02, 0.4])
    # Euler (3.5) with I1 = I2: I1 dw1/dt = (I1 - I3) w3 w2, I1 dw2/dt = (I3 - I1) w3 w1, so
    # w1 + i w2 = (w1 + i w2)_0 exp(i lam t), lam = (I3 - I1) / I1 * w3; w3 constant.
    lam = (inertia[2, 2] - i1) / i1 * w0[2]
    h, n_steps = 0.05, 1000
    xs = rkg_trajectory(att.rigid_body_function(), np.r_[1.0, 0, 0, 0, w0], np.zeros(3),
                        inertia.ravel(order="F"), h, n_steps)
    t = h * np.arange(n_steps + 1)
    closed = (w0[0] + 1j * w0[1]) * np.exp(1j * lam * t)
    got = xs[:, 4] + 1j * xs[:, 5]
    # RK4-class phase error per step (|lam| h)^5 / 120, over T / h = 1000 steps with
    # |lam| h <= 0.02: <= 2.7e-8 relative
    assert np.abs(got - closed).max() < 1e-7 * abs(closed[0])
    assert np.abs(xs[:, 6] - w0[2]).max() < 1e-14  # w3 is untouched (I1 = I2 exactly)
    wrong = (w0[0] + 1j * w0[1]) * np.exp(-1j * lam * t)  # the opposite sense of nutation
    assert np.abs(got - wrong).max() > 0.5 * abs(closed[0])


# --------------------------------------------------------------------------------------------
# Gravity-gradient torque
# --------------------------------------------------------------------------------------------


def test_gravity_gradient_torque_equals_a_point_mass_sum():
    rng = np.random.default_rng(RNG_SEED + 1)
    mu = gravity.load_field("point_mass").mu
    masses = rng.uniform(10.0, 100.0, size=8)
    s = rng.normal(size=(8, 3)) * [8.0, 3.0, 5.0]  # [m] a 10-m class vehicle
    s -= masses @ s / masses.sum()  # centre of mass at the origin
    inertia = sum(m * (si @ si * np.eye(3) - np.outer(si, si)) for m, si in zip(masses, s,
                                                                                  strict=True))
    r_cm = rng.normal(size=3)
    r_cm *= 6.8e6 / np.linalg.norm(r_cm)

    def g(x):
        return -mu * x / np.linalg.norm(x) ** 3

    # sum of s_i x m_i G(R + s_i); the G(R) part cancels about the centre of mass, so the
    # difference form is summed (no 8 m/s^2 terms cancelling to 1e-4 N m)
    truth = sum(m * np.cross(si, g(r_cm + si) - g(r_cm))
                for m, si in zip(masses, s, strict=True))
    got = np.asarray(att.gravity_gradient_function()(r_cm, inertia, mu)).ravel()
    # the point-mass sum carries the next multipole, O(|s| / R) ~ 2e-6 relative
    assert np.linalg.norm(got - truth) < 1e-5 * np.linalg.norm(truth)


def pitch_history(xs, vehicle):
    """Pitch angle of body ``vehicle`` about LVLH y: C_lvlh_from_body = rot2(theta)^T."""
    sl = sd.STATE_SLICES
    out = []
    for x in xs:
        C_o = np.asarray(frames.C_eci_from_lvlh(x[sl["r_o_eci"]], x[sl["v_o_eci"]]))
        C = C_o.T @ np_dcm(x[sl[f"q_eci_from_body{vehicle}"]])
        out.append(np.arctan2(C[0, 2], C[0, 0]))
    return np.array(out)


def upward_zero_crossings(t, y):
    k = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    return t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])


def test_gravity_gradient_pitch_libration_frequency_on_a_circular_orbit():
    # LVLH x along track, y = -orbit normal, z nadir; pitch theta about y. With
    # C_body_from_lvlh = rot2(theta) the zenith unit vector in body axes is (sin, 0, -cos), and
    # N_G,y = 3 n^2 (Iz - Ix) sin cos; Euler's y row (w = (0, -n + theta', 0)) gives
    # Iy theta'' = -3 n^2 (Ix - Iz) theta: stable for Ix > Iz (least inertia along the
    # vertical) with omega_lib^2 = 3 n^2 (Ix - Iz) / Iy.
    field = gravity.load_field("point_mass")
    radius = 6778.137e3
    n = np.sqrt(field.mu / radius**3)
    stable = np.diag([400.0, 300.0, 200.0])  # Ix > Iz
    unstable = np.diag([200.0, 300.0, 400.0])  # Ix < Iz: the same pitch diverges
    omega_lib = n * np.sqrt(3 * (stable[0, 0] - stable[2, 2]) / stable[1, 1])
    theta0 = 0.01  # [rad]
    x_o = np.array([radius, 0, 0, 0, radius * n, 0])  # circular, equatorial
    C_eci_lvlh = np.asarray(frames.C_eci_from_lvlh(x_o[0:3], x_o[3:6]))
    C_lvlh_body = np.asarray(frames.rot2(theta0)).T
    q0 = np.asarray(frames.quat_from_dcm(C_eci_lvlh @ C_lvlh_body)).ravel()
    w0 = np.asarray(frames.rot2(theta0)).dot([0.0, -n, 0.0])  # rotating with LVLH
    x0 = sd.initial_state({"r_o_eci": x_o[0:3], "v_o_eci": x_o[3:6],
                           "q_eci_from_body1": q0, "omega_body1": w0,
                           "q_eci_from_body2": q0, "omega_body2": w0})
    p = sd.parameter_vector({"mass_1": 1e3, "inertia_1": stable, "mass_2": 1e3,
                             "inertia_2": unstable})
    step = sd.sixdof_rkg_step_function(field, default_table())
    h = 10.0
    periods = 4
    n_steps = int(np.ceil(periods * 2 * np.pi / omega_lib / h)) + 2
    xs = np.vstack([x0, np.asarray(step.mapaccum(n_steps)(x0, np.zeros(sd.NU), p, h)).T])
    t = h * np.arange(n_steps + 1)
    theta1 = pitch_history(xs, 1)
    crossings = upward_zero_crossings(t, theta1)
    assert len(crossings) >= periods - 1
    measured = 2 * np.pi / np.diff(crossings).mean()
    # amplitude correction of the sin(2 theta) restoring torque ~ theta0^2 / 4 = 2.5e-5, RKG
    # phase error (omega_lib h)^4 ~ 7e-8, zero crossings at theta'' = 0 interpolate to O(h^3)
    assert measured == pytest.approx(omega_lib, rel=1e-4)
    assert np.abs(theta1).max() < 1.01 * theta0  # bounded: the stable case
    # the wrong inertia difference (Iz - Ix) makes this case unstable, and so it is
    theta2 = pitch_history(xs, 2)
    assert np.abs(theta2).max() > 50 * theta0


# --------------------------------------------------------------------------------------------
# Quaternion norm
# --------------------------------------------------------------------------------------------


def test_pure_quaternion_kinematics_is_tangent_to_the_unit_sphere():
    # q . qdot is a homogeneous cubic polynomial of (q, w); it is identically zero iff all of
    # its (constant) third derivatives vanish, which CasADi gives exactly (sums of +-0.5).
    q = ca.SX.sym("q", 4)
    w = ca.SX.sym("w", 3)
    z = ca.vertcat(q, w)
    radial = ca.dot(q, att.quat_rate(q, w, 0.0))
    third = ca.jacobian(ca.vec(ca.jacobian(ca.gradient(radial, z), z)), z)
    values = np.asarray(ca.Function("d3", [z], [third])(np.zeros(7)))
    assert np.all(values == 0.0)
    # the check can fail: a norm-changing cubic term (0.1 w_x q in the rate) is seen
    bad = ca.dot(q, att.quat_rate(q, w, 0.0) + 0.1 * w[0] * q)
    bad3 = ca.jacobian(ca.vec(ca.jacobian(ca.gradient(bad, z), z)), z)
    assert np.abs(np.asarray(ca.Function("d3b", [z], [bad3])(np.zeros(7)))).max() > 0


def test_quaternion_norm_error_decays_logistically_with_the_gain():
    # With q.qdot_kin = 0, n = q.q obeys n' = 2 k (1 - n) n: the logistic
    # n(t) = 1 / (1 + (1/n0 - 1) exp(-2 k t)).
    gain = 0.05
    f = att.rigid_body_function(quat_gain=gain)
    q0 = np.array([1.0, 0.3, -0.2, 0.4])  # |q|^2 = 1.29
    x0 = np.r_[q0, OMEGA0]
    h, n_steps = 0.05, 800
    xs = rkg_trajectory(f, x0, np.zeros(3), I_ASYM.ravel(order="F"), h, n_steps)
    t = h * np.arange(n_steps + 1)
    n0 = q0 @ q0
    logistic = 1 / (1 + (1 / n0 - 1) * np.exp(-2 * gain * t))
    norms = np.einsum("ij,ij->i", xs[:, 0:4], xs[:, 0:4])
    # RKG's global error of the norm, order 4 (it falls 16x when h halves) and ~1e-9 at
    # h = 0.05 s over 40 s; a wrong rate (2k -> k) would miss by ~0.1
    assert np.abs(norms - logistic).max() < 1e-8
    assert abs(norms[-1] - 1) < 0.1 * (n0 - 1)  # the error really decayed (e^-4)
    # zero gain: the norm error stays (pure kinematics neither grows nor shrinks it)
    xs0 = rkg_trajectory(att.rigid_body_function(quat_gain=0.0), x0, np.zeros(3),
                         I_ASYM.ravel(order="F"), h, n_steps)
    assert abs(xs0[-1, 0:4] @ xs0[-1, 0:4] - n0) < 1e-6


def test_rigid_body_model_blocks_and_invariant():
    model = att.rigid_body_model()
    assert model.name == "rigid_body" and model.f.name() == "rvd_rigid_body_xdot"
    assert [b.name for b in model.states] == ["q_eci_from_body", "omega_body_eci_body"]
    assert model.state_labels[0:4] == ("q_eci_from_body_w", "q_eci_from_body_x",
                                      "q_eci_from_body_y", "q_eci_from_body_z")
    assert model.units("x") == att.STATE_UNITS == ("1",) * 4 + ("rad/s",) * 3
    assert model.units("u") == att.CONTROL_UNITS == ("N m",) * 3
    assert model.block("inertia_body").size == 9
    inv = model.invariants[0].function
    assert float(inv(np.r_[0.6, 0.8, 0, 0, 1, 2, 3])) == pytest.approx(0.0, abs=1e-15)
    assert float(inv(np.r_[1.0, 1.0, 0, 0, 1, 2, 3])) == pytest.approx(1.0)
    # p is column-major: a non-symmetric "inertia" tells the layouts apart
    I_ns = np.array([[100.0, 1.0, 2.0], [3.0, 200.0, 4.0], [5.0, 6.0, 300.0]])
    w, torque = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0, 3.0])
    got = np.asarray(model.f(np.r_[1.0, 0, 0, 0, w], torque, I_ns.ravel(order="F"))).ravel()
    assert np.allclose(got[4:7], np.linalg.solve(I_ns, torque - np.cross(w, I_ns @ w)),
                       rtol=1e-13, atol=0)
    names = [e[0] for e in att.registry_entries()]
    assert len(names) == len(set(names))
    for name, build, _, source, model_name, units in att.registry_entries():
        f = build()
        assert f.name() == name and source
        for io in (*f.name_in(), *f.name_out()):
            assert io in units or (model_name and io in ("x", "u", "p", "xdot"))


# --------------------------------------------------------------------------------------------
# Algebra against numpy
# --------------------------------------------------------------------------------------------


def random_inertia(rng):
    A = rng.normal(size=(3, 3))
    return A @ A.T * 100 + np.diag(rng.uniform(50, 300, 3))


def test_euler_omegadot_equals_3_5_solved_with_numpy():
    rng = np.random.default_rng(RNG_SEED + 2)
    f_sx, f_mx = att.euler_function(), att.euler_function(ca.MX)
    for _ in range(10):
        inertia = random_inertia(rng)
        w, torque = rng.normal(size=3) * 0.3, rng.normal(size=3) * 5
        truth = np.linalg.solve(inertia, torque - np.cross(w, inertia @ w))  # (3.5)
        got = np.asarray(f_sx(w, inertia, torque)).ravel()
        # conditioning of I (<~1e2) times double rounding
        assert np.allclose(got, truth, rtol=1e-12, atol=1e-14 * np.abs(truth).max())
        assert np.allclose(np.asarray(f_mx(w, inertia, torque)).ravel(), got, rtol=1e-14)
        residual = inertia @ got + np.cross(w, inertia @ w) - torque  # (3.5) itself
        assert np.abs(residual).max() < 1e-11 * np.abs(torque).max()
        J = np.asarray(att.inertia_inverse(ca.DM(inertia)))
        assert np.allclose(J, np.linalg.inv(inertia), rtol=1e-12, atol=1e-16)


def test_thruster_wrench_equals_a_numpy_sum():
    rng = np.random.default_rng(RNG_SEED + 3)
    k = 7
    P = rng.normal(size=(3, k)) * 2.0
    D = rng.normal(size=(3, k))
    D /= np.linalg.norm(D, axis=0)
    s = rng.uniform(0, 100, size=k)
    F = D * s
    truth_force, truth_torque = F.sum(axis=1), np.cross(P.T, F.T).sum(axis=0)
    for f in (att.thruster_wrench_function(k), att.thruster_wrench_function(k, ca.MX)):
        force, torque = (np.asarray(v).ravel() for v in f(P, D, s))
        # sums of 7 products of O(100) numbers
        assert np.allclose(force, truth_force, rtol=1e-13, atol=1e-12)
        assert np.allclose(torque, truth_torque, rtol=1e-13, atol=1e-12)
    force, torque = att.thruster_wrench(P, D, s)  # plain numbers in, DM out
    assert np.allclose(np.asarray(torque).ravel(), truth_torque, rtol=1e-13, atol=1e-12)
    # a swapped cross product (d x p) is caught
    assert not np.allclose(np.cross(F.T, P.T).sum(axis=0), np.asarray(torque).ravel())
    r_cp, f_aero = rng.normal(size=3), rng.normal(size=3)
    assert np.allclose(np.asarray(att.aero_torque(r_cp, f_aero)).ravel(),
                       np.cross(r_cp, f_aero), rtol=1e-15, atol=0)
