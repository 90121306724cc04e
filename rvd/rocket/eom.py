r"""Equations of motion of a rigid variable-mass rocket (Cornelisse, Schoyer & Wakker ch. 4).

Each equation set is a pure function of CasADi values; :func:`rigid_rocket_model` freezes them
into a :class:`rvd.modeling.ModelDescription` ``f(x, u, p) -> xdot``.

State (the book's 18 of rigid_rocket.md §8, with the mass as the 19th state the digest's
implementation note proposes; quaternion variant: 14 states):

====================  ====  ======  ===================================================
block                 size  unit    meaning
====================  ====  ======  ===================================================
v_cm_eci_body         3     m/s     :math:`u, v, w`: inertial CM velocity, body axes
omega_body_eci_body   3     rad/s   :math:`p, q, r`: body rate relative to inertial space
C_body_from_eci       9     1       :math:`A_V` (column-major: a11, a21, a31, a12, ...)
                                    (or ``q_eci_from_body``, 4, Hamilton, scalar first)
r_cm_eci              3     m       :math:`X, Y, Z`: inertial CM position
mass                  1     kg      :math:`M`, :math:`\dot M = -\dot m` (4.2-8)
====================  ====  ======  ===================================================

Controls: ``mass_flow`` :math:`\dot m` [kg/s] (from the thrust curve), ``gimbal`` (pitch, yaw)
[rad]: the thrust direction in body axes is
:math:`d = (\cos\delta_p\cos\delta_y,\ -\cos\delta_p\sin\delta_y,\ \sin\delta_p)`, so that with the
nozzle aft of the CM (:math:`x_e < 0`) a positive :math:`\delta_p` gives a nose-up (+y) moment and
a positive :math:`\delta_y` a +z moment.

Choices (documented, rigid_rocket.md §4h implementation note): the rotational equation is the
*exact* vector form

.. math::
    M\dot v = -M\,\omega\times v + F + F_A + M A_V g^{(I)}
    \qquad
    I\dot\omega = -\dot I\omega - \omega\times(I\omega)
    - \dot m\, r_e\times(\omega\times r_e) + r_e\times F + M_A

which reproduces (4.2-58a-c) exactly and (4.2-58d-f) up to the terms of second order in
:math:`y_e, z_e, F_y, F_z` the book drops (:func:`book_rotational_rates` is the book's scalar form;
tests/test_rocket_eom.py checks the difference is second order). The Coriolis force
:math:`-2\dot m\boldsymbol\Omega\times\mathbf r_e` is dropped as in (4.2-52). The inertia is linear
in the mass between the full and the empty values, :math:`\dot I = (I_{full} - I_{empty})\,\dot M /
(M_{full} - M_{empty})`; the nozzle exit :math:`\mathbf r_e` is fixed in the body. Roll jet damping
(the exit-plane integral) is not included, as in the book. No re-orthonormalisation: the monitor
(4.1-17) reports the drift instead.

Aerodynamics (Not in the seed, which defers to its ch. 14: the standard linear-coefficient
model): :math:`\bar q = \rho V_r^2/2`, Earth-relative velocity
:math:`\mathbf V_r = \mathbf V - \omega_e\mathbf e_Z\times\mathbf R`,
:math:`\mathbf F_A = \bar q S(-C_A,\ -C_{N\alpha} v_r/V_r,\ -C_{N\alpha} w_r/V_r)`,
:math:`\mathbf M_A = \mathbf r_{cp}\times\mathbf F_A + \bar q S d\,\frac{d}{2V_r} C_{mq}(0, q, r)`.
Ambient pressure :math:`p_a = p_{sl}\,\rho(h)/\rho(0)` (isothermal scaling of the density table).

Thrust (4.2-49) with a uniform flat exit: :math:`F = \dot m V_e + (p_e - p_a)A_e` (impulse plus
pressure thrust, the latter only while :math:`\dot m > 0`), along :math:`d`, acting at
:math:`\mathbf r_e`: misalignment moment :math:`\mathbf r_e\times\mathbf F` (4.2-51).

Source: cornelisse_rigid_rocket_eom_ch4 Eqs. (4.2-49), (4.2-51)-(4.2-53), (4.2-58a-f), (4.3-6),
(4.3-9) as in ../shared/equations/rigid_rocket.md §4g-§5, §8.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rvd import frames, gravity
from rvd.dynamics import atmosphere
from rvd.modeling import Block, Invariant, ModelDescription, vector_block
from rvd.rocket import frames as rframes

__all__ = [
    "ATTITUDES", "CONTROL_BLOCKS", "GRAVITY_KINDS", "PARAMETER_BLOCKS", "RocketLoads",
    "book_rotational_rates", "direction_cosine_rate", "euler_rates", "horizon_rate_ned",
    "inertia_of_mass", "loads", "position_rate", "rigid_rocket_model", "state_blocks",
    "translational_rate", "rotational_rate",
]

GRAVITY_KINDS = ("spherical", "uniform")
ATTITUDES = ("dcm", "quaternion")

_SRC = "cornelisse_rigid_rocket_eom_ch4"

#: the direction-cosine block's component labels (column-major storage of A_V)
_DCM_COMPONENTS = tuple(f"a{i}{j}" for j in (1, 2, 3) for i in (1, 2, 3))


def state_blocks(attitude: str = "dcm") -> tuple[Block, ...]:
    """The state blocks (module table) for ``attitude`` ``"dcm"`` (19) or ``"quaternion"``
    (14)."""
    if attitude == "dcm":
        att = Block("C_body_from_eci", 9, "1", 1.0, "direction cosines A_V (column-major)",
                    _DCM_COMPONENTS)
    else:
        att = Block("q_eci_from_body", 4, "1", 1.0, "attitude quaternion (Hamilton, w x y z)",
                    ("w", "x", "y", "z"))
    return (vector_block("v_cm_eci_body", "m/s", 1e3, "inertial CM velocity, body axes"),
            vector_block("omega_body_eci_body", "rad/s", 0.1, "body rate, body axes"),
            att,
            vector_block("r_cm_eci", "m", 6.4e6, "inertial CM position"),
            Block("mass", 1, "kg", 1e3, "rocket mass M"))


CONTROL_BLOCKS = (
    Block("mass_flow", 1, "kg/s", 10.0, "mass flow through the nozzle exit (>= 0)"),
    Block("gimbal", 2, "rad", 0.05, "thrust gimbal angles (pitch, yaw)", ("pitch", "yaw")),
)

#: parameter blocks (the vehicle, then the environment), in order
PARAMETER_BLOCKS = (
    Block("exhaust_velocity", 1, "m/s", 2e3, "mean exhaust velocity V_e (4.2-15)"),
    Block("exit_pressure", 1, "Pa", 1e5, "nozzle exit pressure p_e"),
    Block("exit_area", 1, "m^2", 0.1, "nozzle exit area A_e"),
    vector_block("r_exit_body", "m", 1.0, "centre of mass flow r_e from the CM (4.2-57f)"),
    Block("mass_full", 1, "kg", 1e3, "mass at ignition"),
    Block("mass_empty", 1, "kg", 1e3, "mass at burnout"),
    Block("inertia_full", 3, "kg m^2", 1e3, "principal inertia at ignition", ("x", "y", "z")),
    Block("inertia_empty", 3, "kg m^2", 1e3, "principal inertia at burnout", ("x", "y", "z")),
    Block("reference_area", 1, "m^2", 0.1, "aerodynamic reference area S"),
    Block("reference_length", 1, "m", 0.3, "aerodynamic reference length d"),
    Block("axial_force_coefficient", 1, "1", 0.3, "C_A"),
    Block("normal_force_slope", 1, "1/rad", 2.0, "C_N_alpha"),
    Block("x_center_of_pressure", 1, "m", 1.0, "body x of the centre of pressure from the CM"),
    Block("pitch_damping_coefficient", 1, "1/rad", 10.0, "C_mq (negative: damping)"),
    Block("mu", 1, "m^3/s^2", 4e14, "gravitational parameter (spherical gravity)"),
    Block("j2", 1, "1", 1e-3, "J2 (0: central field)"),
    Block("radius_gravity", 1, "m", 6.4e6, "reference radius of the J2 term"),
    vector_block("g_uniform_eci", "m/s^2", 10.0, "homogeneous field (uniform gravity)"),
    Block("omega_earth", 1, "rad/s", 7e-5, "Earth rotation rate (atmosphere co-rotates)"),
    Block("radius_earth", 1, "m", 6.4e6, "Earth radius: altitude = |r| - radius_earth"),
    Block("pressure_sea_level", 1, "Pa", 1e5, "ambient pressure at altitude 0"),
    Block("atmosphere_on", 1, "1", 1.0, "1: atmosphere, 0: vacuum"),
)

_P = {b.name: b for b in PARAMETER_BLOCKS}


def _unpack(p) -> dict:
    out, start = {}, 0
    for b in PARAMETER_BLOCKS:
        out[b.name] = p[start:start + b.size] if b.size > 1 else p[start]
        start += b.size
    return out


def inertia_of_mass(mass, mass_full, mass_empty, inertia_full, inertia_empty):
    r"""Principal inertia, linear in the mass, and its derivative with respect to the mass:
    :math:`I(M) = I_e + (I_f - I_e)\frac{M - M_e}{M_f - M_e}`, :math:`dI/dM = (I_f - I_e)/(M_f -
    M_e)` (so :math:`\dot I = -\dot m\, dI/dM`). Not in the seed: the book takes :math:`I(t)` and
    :math:`\dot I(t)` as given inputs (rigid_rocket.md §8)."""
    dI_dM = (inertia_full - inertia_empty) / (mass_full - mass_empty)
    return inertia_empty + dI_dM * (mass - mass_empty), dI_dM


class RocketLoads(dict):
    """Named loads of one state (force_thrust_body, force_aero_body, moment_aero_body,
    g_eci, inertia, inertia_rate, r_exit_body, thrust, ...)."""


def loads(v_body, omega, C_body_from_eci, r_eci, mass, mass_flow, gimbal, p,
          gravity_kind: str = "spherical"):
    """Thrust, aerodynamic and gravity loads and the mass properties at one state
    (module text; Cornelisse Eqs. (4.2-35), (4.2-36), (4.2-49), (4.2-57))."""
    q = _unpack(p)
    C = C_body_from_eci
    # gravity (4.2-36); J2 of rvd.gravity (axisymmetric: inertial axes serve)
    if gravity_kind == "uniform":
        g_eci = q["g_uniform_eci"]
    else:
        g_eci = gravity.j2_acceleration(r_eci, q["mu"], q["j2"], q["radius_gravity"])
    radius = ca.norm_2(r_eci)
    altitude = radius - q["radius_earth"]
    rho = q["atmosphere_on"] * atmosphere.exponential_density(altitude, atmosphere.default_table())
    rho_sl = float(atmosphere.default_table().density_kg_m3[0])
    p_ambient = q["pressure_sea_level"] * rho / rho_sl
    # thrust (4.2-49): impulse plus pressure thrust, along the gimbal direction
    thrust = mass_flow * q["exhaust_velocity"] + ca.if_else(
        mass_flow > 0, (q["exit_pressure"] - p_ambient) * q["exit_area"], 0)
    dp, dy = gimbal[0], gimbal[1]
    direction = ca.vertcat(ca.cos(dp) * ca.cos(dy), -ca.cos(dp) * ca.sin(dy), ca.sin(dp))
    F = thrust * direction
    # aerodynamics (Not in seed: linear coefficients)
    v_eci = C.T @ v_body
    omega_e = ca.vertcat(0, 0, q["omega_earth"])
    v_rel_body = C @ (v_eci - ca.cross(omega_e, r_eci))
    speed = ca.sqrt(ca.sumsqr(v_rel_body) + 1e-6)  # 1 mm/s floor: no 0/0 at rest on the pad
    qbar = 0.5 * rho * speed**2
    S, d = q["reference_area"], q["reference_length"]
    F_A = qbar * S * ca.vertcat(-q["axial_force_coefficient"],
                                -q["normal_force_slope"] * v_rel_body[1] / speed,
                                -q["normal_force_slope"] * v_rel_body[2] / speed)
    r_cp = ca.vertcat(q["x_center_of_pressure"], 0, 0)
    M_A = ca.cross(r_cp, F_A) + qbar * S * d * d / (2 * speed) * q["pitch_damping_coefficient"] \
        * ca.vertcat(0, omega[1], omega[2])
    inertia, dI_dM = inertia_of_mass(mass, q["mass_full"], q["mass_empty"],
                                     q["inertia_full"], q["inertia_empty"])
    return RocketLoads(force_thrust_body=F, force_aero_body=F_A, moment_aero_body=M_A,
                       g_eci=g_eci, inertia=inertia, inertia_rate=-mass_flow * dI_dM,
                       r_exit_body=q["r_exit_body"], thrust=thrust, density=rho,
                       altitude=altitude, p_ambient=p_ambient, v_rel_body=v_rel_body,
                       dynamic_pressure=qbar)


def translational_rate(v_body, omega, C_body_from_eci, mass, F, F_A, g_eci):
    r"""Cornelisse Eqs. (4.2-52), (4.2-55), (4.2-58a-c):

    .. math::
        M\dot u = M(vr - wq) + F_x + Mg_x + X_A,\ \ldots \quad\Longleftrightarrow\quad
        \dot v = -\omega\times v + (F + F_A)/M + A_V g^{(I)}
    """
    return -ca.cross(omega, v_body) + (F + F_A) / mass + C_body_from_eci @ g_eci


def rotational_rate(omega, inertia, inertia_rate, mass_flow, r_e, F, M_A):
    r"""Cornelisse Eqs. (4.2-53), (4.2-56), exact vector form (module text):

    .. math::
        I\dot\omega = -\dot I\omega - \omega\times(I\omega)
        - \dot m\, r_e\times(\omega\times r_e) + r_e\times F + M_A

    (the inertia-rate, gyroscopic, jet-damping, misalignment and aerodynamic moments)."""
    I_omega = inertia * omega
    rhs = (-inertia_rate * omega - ca.cross(omega, I_omega)
           - mass_flow * ca.cross(r_e, ca.cross(omega, r_e)) + ca.cross(r_e, F) + M_A)
    return rhs / inertia


def book_rotational_rates(omega, inertia, inertia_rate, mass_flow, r_e, F, M_A):
    r"""The book's scalar form Cornelisse Eqs. (4.2-58d-f) (second-order asymmetry terms
    dropped; rigid_rocket.md §4h reconstruction note):

    .. math::
        I_{xx}\dot p = -\dot I_{xx}p + qr(I_{yy}-I_{zz}) + \dot m x_e(y_eq + z_er) + L'\\
        I_{yy}\dot q = -\dot I_{yy}q + rp(I_{zz}-I_{xx}) - \dot m x_e(x_eq - y_ep)
        + z_eF_x - x_eF_z + M'\\
        I_{zz}\dot r = -\dot I_{zz}r + pq(I_{xx}-I_{yy}) - \dot m x_e(x_er - z_ep)
        + x_eF_y - y_eF_x + N'
    """
    p_, q_, r_ = omega[0], omega[1], omega[2]
    Ixx, Iyy, Izz = inertia[0], inertia[1], inertia[2]
    xe, ye, ze = r_e[0], r_e[1], r_e[2]
    Fx, Fy, Fz = F[0], F[1], F[2]
    pdot = (-inertia_rate[0] * p_ + q_ * r_ * (Iyy - Izz) + mass_flow * xe * (ye * q_ + ze * r_)
            + M_A[0]) / Ixx
    qdot = (-inertia_rate[1] * q_ + r_ * p_ * (Izz - Ixx) - mass_flow * xe * (xe * q_ - ye * p_)
            + ze * Fx - xe * Fz + M_A[1]) / Iyy
    rdot = (-inertia_rate[2] * r_ + p_ * q_ * (Ixx - Iyy) - mass_flow * xe * (xe * r_ - ze * p_)
            + xe * Fy - ye * Fx + M_A[2]) / Izz
    return ca.vertcat(pdot, qdot, rdot)


def direction_cosine_rate(C_body_from_eci, omega):
    r"""Cornelisse Eqs. (4.3-5), (4.3-6):

    .. math::
        \dot A_V = \begin{bmatrix}0&r&-q\\-r&0&p\\q&-p&0\end{bmatrix}A_V = -[\omega\times]\,A_V
    """
    return -frames.skew(omega) @ C_body_from_eci


def position_rate(C_body_from_eci, v_body):
    r"""Cornelisse Eq. (4.3-9) in column form:
    :math:`[\dot X, \dot Y, \dot Z]^T = A_V^T[u, v, w]^T`."""
    return C_body_from_eci.T @ v_body


def horizon_rate_ned(r_eci, v_eci, omega_earth):
    r"""Angular velocity of the horizontal (NED) frame relative to inertial space, NED
    components (rigid_rocket.md §7 steps 3-4, reconstructed, not in the OCR text):

    .. math::
        \boldsymbol\omega_H^{(H)} = \big((\dot\Lambda+\omega_e)\cos\Phi,\ -\dot\Phi,\
        -(\dot\Lambda+\omega_e)\sin\Phi\big),\quad
        \dot\Phi = V_N/R,\ \dot\Lambda = V_E/(R\cos\Phi)

    with :math:`(V_N, V_E, V_D) = A_H(\mathbf V - \omega_e\mathbf e_Z\times\mathbf R)`. Since
    :math:`\dot\Lambda + \omega_e` is the rate of the inertial longitude, this equals
    :math:`(V^I_E/R,\ -V^I_N/R,\ -V^I_E\tan\Phi/R)` of the inertial velocity."""
    A_H = rframes.C_ned_from_eci(r_eci)
    v_ned = A_H @ (v_eci - ca.cross(ca.vertcat(0, 0, omega_earth), r_eci))
    radius = ca.norm_2(r_eci)
    latitude = ca.asin(r_eci[2] / radius)
    lat_rate = v_ned[0] / radius
    lon_rate = v_ned[1] / (radius * ca.cos(latitude))
    return ca.vertcat((lon_rate + omega_earth) * ca.cos(latitude), -lat_rate,
                      -(lon_rate + omega_earth) * ca.sin(latitude))


def euler_rates(angles, omega_rel):
    r"""Euler-angle rates (yaw, pitch, bank) from the body rate relative to the horizontal
    frame. Cornelisse Eqs. (4.3-25)-(4.3-27):

    .. math::
        \dot\theta = q\cos\phi - r\sin\phi,\quad
        \dot\psi = \frac{q\sin\phi + r\cos\phi}{\cos\theta},\quad
        \dot\phi = p + (q\sin\phi + r\cos\phi)\tan\theta

    The book uses :math:`\boldsymbol\Omega` itself (horizon rotation neglected, (4.3-24)); the
    exact form (rigid_rocket.md §7 implementation note) passes
    ``omega_rel`` :math:`=\boldsymbol\Omega - A_{VH}\boldsymbol\omega_H^{(H)}`. Singular at
    :math:`\cos\theta = 0`."""
    pitch, bank = angles[1], angles[2]
    p_, q_, r_ = omega_rel[0], omega_rel[1], omega_rel[2]
    pitch_rate = q_ * ca.cos(bank) - r_ * ca.sin(bank)
    yaw_rate = (q_ * ca.sin(bank) + r_ * ca.cos(bank)) / ca.cos(pitch)
    bank_rate = p_ + (q_ * ca.sin(bank) + r_ * ca.cos(bank)) * ca.tan(pitch)
    return ca.vertcat(yaw_rate, pitch_rate, bank_rate)


def rocket_xdot(x, u, p, gravity_kind: str = "spherical", attitude: str = "dcm"):
    """The model's right-hand side (module text) and the loads."""
    v_body, omega = x[0:3], x[3:6]
    if attitude == "dcm":
        C = ca.reshape(x[6:15], 3, 3)
        r_eci, mass = x[15:18], x[18]
    else:
        qv = x[6:10]
        C = frames.dcm_from_quat(qv).T
        r_eci, mass = x[10:13], x[13]
    mass_flow, gimbal = u[0], u[1:3]
    ld = loads(v_body, omega, C, r_eci, mass, mass_flow, gimbal, p, gravity_kind)
    F = ld["force_thrust_body"]
    vdot = translational_rate(v_body, omega, C, mass, F, ld["force_aero_body"], ld["g_eci"])
    wdot = rotational_rate(omega, ld["inertia"], ld["inertia_rate"], mass_flow,
                           ld["r_exit_body"], F, ld["moment_aero_body"])
    if attitude == "dcm":
        att_dot = ca.vec(direction_cosine_rate(C, omega))
    else:
        att_dot = frames.quat_kinematics(qv, omega)
    rdot = position_rate(C, v_body)
    return ca.vertcat(vdot, wdot, att_dot, rdot, -mass_flow), ld


def model_name(gravity_kind: str = "spherical", attitude: str = "dcm") -> str:
    """``rocket_rigid`` (spherical, dcm), ``rocket_rigid_quat``, ``rocket_rigid_uniform``,
    ``rocket_rigid_uniform_quat``."""
    name = "rocket_rigid" + ("_uniform" if gravity_kind == "uniform" else "")
    return name + ("_quat" if attitude == "quaternion" else "")


def rigid_rocket_model(gravity_kind: str = "spherical", attitude: str = "dcm"
                       ) -> ModelDescription:
    r"""The rigid variable-mass rocket as a model description (module text).

    ``gravity_kind``: ``"spherical"`` (central field plus J2, J2 = 0 giving the central field
    of (4.2-36)) or ``"uniform"`` (a homogeneous field ``g_uniform_eci``: flat-Earth checks);
    ``attitude``: ``"dcm"`` (the book's nine direction cosines, (4.3-6)) or ``"quaternion"``
    (the alternative, :math:`\dot q = \tfrac12 q\otimes(0,\boldsymbol\omega)`). The DCM model has
    the invariant (4.1-17) (six residuals), the quaternion one :math:`q\cdot q - 1`.

    Source: cornelisse_rigid_rocket_eom_ch4 Eqs. (4.2-52), (4.2-53), (4.2-58a-f), (4.3-6),
    (4.3-9); deviation: exact vector rotational form (module text)."""
    if gravity_kind not in GRAVITY_KINDS or attitude not in ATTITUDES:
        raise ValueError(f"gravity_kind in {GRAVITY_KINDS}, attitude in {ATTITUDES}")
    states = state_blocks(attitude)
    nx = sum(b.size for b in states)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", 3)
    p = ca.SX.sym("p", sum(b.size for b in PARAMETER_BLOCKS))
    xdot, _ = rocket_xdot(x, u, p, gravity_kind, attitude)
    name = model_name(gravity_kind, attitude)
    f = ca.Function(f"rvd_{name}_xdot", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
    xs = ca.SX.sym("x", nx)
    if attitude == "dcm":
        res = rframes.orthogonality_residual(ca.reshape(xs[6:15], 3, 3))
        inv = Invariant("C_body_from_eci_orthogonality",
                        ca.Function(f"rvd_{name}_orthogonality_residual", [xs], [res], ["x"],
                                    ["orthogonality_residual"]),
                        "upper triangle of A_V A_V^T - U (Cornelisse Eq. (4.1-17))")
    else:
        qn = xs[6:10]
        inv = Invariant("q_eci_from_body_norm",
                        ca.Function(f"rvd_{name}_quat_norm_error", [xs], [ca.dot(qn, qn) - 1],
                                    ["x"], ["quat_norm_error"]),
                        "squared norm of q_eci_from_body minus 1")
    return ModelDescription(
        name=name, f=f, states=states, controls=CONTROL_BLOCKS, parameters=PARAMETER_BLOCKS,
        invariants=(inv,),
        source=f"{_SRC} Eqs. (4.2-52), (4.2-53), (4.2-58a-f), (4.3-6), (4.3-9); exact vector "
               "rotational form (second-order asymmetry terms kept); mass as 19th state",
    )


def parameter_vector(values: dict) -> np.ndarray:
    """The numeric ``p`` of :data:`PARAMETER_BLOCKS` from a dict by block name (every block
    given)."""
    from rvd.modeling import pack_blocks

    return pack_blocks(PARAMETER_BLOCKS, values, "rocket parameter")
