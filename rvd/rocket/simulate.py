r"""Fly a rocket scenario (:mod:`rvd.rocket.scenario`) on the 19-state rigid-rocket model.

The closed loop (thrust curve, steering law, attitude loop) is one CasADi expression of the
time-augmented state :math:`z = (x, t)`; a fixed-step RK4 step of it
(:func:`rvd.integrators.step_function`) is taken from breakpoint to breakpoint (thrust-curve
rows, burnout, the guidance's kick times, so that no step straddles a jump), and the events
(apogee, impact) are located inside the step where they occur by the secant method on the step
length.

Steering (guided modes): a commanded nose direction :math:`\hat d` (pitch programme: pitch
:math:`\theta_c(t)` above the horizon at the launch azimuth; gravity turn: vertical, a linear
pitch-over, then the Earth-relative velocity). In body axes :math:`\hat d_b = A_V\hat d`; the
attitude loop asks for :math:`\dot q = \omega_n^2(-d_{b,z}) - 2\zeta\omega_n q`,
:math:`\dot r = \omega_n^2 d_{b,y} - 2\zeta\omega_n r` and gets it from the gimbal,
:math:`\sin\delta = I\dot\omega/(|x_e|F)`, limited to the vehicle's range. Roll is not controlled
(the book's model has no roll moment from a gimbal).

Round Earth: the horizontal frame is the local one of the position
(:func:`rvd.rocket.frames.C_ned_from_eci`); flat Earth: the launch point's, fixed, with
homogeneous gravity :math:`g_0 = 9.80665` m/s² (CGPM 1901 standard gravity) along its down
axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rvd import gravity
from rvd.constants import OMEGA_EARTH
from rvd.errors import SolveError
from rvd.integrators import step_function
from rvd.rocket import eom
from rvd.rocket import frames as rf
from rvd.rocket.scenario import RocketScenario

__all__ = ["G0", "RocketRun", "initial_state", "simulate_rocket", "environment_parameters"]

#: standard gravity [m/s^2] (3rd CGPM, 1901), the homogeneous field of a flat Earth
G0 = 9.80665
#: standard sea-level pressure [Pa] (US Standard Atmosphere 1976)
P_SEA_LEVEL = 101325.0


@dataclass
class RocketRun:
    """One flight: ``status`` (burnout, apogee, impact, time limit), sampled outputs."""

    scenario: RocketScenario
    status: str
    reason: str
    t: np.ndarray
    states: np.ndarray  # (n, 19)
    series: dict = field(default_factory=dict)

    @property
    def orthogonality_error_max(self) -> float:
        return float(np.max(self.series["orthogonality_error"]))


def environment_parameters(scenario: RocketScenario) -> dict:
    """The environment blocks of :data:`rvd.rocket.eom.PARAMETER_BLOCKS` for a scenario."""
    field_name = "j2" if scenario.gravity == "j2" else "point_mass"
    fld = gravity.load_field(field_name)
    up = _up_eci(scenario)
    return {
        "mu": fld.mu, "j2": fld.j2 if scenario.gravity == "j2" else 0.0,
        "radius_gravity": fld.radius, "g_uniform_eci": -G0 * up,
        "omega_earth": OMEGA_EARTH if scenario.rotation else 0.0,
        "radius_earth": fld.radius, "pressure_sea_level": P_SEA_LEVEL,
        "atmosphere_on": 1.0 if scenario.atmosphere else 0.0,
    }


def _up_eci(s: RocketScenario) -> np.ndarray:
    cl, sl = math.cos(s.latitude), math.sin(s.latitude)
    return np.array([cl * math.cos(s.longitude), cl * math.sin(s.longitude), sl])


def launch_frame(s: RocketScenario) -> np.ndarray:
    """``C_ned_from_eci`` of the launch point at t = 0 (H_G = 0: ECI = ECEF then)."""
    return np.asarray(ca.DM(rf.C_ned_from_ecef(s.latitude, s.longitude)))


def initial_state(s: RocketScenario, p_env: dict) -> np.ndarray:
    """At rest on the pad relative to the (rotating) Earth, nose at (azimuth, elevation)."""
    radius = p_env["radius_earth"] + s.altitude_m
    r0 = radius * _up_eci(s)
    A_H = launch_frame(s)
    A_VH = np.asarray(ca.DM(rf.C_body_from_ned(s.azimuth, s.elevation, 0.0)))
    A_V = A_VH @ A_H
    v_eci = np.cross([0.0, 0.0, p_env["omega_earth"]], r0)
    return np.concatenate([A_V @ v_eci, np.zeros(3), A_V.reshape(-1, order="F"), r0,
                           [s.vehicle.total_mass_kg]])


def _horizon(s: RocketScenario, r_eci):
    if s.earth == "flat":
        return ca.DM(launch_frame(s))
    return rf.C_ned_from_eci(r_eci)


def _altitude(s: RocketScenario, r_eci, p_env):
    if s.earth == "flat":
        up = _up_eci(s)
        r0 = (p_env["radius_earth"] + s.altitude_m) * up
        return s.altitude_m + ca.dot(ca.DM(up), r_eci - ca.DM(r0))
    return ca.norm_2(r_eci) - p_env["radius_earth"]


def _mass_flow(s: RocketScenario, t, burning):
    """The thrust curve at ``t``; ``burning`` (1 or 0) is the segment's flag (the steps are
    aligned with burnout, so an RK stage at the end point of the last burning step still sees
    the burn, and none after it does)."""
    tab = s.vehicle.mass_flow_table
    t_in = ca.fmin(ca.fmax(t, 0), float(tab[-1, 0]))
    return burning * ca.pw_lin(t_in, ca.DM(tab[:, 0]), ca.DM(tab[:, 1]))


def _commanded_direction(s: RocketScenario, t, r_eci, v_rel_eci, A_H, turning):
    def nose(pitch):
        d_ned = ca.vertcat(ca.cos(pitch) * math.cos(s.azimuth),
                           ca.cos(pitch) * math.sin(s.azimuth), -ca.sin(pitch))
        return A_H.T @ d_ned

    if s.mode == "pitch_programme":
        tp, pp = s.programme_t, s.programme_pitch
        pitch = ca.if_else(t >= float(tp[-1]), float(pp[-1]),
                           ca.pw_lin(t, ca.DM(tp), ca.DM(pp)))
        return nose(pitch), ca.jacobian(pitch, t)
    # gravity turn
    t1, t2 = s.kick_time_s, s.kick_time_s + s.kick_duration_s
    frac = ca.fmin(ca.fmax((t - t1) / (t2 - t1), 0), 1)
    pitch = s.elevation + frac * (s.kick_pitch - s.elevation)
    speed = ca.norm_2(v_rel_eci)
    along = v_rel_eci / ca.fmax(speed, 1e-6)
    follow = ca.logic_and(turning > 0, speed > 1.0)
    return ca.if_else(follow, along, nose(pitch)), ca.if_else(follow, 0, ca.jacobian(pitch, t))


def closed_loop_function(s: RocketScenario, p_env: dict, attitude: str = "dcm") -> ca.Function:
    """``rvd_rocket_closed_loop``: (z = (x, t), phase, p) -> (zdot, u): the scenario's loop;
    ``phase`` = (burning, turning): flags held over a segment between breakpoints (the thrust
    curve is on; the gravity turn follows the velocity)."""
    gkind = "uniform" if s.earth == "flat" else "spherical"
    model = eom.rigid_rocket_model(gkind, attitude)
    nx = model.nx
    z = ca.SX.sym("z", nx + 1)
    p = ca.SX.sym("p", model.n_p)
    x, t = z[:nx], z[nx]
    phase = ca.SX.sym("phase", 2)
    C = ca.reshape(x[6:15], 3, 3)
    omega, r_eci = x[3:6], x[15:18]
    mdot = _mass_flow(s, t, phase[0])
    veh = s.vehicle
    if s.mode == "none":
        gimbal = ca.vertcat(0, 0)
    else:
        v_eci = C.T @ x[0:3]
        v_rel = v_eci - ca.cross(ca.DM([0, 0, p_env["omega_earth"]]), r_eci)
        d_eci, pitch_rate = _commanded_direction(s, t, r_eci, v_rel, _horizon(s, r_eci),
                                                 phase[1])
        d_b = C @ d_eci
        wn, zeta = s.natural_frequency, s.damping_ratio
        inertia, _ = eom.inertia_of_mass(x[18], veh.total_mass_kg, veh.empty_mass_kg,
                                         ca.DM(veh.inertia_full), ca.DM(veh.inertia_empty))
        acc_q = wn**2 * (-d_b[2]) + 2 * zeta * wn * (pitch_rate - omega[1])
        acc_r = wn**2 * d_b[1] - 2 * zeta * wn * omega[2]
        thrust = mdot * veh.exhaust_velocity_m_s + veh.exit_pressure_pa * veh.exit_area_m2
        arm = -float(veh.nozzle_exit_m[0]) * ca.fmax(thrust, 1.0)
        lim = math.sin(veh.max_gimbal_rad)
        s_p = ca.fmin(ca.fmax(inertia[1] * acc_q / arm, -lim), lim)
        s_y = ca.fmin(ca.fmax(inertia[2] * acc_r / arm, -lim), lim)
        on = mdot > 0
        gimbal = ca.vertcat(ca.if_else(on, ca.asin(s_p), 0), ca.if_else(on, ca.asin(s_y), 0))
    u = ca.vertcat(mdot, gimbal)
    xdot = model.f(x, u, p)
    return ca.Function("rvd_rocket_closed_loop", [z, phase, p],
                       [ca.vertcat(xdot, 1), u], ["z", "phase", "p"], ["zdot", "u_applied"])


def output_function(s: RocketScenario, p_env: dict) -> ca.Function:
    """``rvd_rocket_outputs``: z -> altitude, speeds, flight-path angle, Euler angles, ..."""
    z = ca.SX.sym("z", 20)
    x, t = z[:19], z[19]
    C = ca.reshape(x[6:15], 3, 3)
    r_eci = x[15:18]
    v_eci = C.T @ x[0:3]
    w_e = p_env["omega_earth"]
    v_rel = v_eci - ca.cross(ca.DM([0, 0, w_e]), r_eci)
    A_H = _horizon(s, r_eci)
    v_ned = A_H @ v_rel
    speed = ca.norm_2(v_rel)
    eul = rf.euler_angles_from_dcm(C @ A_H.T)
    gamma = ca.if_else(speed > 1e-3, ca.atan2(-v_ned[2], ca.norm_2(v_ned[0:2])), eul[1])
    h_g = rf.greenwich_hour_angle(t, w_e)
    geo = rf.latitude_longitude(rf.C_ecef_from_eci(h_g) @ r_eci)
    v_body_rel = C @ v_rel
    alpha = ca.atan2(ca.norm_2(v_body_rel[1:3]), v_body_rel[0])
    outs = [_altitude(s, r_eci, p_env), speed, ca.norm_2(v_eci), gamma, eul,
            geo[1:3], rf.orthogonality_error(C), alpha, -v_ned[2]]
    names = ["altitude", "speed", "inertial_speed", "gamma", "euler", "lat_lon", "ortho",
             "alpha", "altitude_rate"]
    return ca.Function("rvd_rocket_outputs", [z], outs, ["z"], names)


def _series(run_z: np.ndarray, out_f: ca.Function) -> dict:
    fm = out_f.map(run_z.shape[0])
    res = fm.call({"z": ca.DM(run_z.T)})
    get = {k: np.asarray(v) for k, v in res.items()}
    euler = get["euler"]
    singular = euler[3] < rf.EULER_SINGULAR_COS
    yaw = np.where(singular, np.nan, np.degrees(euler[0]))
    bank = np.where(singular, np.nan, np.degrees(euler[2]))
    return {
        "altitude_m": get["altitude"].ravel(), "speed_m_s": get["speed"].ravel(),
        "inertial_speed_m_s": get["inertial_speed"].ravel(),
        "flight_path_angle_deg": np.degrees(get["gamma"].ravel()),
        "pitch_deg": np.degrees(euler[1]), "yaw_deg": yaw, "bank_deg": bank,
        "attitude_singular": singular,
        "latitude_deg": np.degrees(get["lat_lon"][0]),
        "longitude_deg": np.degrees(get["lat_lon"][1]),
        "orthogonality_error": get["ortho"].ravel(),
        "angle_of_attack_deg": np.degrees(get["alpha"].ravel()),
        "altitude_rate_m_s": get["altitude_rate"].ravel(),
    }


def _breakpoints(s: RocketScenario) -> list[float]:
    pts = set(float(t) for t in s.vehicle.mass_flow_table[:, 0])
    if s.mode == "gravity_turn":
        pts |= {s.kick_time_s, s.kick_time_s + s.kick_duration_s}
    if s.mode == "pitch_programme":
        pts |= set(float(t) for t in s.programme_t if t > 0)
    pts.add(s.max_time_s)
    return sorted(t for t in pts if 0 < t <= s.max_time_s)


def simulate_rocket(s: RocketScenario, *, interrupt=None) -> RocketRun:
    """Fly ``s`` (module text). Raises :class:`SolveError` on an integration failure (a
    non-finite state, or the orthogonality monitor (4.1-17) checked at every output sample
    above ``s.orthogonality_tolerance``)."""
    p_env = environment_parameters(s)
    p = eom.parameter_vector({**s.vehicle.parameters(), **p_env})
    loop = closed_loop_function(s, p_env)
    zdot_only = ca.Function("rvd_rocket_closed_loop_zdot", [loop.sx_in(0), loop.sx_in(1),
                                                           loop.sx_in(2)],
                            [loop.call(loop.sx_in())[0]], ["x", "u", "p"], ["xdot"])
    step = step_function(zdot_only, "rk4")
    out_f = output_function(s, p_env)
    ev = ca.Function("ev", [out_f.sx_in(0)], [out_f.call([out_f.sx_in(0)])[0],
                                               out_f.call([out_f.sx_in(0)])[8]])
    pdm = ca.DM(p)
    phase = ca.DM.zeros(2, 1)

    def advance(z, h):
        return np.asarray(step(z, phase, pdm, h)).ravel()

    def events(z):
        a, ad = ev(z)
        return float(a), float(ad)

    z = np.r_[initial_state(s, p_env), 0.0]
    t_burn = s.vehicle.burn_time_s
    samples = [z.copy()]
    next_out = s.output_step_s
    status, reason = "time limit", f"max_time_s = {s.max_time_s:g} s reached"
    alt, alt_rate = events(z)
    climbed = False
    t_start = 0.0
    t_turn = s.kick_time_s + s.kick_duration_s
    for t_end in _breakpoints(s):
        mid = 0.5 * (t_start + t_end)
        phase = ca.DM([1.0 if mid < t_burn else 0.0,
                       1.0 if s.mode == "gravity_turn" and mid > t_turn else 0.0])
        t_start = t_end
        done = False
        while z[19] < t_end - 1e-12:
            if interrupt is not None:
                interrupt()
            h = min(s.step_s, t_end - z[19])
            z_new = advance(z, h)
            if not np.all(np.isfinite(z_new)):
                raise SolveError(f"integration failed at t = {z[19]:.6g} s: the state is not "
                                 "finite (step_s too large?)")
            a_new, ad_new = events(z_new)
            climbed = climbed or a_new > s.altitude_m + 1.0
            hit = None
            if climbed and a_new < 0.0 <= alt:
                hit = ("impact", lambda zz: events(zz)[0], alt, a_new)
            elif s.stop == "apogee" and climbed and alt_rate > 0 >= ad_new:
                hit = ("apogee", lambda zz: events(zz)[1], alt_rate, ad_new)
            if hit is not None:
                name, g, g0, g1 = hit
                z_new = _locate(advance, z, h, g, g0, g1)
                status = name
                reason = (f"apogee at {events(z_new)[0] / 1e3:.3f} km" if name == "apogee"
                          else "ground impact (altitude 0)")
                samples.append(z_new)
                z = z_new
                done = True
                break
            z, alt, alt_rate = z_new, a_new, ad_new
            if z[19] >= next_out - 1e-9:
                _check_orthogonality(s, z)
                samples.append(z.copy())
                next_out += s.output_step_s
        if done:
            break
        if s.stop == "burnout" and abs(z[19] - t_burn) < 1e-9:
            status, reason = "burnout", f"end of the thrust curve at t = {t_burn:g} s"
            break
    if samples[-1][19] != z[19]:
        samples.append(z.copy())
    _check_orthogonality(s, z)
    Z = np.array(samples)
    run = RocketRun(s, status, reason, Z[:, 19], Z[:, :19], _series(Z, out_f))
    run.series["mass_kg"] = Z[:, 18].copy()
    return run


def _check_orthogonality(s: RocketScenario, z: np.ndarray) -> None:
    """The monitor (4.1-17) during the run: above the scenario's tolerance the integration has
    failed (:class:`SolveError`, exit 3)."""
    C = z[6:15].reshape(3, 3, order="F")
    err = float(np.abs(C @ C.T - np.eye(3)).max())
    if not err <= s.orthogonality_tolerance:
        raise SolveError(f"integration failed at t = {z[19]:.6g} s: orthogonality error "
                         f"max|A_V A_V^T - U| = {err:.3g} exceeds run.orthogonality_tolerance = "
                         f"{s.orthogonality_tolerance:g} (Cornelisse 4.1-17): reduce run.step_s")


def _locate(advance, z, h, g, g0, g1, iterations: int = 30):
    """The state where ``g`` crosses zero inside the step ``(z, h)``: secant on the step
    length (``g0 = g(z)``, ``g1 = g(z after h)``, of opposite signs), kept bracketed."""
    lo, hi, glo, ghi = 0.0, h, g0, g1
    best = advance(z, h)
    for _ in range(iterations):
        tau = hi - ghi * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        best = advance(z, tau)
        gt = g(best)
        if abs(gt) < 1e-9 or hi - lo < 1e-12:
            break
        if (gt > 0) == (glo > 0):
            lo, glo = tau, gt
        else:
            hi, ghi = tau, gt
    return best
