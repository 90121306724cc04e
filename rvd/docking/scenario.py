r"""Docking-scenario files (``models/scenarios/*.toml``) -> a frozen, validated :class:`Scenario`.

A scenario is the last tens of metres of an approach: the target's orbit and attitude mode,
the two vehicles and their ports, the chaser's state relative to the target's port at t = 0,
the guidance settings and the capture envelope. Angles and rates in the file carry ``_deg`` /
``_deg_s``; the dataclasses hold radians (``*_rad``, ``*_rad_s``), except the guidance and
capture fields whose names end in ``_deg`` / ``_deg_s``, which stay in degrees as named, each
with a ``_rad`` / ``_rad_s`` property.

.. code-block:: toml

    # comment header: what the scenario demonstrates
    name = "lvlh_hold"
    description = "..."                      # optional
    time_limit_s = 1500.0                    # [1, 1e5]
    [orbit]            # the target's orbit at t = 0: the keys of an ocp file's [target]
    altitude_m = 400000.0                    #   (rvd.config), gravity "point_mass" | "j2";
    inclination_deg = 51.6                   #   the geodesic point starts at the target's CM
    gravity = "j2"
    drag = true                              # optional, default true: differential drag
                                             #   (read here; not an ocp [target] key)
    [target]
    vehicle = "target"     # a name in models/vehicles/, or a path (ends in .toml or holds a
    port = "forward"       #   "/") relative to this file's folder
    attitude = "lvlh"      # "lvlh" | "inertial" | "rotating"
    attitude_offset_deg = [0.0, 0.0, 0.0]    # optional: 3-2-1 yaw, pitch, roll of the target
                                             #   body relative to LVLH at t = 0
    rate_deg_s = [0.5, 0.0, 0.0]             # "rotating" only (required, non-zero, <= 10 deg/s):
                                             #   body rate relative to inertial, body axes
    hold_gain_1_s = 0.5                      # "lvlh" / "inertial" only (optional, (0, 1])
    [chaser]
    vehicle = "chaser"
    port = "forward"
    port_position_m = [30.0, 0.8, -0.6]      # chaser port centre - target port centre, target
                                             #   port frame (x > 0: in front of the port), <= 1 km
    port_velocity_m_s = [0.0, 0.0, 0.0]      # optional: its rate in that rotating frame
    attitude_error_deg = [3.0, -2.0, 4.0]    # optional: 3-2-1 of the chaser body relative to
                                             #   the aligned (mated) attitude
    rate_error_deg_s = [0.0, 0.0, 0.0]       # optional: body rate relative to the aligned
                                             #   attitude's rate, body axes, <= 10 deg/s
    [guidance]         # optional, every key optional (defaults and meaning: Guidance)
    [[guidance.gate]]  # optional; when given, the list replaces the default gates
    range_m = 30.0
    max_closing_speed_m_s = 0.10
    [capture]          # optional, every key optional (defaults: Capture)

Mating convention. Both port frames have x out of their own vehicle (rvd.docking.vehicles).
Mated, the ports face each other: the chaser port frame is the target port frame turned 180 deg
about their common z axis, :data:`C_TDOCK_FROM_CDOCK_MATED` = diag(-1, -1, 1) (x and y
reversed, z shared). This is the "fixed 180 deg flip" of ../shared/equations/henderson.md §6.1
(report silent on the mating convention): the aligned (desired) chaser attitude of Henderson
(6.3) is :math:`a_{1d} = a_2 c_2 F c_1^T`, i.e. ``C_tgt_from_body = c2 @ F @ c1.T``
(:func:`aligned_attitude`).

Every value is checked against its physical range and refused outside it (an
:class:`InputError` of one line naming the file and the key); unknown keys are refused with the
closest known key as a hint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rvd.approach.problem import TargetOrbit
from rvd.config import _read_description, _read_name, _read_target, read_problem_data
from rvd.docking.vehicles import (
    DockingPort,
    Vehicle,
    _frozen,
    _Reader,
    check_controllability,
    load_vehicle,
    norm3,
)
from rvd.errors import InputError
from rvd.frames import dcm_from_euler321

__all__ = ["ATTITUDE_MODES", "CAPTURE_RANGES", "C_TDOCK_FROM_CDOCK_MATED", "DEFAULT_GATES",
           "GATE_RANGES", "GRAVITY", "GUIDANCE_RANGES", "Capture",
           "ChaserSpec", "ChaserStart", "Gate", "Guidance", "Scenario", "TargetSpec",
           "aligned_attitude", "chaser_start", "load_scenario", "parse_scenario",
           "scenarios_dir"]

#: Target attitude modes: hold LVLH (ideal loop, :attr:`TargetSpec.hold_gain_1_s`), hold the
#: initial inertial attitude, or rotate torque-free from a given body rate.
ATTITUDE_MODES = ("lvlh", "inertial", "rotating")
#: Gravity models the docking simulation integrates.
GRAVITY = ("point_mass", "j2")
#: The chaser port frame in the target port frame when mated: 180 deg about the shared z axis.
C_TDOCK_FROM_CDOCK_MATED = _frozen(np.diag([-1.0, -1.0, 1.0]))

#: Physical ranges. Docking-phase distances (port offsets, gates) [m]; relative translation
#: speeds (initial state) and guidance/capture speeds [m/s]; angular rates [deg/s]; loop
#: rates [Hz]; the scenario's length [s]; loop gains [1/s] (above 1/s a gain outruns the
#: 0.5-2 s rate-loop time constants: not a docking loop).
MAX_PORT_DISTANCE_M = 1000.0
MAX_RELATIVE_SPEED_M_S = 2.0
MAX_DOCKING_SPEED_M_S = 1.0
MAX_RATE_DEG_S = 10.0
MAX_LOOP_RATE_HZ = 1000.0
MIN_TIME_LIMIT_S, MAX_TIME_LIMIT_S = 1.0, 1.0e5
MAX_GAIN_1_S = 1.0
MAX_TIME_CONSTANT_S = 100.0
MAX_LATERAL_OFFSET_M = 1.0
MAX_CORRIDOR_HALF_ANGLE_DEG = 60.0
MAX_MISALIGNMENT_DEG = 45.0
MAX_ATTITUDE_DEADBAND_DEG = 10.0
MAX_VELOCITY_DEADBAND_M_S = 0.1
#: 3-2-1 angle ranges [deg]: yaw and roll in [-180, 180], pitch in [-90, 90].
EULER_RANGES_DEG = ((-180.0, 180.0), (-90.0, 90.0), (-180.0, 180.0))
#: Relative tolerance of "integration rate = an integer multiple of the control rate".
RATE_RATIO_TOLERANCE = 1e-9

#: The keys of ``[guidance]``, in the order they are read: key -> (low, high, unit,
#: open_low): a value in (low, high] (``open_low``) or [low, high]; the defaults are those of
#: :class:`Guidance`. The two time constants must also be at least one control period, the
#: integration rate an integer multiple of the control rate. :mod:`rvd.schema` documents the
#: file format from this table.
GUIDANCE_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "control_rate_hz": (0.0, MAX_LOOP_RATE_HZ, "Hz", True),
    "integration_rate_hz": (0.0, MAX_LOOP_RATE_HZ, "Hz", True),
    "position_gain_1_s": (0.0, MAX_GAIN_1_S, "1/s", True),
    "velocity_time_constant_s": (0.0, MAX_TIME_CONSTANT_S, "s", True),
    "max_lateral_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", True),
    "corridor_half_angle_deg": (0.0, MAX_CORRIDOR_HALF_ANGLE_DEG, "deg", True),
    "attitude_gain_1_s": (0.0, MAX_GAIN_1_S, "1/s", True),
    "max_attitude_rate_deg_s": (0.0, MAX_RATE_DEG_S, "deg/s", True),
    "rate_time_constant_s": (0.0, MAX_TIME_CONSTANT_S, "s", True),
    "attitude_deadband_deg": (0.0, MAX_ATTITUDE_DEADBAND_DEG, "deg", False),
    "velocity_deadband_m_s": (0.0, MAX_VELOCITY_DEADBAND_M_S, "m/s", False),
    "contact_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", True),
    "corridor_margin_m": (0.0, MAX_LATERAL_OFFSET_M, "m", False),
}
#: The keys of each ``[[guidance.gate]]`` (both required), as :data:`GUIDANCE_RANGES`.
GATE_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "range_m": (0.0, MAX_PORT_DISTANCE_M, "m", True),
    "max_closing_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", True),
}
#: The keys of ``[capture]``, as :data:`GUIDANCE_RANGES` (defaults: :class:`Capture`); the
#: minimum closing speed must also be below the maximum.
CAPTURE_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "max_closing_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", True),
    "min_closing_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", False),
    "max_lateral_offset_m": (0.0, MAX_LATERAL_OFFSET_M, "m", True),
    "max_lateral_speed_m_s": (0.0, MAX_DOCKING_SPEED_M_S, "m/s", True),
    "max_misalignment_deg": (0.0, MAX_MISALIGNMENT_DEG, "deg", True),
    "max_relative_rate_deg_s": (0.0, MAX_RATE_DEG_S, "deg/s", True),
}


# --------------------------------------------------------------------------------------------
# Dataclasses
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Gate:
    """A closing-speed gate: inside ``range_m`` (port to port) close at most this fast."""

    range_m: float
    max_closing_speed_m_s: float


DEFAULT_GATES = (Gate(30.0, 0.10), Gate(10.0, 0.08), Gate(3.0, 0.05))


@dataclass(frozen=True)
class Guidance:
    r"""Guidance settings (defaults = the file's defaults).

    * ``control_rate_hz``: guidance/control update; ``integration_rate_hz``: the truth
      integration, an integer multiple of it (:attr:`integration_substeps`).
    * ``position_gain_1_s``: :math:`k` of henderson (5.15) with :math:`K_R = -k`: commanded
      rate of the control vector :math:`-k\bar\rho` (then capped, below);
      ``velocity_time_constant_s``: the velocity loop closes the delta-V (5.21) over this time.
    * ``gates`` (sorted by range, innermost first): a piecewise-constant closing-speed cap
      (:meth:`closing_speed_limit`): at port-to-port range r the gate with the smallest
      ``range_m >= r`` applies; beyond the outermost gate, the outermost gate's speed.
      A closer gate never allows a higher speed (checked).
    * ``max_lateral_speed_m_s``: cap on the commanded speed across the port axis;
      ``corridor_half_angle_deg``: closing is allowed only inside this cone about the target
      port axis; outside it the axial command is held at zero until the chaser is back inside.
    * ``attitude_gain_1_s``, ``max_attitude_rate_deg_s``: :math:`\Omega = \min(k\theta,
      \Omega_{max})` of henderson (6.8); ``rate_time_constant_s``: the rate loop closes
      (6.9) over this time.
    * ``attitude_deadband_deg``, ``velocity_deadband_m_s``: no command below these errors.
    * ``contact_speed_m_s`` (+): the least closing speed commanded inside the corridor, so that
      the exponential approach :math:`-k\bar\rho` reaches contact in finite time (at most the
      innermost gate's speed; inside the capture envelope's closing-speed interval).
    * ``corridor_margin_m`` (+): a lateral offset up to this is always inside the corridor
      (the cone's apex widened, so that closing is not stopped by metre-scale noise at the
      port).

    (+): not in the original schema; asked for by :mod:`rvd.docking.guidance`.
    """

    control_rate_hz: float = 10.0
    integration_rate_hz: float = 50.0
    position_gain_1_s: float = 0.05
    velocity_time_constant_s: float = 2.0
    gates: tuple[Gate, ...] = DEFAULT_GATES
    max_lateral_speed_m_s: float = 0.05
    corridor_half_angle_deg: float = 5.0
    attitude_gain_1_s: float = 0.3
    max_attitude_rate_deg_s: float = 1.0
    rate_time_constant_s: float = 1.0
    attitude_deadband_deg: float = 0.05
    velocity_deadband_m_s: float = 0.0005
    contact_speed_m_s: float = 0.03
    corridor_margin_m: float = 0.05

    def __post_init__(self):
        object.__setattr__(self, "gates", tuple(sorted(self.gates, key=lambda g: g.range_m)))

    def closing_speed_limit(self, range_m: float) -> float:
        """The closing-speed cap at port-to-port range ``range_m`` [m/s] (see the class)."""
        for gate in self.gates:
            if gate.range_m >= range_m:
                return gate.max_closing_speed_m_s
        return self.gates[-1].max_closing_speed_m_s

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def integration_substeps(self) -> int:
        """Integration steps per control period."""
        return round(self.integration_rate_hz / self.control_rate_hz)

    @property
    def corridor_half_angle_rad(self) -> float:
        return math.radians(self.corridor_half_angle_deg)

    @property
    def max_attitude_rate_rad_s(self) -> float:
        return math.radians(self.max_attitude_rate_deg_s)

    @property
    def attitude_deadband_rad(self) -> float:
        return math.radians(self.attitude_deadband_deg)


@dataclass(frozen=True)
class Capture:
    """The capture envelope at contact (port centres meet, the axial port-relative distance
    reaches zero): closing speed in (min, max] (strictly above the minimum), lateral offset and
    speed across the port axis, misalignment angle of the port frames from the mated one, and
    relative angular rate, each at most its limit."""

    max_closing_speed_m_s: float = 0.15
    min_closing_speed_m_s: float = 0.0
    max_lateral_offset_m: float = 0.1
    max_lateral_speed_m_s: float = 0.05
    max_misalignment_deg: float = 5.0
    max_relative_rate_deg_s: float = 0.5

    @property
    def max_misalignment_rad(self) -> float:
        return math.radians(self.max_misalignment_deg)

    @property
    def max_relative_rate_rad_s(self) -> float:
        return math.radians(self.max_relative_rate_deg_s)


def _zeros3() -> np.ndarray:
    return _frozen(np.zeros(3))


@dataclass(frozen=True, eq=False)
class TargetSpec:
    """The passive target: vehicle, port, attitude mode.

    ``attitude_offset_rad``: 3-2-1 (yaw, pitch, roll) of the target body relative to LVLH at
    t = 0, so ``C_tgt_from_lvlh(0) = dcm_from_euler321(*attitude_offset_rad)``. ``rate_rad_s``:
    for "rotating", the body rate relative to inertial at t = 0, body axes (then torque-free);
    for "lvlh" and "inertial" it is zero here, as their rates follow from the mode (LVLH: the
    LVLH frame's rate; inertial: zero). ``hold_gain_1_s``: bandwidth of the target's ideal
    attitude-hold loop for "lvlh" and "inertial"."""

    vehicle: Vehicle
    port: DockingPort
    attitude: str
    attitude_offset_rad: np.ndarray = field(default_factory=_zeros3)
    rate_rad_s: np.ndarray = field(default_factory=_zeros3)
    hold_gain_1_s: float = 0.5


@dataclass(frozen=True, eq=False)
class ChaserSpec:
    """The active chaser at t = 0, relative to the target's port (see :func:`chaser_start`).

    ``port_position_m``: chaser port centre relative to the target port centre, target port
    frame (x along the target port's outward axis: x > 0 is in front of the port);
    ``port_velocity_m_s``: its rate of change in that (rotating) frame. ``attitude_error_rad``:
    3-2-1 (yaw, pitch, roll) of the chaser body relative to the aligned (mated) attitude,
    ``C_body_from_aligned = dcm_from_euler321(*attitude_error_rad)``. ``rate_error_rad_s``: the
    body rate relative to the aligned attitude's rate (which is the target's), body axes."""

    vehicle: Vehicle
    port: DockingPort
    port_position_m: np.ndarray
    port_velocity_m_s: np.ndarray
    attitude_error_rad: np.ndarray
    rate_error_rad_s: np.ndarray


@dataclass(frozen=True, eq=False)
class Scenario:
    name: str
    description: str
    source: str
    orbit: TargetOrbit  # the target's orbit at t = 0 (gravity: point_mass | j2)
    drag: bool  # differential drag (both vehicles' ballistic coefficients)
    chaser: ChaserSpec
    target: TargetSpec
    guidance: Guidance
    capture: Capture
    time_limit_s: float


# --------------------------------------------------------------------------------------------
# Geometry of the initial state
# --------------------------------------------------------------------------------------------


def aligned_attitude(chaser_port: DockingPort, target_port: DockingPort) -> np.ndarray:
    r"""``C_tgt_from_body`` of the aligned (mated) chaser attitude: henderson (6.3)
    :math:`a_2^T a_{1d} = c_2 F c_1^T` with the mating flip :math:`F` =
    :data:`C_TDOCK_FROM_CDOCK_MATED` (see the module docstring)."""
    return target_port.C_body_from_port @ C_TDOCK_FROM_CDOCK_MATED @ chaser_port.C_body_from_port.T


@dataclass(frozen=True, eq=False)
class ChaserStart:
    """The chaser's t = 0 state relative to the target, in target body axes (tgt):
    ``C_tgt_from_body``; ``r_ct_tgt``: chaser CM - target CM; ``v_ct_tgt``: the rate of
    ``r_ct_tgt`` in the target body frame; ``omega_body_tgt_body``: the chaser body rate
    relative to the target body frame, chaser body axes."""

    C_tgt_from_body: np.ndarray
    r_ct_tgt: np.ndarray
    v_ct_tgt: np.ndarray
    omega_body_tgt_body: np.ndarray


def chaser_start(scenario: Scenario) -> ChaserStart:
    r"""The chaser's initial state relative to the target body frame, from the port-relative
    data of the file (henderson (5.5)-(5.8) read backwards, and their rate (5.16)):

    .. math::
        C_{tgt\leftarrow body} = c_2 F c_1^T\, C_{body\leftarrow aligned}^T,\qquad
        r_{ct} = \bar d_2 + c_2 p - C_{tgt\leftarrow body}\,\bar d_1,\qquad
        \dot r_{ct} = c_2\dot p - C_{tgt\leftarrow body}\,(\omega_{rel}\times\bar d_1)

    with :math:`p` = ``port_position_m``, :math:`\omega_{rel}` = ``rate_error_rad_s`` (the
    aligned attitude is fixed in the target frame). The chaser's inertial rate is then
    :math:`\omega_{rel} + C_{tgt\leftarrow body}^T\omega_{tgt}` with the target's rate of its
    attitude mode."""
    c, t = scenario.chaser, scenario.target
    C_body_from_aligned = np.array(dcm_from_euler321(*c.attitude_error_rad), dtype=float)
    C_tgt_from_body = aligned_attitude(c.port, t.port) @ C_body_from_aligned.T
    c2 = t.port.C_body_from_port
    r = t.port.position_m + c2 @ c.port_position_m - C_tgt_from_body @ c.port.position_m
    v = c2 @ c.port_velocity_m_s - C_tgt_from_body @ np.cross(c.rate_error_rad_s,
                                                               c.port.position_m)
    return ChaserStart(C_tgt_from_body=_frozen(C_tgt_from_body), r_ct_tgt=_frozen(r),
                       v_ct_tgt=_frozen(v), omega_body_tgt_body=_frozen(c.rate_error_rad_s))


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------


def _in_range(t: _Reader, name: str, default, low: float, high: float, unit: str, *,
              open_low: bool = True) -> float:
    """A number in (low, high] (or [low, high] with ``open_low=False``)."""
    value = t.number(name, default)
    below = value <= low if open_low else value < low
    if below or value > high:
        bracket = "(" if open_low else "["
        raise InputError(f"{t.key(name)} = {value:g} {unit} is outside {bracket}{low:g}, "
                         f"{high:g}] {unit}")
    return value


def _euler_deg(t: _Reader, name: str) -> np.ndarray:
    angles = t.vector(name, [0.0, 0.0, 0.0])
    for i, (value, (low, high), label) in enumerate(zip(angles, EULER_RANGES_DEG,
                                                        ("yaw", "pitch", "roll"), strict=True)):
        if not low <= value <= high:
            raise InputError(f"{t.key(name)}[{i}] ({label}) = {value:g} deg is outside "
                             f"[{low:g}, {high:g}] deg")
    return np.radians(angles)


def _rate_deg_s(t: _Reader, name: str, default) -> np.ndarray:
    rate = np.array(t.vector(name, default))
    if norm3(rate) > MAX_RATE_DEG_S:
        raise InputError(f"{t.key(name)} = {rate.tolist()}: {norm3(rate):.3g} deg/s is "
                         f"above {MAX_RATE_DEG_S:g} deg/s")
    return np.radians(rate)


def _vehicle(t: _Reader, folder: Path) -> Vehicle:
    value = t.string("vehicle")
    try:
        return load_vehicle(value, relative_to=folder)
    except InputError as exc:
        raise InputError(f"{t.key('vehicle')}: {exc}") from None


def _port(t: _Reader, vehicle: Vehicle) -> DockingPort:
    name = t.string("port")
    try:
        return vehicle.port(name)
    except InputError as exc:
        raise InputError(f"{t.key('port')}: {exc}") from None


def _read_target_spec(t: _Reader, folder: Path) -> TargetSpec:
    vehicle = _vehicle(t, folder)
    port = _port(t, vehicle)
    mode = t.string("attitude", choices=ATTITUDE_MODES)
    offset = _euler_deg(t, "attitude_offset_deg")
    if mode == "rotating":
        if t.has("hold_gain_1_s"):
            raise InputError(f"{t.key('hold_gain_1_s')} applies to attitude = 'lvlh' or "
                             "'inertial' (a rotating target is torque-free)")
        rate = _rate_deg_s(t, "rate_deg_s", ...)
        if not norm3(rate) > 0:
            raise InputError(f"{t.key('rate_deg_s')} must not be zero for attitude = 'rotating' "
                             "(use 'inertial' for a target at rest)")
        gain = 0.5
    else:
        if t.has("rate_deg_s"):
            raise InputError(f"{t.key('rate_deg_s')} applies to attitude = 'rotating' only (the "
                             f"rate of attitude = {mode!r} follows from the mode)")
        rate = np.zeros(3)
        gain = _in_range(t, "hold_gain_1_s", 0.5, 0.0, MAX_GAIN_1_S, "1/s")
    t.done()
    return TargetSpec(vehicle=vehicle, port=port, attitude=mode,
                      attitude_offset_rad=_frozen(offset), rate_rad_s=_frozen(rate),
                      hold_gain_1_s=gain)


def _read_chaser_spec(t: _Reader, folder: Path) -> ChaserSpec:
    vehicle = _vehicle(t, folder)
    port = _port(t, vehicle)
    try:
        check_controllability(vehicle)
    except InputError as exc:
        raise InputError(f"{t.key('vehicle')}: {exc}") from None
    position = np.array(t.vector("port_position_m"))
    distance = float(norm3(position))
    if distance > MAX_PORT_DISTANCE_M:
        raise InputError(f"{t.key('port_position_m')} = {position.tolist()} is {distance:.4g} m "
                         f"from the target port (above {MAX_PORT_DISTANCE_M:g} m: not docking)")
    if not position[0] > 0:
        raise InputError(f"{t.key('port_position_m')}[0] = {position[0]:g} m: the chaser port "
                         "must start in front of the target port (x > 0, along its outward axis)")
    velocity = np.array(t.vector("port_velocity_m_s", [0.0, 0.0, 0.0]))
    if norm3(velocity) > MAX_RELATIVE_SPEED_M_S:
        raise InputError(f"{t.key('port_velocity_m_s')} = {velocity.tolist()}: "
                         f"{norm3(velocity):.3g} m/s is above "
                         f"{MAX_RELATIVE_SPEED_M_S:g} m/s")
    attitude = _euler_deg(t, "attitude_error_deg")
    rate = _rate_deg_s(t, "rate_error_deg_s", [0.0, 0.0, 0.0])
    t.done()
    return ChaserSpec(vehicle=vehicle, port=port, port_position_m=_frozen(position),
                      port_velocity_m_s=_frozen(velocity), attitude_error_rad=_frozen(attitude),
                      rate_error_rad_s=_frozen(rate))


def _read_gates(g: _Reader) -> tuple[Gate, ...]:
    if not g.has("gate"):
        return DEFAULT_GATES
    tables = g.tables("gate")
    gates = []
    for gt in tables:
        gates.append(Gate(**{name: _in_range(gt, name, ..., low, high, unit, open_low=open_low)
                             for name, (low, high, unit, open_low) in GATE_RANGES.items()}))
        gt.done()
    if not gates:
        raise InputError(f"{g.key('gate')} is empty: give at least one gate or leave the key "
                         "out for the default gates")
    ordered = sorted(enumerate(gates), key=lambda ig: ig[1].range_m)
    for (i_in, inner), (i_out, outer) in zip(ordered, ordered[1:], strict=False):
        if inner.range_m == outer.range_m:
            raise InputError(f"{g.key('gate')}[{i_in}] and [{i_out}] have the same range_m "
                             f"({inner.range_m:g} m)")
        if inner.max_closing_speed_m_s > outer.max_closing_speed_m_s:
            raise InputError(f"{g.key('gate')}[{i_in}].max_closing_speed_m_s = "
                             f"{inner.max_closing_speed_m_s:g} m/s at {inner.range_m:g} m is "
                             f"above the {outer.max_closing_speed_m_s:g} m/s of the farther "
                             f"gate [{i_out}] at {outer.range_m:g} m (a closer gate must not "
                             "allow a higher speed)")
    return tuple(gates)


def _read_guidance(g: _Reader) -> Guidance:
    d = Guidance()
    control = _in_range(g, "control_rate_hz", d.control_rate_hz,
                        *GUIDANCE_RANGES["control_rate_hz"][:3])
    integration = _in_range(g, "integration_rate_hz", d.integration_rate_hz,
                            *GUIDANCE_RANGES["integration_rate_hz"][:3])
    ratio = integration / control
    if round(ratio) < 1 or abs(ratio - round(ratio)) > RATE_RATIO_TOLERANCE * ratio:
        raise InputError(f"{g.key('integration_rate_hz')} = {integration:g} Hz is not an integer "
                         f"multiple of {g.key('control_rate_hz')} = {control:g} Hz (ratio "
                         f"{ratio:.6g})")
    period = 1.0 / control

    def time_constant(name: str, default: float) -> float:
        value = _in_range(g, name, default, *GUIDANCE_RANGES[name][:3])
        if value < period:
            raise InputError(f"{g.key(name)} = {value:g} s is shorter than the control period "
                             f"{period:g} s (1 / {g.key('control_rate_hz')})")
        return value

    values = {}
    for name, (low, high, unit, open_low) in GUIDANCE_RANGES.items():
        if name in ("control_rate_hz", "integration_rate_hz"):
            continue
        if name == "max_lateral_speed_m_s":  # the file order: gates before the lateral speed
            values["gates"] = _read_gates(g)
        if name in ("velocity_time_constant_s", "rate_time_constant_s"):
            values[name] = time_constant(name, getattr(d, name))
        else:
            values[name] = _in_range(g, name, getattr(d, name), low, high, unit,
                                     open_low=open_low)
    guidance = Guidance(control_rate_hz=control, integration_rate_hz=integration, **values)
    innermost = guidance.gates[0]
    if guidance.contact_speed_m_s > innermost.max_closing_speed_m_s:
        raise InputError(f"{g.key('contact_speed_m_s')} = {guidance.contact_speed_m_s:g} m/s is "
                         f"above the innermost gate's {innermost.max_closing_speed_m_s:g} m/s "
                         f"(at {innermost.range_m:g} m)")
    g.done()
    return guidance


def _read_capture(c: _Reader) -> Capture:
    d = Capture()
    capture = Capture(**{name: _in_range(c, name, getattr(d, name), low, high, unit,
                                         open_low=open_low)
                         for name, (low, high, unit, open_low) in CAPTURE_RANGES.items()})
    if capture.min_closing_speed_m_s >= capture.max_closing_speed_m_s:
        raise InputError(f"{c.key('min_closing_speed_m_s')} = {capture.min_closing_speed_m_s:g} "
                         f"m/s must be below {c.key('max_closing_speed_m_s')} = "
                         f"{capture.max_closing_speed_m_s:g} m/s")
    c.done()
    return capture


def _read_orbit(o: _Reader) -> tuple[TargetOrbit, bool]:
    drag = o.raw("drag", True)
    if not isinstance(drag, bool):
        raise InputError(f"{o.key('drag')} must be true or false, got {drag!r}")
    orbit = _read_target(o)  # the keys of an ocp [target]; calls o.done()
    if orbit.gravity not in GRAVITY:
        raise InputError(f"{o.key('gravity')} = {orbit.gravity!r}: the docking simulation "
                         f"integrates {' or '.join(repr(g) for g in GRAVITY)}")
    return orbit, drag


def parse_scenario(data: dict, source: str = "<string>", folder: Path | None = None
                   ) -> Scenario:
    """Validate a parsed scenario document (dict) into a :class:`Scenario`; vehicle paths are
    relative to ``folder`` (the scenario file's folder; default: the working folder)."""
    folder = Path(".") if folder is None else folder
    top = _Reader(data, "")
    name = _read_name(top)
    description = _read_description(top)
    time_limit = _in_range(top, "time_limit_s", ..., MIN_TIME_LIMIT_S, MAX_TIME_LIMIT_S, "s",
                           open_low=False)
    orbit, drag = _read_orbit(top.table("orbit"))
    target = _read_target_spec(top.table("target"), folder)
    chaser = _read_chaser_spec(top.table("chaser"), folder)
    guidance = _read_guidance(top.table("guidance", required=False))
    if time_limit < guidance.control_period_s:
        raise InputError(f"time_limit_s = {time_limit:g} s is shorter than one control period "
                         f"({guidance.control_period_s:g} s)")
    capture = _read_capture(top.table("capture", required=False))
    if not (capture.min_closing_speed_m_s < guidance.contact_speed_m_s
            <= capture.max_closing_speed_m_s):
        raise InputError(f"guidance.contact_speed_m_s = {guidance.contact_speed_m_s:g} m/s is "
                         f"outside the capture closing-speed interval "
                         f"({capture.min_closing_speed_m_s:g}, "
                         f"{capture.max_closing_speed_m_s:g}] m/s: contact would never be a "
                         "capture")
    top.done()
    return Scenario(name=name, description=description, source=source, orbit=orbit, drag=drag,
                    chaser=chaser, target=target, guidance=guidance, capture=capture,
                    time_limit_s=time_limit)


def scenarios_dir() -> Path:
    """``models_dir()/scenarios``: the shipped scenarios."""
    from rvd.gravity import models_dir

    return models_dir() / "scenarios"


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (the file checks of
    :func:`rvd.config.read_problem_data`); :class:`InputError` names the file and the key."""
    path = Path(path)
    data = read_problem_data(path, kind="scenario")
    try:
        return parse_scenario(data, source=str(path), folder=path.parent)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
