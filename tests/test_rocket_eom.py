"""Rigid variable-mass rocket (rvd.rocket.eom, rvd.rocket.frames), Cornelisse ch. 4, against
independent truths: matrices written out from the book's element formulas (numpy), Tsiolkovsky,
conservation of energy and angular momentum, the analytic jet-damping decay, the analytic
misalignment moment, Euler-angle rates integrated beside the direction cosines."""

import casadi as ca
import numpy as np
import pytest

from rvd import registry
from rvd.integrators import propagate
from rvd.rocket import eom
from rvd.rocket import frames as rf

RNG = np.random.default_rng(20261215)


def R1(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def R2(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def R3(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def A_VH_book(psi, th, ph):
    """Cornelisse (4.1-11), element by element."""
    cps, sps, cth, sth, cph, sph = (np.cos(psi), np.sin(psi), np.cos(th), np.sin(th),
                                    np.cos(ph), np.sin(ph))
    return np.array([
        [cth * cps, cth * sps, -sth],
        [-cph * sps + sph * sth * cps, cph * cps + sph * sth * sps, sph * cth],
        [sph * sps + cph * sth * cps, -sph * cps + cph * sth * sps, cph * cth]])


def dm(x):
    return np.asarray(ca.DM(x))


# ------------------------------------------------------------------------------- frames


def test_A_VH_is_orthogonal_det_plus_one_and_is_yaw_pitch_bank():
    for _ in range(20):
        psi, th, ph = RNG.uniform(-np.pi, np.pi), RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3)
        A = dm(rf.C_body_from_ned(psi, th, ph))
        np.testing.assert_allclose(A, A_VH_book(psi, th, ph), atol=1e-15)
        np.testing.assert_allclose(A, R1(ph) @ R2(th) @ R3(psi), atol=1e-15)
        np.testing.assert_allclose(A @ A.T, np.eye(3), atol=1e-15)
        assert abs(np.linalg.det(A) - 1) < 1e-14
        # the nose (body x) in NED: azimuth psi from north towards east, pitch th above horizon
        np.testing.assert_allclose(A[0], [np.cos(th) * np.cos(psi), np.cos(th) * np.sin(psi),
                                          -np.sin(th)], atol=1e-15)
        yaw, pitch, bank, singular = rf.euler_angles(A)
        assert not singular
        np.testing.assert_allclose([yaw, pitch, bank], [psi, th, ph], atol=1e-12)
    # discriminate: the reversed sequence is a different matrix
    assert np.abs(R3(0.3) @ R2(0.4) @ R1(0.5) - A_VH_book(0.3, 0.4, 0.5)).max() > 0.05


def test_A_HG_rows_are_north_east_down_and_A_G_chains_with_the_hour_angle():
    for _ in range(10):
        lat, lon, hg = RNG.uniform(-1.4, 1.4), RNG.uniform(-3, 3), RNG.uniform(0, 6)
        A = dm(rf.C_ned_from_ecef(lat, lon))
        up = np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
        north = np.array([-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)])
        east = np.cross([0, 0, 1], up) / np.linalg.norm(np.cross([0, 0, 1], up))
        np.testing.assert_allclose(A, np.vstack([north, east, -up]), atol=1e-15)
        np.testing.assert_allclose(A, R2(-np.pi / 2 - lat) @ R3(lon), atol=1e-15)
        assert abs(np.linalg.det(A) - 1) < 1e-14
        np.testing.assert_allclose(dm(rf.C_ecef_from_eci(hg)), R3(hg), atol=1e-15)
        # (4.1-18) and rigid_rocket.md §7 step 1: A_HG(lat, lon) A_G(H) = A_HG(lat, lon + H)
        np.testing.assert_allclose(A @ R3(hg), dm(rf.C_ned_from_ecef(lat, lon + hg)),
                                   atol=1e-14)
        # (4.3-12) round trip
        rg = 7e6 * up
        np.testing.assert_allclose(dm(rf.latitude_longitude(rg)).ravel(), [7e6, lat, lon],
                                   rtol=1e-14, atol=1e-12)


def test_the_pitch_90_deg_singularity_is_reported_not_hidden():
    base = A_VH_book(0.4, np.pi / 2, 1.1)
    # at +90 deg A_VH depends on bank - yaw only: yaw and bank cannot be separated
    np.testing.assert_allclose(A_VH_book(0.9, np.pi / 2, 1.6), base, atol=1e-15)
    np.testing.assert_allclose(A_VH_book(0.9, -np.pi / 2, 0.6),
                               A_VH_book(0.4, -np.pi / 2, 1.1), atol=1e-15)
    yaw, pitch, bank, singular = rf.euler_angles(base)
    assert singular and np.isnan(yaw) and np.isnan(bank) and abs(pitch - np.pi / 2) < 1e-7
    out = dm(rf.euler_angles_from_dcm(ca.DM(base))).ravel()
    assert out[3] < 1e-12  # cos(pitch) = 0 is returned with the angles
    # 1 deg away the angles are recovered
    yaw, pitch, bank, singular = rf.euler_angles(A_VH_book(0.4, np.radians(89), 1.1))
    assert not singular and abs(yaw - 0.4) < 1e-9 and abs(bank - 1.1) < 1e-9


# ------------------------------------------------------------------------------- dynamics


def params(**over):
    """A small test vehicle, vacuum, no aerodynamics, homogeneous gravity (0 by default)."""
    base = dict(exhaust_velocity=2500.0, exit_pressure=0.0, exit_area=0.0,
                r_exit_body=[-3.0, 0.0, 0.0], mass_full=1000.0, mass_empty=400.0,
                inertia_full=[50.0, 4000.0, 4000.0], inertia_empty=[20.0, 1500.0, 1500.0],
                reference_area=0.0, reference_length=1.0, axial_force_coefficient=0.0,
                normal_force_slope=0.0, x_center_of_pressure=0.0, pitch_damping_coefficient=0.0,
                mu=3.986004418e14, j2=0.0, radius_gravity=6378136.3, g_uniform_eci=[0, 0, 0],
                omega_earth=0.0, radius_earth=6378136.3, pressure_sea_level=101325.0,
                atmosphere_on=0.0)
    base.update(over)
    return eom.parameter_vector(base)


def state(v_body=(0, 0, 0), omega=(0, 0, 0), C=None, r=(7e6, 0, 0), mass=1000.0):
    C = np.eye(3) if C is None else C
    return np.concatenate([v_body, omega, np.asarray(C).reshape(-1, order="F"), r, [mass]])


UNIFORM = registry.model("rocket_rigid_uniform")
ROUND = registry.model("rocket_rigid")


@pytest.mark.parametrize("spin", [0.0, 2.0])
def test_vacuum_speed_gain_is_tsiolkovsky_minus_gravity_loss(spin):
    # thrust along body x = inertial +X (up), gravity -g0 X: dv = c ln(m0/m1) - g0 t_b, with
    # c = V_e + p_e A_e / mdot (pressure thrust in vacuum, (4.2-49)); a roll spin changes nothing
    g0, mdot, tb, ve, pe, ae = 9.80665, 20.0, 25.0, 2500.0, 3e4, 0.05
    p = params(g_uniform_eci=[-g0, 0, 0], exit_pressure=pe, exit_area=ae)
    x0 = state(omega=(spin, 0, 0))
    xs = propagate(UNIFORM.f, x0, [0.0, tb], u=[mdot, 0.0, 0.0], p=p, rtol=1e-12, atol=1e-10)
    m1 = 1000.0 - mdot * tb
    assert abs(xs[-1, 18] - m1) < 1e-9
    C = xs[-1, 6:15].reshape(3, 3, order="F")
    v_eci = C.T @ xs[-1, 0:3]
    c = ve + pe * ae / mdot
    expected = c * np.log(1000.0 / m1) - g0 * tb
    assert abs(v_eci[0] - expected) < 1e-6  # CVODES at rtol 1e-12 on ~2 km/s
    assert np.linalg.norm(v_eci[1:]) < 1e-8
    # discriminate: without the pressure thrust the gain is measurably lower
    assert expected - (ve * np.log(1000.0 / m1) - g0 * tb) > 50.0


def test_torque_free_constant_mass_body_conserves_energy_and_angular_momentum():
    inertia = [300.0, 500.0, 650.0]  # asymmetric: the motion is a genuine tumble
    p = params(inertia_full=inertia, inertia_empty=inertia)
    w0 = np.array([0.3, -0.8, 0.5])
    xs = propagate(UNIFORM.f, state(v_body=(10, -5, 3), omega=w0), np.linspace(0, 40, 41),
                   u=[0.0, 0.0, 0.0], p=p, rtol=1e-12, atol=1e-12)
    Iv = np.array(inertia)
    E0 = 0.5 * np.sum(Iv * w0**2)
    H0 = Iv * w0  # inertial = body at t = 0 (A_V = U)
    for x in xs:
        w = x[3:6]
        C = x[6:15].reshape(3, 3, order="F")
        assert abs(0.5 * np.sum(Iv * w**2) - E0) < 1e-10 * E0
        np.testing.assert_allclose(C.T @ (Iv * w), H0, atol=1e-9 * np.linalg.norm(H0))
        np.testing.assert_allclose(C.T @ x[0:3], [10, -5, 3], atol=1e-8)  # free translation
    assert np.abs(xs[-1, 3:6] - w0).max() > 0.1  # it did tumble


def test_constant_rate_turns_the_direction_cosines_as_R_k():
    # (4.3-6): constant body rate w about axis 2 gives A_V(t) = R_2(w t) A_V(0)
    p = params(inertia_full=[100.0, 100.0, 100.0], inertia_empty=[100.0, 100.0, 100.0])
    A0 = R3(0.3) @ R1(0.2)
    xs = propagate(UNIFORM.f, state(omega=(0, 0.7, 0), C=A0), [0.0, 3.0], u=[0, 0, 0], p=p)
    np.testing.assert_allclose(xs[-1, 6:15].reshape(3, 3, order="F"), R2(0.7 * 3.0) @ A0,
                               atol=1e-10)
    assert np.abs(R2(-0.7 * 3.0) @ A0 - R2(0.7 * 3.0) @ A0).max() > 0.5  # the sign matters


def test_jet_damping_decays_a_pitch_rate_at_the_analytic_rate():
    # I q' = -Idot q - mdot x_e^2 q with I = I0 - k t: q = q0 ((I0 - k t)/I0)^((c - k)/k)
    mdot, xe, q0 = 20.0, -3.0, 0.2
    p = params()
    t = np.linspace(0, 25, 6)
    xs = propagate(UNIFORM.f, state(omega=(0, q0, 0)), t, u=[mdot, 0, 0], p=p, rtol=1e-12,
                   atol=1e-14)
    I0, k = 4000.0, mdot * (4000.0 - 1500.0) / 600.0
    c = mdot * xe**2
    q_exact = q0 * ((I0 - k * t) / I0) ** ((c - k) / k)
    np.testing.assert_allclose(xs[:, 4], q_exact, rtol=1e-9)
    assert q_exact[-1] < 0.8 * q0  # it does decay
    # discriminate: dropping the inertia-rate term (many authors do, the book warns) is off
    q_no_idot = q0 * ((I0 - k * t) / I0) ** (c / k)
    assert np.abs(q_no_idot[-1] - xs[-1, 4]) > 0.05 * q0


def test_a_thrust_misalignment_produces_the_analytic_moment():
    mdot, ve = 20.0, 2500.0
    re = np.array([-3.0, 0.02, -0.015])
    Iv = np.array([50.0, 4000.0, 4000.0])
    p = params(r_exit_body=re.tolist())
    xdot = np.asarray(UNIFORM.f(state(), [mdot, 0.0, 0.0], p)).ravel()
    F = np.array([mdot * ve, 0, 0])
    # r_e x F = (0, z_e F_x, -y_e F_x): the (4.2-58e, f) terms z_e F_x and -y_e F_x
    np.testing.assert_allclose(xdot[3:6] * Iv, [0.0, re[2] * F[0], -re[1] * F[0]], rtol=1e-12,
                               atol=1e-12)
    # a gimbal deflection delta_p: F = T (cos d, 0, sin d), M_y = z_e F_x - x_e F_z
    d = 0.05
    xdot = np.asarray(UNIFORM.f(state(), [mdot, d, 0.0], p)).ravel()
    Fx, Fz = mdot * ve * np.cos(d), mdot * ve * np.sin(d)
    assert abs(xdot[4] * Iv[1] - (re[2] * Fx - re[0] * Fz)) < 1e-9 * abs(re[0] * Fz)


def test_exact_rotational_form_differs_from_the_book_scalar_form_only_at_second_order():
    w = ca.DM([0.3, -0.2, 0.4])
    Iv, Idot, mdot = ca.DM([50, 4000, 3900]), ca.DM([-1, -80, -80]), 20.0
    MA = ca.DM([1.0, 2.0, -3.0])

    def gap(eps):
        re = ca.DM([-3.0, 0.6 * eps, -0.8 * eps])
        F = ca.DM([5e4, 900 * eps, -400 * eps])
        exact = eom.rotational_rate(w, Iv, Idot, mdot, re, F, MA)
        book = eom.book_rotational_rates(w, Iv, Idot, mdot, re, F, MA)
        return float(ca.norm_2(exact - book))

    g1, g2 = gap(0.01), gap(0.02)
    assert g1 > 0
    assert abs(g2 / g1 - 4.0) < 0.01  # quadratic in (y_e, z_e, F_y, F_z)
    assert gap(0.0) < 1e-15  # symmetric rocket: identical


def test_euler_rates_integrated_agree_with_the_direction_cosines():
    # exact form: (4.3-25..27) with Omega - A_VH omega_H (rigid_rocket.md §7), integrated beside
    # the 19 states of a fast horizontal flight over a rotating Earth
    p = params(omega_earth=7.292115e-5, inertia_full=[300.0, 500.0, 650.0],
               inertia_empty=[300.0, 500.0, 650.0])
    x = ca.SX.sym("x", 19)
    ang = ca.SX.sym("ang", 3)
    C = ca.reshape(x[6:15], 3, 3)
    r, v_eci = x[15:18], C.T @ x[0:3]
    A_H = rf.C_ned_from_eci(r)
    A_VH = C @ A_H.T
    w_exact = x[3:6] - A_VH @ eom.horizon_rate_ned(r, v_eci, 7.292115e-5)
    f_model = ROUND.f(x, ca.DM([0, 0, 0]), ca.DM(p))
    aug = ca.Function("aug", [ca.vertcat(x, ang), ca.SX.sym("u", 0), ca.SX.sym("p", 0)],
                      [ca.vertcat(f_model, eom.euler_rates(ang, w_exact))])
    book = ca.Function("book", [ca.vertcat(x, ang), ca.SX.sym("u", 0), ca.SX.sym("p", 0)],
                       [ca.vertcat(f_model, eom.euler_rates(ang, x[3:6]))])
    lat, lon = 0.4, 1.0
    r0 = 6.578e6 * np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])
    AH0 = R2(-np.pi / 2 - lat) @ R3(lon)
    psi, th, ph = 0.7, 0.5, -0.3
    AV0 = A_VH_book(psi, th, ph) @ AH0
    v0 = AV0 @ (AH0.T @ np.array([5000.0, 5000.0, 0.0]))  # 7 km/s horizontal, north-east
    z0 = np.r_[v0, 0.05, -0.04, 0.03, AV0.reshape(-1, order="F"), r0, 1000.0, psi, th, ph]
    t = np.linspace(0, 30, 7)
    zs = propagate(aug, z0, t, rtol=1e-12, atol=1e-12)
    zb = propagate(book, z0, t, rtol=1e-12, atol=1e-12)
    for z in zs:
        CV = z[6:15].reshape(3, 3, order="F")
        rr = z[15:18]
        AH = dm(rf.C_ned_from_eci(ca.DM(rr)))
        yaw, pitch, bank, singular = rf.euler_angles(CV @ AH.T)
        assert not singular
        np.testing.assert_allclose(z[19:22], [yaw, pitch, bank], atol=1e-8)
    # discriminate: the book's (4.3-24) neglect of the horizon rotation drifts (~V/R ~ 1e-3 rad/s)
    assert np.abs(zb[-1, 19:22] - zs[-1, 19:22]).max() > 1e-3


def test_quaternion_model_matches_the_direction_cosine_model():
    q = registry.model("rocket_rigid_quat")
    p = params(inertia_full=[300.0, 500.0, 650.0], inertia_empty=[200.0, 400.0, 500.0],
               g_uniform_eci=[0, 0, 0], r_exit_body=[-3.0, 0.01, 0.0])
    p = np.asarray(p)
    w0 = [0.2, -0.3, 0.1]
    xd = propagate(ROUND.f, state(omega=w0), np.linspace(0, 10, 3), u=[20, 0.01, 0], p=p)
    xq = propagate(q.f, np.r_[0, 0, 0, w0, 1, 0, 0, 0, 7e6, 0, 0, 1000.0], np.linspace(0, 10, 3),
                   u=[20, 0.01, 0], p=p)
    np.testing.assert_allclose(xq[:, 0:6], xd[:, 0:6], atol=1e-8)
    np.testing.assert_allclose(xq[:, 10:14], xd[:, 15:19], rtol=1e-10)


def test_j2_gravity_option_in_body_axes_matches_the_closed_form():
    # g = -mu r / R^3 [(1 + k (1 - 5 z^2/R^2)) x, (...) y, (1 + k (3 - 5 z^2/R^2)) z],
    # k = 1.5 J2 (Re/R)^2, written here; the model resolves it in body axes with A_V (4.2-58a-c)
    mu, j2, re = 3.986004418e14, 1.08263e-3, 6378136.3
    p = params(j2=j2)
    r = np.array([4.1e6, -3.2e6, 4.4e6])
    R = np.linalg.norm(r)
    k = 1.5 * j2 * (re / R) ** 2
    zz = (r[2] / R) ** 2
    g = -mu / R**3 * np.array([r[0] * (1 + k * (1 - 5 * zz)), r[1] * (1 + k * (1 - 5 * zz)),
                               r[2] * (1 + k * (3 - 5 * zz))])
    C = R1(0.3) @ R2(-0.7) @ R3(2.0)
    xdot = np.asarray(ROUND.f(state(C=C, r=r), [0.0, 0.0, 0.0], p)).ravel()
    np.testing.assert_allclose(xdot[0:3], C @ g, rtol=1e-12, atol=1e-12)
    central = np.asarray(ROUND.f(state(C=C, r=r), [0.0, 0.0, 0.0], params())).ravel()
    assert np.linalg.norm(central[0:3] - C @ g) > 1e-3  # J2 is ~1e-2 m/s^2 here


def test_registered_rocket_functions_and_the_generated_c():
    from rvd.codegen.build import compiled, compiler

    names = [n for n in registry.function_names() if "rocket" in n]
    assert {"rvd_rocket_rigid_xdot", "rvd_rocket_rigid_quat_xdot", "rvd_rocket_rigid_uniform_xdot",
            "rvd_rocket_ascent_flat_xdot", "rvd_rocket_C_body_from_ned",
            "rvd_rocket_euler_rates", "rvd_rocket_orthogonality_error"} <= set(names)
    assert registry.function("rvd_rocket_rigid_xdot") is ROUND.f
    for name in names:
        info = registry.function_info(name)
        assert all(u.strip() for _, _, u in (*info.inputs, *info.outputs)), name
    if compiler() is None:
        pytest.skip("no C compiler on the PATH")
    c_f = compiled(ROUND.f)
    assert c_f is not None
    for _ in range(3):
        x = state(v_body=RNG.normal(0, 300, 3), omega=RNG.normal(0, 0.2, 3),
                  C=R1(RNG.uniform(0, 6)) @ R2(RNG.uniform(-1, 1)), r=RNG.normal(0, 2e4, 3) +
                  [6.43e6, 0, 0], mass=900.0)  # ~50 km up: the atmosphere acts
        u = [RNG.uniform(0, 30), RNG.normal(0, 0.05), RNG.normal(0, 0.05)]
        p = params(j2=1.08e-3, omega_earth=7.29e-5, atmosphere_on=1.0, reference_area=0.15,
                   axial_force_coefficient=0.4, normal_force_slope=10.0,
                   x_center_of_pressure=-1.5, pitch_damping_coefficient=-1500.0)
        expected = np.asarray(ROUND.f(x, u, p))
        assert np.all(np.isfinite(expected))
        np.testing.assert_allclose(np.asarray(c_f(x, u, p)), expected, rtol=1e-12, atol=1e-12)
