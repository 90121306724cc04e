r"""Two-vehicle six-degree-of-freedom set relative to a geodesic LVLH frame.

Source: henderson_1992_nasa_cr185676 §4, Eqs. (4.1)-(4.7), with the state list of Appendix A
(../shared/equations/henderson.md §4, §8): translation of each vehicle's centre of mass in the
LVLH frame of the free-falling geodesic point (o) by the exact difference form (2.9), rotation
by Euler's equations (3.6)/(4.2), quaternion kinematics, and the geodesic point's own inertial
motion (states 27-32).

LVLH is Henderson's: x along V-bar (forward horizontal), y = -orbit normal, z toward the Earth
centre; its :math:`a_o`, :math:`\omega_o`, :math:`\dot\omega_o` come from the geodesic state
through :func:`rvd.dynamics.relative_motion.reference_function`. Vehicle 1 is the chaser,
vehicle 2 the target; ``q_eci_from_body<n>`` maps body-n components into ECI (Henderson
:math:`a_n = R(q_n)`), ``omega_body<n>`` is body n's angular velocity relative to ECI in body-n
axes.

State x (33), in this order (:data:`STATE_NAMES`):

===================  ==  =======  ==============================================================
block                n   unit     meaning
===================  ==  =======  ==============================================================
r_o1_lvlh            3   m        CM of vehicle 1 relative to (o), LVLH (:math:`\bar X_{o1}`)
v_o1_lvlh            3   m/s      its rate in LVLH (:math:`\dot{\bar X}_{o1}`)
q_eci_from_body1     4   1        attitude of vehicle 1, body 1 -> ECI (w, x, y, z)
omega_body1          3   rad/s    body-1 rate relative to ECI, body-1 axes
r_o2_lvlh ...        13           the same four blocks for vehicle 2
r_o_eci, v_o_eci     6   m, m/s   geodesic point (o), ECI (Appendix A states 27-32)
greenwich_angle      1   rad      ECEF = rot3(greenwich_angle) ECI, rate omega_earth
===================  ==  =======  ==============================================================

Control u (12): f_body1 (N: sum of the non-gravitational contact forces on vehicle 1, thrust
included, body-1 axes), n_body1 (N m: applied torque about CM 1, body-1 axes, *excluding* the
gravity-gradient and aerodynamic torques, which the model adds), f_body2, n_body2.

Parameters p (28): mass_1 (kg), inertia_1 (9, kg m^2, column-major), cd_area_1 (m^2, drag
coefficient times reference area; 0 switches drag off), r_cp_1 (m, centre of pressure from the
CM, body-1 axes), then mass_2, inertia_2, cd_area_2, r_cp_2.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping

import casadi as ca
import numpy as np

from rvd import frames
from rvd.constants import OMEGA_EARTH, R_EARTH
from rvd.dynamics import attitude
from rvd.dynamics.atmosphere import ExponentialAtmosphere, default_table, exponential_density
from rvd.errors import InputError
from rvd.gravity import GravityField, load_field
from rvd.integrators import RKG, rk_step_expr
from rvd.modeling import Block, ModelDescription, vector_block

_HENDERSON = "henderson_1992_nasa_cr185676"
_SOURCE = (f"{_HENDERSON} Eqs. (4.1)-(4.7), (2.9) explicit, (3.6); Appendix A states 1-32. "
           "Deviations: Greenwich angle state, air-relative drag per vehicle with an "
           "exponential atmosphere, gravity-gradient and aerodynamic torques, quaternion "
           "norm-keeping term (Not in report)")

#: Default gain of the quaternion norm-keeping term [1/s] (:func:`rvd.dynamics.attitude.quat_rate`).
DEFAULT_QUAT_NORM_GAIN = attitude.DEFAULT_QUAT_NORM_GAIN

#: The Greenwich-angle state, as :data:`rvd.dynamics.relative_motion.GREENWICH_BLOCK` (equal to
#: it; written here so that importing this module, as the registry's listing does, does not
#: import the relative-motion module).
GREENWICH_BLOCK = Block("greenwich_angle", 1, "rad", 1.0,
                        "Greenwich angle: ECEF = rot3(greenwich_angle) ECI")

#: Fields with registered 6-DOF Functions and models.
FIELDS = ("point_mass", "j2")
VEHICLES = (1, 2)


def _vehicle_state_blocks(n: int) -> tuple[Block, ...]:
    return (
        vector_block(f"r_o{n}_lvlh", "m", 1e3, f"vehicle {n} CM relative to the geodesic point, "
                     "LVLH"),
        vector_block(f"v_o{n}_lvlh", "m/s", 1.0, f"vehicle {n} CM velocity, rate in LVLH"),
        Block(f"q_eci_from_body{n}", 4, "1", 1.0, f"attitude quaternion body {n} -> ECI "
              "(Hamilton, scalar first)", attitude.QUATERNION_COMPONENTS),
        vector_block(f"omega_body{n}", "rad/s", 1e-2, f"body-{n} angular velocity relative to "
                     f"ECI, body-{n} axes"),
    )


def _state_blocks(radius: float, speed: float) -> tuple[Block, ...]:
    """All 33 states; ``radius`` and ``speed`` scale the geodesic point's blocks."""
    return (
        *_vehicle_state_blocks(1),
        *_vehicle_state_blocks(2),
        vector_block("r_o_eci", "m", radius, "geodesic point (o) position, ECI"),
        vector_block("v_o_eci", "m/s", speed, "geodesic point (o) velocity, ECI"),
        GREENWICH_BLOCK,
    )


def _vehicle_control_blocks(n: int) -> tuple[Block, ...]:
    return (
        vector_block(f"f_body{n}", "N", 10.0, f"contact force on vehicle {n} (thrust included), "
                     f"body-{n} axes"),
        vector_block(f"n_body{n}", "N m", 1.0, f"applied torque about CM {n} (no gravity-gradient "
                     f"or aerodynamic torque), body-{n} axes"),
    )


def _vehicle_parameter_blocks(n: int) -> tuple[Block, ...]:
    return (
        Block(f"mass_{n}", 1, "kg", 1e4, f"mass of vehicle {n}"),
        Block(f"inertia_{n}", 9, "kg m^2", 1e4, f"inertia of vehicle {n} about its CM, body-{n} "
              "axes, column-major", attitude.MATRIX_COMPONENTS),
        Block(f"cd_area_{n}", 1, "m^2", 10.0, f"drag coefficient times reference area of vehicle "
              f"{n} (0: no drag)"),
        vector_block(f"r_cp_{n}", "m", 1.0, f"centre of pressure of vehicle {n} from its CM, "
                     f"body-{n} axes"),
    )


#: Blocks of x (geodesic-point scales for the Earth; :func:`sixdof_model` uses the field's).
STATE_BLOCKS = _state_blocks(R_EARTH, 7.5e3)  # 7.5 km/s: a typical LEO speed
CONTROL_BLOCKS = (*_vehicle_control_blocks(1), *_vehicle_control_blocks(2))
PARAMETER_BLOCKS = (*_vehicle_parameter_blocks(1), *_vehicle_parameter_blocks(2))

STATE_NAMES = tuple(lbl for b in STATE_BLOCKS for lbl in b.labels)
STATE_UNITS = tuple(b.unit for b in STATE_BLOCKS for _ in range(b.size))
CONTROL_NAMES = tuple(lbl for b in CONTROL_BLOCKS for lbl in b.labels)
CONTROL_UNITS = tuple(b.unit for b in CONTROL_BLOCKS for _ in range(b.size))
PARAMETER_NAMES = tuple(lbl for b in PARAMETER_BLOCKS for lbl in b.labels)
PARAMETER_UNITS = tuple(b.unit for b in PARAMETER_BLOCKS for _ in range(b.size))

NX = sum(b.size for b in STATE_BLOCKS)
NU = sum(b.size for b in CONTROL_BLOCKS)
NP = sum(b.size for b in PARAMETER_BLOCKS)


def _offsets(blocks) -> dict[str, slice]:
    out, start = {}, 0
    for b in blocks:
        out[b.name] = slice(start, start + b.size)
        start += b.size
    return out


#: Slices of x, u and p by block name (the same for every field).
STATE_SLICES = _offsets(STATE_BLOCKS)
CONTROL_SLICES = _offsets(CONTROL_BLOCKS)
PARAMETER_SLICES = _offsets(PARAMETER_BLOCKS)


# --------------------------------------------------------------------------------------------
# Equation functions
# --------------------------------------------------------------------------------------------


def air_relative_velocity(r_eci, v_eci, omega_earth):
    r"""Velocity relative to an atmosphere co-rotating with the Earth, ECI components.

    Source: henderson_1992_nasa_cr185676 Eq. (4.7) (:math:`\bar U_{REL}`, :math:`V_R`); the
    rotating atmosphere is "Where the report is silent" in ../shared/equations/henderson.md §4.

    .. math:: V_{rel} = V - \omega_E\times X,\qquad \omega_E = (0, 0, \omega_E)^T
    """
    spin = ca.vertcat(0, 0, omega_earth)
    return ca.vertcat(v_eci[0], v_eci[1], v_eci[2]) - ca.cross(spin, ca.vertcat(
        r_eci[0], r_eci[1], r_eci[2]))


def drag_force(v_air, rho, cd_area):
    r"""Drag force (any frame: it is along ``v_air``, in that frame's components).

    Source: henderson_1992_nasa_cr185676 Eqs. (4.3), (4.6) with :math:`\bar U_{REL}` along the
    air-relative velocity (henderson.md §4 "Where the report is silent"); SI form
    :math:`g_0 B_n \mathcal W_n = C_{Dn} S_n`.

    .. math::
        F_D = -C_D S\,\bar q\,\bar U_{REL},\qquad \bar q = \tfrac12\rho V_R^2,\quad
        \bar U_{REL} = V_{rel}/V_R\qquad\Rightarrow\qquad
        F_D = -\tfrac12\rho\,C_DS\,V_R\,V_{rel}
    """
    v_air = ca.vertcat(v_air[0], v_air[1], v_air[2])
    return -0.5 * rho * cd_area * ca.norm_2(v_air) * v_air


def vehicle_xdot(x_on_lvlh, q_eci_from_body, omega_body, f_body, n_body, mass, inertia,
                 cd_area, r_cp_body, r_n_eci, v_n_eci, g_n_eci, g_o_eci, C_eci_from_lvlh,
                 omega_lvlh, omegadot_lvlh, rho, mu, omega_earth, quat_gain):
    r"""State rate of one vehicle (13: r, v in LVLH, quaternion, body rate).

    Source: henderson_1992_nasa_cr185676 Eqs. (4.1)-(4.2) with (4.3)-(4.7) (drag), (2.9) explicit
    (:math:`\bar A_{In}` in its exact difference form), (3.6)-(3.7) (torques) and Appendix A
    states 1-13. Deviations (Not in report): drag on the air-relative velocity with this
    vehicle's own density, torques :math:`\bar N_G` and :math:`\bar N_A` modelled, norm-keeping
    quaternion term.

    The caller supplies the vehicle's inertial state ``r_n_eci, v_n_eci``
    (:math:`X_n = X_o + a_o\bar X_{on}`, :math:`V_n = V_o + a_o(\dot{\bar X}_{on} + W\bar X_{on})`),
    the gravity ``g_n_eci`` = :math:`G(X_n)` and ``g_o_eci`` = :math:`G(X_o)`, the LVLH quantities
    :math:`a_o, \omega_o, \dot\omega_o` and the density ``rho`` at the vehicle.

    .. math::
        a_n = R(q_n/|q_n|),\qquad b_n = a_o^Ta_n,\qquad
        F_D = -\tfrac12\rho\,C_DS\,V_R\,(V_n - \omega_E\times X_n)

        \ddot{\bar X}_{on} = \frac{b_n\bar f_n + a_o^TF_D}{m_n}
            + a_o^T\big[G(X_n) - G(X_o)\big] - (W_oW_o + \dot W_o)\bar X_{on}
            - 2W_o\dot{\bar X}_{on}

        \bar N_n = \bar n_n + \frac{3\mu}{R^5}\bar r_b\times(I_n\bar r_b)
            + \bar r_{cp}\times(a_n^TF_D),\qquad \bar r_b = a_n^TX_n

        \dot{\bar\omega}_n = J_n(\bar N_n - W_nI_n\bar\omega_n),\qquad
        \dot q_n = \tfrac12 q_n\otimes(0,\bar\omega_n) + k(1 - q_n\cdot q_n)q_n

    The rotation matrix uses :math:`q/|q|`, so a norm error within a step scales no force.
    """
    from rvd.dynamics.relative_motion import exact_xdot

    q = ca.vertcat(q_eci_from_body[0], q_eci_from_body[1], q_eci_from_body[2],
                   q_eci_from_body[3])
    C_eci_from_body = frames.dcm_from_quat(q / ca.norm_2(q))  # a_n
    C_lvlh_from_body = C_eci_from_lvlh.T @ C_eci_from_body  # b_n
    f_drag_eci = drag_force(air_relative_velocity(r_n_eci, v_n_eci, omega_earth), rho, cd_area)
    accel_lvlh = (C_lvlh_from_body @ f_body + C_eci_from_lvlh.T @ f_drag_eci) / mass
    translation = exact_xdot(x_on_lvlh, accel_lvlh, C_eci_from_lvlh, omega_lvlh, omegadot_lvlh,
                             g_n_eci, g_o_eci)
    torque = (n_body
              + attitude.gravity_gradient_torque(C_eci_from_body.T @ r_n_eci, inertia, mu)
              + attitude.aero_torque(r_cp_body, C_eci_from_body.T @ f_drag_eci))
    return ca.vertcat(translation,
                      attitude.quat_rate(q, omega_body, quat_gain),
                      attitude.euler_omegadot(omega_body, inertia, torque))


# --------------------------------------------------------------------------------------------
# Named Functions
# --------------------------------------------------------------------------------------------


def _split(vec, slices: Mapping[str, slice]) -> dict:
    return {name: vec[sl] for name, sl in slices.items()}


def _sixdof_expr(field: GravityField, table: ExponentialAtmosphere, omega_earth: float,
                 quat_gain: float, reference_radius: float, x, u, p):
    from rvd.dynamics.relative_motion import inertial_from_lvlh, reference_function

    xs, us, ps = _split(x, STATE_SLICES), _split(u, CONTROL_SLICES), _split(p, PARAMETER_SLICES)
    theta = xs["greenwich_angle"]
    x_o = ca.vertcat(xs["r_o_eci"], xs["v_o_eci"])
    C, omega, omega_dot, g_o = reference_function(field, omega_earth)(x_o, theta)[0:4]
    gravity_eci = field.eci_function()
    parts = []
    for n in VEHICLES:
        x_on = ca.vertcat(xs[f"r_o{n}_lvlh"], xs[f"v_o{n}_lvlh"])
        x_n = inertial_from_lvlh(x_on, x_o, C, omega)
        r_n, v_n = x_n[0:3], x_n[3:6]
        g_n = gravity_eci(r_n, theta)[0]
        rho = exponential_density(ca.norm_2(r_n) - reference_radius, table)
        parts.append(vehicle_xdot(
            x_on, xs[f"q_eci_from_body{n}"], xs[f"omega_body{n}"], us[f"f_body{n}"],
            us[f"n_body{n}"], ps[f"mass_{n}"], ca.reshape(ps[f"inertia_{n}"], 3, 3),
            ps[f"cd_area_{n}"], ps[f"r_cp_{n}"], r_n, v_n, g_n, g_o, C, omega, omega_dot, rho,
            field.mu, omega_earth, quat_gain))
    return ca.vertcat(*parts, xs["v_o_eci"], g_o, omega_earth)


def sixdof_function(field: GravityField, atmosphere_table: ExponentialAtmosphere,
                    omega_earth: float = OMEGA_EARTH,
                    quat_gain: float = DEFAULT_QUAT_NORM_GAIN,
                    reference_radius: float | None = None) -> ca.Function:
    r"""``rvd_sixdof_<field>_xdot``: the two-vehicle 6-DOF set, f(x, u, p) -> xdot (33).

    Source: henderson_1992_nasa_cr185676 Eqs. (4.1)-(4.7), (2.9), (3.6), Appendix A states
    1-32 (see :func:`vehicle_xdot` for each vehicle and the module docstring for the blocks).

    .. math::
        \dot x = \big(\text{vehicle}_1,\ \text{vehicle}_2,\ V_o,\ G(X_o),\ \omega_E\big)

    ``atmosphere_table``: :func:`rvd.dynamics.atmosphere.load_exponential_table`;
    ``reference_radius`` [m] for the altitude :math:`|X_n| - R_e` (default ``field.radius``);
    ``omega_earth`` [rad/s] rotates the atmosphere and advances the Greenwich angle;
    ``quat_gain`` [1/s] is the norm-keeping gain. Built in SX.
    """
    radius = field.radius if reference_radius is None else float(reference_radius)
    x = ca.SX.sym("x", NX)
    u = ca.SX.sym("u", NU)
    p = ca.SX.sym("p", NP)
    xdot = _sixdof_expr(field, atmosphere_table, omega_earth, quat_gain, radius, x, u, p)
    # cse: common subexpressions merged once more (the two vehicles share the LVLH quantities;
    # ~10 % fewer instructions)
    return ca.Function(f"rvd_sixdof_{field.c_name}_xdot", [x, u, p], [xdot], ["x", "u", "p"],
                       ["xdot"], {"cse": True})


def renormalize_quaternions(x):
    r"""``x`` (33) with both quaternion blocks divided by their norms (SX, MX, DM alike).

    Source: henderson_1992_nasa_cr185676 Appendix A (renormalization after each step,
    ../shared/equations/henderson.md §8).

    .. math:: q_n \leftarrow q_n / |q_n|,\qquad n = 1, 2
    """
    parts = []
    for b in STATE_BLOCKS:
        block = x[STATE_SLICES[b.name]]
        parts.append(block / ca.norm_2(block) if b.name.startswith("q_eci_from_body") else block)
    return ca.vertcat(*parts)


def sixdof_rkg_step_function(field: GravityField, atmosphere_table: ExponentialAtmosphere,
                             omega_earth: float = OMEGA_EARTH,
                             quat_gain: float = DEFAULT_QUAT_NORM_GAIN,
                             reference_radius: float | None = None,
                             f: ca.Function | None = None) -> ca.Function:
    r"""``rvd_sixdof_<field>_rkg_step``: one Runge-Kutta-Gill step of :func:`sixdof_function`,
    then both quaternions renormalized; inputs x0, u, p, h [s], output xf.

    Source: henderson_1992_nasa_cr185676 Appendix A (RKG; renormalization after each step,
    ../shared/equations/henderson.md §8).

    .. math::
        x^* = \Phi_{RKG}(x_0, u, p, h),\qquad
        x_f = x^*\ \text{with}\ q_n \leftarrow q^*_n/|q^*_n|

    ``f`` (optional) is the xdot Function to step, e.g. a model's ``f`` (default: built from
    the other arguments).
    """
    f = sixdof_function(field, atmosphere_table, omega_earth, quat_gain, reference_radius) \
        if f is None else f
    x0 = ca.SX.sym("x0", NX)
    u = ca.SX.sym("u", NU)
    p = ca.SX.sym("p", NP)
    h = ca.SX.sym("h")
    xf = renormalize_quaternions(rk_step_expr(f, x0, u, p, h, RKG))
    return ca.Function(f"rvd_sixdof_{field.c_name}_rkg_step", [x0, u, p, h], [xf],
                       ["x0", "u", "p", "h"], ["xf"], {"cse": True})


def sixdof_model(field: GravityField, atmosphere_table: ExponentialAtmosphere | None = None,
                 omega_earth: float = OMEGA_EARTH, quat_gain: float = DEFAULT_QUAT_NORM_GAIN,
                 reference_radius: float | None = None) -> ModelDescription:
    r"""The 6-DOF set :func:`sixdof_function` as a model description ``sixdof_<field>``, with
    the invariants ``q_eci_from_body1_norm`` and ``q_eci_from_body2_norm`` (:math:`q\cdot q-1`).
    ``atmosphere_table`` defaults to the shipped Vallado table.

    Source: henderson_1992_nasa_cr185676 Eqs. (4.1)-(4.7), (2.9), (3.6); Appendix A states 1-32.
    Deviation: Greenwich angle state (Not in report).

    .. math::
        \dot x = \big(\dot{\bar X}_{o1}, \ddot{\bar X}_{o1}, \dot q_1, \dot{\bar\omega}_1,
        \dot{\bar X}_{o2}, \ddot{\bar X}_{o2}, \dot q_2, \dot{\bar\omega}_2,
        V_o, G(X_o), \omega_E\big)
    """
    table = default_table() if atmosphere_table is None else atmosphere_table
    invariants = tuple(
        attitude.quat_norm_invariant(f"q_eci_from_body{n}_norm",
                                     STATE_SLICES[f"q_eci_from_body{n}"], NX,
                                     f"rvd_sixdof_{field.c_name}_quat{n}_norm_error")
        for n in VEHICLES)
    return ModelDescription(
        name=f"sixdof_{field.c_name}",
        f=sixdof_function(field, table, omega_earth, quat_gain, reference_radius),
        states=_state_blocks(field.radius, math.sqrt(field.mu / field.radius)),
        controls=CONTROL_BLOCKS,
        parameters=PARAMETER_BLOCKS,
        invariants=invariants,
        source=_SOURCE,
    )


# --------------------------------------------------------------------------------------------
# Numeric helpers
# --------------------------------------------------------------------------------------------

_STATE_DEFAULTS = {"q_eci_from_body1": (1.0, 0.0, 0.0, 0.0),
                   "q_eci_from_body2": (1.0, 0.0, 0.0, 0.0), "greenwich_angle": 0.0}
_REQUIRED_STATES = ("r_o_eci", "v_o_eci")
_REQUIRED_PARAMETERS = ("mass_1", "inertia_1", "mass_2", "inertia_2")


def _pack(blocks, values: Mapping[str, object], defaults: Mapping[str, object],
          required: tuple[str, ...], what: str) -> np.ndarray:
    values = dict(values)
    unknown = sorted(set(values) - {b.name for b in blocks})
    if unknown:
        raise InputError(f"6-DOF {what}: no block(s) {unknown}; blocks: "
                         f"{[b.name for b in blocks]}")
    parts = []
    for b in blocks:
        if b.name in values:
            value = values[b.name]
        elif b.name in required:
            raise InputError(f"6-DOF {what}: block {b.name!r} must be given")
        else:
            value = defaults.get(b.name, 0.0)
        arr = np.broadcast_to(np.asarray(value, float).reshape(-1, order="F"),
                              (b.size,)) if np.size(value) in (1, b.size) else None
        if arr is None:
            raise InputError(f"6-DOF {what}: block {b.name!r} has {b.size} components, got "
                             f"{np.size(value)}")
        parts.append(np.array(arr, float))
    out = np.concatenate(parts)
    if not np.all(np.isfinite(out)):
        raise InputError(f"6-DOF {what}: values must be finite")
    return out


def initial_state(values: Mapping[str, object], normalize: bool = True) -> np.ndarray:
    """The numeric 33-state from blocks by name (:data:`STATE_BLOCKS`).

    ``r_o_eci`` and ``v_o_eci`` are required; the others default to zero, the quaternions to
    the identity (1, 0, 0, 0). A 3x3 matrix or a scalar broadcasts where it fits. With
    ``normalize`` the quaternions are divided by their norms. Raises
    :class:`rvd.errors.InputError` for an unknown block, a wrong size or a non-finite value.
    """
    x = _pack(STATE_BLOCKS, values, _STATE_DEFAULTS, _REQUIRED_STATES, "initial state")
    if normalize:
        for n in VEHICLES:
            sl = STATE_SLICES[f"q_eci_from_body{n}"]
            norm = np.linalg.norm(x[sl])
            if norm == 0.0:
                raise InputError(f"6-DOF initial state: q_eci_from_body{n} is zero")
            x[sl] /= norm
    return x


def parameter_vector(values: Mapping[str, object]) -> np.ndarray:
    """The numeric 28-parameter vector from blocks by name (:data:`PARAMETER_BLOCKS`):
    ``mass_<n>`` and ``inertia_<n>`` (3x3 or 9, column-major) required, ``cd_area_<n>`` and
    ``r_cp_<n>`` default to zero (no drag, no aerodynamic torque)."""
    p = _pack(PARAMETER_BLOCKS, values, {}, _REQUIRED_PARAMETERS, "parameters")
    for n in VEHICLES:
        if p[PARAMETER_SLICES[f"mass_{n}"]][0] <= 0:
            raise InputError(f"6-DOF parameters: mass_{n} must be positive")
    return p


def control_vector(values: Mapping[str, object] | None = None) -> np.ndarray:
    """The numeric 12-control vector from blocks by name (:data:`CONTROL_BLOCKS`), zero
    where not given."""
    return _pack(CONTROL_BLOCKS, values or {}, {}, (), "controls")


# --------------------------------------------------------------------------------------------
# Registry hooks (rvd.registry wires these in)
# --------------------------------------------------------------------------------------------


@functools.cache
def _default_model(field_name: str) -> ModelDescription:
    return sixdof_model(load_field(field_name), default_table())


@functools.cache
def _default_step(field_name: str) -> ca.Function:
    return sixdof_rkg_step_function(load_field(field_name), default_table(),
                                    f=_default_model(field_name).f)


def registry_models() -> dict[str, Callable[[], ModelDescription]]:
    """Model name -> zero-argument builder (cached: the same object on every call)."""
    return {f"sixdof_{name}": functools.partial(_default_model, name) for name in FIELDS}


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function of this
    module, for the fields :data:`FIELDS` (placeholder inputs x, u, p, xdot, x0, xf take their
    units from ``model_name``)."""
    out: list[tuple] = []
    for name in FIELDS:
        model_name = f"sixdof_{name}"
        out.append((f"rvd_sixdof_{name}_xdot",
                    functools.partial(lambda f: _default_model(f).f, name),
                    f"two-vehicle 6-DOF set about a geodesic LVLH frame in {name} gravity, "
                    f"f(x, u, p) (model {model_name})", _SOURCE, model_name, {}))
        out.append((f"rvd_sixdof_{name}_rkg_step", functools.partial(_default_step, name),
                    f"one Runge-Kutta-Gill step of rvd_sixdof_{name}_xdot, quaternions "
                    "renormalized after the step",
                    f"{_HENDERSON} Appendix A (RKG, renormalization: henderson.md §8)",
                    model_name, {"h": "s"}))
        for n in VEHICLES:
            out.append((f"rvd_sixdof_{name}_quat{n}_norm_error",
                        functools.partial(lambda f, i: _default_model(f).invariants[i].function,
                                          name, n - 1),
                        f"invariant of model {model_name}: q_eci_from_body{n}.q - 1",
                        f"{_HENDERSON} Appendix A (unit quaternion)", model_name,
                        {"quat_norm_error": "1"}))
    return out
