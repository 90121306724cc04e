r"""Flat-Earth strapdown INS and rigid-aircraft equations (Lovren & Pieper 1997), CasADi.

Source: lovren_pieper_1997_sins_flat_earth, equations as rebuilt in
``../shared/equations/sins_flat_earth.md`` (the digest; its reconstruction notes R1-R22).

Frames (:data:`rvd.frames.FRAMES`): ``ned`` (x north, y east, z down; inertial in the
flat-Earth model), ``body`` (x forward, y right wing, z down, origin at the CG), ``wind``
(x along the air-relative velocity, z in the plane of symmetry, down). No wind: the
air-relative velocity is the NED velocity.

State of the aircraft model ``aircraft_flat_earth`` (the paper's (12)-(13) with the attitude as
3-2-1 Euler angles instead of :math:`C_i^w`, as the digest advises in §2.6, and the position
kept):

=======================  ====  ======  ==================================================
block                    size  unit    meaning
=======================  ====  ======  ==================================================
``airspeed``             1     m/s     V
``sideslip``             1     rad     beta
``angle_of_attack``      1     rad     alpha
``omega_body_ned_body``  3     rad/s   p, q, r (body rates relative to NED, body axes)
``euler_body_from_ned``  3     rad     roll, pitch, yaw (3-2-1) of body relative to NED
``r_cg_ned``             3     m       CG position in NED
=======================  ====  ======  ==================================================

Controls (14): ``aileron``, ``elevator``, ``rudder`` [rad], ``throttle`` [1]. Parameters:
:data:`rvd.sins.aircraft.PARAMETER_BLOCKS`.

The navigation part (the strapdown mechanization: (16a)-(16c), the attitude and the position
driven by a specific force and a body rate) is a model of its own, ``sins_flat_earth_nav``,
whose inputs are what the IMU measures; the aircraft model calls it with the true specific
force and body rate. Its Jacobians with respect to those inputs are how the gyro and
accelerometer errors (28), (67) enter the linear model (digest R13).
"""

from __future__ import annotations

import casadi as ca

from rvd.frames import dcm_from_euler321, rot2, rot3, skew
from rvd.modeling import Block, ModelDescription, vector_block
from rvd.sins.aircraft import PARAMETER_BLOCKS, PARAMETER_NAMES

__all__ = ["CONTROL_NAMES", "CONTROL_UNITS", "STATE_NAMES", "STATE_UNITS", "C_wind_from_body",
           "aircraft_model", "aircraft_xdot", "navigation_model", "navigation_xdot"]

SOURCE = "lovren_pieper_1997_sins_flat_earth"

STATE_BLOCKS: tuple[Block, ...] = (
    Block("airspeed", 1, "m/s", 50.0, "airspeed V"),
    Block("sideslip", 1, "rad", 0.1, "sideslip angle beta"),
    Block("angle_of_attack", 1, "rad", 0.1, "angle of attack alpha"),
    Block("omega_body_ned_body", 3, "rad/s", 0.5, "body rates p, q, r", ("p", "q", "r")),
    Block("euler_body_from_ned", 3, "rad", 1.0, "3-2-1 Euler angles roll, pitch, yaw",
          ("roll", "pitch", "yaw")),
    Block("r_cg_ned", 3, "m", 1000.0, "CG position, NED", ("north", "east", "down")),
)
CONTROL_BLOCKS: tuple[Block, ...] = (
    Block("aileron", 1, "rad", 0.1, "aileron deflection delta_a"),
    Block("elevator", 1, "rad", 0.1, "elevator deflection delta_e"),
    Block("rudder", 1, "rad", 0.1, "rudder deflection delta_r"),
    Block("throttle", 1, "1", 0.5, "throttle delta_th (thrust = max_thrust * throttle)"),
)
NAV_STATE_BLOCKS: tuple[Block, ...] = (STATE_BLOCKS[0], STATE_BLOCKS[1], STATE_BLOCKS[2],
                                       STATE_BLOCKS[4], STATE_BLOCKS[5])
NAV_INPUT_BLOCKS: tuple[Block, ...] = (
    vector_block("f_body", "m/s^2", 10.0, "specific force (what accelerometers measure)"),
    vector_block("omega_body_ned_body", "rad/s", 0.5, "body rate (what gyros measure)"),
)
NAV_PARAMETER_BLOCKS: tuple[Block, ...] = (Block("g", 1, "m/s^2", 10.0, "gravity"),)

STATE_NAMES = tuple(lbl for b in STATE_BLOCKS for lbl in b.labels)
STATE_UNITS = tuple(b.unit for b in STATE_BLOCKS for _ in range(b.size))
CONTROL_NAMES = tuple(b.name for b in CONTROL_BLOCKS)
CONTROL_UNITS = tuple(b.unit for b in CONTROL_BLOCKS)
NX, NU, NP = 12, 4, len(PARAMETER_BLOCKS)


def params(p) -> dict:
    """Parameter name -> its entry of ``p`` (symbolic or numeric)."""
    return {n: p[i] for i, n in enumerate(PARAMETER_NAMES)}


# --------------------------------------------------------------------------------------------
# Frames
# --------------------------------------------------------------------------------------------


def C_wind_from_body(alpha, beta):
    r"""Body -> wind: rotate by :math:`-\alpha` about :math:`y_b`, then by :math:`\beta` about
    the new z (digest §1.1, R1; Stevens & Lewis).

    Source: lovren_pieper_1997_sins_flat_earth, :math:`C_b^w` of (21); exact form (the paper's
    small-angle version is (48)).

    .. math::
        C_b^w = R_3(\beta)R_2(-\alpha) = \begin{pmatrix}
        c_\alpha c_\beta & s_\beta & s_\alpha c_\beta\\
        -c_\alpha s_\beta & c_\beta & -s_\alpha s_\beta\\ -s_\alpha & 0 & c_\alpha\end{pmatrix}
    """
    return rot3(beta) @ rot2(-alpha)


def C_body_from_ned(euler):
    r""":math:`C_i^b = R_1(\phi_E)R_2(\theta_E)R_3(\psi_E)` from ``euler`` = (roll, pitch, yaw)."""
    return dcm_from_euler321(euler[2], euler[1], euler[0])


def euler_rate_matrix(euler):
    r""":math:`H(\phi_E,\theta_E)` with :math:`\omega_{ib}^b = H\,\dot{(\phi_E,\theta_E,\psi_E)}`
    (digest (1.2b)); also :math:`\phi^b = H\,\Delta(\phi_E,\theta_E,\psi_E)` to first order."""
    cph, sph = ca.cos(euler[0]), ca.sin(euler[0])
    cth, sth = ca.cos(euler[1]), ca.sin(euler[1])
    return ca.vertcat(ca.horzcat(1, 0, -sth), ca.horzcat(0, cph, sph * cth),
                      ca.horzcat(0, -sph, cph * cth))


def euler_rates(euler, omega):
    r"""3-2-1 Euler-angle rates :math:`H^{-1}\omega_{ib}^b`:
    :math:`\dot\phi_E = p + (q s_\phi + r c_\phi)\tan\theta_E`,
    :math:`\dot\theta_E = q c_\phi - r s_\phi`,
    :math:`\dot\psi_E = (q s_\phi + r c_\phi)/\cos\theta_E`."""
    cph, sph = ca.cos(euler[0]), ca.sin(euler[0])
    cth = ca.cos(euler[1])
    qr = omega[1] * sph + omega[2] * cph
    return ca.vertcat(omega[0] + qr * ca.tan(euler[1]), omega[1] * cph - omega[2] * sph,
                      qr / cth)


def gravity_wind(alpha, beta, euler, g):
    r"""Gravity in wind axes (35), (58): :math:`g^w = C_b^w C_i^b [0, 0, g]^T`.

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (35), (58) (digest §2.5, R10)."""
    return C_wind_from_body(alpha, beta) @ C_body_from_ned(euler) @ ca.vertcat(0, 0, g)


def v_body(V, alpha, beta):
    r""":math:`v^b = C_w^b[V,0,0]^T = V[c_\alpha c_\beta,\ s_\beta,\ s_\alpha c_\beta]^T`."""
    return V * ca.vertcat(ca.cos(alpha) * ca.cos(beta), ca.sin(beta),
                          ca.sin(alpha) * ca.cos(beta))


# --------------------------------------------------------------------------------------------
# Aerodynamics (5), (6), (11) with the coefficient build-up of the digest §2.8
# --------------------------------------------------------------------------------------------


def aero_coefficients(V, alpha, beta, omega, alpha_dot, beta_dot, u, P: dict):
    r"""``(C_D, C_Y, C_L)`` (wind axes) and ``(C_l, C_M, C_N)`` (body axes): the linear
    build-up of the digest §2.8 (Nelson's stability derivatives),
    :math:`\hat p = b\omega_x/2V`, :math:`\hat q = \bar c\omega_y/2V`,
    :math:`\hat r = b\omega_z/2V`, :math:`\hat{\dot\alpha} = \bar c\dot\alpha/2V`,
    :math:`\hat{\dot\beta} = b\dot\beta/2V`, :math:`\nu = V/V_{ref} - 1`:

    .. math::
        C_D = C_{D_0} + C_{D_\alpha}\alpha + C_{D_V}\nu + C_{D_q}\hat q
              + C_{D_{\dot\alpha}}\hat{\dot\alpha} + C_{D_{\delta_e}}\delta_e

    and likewise :math:`C_L, C_M` (longitudinal: α, ν, q̂, α̇̂, δe) and
    :math:`C_Y, C_l, C_N` (lateral: β, β̇̂, p̂, r̂, δa, δr).

    Source: lovren_pieper_1997_sins_flat_earth (68)-(69), (80) give only the dependencies;
    the linear model is the digest's §2.8 (Nelson 1998 ch. 3-5)."""
    b, c = P["span"], P["chord"]
    ph, qh, rh = b * omega[0] / (2 * V), c * omega[1] / (2 * V), b * omega[2] / (2 * V)
    adh, bdh = c * alpha_dot / (2 * V), b * beta_dot / (2 * V)
    nu = V / P["speed_ref"] - 1
    da, de, dr = u[0], u[1], u[2]

    def lon(k):
        return (P[f"{k}0"] + P[f"{k}_alpha"] * alpha + P[f"{k}_V"] * nu + P[f"{k}_q"] * qh
                + P[f"{k}_adot"] * adh + P[f"{k}_de"] * de)

    def lat(k):
        return (P[f"{k}_beta"] * beta + P[f"{k}_bdot"] * bdh + P[f"{k}_p"] * ph
                + P[f"{k}_r"] * rh + P[f"{k}_da"] * da + P[f"{k}_dr"] * dr)

    return ca.vertcat(lon("CD"), lat("CY"), lon("CL")), ca.vertcat(lat("Cl"), lon("CM"),
                                                                   lat("CN"))


def forces_moments(V, alpha, beta, omega, alpha_dot, beta_dot, u, P: dict):
    r"""``(F_aero_wind, F_thrust_body, M_aero_body)`` [N, N, N m]:

    .. math::
        F_A^w = \bar qS\,[-C_D,\ C_Y,\ -C_L]^T \ (5), (6),\qquad
        F_T^b = [T_{max}\delta_{th}, 0, 0]^T,\qquad
        M_A^b = \bar qS\,[b\,C_l,\ \bar c\,C_M,\ b\,C_N]^T \ (11)

    with :math:`\bar q = \rho V^2/2` (R9: :math:`\bar c`, not b, in the pitching moment).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (5), (6), (11) (digest §2.2-2.3, R6)."""
    CF, CMom = aero_coefficients(V, alpha, beta, omega, alpha_dot, beta_dot, u, P)
    qS = 0.5 * P["rho"] * V**2 * P["wing_area"]
    F_aero_wind = qS * ca.vertcat(-CF[0], CF[1], -CF[2])
    F_thrust_body = ca.vertcat(P["max_thrust"] * u[3], 0, 0)
    M_aero_body = qS * ca.vertcat(P["span"] * CMom[0], P["chord"] * CMom[1],
                                  P["span"] * CMom[2])
    return F_aero_wind, F_thrust_body, M_aero_body


def specific_force_body(alpha, beta, F_aero_wind, F_thrust_body, mass):
    r""":math:`f^b = (C_w^b F_A^w + F_T^b)/m` (4), (8) (what the accelerometers measure)."""
    return (C_wind_from_body(alpha, beta).T @ F_aero_wind + F_thrust_body) / mass


def flow_angle_rates(x, u, p):
    r"""``(alpha_dot, beta_dot)`` of the aircraft, solved exactly from the implicit (16b),
    (16c) (digest (16d)): with :math:`f^{(0)w}` the specific force at
    :math:`\dot\alpha=\dot\beta=0` and :math:`\omega_{ib}^w = C_b^w\omega_{ib}^b`,

    .. math::
        \dot\alpha=\frac{\omega^w_{ib,y}+(f^{(0)}_{zw}+g_{zw})/V}
                        {\cos\beta+\rho S\bar c\,C_{L_{\dot\alpha}}/(4m)},\qquad
        \dot\beta=\frac{(f^{(0)}_{yw}+g_{yw})/V-\omega^w_{ib,z}}
                       {1-\rho S b\,C_{Y_{\dot\beta}}/(4m)}

    (the build-up is linear in the rates, :math:`C_L` has no β̇ and :math:`C_Y` no α̇ term).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (16), (17) rows 2-3 (digest §2.4)."""
    P = params(p)
    V, beta, alpha = x[0], x[1], x[2]
    omega, euler = x[3:6], x[6:9]
    Cbw = C_wind_from_body(alpha, beta)
    Fw, Ft, _ = forces_moments(V, alpha, beta, omega, 0, 0, u, P)
    f0w = Cbw @ specific_force_body(alpha, beta, Fw, Ft, P["mass"])
    gw = gravity_wind(alpha, beta, euler, P["g"])
    ww = Cbw @ omega
    m, rho, S = P["mass"], P["rho"], P["wing_area"]
    alpha_dot = (ww[1] + (f0w[2] + gw[2]) / V) / (
        ca.cos(beta) + rho * S * P["chord"] * P["CL_adot"] / (4 * m))
    beta_dot = ((f0w[1] + gw[1]) / V - ww[2]) / (1 - rho * S * P["span"] * P["CY_bdot"] / (4 * m))
    return alpha_dot, beta_dot


def omegadot_xz(omega, M_body, Jx, Jy, Jz, Jxz):
    r"""Rotational dynamics with xz-plane symmetry (78), :math:`\Gamma = J_xJ_z - J_{xz}^2`:

    .. math::
        \Gamma\dot p &= J_{xz}(J_x-J_y+J_z)pq - [J_z(J_z-J_y)+J_{xz}^2]qr + J_z\mathcal L
                       + J_{xz}N\\
        J_y\dot q &= (J_z-J_x)pr - J_{xz}(p^2-r^2) + M\\
        \Gamma\dot r &= [(J_x-J_y)J_x+J_{xz}^2]pq - J_{xz}(J_x-J_y+J_z)qr + J_{xz}\mathcal L
                       + J_xN

    i.e. :math:`J\dot\omega = -\Omega J\omega + M^b` (77) with the J of (2).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (2), (77), (78) (digest §2.7, R12)."""
    p_, q_, r_ = omega[0], omega[1], omega[2]
    L, M, N = M_body[0], M_body[1], M_body[2]
    gam = Jx * Jz - Jxz**2
    pdot = (Jxz * (Jx - Jy + Jz) * p_ * q_ - (Jz * (Jz - Jy) + Jxz**2) * q_ * r_ + Jz * L
            + Jxz * N) / gam
    qdot = ((Jz - Jx) * p_ * r_ - Jxz * (p_**2 - r_**2) + M) / Jy
    rdot = (((Jx - Jy) * Jx + Jxz**2) * p_ * q_ - Jxz * (Jx - Jy + Jz) * q_ * r_ + Jxz * L
            + Jx * N) / gam
    return ca.vertcat(pdot, qdot, rdot)


# --------------------------------------------------------------------------------------------
# The strapdown mechanization and the aircraft model
# --------------------------------------------------------------------------------------------


def navigation_xdot(x_nav, f_body, omega, g):
    r"""The flat-Earth strapdown mechanization: ``x_nav`` = (V, beta, alpha, euler (3),
    r_cg_ned (3)) driven by the specific force ``f_body`` and the body rate ``omega`` (what
    the IMU measures). With :math:`f^w = C_b^w f^b`, :math:`g^w` of (58):

    .. math::
        \dot V = f_{xw}+g_{xw},\quad
        \dot\beta = \frac{f_{yw}+g_{yw}}{V}+\omega_{xb}\sin\alpha-\omega_{zb}\cos\alpha,\quad
        \dot\alpha = \omega_{yb}-\tan\beta(\omega_{xb}\cos\alpha+\omega_{zb}\sin\alpha)
                     +\frac{f_{zw}+g_{zw}}{V\cos\beta}

    (16a)-(16c), the Euler rates :math:`H^{-1}\omega` and :math:`\dot r^i = C_b^i v^b` (1).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (1), (7), (16), (17), (35) (digest
    §2.4-2.6)."""
    V, beta, alpha = x_nav[0], x_nav[1], x_nav[2]
    euler = x_nav[3:6]
    Cbw = C_wind_from_body(alpha, beta)
    fw = Cbw @ f_body
    gw = gravity_wind(alpha, beta, euler, g)
    Vdot = fw[0] + gw[0]
    beta_dot = (fw[1] + gw[1]) / V + omega[0] * ca.sin(alpha) - omega[2] * ca.cos(alpha)
    alpha_dot = (omega[1] - ca.tan(beta) * (omega[0] * ca.cos(alpha) + omega[2] * ca.sin(alpha))
                 + (fw[2] + gw[2]) / (V * ca.cos(beta)))
    rdot = C_body_from_ned(euler).T @ v_body(V, alpha, beta)
    return ca.vertcat(Vdot, beta_dot, alpha_dot, euler_rates(euler, omega), rdot)


def aircraft_terms(x, u, p) -> dict:
    """Every intermediate quantity of one evaluation of the aircraft model (digest §2.9):
    flow-angle rates, forces, moments, specific force (body and wind), gravity (wind)."""
    P = params(p)
    V, beta, alpha = x[0], x[1], x[2]
    omega, euler = x[3:6], x[6:9]
    alpha_dot, beta_dot = flow_angle_rates(x, u, p)
    Fw, Ft, Mb = forces_moments(V, alpha, beta, omega, alpha_dot, beta_dot, u, P)
    f_body = specific_force_body(alpha, beta, Fw, Ft, P["mass"])
    return {"alpha_dot": alpha_dot, "beta_dot": beta_dot, "F_aero_wind": Fw,
            "F_thrust_body": Ft, "M_aero_body": Mb, "f_body": f_body,
            "f_wind": C_wind_from_body(alpha, beta) @ f_body,
            "g_wind": gravity_wind(alpha, beta, euler, P["g"])}


def aircraft_xdot(x, u, p):
    r"""The rigid aircraft over a flat Earth: ``xdot`` of the state of this module.

    Order of evaluation (digest §2.9): :math:`\dot\alpha, \dot\beta` from (16d); forces and
    moments with them (5), (6), (11); :math:`f^b` (8); the mechanization
    :func:`navigation_xdot` ((16a)-(16c), Euler rates, position) driven by the true
    :math:`f^b` and :math:`\omega_{ib}^b`; :math:`\dot\omega_{ib}^b` from (78). Thrust through
    the CG: :math:`M_T^b = 0` (3).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (1)-(17), (35), (58), (77), (78)."""
    P = params(p)
    t = aircraft_terms(x, u, p)
    nav = navigation_xdot(ca.vertcat(x[0:3], x[6:12]), t["f_body"], x[3:6], P["g"])
    wdot = omegadot_xz(x[3:6], t["M_aero_body"], P["Jx"], P["Jy"], P["Jz"], P["Jxz"])
    return ca.vertcat(nav[0:3], wdot, nav[3:9])


def body_axis_vdot(x, u, p):
    r""":math:`\dot v^b` from the body-axis force equation (1),

    .. math:: \dot v^b = -\Omega_{ib}^b v^b + F^b/m + C_i^b g^i,\qquad F^b = C_w^bF_A^w + F_T^b

    with the forces at the model's :math:`\dot\alpha, \dot\beta` (the wind-axis model (16)
    must give the same :math:`\dot v^b`).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (1), (3), (4) (digest §2.1, R5)."""
    P = params(p)
    t = aircraft_terms(x, u, p)
    V, beta, alpha, omega = x[0], x[1], x[2], x[3:6]
    vb = v_body(V, alpha, beta)
    gb = C_body_from_ned(x[6:9]) @ ca.vertcat(0, 0, P["g"])
    return -ca.cross(omega, vb) + t["f_body"] + gb


def wind_axis_residual(x, xdot, u, p):
    r"""The residual of the wind-axis vector equation (7) for a state rate ``xdot``,

    .. math:: \dot v^w + \Omega_{bw}^w v^w + \Omega_{ib}^w v^w - f^w - g^w,

    :math:`v^w = [V,0,0]^T`, :math:`\dot v^w = [\dot V,0,0]^T`, :math:`\omega_{bw}^w` of (45)
    with the rates of ``xdot``, :math:`\omega_{ib}^w = C_b^w\omega_{ib}^b` (47); zero for the
    model's own rates.

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (7), (16), (17), (45), (47)."""
    t = aircraft_terms(x, u, p)
    V, beta, alpha = x[0], x[1], x[2]
    Vdot, beta_dot, alpha_dot = xdot[0], xdot[1], xdot[2]
    w_bw = ca.vertcat(-alpha_dot * ca.sin(beta), -alpha_dot * ca.cos(beta), beta_dot)  # (45)
    w_ib = C_wind_from_body(alpha, beta) @ x[3:6]  # (47)
    vw = ca.vertcat(V, 0, 0)
    return (ca.vertcat(Vdot, 0, 0) + ca.cross(w_bw, vw) + ca.cross(w_ib, vw) - t["f_wind"]
            - t["g_wind"])


# --------------------------------------------------------------------------------------------
# Sensor error models (28), (67)
# --------------------------------------------------------------------------------------------

#: Instrument axes (input, output, spin/pendulous) of the three gyros and the three
#: accelerometers as body-axis indices: instrument k has its input axis along body axis k and
#: the other two cyclic (x: o = y, s = z; y: o = z, s = x; z: o = x, s = y), no misalignment.
INSTRUMENT_AXES = ((0, 1, 2), (1, 2, 0), (2, 0, 1))
#: Column order of the coefficient matrices (3 x 8, one row per instrument).
GYRO_TERMS = ("K_i", "K_o", "K_s", "K_ii", "K_io", "K_is", "K_os", "K_ss")
ACCEL_TERMS = ("K_i", "K_o", "K_p", "K_ii", "K_io", "K_ip", "K_op", "K_pp")


def instrument_regressors(f_body):
    r"""(3 x 8): row k = :math:`(f_i, f_o, f_s, f_i^2, f_if_o, f_if_s, f_of_s, f_s^2)` of
    instrument k (axes :data:`INSTRUMENT_AXES`), so that the error is the row-wise dot product
    with the coefficient matrix."""
    rows = []
    for i, o, s in INSTRUMENT_AXES:
        fi, fo, fs = f_body[i], f_body[o], f_body[s]
        rows.append(ca.horzcat(fi, fo, fs, fi * fi, fi * fo, fi * fs, fo * fs, fs * fs))
    return ca.vertcat(*rows)


def sensor_error(f_body, K):
    r"""The g-sensitive error of three gyros (28) or three accelerometers (67):

    .. math::
        \varepsilon_k = K_if_i+K_of_o+K_sf_s+K_{ii}f_i^2+K_{io}f_if_o+K_{is}f_if_s
                        +K_{os}f_of_s+K_{ss}f_s^2

    with ``K`` (3 x 8) in the column order :data:`GYRO_TERMS` / :data:`ACCEL_TERMS` (for an
    accelerometer the third axis is the pendulous one, p) and the axes of
    :data:`INSTRUMENT_AXES`.

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (28), (67) (digest §3.3, R14: all signs
    "+", no bias term, :math:`K_{ii}` kept)."""
    R = instrument_regressors(f_body)
    return ca.vertcat(*[ca.dot(R[k, :], K[k, :]) for k in range(3)])


# --------------------------------------------------------------------------------------------
# Functions and model descriptions
# --------------------------------------------------------------------------------------------


def aircraft_function() -> ca.Function:
    """``rvd_aircraft_xdot``: f(x, u, p) of :func:`aircraft_xdot`."""
    x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
    return ca.Function("rvd_aircraft_xdot", [x, u, p], [aircraft_xdot(x, u, p)],
                       ["x", "u", "p"], ["xdot"])


def aircraft_model() -> ModelDescription:
    r"""The rigid aircraft over a flat Earth as model description ``aircraft_flat_earth``
    (blocks of this module; p = :data:`rvd.sins.aircraft.PARAMETER_BLOCKS`).

    Source: lovren_pieper_1997_sins_flat_earth Eqs. (1)-(17), (35), (58), (77), (78)."""
    return ModelDescription(
        name="aircraft_flat_earth", f=aircraft_function(), states=STATE_BLOCKS,
        controls=CONTROL_BLOCKS, parameters=PARAMETER_BLOCKS,
        source=f"{SOURCE} Eqs. (1)-(17), (35), (58), (77), (78); Euler-angle attitude "
               "(digest §2.6)")


def navigation_function() -> ca.Function:
    """``rvd_sins_nav_xdot``: f(x, u, p) of :func:`navigation_xdot`, u = (f_body,
    omega_body_ned_body), p = (g,)."""
    x, u, p = ca.SX.sym("x", 9), ca.SX.sym("u", 6), ca.SX.sym("p", 1)
    return ca.Function("rvd_sins_nav_xdot", [x, u, p],
                       [navigation_xdot(x, u[0:3], u[3:6], p[0])], ["x", "u", "p"], ["xdot"])


def navigation_model() -> ModelDescription:
    """The strapdown mechanization as model description ``sins_flat_earth_nav``."""
    return ModelDescription(
        name="sins_flat_earth_nav", f=navigation_function(), states=NAV_STATE_BLOCKS,
        controls=NAV_INPUT_BLOCKS, parameters=NAV_PARAMETER_BLOCKS,
        source=f"{SOURCE} Eqs. (1), (7), (16), (17), (35), (58)")


def C_wind_from_body_function() -> ca.Function:
    a, b = ca.SX.sym("alpha"), ca.SX.sym("beta")
    return ca.Function("rvd_sins_C_wind_from_body", [a, b], [C_wind_from_body(a, b)],
                       ["alpha", "beta"], ["C_wind_from_body"])


def gravity_wind_function() -> ca.Function:
    a, b, e, g = ca.SX.sym("alpha"), ca.SX.sym("beta"), ca.SX.sym("euler_body_from_ned", 3), \
        ca.SX.sym("g")
    return ca.Function("rvd_sins_gravity_wind", [a, b, e, g], [gravity_wind(a, b, e, g)],
                       ["alpha", "beta", "euler_body_from_ned", "g"], ["g_wind"])


def sensor_error_function(kind: str) -> ca.Function:
    """``rvd_sins_gyro_error`` (28) or ``rvd_sins_accel_error`` (67):
    (f_body, K (3 x 8)) -> error."""
    f, K = ca.SX.sym("f_body", 3), ca.SX.sym(f"K_{kind}", 3, 8)
    out = "eps_gyro" if kind == "gyro" else "eps_accel"
    return ca.Function(f"rvd_sins_{kind}_error", [f, K], [sensor_error(f, K)],
                       ["f_body", f"K_{kind}"], [out])


def terms_function() -> ca.Function:
    """``rvd_aircraft_terms``: (x, u, p) -> flow-angle rates, coefficients, forces, moments,
    specific force (body, wind) and gravity (wind)."""
    x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
    t = aircraft_terms(x, u, p)
    CF, CMom = aero_coefficients(x[0], x[2], x[1], x[3:6], t["alpha_dot"], t["beta_dot"], u,
                                 params(p))
    names = ["alpha_dot", "beta_dot", "C_force_wind", "C_moment_body", "F_aero_wind",
             "F_thrust_body", "M_aero_body", "f_body", "f_wind", "g_wind"]
    vals = {**t, "C_force_wind": CF, "C_moment_body": CMom}
    return ca.Function("rvd_aircraft_terms", [x, u, p], [vals[n] for n in names],
                       ["x", "u", "p"], names)


def force_equations_function() -> ca.Function:
    """``rvd_aircraft_force_equations``: (x, u, p, xdot) -> (vdot_body of (1), the residual
    of (7) for ``xdot``)."""
    x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
    xd = ca.SX.sym("xdot", NX)
    return ca.Function("rvd_aircraft_force_equations", [x, u, p, xd],
                       [body_axis_vdot(x, u, p), wind_axis_residual(x, xd, u, p)],
                       ["x", "u", "p", "xdot"], ["vdot_body", "residual_wind"])


def omegadot_function() -> ca.Function:
    w, M = ca.SX.sym("omega_body_ned_body", 3), ca.SX.sym("M_body", 3)
    J = ca.SX.sym("J_xz_set", 4)
    return ca.Function("rvd_aircraft_omegadot", [w, M, J],
                       [omegadot_xz(w, M, J[0], J[1], J[2], J[3])],
                       ["omega_body_ned_body", "M_body", "J_xz_set"],
                       ["omegadot_body_ned_body"])


def skew_matrix(v):
    """:func:`rvd.frames.skew` (re-exported for the linearization)."""
    return skew(v)
