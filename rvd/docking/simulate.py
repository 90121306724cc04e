"""Closed-loop docking simulation: a scenario (:mod:`rvd.docking.scenario`) flown to contact.

The closed loop is the one Function of :mod:`rvd.docking.guidance` (one control period: the
guidance law on Henderson's control parameters, thruster selection, the period flown with
fixed-step Runge-Kutta-Gill on the two-vehicle 6-DOF model). It is called in chunks of
:data:`CHUNK_PERIODS` periods through ``mapaccum`` (one C-level loop per chunk, an interrupt
check between chunks), until

* **contact**: the axial port separation (the x component of the position control vector
  (5.13), along the chaser port axis) reaches zero. The step where it does is located with the
  per-step trace of that period, and the contact conditions are interpolated linearly inside
  that step; within the capture envelope: ``docked``; outside: ``missed``, with every limit
  that is exceeded;
* **loss of authority**: the thrusters asked for more than full thrust for
  :data:`SATURATION_ABORT_S` seconds on end, or the chaser drifted away: ``missed`` with the
  reason (the acceleration the target port's motion needs against what the layout gives);
* the **time limit**: ``timeout``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rvd import frames, outputs
from rvd.docking import guidance
from rvd.docking.guidance import C_PORT_FROM_MATED, DIAG_SLICES
from rvd.docking.vehicles import allocation_table
from rvd.dynamics import atmosphere, sixdof
from rvd.errors import InputError, SolveError
from rvd.gravity import load_field
from rvd.orbit import state_from_elements

#: control periods per mapaccum call (5 s at 10 Hz: an interrupt is seen within ~0.1 s)
CHUNK_PERIODS = 50
#: following the target port (the feed-forward alone) above full thrust for longer than this
#: is a loss of authority
SATURATION_ABORT_S = 30.0
#: the chaser is "drifting away" beyond this many times its initial range (plus 10 m)
DRIFT_FACTOR = 3.0
#: crossing the target port's plane farther than this from its axis (or 10 lateral capture
#: limits, if larger) is no contact but a miss [m]
OFF_AXIS_M = 1.0
#: size limits of one run (``force=True`` lifts them): control periods, integration steps.
#: A period's record is ~60 numbers: 200 000 periods are ~100 MB and ~5 s of C
MAX_PERIODS = 200_000
MAX_STEPS = 2_000_000

__all__ = ["SimulationResult", "initial_state", "simulate"]


@dataclass
class SimulationResult:
    """What :func:`simulate` returns; :meth:`to_json` is the pinned JSON of ``rvd simulate``."""

    scenario: object
    status: str  # "docked" | "missed" | "timeout"
    reason: str
    contact: dict
    t_s: np.ndarray
    port_position_m: np.ndarray  # (N, 3) chaser port from target port, target port axes
    port_velocity_m_s: np.ndarray  # (N, 3) its rate in that frame
    attitude_error_deg: np.ndarray  # (N,)
    relative_rate_deg_s: np.ndarray  # (N,)
    closing_speed_m_s: np.ndarray  # (N,) -d(axial separation)/dt, chaser port axes (5.19)
    lateral_offset_m: np.ndarray  # (N,) across the chaser port axis (5.13)
    on_time_s: np.ndarray  # (N_periods, K) each thruster's on-time per period
    period_t_s: np.ndarray  # (N_periods,) period start times
    delta_v_m_s: float
    saturation: np.ndarray  # (N_periods,)
    wall_time_s: float = 0.0
    extras: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        sc = self.scenario
        chaser, target = sc.chaser, sc.target
        return {
            "status": self.status,
            "reason": self.reason,
            "scenario": sc.name,
            "contact": self.contact,
            "delta_v_m_s": self.delta_v_m_s,
            "t_s": self.t_s,
            "port_position_m": self.port_position_m,
            "attitude_error_deg": self.attitude_error_deg,
            "port_velocity_m_s": self.port_velocity_m_s,
            "relative_rate_deg_s": self.relative_rate_deg_s,
            "closing_speed_m_s": self.closing_speed_m_s,
            "lateral_offset_m": self.lateral_offset_m,
            "capture_envelope": _envelope_json(sc.capture),
            "thrusters": [t.name for t in chaser.vehicle.thrusters],
            "thruster_period_start_s": self.period_t_s,
            "thruster_on_time_s": self.on_time_s,
            "chaser": {"vehicle": chaser.vehicle.name, "port": chaser.port.name},
            "target": {"vehicle": target.vehicle.name, "port": target.port.name,
                       "attitude": target.attitude},
            "control_rate_hz": sc.guidance.control_rate_hz,
            "integration_rate_hz": sc.guidance.integration_rate_hz,
            "time_limit_s": sc.time_limit_s,
            "frames": {
                "port_position_m": "chaser port centre relative to the target port centre, "
                                   "target port axes (x out of the target through its port)",
                "contact": "chaser port axes (Henderson's position control vector (5.13))",
            },
            "wall_time_s": self.wall_time_s,
            **self.extras,
        }


def _envelope_json(c) -> dict:
    return {"max_closing_speed_m_s": c.max_closing_speed_m_s,
            "min_closing_speed_m_s": c.min_closing_speed_m_s,
            "max_lateral_offset_m": c.max_lateral_offset_m,
            "max_lateral_speed_m_s": c.max_lateral_speed_m_s,
            "max_misalignment_deg": c.max_misalignment_deg,
            "max_relative_rate_deg_s": c.max_relative_rate_deg_s}


# --------------------------------------------------------------------------------------------
# Initial state and parameters
# --------------------------------------------------------------------------------------------


def _n_sub(g) -> int:
    return int(round(g.integration_rate_hz / g.control_rate_hz))


def initial_state(scenario, field, model) -> np.ndarray:
    """The 6-DOF state at t = 0 (numpy): the geodesic point on the scenario's orbit at the
    target's centre of mass; the target's attitude from its mode; the chaser placed by its
    port's position and velocity relative to the target port (target port axes) and its
    attitude and rate errors relative to the aligned (mated) attitude and rate."""
    o = scenario.orbit
    x_o = state_from_elements(o.semi_major_axis_m, o.eccentricity, o.inclination_rad,
                              o.raan_rad, o.arg_perigee_rad, o.true_anomaly_rad, field.mu)
    from rvd.dynamics.relative_motion import reference_function

    a_o, w_o = (np.asarray(v) for v in reference_function(field)(x_o, 0.0)[0:2])
    w_o = w_o.reshape(3)
    tgt, ch = scenario.target, scenario.chaser
    yaw, pitch, roll = tgt.attitude_offset_rad
    C_lvlh_from_body2 = np.asarray(frames.dcm_from_euler321(yaw, pitch, roll)).T
    a2 = a_o @ C_lvlh_from_body2
    if tgt.attitude == "lvlh":
        w2 = a2.T @ a_o @ w_o
    elif tgt.attitude == "inertial":
        w2 = np.zeros(3)
    else:
        w2 = np.asarray(tgt.rate_rad_s, float)
    c1 = ch.port.C_body_from_port
    d1 = ch.port.position_m
    c2_out = tgt.port.C_body_from_port
    c2 = c2_out @ C_PORT_FROM_MATED
    d2 = tgt.port.position_m
    a1_aligned = a2 @ c2 @ c1.T  # (6.3)
    ey, ep, er = ch.attitude_error_rad
    C_body1_from_aligned = np.asarray(frames.dcm_from_euler321(ey, ep, er))
    a1 = a1_aligned @ C_body1_from_aligned.T
    w1 = a1.T @ a2 @ w2 + np.asarray(ch.rate_error_rad_s, float)
    # positions (inertial, relative to the geodesic point = target CM)
    W2 = np.asarray(frames.skew(w2))
    W1 = np.asarray(frames.skew(w1))
    r_tport = a2 @ d2
    p = np.asarray(ch.port_position_m, float)
    pdot = np.asarray(ch.port_velocity_m_s, float)
    r_cport = r_tport + a2 @ c2_out @ p
    v_tport = a2 @ W2 @ d2  # target CM moves with the geodesic point at t = 0
    v_cport = v_tport + a2 @ W2 @ c2_out @ p + a2 @ c2_out @ pdot
    X1 = r_cport - a1 @ d1
    V1 = v_cport - a1 @ W1 @ d1
    r_o1 = a_o.T @ X1
    v_o1 = a_o.T @ V1 - np.cross(w_o, r_o1)
    q = {name: np.asarray(frames.quat_from_dcm(C)).reshape(4) for name, C in
         (("q_eci_from_body1", a1), ("q_eci_from_body2", a2))}
    return model.pack("x", {
        "r_o1_lvlh": r_o1, "v_o1_lvlh": v_o1, "q_eci_from_body1": q["q_eci_from_body1"],
        "omega_body1": w1, "r_o2_lvlh": np.zeros(3), "v_o2_lvlh": np.zeros(3),
        "q_eci_from_body2": q["q_eci_from_body2"], "omega_body2": w2,
        "r_o_eci": x_o[0:3], "v_o_eci": x_o[3:6], "greenwich_angle": 0.0})


def model_parameters(scenario, model) -> np.ndarray:
    """The 6-DOF parameters ``p`` of the two vehicles (drag off unless the scenario asks)."""
    values = {}
    for i, spec in ((1, scenario.chaser), (2, scenario.target)):
        v = spec.vehicle
        values[f"mass_{i}"] = v.mass_kg
        values[f"inertia_{i}"] = v.inertia_kg_m2
        values[f"cd_area_{i}"] = v.cd_area_m2 if scenario.drag else 0.0
        values[f"r_cp_{i}"] = v.center_of_pressure_m
    return model.pack("p", values)


def loop_parameters(scenario, x0: np.ndarray, model) -> np.ndarray:
    """``p_loop`` (:func:`rvd.docking.guidance.loop_blocks`) of a scenario."""
    g, ch, tgt = scenario.guidance, scenario.chaser, scenario.target
    veh = ch.vehicle
    K = len(veh.thrusters)
    gates = sorted(g.gates, key=lambda gate: -gate.range_m)
    q2 = model.get("q_eci_from_body2", x=x0)
    a2 = np.asarray(frames.dcm_from_quat(q2))
    if tgt.attitude == "lvlh":
        a_o = np.asarray(frames.C_eci_from_lvlh(model.get("r_o_eci", x=x0),
                                                model.get("v_o_eci", x=x0)))
        C_ref = a_o.T @ a2
    else:
        C_ref = a2
    values = {
        "position_gain": g.position_gain_1_s,
        "velocity_time_constant": g.velocity_time_constant_s,
        "contact_speed": g.contact_speed_m_s,
        "max_lateral_speed": g.max_lateral_speed_m_s,
        "corridor_tan": math.tan(math.radians(g.corridor_half_angle_deg)),
        "corridor_margin": g.corridor_margin_m,
        "gate_range": [gate.range_m for gate in gates],
        "gate_speed": [gate.max_closing_speed_m_s for gate in gates],
        "attitude_gain": g.attitude_gain_1_s,
        "max_attitude_rate": math.radians(g.max_attitude_rate_deg_s),
        "rate_time_constant": g.rate_time_constant_s,
        "attitude_deadband": math.radians(g.attitude_deadband_deg),
        "velocity_deadband": g.velocity_deadband_m_s,
        "C_body1_from_port1": ch.port.C_body_from_port,
        "d1_body1": ch.port.position_m,
        "C_body2_from_mated2": tgt.port.C_body_from_port @ C_PORT_FROM_MATED,
        "d2_body2": tgt.port.position_m,
        "thrust_matrix": veh.thrust_matrix,
        "allocation": allocation_table(veh),
        "max_thrust": [t.max_thrust_n for t in veh.thrusters],
        "min_impulse_bit": [t.min_impulse_bit_n_s for t in veh.thrusters],
        "target_hold": 0.0 if tgt.attitude == "rotating" else 1.0,
        "target_lvlh": 1.0 if tgt.attitude == "lvlh" else 0.0,
        "C_ref_from_body2": C_ref,
        "target_bandwidth": tgt.hold_gain_1_s,
        "period": 1.0 / g.control_rate_hz,
    }
    return guidance.pack_loop(K, len(gates), values)


def authority(vehicle) -> tuple[float, float]:
    """(least full-thrust acceleration over the six signed force axes [m/s^2], least angular
    acceleration over the six signed torque axes [rad/s^2], about the principal... the torque
    divided by the largest principal moment) of a layout with the exact allocation."""
    T = allocation_table(vehicle)  # duty per unit wrench
    most = T.max(axis=0)  # the busiest thruster's duty per unit of each signed axis
    wrench_max = np.where(most > 0, 1.0 / np.maximum(most, 1e-300), np.inf)
    force = wrench_max[:6].min()
    torque = wrench_max[6:].min()
    return force / vehicle.mass_kg, torque / np.linalg.eigvalsh(vehicle.inertia_kg_m2).max()


# --------------------------------------------------------------------------------------------
# The run
# --------------------------------------------------------------------------------------------


@functools.cache
def _field(name: str):
    return load_field(name)


@functools.cache
def _model(field_name: str):
    return sixdof.sixdof_model(_field(field_name), atmosphere.default_table())


def _diag(D, name):
    return D[DIAG_SLICES[name]]


def _conditions(d: np.ndarray) -> dict:
    rho, rhodot = _diag(d, "rho_port1"), _diag(d, "rhodot_port1")
    return {
        "closing_speed_m_s": float(-rhodot[0]),
        "lateral_offset_m": float(np.hypot(rho[1], rho[2])),
        "lateral_speed_m_s": float(np.hypot(rhodot[1], rhodot[2])),
        "angular_misalignment_deg": float(np.degrees(_diag(d, "theta")[0])),
        "relative_rate_deg_s": float(np.degrees(np.linalg.norm(_diag(d, "omega_rel_body1")))),
    }


def _judge(cond: dict, capture) -> list[str]:
    """Every limit of the capture envelope that the contact conditions break."""
    broken = []
    v = cond["closing_speed_m_s"]
    if not v > capture.min_closing_speed_m_s:
        broken.append(f"closing speed {v:.4f} m/s is not above "
                      f"{capture.min_closing_speed_m_s:g} m/s")
    checks = (("closing_speed_m_s", capture.max_closing_speed_m_s, "closing speed", "m/s"),
              ("lateral_offset_m", capture.max_lateral_offset_m, "lateral offset", "m"),
              ("lateral_speed_m_s", capture.max_lateral_speed_m_s, "lateral speed", "m/s"),
              ("angular_misalignment_deg", capture.max_misalignment_deg,
               "angular misalignment", "deg"),
              ("relative_rate_deg_s", capture.max_relative_rate_deg_s, "relative rate",
               "deg/s"))
    for key, limit, text, unit in checks:
        if cond[key] > limit:
            broken.append(f"{text} {cond[key]:.4g} {unit} exceeds {limit:g} {unit}")
    return broken


#: how the control-period Function is evaluated
ENGINES = ("auto", "c", "casadi")


def period_engine(period_f, engine: str = "auto"):
    """``(function, name)``: the period Function as compiled C (:func:`rvd.codegen.build.compiled`,
    cached on disk; the same numbers, ~4x faster) for ``"c"``, or as it is
    (CasADi's virtual machine) for ``"casadi"``; ``"auto"`` takes C when a compiler works."""
    from rvd.codegen.build import compiled, last_failure

    if engine not in ENGINES:
        raise InputError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
    if engine == "casadi":
        return period_f, "casadi"
    fast = compiled(period_f)
    if fast is not None:
        return fast, "c"
    if engine == "c":
        raise InputError(f"--engine c: {last_failure()}")
    return period_f, "casadi"


def check_size(scenario) -> None:
    """Refuse (:class:`InputError`) a run beyond :data:`MAX_PERIODS` control periods or
    :data:`MAX_STEPS` integration steps, naming the keys that set them."""
    g = scenario.guidance
    periods = math.ceil(scenario.time_limit_s * g.control_rate_hz - 1e-9)
    steps = periods * _n_sub(g)
    if periods > MAX_PERIODS or steps > MAX_STEPS:
        raise InputError(
            f"time_limit_s = {scenario.time_limit_s:g} s at guidance.control_rate_hz = "
            f"{g.control_rate_hz:g} and integration_rate_hz = {g.integration_rate_hz:g} is "
            f"{periods} control periods and {steps} integration steps, beyond the limits of "
            f"{MAX_PERIODS} and {MAX_STEPS} (memory and run time); shorten the run, lower the "
            "rates, or pass --force")


def simulate(scenario, *, chunk_periods: int = CHUNK_PERIODS, engine: str = "auto",
             force: bool = False) -> SimulationResult:
    """Fly ``scenario`` to contact, loss of authority or its time limit; ``engine``: see
    :func:`period_engine`; ``force`` lifts the size limits of :func:`check_size`."""
    if not force:
        check_size(scenario)
    import time

    start = time.perf_counter()
    field = _field(scenario.orbit.gravity)
    table = atmosphere.default_table()
    model = _model(scenario.orbit.gravity)
    g = scenario.guidance
    n_sub = _n_sub(g)
    K = len(scenario.chaser.vehicle.thrusters)
    G = len(g.gates)
    x0 = initial_state(scenario, field, model)
    p = model_parameters(scenario, model)
    p_loop = loop_parameters(scenario, x0, model)
    period_f, engine_used = period_engine(guidance.period_function(field, table, K, G, n_sub),
                                          engine)
    chunk_f = period_f.mapaccum("rvd_docking_chunk", chunk_periods, 2)
    dt = 1.0 / g.control_rate_hz
    h = dt / n_sub
    n_periods = int(math.ceil(scenario.time_limit_s / dt - 1e-9))
    range0 = float(np.linalg.norm(scenario.chaser.port_position_m))

    # the chunk's constant inputs converted and repeated once (numpy -> DM costs ~40 us a call)
    p_rep = ca.repmat(ca.DM(p), 1, chunk_periods)
    p_loop_rep = ca.repmat(ca.DM(p_loop), 1, chunk_periods)
    sl_follow = DIAG_SLICES["follow_saturation"].start
    sl_rho = DIAG_SLICES["rho_port1"]
    drift_range = DRIFT_FACTOR * range0 + 10.0
    abort_periods = int(round(SATURATION_ABORT_S / dt))

    diags, on_times = [], []
    x = ca.DM(x0)
    carry = ca.DM.zeros(K)
    done = 0
    status, reason, contact_diag, contact_t = "timeout", "", None, None
    saturated_run = 0  # periods on end in which following the port needs > full thrust
    while done < n_periods:
        outputs.check_interrupt()
        X_dm, C_dm, D, A, O = chunk_f(x, carry, p_rep, p_loop_rep)
        D, A, O = np.asarray(D), np.asarray(A), np.asarray(O)
        n = min(chunk_periods, n_periods - done)
        if not np.all(np.isfinite(D[:, :n])):
            raise SolveError(f"the simulation diverged (non-finite state) near t = "
                             f"{(done + n) * dt:.1f} s")
        # the first period of the chunk where a stop condition holds (vectorized)
        saturated = D[sl_follow, :n] > 1.0
        runs = np.empty(n, dtype=int)
        count = saturated_run
        for i in range(n):  # a running count: cheap, and only where saturated
            count = count + 1 if saturated[i] else 0
            runs[i] = count
        events = {
            "authority": np.flatnonzero(runs > abort_periods),
            "drift": np.flatnonzero(np.linalg.norm(D[sl_rho, :n], axis=0) > drift_range),
            "contact": np.flatnonzero(np.any(A[:, :n] <= 0.0, axis=0)),
        }
        first = {kind: int(idx[0]) for kind, idx in events.items() if idx.size}
        stop = None
        if first:
            kind = min(first, key=lambda k: (first[k], k != "contact"))
            stop = (kind, first[kind])
        saturated_run = int(runs[n - 1]) if n else saturated_run
        keep = n if stop is None else stop[1] + 1
        diags.append(D[:, :keep])
        on_times.append(O[:, :keep])
        if stop is not None:
            i = stop[1]
            X, C = np.asarray(X_dm), np.asarray(C_dm)
            x_start = np.asarray(x).reshape(-1) if i == 0 else X[:, i - 1]
            carry_start = np.asarray(carry).reshape(-1) if i == 0 else C[:, i - 1]
            t_i = (done + i) * dt
            if stop[0] == "contact":
                j = int(np.flatnonzero(A[:, i] <= 0.0)[0])
                contact_t, contact_diag = _locate_contact(field, table, K, G, n_sub, x_start,
                                                          carry_start, p, p_loop, j, t_i, h)
            else:
                status = "missed"
                flown = np.hstack(diags)[DIAG_SLICES["saturation"]][0]
                reason = _abort_reason(stop[0], scenario, D[:, i], t_i, range0,
                                       float(np.mean(flown > 1.0)))
            break
        x, carry = X_dm[:, n - 1], C_dm[:, n - 1]
        done += n

    D = np.hstack(diags)
    O = np.hstack(on_times).T
    period_t = np.arange(D.shape[1]) * dt
    t = period_t
    no_contact = {"time_s": None, "closing_speed_m_s": None, "lateral_offset_m": None,
                  "lateral_speed_m_s": None, "angular_misalignment_deg": None,
                  "relative_rate_deg_s": None}
    if contact_diag is not None:
        D = np.hstack([D, contact_diag[:, None]])
        t = np.append(period_t, contact_t)
        cond = _conditions(contact_diag)
        off_axis = max(OFF_AXIS_M, 10 * scenario.capture.max_lateral_offset_m)
        if cond["lateral_offset_m"] > off_axis:
            # the port plane was crossed far from the port: that is no contact at all
            status = "missed"
            reason = (f"the chaser port passed the target port's plane "
                      f"{cond['lateral_offset_m']:.3g} m off its axis at t = {contact_t:.1f} s "
                      f"(no contact: more than {off_axis:g} m)")
            contact = no_contact
        else:
            broken = _judge(cond, scenario.capture)
            status = "missed" if broken else "docked"
            reason = ("contact outside the capture envelope: " + "; ".join(broken) if broken
                      else "contact inside the capture envelope")
            contact = {"time_s": float(contact_t), **cond}
    else:
        if status == "timeout":
            # the record ends with the state at the time limit itself
            probe = guidance.probe_function(field, table, K, G, n_sub)
            d_end = np.asarray(probe(x, carry, p, p_loop)).reshape(-1)
            D = np.hstack([D, d_end[:, None]])
            t = np.append(period_t, n_periods * dt)
            reason = (f"no contact within the time limit of {scenario.time_limit_s:g} s "
                      f"(range {np.linalg.norm(_diag(d_end, 'rho_port1')):.2f} m at the end)")
        contact = no_contact
    rho = D[DIAG_SLICES["rho_port1"]]
    rhodot = D[DIAG_SLICES["rhodot_port1"]]
    return SimulationResult(
        scenario=scenario, status=status, reason=reason, contact=contact, t_s=t,
        port_position_m=D[DIAG_SLICES["r_port_tport"]].T,
        port_velocity_m_s=D[DIAG_SLICES["v_port_tport"]].T,
        attitude_error_deg=np.degrees(D[DIAG_SLICES["theta"]][0]),
        relative_rate_deg_s=np.degrees(np.linalg.norm(D[DIAG_SLICES["omega_rel_body1"]],
                                                      axis=0)),
        closing_speed_m_s=-rhodot[0],
        lateral_offset_m=np.hypot(rho[1], rho[2]),
        on_time_s=O, period_t_s=period_t,
        delta_v_m_s=float(np.sum(O @ np.array([th.max_thrust_n for th in
                                               scenario.chaser.vehicle.thrusters]))
                          / scenario.chaser.vehicle.mass_kg),
        saturation=np.hstack(diags)[DIAG_SLICES["saturation"]][0],
        wall_time_s=time.perf_counter() - start,
        extras={"engine": engine_used},
    )


def _locate_contact(field, table, K, G, n_sub, x_start, carry, p, p_loop, j, t_i, h):
    """Time and interpolated control parameters where the axial separation crosses zero in
    step ``j`` of the period that starts at ``x_start`` (time ``t_i``)."""
    trace = np.asarray(guidance.period_trace_function(field, table, K, G, n_sub)(
        x_start, carry, p, p_loop))
    probe = guidance.probe_function(field, table, K, G, n_sub)
    x_a = x_start if j == 0 else trace[:, j - 1]
    x_b = trace[:, j]
    d_a = np.asarray(probe(x_a, carry, p, p_loop)).reshape(-1)
    d_b = np.asarray(probe(x_b, carry, p, p_loop)).reshape(-1)
    ax_a = float(_diag(d_a, "rho_port1")[0])
    ax_b = float(_diag(d_b, "rho_port1")[0])
    s = 1.0 if ax_a == ax_b else min(max(ax_a / (ax_a - ax_b), 0.0), 1.0)
    return t_i + (j + s) * h, d_a + s * (d_b - d_a)


def _abort_reason(kind, scenario, d, t, range0, saturated_fraction: float) -> str:
    veh = scenario.chaser.vehicle
    acc, alpha = authority(veh)
    if kind == "drift":
        text = (f"the chaser drifted away: range {np.linalg.norm(_diag(d, 'rho_port1')):.1f} m "
                f"at t = {t:.1f} s, more than {DRIFT_FACTOR:g} x the initial {range0:.1f} m")
        if saturated_fraction > 0.5:
            text += (f" (the thrusters were saturated {100 * saturated_fraction:.0f} % of the "
                     "time: beyond the thruster authority)")
        return text
    return (f"beyond the thruster authority: from t = {t - SATURATION_ABORT_S:.1f} s to "
            f"{t:.1f} s following the target port alone needed more than full thrust (duty "
            f"{float(_diag(d, 'follow_saturation')[0]):.2f} of the busiest thruster with the "
            f"per-axis allocation, before any error is removed); the layout gives at least "
            f"{acc:.4f} m/s^2 along every axis and {math.degrees(alpha):.3f} deg/s^2 about "
            "every axis")
