r"""Rigid-body rotational dynamics: Euler's equations, quaternion kinematics, torque models.

Source: henderson_1992_nasa_cr185676 §3, Eqs. (3.1)-(3.8) (../shared/equations/henderson.md §3),
with the quaternion state of Appendix A (states 7-10, formula "Not in report", henderson.md §8)
and the torque models the report names but defers (gravity gradient, thrusters, aerodynamics:
"Not in report", henderson.md §3 "Torque models").

Conventions (rvd.frames): the attitude state is ``q_eci_from_body``, a Hamilton quaternion,
scalar first, mapping body components into inertial ones (Henderson :math:`a_i = R(q_i)`);
``omega_body_eci_body`` is the angular velocity of the body relative to inertial space, in
body axes (Henderson :math:`\bar\omega`). All torques are about the centre of mass, body
axes, N m; the inertia matrix ``inertia`` is the 3x3 body-axis inertia about the centre of
mass (kg m^2), constant (Henderson ignores propellant use).

Every equation function is a pure function of CasADi values (SX, MX, DM alike); each has a
named ``casadi.Function`` beside it. :func:`rigid_body_model` is the torque-free-plus-applied-
torque body as a :class:`rvd.modeling.ModelDescription` (``rigid_body``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import casadi as ca

from rvd import frames
from rvd.modeling import Block, Invariant, ModelDescription, vector_block

_HENDERSON = "henderson_1992_nasa_cr185676"

#: Default gain of the quaternion norm-keeping term of :func:`quat_rate` [1/s]. The norm error
#: :math:`e = q\cdot q - 1` then decays as :math:`\dot e \approx -2k e`, time constant
#: :math:`1/(2k)` = 50 s, while the explicit RK4/RKG step stays stable on that mode for steps up
#: to :math:`2.78/(2k)` ~ 139 s (the real-axis stability limit of a 4-stage 4th-order method),
#: well above any step that resolves a rotation. The term is radial (along ``q``), so it leaves
#: the represented rotation unchanged.
DEFAULT_QUAT_NORM_GAIN = 0.01

#: Column-major component labels of a 3x3 matrix stored as a 9-vector (``xx, yx, zx, xy ...``).
MATRIX_COMPONENTS = tuple(f"{row}{col}" for col in "xyz" for row in "xyz")
#: Components of a scalar-first quaternion.
QUATERNION_COMPONENTS = ("w", "x", "y", "z")

STATE_BLOCKS = (
    Block("q_eci_from_body", 4, "1", 1.0,
          "attitude quaternion body -> ECI (Hamilton, scalar first)", QUATERNION_COMPONENTS),
    vector_block("omega_body_eci_body", "rad/s", 1e-2,
                 "body angular velocity relative to ECI, body axes"),
)
CONTROL_BLOCKS = (
    vector_block("torque_body", "N m", 1.0, "applied torque about the centre of mass, body axes"),
)
PARAMETER_BLOCKS = (
    Block("inertia_body", 9, "kg m^2", 1e3,
          "inertia matrix about the centre of mass, body axes, column-major", MATRIX_COMPONENTS),
)

STATE_NAMES = tuple(lbl for b in STATE_BLOCKS for lbl in b.labels)
STATE_UNITS = tuple(b.unit for b in STATE_BLOCKS for _ in range(b.size))
CONTROL_NAMES = tuple(lbl for b in CONTROL_BLOCKS for lbl in b.labels)
CONTROL_UNITS = tuple(b.unit for b in CONTROL_BLOCKS for _ in range(b.size))


# --------------------------------------------------------------------------------------------
# Equation functions
# --------------------------------------------------------------------------------------------


def _vec3(v):
    return ca.vertcat(v[0], v[1], v[2])


def inertia_inverse(inertia):
    r"""Closed-form inverse :math:`J = I^{-1}` of a 3x3 matrix (adjugate over determinant).

    Source: henderson_1992_nasa_cr185676 Eq. (3.6) (:math:`J = I^{-1}`); the inverse by
    cofactors is standard linear algebra.

    .. math::
        J = \frac{\operatorname{adj} I}{\det I},\qquad
        (\operatorname{adj} I)_{ij} = (-1)^{i+j} M_{ji},\qquad
        \det I = I_{11}(\operatorname{adj} I)_{11} + I_{12}(\operatorname{adj} I)_{21}
                 + I_{13}(\operatorname{adj} I)_{31}

    (:math:`M_{ji}` the minor of element :math:`(j, i)`). Only products and one division, so
    the expression stays small in SX (no symbolic LU).
    """
    a, b, c = inertia[0, 0], inertia[0, 1], inertia[0, 2]
    d, e, f = inertia[1, 0], inertia[1, 1], inertia[1, 2]
    g, h, i = inertia[2, 0], inertia[2, 1], inertia[2, 2]
    adj = ca.vertcat(
        ca.horzcat(e * i - f * h, c * h - b * i, b * f - c * e),
        ca.horzcat(f * g - d * i, a * i - c * g, c * d - a * f),
        ca.horzcat(d * h - e * g, b * g - a * h, a * e - b * d),
    )
    det = a * adj[0, 0] + b * adj[1, 0] + c * adj[2, 0]
    return adj / det


def euler_omegadot(omega_body, inertia, torque_body):
    r"""Euler's equations solved for the body angular acceleration.

    Source: henderson_1992_nasa_cr185676 Eq. (3.6), from (3.5) (rebuilt in
    ../shared/equations/henderson.md §3 from (3.4)); :math:`-W I\bar\omega` is the gyroscopic
    ("inertial") torque :math:`\bar N_I` of (3.8).

    .. math::
        \dot{\bar\omega} = J\big(\bar N - W I\bar\omega\big),\qquad
        W = [\bar\omega]_\times,\quad J = I^{-1}
    """
    omega = _vec3(omega_body)
    torque = _vec3(torque_body)
    gyroscopic = ca.cross(omega, inertia @ omega)  # W I w
    return inertia_inverse(inertia) @ (torque - gyroscopic)


def gravity_gradient_torque(r_body, inertia, mu):
    r"""Gravity-gradient torque of a central field on a rigid body, about its centre of mass.

    Source: henderson_1992_nasa_cr185676 Eq. (3.7) (:math:`\bar N_G`, named there); the model is
    "Not in report" (../shared/equations/henderson.md §3 "Torque models"). ``r_body`` is the
    centre of mass from the planet centre in body axes, :math:`\bar r_b = a_n^T X_n`.

    .. math::
        \bar N_G = \frac{3\mu}{R^5}\,\bar r_b\times(I\bar r_b),\qquad R = |\bar r_b|

    Deviation: the point-mass gradient only (the J2 part of the gradient changes the torque
    by ~1e-3 relative in LEO).
    """
    r = _vec3(r_body)
    big_r = ca.norm_2(r)
    return 3 * mu / big_r**5 * ca.cross(r, inertia @ r)


def thruster_wrench(positions_body, directions_body, thrusts):
    r"""Resultant force and torque (about the centre of mass) of ``K`` thrusters.

    Source: henderson_1992_nasa_cr185676 Eq. (3.7) (:math:`\bar N_T`, named there); the sum is
    "Not in report" (../shared/equations/henderson.md §3 "Torque models").

    ``positions_body`` (3, K): thruster (force application) points from the centre of mass,
    body axes [m]; ``directions_body`` (3, K): unit direction of the force *on the vehicle*
    (opposite to the exhaust); ``thrusts`` (K,): thrust magnitudes [N].

    .. math::
        \bar f_k = s_k\,\hat d_k,\qquad
        \bar F = \sum_k \bar f_k = D\,s,\qquad
        \bar N_T = \sum_k \bar p_k\times\bar f_k

    Returns ``(force_body, torque_body)``, each (3, 1).
    """
    P = positions_body
    D = directions_body
    s = ca.vec(thrusts)  # (K, 1) whatever the input's orientation
    force = D @ s
    # column k of ca.cross (columns as vectors, also for K = 3) is p_k x d_k
    return force, ca.cross(P, D) @ s


def aero_torque(r_cp_body, force_aero_body):
    r"""Aerodynamic torque about the centre of mass of a force acting at the centre of pressure.

    Source: henderson_1992_nasa_cr185676 Eq. (3.7) (:math:`\bar N_A`, named there); the model is
    "Not in report". ``r_cp_body``: centre of pressure from the centre of mass, body axes [m].

    .. math:: \bar N_A = \bar r_{cp}\times\bar F_A
    """
    return ca.cross(_vec3(r_cp_body), _vec3(force_aero_body))


def quat_rate(q, omega_body, gain):
    r"""Quaternion rate with a norm-keeping correction term.

    Source: henderson_1992_nasa_cr185676 Appendix A states 7-10 (kinematics "Not in report",
    ../shared/equations/henderson.md §8). Deviation: the radial term with ``gain`` (Not in
    report) pulls :math:`|q|` back to 1; ``gain = 0`` is the pure kinematics.

    .. math::
        \dot q = \tfrac12\, q\otimes(0, \bar\omega) + k\,(1 - q\cdot q)\,q

    The kinematic part is tangent to the sphere (:math:`q\cdot\dot q = 0` exactly), so the norm
    error :math:`e = q\cdot q - 1` obeys :math:`\dot e = -2k(1 + e)e`: it decays for
    :math:`k > 0`. The correction is along ``q``, so the rotation ``q/|q|`` represents is not
    affected. A fixed-step Runge-Kutta(-Gill) step does not preserve :math:`|q| = 1`; the
    simulator (and :func:`rvd.dynamics.sixdof.sixdof_rkg_step_function`) also renormalizes
    after each step, the gain keeps variable-step and collocation solutions on the sphere.
    ``gain`` [1/s]: see :data:`DEFAULT_QUAT_NORM_GAIN` for the stability bound on the step.
    """
    q = ca.vertcat(q[0], q[1], q[2], q[3])
    return frames.quat_kinematics(q, omega_body) + gain * (1 - ca.dot(q, q)) * q


def rigid_body_xdot(x, torque_body, inertia, gain):
    r"""Rigid body: quaternion kinematics and Euler's equations.

    Source: henderson_1992_nasa_cr185676 Eq. (3.6) and Appendix A states 7-13 (quaternion
    kinematics "Not in report", ../shared/equations/henderson.md §8); norm-keeping term of
    :func:`quat_rate` (Deviation, Not in report).

    ``x = (q_eci_from_body (4), omega_body_eci_body (3))``.

    .. math::
        \dot q = \tfrac12\, q\otimes(0, \bar\omega) + k(1 - q\cdot q)\,q,\qquad
        \dot{\bar\omega} = J\big(\bar N - W I\bar\omega\big)
    """
    q = x[0:4]
    omega = x[4:7]
    return ca.vertcat(quat_rate(q, omega, gain), euler_omegadot(omega, inertia, torque_body))


# --------------------------------------------------------------------------------------------
# Named Functions
# --------------------------------------------------------------------------------------------


def euler_function(sym=ca.SX) -> ca.Function:
    """``rvd_euler_omegadot``: (omega_body_eci_body, inertia_body (3x3), torque_body) ->
    omegadot_body_eci_body; Henderson (3.6)."""
    omega = sym.sym("omega_body_eci_body", 3)
    inertia = sym.sym("inertia_body", 3, 3)
    torque = sym.sym("torque_body", 3)
    return ca.Function("rvd_euler_omegadot", [omega, inertia, torque],
                       [euler_omegadot(omega, inertia, torque)],
                       ["omega_body_eci_body", "inertia_body", "torque_body"],
                       ["omegadot_body_eci_body"])


def gravity_gradient_function(sym=ca.SX) -> ca.Function:
    """``rvd_gravity_gradient_torque``: (r_cm_body, inertia_body (3x3), mu) -> torque_gg_body;
    Henderson (3.7) N_G, model of henderson.md §3."""
    r = sym.sym("r_cm_body", 3)
    inertia = sym.sym("inertia_body", 3, 3)
    mu = sym.sym("mu")
    return ca.Function("rvd_gravity_gradient_torque", [r, inertia, mu],
                       [gravity_gradient_torque(r, inertia, mu)],
                       ["r_cm_body", "inertia_body", "mu"], ["torque_gg_body"])


def quat_rate_function(sym=ca.SX) -> ca.Function:
    """``rvd_quat_qdot``: (q_eci_from_body, omega_body_eci_body, quat_norm_gain) ->
    qdot_eci_from_body; :func:`quat_rate`."""
    q = sym.sym("q_eci_from_body", 4)
    omega = sym.sym("omega_body_eci_body", 3)
    gain = sym.sym("quat_norm_gain")
    return ca.Function("rvd_quat_qdot", [q, omega, gain], [quat_rate(q, omega, gain)],
                       ["q_eci_from_body", "omega_body_eci_body", "quat_norm_gain"],
                       ["qdot_eci_from_body"])


def thruster_wrench_function(n_thrusters: int, sym=ca.SX) -> ca.Function:
    """``rvd_thruster_wrench_<K>``: (positions_body (3xK), directions_body (3xK), thrusts (K))
    -> (force_body, torque_body); :func:`thruster_wrench`. Built per thruster count, so it is
    not in :func:`registry_entries` (a vehicle's thruster set fixes K)."""
    k = int(n_thrusters)
    P = sym.sym("positions_body", 3, k)
    D = sym.sym("directions_body", 3, k)
    s = sym.sym("thrusts", k)
    force, torque = thruster_wrench(P, D, s)
    return ca.Function(f"rvd_thruster_wrench_{k}", [P, D, s], [force, torque],
                       ["positions_body", "directions_body", "thrusts"],
                       ["force_body", "torque_body"])


def rigid_body_function(quat_gain: float = DEFAULT_QUAT_NORM_GAIN) -> ca.Function:
    """``rvd_rigid_body_xdot``: f(x, u, p) with x = (q_eci_from_body, omega_body_eci_body),
    u = torque_body, p = inertia_body (9, column-major); :func:`rigid_body_xdot` with the
    norm gain ``quat_gain`` [1/s] frozen in."""
    x = ca.SX.sym("x", 7)
    u = ca.SX.sym("torque_body", 3)
    p = ca.SX.sym("inertia_body", 9)
    xdot = rigid_body_xdot(x, u, ca.reshape(p, 3, 3), quat_gain)
    return ca.Function("rvd_rigid_body_xdot", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])


def quat_norm_invariant(name: str, q_slice: slice, nx: int, function_name: str) -> Invariant:
    """``q.q - 1`` of the quaternion at ``q_slice`` of an ``nx`` state, as an Invariant with a
    Function ``function_name`` (x -> quat_norm_error)."""
    x = ca.SX.sym("x", nx)
    q = x[q_slice]
    fun = ca.Function(function_name, [x], [ca.dot(q, q) - 1], ["x"], ["quat_norm_error"])
    return Invariant(name, fun, f"squared norm of {name.removesuffix('_norm')} minus 1")


def rigid_body_model(quat_gain: float = DEFAULT_QUAT_NORM_GAIN) -> ModelDescription:
    r"""The rigid body of :func:`rigid_body_function` as a model description ``rigid_body``:
    x = (q_eci_from_body (4, "1", w x y z), omega_body_eci_body (3, rad/s)),
    u = torque_body (3, N m), p = inertia_body (9, kg m^2, column-major 3x3); invariant
    ``q_eci_from_body_norm`` (:math:`q\cdot q - 1`).

    Source: henderson_1992_nasa_cr185676 Eq. (3.6) with the quaternion states of Appendix A;
    norm-keeping term: Deviation (Not in report).

    .. math::
        \dot q = \tfrac12\, q\otimes(0, \bar\omega) + k(1 - q\cdot q)\,q,\qquad
        \dot{\bar\omega} = J\big(\bar N - W I\bar\omega\big)
    """
    return ModelDescription(
        name="rigid_body",
        f=rigid_body_function(quat_gain),
        states=STATE_BLOCKS,
        controls=CONTROL_BLOCKS,
        parameters=PARAMETER_BLOCKS,
        invariants=(quat_norm_invariant("q_eci_from_body_norm", slice(0, 4), 7,
                                        "rvd_rigid_body_quat_norm_error"),),
        source=f"{_HENDERSON} Eq. (3.6), Appendix A states 7-13; quaternion norm-keeping "
               "term added (Not in report)",
    )


# --------------------------------------------------------------------------------------------
# Registry hooks (rvd.registry wires these in)
# --------------------------------------------------------------------------------------------


@functools.cache
def _default_model() -> ModelDescription:
    return rigid_body_model()


def registry_models() -> dict[str, Callable[[], ModelDescription]]:
    """Model name -> zero-argument builder (cached: the same object on every call)."""
    return {"rigid_body": _default_model}


def registry_entries() -> list[tuple]:
    """``(name, build, description, source, model_name, units)`` for every Function of this
    module (placeholder inputs x, u, p, xdot of a model Function take their units from
    ``model_name``)."""
    src36 = f"{_HENDERSON} Eq. (3.6)"
    return [
        ("rvd_euler_omegadot", euler_function,
         "Euler's equations: body angular acceleration from rate, inertia and torque",
         src36, None,
         {"omega_body_eci_body": "rad/s", "inertia_body": "kg m^2", "torque_body": "N m",
          "omegadot_body_eci_body": "rad/s^2"}),
        ("rvd_gravity_gradient_torque", gravity_gradient_function,
         "gravity-gradient torque of a central field, body axes",
         f"{_HENDERSON} Eq. (3.7) N_G; model Not in report (henderson.md §3)", None,
         {"r_cm_body": "m", "inertia_body": "kg m^2", "mu": "m^3/s^2",
          "torque_gg_body": "N m"}),
        ("rvd_quat_qdot", quat_rate_function,
         "quaternion kinematics (body -> ECI) with a norm-keeping term",
         f"{_HENDERSON} Appendix A states 7-10 (kinematics Not in report, henderson.md §8); "
         "norm term added", None,
         {"q_eci_from_body": "1", "omega_body_eci_body": "rad/s", "quat_norm_gain": "1/s",
          "qdot_eci_from_body": "1/s"}),
        ("rvd_rigid_body_xdot", lambda: _default_model().f,
         "rigid body: quaternion and Euler's equations, f(x, u, p) (model rigid_body)",
         src36 + ", Appendix A states 7-13", "rigid_body", {}),
        ("rvd_rigid_body_quat_norm_error", lambda: _default_model().invariants[0].function,
         "invariant of model rigid_body: q.q - 1",
         f"{_HENDERSON} Appendix A states 7-10 (unit quaternion)",
         "rigid_body", {"quat_norm_error": "1"}),
    ]
