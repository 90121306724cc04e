r"""Docking-port control parameters: the translation (§5) and rotation (§6) control quantities.

Source: henderson_1992_nasa_cr185676 §5 (Eqs. (5.1)-(5.23)) and §6 (Eqs. (6.1)-(6.13));
transcription ../shared/equations/henderson.md §5, §6 and the corrections of §11.

Vehicle 1 is the active chaser, vehicle 2 the passive target. Henderson's matrices, by the
project's names (every one maps *components*, ``v_to = C_to_from_from @ v_from``):

====================  ==============================  =======================================
Henderson             here                            maps
====================  ==============================  =======================================
:math:`a_o`           ``C_eci_from_lvlh``             LVLH -> inertial
:math:`a_i`           ``C_eci_from_body<i>``          body i -> inertial
:math:`b_i=a_o^Ta_i`  ``C_lvlh_from_body<i>``         body i -> LVLH
:math:`c_i`           ``C_body<i>_from_port<i>``      port i -> body i (constant)
:math:`\bar d_i`      ``d<i>_body<i>``                port-i centre from CM i, body-i axes (m)
:math:`W_o`           ``skew(omega_lvlh)``            LVLH rate relative to inertial, LVLH axes
:math:`W_i`           ``skew(omega_body<i>)``         body-i rate relative to inertial, body-i
====================  ==============================  =======================================

``r_o<i>_lvlh`` is Henderson's :math:`\bar X_{oi}` (CM i relative to the geodesic origin o,
LVLH components), ``v_o<i>_lvlh`` and ``a_o<i>_lvlh`` are its first and second derivatives
*in* LVLH (:math:`\dot{\bar X}_{oi}`, :math:`\ddot{\bar X}_{oi}`, the rates of the components,
as ``v_ct_lvlh`` in :mod:`rvd.dynamics.relative_motion`). Quaternions are Hamilton, scalar
first, ``q_eci_from_body<i>`` with ``C_eci_from_body<i> = dcm_from_quat(q)``.

The position control vector ``rho`` (Henderson's :math:`\tilde x_1`, the digest's
:math:`\tilde\rho_1`) is the target-port centre relative to the chaser-port centre; guidance
drives it to zero. Frame suffix ``_port1`` = port-1 axes, ``_body1`` = body-1 axes.

Every function is a pure function of CasADi values (SX, MX or DM; lists and numpy arrays come
back as DM): only ``ca.*`` operations and ``@``, branches by ``ca.if_else``/``ca.fmax``. The
named ``casadi.Function`` builders ``*_function`` freeze them as ``rvd_docking_<output>``;
:func:`registry_entries` lists them for :mod:`rvd.registry`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from rvd import frames

_HENDERSON = "henderson_1992_nasa_cr185676"

#: Unit of every named input and output of the Functions of this module ("1": dimensionless).
UNITS: dict[str, str] = {
    # relative CM states in LVLH (Henderson X_oi and its LVLH rates)
    "r_o1_lvlh": "m", "r_o2_lvlh": "m",
    "v_o1_lvlh": "m/s", "v_o2_lvlh": "m/s",
    "a_o1_lvlh": "m/s^2", "a_o2_lvlh": "m/s^2",
    # rotation matrices
    "C_eci_from_lvlh": "1", "C_eci_from_body1": "1", "C_eci_from_body2": "1",
    "C_eci_from_body1_desired": "1",
    "C_lvlh_from_body1": "1", "C_lvlh_from_body2": "1",
    "C_body1_from_port1": "1", "C_body2_from_port2": "1",
    # port offsets
    "d1_body1": "m", "d2_body2": "m",
    # angular rates
    "omega_lvlh": "rad/s", "omega_body1": "rad/s", "omega_body2": "rad/s",
    "omegadot_lvlh": "rad/s^2", "omegadot_body1": "rad/s^2", "omegadot_body2": "rad/s^2",
    # translation control parameters
    "rho_port1": "m", "rho_body1": "m",
    "rhodot_port1": "m/s", "rhodot_body1": "m/s",
    "rhoddot_port1": "m/s^2", "rhoddot_body1": "m/s^2",
    "gain_k": "1/s", "max_speed": "m/s",
    "rhodot_c_body1": "m/s", "delta_v_c_body1": "m/s", "dv_chaser_body1": "m/s",
    # rotation control parameters
    "C_N": "1", "q_N": "1", "theta": "rad", "e_hat": "1", "eps": "1",
    "closing_rate": "rad/s", "omega_1d_body1": "rad/s", "delta_omega_1c_body1": "rad/s",
    "W_1c": "rad/s", "omega_1c_body1": "rad/s", "omega_ff_body1": "rad/s",
    "omega_rel_body1": "rad/s",
}


def _cas(value):
    """A CasADi value as it is; anything else (list, numpy array, float) as DM."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        return value
    return ca.DM(value)


def _vee(skew_matrix):
    r"""Vector of a skew-symmetric matrix, :math:`\mathrm{vee}([v]_\times) = v`."""
    return ca.vertcat(skew_matrix[2, 1], skew_matrix[0, 2], skew_matrix[1, 0])


def _skew_part(matrix):
    r""":math:`\tfrac12(M - M^T)`."""
    return 0.5 * (matrix - matrix.T)


# --------------------------------------------------------------------------------------------
# §5 Translation control parameters
# --------------------------------------------------------------------------------------------


def port_position(r_o1_lvlh, r_o2_lvlh, C_lvlh_from_body1, C_lvlh_from_body2,
                  C_body1_from_port1, d1_body1, d2_body2):
    r"""Position control vector: target-port centre relative to the chaser-port centre.

    Source: henderson_1992_nasa_cr185676 Eqs. (5.13) and (5.14), from the vector loop
    (5.8)-(5.12). Correction (../shared/equations/henderson.md §5.2, §11 item 3): the
    report's (5.11) prints the last term as :math:`\bar X_{o2}` and the inner sign as
    :math:`c_1\tilde x_1-\bar X_1`; the loop (5.10) and (5.12) need :math:`+\bar X_{o1}` and
    :math:`c_1\tilde\rho_1+\bar d_1`, which is what (5.13) below rests on.

    With ``b1 = C_lvlh_from_body1``, ``b2 = C_lvlh_from_body2``, ``c1 = C_body1_from_port1``:

    .. math::
        \rho_{body1} = b_1^T\big(b_2\,d_{2,body2} + (r_{o2,lvlh} - r_{o1,lvlh})\big)
                       - d_{1,body1} \qquad (5.14)

        \rho_{port1} = c_1^T\,\rho_{body1} \qquad (5.13)

    ``rho_body1`` is the report's "(5.14)" :math:`c_1\tilde x_1` (it lacks the
    :math:`+\bar d_1` of the :math:`\bar x_1` of (5.3)).

    Returns:
        ``(rho_port1, rho_body1)`` [m], port-1 and body-1 axes.
    """
    r1, r2 = _cas(r_o1_lvlh), _cas(r_o2_lvlh)
    b1, b2 = _cas(C_lvlh_from_body1), _cas(C_lvlh_from_body2)
    c1 = _cas(C_body1_from_port1)
    d1, d2 = _cas(d1_body1), _cas(d2_body2)
    rho_body1 = b1.T @ (b2 @ d2 + (r2 - r1)) - d1
    return c1.T @ rho_body1, rho_body1


def port_velocity(r_o1_lvlh, r_o2_lvlh, v_o1_lvlh, v_o2_lvlh, C_lvlh_from_body1,
                  C_lvlh_from_body2, C_body1_from_port1, d1_body1, d2_body2,
                  omega_lvlh, omega_body1, omega_body2):
    r"""Rate of the position control vector (component rate in the rotating port-1 frame).

    Source: henderson_1992_nasa_cr185676 Eqs. (5.19) and (5.20), the time derivative of the
    loop (5.10) (via (5.16)-(5.18)) with :math:`\dot a = aW` and constant :math:`c_i, \bar d_i`
    (../shared/equations/henderson.md §5.4; accents reconstructed there, no correction).

    With :math:`W_o=[\omega_{lvlh}]_\times`, :math:`W_1=[\omega_{body1}]_\times`,
    :math:`W_2=[\omega_{body2}]_\times`, ``b1, b2, c1`` as in :func:`port_position`:

    .. math::
        \dot\rho_{body1} = b_1^T\Big[(v_{o2,lvlh} - v_{o1,lvlh})
            + W_o(r_{o2,lvlh} - r_{o1,lvlh}) + b_2W_2\,d_{2,body2}\Big]
            - W_1\big(\rho_{body1} + d_{1,body1}\big) \qquad (5.20)

        \dot\rho_{port1} = c_1^T\,\dot\rho_{body1} \qquad (5.19)

    The last term is the chaser's rotation acting on the lever arm from CM 1 to the target
    port. ``rhodot_body1`` is :math:`c_1\dot{\tilde\rho}_1`, the rate of the port-1 components
    written in body-1 axes (``c1`` is constant, so it is also the rate of ``rho_body1``).

    Returns:
        ``(rhodot_port1, rhodot_body1)`` [m/s].
    """
    r1, r2 = _cas(r_o1_lvlh), _cas(r_o2_lvlh)
    v1, v2 = _cas(v_o1_lvlh), _cas(v_o2_lvlh)
    b1, b2 = _cas(C_lvlh_from_body1), _cas(C_lvlh_from_body2)
    c1 = _cas(C_body1_from_port1)
    d1, d2 = _cas(d1_body1), _cas(d2_body2)
    W_o = frames.skew(_cas(omega_lvlh))
    W_1 = frames.skew(_cas(omega_body1))
    W_2 = frames.skew(_cas(omega_body2))
    _, rho_body1 = port_position(r1, r2, b1, b2, c1, d1, d2)
    rhodot_body1 = (b1.T @ ((v2 - v1) + W_o @ (r2 - r1) + b2 @ W_2 @ d2)
                    - W_1 @ (rho_body1 + d1))
    return c1.T @ rhodot_body1, rhodot_body1


def port_acceleration(r_o1_lvlh, r_o2_lvlh, v_o1_lvlh, v_o2_lvlh, a_o1_lvlh, a_o2_lvlh,
                      C_lvlh_from_body1, C_lvlh_from_body2, C_body1_from_port1, d1_body1,
                      d2_body2, omega_lvlh, omegadot_lvlh, omega_body1, omegadot_body1,
                      omega_body2, omegadot_body2):
    r"""Second rate of the position control vector.

    Source: henderson_1992_nasa_cr185676 Eqs. (5.22) and (5.23), the derivative of (5.16)
    with :math:`\dot W_i=[\dot{\bar\omega}_i]_\times` (../shared/equations/henderson.md §5.5;
    dot accents reconstructed there, no correction). ``a_o<i>_lvlh`` is
    :math:`\ddot{\bar X}_{oi}` (the LVLH relative acceleration, e.g. from (2.16)/(4.5)).

    With :math:`\dot W_o=[\dot\omega_{lvlh}]_\times`, :math:`\dot W_i=[\dot\omega_{body i}]_\times`,
    :math:`\Delta r = r_{o2,lvlh}-r_{o1,lvlh}` and likewise :math:`\Delta v, \Delta a`:

    .. math::
        \ddot\rho_{body1} = b_1^Tb_2\big(W_2W_2+\dot W_2\big)d_{2,body2}
            + b_1^T\Big[\big(W_oW_o+\dot W_o\big)\Delta r + 2W_o\Delta v + \Delta a\Big]
            - \big(W_1W_1+\dot W_1\big)\big(\rho_{body1}+d_{1,body1}\big)
            - 2W_1\,\dot\rho_{body1} \qquad (5.23)

        \ddot\rho_{port1} = c_1^T\,\ddot\rho_{body1} \qquad (5.22)

    Returns:
        ``(rhoddot_port1, rhoddot_body1)`` [m/s^2].
    """
    r1, r2 = _cas(r_o1_lvlh), _cas(r_o2_lvlh)
    v1, v2 = _cas(v_o1_lvlh), _cas(v_o2_lvlh)
    acc1, acc2 = _cas(a_o1_lvlh), _cas(a_o2_lvlh)
    b1, b2 = _cas(C_lvlh_from_body1), _cas(C_lvlh_from_body2)
    c1 = _cas(C_body1_from_port1)
    d1, d2 = _cas(d1_body1), _cas(d2_body2)
    w_o, w_1, w_2 = _cas(omega_lvlh), _cas(omega_body1), _cas(omega_body2)
    W_o, W_1, W_2 = frames.skew(w_o), frames.skew(w_1), frames.skew(w_2)
    Wdot_o = frames.skew(_cas(omegadot_lvlh))
    Wdot_1 = frames.skew(_cas(omegadot_body1))
    Wdot_2 = frames.skew(_cas(omegadot_body2))
    _, rho_body1 = port_position(r1, r2, b1, b2, c1, d1, d2)
    _, rhodot_body1 = port_velocity(r1, r2, v1, v2, b1, b2, c1, d1, d2, w_o, w_1, w_2)
    rhoddot_body1 = (b1.T @ b2 @ (W_2 @ W_2 + Wdot_2) @ d2
                     + b1.T @ ((W_o @ W_o + Wdot_o) @ (r2 - r1) + 2 * W_o @ (v2 - v1)
                               + (acc2 - acc1))
                     - (W_1 @ W_1 + Wdot_1) @ (rho_body1 + d1)
                     - 2 * W_1 @ rhodot_body1)
    return c1.T @ rhoddot_body1, rhoddot_body1


def commanded_rate(rho_body1, gain_k):
    r"""Commanded rate of the control vector, sign explicit (closes the gap for ``gain_k > 0``).

    Source: henderson_1992_nasa_cr185676 Eq. (5.15), :math:`\dot{\bar\rho}_c=K_R\bar\rho_1`.
    Deviation (../shared/equations/henderson.md §5.3, "gain and sign"; §11 "Reconstructions"):
    the report's gain formula is illegible and its sign unstated. ``rho`` points from the
    chaser port to the target port, so the gap closes only for :math:`K_R<0`; this function
    takes the positive gain :math:`k=-K_R` [1/s] (e.g. :math:`1/\tau`):

    .. math::
        \dot\rho_{c,body1} = K_R\,\rho_{body1} = -k\,\rho_{body1}, \qquad k > 0

    The command points from the target port toward the chaser port (opposite ``rho``).
    """
    return -_cas(gain_k) * _cas(rho_body1)


def commanded_rate_limited(rho_body1, gain_k, max_speed):
    r"""(5.15) with a closing-speed limiter: :func:`commanded_rate` clipped to ``max_speed``.

    Source: henderson_1992_nasa_cr185676 Eq. (5.15) and its text ("the gain and limiters set
    the closing rate"); the limiter's form is "Not in report" (../shared/equations/henderson.md
    §5.3). Sign as in :func:`commanded_rate` (positive gain ``k``).

    .. math::
        \dot\rho_{c,body1} = -k\,\rho_{body1}\,
            \min\!\Big(1, \frac{v_{max}}{k\,|\rho_{body1}|}\Big)
        = -k\,\rho_{body1}\,\frac{v_{max}}{\sqrt{\max\big(k^2\rho_{body1}^T\rho_{body1},
          \ v_{max}^2\big)}}

    The second form (used in the code, identical for :math:`v_{max}>0`) divides by at least
    :math:`v_{max}` and squares the norm, so value and derivative stay finite at
    :math:`\rho=0` (no :math:`\sqrt{0}`, no :math:`0/0`). Needs ``gain_k >= 0`` [1/s] and
    ``max_speed > 0`` [m/s].
    """
    rho = _cas(rho_body1)
    k = _cas(gain_k)
    v_max = _cas(max_speed)
    speed_sq = k * k * ca.dot(rho, rho)
    scale = v_max / ca.sqrt(ca.fmax(speed_sq, v_max * v_max))
    return -k * rho * scale


def delta_v_command(rhodot_c_body1, rhodot_body1):
    r"""Delta-V command: the required change of the control-vector rate, body-1 axes.

    Source: henderson_1992_nasa_cr185676 Eq. (5.21), with :math:`\dot{\bar\rho}_1` of (5.20).

    .. math:: \Delta V_{c,body1} = \dot\rho_{c,body1} - \dot\rho_{body1}

    This is a change in the rate of ``rho`` (target port relative to chaser port), *not*
    the impulse vehicle 1 fires: see :func:`chaser_impulse` for that (opposite sign).
    """
    return _cas(rhodot_c_body1) - _cas(rhodot_body1)


def chaser_impulse(rhodot_c_body1, rhodot_body1):
    r"""The velocity impulse vehicle 1 must fire, body-1 axes, to reach the commanded rate.

    Source: henderson_1992_nasa_cr185676 Eq. (5.21); the sign is "Not in report"
    (../shared/equations/henderson.md §5.3 and §11 "Gaps filled: the direction of the
    :math:`\Delta V` impulse").

    An impulse :math:`\delta v` (body-1 axes) changes vehicle 1's inertial velocity by
    :math:`a_1\delta v`, its LVLH rate :math:`\dot{\bar X}_{o1}` by :math:`b_1\delta v`, and so,
    by (5.20), :math:`\dot\rho_{body1}` by :math:`-b_1^Tb_1\delta v=-\delta v`: the chaser
    moving toward the target makes the target-relative-to-chaser vector shrink. Hence

    .. math::
        \delta v_{chaser,body1} = -\Delta V_{c,body1} = \dot\rho_{body1} - \dot\rho_{c,body1}

    and with :math:`\dot\rho_c=-k\rho` (:func:`commanded_rate`),
    :math:`\delta v = k\,\rho_{body1} + \dot\rho_{body1}`.
    """
    return -delta_v_command(rhodot_c_body1, rhodot_body1)


# --------------------------------------------------------------------------------------------
# §6 Rotation control parameters
# --------------------------------------------------------------------------------------------


def desired_attitude(C_eci_from_body2, C_body1_from_port1, C_body2_from_port2):
    r"""Desired attitude of vehicle 1 (body 1 -> inertial) for co-aligned port frames.

    Source: henderson_1992_nasa_cr185676 Eq. (6.3), from the docking condition (6.2)
    :math:`a_1c_1\approx a_2c_2` (../shared/equations/henderson.md §6.1; the OCR lost the
    subscript d and the exponent T, reconstructed there).

    .. math:: C_{eci\leftarrow body1,d} = a_{1d} = a_2\,c_2\,c_1^T

    Mating convention (report silent): the port frames are taken to be *identical* when mated;
    port frames defined with facing outward normals need the fixed 180-degree flip folded
    into ``C_body2_from_port2`` first.
    """
    a2 = _cas(C_eci_from_body2)
    c1, c2 = _cas(C_body1_from_port1), _cas(C_body2_from_port2)
    return a2 @ c2 @ c1.T


def attitude_control_matrix(C_eci_from_body1, C_eci_from_body2, C_body1_from_port1,
                            C_body2_from_port2):
    r"""Attitude control matrix :math:`C_N` (desired body-1 -> current body-1 components).

    Source: henderson_1992_nasa_cr185676 Eq. (6.4) (../shared/equations/henderson.md §6.1;
    the OCR's "(a_i)^T" and lost exponent T reconstructed there).

    .. math:: C_N = a_1^T\,a_2\,c_2\,c_1^T = a_1^T a_{1d}

    :math:`C_N=I` when the ports are aligned. Its columns are the desired body axes in current
    body axes; as an active rotation in body-1 coordinates it turns the current axes onto the
    desired ones, and :math:`q_N=q_1^*\otimes q_{1d}`. Mating convention as in
    :func:`desired_attitude`.
    """
    a1 = _cas(C_eci_from_body1)
    return a1.T @ desired_attitude(C_eci_from_body2, C_body1_from_port1, C_body2_from_port2)


def control_quaternion(C_N):
    r"""Hamilton quaternion of :math:`C_N`, scalar first, scalar part :math:`\ge 0`.

    Source: henderson_1992_nasa_cr185676 Eq. (6.5); the extraction itself is "Not in report"
    (../shared/equations/henderson.md §6.2): Shepperd's method, :func:`rvd.frames.quat_from_dcm`.

    .. math::
        q_N = \big(\cos\tfrac\theta2,\ \hat e\sin\tfrac\theta2\big),\qquad
        \mathrm{dcm\_from\_quat}(q_N) = C_N,\quad q_{N,0}\ge 0

    The scalar-non-negative branch makes :math:`\theta\in[0,\pi]` the short way round. The
    digest's convention warning: a JPL ("passive") extraction returns the conjugate, whose
    axis drives (6.8) *away* from the target attitude.
    """
    return frames.quat_from_dcm(_cas(C_N))


def eigen_axis_angle(q_N, eps):
    r"""Eigen angle and eigen axis of the control quaternion.

    Source: henderson_1992_nasa_cr185676 Eqs. (6.6) and (6.7). Deviation
    (../shared/equations/henderson.md §6.2, reconstruction notes): :math:`\theta` by ``atan2``
    instead of :math:`2\cos^{-1}q_1` (better conditioned near 0), and the axis normalised by
    the guarded vector norm instead of :math:`1/\sin(\theta/2)` (the report's "soft"
    singularity at :math:`\theta=0`).

    .. math::
        \theta = 2\,\mathrm{atan2}\big(|q_{N,1:3}|,\ q_{N,0}\big),\qquad
        \hat e = \frac{q_{N,1:3}}{\sqrt{\max\big(q_{N,1:3}^Tq_{N,1:3},\ \varepsilon^2\big)}}

    For :math:`|q_{N,1:3}| = \sin(\theta/2)\ge\varepsilon` the axis is the unit direction cosine
    vector :math:`(\cos\alpha,\cos\beta,\cos\gamma)` of (6.7); below, it shrinks linearly to 0
    (value and derivative finite at :math:`\theta=0`). ``eps`` (dimensionless, a bound on
    :math:`\sin(\theta/2)`) is an argument: pick it inside the attitude dead band.

    Returns:
        ``(theta, e_hat)``: [rad], body-1 (= desired-body-1) axes.
    """
    q = _cas(q_N)
    q_vec = ca.vertcat(q[1], q[2], q[3])
    sin_half_sq = ca.dot(q_vec, q_vec)
    theta = 2 * ca.atan2(ca.sqrt(sin_half_sq), q[0])
    eps_ = _cas(eps)
    e_hat = q_vec / ca.sqrt(ca.fmax(sin_half_sq, eps_ * eps_))
    return theta, e_hat


def commanded_body_rate(q_N, closing_rate, eps):
    r"""Commanded body-1 rate: rotate about the eigen axis at the closing rate.

    Source: henderson_1992_nasa_cr185676 Eq. (6.8) (../shared/equations/henderson.md §6.3;
    both printed forms are identical by (6.7)). The axis is the guarded :math:`\hat e` of
    :func:`eigen_axis_angle` (deviation as described there), hence the ``eps`` argument.

    .. math::
        \omega_{1d,body1} = \Omega\,\hat e = \frac{\Omega}{\sin(\theta/2)}
            \begin{pmatrix}q_2\\q_3\\q_4\end{pmatrix}\quad(\sin\tfrac\theta2\ge\varepsilon)

    With ``closing_rate`` :math:`\Omega>0` [rad/s] and the Hamilton extraction of
    :func:`control_quaternion`, :math:`\theta` falls at exactly :math:`\Omega` for a target at
    rest. This is the feedback part of the rate command; it assumes a steady :math:`a_{1d}`.
    """
    _, e_hat = eigen_axis_angle(q_N, eps)
    return _cas(closing_rate) * e_hat


def rate_error(omega_1d_body1, omega_body1):
    r"""Rate-error command.

    Source: henderson_1992_nasa_cr185676 Eq. (6.9).

    .. math:: \Delta\omega_{1c,body1} = \omega_{1d,body1} - \omega_{body1}
    """
    return _cas(omega_1d_body1) - _cas(omega_body1)


def rate_command_matrix(C_eci_from_lvlh, omega_lvlh, C_eci_from_body1, C_eci_from_body1_desired,
                        C_eci_from_body2, omega_body2, C_body1_from_port1, C_body2_from_port2):
    r"""Rate-command matrix of vehicle 1, in the corrected form.

    Source: henderson_1992_nasa_cr185676 Eq. (6.13), the solution of (6.12) for :math:`W_1`.
    Correction (../shared/equations/henderson.md §6.4 and §11 item 2): the report prints
    :math:`(a_o)^T` in front of the braces; solving (6.12) and multiplying by :math:`c_1^T` on
    the right gives :math:`a_1W_1=\{\dots\}`, so the leading factor is :math:`a_1^T` (as in
    the report's own steady-state form).

    .. math::
        W_{1c} = a_1^T\Big\{\big(a_oW_oa_o^T\big)\big(a_1-a_{1d}\big) + a_2W_2\,c_2c_1^T\Big\}

    with :math:`a_o` = ``C_eci_from_lvlh``, :math:`W_o=[\omega_{lvlh}]_\times`, :math:`a_1`
    = ``C_eci_from_body1``, :math:`a_{1d}` = ``C_eci_from_body1_desired`` (see
    :func:`desired_attitude`), :math:`W_2=[\omega_{body2}]_\times`. Away from alignment
    :math:`W_{1c}` is not skew-symmetric (digest caveat (i)): use
    :func:`rate_command_vector`. At alignment it is vehicle 2's rate in body-1 axes.

    Away from alignment its skew part does not hold :math:`C_N` constant either (it differs
    from the holding rate :math:`a_1^Ta_2\omega_{body2}` of
    :func:`relative_angular_velocity_body1` by :math:`O(\theta(|\omega_{body2}|+|\omega_{lvlh}|))`),
    so the digest's caveat (ii), "(6.11) only holds the present misalignment", is exact only at
    alignment; the feedback (6.8) has to remove the error.
    """
    a_o = _cas(C_eci_from_lvlh)
    a1, a1d, a2 = _cas(C_eci_from_body1), _cas(C_eci_from_body1_desired), _cas(C_eci_from_body2)
    c1, c2 = _cas(C_body1_from_port1), _cas(C_body2_from_port2)
    W_o = frames.skew(_cas(omega_lvlh))
    W_2 = frames.skew(_cas(omega_body2))
    return a1.T @ ((a_o @ W_o @ a_o.T) @ (a1 - a1d) + a2 @ W_2 @ c2 @ c1.T)


def rate_command_vector(W_1c):
    r"""Commanded body-1 rate vector from the rate-command matrix: vee of its skew part.

    Source: henderson_1992_nasa_cr185676 Eq. (6.13); the skew projection is "Not in report"
    (../shared/equations/henderson.md §6.4, caveat (i): :math:`W_{1c}` is not skew off
    alignment).

    .. math:: \omega_{1c,body1} = \mathrm{vee}\big(\tfrac12(W_{1c}-W_{1c}^T)\big)
    """
    return _vee(_skew_part(_cas(W_1c)))


def feedforward_body_rate(C_eci_from_body1, C_eci_from_body2, omega_body2, C_body1_from_port1,
                          C_body2_from_port2):
    r"""Steady-state (feed-forward) part of the rate command, body-1 axes.

    Source: henderson_1992_nasa_cr185676 (6.13), steady state :math:`a_1\to a_{1d}`
    (../shared/equations/henderson.md §6.4 "(u)"; skew projection "Not in report", caveat
    (i)).

    .. math::
        \omega_{ff,body1} = \mathrm{vee}\Big(\tfrac12\big(M - M^T\big)\Big),\qquad
        M = a_1^T a_2 W_2 c_2 c_1^T \ \big(= c_1c_2^TW_2c_2c_1^T\ \text{at alignment}\big)

    At alignment this is exactly :math:`c_1c_2^T\omega_{body2}`, vehicle 2's rate in body-1
    axes. Away from alignment it equals
    :math:`\tfrac12\big(\mathrm{tr}(C_N)I - C_N\big)a_1^Ta_2\omega_{body2}`, which is *not* the
    rate that holds :math:`C_N` constant; that one is :math:`a_1^Ta_2\omega_{body2}` (see
    :func:`relative_angular_velocity_body1`).
    """
    a1, a2 = _cas(C_eci_from_body1), _cas(C_eci_from_body2)
    c1, c2 = _cas(C_body1_from_port1), _cas(C_body2_from_port2)
    W_2 = frames.skew(_cas(omega_body2))
    return _vee(_skew_part(a1.T @ a2 @ W_2 @ c2 @ c1.T))


def relative_angular_velocity_body1(C_eci_from_body1, C_eci_from_body2, omega_body1,
                                    omega_body2):
    r"""Angular velocity of body 1 relative to body 2, body-1 axes (for contact conditions).

    Source: henderson_1992_nasa_cr185676 §6 frames (:math:`a_i`, :math:`\bar\omega_i`);
    the relation itself is "Not in report" (standard rigid-body kinematics).

    .. math:: \omega_{rel,body1} = \omega_{body1} - a_1^T a_2\,\omega_{body2}

    :math:`\dot C_N = -[\omega_{rel,body1}]_\times C_N`, so :math:`C_N` (and every relative
    port attitude) is constant exactly when this vector is zero.
    """
    a1, a2 = _cas(C_eci_from_body1), _cas(C_eci_from_body2)
    return _cas(omega_body1) - a1.T @ a2 @ _cas(omega_body2)


# --------------------------------------------------------------------------------------------
# Named Functions
# --------------------------------------------------------------------------------------------


def _translation_command(rho_body1, rhodot_body1, gain_k, max_speed):
    rhodot_c = commanded_rate_limited(rho_body1, gain_k, max_speed)
    return (rhodot_c, delta_v_command(rhodot_c, rhodot_body1),
            chaser_impulse(rhodot_c, rhodot_body1))


def _attitude_control(C_eci_from_body1, C_eci_from_body2, C_body1_from_port1,
                      C_body2_from_port2, eps):
    C_N = attitude_control_matrix(C_eci_from_body1, C_eci_from_body2, C_body1_from_port1,
                                  C_body2_from_port2)
    q_N = control_quaternion(C_N)
    theta, e_hat = eigen_axis_angle(q_N, eps)
    return C_N, q_N, theta, e_hat


def _body_rate_command(q_N, closing_rate, eps, omega_body1):
    omega_1d = commanded_body_rate(q_N, closing_rate, eps)
    return omega_1d, rate_error(omega_1d, omega_body1)


def _rate_command(*args):
    W_1c = rate_command_matrix(*args)
    return W_1c, rate_command_vector(W_1c)


_POSITION_IN = ("r_o1_lvlh", "r_o2_lvlh", "C_lvlh_from_body1", "C_lvlh_from_body2",
                "C_body1_from_port1", "d1_body1", "d2_body2")
_VELOCITY_IN = ("r_o1_lvlh", "r_o2_lvlh", "v_o1_lvlh", "v_o2_lvlh", "C_lvlh_from_body1",
                "C_lvlh_from_body2", "C_body1_from_port1", "d1_body1", "d2_body2",
                "omega_lvlh", "omega_body1", "omega_body2")
_ACCELERATION_IN = ("r_o1_lvlh", "r_o2_lvlh", "v_o1_lvlh", "v_o2_lvlh", "a_o1_lvlh",
                    "a_o2_lvlh", "C_lvlh_from_body1", "C_lvlh_from_body2",
                    "C_body1_from_port1", "d1_body1", "d2_body2", "omega_lvlh",
                    "omegadot_lvlh", "omega_body1", "omegadot_body1", "omega_body2",
                    "omegadot_body2")


@dataclass(frozen=True)
class _Spec:
    """One named Function: its equation function, input/output names, listing text."""

    name: str
    fun: Callable
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    description: str
    source: str


#: Every named Function of this module (``rvd_docking_<output>``).
_SPECS: tuple[_Spec, ...] = (
    _Spec("rvd_docking_port_position", port_position, _POSITION_IN,
          ("rho_port1", "rho_body1"),
          "target-port centre relative to the chaser-port centre, port-1 and body-1 axes",
          f"{_HENDERSON} Eqs. (5.13)-(5.14); deviation: (5.11) read as +X_o1 and "
          "c1 rho + d1 (henderson.md §11 item 3)"),
    _Spec("rvd_docking_port_velocity", port_velocity, _VELOCITY_IN,
          ("rhodot_port1", "rhodot_body1"),
          "rate of the port-1 control vector, port-1 and body-1 axes",
          f"{_HENDERSON} Eqs. (5.19)-(5.20)"),
    _Spec("rvd_docking_port_acceleration", port_acceleration, _ACCELERATION_IN,
          ("rhoddot_port1", "rhoddot_body1"),
          "second rate of the port-1 control vector, port-1 and body-1 axes",
          f"{_HENDERSON} Eqs. (5.22)-(5.23)"),
    _Spec("rvd_docking_commanded_rate", commanded_rate, ("rho_body1", "gain_k"),
          ("rhodot_c_body1",),
          "commanded control-vector rate -gain_k rho_body1 (K_R = -gain_k < 0 closes the gap)",
          f"{_HENDERSON} Eq. (5.15); sign made explicit (henderson.md §5.3)"),
    _Spec("rvd_docking_translation_command", _translation_command,
          ("rho_body1", "rhodot_body1", "gain_k", "max_speed"),
          ("rhodot_c_body1", "delta_v_c_body1", "dv_chaser_body1"),
          "speed-limited commanded rate, delta-V command and the impulse vehicle 1 fires, "
          "body-1 axes",
          f"{_HENDERSON} Eqs. (5.15), (5.21); limiter and impulse sign: Not in report "
          "(henderson.md §5.3)"),
    _Spec("rvd_docking_desired_attitude", desired_attitude,
          ("C_eci_from_body2", "C_body1_from_port1", "C_body2_from_port2"),
          ("C_eci_from_body1_desired",),
          "desired attitude of vehicle 1 for co-aligned port frames (body 1 -> ECI)",
          f"{_HENDERSON} Eq. (6.3)"),
    _Spec("rvd_docking_attitude_control", _attitude_control,
          ("C_eci_from_body1", "C_eci_from_body2", "C_body1_from_port1", "C_body2_from_port2",
           "eps"),
          ("C_N", "q_N", "theta", "e_hat"),
          "attitude control matrix, its quaternion (Hamilton, q0 >= 0), eigen angle and axis",
          f"{_HENDERSON} Eqs. (6.4)-(6.7); extraction: Shepperd (Not in report), theta by "
          "atan2, axis guarded by eps"),
    _Spec("rvd_docking_eigen_axis_angle", eigen_axis_angle, ("q_N", "eps"),
          ("theta", "e_hat"),
          "eigen angle and guarded eigen axis of the control quaternion",
          f"{_HENDERSON} Eqs. (6.6)-(6.7); theta by atan2, axis guarded by eps"),
    _Spec("rvd_docking_commanded_body_rate", _body_rate_command,
          ("q_N", "closing_rate", "eps", "omega_body1"),
          ("omega_1d_body1", "delta_omega_1c_body1"),
          "commanded body-1 rate about the eigen axis and the rate error, body-1 axes",
          f"{_HENDERSON} Eqs. (6.8)-(6.9)"),
    _Spec("rvd_docking_rate_command", _rate_command,
          ("C_eci_from_lvlh", "omega_lvlh", "C_eci_from_body1", "C_eci_from_body1_desired",
           "C_eci_from_body2", "omega_body2", "C_body1_from_port1", "C_body2_from_port2"),
          ("W_1c", "omega_1c_body1"),
          "rate-command matrix of vehicle 1 and the vee of its skew part, body-1 axes",
          f"{_HENDERSON} Eq. (6.13); correction: leading a_1^T, not the printed a_o^T "
          "(henderson.md §11 item 2)"),
    _Spec("rvd_docking_feedforward_body_rate", feedforward_body_rate,
          ("C_eci_from_body1", "C_eci_from_body2", "omega_body2", "C_body1_from_port1",
           "C_body2_from_port2"),
          ("omega_ff_body1",),
          "steady-state feed-forward body-1 rate (vehicle 2's rate in body-1 axes at "
          "alignment)",
          f"{_HENDERSON} Eq. (6.13) steady state (henderson.md §6.4)"),
    _Spec("rvd_docking_relative_angular_velocity", relative_angular_velocity_body1,
          ("C_eci_from_body1", "C_eci_from_body2", "omega_body1", "omega_body2"),
          ("omega_rel_body1",),
          "angular velocity of body 1 relative to body 2, body-1 axes",
          f"Not in report (rigid-body kinematics in the frames of {_HENDERSON} §6)"),
)

_SPEC_BY_NAME = {spec.name: spec for spec in _SPECS}

#: Scalar inputs (every other input is a 3-vector, a 3x3 matrix `C_*` or a quaternion `q_*`).
_SCALARS = frozenset({"gain_k", "max_speed", "eps", "closing_rate"})


def _symbol(sym, name):
    if name.startswith("C_"):
        return sym.sym(name, 3, 3)
    if name.startswith("q_"):
        return sym.sym(name, 4)
    if name in _SCALARS:
        return sym.sym(name)
    return sym.sym(name, 3)


def function(name: str, sym=ca.SX) -> ca.Function:
    """The named Function ``name`` (one of :data:`FUNCTION_NAMES`), built in ``sym``
    (``ca.SX`` or ``ca.MX``). Raises ``KeyError`` for an unknown name."""
    spec = _SPEC_BY_NAME[name]
    args = [_symbol(sym, n) for n in spec.inputs]
    outs = spec.fun(*args)
    outs = list(outs) if isinstance(outs, tuple) else [outs]
    return ca.Function(spec.name, args, outs, list(spec.inputs), list(spec.outputs))


#: Names of the Functions of this module.
FUNCTION_NAMES: tuple[str, ...] = tuple(spec.name for spec in _SPECS)


def port_position_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_port_position``: Henderson (5.13)/(5.14), :func:`port_position`."""
    return function("rvd_docking_port_position", sym)


def port_velocity_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_port_velocity``: Henderson (5.19)/(5.20), :func:`port_velocity`."""
    return function("rvd_docking_port_velocity", sym)


def port_acceleration_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_port_acceleration``: Henderson (5.22)/(5.23), :func:`port_acceleration`."""
    return function("rvd_docking_port_acceleration", sym)


def commanded_rate_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_commanded_rate``: Henderson (5.15) with K_R = -gain_k."""
    return function("rvd_docking_commanded_rate", sym)


def translation_command_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_translation_command``: (rho_body1, rhodot_body1, gain_k, max_speed) ->
    (rhodot_c_body1 (5.15, limited), delta_v_c_body1 (5.21), dv_chaser_body1 = -delta_v_c)."""
    return function("rvd_docking_translation_command", sym)


def desired_attitude_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_desired_attitude``: Henderson (6.3), :func:`desired_attitude`."""
    return function("rvd_docking_desired_attitude", sym)


def attitude_control_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_attitude_control``: Henderson (6.4)-(6.7) -> (C_N, q_N, theta, e_hat)."""
    return function("rvd_docking_attitude_control", sym)


def eigen_axis_angle_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_eigen_axis_angle``: Henderson (6.6)-(6.7), :func:`eigen_axis_angle`."""
    return function("rvd_docking_eigen_axis_angle", sym)


def commanded_body_rate_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_commanded_body_rate``: Henderson (6.8)-(6.9) -> (omega_1d_body1,
    delta_omega_1c_body1)."""
    return function("rvd_docking_commanded_body_rate", sym)


def rate_command_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_rate_command``: Henderson (6.13) corrected (leading a_1^T) -> (W_1c,
    omega_1c_body1 = vee of its skew part)."""
    return function("rvd_docking_rate_command", sym)


def feedforward_body_rate_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_feedforward_body_rate``: steady-state part of (6.13)."""
    return function("rvd_docking_feedforward_body_rate", sym)


def relative_angular_velocity_function(sym=ca.SX) -> ca.Function:
    """``rvd_docking_relative_angular_velocity``: omega_1 - a_1^T a_2 omega_2 (Not in
    report)."""
    return function("rvd_docking_relative_angular_velocity", sym)


def registry_entries() -> list[tuple[str, Callable[[], ca.Function], str, str, None,
                                     dict[str, str]]]:
    """``(name, build, description, source, None, units)`` for every Function of this module.

    ``build()`` returns the SX Function (nothing is built by this call); ``units`` maps each
    input and output name to its unit (from :data:`UNITS`). The fifth field (the model
    description) is ``None``: these are algebraic Functions, not ``f(x, u, p)`` dynamics.
    """
    return [(spec.name, functools.partial(function, spec.name), spec.description,
             spec.source, None, {io: UNITS[io] for io in spec.inputs + spec.outputs})
            for spec in _SPECS]
