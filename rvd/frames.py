"""Reference frames, rotation matrices and quaternions.

Every function here is a pure function of CasADi values (SX, MX or DM; numpy arrays are
accepted and come back as DM): only ``ca.*`` operations, no Python branching on symbols. The
same code therefore serves symbolic Jacobians, NLPs, generated C and plain numbers.

Conventions (see ``FRAMES`` for each frame's axes):

* a rotation matrix ``C_<to>_from_<from>`` maps *components*: ``v_to = C_to_from_from @ v_from``;
* quaternions ``q_<to>_from_<from>`` are Hamilton, scalar first, ``q = (q0, q1, q2, q3)``, with
  ``C_to_from_from = dcm_from_quat(q_to_from_from)`` and composition
  ``q_a_from_c = quat_multiply(q_a_from_b, q_b_from_c)`` matching
  ``C_a_from_c = C_a_from_b @ C_b_from_c``;
* ``rot1/rot2/rot3(angle)`` are the elementary *frame* (passive) rotations: the matrix that maps
  components in the old frame to the frame turned by ``angle`` about axis 1, 2 or 3.

Source: henderson_1992_nasa_cr185676 §1 (Eqs. (1.1)-(1.4)), §2 (2.1)-(2.6), Appendix A
(quaternion state). The LVLH construction from an inertial state and its rates is "Not in
report"; it follows ../shared/equations/henderson.md §1.5.
"""

from __future__ import annotations

import casadi as ca

#: Frame tokens used in variable names (``r_ct_lvlh``, ``C_eci_from_lvlh`` ...), with their axes.
FRAMES: dict[str, str] = {
    "eci": "Earth-centred inertial: origin Earth centre, non-rotating, z along the spin axis, "
    "x toward the Greenwich meridian at Greenwich angle 0",
    "ecef": "Earth-centred Earth-fixed: z along the spin axis, x through the Greenwich meridian; "
    "r_ecef = rot3(greenwich_angle) r_eci",
    "lvlh": "Henderson's local-vertical local-horizontal frame of the target (geodesic) orbit: "
    "z toward the Earth centre (nadir), y along the negative orbit normal, x = y cross z "
    "(forward horizontal, V-bar); rotates about -y at the orbital rate",
    "body": "chaser body axes, origin at the chaser centre of mass",
    "tgt": "target body axes, origin at the target centre of mass",
    "dock": "docking-port frame, fixed to its vehicle's body",
    "ned": "north-east-down local-level frame of the flat-Earth model",
    "wind": "wind (air-path) axes: x along the air-relative velocity",
}


def skew(v):
    r"""Skew-symmetric cross-product matrix.

    Source: henderson_1992_nasa_cr185676 §1 (matrix W, ../shared/equations/henderson.md §1.3).

    .. math::
        [v]_\times = \begin{pmatrix}0&-v_3&v_2\\ v_3&0&-v_1\\ -v_2&v_1&0\end{pmatrix},
        \qquad [v]_\times w = v\times w
    """
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def rot1(angle):
    r"""Elementary frame rotation by ``angle`` about axis 1 (passive).

    .. math:: R_1(\phi)=\begin{pmatrix}1&0&0\\0&\cos\phi&\sin\phi\\0&-\sin\phi&\cos\phi\end{pmatrix}
    """
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))


def rot2(angle):
    r"""Elementary frame rotation by ``angle`` about axis 2 (passive).

    .. math::
        R_2(\theta)=\begin{pmatrix}\cos\theta&0&-\sin\theta\\0&1&0\\
        \sin\theta&0&\cos\theta\end{pmatrix}
    """
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))


def rot3(angle):
    r"""Elementary frame rotation by ``angle`` about axis 3 (passive).

    .. math:: R_3(\psi)=\begin{pmatrix}\cos\psi&\sin\psi&0\\-\sin\psi&\cos\psi&0\\0&0&1\end{pmatrix}
    """
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def C_ecef_from_eci(greenwich_angle):
    r"""ECI -> ECEF by the Greenwich angle (Earth rotation about the common z axis).

    .. math:: C_{ecef\leftarrow eci} = R_3(\theta_G), \qquad r_{ecef} = R_3(\theta_G)\, r_{eci}

    Deviation: precession, nutation and polar motion are not modelled (a pure spin model, the
    one Henderson's gravity Appendix B needs).
    """
    return rot3(greenwich_angle)


# --------------------------------------------------------------------------------------------
# Quaternions (Hamilton, scalar first)
# --------------------------------------------------------------------------------------------


def quat_multiply(p, q):
    r"""Hamilton product :math:`p\otimes q` (scalar first).

    .. math::
        p\otimes q = \begin{pmatrix} p_0q_0 - \mathbf p\cdot\mathbf q\\
        p_0\mathbf q + q_0\mathbf p + \mathbf p\times\mathbf q\end{pmatrix}

    ``dcm_from_quat(quat_multiply(p, q)) == dcm_from_quat(p) @ dcm_from_quat(q)``.
    """
    p0, p1, p2, p3 = p[0], p[1], p[2], p[3]
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
        p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
        p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
        p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
    )


def quat_conjugate(q):
    r"""Conjugate :math:`q^* = (q_0, -\mathbf q)`; the inverse of a unit quaternion."""
    return ca.vertcat(q[0], -q[1], -q[2], -q[3])


def quat_normalize(q):
    """Unit quaternion along ``q``."""
    q = ca.vertcat(q[0], q[1], q[2], q[3])
    return q / ca.norm_2(q)


def dcm_from_quat(q):
    r"""Rotation matrix of a unit Hamilton quaternion: ``C_a_from_b = dcm_from_quat(q_a_from_b)``.

    Source: henderson_1992_nasa_cr185676 Appendix A (body -> inertial matrix :math:`a_i=R(q_i)`),
    ../shared/equations/henderson.md §0 item 4.

    .. math::
        C = \begin{pmatrix}
        1-2(q_2^2+q_3^2) & 2(q_1q_2-q_0q_3) & 2(q_1q_3+q_0q_2)\\
        2(q_1q_2+q_0q_3) & 1-2(q_1^2+q_3^2) & 2(q_2q_3-q_0q_1)\\
        2(q_1q_3-q_0q_2) & 2(q_2q_3+q_0q_1) & 1-2(q_1^2+q_2^2)\end{pmatrix}

    The quaternion is used as given (not normalised), so that ``ca.jacobian`` sees the plain
    polynomial map.
    """
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)),
        ca.horzcat(2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)),
        ca.horzcat(2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)),
    )


def quat_from_dcm(C):
    r"""Unit quaternion of a rotation matrix, Shepperd's method, scalar part :math:`q_0\ge 0`.

    Source: S. W. Shepperd, "Quaternion from rotation matrix", J. Guidance & Control 1(3),
    1978 (the extraction henderson_1992_nasa_cr185676 §6 (6.5)-(6.7) needs; its sign choice,
    ../shared/equations/henderson.md §11 "Gaps filled").

    The largest of :math:`4q_0^2 = 1+\mathrm{tr}\,C` and :math:`4q_i^2 = 1+2C_{ii}-\mathrm{tr}\,C`
    is taken by square root (it is at least 1, so the chosen component is at least 1/2 and the
    division is well conditioned everywhere); the other three come from the off-diagonal sums
    and differences. Branch selection is by ``ca.if_else``, so the function stays symbolic.
    """
    c00, c01, c02 = C[0, 0], C[0, 1], C[0, 2]
    c10, c11, c12 = C[1, 0], C[1, 1], C[1, 2]
    c20, c21, c22 = C[2, 0], C[2, 1], C[2, 2]
    trace = c00 + c11 + c22
    d0 = 1 + trace
    d1 = 1 + 2 * c00 - trace
    d2 = 1 + 2 * c11 - trace
    d3 = 1 + 2 * c22 - trace
    # Each candidate's pivot component; fmax keeps the branches that are not taken finite
    # (the taken pivot is >= 1/2, so fmax(., 1/2) never changes it).
    p0 = ca.fmax(0.5 * ca.sqrt(ca.fmax(d0, 0)), 0.5)
    p1 = ca.fmax(0.5 * ca.sqrt(ca.fmax(d1, 0)), 0.5)
    p2 = ca.fmax(0.5 * ca.sqrt(ca.fmax(d2, 0)), 0.5)
    p3 = ca.fmax(0.5 * ca.sqrt(ca.fmax(d3, 0)), 0.5)
    q_from_0 = ca.vertcat(p0, (c21 - c12), (c02 - c20), (c10 - c01)) / ca.vertcat(1, 4 * p0,
                                                                                  4 * p0, 4 * p0)
    q_from_1 = ca.vertcat((c21 - c12) / (4 * p1), p1, (c01 + c10) / (4 * p1),
                          (c02 + c20) / (4 * p1))
    q_from_2 = ca.vertcat((c02 - c20) / (4 * p2), (c01 + c10) / (4 * p2), p2,
                          (c12 + c21) / (4 * p2))
    q_from_3 = ca.vertcat((c10 - c01) / (4 * p3), (c02 + c20) / (4 * p3),
                          (c12 + c21) / (4 * p3), p3)
    use_0 = ca.logic_and(ca.logic_and(d0 >= d1, d0 >= d2), d0 >= d3)
    use_1 = ca.logic_and(d1 >= d2, d1 >= d3)
    use_2 = d2 >= d3
    q = ca.if_else(use_0, q_from_0,
                   ca.if_else(use_1, q_from_1, ca.if_else(use_2, q_from_2, q_from_3)))
    return ca.if_else(q[0] < 0, -q, q)


def quat_kinematics(q, omega):
    r"""Quaternion rate for body rate ``omega`` given in the rotated (body) frame.

    Source: henderson_1992_nasa_cr185676 Appendix A, states 7-10 (formula "Not in report";
    ../shared/equations/henderson.md §8), consistent with :math:`\dot a = a W`.

    .. math:: \dot q = \tfrac12\, q\otimes(0, \bar\omega)
    """
    return 0.5 * quat_multiply(q, ca.vertcat(0, omega[0], omega[1], omega[2]))


def quat_from_axis_angle(axis, angle):
    r"""Quaternion of a rotation by ``angle`` about the unit vector ``axis``.

    .. math:: q = (\cos\tfrac\theta2,\ \hat e\sin\tfrac\theta2)

    With Hamilton's convention ``dcm_from_quat`` of it is the *active* (Rodrigues) rotation
    :math:`\cos\theta I + (1-\cos\theta)\hat e\hat e^T + \sin\theta[\hat e]_\times`.
    """
    s = ca.sin(angle / 2)
    return ca.vertcat(ca.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


# --------------------------------------------------------------------------------------------
# 3-2-1 Euler angles (yaw psi about 3, pitch theta about 2', roll phi about 1'')
# --------------------------------------------------------------------------------------------


def dcm_from_euler321(yaw, pitch, roll):
    r"""``C_body_from_ref`` of the 3-2-1 (yaw, pitch, roll) sequence.

    .. math:: C_{body\leftarrow ref} = R_1(\phi)\,R_2(\theta)\,R_3(\psi)
    """
    return rot1(roll) @ rot2(pitch) @ rot3(yaw)


def euler321_from_dcm(C_body_from_ref):
    r"""(yaw, pitch, roll) of ``C_body_from_ref`` for the 3-2-1 sequence; pitch in [-pi/2, pi/2].

    .. math::
        \psi = \operatorname{atan2}(C_{12}, C_{11}),\quad
        \theta = -\arcsin C_{13},\quad
        \phi = \operatorname{atan2}(C_{23}, C_{33})

    (1-based indices). Singular at pitch = +-pi/2 (gimbal lock), where yaw and roll are not
    separately defined.
    """
    C = C_body_from_ref
    yaw = ca.atan2(C[0, 1], C[0, 0])
    pitch = -ca.asin(ca.fmin(ca.fmax(C[0, 2], -1), 1))
    roll = ca.atan2(C[1, 2], C[2, 2])
    return ca.vertcat(yaw, pitch, roll)


# --------------------------------------------------------------------------------------------
# LVLH frame of a reference (geodesic) orbit
# --------------------------------------------------------------------------------------------


def C_eci_from_lvlh(r_eci, v_eci):
    r"""Henderson's :math:`a_o`: LVLH -> ECI from the reference point's inertial state.

    Source: henderson_1992_nasa_cr185676 §2, matrix :math:`a_o` of (2.1); construction "Not in
    report", ../shared/equations/henderson.md §1.5.

    .. math::
        \hat z = -\frac{r}{|r|},\quad \hat y = -\frac{r\times v}{|r\times v|},\quad
        \hat x = \hat y\times\hat z,\qquad C_{eci\leftarrow lvlh} = [\hat x\ \hat y\ \hat z]
    """
    r_eci = ca.vertcat(r_eci[0], r_eci[1], r_eci[2])
    v_eci = ca.vertcat(v_eci[0], v_eci[1], v_eci[2])
    z_hat = -r_eci / ca.norm_2(r_eci)
    h_vec = ca.cross(r_eci, v_eci)
    y_hat = -h_vec / ca.norm_2(h_vec)
    x_hat = ca.cross(y_hat, z_hat)
    return ca.horzcat(x_hat, y_hat, z_hat)


def omega_lvlh(r_eci, v_eci, a_eci):
    r"""Angular velocity of LVLH relative to ECI, in LVLH components.

    Source: ../shared/equations/henderson.md §1.5 ("Not in report"); ``a_eci`` is the
    reference point's inertial acceleration (gravity only for Henderson's geodesic point).

    .. math::
        \omega_o = \Big(0,\ -\frac{h}{r^2},\ -\frac{r}{h}\,(a\cdot\hat h)\Big)^T

    The third component, a slow yaw about :math:`\hat z`, comes from the out-of-plane
    acceleration; it vanishes for central gravity, and then :math:`\omega_o=(0,-n,0)` on a
    circular orbit.
    """
    r_eci = ca.vertcat(r_eci[0], r_eci[1], r_eci[2])
    v_eci = ca.vertcat(v_eci[0], v_eci[1], v_eci[2])
    a_eci = ca.vertcat(a_eci[0], a_eci[1], a_eci[2])
    r = ca.norm_2(r_eci)
    h_vec = ca.cross(r_eci, v_eci)
    h = ca.norm_2(h_vec)
    return ca.vertcat(0, -h / r**2, -(r / h) * ca.dot(a_eci, h_vec / h))


def _lvlh_rates_function() -> ca.Function:
    r_eci = ca.SX.sym("r_eci", 3)
    v_eci = ca.SX.sym("v_eci", 3)
    a_eci = ca.SX.sym("a_eci", 3)
    j_eci = ca.SX.sym("j_eci", 3)
    omega = omega_lvlh(r_eci, v_eci, a_eci)
    state = ca.vertcat(r_eci, v_eci, a_eci)
    omega_dot = ca.jtimes(omega, state, ca.vertcat(v_eci, a_eci, j_eci))
    return ca.Function(
        "rvd_lvlh_rates",
        [r_eci, v_eci, a_eci, j_eci],
        [C_eci_from_lvlh(r_eci, v_eci), omega, omega_dot],
        ["r_eci", "v_eci", "a_eci", "j_eci"],
        ["C_eci_from_lvlh", "omega_lvlh_eci_lvlh", "omegadot_lvlh_eci_lvlh"],
    )


_LVLH_RATES = _lvlh_rates_function()


def lvlh_rates_function() -> ca.Function:
    r"""Named Function ``rvd_lvlh_rates``: :math:`a_o`, :math:`\omega_o`, :math:`\dot\omega_o`.

    Inputs ``r_eci, v_eci, a_eci, j_eci`` (reference position, velocity, acceleration and its
    rate, the jerk); outputs ``C_eci_from_lvlh, omega_lvlh_eci_lvlh, omegadot_lvlh_eci_lvlh``.

    .. math::
        \dot\omega_o = \frac{\partial\omega_o}{\partial r}v + \frac{\partial\omega_o}{\partial v}a
        + \frac{\partial\omega_o}{\partial a}\dot a

    For a geodesic point :math:`a=G(r)` and :math:`\dot a = P_x v` (plus the Earth-rotation
    term for a non-axisymmetric field); :func:`rvd.dynamics.relative_motion` supplies them.
    The rate is a Jacobian-vector product (``ca.jtimes``), never derived by hand.
    """
    return _LVLH_RATES


def lvlh_rates(r_eci, v_eci, a_eci, j_eci):
    """``(C_eci_from_lvlh, omega_lvlh_eci_lvlh, omegadot_lvlh_eci_lvlh)``; see
    :func:`lvlh_rates_function`."""
    return tuple(_LVLH_RATES(r_eci, v_eci, a_eci, j_eci))
