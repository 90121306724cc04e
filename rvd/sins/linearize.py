r"""Trim and automatic linearization of the flat-Earth aircraft model in the paper's error
coordinates, and its modes.

Coordinates (lovren_pieper_1997_sins_flat_earth §3.1, digest §3.1, Table I):
:math:`z = [\Delta V, \Delta\beta, \Delta\alpha, \Delta\omega_{xb}, \Delta\omega_{yb},
\Delta\omega_{zb}, \phi_{xb}, \phi_{yb}, \phi_{zb}]`, :math:`\Delta u = [\delta_a, \delta_e,
\delta_r, \delta_{th}]`, with the body attitude error :math:`\phi^b` defined by
:math:`C_i^{b'} = (I - [\phi^b\times])C_i^b`. The model carries Euler angles; to first order
:math:`\phi^b = H(\phi_E,\theta_E)\Delta(\phi_E,\theta_E,\psi_E)` (digest (1.2b)), so at a
steady reference (constant roll and pitch: straight flight and steady turns)

.. math::
    A = T A_E T^{-1},\quad B = T B_E,\quad T = \mathrm{blkdiag}(I_6, H),

with :math:`A_E, B_E` the CasADi Jacobians of :func:`rvd.sins.equations.aircraft_xdot`
(digest §3.8). The gyro errors (28) and accelerometer errors (67) enter the navigation
equations only (R13): :math:`E_g = T\,\partial\dot x/\partial\omega_{meas}`,
:math:`E_a = T\,\partial\dot x/\partial f_{meas}`, the Jacobians of the mechanization
:func:`rvd.sins.equations.navigation_xdot` with respect to its IMU inputs (zero in the moment
rows: the airframe does not feel a sensor error).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rvd.errors import InputError, SolveError
from rvd.sins import equations as eq
from rvd.sins.aircraft import G0, Aircraft

__all__ = ["LINEAR_STATE_NAMES", "LINEAR_STATE_UNITS", "Linearization", "Trim", "classify_modes",
           "jacobian_function", "linearize", "trim"]

LINEAR_STATE_NAMES = ("dV", "dbeta", "dalpha", "dp", "dq", "dr", "phi_x", "phi_y", "phi_z")
LINEAR_STATE_UNITS = ("m/s", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad", "rad", "rad")
CONTROL_NAMES = eq.CONTROL_NAMES
#: the trim's unknowns, in the root finder's order
TRIM_UNKNOWNS = ("angle_of_attack", "roll", "pitch", "aileron", "elevator", "rudder",
                 "throttle")


def _transform(euler):
    T = ca.SX.eye(9)
    T[6:9, 6:9] = eq.euler_rate_matrix(euler)
    return T


@functools.cache
def jacobian_function() -> ca.Function:
    r"""``rvd_sins_linear_model``: (x, u, p) -> (A, B, E_g, E_a) in the paper's coordinates at
    a steady reference ``x, u`` (Jacobians of the model, then :math:`T(\cdot)T^{-1}`)."""
    x, u, p = ca.SX.sym("x", eq.NX), ca.SX.sym("u", eq.NU), ca.SX.sym("p", eq.NP)
    xdot = eq.aircraft_xdot(x, u, p)[0:9]
    T = _transform(x[6:9])
    A = T @ ca.jacobian(xdot, x[0:9]) @ ca.inv(T)
    B = T @ ca.jacobian(xdot, u)
    # the mechanization's Jacobians with respect to what the IMU measures
    t = eq.aircraft_terms(x, u, p)
    fm, wm = ca.SX.sym("f_meas", 3), ca.SX.sym("omega_meas", 3)
    nav = eq.navigation_xdot(ca.vertcat(x[0:3], x[6:12]), fm, wm, eq.params(p)["g"])
    nav9 = ca.vertcat(nav[0:3], ca.SX.zeros(3), nav[3:6])
    sub = [ca.vertcat(fm, wm)], [ca.vertcat(t["f_body"], x[3:6])]
    E_g = T @ ca.substitute([ca.jacobian(nav9, wm)], *sub)[0]
    E_a = T @ ca.substitute([ca.jacobian(nav9, fm)], *sub)[0]
    return ca.Function("rvd_sins_linear_model", [x, u, p], [A, B, E_g, E_a],
                       ["x", "u", "p"], ["A", "B", "E_g", "E_a"])


@functools.cache
def _xdot_function() -> ca.Function:
    return eq.aircraft_function()


# --------------------------------------------------------------------------------------------
# Trim
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trim:
    """A steady flight condition: the model's x (12) and u (4), and the condition asked for."""

    aircraft: Aircraft
    x: np.ndarray
    u: np.ndarray
    p: np.ndarray
    speed: float
    altitude: float
    rho: float
    flight_path_angle: float
    turn_rate: float
    residual: float
    iterations: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def alpha(self) -> float:
        return float(self.x[2])

    def table(self) -> dict[str, float]:
        """Named values (SI; angles also in degrees) for listings and JSON."""
        x, u = self.x, self.u
        out = {"speed_m_s": self.speed, "altitude_m": self.altitude, "rho_kg_m3": self.rho,
               "flight_path_angle_deg": math.degrees(self.flight_path_angle),
               "turn_rate_deg_s": math.degrees(self.turn_rate)}
        for name, value in (("angle_of_attack", x[2]), ("sideslip", x[1]), ("roll", x[6]),
                            ("pitch", x[7]), ("aileron", u[0]), ("elevator", u[1]),
                            ("rudder", u[2])):
            out[f"{name}_rad"] = float(value)
            out[f"{name}_deg"] = math.degrees(float(value))
        out.update({"p_rad_s": float(x[3]), "q_rad_s": float(x[4]), "r_rad_s": float(x[5]),
                    "throttle": float(u[3]),
                    "thrust_n": float(u[3]) * self.aircraft.max_thrust,
                    "CL": float(self.extra.get("CL", math.nan)),
                    "load_factor": float(self.extra.get("load_factor", math.nan)),
                    "trim_residual": self.residual})
        return out


def _trim_state(z, V, turn_rate, altitude):
    alpha, roll, pitch = z[0], z[1], z[2]
    euler = ca.vertcat(roll, pitch, 0)
    omega = eq.euler_rate_matrix(euler) @ ca.vertcat(0, 0, turn_rate)
    return ca.vertcat(V, 0, alpha, omega, euler, 0, 0, -altitude)


@functools.cache
def _trim_solver(max_iter: int):
    z = ca.SX.sym("z", 7)
    cond = ca.SX.sym("cond", 4)  # V, gamma, turn rate, altitude
    p = ca.SX.sym("p", eq.NP)
    x = _trim_state(z, cond[0], cond[2], cond[3])
    u = z[3:7]
    xdot = eq.aircraft_xdot(x, u, p)
    g = eq.params(p)["g"]
    # V-dot/g, beta-dot, alpha-dot, omega-dot, and the climb rate -(down rate) = V sin(gamma)
    res = ca.vertcat(xdot[0] / g, xdot[1], xdot[2], xdot[3:6],
                     (-xdot[11] - cond[0] * ca.sin(cond[1])) / cond[0])
    G = ca.Function("rvd_aircraft_trim_residual", [z, ca.vertcat(cond, p)], [res])
    solver = ca.rootfinder("rvd_aircraft_trim", "newton", G,
                           {"abstol": 1e-13, "max_iter": max_iter, "error_on_fail": False})
    return solver, G


def stall_speed(aircraft: Aircraft, rho: float, load_factor: float = 1.0,
                flight_path_angle: float = 0.0, g: float = G0) -> float:
    r"""Speed at which the lift coefficient needed, :math:`n\,mg\cos\gamma/(\bar qS)`, reaches
    ``CL_max`` of the file (thrust's share of the lift neglected)."""
    return math.sqrt(2 * load_factor * aircraft.mass * g * math.cos(flight_path_angle)
                     / (rho * aircraft.wing_area * aircraft.CL_max))


def trim(aircraft: Aircraft, speed: float, altitude: float = 0.0, *,
         flight_path_angle: float = 0.0, turn_rate: float = 0.0, rho: float | None = None,
         max_iter: int = 50, check_limits: bool = True) -> Trim:
    r"""Steady flight at airspeed ``speed`` [m/s]: straight (``turn_rate`` = 0) or a steady
    turn at ``turn_rate`` [rad/s] (zero sideslip), climbing at ``flight_path_angle`` [rad].

    Unknowns: :math:`\alpha, \phi_E, \theta_E, \delta_a, \delta_e, \delta_r, \delta_{th}`
    (β = 0, the body rates :math:`H(\phi_E,\theta_E)[0, 0, \dot\psi]^T` of the turn). Equations:
    :math:`\dot V = \dot\beta = \dot\alpha = 0`, :math:`\dot\omega = 0` (the trim conditions of
    (16), (78)) and the climb rate :math:`V\sin\gamma`; solved by CasADi's Newton root finder
    from the small-angle estimate. The density is the standard atmosphere's at ``altitude``
    (:func:`rvd.sins.aircraft.isa_density`) unless ``rho`` is given.

    Raises :class:`InputError` (exit 2) for a speed below the stall speed of the condition, or
    a trim beyond the file's limits (throttle outside [0, 1], a deflection or alpha beyond its
    limit); :class:`SolveError` (exit 3) when Newton's method does not converge.
    """
    from rvd.sins.aircraft import isa_density

    for label, value in (("speed", speed), ("altitude", altitude),
                         ("flight path angle", flight_path_angle), ("turn rate", turn_rate)):
        if not math.isfinite(value):
            raise InputError(f"{label} must be finite, got {value!r}")
    if speed <= 0:
        raise InputError(f"--speed-m-s {speed!r} must be positive")
    if abs(flight_path_angle) >= math.radians(30):
        raise InputError(f"--flight-path-angle-deg {math.degrees(flight_path_angle):g} must be "
                         "within +-30 deg")
    rho = isa_density(altitude) if rho is None else float(rho)
    g = G0
    bank_est = math.atan(speed * turn_rate / g)
    load = 1.0 / math.cos(bank_est)
    if abs(math.degrees(bank_est)) > 75:
        raise InputError(f"turn rate {math.degrees(turn_rate):g} deg/s at {speed:g} m/s needs a "
                         f"bank of {math.degrees(bank_est):.1f} deg (above 75 deg)")
    v_stall = stall_speed(aircraft, rho, load, flight_path_angle, g)
    qS = 0.5 * rho * speed**2 * aircraft.wing_area
    CL_needed = load * aircraft.mass * g * math.cos(flight_path_angle) / qS
    if CL_needed > aircraft.CL_max:
        raise InputError(f"speed {speed:g} m/s is below the stall speed {v_stall:.2f} m/s of "
                         f"{aircraft.name!r} for this trim (C_L needed {CL_needed:.3f} > CL_max "
                         f"{aircraft.CL_max:g}, load factor {load:.3f})")
    a = aircraft.aero
    alpha0 = (CL_needed - a["CL0"]) / a["CL_alpha"]
    de0 = -(a["CM0"] + a["CM_alpha"] * alpha0) / a["CM_de"] if a["CM_de"] else 0.0
    CD_est = a["CD0"] + a["CD_alpha"] * alpha0
    th0 = (CD_est * qS + aircraft.mass * g * math.sin(flight_path_angle)) / aircraft.max_thrust
    z0 = np.array([alpha0, bank_est, alpha0 + flight_path_angle, 0.0, de0, 0.0, th0])
    p = aircraft.parameters(rho, g)
    cond = np.array([speed, flight_path_angle, turn_rate, altitude])
    solver, G = _trim_solver(int(max_iter))
    z = np.asarray(solver(z0, np.r_[cond, p])).ravel()
    stats = solver.stats()
    res = np.asarray(G(z, np.r_[cond, p])).ravel()
    resnorm = float(np.max(np.abs(res))) if np.all(np.isfinite(res)) else math.inf
    if not (stats.get("success", False) and np.all(np.isfinite(z)) and resnorm < 1e-9):
        raise SolveError(f"trim of {aircraft.name!r} at {speed:g} m/s did not converge "
                         f"(Newton, {stats.get('iter_count', '?')} iterations, "
                         f"{stats.get('return_status', 'failed')}, residual {resnorm:.3g})")
    x = np.asarray(_trim_state(ca.DM(z), speed, turn_rate, altitude)).ravel()
    u = z[3:7]
    tr = Trim(aircraft=aircraft, x=x, u=u, p=p, speed=float(speed), altitude=float(altitude),
              rho=rho, flight_path_angle=float(flight_path_angle), turn_rate=float(turn_rate),
              residual=resnorm, iterations=int(stats.get("iter_count", 0)),
              extra={"CL": float(a["CL0"] + a["CL_alpha"] * z[0] + a["CL_de"] * z[4]
                                 + a["CL_V"] * (speed / aircraft.speed_ref - 1)
                                 + a["CL_q"] * aircraft.chord * x[4] / (2 * speed)),
                     "load_factor": load})
    if check_limits:
        _check_limits(tr)
    return tr


def _check_limits(tr: Trim) -> None:
    ac = tr.aircraft
    what = f"trim of {ac.name!r} at {tr.speed:g} m/s is unreachable"
    th = float(tr.u[3])
    if not 0.0 <= th <= 1.0:
        raise InputError(f"{what}: it needs throttle {th:.3f} (outside [0, 1]; thrust "
                         f"{th * ac.max_thrust:.0f} N of propulsion.max_thrust_n "
                         f"{ac.max_thrust:g} N)")
    for name, value, limit, key in (("angle of attack", tr.x[2], ac.alpha_max, "alpha_max_deg"),
                                    ("aileron", tr.u[0], ac.aileron_max, "aileron_max_deg"),
                                    ("elevator", tr.u[1], ac.elevator_max, "elevator_max_deg"),
                                    ("rudder", tr.u[2], ac.rudder_max, "rudder_max_deg")):
        if abs(value) > limit:
            raise InputError(f"{what}: it needs {name} {math.degrees(value):.2f} deg, beyond "
                             f"limits.{key} = {math.degrees(limit):g} deg")


# --------------------------------------------------------------------------------------------
# Linearization and modes
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Linearization:
    """A, B, E_g, E_a in the paper's coordinates (:data:`LINEAR_STATE_NAMES`) at a trim."""

    trim: Trim
    A: np.ndarray
    B: np.ndarray
    E_g: np.ndarray
    E_a: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def modes(self) -> list[dict]:
        return classify_modes(self.A)

    @property
    def psi_map(self) -> np.ndarray:
        r"""(3 x 9): :math:`\psi^w` (wind frame relative to the body, Table I) from z, the
        exact form of (42): :math:`[-\Delta\alpha\sin\beta_0, -\Delta\alpha\cos\beta_0,
        \Delta\beta]`."""
        beta = float(self.trim.x[1])
        M = np.zeros((3, 9))
        M[0, 2], M[1, 2], M[2, 1] = -math.sin(beta), -math.cos(beta), 1.0
        return M

    @property
    def theta_map(self) -> np.ndarray:
        r"""(3 x 9): :math:`\theta^w = \psi^w + C_b^w\phi^b` (the wind frame's attitude error
        relative to NED, Table I; digest (1.2a))."""
        C = np.asarray(eq.C_wind_from_body(float(self.trim.x[2]), float(self.trim.x[1])),
                       float)
        M = self.psi_map.copy()
        M[:, 6:9] += C
        return M


def linearize(tr: Trim) -> Linearization:
    """The automatic linear model at trim ``tr`` (:func:`jacobian_function`)."""
    A, B, E_g, E_a = (np.asarray(m) for m in jacobian_function()(tr.x, tr.u, tr.p))
    return Linearization(tr, A, B, E_g, E_a)


_LON = (0, 2, 4, 7)  # dV, dalpha, dq, phi_y
_LAT = (1, 3, 5, 6, 8)  # dbeta, dp, dr, phi_x, phi_z


def classify_modes(A: np.ndarray, zero_tol: float = 1e-7) -> list[dict]:
    """The eigenvalues of ``A`` (paper coordinates) named by mode: each eigenvector's share in
    the longitudinal states (dV, dalpha, dq, phi_y, each scaled to comparable units) decides
    longitudinal or lateral; longitudinal pairs: the faster is the short period, the slower the
    phugoid; lateral: the oscillatory pair is the Dutch roll, the fastest real root the roll
    subsidence, the slowest non-zero real root the spiral, a zero root the heading.
    Returns one dict per eigenvalue (a conjugate pair once, with + imaginary part):
    ``mode, real, imag, omega_n, zeta, time_constant_s``."""
    lam, vec = np.linalg.eig(A)
    scale = np.array([50.0, 1, 1, 1, 1, 1, 1, 1, 1])  # dV in units of ~V
    out = []
    for k, lk in enumerate(lam):
        if lk.imag < -1e-12:
            continue
        v = vec[:, k] / scale
        w = np.abs(v) ** 2
        lon = float(np.sum(w[list(_LON)]) / np.sum(w))
        out.append({"eigenvalue": complex(lk), "longitudinal_share": lon})
    lon_osc = sorted([m for m in out if m["longitudinal_share"] > 0.5
                      and abs(m["eigenvalue"].imag) > 1e-9], key=lambda m: -abs(m["eigenvalue"]))
    lat_osc = [m for m in out if m["longitudinal_share"] <= 0.5
               and abs(m["eigenvalue"].imag) > 1e-9]
    lat_real = sorted([m for m in out if m["longitudinal_share"] <= 0.5
                       and abs(m["eigenvalue"].imag) <= 1e-9], key=lambda m: -abs(m["eigenvalue"]))
    lon_real = [m for m in out if m["longitudinal_share"] > 0.5
                and abs(m["eigenvalue"].imag) <= 1e-9]
    for i, m in enumerate(lon_osc):
        m["mode"] = ("short_period", "phugoid")[i] if i < 2 else f"longitudinal_{i}"
    for i, m in enumerate(lat_osc):
        m["mode"] = "dutch_roll" if i == 0 else f"lateral_oscillation_{i}"
    nonzero = [m for m in lat_real if abs(m["eigenvalue"]) > zero_tol]
    for m in lat_real:
        if abs(m["eigenvalue"]) <= zero_tol:
            m["mode"] = "heading"
    if nonzero:
        nonzero[0]["mode"] = "roll"
        if len(nonzero) > 1:
            nonzero[-1]["mode"] = "spiral"
        for i, m in enumerate(nonzero[1:-1]):
            m["mode"] = f"lateral_real_{i}"
    for i, m in enumerate(lon_real):
        m["mode"] = "heading" if abs(m["eigenvalue"]) <= zero_tol else f"longitudinal_real_{i}"
    rows = []
    for m in out:
        lk = m["eigenvalue"]
        wn = abs(lk)
        zero = wn <= zero_tol
        rows.append({"mode": m["mode"], "real": float(lk.real), "imag": float(lk.imag),
                     "omega_n": float(wn), "zeta": math.nan if zero else float(-lk.real / wn),
                     "time_constant_s": math.inf if zero else float(-1.0 / lk.real),
                     "longitudinal_share": m["longitudinal_share"]})
    order = ["short_period", "phugoid", "roll", "dutch_roll", "spiral", "heading"]
    rows.sort(key=lambda r: (order.index(r["mode"]) if r["mode"] in order else 99, r["mode"]))
    return rows
