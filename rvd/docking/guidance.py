"""Closed-loop docking guidance on Henderson's control parameters, as one CasADi Function.

One control period of the closed loop is a single ``casadi.Function`` (SX, no Python branching
on a symbol), built once per structure (gravity field, number of thrusters, number of gates,
integration sub-steps) and called with numbers for everything else, so that the same object
runs every scenario, a Monte Carlo batch (``mapaccum``) and generated C alike:

``rvd_docking_period(x, carry, p, p_loop) -> (xf, carry_f, diag, axial_sub, on_time)``

1. **Measure** (at the start of the period): the LVLH frame of the geodesic point and its
   rates; the position control vector :math:`\\tilde\\rho_1` (5.13), its rate (5.19) and its
   natural (thrust-free) acceleration (5.22), with the vehicles' accelerations from the 6-DOF
   equations themselves; the attitude control matrix :math:`C_N` (6.4), its quaternion,
   eigen-angle and axis (6.5)-(6.7) and the rate feed-forward of (6.13).
2. **Translation command** (port-1 axes): commanded rate of the control vector (5.15),
   :math:`\\dot{\\tilde\\rho}_c = -k\\tilde\\rho` with limiters: the axial closing speed between
   ``contact_speed`` and the closing-rate gate of the current range, zero while the chaser port
   is outside the approach corridor; the lateral rate capped. The delta-V command (5.21)
   :math:`\\Delta V_c = \\dot{\\tilde\\rho}_c - \\dot{\\tilde\\rho}` is flown as the acceleration
   :math:`c_1(\\ddot{\\tilde\\rho}_{free} - \\Delta V_c/\\tau_v)` (a thrust acceleration
   :math:`a` of vehicle 1 changes :math:`\\ddot{\\tilde\\rho}` by :math:`-c_1^Ta`, henderson.md
   §5.3), so the natural relative acceleration (a rotating target port, relative gravity) is
   fed forward.
3. **Attitude command**: the eigen-axis rate (6.8) :math:`\\bar\\omega_{1d} = \\Omega\\hat e`,
   :math:`\\Omega = \\min(k_\\theta\\theta, \\Omega_{max})` (zero inside the dead-band), plus the
   feed-forward that holds the misalignment, :math:`a_1^Ta_2\\bar\\omega_2` (the steady-state
   part of the corrected (6.13) at alignment) and its rate; torque
   :math:`I_1[(\\bar\\omega_{1d} - \\bar\\omega_1)/\\tau_\\omega + \\dot{\\bar\\omega}_{ff}]
   + \\bar\\omega_1\\times I_1\\bar\\omega_1`.
4. **Thruster selection**: the wrench (force, torque) is split over the layout by the
   piecewise-linear exact allocation of :func:`rvd.docking.vehicles.allocation_table`
   (non-negative duties, minimum propellant per signed axis), scaled down as a whole when a
   thruster would exceed full thrust (the wrench keeps its direction), turned into on-times
   from the start of the period; an impulse below the minimum impulse bit is not fired but
   carried (``carry``: on-time owed per thruster, at most one bit) to the next period.
5. **Fly** the period with ``n_sub`` fixed Runge-Kutta-Gill steps of the 6-DOF model
   (Henderson Appendix A), each thruster's force averaged over the part of each step it is on;
   the target's own attitude loop (ideal actuators: ``lvlh`` or ``inertial`` hold) or no
   torque (``rotating``) acts on vehicle 2.

Sources: henderson_1992_nasa_cr185676 §5 (5.13)-(5.23), §6 (6.3)-(6.13), §4, Appendix A,
through :mod:`rvd.dynamics.docking` and :mod:`rvd.dynamics.sixdof`. The control *laws* built
on those parameters (limiters, gates, corridor, allocation, the target's hold loop) are Not in
report: Henderson gives the parameters and leaves the gains and limiters to the designer.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from rvd import frames
from rvd.dynamics import attitude, docking, sixdof
from rvd.dynamics.relative_motion import reference_function
from rvd.modeling import Block, block_slices, pack_blocks, vector_block

#: the mating flip: port frames are given with their x axis out of each vehicle, so the mated
#: target-port frame of Henderson's (6.2) is the target port turned 180 deg about its z axis.
C_PORT_FROM_MATED = np.diag([-1.0, -1.0, 1.0])

#: what ``diag`` holds, per period (values at the period's start, before any firing)
DIAG_BLOCKS = (
    vector_block("rho_port1", "m", 1.0, "target port from chaser port, chaser port axes (5.13)"),
    vector_block("rhodot_port1", "m/s", 1.0, "its rate (5.19)"),
    Block("theta", 1, "rad", 1.0, "eigen-angle of C_N (6.6)"),
    vector_block("omega_rel_body1", "rad/s", 1.0, "chaser rate relative to the target, body 1"),
    vector_block("r_port_tport", "m", 1.0, "chaser port from target port, target port axes"),
    vector_block("v_port_tport", "m/s", 1.0, "its rate in the target port frame"),
    Block("delta_v", 1, "m/s", 1.0, "propellant delta-v of this period: sum of impulses / mass"),
    Block("saturation", 1, "1", 1.0, "largest thruster duty asked for (> 1: saturated)"),
    Block("follow_saturation", 1, "1", 1.0,
          "largest duty the feed-forward alone needs (following the target port)"),
    vector_block("force_cmd_body1", "N", 1.0, "commanded force, body 1"),
    vector_block("torque_cmd_body1", "N m", 1.0, "commanded torque, body 1"),
)


def loop_blocks(n_thrusters: int, n_gates: int) -> tuple[Block, ...]:
    """The blocks of ``p_loop``: guidance gains, geometry, the thruster layout, the target."""
    k = n_thrusters
    return (
        # guidance (5.15), (5.21), (6.8)
        Block("position_gain", 1, "1/s", 0.05, "k of (5.15): commanded rate -k rho"),
        Block("velocity_time_constant", 1, "s", 2.0, "delta-V command flown over this time"),
        Block("contact_speed", 1, "m/s", 0.05, "least closing speed commanded"),
        Block("max_lateral_speed", 1, "m/s", 0.05, "lateral rate command cap"),
        Block("corridor_tan", 1, "1", 0.1, "tan of the corridor half angle"),
        Block("corridor_margin", 1, "m", 0.05, "lateral offset always inside the corridor"),
        Block("gate_range", n_gates, "m", 10.0, "gate ranges, descending"),
        Block("gate_speed", n_gates, "m/s", 0.1, "closing-speed cap inside each gate"),
        Block("attitude_gain", 1, "1/s", 0.3, "Omega = attitude_gain * theta (6.8)"),
        Block("max_attitude_rate", 1, "rad/s", 0.02, "Omega cap"),
        Block("rate_time_constant", 1, "s", 1.0, "rate error flown over this time"),
        Block("attitude_deadband", 1, "rad", 1e-3, "no eigen-axis command below"),
        Block("velocity_deadband", 1, "m/s", 5e-4, "no translation feedback below"),
        # geometry: Henderson c_i, d_i (c2 as mated)
        Block("C_body1_from_port1", 9, "1", 1.0, "c_1, column-major"),
        vector_block("d1_body1", "m", 1.0, "chaser port from CM 1, body 1"),
        Block("C_body2_from_mated2", 9, "1", 1.0, "c_2 turned by the mating flip"),
        vector_block("d2_body2", "m", 1.0, "target port from CM 2, body 2"),
        # thrusters
        Block("thrust_matrix", 6 * k, "N (rows 0:3), N m (3:6)", 1.0, "full-thrust wrenches"),
        Block("allocation", 12 * k, "1/N, 1/(N m)", 1.0, "duty per unit signed wrench"),
        Block("max_thrust", k, "N", 1.0, "each thruster's full thrust"),
        Block("min_impulse_bit", k, "N s", 1.0, "each thruster's minimum impulse bit"),
        # the target's own attitude loop
        Block("target_hold", 1, "1", 1.0, "1: the target holds its attitude, 0: torque-free"),
        Block("target_lvlh", 1, "1", 1.0, "1: the reference is LVLH-fixed, 0: inertial"),
        Block("C_ref_from_body2", 9, "1", 1.0, "desired target attitude: lvlh or eci <- body 2"),
        Block("target_bandwidth", 1, "rad/s", 0.5, "natural frequency of the target's hold"),
        Block("period", 1, "s", 0.1, "control period"),
    )


def _mat(v):
    return ca.reshape(v, 3, 3)


class Measurement:
    """Henderson's control parameters of a 6-DOF state ``x`` (symbolic), for the guidance
    law and for the diagnostics: everything is a CasADi expression of ``x``, ``p`` and the
    geometry of ``p_loop``."""

    def __init__(self, model, ref, x, p, p_loop, slices, u_target):
        get = functools.partial(model.get, x=x)
        self.r1, self.v1 = get("r_o1_lvlh"), get("v_o1_lvlh")
        self.q1, self.w1 = get("q_eci_from_body1"), get("omega_body1")
        self.r2, self.v2 = get("r_o2_lvlh"), get("v_o2_lvlh")
        self.q2, self.w2 = get("q_eci_from_body2"), get("omega_body2")
        x_o = ca.vertcat(get("r_o_eci"), get("v_o_eci"))
        self.a_o, self.w_o, self.wdot_o = ref(x_o, get("greenwich_angle"))[0:3]
        self.a1 = frames.dcm_from_quat(self.q1)
        self.a2 = frames.dcm_from_quat(self.q2)
        self.b1 = self.a_o.T @ self.a1
        self.b2 = self.a_o.T @ self.a2
        lp = {name: p_loop[sl] for name, sl in slices.items()}
        self.lp = lp
        self.c1 = _mat(lp["C_body1_from_port1"])
        self.c2 = _mat(lp["C_body2_from_mated2"])
        self.d1, self.d2 = lp["d1_body1"], lp["d2_body2"]
        # vehicle accelerations without the chaser's thrust (target torque as commanded)
        u_free = _controls(model, u_target)
        xdot = model.f(x, u_free, p)
        self.xdot_free = xdot
        getd = functools.partial(model.get, x=xdot)
        self.acc1, self.acc2 = getd("v_o1_lvlh"), getd("v_o2_lvlh")
        self.wdot1, self.wdot2 = getd("omega_body1"), getd("omega_body2")
        self.rho, _ = docking.port_position(self.r1, self.r2, self.b1, self.b2, self.c1,
                                            self.d1, self.d2)
        self.rhodot, _ = docking.port_velocity(self.r1, self.r2, self.v1, self.v2, self.b1,
                                               self.b2, self.c1, self.d1, self.d2, self.w_o,
                                               self.w1, self.w2)
        self.C_N = docking.attitude_control_matrix(self.a1, self.a2, self.c1, self.c2)
        self.q_N = docking.control_quaternion(self.C_N)
        self.theta, self.e_hat = docking.eigen_axis_angle(self.q_N, 1e-12)
        # The rate that holds the present misalignment: vehicle 2's rate in body-1 axes,
        # a1^T a2 omega_2 (the steady-state part of the corrected (6.13) at alignment; away
        # from alignment the skew part of (6.13) does not hold C_N, see
        # rvd.dynamics.docking.rate_command_matrix).
        self.w_ff = self.a1.T @ self.a2 @ self.w2
        # Its rate when the chaser turns with it (omega_1 = w_ff): a1^T a2 omegadot_2 (the
        # term -omega_1 x w_ff of the full derivative vanishes then; while the chaser is not
        # yet turning with the target, that difference is the feedback's to remove).
        self.w_ff_dot = self.a1.T @ self.a2 @ self.wdot2
        # Translation is controlled on the port motion the chaser would have if it turned
        # with the target (omega_1 -> w_ff in (5.19) and (5.22)): the port's swing while the
        # attitude loop removes an error is then not fought by the thrusters (it shows as a
        # position error of the control vector, which the position loop takes out).
        self.rhodot_ctrl, _ = docking.port_velocity(
            self.r1, self.r2, self.v1, self.v2, self.b1, self.b2, self.c1, self.d1, self.d2,
            self.w_o, self.w_ff, self.w2)
        self.rhoddot_free, _ = docking.port_acceleration(
            self.r1, self.r2, self.v1, self.v2, self.acc1, self.acc2, self.b1, self.b2,
            self.c1, self.d1, self.d2, self.w_o, self.wdot_o, self.w_ff, self.w_ff_dot,
            self.w2, self.wdot2)
        self.w_rel = docking.relative_angular_velocity_body1(self.a1, self.a2, self.w1, self.w2)
        # the chaser port from the target port, in the target port's own (outward) axes
        c2_out = self.c2 @ ca.DM(C_PORT_FROM_MATED).T
        rel = -(c2_out.T @ self.a2.T @ self.a1 @ self.c1 @ self.rho)
        self.r_port_tport = rel
        self.v_port_tport = ca.jtimes(rel, x, xdot)


def target_torque(m: Measurement, model, x, p, mu: float):
    """The target's attitude-hold torque (ideal actuators, Not in report): proportional-
    derivative on the rotation vector of the error, gyroscopic and gravity-gradient torques
    cancelled, natural frequency ``target_bandwidth`` and damping 1; zero when
    ``target_hold`` is 0 (a torque-free target)."""
    lp = m.lp
    inertia = _mat(model.get("inertia_2", p=p))
    C_ref = _mat(lp["C_ref_from_body2"])
    lvlh = lp["target_lvlh"]
    C_eci_from_desired = lvlh * (m.a_o @ C_ref) + (1 - lvlh) * C_ref
    w_desired = lvlh * (C_eci_from_desired.T @ m.a_o @ m.w_o)  # LVLH rate, desired axes
    C_err = m.a2.T @ C_eci_from_desired  # desired axes in current body-2 axes
    q_err = frames.quat_from_dcm(C_err)
    wn = lp["target_bandwidth"]
    r_body2 = m.a2.T @ (model.get("r_o_eci", x=x) + m.a_o @ m.r2)
    n_gg = attitude.gravity_gradient_torque(r_body2, inertia, mu)
    w2 = m.w2
    torque = (ca.cross(w2, inertia @ w2) - n_gg
              + inertia @ (wn * wn * 2 * q_err[1:4] + 2 * wn * (C_err @ w_desired - w2)))
    return lp["target_hold"] * torque


def _controls(model, values: dict):
    """The control vector u of the 6-DOF model from its blocks by name (symbolic)."""
    return ca.vertcat(*[values[b.name] for b in model.controls])


def period_function(field, atmosphere_table, n_thrusters: int, n_gates: int,
                    n_sub: int) -> ca.Function:
    """``rvd_docking_period``: one control period of the closed loop (see the module text).

    Inputs ``x`` (the 6-DOF state of :func:`rvd.dynamics.sixdof.sixdof_model`), ``carry``
    (on-time owed to each thruster, s), ``p`` (its parameters), ``p_loop``
    (:func:`loop_blocks`); outputs ``xf`` (the state one period later), ``carry_f``,
    ``diag`` (:data:`DIAG_BLOCKS` at the start of the period) and ``axial_sub`` (the
    axial separation :math:`\\tilde\\rho_{1x}` after each of the ``n_sub`` steps, for contact
    detection).
    """
    return _functions(field, atmosphere_table, n_thrusters, n_gates, n_sub, "period")


def command_function(field, atmosphere_table, n_thrusters: int,
                     n_gates: int) -> ca.Function:
    """``rvd_docking_command(x, carry, p, p_loop) -> (on_time, n_body2, carry_f, diag)``: the
    guidance law of one control period alone (steps 1-4 of the module text: measure, command,
    allocate), one SX Function: what flight software runs each period, and what ``rvd codegen
    SCENARIO.toml`` exports. ``on_time`` [s] per thruster from the start of the period;
    ``n_body2`` [N m] the target's own hold torque (the simulation's, not flight code's);
    ``carry_f`` [s] the on-time owed to the next period; ``diag``: :data:`DIAG_BLOCKS`."""
    return _pieces(field, atmosphere_table, n_thrusters, n_gates)[0]


def period_trace_function(field, atmosphere_table, n_thrusters: int, n_gates: int,
                          n_sub: int) -> ca.Function:
    """``rvd_docking_period_trace``: the states after each step of one period (columns),
    for locating contact inside a period."""
    return _functions(field, atmosphere_table, n_thrusters, n_gates, n_sub, "trace")


def probe_function(field, atmosphere_table, n_thrusters: int, n_gates: int,
                   n_sub: int) -> ca.Function:
    """``rvd_docking_probe``: ``diag`` (:data:`DIAG_BLOCKS`, without firing) at a state."""
    return _functions(field, atmosphere_table, n_thrusters, n_gates, n_sub, "probe")


@functools.lru_cache(maxsize=24)
def _functions(field, atmosphere_table, n_thrusters, n_gates, n_sub, which):
    """One of the three Functions, built when first asked for (the trace and the probe are
    needed only at contact: their construction is skipped until then).

    The period is an MX graph of calls: the command (one SX Function: measurement, guidance,
    allocation), then ``n_sub`` calls of the one RKG step Function and of the axial
    separation. Generated C then holds the step once, not ``n_sub`` inlined copies (a fifth
    of the code, compiled ~5x faster, and no slower to run)."""
    command, axial, step, model = _pieces(field, atmosphere_table, n_thrusters, n_gates)
    names_in = ["x", "carry", "p", "p_loop"]
    if which == "probe":
        sx_in = command.sx_in()
        return ca.Function("rvd_docking_probe", sx_in, [command.call(sx_in)[3]], names_in,
                           ["diag"])
    x, carry = ca.MX.sym("x", model.nx), ca.MX.sym("carry", n_thrusters)
    p = ca.MX.sym("p", model.n_p)
    p_loop = ca.MX.sym("p_loop", command.size1_in(3))
    on_time, n2, carry_f, diag = command(x, carry, p, p_loop)
    slices = block_slices(loop_blocks(n_thrusters, n_gates))
    B = ca.reshape(p_loop[slices["thrust_matrix"]], 6, n_thrusters)
    h = p_loop[slices["period"]] / n_sub
    xs, axial_sub = [], []
    xk = x
    for j in range(n_sub):
        frac = ca.fmin(ca.fmax(on_time - j * h, 0), h) / h
        w = B @ frac
        u = _controls(model, {"f_body1": w[0:3], "n_body1": w[3:6],
                              "f_body2": ca.MX.zeros(3), "n_body2": n2})
        xk = step(xk, u, p, h)
        xs.append(xk)
        axial_sub.append(axial(xk, p_loop))
    inputs = [x, carry, p, p_loop]
    if which == "period":
        return ca.Function("rvd_docking_period", inputs,
                           [xk, carry_f, diag, ca.vertcat(*axial_sub), on_time],
                           names_in, ["xf", "carry_f", "diag", "axial_sub", "on_time"])
    return ca.Function("rvd_docking_period_trace", inputs, [ca.horzcat(*xs)], names_in,
                       ["x_sub"])


@functools.lru_cache(maxsize=8)
def _pieces(field, atmosphere_table, n_thrusters, n_gates):
    """SX Functions ``rvd_docking_command(x, carry, p, p_loop) -> (on_time, n_body2,
    carry_f, diag)`` (measure, guidance, allocation at the start of a period) and
    ``rvd_docking_axial(x, p_loop) -> axial`` (the axial port separation), the RKG step of the
    6-DOF model and the model description."""
    model = sixdof.sixdof_model(field, atmosphere_table)
    step = sixdof.sixdof_rkg_step_function(field, atmosphere_table)
    ref = reference_function(field)
    blocks = loop_blocks(n_thrusters, n_gates)
    slices = block_slices(blocks)
    n_loop = sum(b.size for b in blocks)
    x = ca.SX.sym("x", model.nx)
    p = ca.SX.sym("p", model.n_p)
    p_loop = ca.SX.sym("p_loop", n_loop)
    carry = ca.SX.sym("carry", n_thrusters)
    lp = {name: p_loop[sl] for name, sl in slices.items()}

    zero3 = ca.DM.zeros(3)
    # the target's torque first (it enters the chaser's free relative acceleration)
    m0 = Measurement(model, ref, x, p, p_loop, slices,
                     {"f_body1": zero3, "n_body1": zero3, "f_body2": zero3, "n_body2": zero3})
    n2 = target_torque(m0, model, x, p, field.mu)
    m = Measurement(model, ref, x, p, p_loop, slices,
                    {"f_body1": zero3, "n_body1": zero3, "f_body2": zero3, "n_body2": n2})

    # --- translation (port-1 axes) -----------------------------------------------------
    rho, rhodot = m.rho, m.rhodot_ctrl
    k = lp["position_gain"]
    axial = rho[0]
    lateral = rho[1:3]
    lateral_norm = ca.sqrt(ca.sumsqr(lateral) + 1e-30)
    # The gates are looked up a braking distance ahead (three velocity time constants at the
    # present closing speed), so that the chaser is down to a gate's speed when it reaches
    # the gate's range rather than starting to brake there.
    look_ahead = axial - 3 * lp["velocity_time_constant"] * ca.fmax(-rhodot[0], 0)
    cap = lp["gate_speed"][0]
    for g in range(n_gates):  # descending ranges: the innermost gate that holds the range
        cap = ca.if_else(look_ahead <= lp["gate_range"][g], lp["gate_speed"][g], cap)
    closing = ca.fmin(ca.fmax(k * axial, lp["contact_speed"]), cap)
    inside = lateral_norm <= lp["corridor_tan"] * ca.fmax(axial, 0) + lp["corridor_margin"]
    rhodot_cmd_axial = ca.if_else(inside, -closing, 0)
    lat_cmd = -k * lateral
    lat_cmd = lat_cmd * ca.fmin(1, lp["max_lateral_speed"] / ca.sqrt(ca.sumsqr(lat_cmd) + 1e-30))
    rhodot_cmd = ca.vertcat(rhodot_cmd_axial, lat_cmd)                      # (5.15) limited
    delta_v = rhodot_cmd - rhodot                                           # (5.21)
    feedback = ca.if_else(ca.norm_2(delta_v) > lp["velocity_deadband"],
                          delta_v / lp["velocity_time_constant"], ca.DM.zeros(3))
    accel_body1 = m.c1 @ (m.rhoddot_free - feedback)
    mass1 = model.get("mass_1", p=p)
    force_cmd = mass1 * accel_body1

    # --- attitude (body-1 axes) ----------------------------------------------------------
    inertia1 = _mat(model.get("inertia_1", p=p))
    omega_close = ca.if_else(m.theta > lp["attitude_deadband"],
                             ca.fmin(lp["attitude_gain"] * m.theta, lp["max_attitude_rate"]), 0)
    w_cmd = omega_close * m.e_hat + m.w_ff                                  # (6.8) + (6.13)
    w1 = m.w1
    # with the feed-forward's own rate (a tumbling target)
    torque_cmd = (inertia1 @ ((w_cmd - w1) / lp["rate_time_constant"] + m.w_ff_dot)
                  + ca.cross(w1, inertia1 @ w1))

    # --- thruster selection ----------------------------------------------------------------
    K = n_thrusters
    T = ca.reshape(lp["allocation"], K, 12)
    duty = _duty(T, ca.vertcat(force_cmd, torque_cmd))
    saturation = ca.mmax(duty)
    # What it takes just to follow the target port (the feed-forward alone: the port's natural
    # relative acceleration and the target's rate history, no error to remove). Above full
    # thrust for long, the chaser cannot follow: a loss of authority, unlike a transient
    # saturation while an initial error is removed.
    follow = ca.vertcat(mass1 * m.c1 @ m.rhoddot_free,
                        inertia1 @ m.w_ff_dot + ca.cross(m.w_ff, inertia1 @ m.w_ff))
    follow_saturation = ca.mmax(_duty(T, follow))
    duty = duty / ca.fmax(saturation, 1)
    period = lp["period"]
    # Minimum impulse bit: an impulse below it is not fired but carried to the next period
    # (at most one bit's worth, and dropped when the thruster is no longer asked for), so that
    # small corrections add up instead of being lost in a dead zone (pulse modulation).
    requested = ca.if_else(duty > 0, duty * period + carry, 0)
    fire = requested * lp["max_thrust"] >= lp["min_impulse_bit"]
    on_time = ca.if_else(fire, ca.fmin(requested, period), 0)
    carry_f = ca.fmin(requested - on_time, lp["min_impulse_bit"] / lp["max_thrust"])
    dv = ca.sum1(on_time * lp["max_thrust"]) / mass1

    diag = ca.vertcat(m.rho, m.rhodot, m.theta, m.w_rel, m.r_port_tport, m.v_port_tport, dv,
                      saturation, follow_saturation, force_cmd, torque_cmd)
    names_in = ["x", "carry", "p", "p_loop"]
    # common-subexpression elimination: ~7 % fewer instructions in the Function that runs
    # every period
    command = ca.Function("rvd_docking_command", [x, carry, p, p_loop],
                          [on_time, n2, carry_f, diag], names_in,
                          ["on_time", "n_body2", "carry_f", "diag"], {"cse": True})
    axial = ca.Function("rvd_docking_axial", [x, p_loop], [_axial(model, x, m)],
                        ["x", "p_loop"], ["axial"])
    return command, axial, step, model


def _duty(allocation, wrench):
    """Thruster duties (fraction of full thrust) of a wrench: the exact piecewise-linear
    allocation of :func:`rvd.docking.vehicles.allocation_table`, columns (+e_j, -e_j)."""
    duty = ca.DM.zeros(allocation.shape[0])
    for j in range(6):
        duty = (duty + ca.fmax(wrench[j], 0) * allocation[:, 2 * j]
                + ca.fmax(-wrench[j], 0) * allocation[:, 2 * j + 1])
    return duty


def _axial(model, x, m: Measurement):
    """Axial separation of the ports (5.13), x component, at state ``x`` (same geometry)."""
    get = functools.partial(model.get, x=x)
    a_o = frames.C_eci_from_lvlh(get("r_o_eci"), get("v_o_eci"))
    b1 = a_o.T @ frames.dcm_from_quat(get("q_eci_from_body1"))
    b2 = a_o.T @ frames.dcm_from_quat(get("q_eci_from_body2"))
    rho, _ = docking.port_position(get("r_o1_lvlh"), get("r_o2_lvlh"), b1, b2, m.c1, m.d1,
                                   m.d2)
    return rho[0]


def pack_loop(n_thrusters: int, n_gates: int, values: dict) -> np.ndarray:
    """``p_loop`` from block values (:func:`loop_blocks`)."""
    return pack_blocks(loop_blocks(n_thrusters, n_gates), values, "p_loop")


DIAG_SLICES = block_slices(DIAG_BLOCKS)
N_DIAG = sum(b.size for b in DIAG_BLOCKS)

__all__ = ["C_PORT_FROM_MATED", "DIAG_BLOCKS", "DIAG_SLICES", "N_DIAG", "loop_blocks",
           "pack_loop", "period_function", "period_trace_function", "probe_function"]
