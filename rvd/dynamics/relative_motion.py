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

Model descriptions (:class:`rvd.modeling.ModelDescription`: ``f(x, u, p)`` with named, unit-carrying
blocks) of these forms: :func:`cw_model`, :func:`augmented_model` (13 states),
:func:`reference_parameter_model` (6 states, the reference orbit as time-varying parameters
supplied by :func:`reference_parameters`) and :func:`inertial_point_model`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from rvd import frames
from rvd.constants import OMEGA_EARTH
from rvd.errors import InputError
from rvd.gravity import GravityField
from rvd.modeling import Block, ModelDescription, vector_block

if TYPE_CHECKING:  # pragma: no cover
    from rvd.orbit import Ephemeris

# Blocks of the model descriptions (:func:`cw_model` ...). Scales are typical magnitudes of a
# proximity-operations problem (the default variable scales of an OCP, which may override them).
RELATIVE_STATE_BLOCKS = (
    vector_block("r_ct_lvlh", "m", 1e3, "chaser position relative to the target, LVLH"),
    vector_block("v_ct_lvlh", "m/s", 1.0, "chaser velocity relative to the target, rate in LVLH"),
)
CONTROL_BLOCKS = (
    vector_block("a_cmd_lvlh", "m/s^2", 1e-3, "applied (thrust) specific force, LVLH"),
)
GREENWICH_BLOCK = Block("greenwich_angle", 1, "rad", 1.0,
                        "Greenwich angle: ECEF = rot3(greenwich_angle) ECI")

STATE_NAMES = tuple(lbl for b in RELATIVE_STATE_BLOCKS for lbl in b.labels)
STATE_UNITS = tuple(b.unit for b in RELATIVE_STATE_BLOCKS for _ in range(b.size))
CONTROL_NAMES = tuple(lbl for b in CONTROL_BLOCKS for lbl in b.labels)
CONTROL_UNITS = tuple(b.unit for b in CONTROL_BLOCKS for _ in range(b.size))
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


def cw_matrices(n: float) -> tuple[np.ndarray, np.ndarray]:
    r"""``(A, B)`` of the Clohessy-Wiltshire equations, :math:`\dot x = A x + B a`, at ``n``.

    State ``x_ct_lvlh`` (6,), control ``a_cmd_lvlh`` (3,), Henderson's LVLH (x along V-bar,
    y = -orbit normal, z toward the Earth centre). Both are ``ca.jacobian`` of
    :func:`cw_function` (exact: the equations are linear), so the matrices are the equations
    every other scheme uses, not a second hand-written copy:

    .. math::
        A = \frac{\partial \dot x}{\partial x} = \begin{bmatrix}
            0 & I_3 \\
            \operatorname{diag}(0, -n^2, 3n^2) &
            \begin{bmatrix} 0 & 0 & 2n \\ 0 & 0 & 0 \\ -2n & 0 & 0 \end{bmatrix}
        \end{bmatrix},\qquad
        B = \frac{\partial \dot x}{\partial a} = \begin{bmatrix} 0 \\ I_3 \end{bmatrix}

    Args:
        n: mean motion of the circular reference orbit [rad/s], finite and >= 0.

    Returns:
        numpy arrays ``(6, 6)`` and ``(6, 3)``.

    Raises:
        InputError: ``n`` negative or not finite.

    Source: henderson_1992_nasa_cr185676 Eq. (2.20).
    """
    try:
        n_value = float(n)
    except (TypeError, ValueError):
        n_value = math.nan
    if not (math.isfinite(n_value) and n_value >= 0.0):
        raise InputError(f"mean motion n must be finite and >= 0 [rad/s]; got {n!r}")
    f = cw_function()
    x = ca.SX.sym("x_ct_lvlh", 6)
    a = ca.SX.sym("a_cmd_lvlh", 3)
    n_sym = ca.SX.sym("n")
    xdot = f(x, a, n_sym)
    jac = ca.Function("rvd_cw_matrices", [n_sym], [ca.jacobian(xdot, x), ca.jacobian(xdot, a)],
                      ["n"], ["A", "B"])
    A, B = jac(n_value)
    return np.asarray(ca.densify(A)), np.asarray(ca.densify(B))


def cw_zoh(h, n):
    r"""``(Phi, Gamma)``: the exact zero-order-hold transition of the CW equations over a step
    ``h`` [s] at mean motion ``n`` [rad/s] (``n > 0``), Henderson's LVLH (x along V-bar,
    y = -orbit normal, z toward the Earth centre); :math:`x(h) = \Phi x(0) + \Gamma a`,
    :math:`a` [m/s^2] held constant. A pure function of CasADi values (SX, MX, DM, float).

    With :math:`s = \sin nh`, :math:`c = \cos nh`, :math:`o = 1 - c = 2\sin^2(nh/2)` (no
    cancellation for small steps):

    .. math::
        \Phi = \begin{bmatrix}
        1 & 0 & -6(s - nh) & (4s - 3nh)/n & 0 & 2o/n\\
        0 & c & 0 & 0 & s/n & 0\\
        0 & 0 & 4 - 3c & -2o/n & 0 & s/n\\
        0 & 0 & 6n\,o & 4c - 3 & 0 & 2s\\
        0 & -ns & 0 & 0 & c & 0\\
        0 & 0 & 3ns & -2s & 0 & c\end{bmatrix},\quad
        \Gamma = \int_0^h \Phi(\tau)\begin{bmatrix}0\\ I_3\end{bmatrix}d\tau = \begin{bmatrix}
        4o/n^2 - \tfrac32 h^2 & 0 & 2(h - s/n)/n\\
        0 & o/n^2 & 0\\
        -2(h - s/n)/n & 0 & o/n^2\\
        4s/n - 3h & 0 & 2o/n\\
        0 & s/n & 0\\
        -2o/n & 0 & s/n\end{bmatrix}

    Source: henderson_1992_nasa_cr185676 Eq. (2.20) solved in closed form (Clohessy &
    Wiltshire 1960; Vallado 2013 Eq. (6-66) in the radial / along-track / cross-track frame,
    mapped into Henderson's LVLH: x = along-track, y = -cross-track, z = -radial).
    """
    nh = n * h
    s, c = ca.sin(nh), ca.cos(nh)
    o = 2 * ca.sin(nh / 2) ** 2
    lag = (h - s / n) / n  # the integral of (1 - cos n tau) / n: the secular along-track term
    phi = _sparse_matrix((6, 6), h, n, {
        (0, 0): 1, (0, 2): -6 * (s - nh), (0, 3): (4 * s - 3 * nh) / n, (0, 5): 2 * o / n,
        (1, 1): c, (1, 4): s / n,
        (2, 2): 4 - 3 * c, (2, 3): -2 * o / n, (2, 5): s / n,
        (3, 2): 6 * n * o, (3, 3): 4 * c - 3, (3, 5): 2 * s,
        (4, 1): -n * s, (4, 4): c,
        (5, 2): 3 * n * s, (5, 3): -2 * s, (5, 5): c})
    gamma = _sparse_matrix((6, 3), h, n, {
        (0, 0): 4 * o / n**2 - 1.5 * h**2, (0, 2): 2 * lag,
        (1, 1): o / n**2,
        (2, 0): -2 * lag, (2, 2): o / n**2,
        (3, 0): 4 * s / n - 3 * h, (3, 2): 2 * o / n,
        (4, 1): s / n,
        (5, 0): -2 * o / n, (5, 2): s / n})
    return phi, gamma


def _sparse_matrix(shape, h, n, entries):
    """A matrix of the CasADi type of ``h``/``n`` (SX, MX, else DM) holding ``entries``
    (``(row, col) -> value``) and structural zeros elsewhere (the in-plane / cross-track
    decoupling of CW then costs nothing in the products of generated code)."""
    kind = next((t for t in (ca.SX, ca.MX) if isinstance(h, t) or isinstance(n, t)), ca.DM)
    M = kind(*shape)
    for (i, j), value in entries.items():
        M[i, j] = value
    return M


def cw_zoh_function(sym=ca.SX) -> ca.Function:
    """``rvd_cw_zoh``: (h, n) -> (Phi, Gamma), :func:`cw_zoh`."""
    h = sym.sym("h")
    n = sym.sym("n")
    phi, gamma = cw_zoh(h, n)
    return ca.Function("rvd_cw_zoh", [h, n], [phi, gamma], ["h", "n"], ["Phi", "Gamma"])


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


# --------------------------------------------------------------------------------------------
# Model descriptions: f(x, u, p) with named, unit-carrying blocks (rvd.modeling)
# --------------------------------------------------------------------------------------------

_HENDERSON = "henderson_1992_nasa_cr185676"
_SOURCES = {
    "linear": f"{_HENDERSON} Eq. (2.15), Px from (2.13)-(2.14)",
    "nonlinear": f"{_HENDERSON} Eq. (2.9), explicit form (henderson.md §2.2)",
}


def _check_model(model: str) -> None:
    if model not in ("linear", "nonlinear"):
        raise InputError(f"model must be 'linear' or 'nonlinear' here, got {model!r} "
                         "(CW has its own description, cw_model)")


def _target_blocks(field: GravityField) -> tuple[Block, Block]:
    """r_tgt_eci, v_tgt_eci, scaled by the field's reference radius and circular speed."""
    return (vector_block("r_tgt_eci", "m", field.radius, "target position, ECI"),
            vector_block("v_tgt_eci", "m/s", math.sqrt(field.mu / field.radius),
                         "target velocity, ECI"))


def cw_model() -> ModelDescription:
    r"""Clohessy-Wiltshire as a model description: :func:`cw_autonomous_function`
    ``rvd_cw_aug_xdot``, x = (r_ct_lvlh, v_ct_lvlh), u = a_cmd_lvlh, p = (n,).

    Source: henderson_1992_nasa_cr185676 Eq. (2.20), from (2.15) with (2.17)-(2.19).

    .. math::
        \dot r_{ct} = v_{ct},\qquad
        \dot v_{ct} = \big(2n\dot z,\ -n^2 y,\ 3n^2 z - 2n\dot x\big)^T + a_{cmd},
        \qquad r_{ct} = (x, y, z)^T
    """
    return ModelDescription(
        name="cw",
        f=cw_autonomous_function(),
        states=RELATIVE_STATE_BLOCKS,
        controls=CONTROL_BLOCKS,
        parameters=(Block("n", 1, "rad/s", 1e-3, "mean motion of the circular reference orbit"),),
        source=f"{_HENDERSON} Eq. (2.20), from (2.15) with (2.17)-(2.19)",
    )


def augmented_model(model: str, field: GravityField,
                    omega_earth: float = OMEGA_EARTH) -> ModelDescription:
    r"""The 13-state autonomous form :func:`augmented_function` as a model description,
    named ``rel_<model>_<field>_aug``: x = (r_ct_lvlh, v_ct_lvlh, r_tgt_eci, v_tgt_eci,
    greenwich_angle), u = a_cmd_lvlh, no parameters.

    Source: henderson_1992_nasa_cr185676 Eq. (2.9) (``"nonlinear"``) or (2.15)
    (``"linear"``), with the target's inertial state of Appendix A, states 27-32. Deviation:
    the Greenwich angle (:math:`\dot\theta_G = \omega_E`) is an added state (Not in report).

    .. math::
        \dot r_{ct} = v_{ct},\quad \dot v_{ct} = \text{(2.9) or (2.15)},\quad
        \dot r_{tgt} = v_{tgt},\quad \dot v_{tgt} = G(r_{tgt}, \theta_G),\quad
        \dot\theta_G = \omega_E
    """
    _check_model(model)
    return ModelDescription(
        name=f"rel_{model}_{field.c_name}_aug",
        f=augmented_function(model, field, omega_earth),
        states=(*RELATIVE_STATE_BLOCKS, *_target_blocks(field), GREENWICH_BLOCK),
        controls=CONTROL_BLOCKS,
        source=f"{_SOURCES[model]}; Appendix A states 27-32 (target); Greenwich angle "
               "added (Not in report)",
    )


_PX_COMPONENTS = tuple(f"{row}{col}" for col in "xyz" for row in "xyz")  # column-major


def reference_parameter_model(model: str, field: GravityField,
                              omega_earth: float = OMEGA_EARTH) -> ModelDescription:
    r"""Relative motion with the reference-orbit quantities as time-varying parameters:
    6 states, ``rvd_rel_<model>_<field>_tv_xdot`` (x_ct_lvlh, a_cmd_lvlh, p_ref) ->
    xdot_ct_lvlh, named ``rel_<model>_<field>_tv``; :func:`reference_parameters` gives p(t).

    * ``"linear"``: ``p_ref_lvlh`` = (px_lvlh (9, column-major) [1/s^2], omega_lvlh [rad/s],
      omegadot_lvlh [rad/s^2]) at the target, Henderson (2.15):

      .. math:: \ddot{ar X} = (ar P_x - WW - \dot W)ar X - 2W\dot{ar X} + ar A

    * ``"nonlinear"``: ``p_ref_eci`` = (r_tgt_eci [m], v_tgt_eci [m/s], greenwich_angle [rad]),
      the exact form (2.9) of :func:`relative_function`.

    The target's orbit is a known function of time when the horizon is fixed, so these 6-state
    forms replace the 13-state :func:`augmented_model` (and the linear one is linear in x
    and u: an LP/QP after transcription).

    Source: henderson_1992_nasa_cr185676 Eq. (2.15) with (2.13)-(2.14), or Eq. (2.9); the target
    orbit of Appendix A states 27-32 supplied as parameters.
    """
    _check_model(model)
    x = ca.SX.sym("x_ct_lvlh", 6)
    a = ca.SX.sym("a_cmd_lvlh", 3)
    if model == "linear":
        px = ca.SX.sym("px_lvlh", 9)
        omega = ca.SX.sym("omega_lvlh", 3)
        omega_dot = ca.SX.sym("omegadot_lvlh", 3)
        p = ca.vertcat(px, omega, omega_dot)
        p_name = "p_ref_lvlh"
        xdot = linear_function()(x, a, ca.reshape(px, 3, 3), omega, omega_dot)
        blocks = (
            Block("px_lvlh", 9, "1/s^2", 1e-6,
                  "gravity-gradient matrix at the target, LVLH, column-major", _PX_COMPONENTS),
            vector_block("omega_lvlh", "rad/s", 1e-3, "LVLH angular velocity w.r.t. ECI, LVLH"),
            vector_block("omegadot_lvlh", "rad/s^2", 1e-6, "its rate, LVLH"),
        )
    else:
        r_tgt = ca.SX.sym("r_tgt_eci", 3)
        v_tgt = ca.SX.sym("v_tgt_eci", 3)
        theta = ca.SX.sym("greenwich_angle")
        p = ca.vertcat(r_tgt, v_tgt, theta)
        p_name = "p_ref_eci"
        xdot = relative_function("nonlinear", field, omega_earth)(
            x, a, ca.vertcat(r_tgt, v_tgt), theta)[0]
        blocks = (*_target_blocks(field), GREENWICH_BLOCK)
    f = ca.Function(f"rvd_rel_{model}_{field.c_name}_tv_xdot", [x, a, p], [xdot],
                    ["x_ct_lvlh", "a_cmd_lvlh", p_name], ["xdot_ct_lvlh"])
    return ModelDescription(
        name=f"rel_{model}_{field.c_name}_tv",
        f=f,
        states=RELATIVE_STATE_BLOCKS,
        controls=CONTROL_BLOCKS,
        parameters=blocks,
        source=f"{_SOURCES[model]}; target orbit (Appendix A states 27-32) as time-varying "
               "parameters",
        time_varying_parameters=True,
    )


def reference_parameters(model: str, field: GravityField, ephemeris: Ephemeris,
                         omega_earth: float = OMEGA_EARTH) -> Callable[[float], np.ndarray]:
    """``p(t)``: the numeric parameter vector of :func:`reference_parameter_model` at time
    ``t`` [s] along the target's orbit ``ephemeris`` (:class:`rvd.orbit.Ephemeris`, whose
    ``state(t)`` is (r_tgt_eci, v_tgt_eci, greenwich_angle)).

    ``"linear"``: (px_lvlh column-major, omega_lvlh, omegadot_lvlh) from
    :func:`reference_function`; ``"nonlinear"``: the ephemeris state itself.
    """
    _check_model(model)
    eph_field = getattr(ephemeris, "field", field)
    if eph_field.name != field.name:
        raise InputError(f"the ephemeris is propagated in field {eph_field.name!r}, the model "
                         f"uses {field.name!r}")
    if model == "nonlinear":
        def p_of_t(t: float) -> np.ndarray:
            return ephemeris.state(t)
        return p_of_t

    ref = reference_function(field, omega_earth)

    def p_of_t(t: float) -> np.ndarray:
        state = ephemeris.state(t)
        _, omega, omega_dot, _, _, px = ref(state[0:6], state[6])
        return np.r_[np.asarray(px).ravel(order="F"), np.asarray(omega).ravel(),
                     np.asarray(omega_dot).ravel()]
    return p_of_t


def inertial_point_model(field: GravityField,
                         omega_earth: float = OMEGA_EARTH) -> ModelDescription:
    r"""One body in ``field``, :func:`inertial_point_function`, as a model description named
    ``inertial_<field>_aug``: x = (r_eci, v_eci, greenwich_angle), u = a_eci, no parameters.

    .. math:: \dot r = v,\qquad \dot v = G(r, \theta_G) + a,\qquad
        \dot\theta_G = \omega_E

    Source: henderson_1992_nasa_cr185676 Appendix A states 27-32 (geodesic point,
    :math:`\ddot X_o = G(X_o)`) with the gravity of Appendix B. Deviation: the applied force
    ``a_eci`` and the Greenwich angle are added (Not in report).
    """
    return ModelDescription(
        name=f"inertial_{field.c_name}_aug",
        f=inertial_point_function(field, omega_earth),
        states=(vector_block("r_eci", "m", field.radius, "position, ECI"),
                vector_block("v_eci", "m/s", math.sqrt(field.mu / field.radius),
                             "velocity, ECI"),
                GREENWICH_BLOCK),
        controls=(vector_block("a_eci", "m/s^2", 1e-3, "applied specific force, ECI"),),
        source=f"{_HENDERSON} Appendix A states 27-32, gravity Appendix B; a_eci and the "
               "Greenwich angle added (Not in report)",
    )
