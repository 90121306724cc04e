"""Frames, rotations and quaternions: property tests against independent constructions."""

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rvd import frames

# Round-off of a handful of products of unit-size numbers.
TOL = 1e-12

unit_floats = st.floats(-1.0, 1.0, allow_nan=False)
quats = st.tuples(unit_floats, unit_floats, unit_floats, unit_floats).filter(
    lambda q: np.linalg.norm(q) > 0.1
).map(lambda q: np.asarray(q) / np.linalg.norm(q))
angles = st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)
vectors = st.tuples(*(st.floats(-10, 10, allow_nan=False),) * 3).map(np.asarray)


def npa(x):
    return np.asarray(x, dtype=float)


def test_frames_registry_spells_out_lvlh_axes():
    text = frames.FRAMES["lvlh"]
    assert "nadir" in text and "negative orbit normal" in text and "V-bar" in text


@given(vectors, vectors)
def test_skew_is_cross_product(a, b):
    assert np.allclose(npa(frames.skew(a)) @ b, np.cross(a, b), atol=1e-12)


@given(angles)
def test_elementary_rotations_are_passive(angle):
    # scipy's from_euler gives the active rotation matrix; the passive (frame) one is its
    # transpose. A rot3 coded as the active matrix would fail here.
    for axis, fn in zip("xyz", (frames.rot1, frames.rot2, frames.rot3), strict=True):
        active = Rotation.from_euler(axis, angle).as_matrix()
        assert np.allclose(npa(fn(angle)), active.T, atol=TOL)


@given(quats)
def test_dcm_from_quat_orthonormal_det_one_and_matches_scipy(q):
    C = npa(frames.dcm_from_quat(q))
    assert np.allclose(C @ C.T, np.eye(3), atol=TOL)
    assert np.linalg.det(C) == pytest.approx(1.0, abs=TOL)
    # scipy quaternions are scalar last and Hamilton; as_matrix is the active matrix R(q).
    scipy_C = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    assert np.allclose(C, scipy_C, atol=TOL)


@given(quats)
def test_quat_dcm_round_trip(q):
    q_back = npa(frames.quat_from_dcm(frames.dcm_from_quat(q))).ravel()
    q_canonical = q if q[0] >= 0 else -q
    # near q0 = 0 both signs are the same rotation: compare rotations there
    if abs(q[0]) < 1e-9:
        assert np.allclose(npa(frames.dcm_from_quat(q_back)), npa(frames.dcm_from_quat(q)),
                           atol=TOL)
    else:
        assert np.allclose(q_back, q_canonical, atol=TOL)
    assert q_back[0] >= 0


@pytest.mark.parametrize("angle", [np.pi, np.pi - 1e-9, 1e-12, 0.0])
@pytest.mark.parametrize("axis", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1)])
def test_shepperd_is_robust_near_180_and_0_deg(axis, angle):
    # Near 180 deg the trace branch alone would divide by ~0; Shepperd picks a diagonal pivot.
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    q = npa(frames.quat_from_axis_angle(axis, angle)).ravel()
    C = npa(frames.dcm_from_quat(q))
    q_back = npa(frames.quat_from_dcm(C)).ravel()
    assert np.all(np.isfinite(q_back))
    assert np.allclose(npa(frames.dcm_from_quat(q_back)), C, atol=TOL)


def test_quat_from_dcm_is_symbolic():
    C = ca.SX.sym("C", 3, 3)
    fn = ca.Function("q", [C], [frames.quat_from_dcm(C)])
    R = Rotation.from_rotvec([0.3, -2.9, 0.4]).as_matrix()
    q = npa(fn(R)).ravel()
    assert np.allclose(npa(frames.dcm_from_quat(q)), R, atol=TOL)


@given(quats, quats)
def test_quaternion_composition_matches_dcm_product(p, q):
    C_pq = npa(frames.dcm_from_quat(frames.quat_multiply(p, q)))
    assert np.allclose(C_pq, npa(frames.dcm_from_quat(p)) @ npa(frames.dcm_from_quat(q)),
                       atol=TOL)
    # the conjugate inverts
    ident = npa(frames.quat_multiply(p, frames.quat_conjugate(p))).ravel()
    assert np.allclose(ident, [1, 0, 0, 0], atol=TOL)


def test_composition_discriminates_order():
    # q1 (x) q2 != q2 (x) q1 for non-commuting rotations: the test above would catch a
    # product written in the wrong order.
    p = npa(frames.quat_from_axis_angle([1, 0, 0], 0.7)).ravel()
    q = npa(frames.quat_from_axis_angle([0, 1, 0], 0.4)).ravel()
    wrong = npa(frames.dcm_from_quat(frames.quat_multiply(q, p)))
    right = npa(frames.dcm_from_quat(p)) @ npa(frames.dcm_from_quat(q))
    assert not np.allclose(wrong, right, atol=1e-3)


@given(quats, vectors)
@settings(max_examples=30)
def test_quaternion_kinematics_matches_dcm_kinematics(q, omega):
    # Henderson (App. A): with a = R(q) mapping body to inertial, a_dot = a W. Differentiate
    # R(q) along q_dot (automatic derivative) and compare.
    qs = ca.SX.sym("q", 4)
    C_of_q = ca.Function("C", [qs], [ca.vec(frames.dcm_from_quat(qs))])
    q_dot = npa(frames.quat_kinematics(q, omega)).ravel()
    jac = ca.Function("J", [qs], [ca.jacobian(C_of_q(qs), qs)])
    C_dot = (npa(jac(q)) @ q_dot).reshape(3, 3, order="F")
    C = npa(frames.dcm_from_quat(q))
    assert np.allclose(C_dot, C @ npa(frames.skew(omega)), atol=1e-10)


def test_quaternion_kinematics_discriminates_the_inertial_rate_convention():
    # q_dot = 1/2 (0, omega) (x) q (omega in inertial axes) gives C_dot = W C, not C W.
    q = npa(frames.quat_from_axis_angle(np.array([1, 2, 2]) / 3, 1.0)).ravel()
    omega = np.array([0.3, -0.2, 0.5])
    wrong_q_dot = 0.5 * npa(frames.quat_multiply(ca.vertcat(0, *omega), q)).ravel()
    qs = ca.SX.sym("q", 4)
    jac = ca.Function("J", [qs], [ca.jacobian(ca.vec(frames.dcm_from_quat(qs)), qs)])
    C_dot_wrong = (npa(jac(q)) @ wrong_q_dot).reshape(3, 3, order="F")
    C = npa(frames.dcm_from_quat(q))
    assert not np.allclose(C_dot_wrong, C @ npa(frames.skew(omega)), atol=1e-3)


@given(angles, st.floats(-1.5, 1.5), angles)
def test_euler321_round_trip_and_scipy(yaw, pitch, roll):
    C = npa(frames.dcm_from_euler321(yaw, pitch, roll))
    # scipy intrinsic 'ZYX' (yaw, pitch, roll) gives the active C_ref_from_body
    ref = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    assert np.allclose(C, ref.T, atol=TOL)
    back = npa(frames.euler321_from_dcm(C)).ravel()
    assert np.allclose(npa(frames.dcm_from_euler321(*back)), C, atol=1e-10)
    assert back[1] == pytest.approx(pitch, abs=1e-9)


def _circular_state(radius=6778e3, inc=0.9, raan=0.4, u=1.1, mu=3.986004418e14):
    v = np.sqrt(mu / radius)
    r_pf = radius * np.array([np.cos(u), np.sin(u), 0.0])
    v_pf = v * np.array([-np.sin(u), np.cos(u), 0.0])
    C = Rotation.from_euler("ZX", [raan, inc]).as_matrix()  # perifocal -> ECI (active)
    return C @ r_pf, C @ v_pf, np.sqrt(mu / radius**3)


def test_lvlh_axes_follow_henderson():
    r, v, n = _circular_state()
    C = npa(frames.C_eci_from_lvlh(r, v))
    assert np.allclose(C.T @ C, np.eye(3), atol=TOL) and np.linalg.det(C) > 0
    assert np.allclose(C[:, 2], -r / np.linalg.norm(r), atol=TOL)  # z to the Earth centre
    h = np.cross(r, v)
    assert np.allclose(C[:, 1], -h / np.linalg.norm(h), atol=TOL)  # y = -orbit normal
    assert C[:, 0] @ v > 0.99 * np.linalg.norm(v)  # x along the velocity on a circle


def test_lvlh_rate_is_minus_n_about_y_and_matches_a_dot():
    mu = 3.986004418e14
    r, v, n = _circular_state(mu=mu)
    a = -mu * r / np.linalg.norm(r) ** 3
    jerk = -mu / np.linalg.norm(r) ** 3 * (v - 3 * r * (r @ v) / (r @ r))
    C, omega, omega_dot = (npa(x) for x in frames.lvlh_rates(r, v, a, jerk))
    assert np.allclose(omega.ravel(), [0, -n, 0], rtol=1e-12, atol=1e-18)
    assert np.allclose(omega_dot.ravel(), 0, atol=1e-18)
    # a_dot = a W, checked by a central difference of C along the Kepler arc (dt^2 error)
    dt = 1e-2
    r_p, v_p = r + v * dt + 0.5 * a * dt**2, v + a * dt
    r_m, v_m = r - v * dt + 0.5 * a * dt**2, v - a * dt
    C_dot = (npa(frames.C_eci_from_lvlh(r_p, v_p)) - npa(frames.C_eci_from_lvlh(r_m, v_m))) / (
        2 * dt)
    assert np.allclose(C_dot, C @ npa(frames.skew(omega)), atol=1e-9)
    assert not np.allclose(C_dot, C @ npa(frames.skew(-omega)), atol=1e-6)


def test_greenwich_rotation():
    theta = 0.37
    r_eci = np.array([1.0, 0.0, 0.3])
    r_ecef = npa(frames.C_ecef_from_eci(theta)) @ r_eci
    # the Earth turned east by theta: a fixed inertial point appears at longitude -theta
    assert np.arctan2(r_ecef[1], r_ecef[0]) == pytest.approx(-theta)
    assert r_ecef[2] == pytest.approx(0.3)


def test_lvlh_rates_on_an_elliptic_kepler_orbit():
    # Keplerian ellipse: omega_y = -h/r^2 and its rate 2 h rdot / r^3 (h constant), both
    # from the two-body relations, not from rvd's jtimes.
    from rvd.orbit import state_from_elements

    mu = 3.986004418e14
    x = state_from_elements(7.2e6, 0.1, 0.6, 0.2, 0.4, 1.0, mu)
    r, v = x[:3], x[3:]
    rn = np.linalg.norm(r)
    a = -mu * r / rn**3
    jerk = -mu / rn**3 * (v - 3 * r * (r @ v) / (r @ r))
    _, omega, omega_dot = (npa(q).ravel() for q in frames.lvlh_rates(r, v, a, jerk))
    h = np.linalg.norm(np.cross(r, v))
    r_dot = r @ v / rn
    assert omega == pytest.approx([0.0, -h / rn**2, 0.0], abs=1e-15)
    assert omega_dot == pytest.approx([0.0, 2 * h * r_dot / rn**3, 0.0], rel=1e-10, abs=1e-18)
    assert abs(omega_dot[1]) > 1e-8  # the ellipse really makes the rate vary
