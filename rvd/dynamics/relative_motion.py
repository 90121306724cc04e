"""Relative translational motion of a chaser centre of mass in the target's LVLH frame.

Source: henderson_1992_nasa_cr185676 §2: the exact difference form (2.9), the linearized form
(2.15) with the gravity-gradient matrix, and Clohessy-Wiltshire (2.20); transcription
../shared/equations/henderson.md §2.

State ``x_ct_lvlh = (r_ct_lvlh, v_ct_lvlh)``: chaser (c) relative to the target (t) reference
point, LVLH components (x along V-bar, y = -orbit normal, z toward the Earth centre), and its
rate *in* LVLH (:math:`\\dot{\\bar X}_{on}`). Control ``a_cmd_lvlh``: the applied (thrust)
specific force :math:`\\bar A_n`, LVLH components. The target reference point is geodesic
(gravity only, :math:`A_o = 0`), with inertial state ``x_tgt_eci = (r_tgt_eci, v_tgt_eci)``.

Each equation set is a pure function of CasADi values with a named ``casadi.Function`` beside
it; the ``*_augmented_function`` forms add the target's inertial state (Henderson Appendix A,
states 27-32) and the Greenwich angle, giving autonomous ``f(x, u, p)`` dynamics that the
integrators and the transcriptions take as they are.
"""

from __future__ import annotations

import casadi as ca

from rvd import frames
from rvd.constants import OMEGA_EARTH
from rvd.gravity import GravityField

STATE_NAMES = ("r_ct_lvlh_x", "r_ct_lvlh_y", "r_ct_lvlh_z",
               "v_ct_lvlh_x", "v_ct_lvlh_y", "v_ct_lvlh_z")
STATE_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s")
CONTROL_NAMES = ("a_cmd_lvlh_x", "a_cmd_lvlh_y", "a_cmd_lvlh_z")
CONTROL_UNITS = ("m/s^2", "m/s^2", "m/s^2")
#: Names and units of the augmented state: relative state, target inertial state, Greenwich angle.
AUGMENTED_STATE_NAMES = STATE_NAMES + ("r_tgt_eci_x", "r_tgt_eci_y", "r_tgt_eci_z",
                                       "v_tgt_eci_x", "v_tgt_eci_y", "v_tgt_eci_z",
                                       "greenwich_angle")
AUGMENTED_STATE_UNITS = STATE_UNITS + ("m", "m", "m", "m/s", "m/s", "m/s", "rad")

MODELS = ("cw", "linear", "nonlinear")


# --------------------------------------------------------------------------------------------
# Equation sets
# --------------------------------------------------------------------------------------------


def cw_xdot(x_ct_lvlh, a_cmd_lvlh, n):
    r"""Clohessy-Wiltshire equations in Henderson's LVLH.

    Source: henderson_1992_nasa_cr185676 Eq. (2.20), from (2.15) with (2.17)-(2.19) (spherical
    gravity, circular reference orbit of mean motion ``n``, small separation).

    .. math::
        \ddot x = 2n\dot z + a_x,\qquad
        \ddot y = -n^2 y + a_y,\qquad
        \ddot z = 3n^2 z - 2n\dot x + a_z
    """
    y, z = x_ct_lvlh[1], x_ct_lvlh[2]
    vx, vy, vz = x_ct_lvlh[3], x_ct_lvlh[4], x_ct_lvlh[5]
    return ca.vertcat(
        vx, vy, vz,
        2 * n * vz + a_cmd_lvlh[0],
        -n * n * y + a_cmd_lvlh[1],
        3 * n * n * z - 2 * n * vx + a_cmd_lvlh[2],
    )


def linear_xdot(x_ct_lvlh, a_cmd_lvlh, px_lvlh, omega_lvlh, omegadot_lvlh):
    r"""Relative motion linearized with the gravity-gradient matrix.

    Source: henderson_1992_nasa_cr185676 Eq. (2.15), with :math:`\bar P_x` from (2.14),
    :math:`W=[\omega_o]_\times` and :math:`\dot W=[\dot\omega_o]_\times` in LVLH components.

    .. math::
        \ddot{\bar X} = (\bar P_x - WW - \dot W)\,\bar X - 2W\dot{\bar X} + \bar A
    """
    r = x_ct_lvlh[0:3]
    v = x_ct_lvlh[3:6]
    W = frames.skew(omega_lvlh)
    W_dot = frames.skew(omegadot_lvlh)
    accel = (px_lvlh - W @ W - W_dot) @ r - 2 * W @ v + a_cmd_lvlh
    return ca.vertcat(v, accel)


def exact_xdot(x_ct_lvlh, a_cmd_lvlh, C_eci_from_lvlh, omega_lvlh, omegadot_lvlh,
               g_chaser_eci, g_tgt_eci):
    r"""Exact relative motion: difference of the two gravitational accelerations.

    Source: henderson_1992_nasa_cr185676 Eq. (2.9), solved for the LVLH acceleration with
    (2.5)-(2.6) (../shared/equations/henderson.md §2.2, "(u, 2.9 explicit)").

    .. math::
        \ddot{\bar X} = a_o^T\big[G(X_o + a_o\bar X) - G(X_o)\big] + \bar A
        - (WW + \dot W)\bar X - 2W\dot{\bar X}

    ``g_chaser_eci`` is :math:`G(X_o + a_o\bar X)` and ``g_tgt_eci`` is :math:`G(X_o)`, both in
    ECI components; passing them in keeps this function free of any particular field.
    """
    r = x_ct_lvlh[0:3]
    v = x_ct_lvlh[3:6]
    W = frames.skew(omega_lvlh)
    W_dot = frames.skew(omegadot_lvlh)
    dg_lvlh = C_eci_from_lvlh.T @ (g_chaser_eci - g_tgt_eci)
    accel = dg_lvlh + a_cmd_lvlh - (W @ W + W_dot) @ r - 2 * W @ v
    return ca.vertcat(v, accel)


def lvlh_from_inertial(x_chaser_eci, x_tgt_eci, C_eci_from_lvlh, omega_lvlh):
    r"""Chaser relative state in LVLH from the two inertial states.

    Source: henderson_1992_nasa_cr185676 Eqs. (2.3)-(2.4) and the relative velocity (u) below
    (2.4): :math:`\bar X = a_o^T(X_n - X_o)`, :math:`\dot{\bar X} = a_o^T(V_n-V_o) - W\bar X`.
    """
    r_rel = C_eci_from_lvlh.T @ (x_chaser_eci[0:3] - x_tgt_eci[0:3])
    v_rel = C_eci_from_lvlh.T @ (x_chaser_eci[3:6] - x_tgt_eci[3:6]) - ca.cross(omega_lvlh, r_rel)
    return ca.vertcat(r_rel, v_rel)


def inertial_from_lvlh(x_ct_lvlh, x_tgt_eci, C_eci_from_lvlh, omega_lvlh):
    r"""Chaser inertial state from its LVLH relative state (inverse of
    :func:`lvlh_from_inertial`; Henderson (2.2) and (2.4)):
    :math:`X_n = X_o + a_o\bar X`, :math:`V_n = V_o + a_o(\dot{\bar X} + W\bar X)`."""
    r_rel = x_ct_lvlh[0:3]
    v_rel = x_ct_lvlh[3:6]
    r = x_tgt_eci[0:3] + C_eci_from_lvlh @ r_rel
    v = x_tgt_eci[3:6] + C_eci_from_lvlh @ (v_rel + ca.cross(omega_lvlh, r_rel))
    return ca.vertcat(r, v)


# --------------------------------------------------------------------------------------------
# Named Functions
# --------------------------------------------------------------------------------------------


def cw_function(sym=ca.SX) -> ca.Function:
    """``rvd_cw_xdot``: (x_ct_lvlh, a_cmd_lvlh, n) -> xdot_ct_lvlh; Henderson (2.20)."""
    x = sym.sym("x_ct_lvlh", 6)
    a = sym.sym("a_cmd_lvlh", 3)
    n = sym.sym("n")
    return ca.Function("rvd_cw_xdot", [x, a, n], [cw_xdot(x, a, n)],
                       ["x_ct_lvlh", "a_cmd_lvlh", "n"], ["xdot_ct_lvlh"])


def linear_function(sym=ca.SX) -> ca.Function:
    """``rvd_rel_linear_xdot``: (x_ct_lvlh, a_cmd_lvlh, px_lvlh, omega_lvlh, omegadot_lvlh)
    -> xdot_ct_lvlh; Henderson (2.15) with the reference quantities as inputs."""
    x = sym.sym("x_ct_lvlh", 6)
    a = sym.sym("a_cmd_lvlh", 3)
    px = sym.sym("px_lvlh", 3, 3)
    omega = sym.sym("omega_lvlh", 3)
    omega_dot = sym.sym("omegadot_lvlh", 3)
    return ca.Function("rvd_rel_linear_xdot", [x, a, px, omega, omega_dot],
                       [linear_xdot(x, a, px, omega, omega_dot)],
                       ["x_ct_lvlh", "a_cmd_lvlh", "px_lvlh", "omega_lvlh", "omegadot_lvlh"],
                       ["xdot_ct_lvlh"])


def reference_function(field: GravityField, omega_earth: float = OMEGA_EARTH) -> ca.Function:
    r"""``rvd_ref_<field>``: the geodesic target point's LVLH frame and gravity quantities.

    Inputs ``x_tgt_eci`` (6) and ``greenwich_angle``; outputs ``C_eci_from_lvlh``,
    ``omega_lvlh`` and ``omegadot_lvlh`` (:func:`rvd.frames.lvlh_rates` with
    :math:`a = G(X_o)` and :math:`\dot a = P_x V_o + \omega_E\,\partial G/\partial\theta_G`),
    ``g_tgt_eci``, ``px_eci`` and ``px_lvlh`` (:math:`\bar P_x = a_o^TP_xa_o`, (2.13)-(2.14)).
    """
    x_tgt = ca.SX.sym("x_tgt_eci", 6)
    theta = ca.SX.sym("greenwich_angle")
    r_t, v_t = x_tgt[0:3], x_tgt[3:6]
    g_t, px_eci, dg_dtheta = field.eci_function()(r_t, theta)
    jerk = px_eci @ v_t + omega_earth * dg_dtheta
    C, omega, omega_dot = frames.lvlh_rates(r_t, v_t, g_t, jerk)
    px_lvlh = C.T @ px_eci @ C
    return ca.Function(
        f"rvd_ref_{field.c_name}",
        [x_tgt, theta],
        [C, omega, omega_dot, g_t, px_eci, px_lvlh],
        ["x_tgt_eci", "greenwich_angle"],
        ["C_eci_from_lvlh", "omega_lvlh", "omegadot_lvlh", "g_tgt_eci", "px_eci", "px_lvlh"],
    )


def relative_function(model: str, field: GravityField,
                      omega_earth: float = OMEGA_EARTH) -> ca.Function:
    r"""``rvd_rel_<model>_<field>_xdot``: relative motion about a geodesic target in ``field``.

    Inputs ``x_ct_lvlh, a_cmd_lvlh, x_tgt_eci, greenwich_angle``; outputs ``xdot_ct_lvlh`` and
    ``xdot_tgt_eci`` (the target's own inertial motion, :math:`\ddot X_o = G(X_o)`).
    ``model`` is ``"nonlinear"`` (exact form (2.9)) or ``"linear"`` ((2.15) with the field's
    :math:`\bar P_x`, :math:`W` and :math:`\dot W` at the target).
    """
    if model not in ("linear", "nonlinear"):
        raise ValueError(f"model must be 'linear' or 'nonlinear' here, got {model!r} "
                         "(CW has its own function, cw_function)")
    x = ca.SX.sym("x_ct_lvlh", 6)
    a = ca.SX.sym("a_cmd_lvlh", 3)
    x_tgt = ca.SX.sym("x_tgt_eci", 6)
    theta = ca.SX.sym("greenwich_angle")
    C, omega, omega_dot, g_t, _, px_lvlh = reference_function(field, omega_earth)(x_tgt, theta)
    if model == "nonlinear":
        r_c = x_tgt[0:3] + C @ x[0:3]
        g_c = field.eci_function()(r_c, theta)[0]
        xdot = exact_xdot(x, a, C, omega, omega_dot, g_c, g_t)
    else:
        xdot = linear_xdot(x, a, px_lvlh, omega, omega_dot)
    return ca.Function(
        f"rvd_rel_{model}_{field.c_name}_xdot",
        [x, a, x_tgt, theta],
        [xdot, ca.vertcat(x_tgt[3:6], g_t)],
        ["x_ct_lvlh", "a_cmd_lvlh", "x_tgt_eci", "greenwich_angle"],
        ["xdot_ct_lvlh", "xdot_tgt_eci"],
    )


def augmented_function(model: str, field: GravityField,
                       omega_earth: float = OMEGA_EARTH) -> ca.Function:
    r"""Autonomous ``f(x, u, p)`` form of :func:`relative_function` for integrators and OCPs.

    ``x`` = (x_ct_lvlh, x_tgt_eci, greenwich_angle) (13, names in ``AUGMENTED_STATE_NAMES``),
    ``u`` = a_cmd_lvlh, ``p`` empty; :math:`\dot\theta_G = \omega_E`.
    Named ``rvd_rel_<model>_<field>_aug_xdot``.
    """
    rel = relative_function(model, field, omega_earth)
    x = ca.SX.sym("x", 13)
    u = ca.SX.sym("a_cmd_lvlh", 3)
    p = ca.SX.sym("p", 0)
    xdot_rel, xdot_tgt = rel(x[0:6], u, x[6:12], x[12])
    return ca.Function(
        f"rvd_rel_{model}_{field.c_name}_aug_xdot",
        [x, u, p],
        [ca.vertcat(xdot_rel, xdot_tgt, omega_earth)],
        ["x", "u", "p"],
        ["xdot"],
    )


def cw_autonomous_function() -> ca.Function:
    """``rvd_cw_aug_xdot``: CW in the ``f(x, u, p)`` form, ``p = (n,)``."""
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("a_cmd_lvlh", 3)
    p = ca.SX.sym("p", 1)
    return ca.Function("rvd_cw_aug_xdot", [x, u, p], [cw_xdot(x, u, p[0])], ["x", "u", "p"],
                       ["xdot"])


def inertial_functions(field: GravityField, omega_earth: float = OMEGA_EARTH):
    """Two Functions for converting states: ``rvd_lvlh_from_inertial`` (x_chaser_eci,
    x_tgt_eci, greenwich_angle) -> x_ct_lvlh and ``rvd_inertial_from_lvlh`` (x_ct_lvlh,
    x_tgt_eci, greenwich_angle) -> x_chaser_eci, each with the field's LVLH rate."""
    ref = reference_function(field, omega_earth)
    xc = ca.SX.sym("x_chaser_eci", 6)
    xr = ca.SX.sym("x_ct_lvlh", 6)
    xt = ca.SX.sym("x_tgt_eci", 6)
    theta = ca.SX.sym("greenwich_angle")
    C, omega = ref(xt, theta)[0:2]
    to_lvlh = ca.Function("rvd_lvlh_from_inertial", [xc, xt, theta],
                          [lvlh_from_inertial(xc, xt, C, omega)],
                          ["x_chaser_eci", "x_tgt_eci", "greenwich_angle"], ["x_ct_lvlh"])
    to_eci = ca.Function("rvd_inertial_from_lvlh", [xr, xt, theta],
                         [inertial_from_lvlh(xr, xt, C, omega)],
                         ["x_ct_lvlh", "x_tgt_eci", "greenwich_angle"], ["x_chaser_eci"])
    return to_lvlh, to_eci


def inertial_point_function(field: GravityField, omega_earth: float = OMEGA_EARTH):
    """``rvd_inertial_<field>_aug_xdot``: one body in ``field``, f(x, u, p) with
    x = (r_eci, v_eci, greenwich_angle), u = applied specific force in ECI, p empty. The
    independent truth the relative models are tested against (two of these)."""
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("a_eci", 3)
    p = ca.SX.sym("p", 0)
    g = field.eci_function()(x[0:3], x[6])[0]
    return ca.Function(f"rvd_inertial_{field.c_name}_aug_xdot", [x, u, p],
                       [ca.vertcat(x[3:6], g + u, omega_earth)], ["x", "u", "p"], ["xdot"])
