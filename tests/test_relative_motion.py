"""Relative motion (Henderson §2) against independent truths: the closed-form CW transition
matrix, two inertially propagated orbits, and the symbolic reduction (2.15) -> (2.20)."""

import casadi as ca
import numpy as np
import pytest
from references import cw_stm_closed_form
from scipy.linalg import expm

from rvd import frames, gravity
from rvd.constants import OMEGA_EARTH
from rvd.dynamics import relative_motion as rm
from rvd.integrators import propagate

MU = gravity.load_field("point_mass").mu
R0 = 6778.137e3
N_MEAN = np.sqrt(MU / R0**3)


def cw_jacobian(fun, n):
    x = ca.SX.sym("x", 6)
    return np.asarray(ca.Function("A", [x], [ca.jacobian(fun(x, ca.DM.zeros(3), n), x)])(0))


def test_cw_matches_henderson_2_20_closed_form_stm():
    f = rm.cw_function()
    A = cw_jacobian(f, N_MEAN)
    for t in (60.0, 1500.0, 2 * np.pi / N_MEAN, 3.7e4):
        phi_ref = cw_stm_closed_form(N_MEAN, t)
        phi = expm(A * t)
        # 1e-12 relative: expm of a 6x6 with |A t| <~ 30 loses a few digits at most
        assert np.abs(phi - phi_ref).max() <= 1e-12 * np.abs(phi_ref).max()


def test_cw_flipped_coriolis_variant_fails_the_stm_check():
    def wrong(x, a, n):  # Coriolis terms with the opposite sign
        return ca.vertcat(x[3:6], -2 * n * x[5] + a[0], -n * n * x[1] + a[1],
                          3 * n * n * x[2] + 2 * n * x[3] + a[2])

    A = cw_jacobian(wrong, N_MEAN)
    t = 1500.0
    phi_ref = cw_stm_closed_form(N_MEAN, t)
    assert np.abs(expm(A * t) - phi_ref).max() > 1e-3 * np.abs(phi_ref).max()


def test_cw_cvodes_propagation_equals_closed_form_stm():
    f = rm.cw_autonomous_function()
    x0 = np.array([-1000.0, 50.0, 200.0, 0.3, -0.05, 0.1])
    t = np.linspace(0.0, 2 * np.pi / N_MEAN, 9)
    xs = propagate(f, x0, t, p=[N_MEAN], rtol=1e-13, atol=1e-12)
    for k, tk in enumerate(t):
        expected = cw_stm_closed_form(N_MEAN, tk) @ x0
        # 1e-10 relative of a ~1e3 m state: CVODES at rtol 1e-13 over one orbit
        assert np.abs(xs[k] - expected).max() <= 1e-10 * np.abs(x0).max() * 10


def test_linear_2_15_reduces_to_cw_2_20_for_circular_spherical_case():
    rng = np.random.default_rng(1)
    px = -N_MEAN**2 * np.diag([1.0, 1.0, -2.0])  # (2.17)
    omega = np.array([0.0, -N_MEAN, 0.0])  # (2.18)
    lin, cw = rm.linear_function(), rm.cw_function()
    for _ in range(5):
        x = rng.normal(size=6) * [1e3, 1e3, 1e3, 1, 1, 1]
        a = rng.normal(size=3) * 1e-3
        got = np.asarray(lin(x, a, px, omega, np.zeros(3))).ravel()
        assert np.allclose(got, np.asarray(cw(x, a, N_MEAN)).ravel(), rtol=1e-14, atol=1e-20)


def circular_target(inc_deg=51.6, radius=R0, u=0.0):
    inc = np.radians(inc_deg)
    v = np.sqrt(MU / radius)
    r = radius * np.array([np.cos(u), np.sin(u) * np.cos(inc), np.sin(u) * np.sin(inc)])
    vv = v * np.array([-np.sin(u), np.cos(u) * np.cos(inc), np.cos(u) * np.sin(inc)])
    return np.r_[r, vv]


def two_body_inertial_function(field, a_cmd_lvlh):
    """Chaser and target as two inertial orbits in ``field``, no LVLH kinematics involved.

    State: target (r_t, v_t), chaser inertial offset (dr, dv) = (r_c - r_t, v_c - v_t), and
    the Greenwich angle. Propagating the chaser's inertial orbit as its offset (Encke's
    formulation) lets CVODES control the error of the 1 km difference, not of two 7000 km
    positions (those would limit the truth to ~5e-6 m). The chaser's applied specific force
    is a constant LVLH vector rotated into ECI by a_o of the target's state.
    """
    x = ca.SX.sym("x", 13)  # target (6), chaser offset (6), greenwich angle
    u = ca.SX.sym("u", 0)
    p = ca.SX.sym("p", 0)
    r_t, v_t, dr, dv, theta = x[0:3], x[3:6], x[6:9], x[9:12], x[12]
    g = field.eci_function()
    C = frames.C_eci_from_lvlh(r_t, v_t)
    g_t = g(r_t, theta)[0]
    dg = g(r_t + dr, theta)[0] - g_t
    return ca.Function("two_body", [x, u, p],
                       [ca.vertcat(v_t, g_t, dv, dg + C @ a_cmd_lvlh, OMEGA_EARTH)])


def two_body_to_lvlh(field, x_two):
    to_lvlh, _ = rm.inertial_functions(field)
    x_t = x_two[0:6]
    return np.asarray(to_lvlh(x_t + x_two[6:12], x_t, x_two[12])).ravel()


def two_body_initial(field, x_rel0, x_tgt):
    _, to_eci = rm.inertial_functions(field)
    x_c = np.asarray(to_eci(x_rel0, x_tgt, 0.0)).ravel()
    return np.r_[x_tgt, x_c - x_tgt, 0.0]


@pytest.mark.parametrize("field_name", ["point_mass", "j2"])
@pytest.mark.parametrize("thrust", [False, True])
def test_exact_2_9_equals_difference_of_two_inertial_orbits(field_name, thrust):
    field = gravity.load_field(field_name)
    x_tgt = circular_target()
    x_rel0 = np.array([-800.0, 300.0, 500.0, 0.05, -0.1, 0.2])  # ~1 km separation
    # small enough that the separation stays ~1 km over the orbit
    a_cmd = np.array([2e-7, -1e-7, 1e-7]) if thrust else np.zeros(3)
    period = 2 * np.pi / N_MEAN
    t = np.linspace(0.0, period, 5)

    rel = rm.augmented_function("nonlinear", field)
    xs_rel = propagate(rel, np.r_[x_rel0, x_tgt, 0.0], t, u=a_cmd, rtol=1e-13, atol=1e-10)
    two = two_body_inertial_function(field, a_cmd)
    xs_two = propagate(two, two_body_initial(field, x_rel0, x_tgt), t, rtol=1e-13, atol=1e-10)
    for k in range(len(t)):
        x_rel_truth = two_body_to_lvlh(field, xs_two[k])
        # acceptance: better than 1e-6 m after one orbit at 1 km; velocities to 1e-9 m/s
        assert np.abs(xs_rel[k, 0:3] - x_rel_truth[0:3]).max() < 1e-6, k
        assert np.abs(xs_rel[k, 3:6] - x_rel_truth[3:6]).max() < 1e-9
    # the J2 and point-mass runs really differ (the J2 truth is not a point-mass one)
    if field_name == "j2":
        pm_rel = propagate(rm.augmented_function("nonlinear", gravity.load_field("point_mass")),
                           np.r_[x_rel0, x_tgt, 0.0], t, u=a_cmd, rtol=1e-13, atol=1e-10)
        assert np.abs(pm_rel[-1, 0:3] - xs_rel[-1, 0:3]).max() > 1e-3


def test_exact_form_with_flipped_coriolis_fails_the_inertial_check():
    field = gravity.load_field("point_mass")
    x_tgt = circular_target()
    x_rel0 = np.array([-800.0, 300.0, 500.0, 0.05, -0.1, 0.2])
    ref = rm.reference_function(field)
    x = ca.SX.sym("x", 13)
    C, omega, omega_dot, g_t = ref(x[6:12], x[12])[0:4]
    g_c = field.eci_function()(x[6:9] + C @ x[0:3], x[12])[0]
    good = rm.exact_xdot(x[0:6], ca.DM.zeros(3), C, omega, omega_dot, g_c, g_t)
    wrong = ca.vertcat(good[0:3], good[3:6] + 4 * ca.cross(omega, x[3:6]))  # -2W v -> +2W v
    f_wrong = ca.Function("wrong", [x, ca.SX.sym("u", 3), ca.SX.sym("p", 0)],
                          [ca.vertcat(wrong, x[9:12], g_t, 0)])
    t = np.array([0.0, 600.0])
    xs = propagate(f_wrong, np.r_[x_rel0, x_tgt, 0.0], t)
    two = two_body_inertial_function(field, np.zeros(3))
    xs_two = propagate(two, two_body_initial(field, x_rel0, x_tgt), t)
    truth = two_body_to_lvlh(field, xs_two[-1])
    assert np.abs(xs[-1, 0:3] - truth[0:3]).max() > 1.0


def test_linearized_error_is_quadratic_in_separation():
    # (2.15) drops O(|x|^2/R) terms of (2.9): halving the offset quarters the error.
    field = gravity.load_field("j2")
    x_tgt = circular_target()
    t = np.array([0.0, 1500.0])
    errors = []
    for scale in (1.0, 0.5):
        x0 = scale * np.array([2000.0, -1000.0, 1500.0, 0.0, 0.0, 0.0])
        runs = [propagate(rm.augmented_function(model, field), np.r_[x0, x_tgt, 0.0], t,
                          rtol=1e-12, atol=1e-10)[-1, 0:3] for model in ("nonlinear", "linear")]
        errors.append(np.linalg.norm(runs[0] - runs[1]))
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.02)  # 2 %: cubic terms


def test_linear_model_point_mass_circular_has_cw_jacobian():
    # Px from gravity.px_lvlh, W from the reference state: the Jacobian of the linear model
    # about a circular point-mass orbit is exactly the CW matrix.
    field = gravity.load_field("point_mass")
    rel = rm.relative_function("linear", field)
    x = ca.SX.sym("x", 6)
    x_tgt = circular_target(inc_deg=28.5, u=0.8)
    A = np.asarray(ca.Function("A", [x], [ca.jacobian(rel(x, ca.DM.zeros(3), x_tgt, 0)[0], x)])(0))
    A_cw = cw_jacobian(rm.cw_function(), N_MEAN)
    assert np.abs(A - A_cw).max() <= 1e-12 * np.abs(A_cw).max()


def test_lvlh_inertial_round_trip_and_rate():
    field = gravity.load_field("j2")
    to_lvlh, to_eci = rm.inertial_functions(field)
    x_tgt = circular_target(inc_deg=70.0, u=1.0)
    x_rel = np.array([100.0, -20.0, 30.0, 0.1, 0.2, -0.3])
    back = np.asarray(to_lvlh(to_eci(x_rel, x_tgt, 0.4), x_tgt, 0.4)).ravel()
    assert np.allclose(back, x_rel, rtol=1e-12, atol=1e-9)


def test_j2_reference_frame_rate_matches_a_dot():
    # On a J2 orbit the LVLH frame yaws slowly (omega_z != 0); a_dot = a W must still hold.
    field = gravity.load_field("j2")
    ref = rm.reference_function(field)
    f = rm.inertial_point_function(field)
    x_tgt = circular_target(inc_deg=51.6, u=0.9)
    dt = 0.1
    xs = propagate(f, np.r_[x_tgt, 0.0], [0.0, dt, 2 * dt], rtol=1e-13, atol=1e-10)
    C0 = np.asarray(ref(xs[0, 0:6], 0.0)[0])
    C2 = np.asarray(ref(xs[2, 0:6], 0.0)[0])
    C1, omega = (np.asarray(v) for v in ref(xs[1, 0:6], 0.0)[0:2])
    C_dot = (C2 - C0) / (2 * dt)
    assert abs(omega[2, 0]) > 1e-7 * N_MEAN  # the J2 yaw is really there
    # central-difference error ~ dt^2 n^3 / 6 ~ 2e-12, far below |W| ~ 1e-3
    assert np.abs(C_dot - C1 @ frames.skew(omega.ravel()).full()).max() < 1e-11


def test_function_names_and_model_metadata():
    f = rm.augmented_function("nonlinear", gravity.load_field("j2"))
    assert f.name() == "rvd_rel_nonlinear_j2_aug_xdot"
    assert rm.cw_function().name_in() == ["x_ct_lvlh", "a_cmd_lvlh", "n"]
    assert len(rm.STATE_NAMES) == len(rm.STATE_UNITS) == 6
    assert len(rm.AUGMENTED_STATE_NAMES) == f.size1_in(0) == 13
    with pytest.raises(ValueError, match="model must be"):
        rm.relative_function("cw", gravity.load_field("j2"))
