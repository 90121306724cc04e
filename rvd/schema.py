"""The file formats of rvd as data: every key of every file, its type, unit, default and range.

One :class:`FileFormat` per kind of file (:func:`formats`): approach problems (``ocp/*.toml``,
:func:`rvd.config.load_problem`), docking scenarios (``models/scenarios/*.toml``,
:func:`rvd.docking.scenario.load_scenario`), vehicles (``models/vehicles/*.toml``,
:func:`rvd.docking.vehicles.load_vehicle`), gravity fields (``models/gravity/*.toml``,
:func:`rvd.gravity.load_field`) and atmosphere tables (``models/atmosphere/*.toml``,
:func:`rvd.dynamics.atmosphere.load_exponential_table`), and, declared by hand from their
loaders (which read their keys one by one), aircraft (``models/aircraft/*.toml``), rocket
vehicles, rocket scenarios and rocket ascent problems.

The limits are not copied here: they are read from the tables and constants the validators
use (:data:`rvd.config.CONSTRAINT_KEYS`, :data:`rvd.config.ANGLE_RANGES_DEG`,
:data:`rvd.approach.problem.SOLVER_OPTION_RANGES`, :data:`rvd.docking.scenario.GUIDANCE_RANGES`,
:data:`~rvd.docking.scenario.CAPTURE_RANGES`, :data:`~rvd.docking.scenario.GATE_RANGES`, the
``MAX_*``/``MIN_*`` constants, the choice tuples and the defaults of the dataclasses), so that
the documentation (:func:`format_reference_markdown`, the page ``docs/reference/formats.md``)
cannot drift from the checks. ``tests/test_docs_schema.py`` checks the other direction: the set
of keys each validator reads (recorded while it parses the shipped files and variants that
reach every branch) is exactly the set of keys declared here, and the defaults declared here are
the ones the loaders give.

Units: SI, with the unit in the key's name (``_m``, ``_m_s``, ``_deg``, ``_1_s`` ...); angles in
files are in degrees (``_deg``), converted to radians when read. ``-`` is dimensionless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

__all__ = ["OPTIONAL", "REQUIRED", "FileFormat", "Key", "format_reference_markdown", "formats"]


class _Marker:
    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


#: the default of a key that must be given
REQUIRED = _Marker("required")
#: the default of an optional key without a default value (absent means "not used")
OPTIONAL = _Marker("optional")


@dataclass(frozen=True)
class Key:
    """One key of a file format.

    ``key``: the dotted path (``horizon.intervals``; ``[]`` marks an array of tables:
    ``constraint[].apex_m``); ``type``: ``string``, ``number``, ``integer``, ``boolean``,
    ``array[N]`` (N numbers), ``3x3 array``, ``table``, ``array of tables``; ``unit``;
    ``default``: a value, :data:`REQUIRED` or :data:`OPTIONAL`; ``range``: the accepted values
    (text); ``when``: the condition under which the key applies (empty: always)."""

    key: str
    type: str
    unit: str
    default: Any
    range: str
    doc: str
    when: str = ""

    @property
    def name(self) -> str:
        """The last component of :attr:`key` (what a file writes)."""
        return self.key.rsplit(".", 1)[-1]


@dataclass(frozen=True)
class FileFormat:
    """A kind of data file: where such files live, the function that reads them, its keys."""

    name: str
    title: str
    files: str
    loader: str
    doc: str
    keys: tuple[Key, ...]

    def key(self, path: str) -> Key:
        """The :class:`Key` of dotted path ``path``."""
        for k in self.keys:
            if k.key == path:
                return k
        raise KeyError(path)


# --------------------------------------------------------------------------------------------
# Range text
# --------------------------------------------------------------------------------------------


def _g(x: float) -> str:
    if math.isinf(x):
        return "inf"
    return f"{x:g}"


def _interval(low: float, high: float, open_low: bool = False, open_high: bool = False) -> str:
    return f"{'(' if open_low else '['}{_g(low)}, {_g(high)}{')' if open_high else ']'}"


def _choices(values) -> str:
    return " \\| ".join(f'`"{v}"`' for v in values)


def _unit_of(name: str) -> str:
    """The unit a key's name carries (the naming convention of the files)."""
    suffixes = [("_m3_s2", "m^3/s^2"), ("_kg_m3", "kg/m^3"), ("_m_s2", "m/s^2"),
                ("_kg_m2", "kg m^2"), ("_rad_s", "rad/s"), ("_kg_s", "kg/s"),
                ("_deg_s", "deg/s"), ("_n_s", "N s"), ("_m_s", "m/s"), ("_1_s", "1/s"),
                ("_per_rad", "1/rad"), ("_m2", "m^2"), ("_pa", "Pa"),
                ("_hz", "Hz"), ("_deg", "deg"), ("_kg", "kg"), ("_n", "N"), ("_s", "s"),
                ("_m", "m")]
    for suffix, unit in suffixes:
        if name.endswith(suffix):
            return unit
    return "-"


def _k(key: str, type_: str, default: Any, range_: str, doc: str, when: str = "",
       unit: str | None = None) -> Key:
    return Key(key, type_, _unit_of(key.rsplit(".", 1)[-1]) if unit is None else unit, default,
               range_, doc, when)


# --------------------------------------------------------------------------------------------
# The formats
# --------------------------------------------------------------------------------------------


def _name_keys(prefix: str = "") -> list[Key]:
    from rvd.config import MAX_NAME_CHARS

    return [
        _k(f"{prefix}name", "string", REQUIRED, f"printable, 1 to {MAX_NAME_CHARS} characters",
           "the name, echoed in summaries, figure titles and file names"),
        _k(f"{prefix}description", "string", "", "printable text (whitespace runs become one "
           "space)", "one line of what the file is"),
    ]


def _orbit_keys(table: str, gravity: tuple[str, ...]) -> list[Key]:
    from rvd import config

    angles = config.ANGLE_RANGES_DEG
    return [
        _k(f"{table}.altitude_m", "number", REQUIRED,
           f"(0, {_g(config.MAX_ORBIT_RADIUS_M)}]",
           "circular orbit: altitude above the Earth's equatorial radius",
           "circular orbit (else semi_major_axis_m)"),
        _k(f"{table}.semi_major_axis_m", "number", REQUIRED,
           f"(0, {_g(config.MAX_ORBIT_RADIUS_M)}], perigee above the Earth's surface",
           "elliptic orbit: semi-major axis", "instead of altitude_m"),
        _k(f"{table}.eccentricity", "number", 0.0, _interval(0, 1, open_high=True),
           "eccentricity", "with semi_major_axis_m"),
        *[_k(f"{table}.{name}", "number", 0.0, _interval(lo, hi),
             {"inclination_deg": "inclination", "raan_deg": "right ascension of the "
              "ascending node", "arg_perigee_deg": "argument of perigee",
              "true_anomaly_deg": "true anomaly at t = 0 (kept as given, never wrapped)"}[name])
          for name, (lo, hi) in angles.items()],
        _k(f"{table}.gravity", "string", "point_mass", _choices(gravity),
           "gravity field of the orbit and of the relative motion"),
    ]


def _problem() -> FileFormat:
    from rvd import config
    from rvd.approach.problem import SOLVER_OPTION_RANGES
    from rvd.gravity import load_field

    held = load_field("egm96").degree
    keys = [*_name_keys()]
    keys += [_k("target", "table", REQUIRED, "", "the target's orbit at t = 0")]
    keys += _orbit_keys("target", config.GRAVITY)
    keys += [
        _k("target.gravity_degree", "integer", OPTIONAL, f"2 to {held} (the shipped field's "
           "degree)", "truncate the harmonic field (default: its full degree)",
           'gravity = "egm96"'),
        _k("dynamics", "table", OPTIONAL, "", "the relative-motion model"),
        _k("dynamics.model", "string", "cw", _choices(config.MODELS),
           "Clohessy-Wiltshire (2.20, circular orbits only), linearized (2.15) or the exact "
           "difference form (2.9) of Henderson"),
        _k("horizon", "table", REQUIRED, "", "the time horizon and its transcription"),
        _k("horizon.duration_s", "number", REQUIRED, f">= {_g(config.MIN_DURATION_S)}",
           "fixed final time", "the objective has no time term"),
        _k("horizon.max_duration_s", "number", REQUIRED, f">= {_g(config.MIN_DURATION_S)}",
           "the longest free final time", "the objective has a time term"),
        _k("horizon.min_duration_s", "number", 0.0, "[0, max_duration_s)",
           "the shortest free final time", "the objective has a time term"),
        _k("horizon.intervals", "integer", 100, ">= 1 (and the size limits of "
           "rvd.approach.limits)", "number of transcription intervals"),
        _k("horizon.method", "string", "auto", _choices(config.METHODS),
           "transcription; auto chooses by problem class (rvd.approach.auto)"),
        _k("horizon.degree", "integer", 3, "[1, 9]", "collocation degree",
           'method = "radau"'),
        _k("horizon.control", "string", "zoh", _choices(config.CONTROLS),
           "control held or linear over an interval"),
        _k("horizon.integrator", "string", "rk4", _choices(config.INTEGRATORS),
           "one-step integrator", 'method = "multiple-shooting"'),
        _k("horizon.substeps", "integer", 1, ">= 1", "integrator steps per interval",
           'method = "multiple-shooting"'),
    ]
    for table, what in (("initial", "at t = 0"), ("final", "at the final time")):
        keys += [
            _k(table, "table", REQUIRED, "", f"the boundary state {what}, LVLH"),
            _k(f"{table}.position_m", "array[3]", REQUIRED,
               f"each component within +-{_g(config.MAX_RANGE_M)}",
               f"chaser relative to target {what}, LVLH"),
            _k(f"{table}.velocity_m_s", "array[3]", REQUIRED,
               f"each component within +-{_g(config.MAX_SPEED_M_S)}",
               f"its rate in LVLH {what}"),
        ]
    keys += [
        _k("thrust", "table", REQUIRED, "", "the thrust limit"),
        _k("thrust.max_accel_m_s2", "number", REQUIRED,
           _interval(config.MIN_ACCEL_M_S2, config.MAX_ACCEL_M_S2),
           "largest thrust acceleration (per axis or of the norm)"),
        _k("thrust.limit", "string", "per-axis", _choices(("per-axis", "norm")),
           "per-axis thrusters (fuel-l1) or one gimballed thruster (fuel-l2)"),
        _k("objective", "table", REQUIRED, "", "what is minimized"),
        _k("objective.kind", "string", REQUIRED, _choices((*config.OBJECTIVES, "weighted")),
           "fuel-l1 needs limit = per-axis, fuel-l2 limit = norm"),
        _k("objective.weights", "table", REQUIRED, "at least one positive weight; not both "
           "fuel-l1 and fuel-l2", "the weights of a sum of objectives",
           'kind = "weighted"'),
        *[_k(f"objective.weights.{o}", "number", OPTIONAL, ">= 0", f"weight of {o}",
             'kind = "weighted"') for o in config.OBJECTIVES],
        _k("constraint[]", "array of tables", OPTIONAL, "", "path constraints ([[constraint]])"),
        _k("constraint[].kind", "string", REQUIRED, _choices(config.CONSTRAINT_KEYS),
           "the kind of path constraint"),
    ]
    keys += _constraint_keys()
    keys += [
        _k("waypoint[]", "array of tables", OPTIONAL, "", "hold points at given times "
           "([[waypoint]]); need a fixed horizon.duration_s"),
        _k("waypoint[].time_s", "number", REQUIRED, "(0, duration_s)", "time of the waypoint"),
        _k("waypoint[].position_m", "array[3]", REQUIRED, "finite", "position there, LVLH"),
        _k("waypoint[].velocity_m_s", "array[3]", OPTIONAL, "finite",
           "velocity there, LVLH (free when absent)"),
        _k("verification", "table", OPTIONAL, "", "the re-integration on the exact model"),
        _k("verification.model", "string", "nonlinear", _choices(("nonlinear",)),
           "the truth model (Henderson (2.9), CVODES)"),
        _k("verification.position_tolerance_m", "number", 1.0, "> 0",
           "largest terminal position miss of a verified solution"),
        _k("verification.velocity_tolerance_m_s", "number", 1e-2, "> 0",
           "largest terminal velocity miss of a verified solution"),
        _k("solver", "table", OPTIONAL, "", "the NLP/LP/conic solver"),
        _k("solver.name", "string", "auto", _choices(config.SOLVERS),
           "auto chooses by problem class (rvd.approach.auto)"),
        *[_k(f"solver.{name}", "integer" if kind is int else "number", OPTIONAL,
             _interval(lo, hi), {"max_iter": "iteration limit (default: the solver's)",
                                 "tol": "convergence tolerance (default: the solver's)",
                                 "print_level": "solver output level (default: silent)"}
             .get(name, "solver option"))
          for name, (kind, lo, hi) in SOLVER_OPTION_RANGES.items()],
        _k("solver.initial_guess", "string", "straight-line", _choices(config.GUESSES),
           "the initial guess of the NLP"),
    ]
    return FileFormat(
        name="problem", title="Approach problems", files="ocp/*.toml",
        loader="rvd.config.load_problem",
        doc="A fuel-optimal approach of the chaser to the target, solved by `rvd solve` and "
            "`rvd sweep`, exported by `rvd codegen FILE.toml` and `rvd guidance`. Positions "
            "and velocities are the chaser's relative to the target in Henderson's LVLH frame "
            "(x along V-bar, y = -orbit normal, z toward the Earth's centre).",
        keys=tuple(keys))


def _constraint_keys() -> list[Key]:
    from rvd import config

    docs = {
        "apex_m": "the cone's apex, LVLH", "axis": "the cone's axis (any non-zero length)",
        "half_angle_deg": "half angle", "center_m": "centre of the zone, LVLH",
        "radius_m": "radius of the sphere", "semi_axes_m": "semi-axes along x, y, z of LVLH",
        "slope_1_s": "closing speed allowed per metre of range",
        "offset_m_s": "closing speed allowed at zero range",
        "point_m": "the point the range is measured from, LVLH",
        "range_m": "the constraint applies inside this range of point_m",
        "from_time_s": "enforced from this time", "to_time_s": "enforced until this time",
        "enforce": "at the transcription's nodes only, or also between them (tightened until "
                   "the dense check of the verified trajectory holds)",
    }
    by_key: dict[str, dict] = {}
    for kind, spec in config.CONSTRAINT_KEYS.items():
        for name, (value_type, default) in spec.items():
            entry = by_key.setdefault(name, {"kinds": [], "type": value_type,
                                             "default": default})
            entry["kinds"].append(kind)
    out = []
    for name, entry in by_key.items():
        value_type, default = entry["type"], entry["default"]
        unit = "-" if name == "axis" else None
        type_ = {"vector": "array[3]", "enforce": "string"}.get(value_type, "number")
        if name.endswith("_m") and value_type == "vector":
            range_ = f"each component within +-{_g(config.MAX_RANGE_M)}"
            if name == "semi_axes_m":
                range_ += f", each >= {_g(config.MIN_LENGTH_M)}"
        elif value_type == "vector":
            range_ = "finite, not zero"
        elif value_type == "positive" and name.endswith("_m"):
            range_ = _interval(config.MIN_LENGTH_M, config.MAX_RANGE_M)
        elif name == "half_angle_deg":
            range_ = "(0, 90) (approach-cone), (0, 90] (plume-impingement)"
        elif value_type == "time":
            range_ = ">= 0, from_time_s < to_time_s (inf allowed)"
        elif value_type == "enforce":
            from rvd.approach.constraints import ENFORCE

            range_ = _choices(ENFORCE)
        elif name == "slope_1_s":
            range_ = ">= 0"
        else:
            range_ = "finite"
        if isinstance(default, tuple):
            default = list(default)
        kinds = entry["kinds"]
        when = ("every kind" if len(kinds) == len(config.CONSTRAINT_KEYS)
                else "kind = " + " \\| ".join(f'"{k}"' for k in kinds))
        out.append(_k(f"constraint[].{name}", type_, REQUIRED if default is None else default,
                      range_, docs.get(name, ""), when, unit))
    return out


def _scenario() -> FileFormat:
    from rvd.docking import scenario as sc
    from rvd.docking.scenario import Capture, Guidance

    g, c = Guidance(), Capture()
    euler = sc.EULER_RANGES_DEG
    euler_text = (f"yaw {_interval(*euler[0])}, pitch {_interval(*euler[1])}, roll "
                  f"{_interval(*euler[2])}")
    keys = [*_name_keys(),
            _k("time_limit_s", "number", REQUIRED,
               _interval(sc.MIN_TIME_LIMIT_S, sc.MAX_TIME_LIMIT_S) + ", at least one control "
               "period", "the run stops here if there is no contact"),
            _k("orbit", "table", REQUIRED, "", "the target's orbit at t = 0: the keys of a "
               "problem file's [target]"),
            _k("orbit.drag", "boolean", True, "true \\| false", "differential drag"),
            *_orbit_keys("orbit", sc.GRAVITY),
            _k("target", "table", REQUIRED, "", "the passive target"),
            _k("target.vehicle", "string", REQUIRED, "a name in models/vehicles/, or a path "
               "(ends in .toml or holds a /) relative to the scenario's folder",
               "the target's vehicle file"),
            _k("target.port", "string", REQUIRED, "a port name of that vehicle",
               "the docking port"),
            _k("target.attitude", "string", REQUIRED, _choices(sc.ATTITUDE_MODES),
               "hold LVLH, hold the initial inertial attitude, or rotate torque-free"),
            _k("target.attitude_offset_deg", "array[3]", [0.0, 0.0, 0.0], euler_text,
               "3-2-1 yaw, pitch, roll of the target body relative to LVLH at t = 0"),
            _k("target.rate_deg_s", "array[3]", REQUIRED,
               f"not zero, norm <= {_g(sc.MAX_RATE_DEG_S)}",
               "body rate relative to inertial, body axes", 'attitude = "rotating"'),
            _k("target.hold_gain_1_s", "number", 0.5,
               _interval(0, sc.MAX_GAIN_1_S, open_low=True),
               "bandwidth of the target's ideal attitude hold",
               'attitude = "lvlh" \\| "inertial"'),
            _k("chaser", "table", REQUIRED, "", "the active chaser at t = 0"),
            _k("chaser.vehicle", "string", REQUIRED, "as target.vehicle; its thrusters must "
               "push and turn it along every axis", "the chaser's vehicle file"),
            _k("chaser.port", "string", REQUIRED, "a port name of that vehicle",
               "the docking port"),
            _k("chaser.port_position_m", "array[3]", REQUIRED,
               f"norm <= {_g(sc.MAX_PORT_DISTANCE_M)}, x > 0",
               "chaser port centre - target port centre, target port frame"),
            _k("chaser.port_velocity_m_s", "array[3]", [0.0, 0.0, 0.0],
               f"norm <= {_g(sc.MAX_RELATIVE_SPEED_M_S)}",
               "its rate in the (rotating) target port frame"),
            _k("chaser.attitude_error_deg", "array[3]", [0.0, 0.0, 0.0], euler_text,
               "3-2-1 of the chaser body relative to the aligned (mated) attitude"),
            _k("chaser.rate_error_deg_s", "array[3]", [0.0, 0.0, 0.0],
               f"norm <= {_g(sc.MAX_RATE_DEG_S)}",
               "body rate relative to the aligned attitude's rate, body axes"),
            _k("guidance", "table", OPTIONAL, "", "guidance settings (every key optional)")]
    gdocs = {
        "control_rate_hz": "guidance and control update rate",
        "integration_rate_hz": "truth integration rate (an integer multiple of the control "
                               "rate)",
        "position_gain_1_s": "k of Henderson (5.15): commanded control-vector rate -k rho",
        "velocity_time_constant_s": "the velocity loop closes the delta-V (5.21) over this "
                                    "time (>= one control period)",
        "max_lateral_speed_m_s": "cap on the commanded speed across the port axis",
        "corridor_half_angle_deg": "closing only inside this cone about the target port axis",
        "attitude_gain_1_s": "k of Omega = min(k theta, Omega_max), Henderson (6.8)",
        "max_attitude_rate_deg_s": "Omega_max of Henderson (6.8)",
        "rate_time_constant_s": "the rate loop closes (6.9) over this time (>= one control "
                                "period)",
        "attitude_deadband_deg": "no attitude command below this error",
        "velocity_deadband_m_s": "no translation command below this error",
        "contact_speed_m_s": "least closing speed commanded inside the corridor (at most the "
                             "innermost gate's, inside the capture interval)",
        "corridor_margin_m": "a lateral offset up to this is always inside the corridor",
    }
    for name, (lo, hi, unit, open_low) in sc.GUIDANCE_RANGES.items():
        if name == "max_lateral_speed_m_s":
            keys += [
                _k("guidance.gate[]", "array of tables", [[x.range_m, x.max_closing_speed_m_s]
                                                          for x in sc.DEFAULT_GATES],
                   "ranges distinct; a closer gate never allows a higher speed",
                   "closing-speed gates ([[guidance.gate]]; the default is [range_m, "
                   "max_closing_speed_m_s] pairs)"),
                *[_k(f"guidance.gate[].{n}", "number", REQUIRED,
                     _interval(lo2, hi2, open_low=ol2),
                     {"range_m": "inside this port-to-port range ...",
                      "max_closing_speed_m_s": "... close at most this fast"}[n], unit=u2)
                  for n, (lo2, hi2, u2, ol2) in sc.GATE_RANGES.items()]]
        keys.append(_k(f"guidance.{name}", "number", getattr(g, name),
                       _interval(lo, hi, open_low=open_low), gdocs[name], unit=unit))
    keys.append(_k("capture", "table", OPTIONAL, "", "the capture envelope at contact "
                   "(every key optional)"))
    cdocs = {"max_closing_speed_m_s": "largest closing speed at contact",
             "min_closing_speed_m_s": "the closing speed must be above this (and below the "
                                      "maximum)",
             "max_lateral_offset_m": "largest offset across the port axis",
             "max_lateral_speed_m_s": "largest speed across the port axis",
             "max_misalignment_deg": "largest angle of the port frames from the mated one",
             "max_relative_rate_deg_s": "largest relative angular rate"}
    for name, (lo, hi, unit, open_low) in sc.CAPTURE_RANGES.items():
        keys.append(_k(f"capture.{name}", "number", getattr(c, name),
                       _interval(lo, hi, open_low=open_low), cdocs[name], unit=unit))
    return FileFormat(
        name="scenario", title="Docking scenarios", files="models/scenarios/*.toml",
        loader="rvd.docking.scenario.load_scenario",
        doc="The last tens of metres of a docking, flown by `rvd simulate` and exported by "
            "`rvd codegen SCENARIO.toml`: the target's orbit and attitude mode, the two "
            "vehicles and their ports, the chaser's start relative to the target's port, the "
            "guidance settings and the capture envelope. (The rocket scenarios in the same "
            "folder, files with a top-level [rocket] table, are another format: see the "
            "rocket page of the guide.)",
        keys=tuple(keys))


def _vehicle() -> FileFormat:
    from rvd.docking import vehicles as vh

    pos = f"norm <= {_g(vh.MAX_POSITION_M)} (from the structural origin)"
    keys = [*_name_keys(),
            _k("mass_kg", "number", REQUIRED, _interval(0, vh.MAX_MASS_KG, open_low=True),
               "mass"),
            _k("center_of_mass_m", "array[3]", REQUIRED, pos, "centre of mass, structural "
               "frame (every other position is taken relative to it)"),
            _k("inertia_kg_m2", "3x3 array", REQUIRED,
               f"symmetric (to {vh.SYMMETRY_TOLERANCE:g} of the largest entry), "
               "positive-definite, principal moments with I1 + I2 >= I3",
               "inertia matrix about the CM, body axes (off-diagonals: minus the products "
               "of inertia)", unit="kg m^2"),
            _k("aero", "table", REQUIRED, "", "aerodynamic data"),
            _k("aero.ballistic_coefficient_kg_m2", "number", REQUIRED,
               _interval(0, vh.MAX_BALLISTIC_COEFFICIENT_KG_M2, open_low=True),
               "m / (C_D S)", unit="kg/m^2"),
            _k("aero.center_of_pressure_m", "array[3]", REQUIRED, pos,
               "centre of pressure, structural frame"),
            _k("port[]", "array of tables", REQUIRED, "at least one; names unique",
               "docking ports ([[port]])"),
            _k("port[].name", "string", REQUIRED, "printable, 1 to 100 characters",
               "the port's name"),
            _k("port[].position_m", "array[3]", REQUIRED, pos,
               "port centre, structural frame"),
            _k("port[].q_body_from_port", "array[4]", REQUIRED,
               f"unit norm within {vh.QUATERNION_TOLERANCE:g}",
               "Hamilton quaternion [w, x, y, z] of the port frame (x out of the vehicle)"),
            _k("thruster[]", "array of tables", [], "names unique (a passive target may have "
               "none)", "reaction-control thrusters ([[thruster]])"),
            _k("thruster[].name", "string", REQUIRED, "printable, 1 to 100 characters",
               "the thruster's name"),
            _k("thruster[].position_m", "array[3]", REQUIRED, pos,
               "thruster position, structural frame"),
            _k("thruster[].direction", "array[3]", REQUIRED,
               f"norm >= {vh.MIN_DIRECTION_NORM:g} (normalized when read)",
               "direction of the force on the vehicle (opposite to the exhaust)"),
            _k("thruster[].max_thrust_n", "number", REQUIRED,
               _interval(vh.MIN_THRUST_N, vh.MAX_THRUST_N), "full thrust"),
            _k("thruster[].min_impulse_bit_n_s", "number", REQUIRED,
               f"[0, {_g(vh.MAX_MIB_ON_TIME_S)} s x max_thrust_n]", "minimum impulse bit")]
    return FileFormat(
        name="vehicle", title="Vehicles", files="models/vehicles/*.toml",
        loader="rvd.docking.vehicles.load_vehicle",
        doc="A docking vehicle: mass properties, docking ports, reaction-control thrusters and "
            "aerodynamic data; positions in the file's structural frame (body axes). A "
            "scenario names it by file name (without .toml) or path. (The rocket vehicles "
            "rocket_*.toml in the same folder are another format: see the rocket page.)",
        keys=tuple(keys))


def _gravity() -> FileFormat:
    keys = (
        _k("name", "string", "the file's stem", "", "the field's name"),
        _k("source", "string", "the file's path", "", "where the coefficients come from"),
        _k("gm_m3_s2", "number", REQUIRED, "> 0", "gravitational parameter GM"),
        _k("radius_m", "number", REQUIRED, "> 0", "reference radius of the coefficients"),
        _k("normalization", "string", "fully-normalized", '`"fully-normalized"`',
           "normalization of the coefficients"),
        _k("max_degree", "integer", REQUIRED, ">= 2", "the highest degree held"),
        _k("coefficients", "array of [n, m, Cbar, Sbar]", REQUIRED, "0 <= m <= n; degree 0 "
           "and 1 implied", "fully normalized coefficients, one row per (n, m)"),
        _k("flattening", "number", 0.0, "[0, 1)", "flattening of the reference ellipsoid "
           "(used only to reject positions below the surface)"),
        _k("tide_system", "string", OPTIONAL, "", "informative (e.g. tide-free)"),
    )
    return FileFormat(
        name="gravity", title="Gravity fields", files="models/gravity/*.toml",
        loader="rvd.gravity.load_field",
        doc="Spherical-harmonic coefficients of a gravity field (EGM96 to degree 12 is "
            "shipped); `load_field` also reads ICGEM .gfc files.",
        keys=keys)


def _atmosphere() -> FileFormat:
    keys = (
        _k("name", "string", "the file's stem", "", "the table's name"),
        _k("source", "string", "the file's path", "", "where the table comes from"),
        _k("base_altitude_m", "array of numbers", REQUIRED, "strictly increasing",
           "base altitude h0 of each band"),
        _k("density_kg_m3", "array of numbers", REQUIRED, "> 0, as many as base_altitude_m",
           "density rho0 at the base of each band"),
        _k("scale_height_m", "array of numbers", REQUIRED, "> 0, as many as base_altitude_m",
           "scale height H of each band: rho = rho0 exp(-(h - h0) / H)"),
    )
    return FileFormat(
        name="atmosphere", title="Atmosphere tables", files="models/atmosphere/*.toml",
        loader="rvd.dynamics.atmosphere.load_exponential_table",
        doc="A piecewise-exponential atmosphere (Vallado Table 8-4 is shipped), used for "
            "differential drag in `rvd simulate`.",
        keys=keys)


# --------------------------------------------------------------------------------------------
# The formats whose loaders read keys one by one (rvd.sins.aircraft, rvd.rocket.*): declared
# here by hand from those loaders; tests/test_docs_schema.py records the keys each loader
# reads and checks that they are exactly these.
# --------------------------------------------------------------------------------------------


def _aero_unit(name: str) -> str:
    suffix = name.split("_", 1)[1] if "_" in name else "0"
    if suffix in ("alpha", "beta", "da", "de", "dr"):
        return "1/rad"
    return "-"  # CX0; CX_V per (V/V_ref - 1); rate derivatives per nondimensional rate


def _aircraft() -> FileFormat:
    from rvd.sins.aircraft import AERO_COEFFICIENTS

    keys = [*_name_keys(),
            _k("source", "string", REQUIRED, "printable", "where the numbers come from"),
            _k("mass", "table", REQUIRED, "", "mass properties"),
            _k("mass.mass_kg", "number", REQUIRED, "> 0", "mass"),
            _k("mass.Jx_kg_m2", "number", REQUIRED, "> 0", "body-axis moment of inertia"),
            _k("mass.Jy_kg_m2", "number", REQUIRED, "> 0", "body-axis moment of inertia"),
            _k("mass.Jz_kg_m2", "number", REQUIRED, "> 0", "body-axis moment of inertia"),
            _k("mass.Jxz_kg_m2", "number", REQUIRED, "Jx Jz - Jxz^2 > 0; the moments satisfy "
               "the triangle inequality", "xz product of inertia (xz symmetry)"),
            _k("geometry", "table", REQUIRED, "", "reference geometry"),
            _k("geometry.wing_area_m2", "number", REQUIRED, "> 0", "wing area S"),
            _k("geometry.span_m", "number", REQUIRED, "> 0", "span b"),
            _k("geometry.chord_m", "number", REQUIRED, "> 0", "mean geometric chord c-bar"),
            _k("propulsion", "table", REQUIRED, "", "thrust"),
            _k("propulsion.max_thrust_n", "number", REQUIRED, "> 0",
               "thrust at full throttle, along +x body"),
            _k("limits", "table", REQUIRED, "", "what a trim may use"),
            _k("limits.CL_max", "number", REQUIRED, "> 0", "stall: a trim needing more lift "
               "is refused"),
            *[_k(f"limits.{n}", "number", REQUIRED, "(0, 90]", d) for n, d in (
                ("alpha_max_deg", "largest angle of attack of a trim"),
                ("aileron_max_deg", "largest aileron deflection of a trim"),
                ("elevator_max_deg", "largest elevator deflection of a trim"),
                ("rudder_max_deg", "largest rudder deflection of a trim"))],
            _k("aero", "table", REQUIRED, "", "aerodynamic coefficients and derivatives "
               "(every one required: 0 for one the source omits)"),
            _k("aero.speed_ref_m_s", "number", REQUIRED, "> 0",
               "V_ref of the speed derivatives (nu = V/V_ref - 1)")]
    for c in AERO_COEFFICIENTS:
        keys.append(_k(f"aero.{c}", "number", REQUIRED, "> 0" if c == "CL_alpha" else "finite",
                       "stability or control derivative (Lovren & Pieper (5), (6), (11))",
                       unit=_aero_unit(c)))
    return FileFormat(
        name="aircraft", title="Aircraft", files="models/aircraft/*.toml",
        loader="rvd.sins.aircraft.load_aircraft",
        doc="An aircraft for `rvd linearize` (the flat-Earth model of Lovren & Pieper). "
            "Coefficient names: CL lift, CD drag, CY side force, Cl rolling, CM pitching, CN "
            "yawing moment; suffixes alpha, beta, da, de, dr per rad; V per (V/V_ref - 1); p, "
            "q, r, adot, bdot per nondimensional rate (b p / 2V, c q / 2V, ...). Declared by "
            "hand from the loader; the test checks the loader reads exactly these keys.",
        keys=tuple(keys))


def _rocket_table() -> list[Key]:
    return [_k("rocket", "table", REQUIRED, "", "marks a rocket file (a top-level [rocket])"),
            _k("rocket.vehicle", "string", REQUIRED, "a name in models/vehicles/ or a .toml "
               "path relative to the file", "the rocket vehicle file"),
            _k("rocket.description", "string", "", "", "one line of what the file is")]


def _rocket_vehicle() -> FileFormat:
    keys = [
        _k("kind", "string", "rocket_vehicle", '`"rocket_vehicle"`', "marks a rocket vehicle"),
        _k("name", "string", REQUIRED, "", "the vehicle's name"),
        _k("description", "string", "", "", "one line of what the file is"),
        _k("source", "string", REQUIRED, "", 'where the numbers come from, or "illustrative"'),
        _k("mass", "table", REQUIRED, "", "masses"),
        _k("mass.total_kg", "number", REQUIRED, "(0, 1e7]", "mass at ignition"),
        _k("mass.propellant_kg", "number", REQUIRED, "[0, 1e7], below total_kg; at least what "
           "the mass flow burns", "propellant mass"),
        _k("inertia", "table", REQUIRED, "", "principal moments about the CM, body axes"),
        _k("inertia.full_kg_m2", "array[3]", REQUIRED, "> 0, triangle inequality",
           "at ignition"),
        _k("inertia.empty_kg_m2", "array[3]", REQUIRED, "> 0, triangle inequality, not above "
           "full_kg_m2", "at burnout (linear in the mass in between)"),
        _k("propulsion", "table", REQUIRED, "", "the engine"),
        _k("propulsion.exhaust_velocity_m_s", "number", REQUIRED, "(0, 2e4]",
           "effective exhaust velocity V_e (Cornelisse (4.2-15))"),
        _k("propulsion.mass_flow_kg_s", "number", REQUIRED, "> 0",
           "constant mass flow", "no thrust_curve"),
        _k("propulsion.burn_time_s", "number", REQUIRED, "(0, 1e5]", "burn time of the "
           "constant mass flow", "no thrust_curve"),
        _k("propulsion.thrust_curve", "array of [t_s, mass_flow_kg_s]", OPTIONAL,
           "at least 2 rows, times from 0 strictly increasing, mass flow >= 0",
           "mass flow against time (linear in between), instead of mass_flow_kg_s and "
           "burn_time_s", unit="s, kg/s"),
        _k("propulsion.exit_pressure_pa", "number", 0.0, "[0, 1e8]",
           "nozzle exit pressure p_e (pressure thrust (p_e - p_a) A_e)"),
        _k("propulsion.exit_area_m2", "number", 0.0, "[0, 1e3]", "nozzle exit area A_e"),
        _k("propulsion.nozzle_exit_m", "array[3]", REQUIRED, "each in [-1e3, 1e3], x < 0",
           "centre of the exit plane from the CM, body axes (y, z: thrust misalignment)"),
        _k("propulsion.max_gimbal_deg", "number", 0.0, "[0, 30]", "thrust-vector control range "
           "(0: none)"),
        _k("aerodynamics", "table", OPTIONAL, "", "aerodynamic loads (none when absent)"),
        _k("aerodynamics.reference_area_m2", "number", REQUIRED, "[0, 1e3]", "reference area"),
        _k("aerodynamics.reference_length_m", "number", REQUIRED, "(0, 1e3]",
           "reference length"),
        _k("aerodynamics.axial_force_coefficient", "number", REQUIRED, "[0, 10]", "C_A"),
        _k("aerodynamics.normal_force_slope_per_rad", "number", REQUIRED, "[0, 100]",
           "C_N_alpha"),
        _k("aerodynamics.center_of_pressure_x_m", "number", REQUIRED, "[-1e3, 1e3]",
           "centre of pressure from the CM along body x"),
        _k("aerodynamics.pitch_damping_coefficient_per_rad", "number", 0.0, "[-1e4, 0]",
           "C_mq"),
    ]
    return FileFormat(
        name="rocket_vehicle", title="Rocket vehicles", files="models/vehicles/rocket_*.toml",
        loader="rvd.rocket.vehicle.load_rocket_vehicle",
        doc="A rigid variable-mass rocket (Cornelisse, Schöyer & Wakker ch. 4). Declared by "
            "hand from the loader; the test checks the loader reads exactly these keys.",
        keys=tuple(keys))


def _rocket_scenario() -> FileFormat:
    from rvd.rocket.scenario import GUIDANCE_MODES, STOPS

    keys = [*_rocket_table(),
            _k("launch", "table", REQUIRED, "", "the pad and the initial attitude"),
            _k("launch.latitude_deg", "number", REQUIRED, "[-90, 90]",
               "geocentric latitude of the pad"),
            _k("launch.longitude_deg", "number", REQUIRED, "[-360, 360]",
               "longitude (Greenwich angle 0 at t = 0)"),
            _k("launch.altitude_m", "number", 0.0, "[0, 1e5]", "altitude of the pad"),
            _k("launch.azimuth_deg", "number", REQUIRED, "[-360, 360]",
               "azimuth of the nose, from north toward east"),
            _k("launch.elevation_deg", "number", REQUIRED, "[0, 90]",
               "initial pitch above the horizon (90: vertical)"),
            _k("environment", "table", OPTIONAL, "", "the Earth model"),
            _k("environment.earth", "string", "round", _choices(("round", "flat")),
               "flat: fixed launch horizon, homogeneous gravity, no rotation"),
            _k("environment.gravity", "string", "central", _choices(("central", "j2")),
               "gravity of a round Earth"),
            _k("environment.rotation", "boolean", "true on a round Earth", "false on a flat "
               "Earth", "Earth rotation"),
            _k("environment.atmosphere", "boolean", True, "", "false: vacuum"),
            _k("guidance", "table", REQUIRED, "", "the steering law"),
            _k("guidance.mode", "string", REQUIRED, _choices(GUIDANCE_MODES),
               "unguided, a pitch programme, or a gravity turn (guided modes need a gimbal)"),
            _k("guidance.natural_frequency_rad_s", "number", 1.0, "(0, 50]",
               "attitude loop (PD on the nose direction, through the gimbal)",
               "mode is not none"),
            _k("guidance.damping_ratio", "number", 0.8, "(0, 5]", "attitude loop damping",
               "mode is not none"),
            _k("guidance.time_s", "array", REQUIRED, "strictly increasing, covering the burn",
               "times of the pitch programme", 'mode = "pitch_programme"'),
            _k("guidance.pitch_deg", "array", REQUIRED, "[-90, 90], as many as time_s",
               "pitch above the horizon (linear in time)", 'mode = "pitch_programme"'),
            _k("guidance.kick_time_s", "number", REQUIRED, "[0, 1e4], kick ends before "
               "burnout", "end of the vertical rise", 'mode = "gravity_turn"'),
            _k("guidance.kick_duration_s", "number", REQUIRED, "(0, 1e4]",
               "duration of the pitch-over", 'mode = "gravity_turn"'),
            _k("guidance.kick_pitch_deg", "number", REQUIRED, "[0, 90]",
               "pitch at the end of the pitch-over", 'mode = "gravity_turn"'),
            _k("run", "table", OPTIONAL, "", "what ends the run, and the steps"),
            _k("run.stop", "string", "apogee", _choices(STOPS),
               "the event that ends the run (impact always does)"),
            _k("run.max_time_s", "number", 600.0, "(0, 1e5]", "time limit"),
            _k("run.step_s", "number", 0.01, "[1e-4, 1], at most 2e6 steps", "RK4 step"),
            _k("run.output_step_s", "number", 0.5, "[step_s, 1e3]",
               "sampling of the JSON and the figure"),
            _k("run.orthogonality_tolerance", "number", 1e-6, "(0, 1]",
               "largest |A_V A_V^T - U| (Cornelisse (4.1-17)) before the run fails (exit 3)")]
    return FileFormat(
        name="rocket_scenario", title="Rocket scenarios", files="models/scenarios/rocket_*.toml",
        loader="rvd.rocket.scenario.load_rocket_scenario",
        doc="A launch flown by `rvd simulate` (recognised by its top-level [rocket] table). "
            "Declared by hand from the loader; the test checks the loader reads exactly these "
            "keys.",
        keys=tuple(keys))


def _rocket_ascent() -> FileFormat:
    keys = [*_rocket_table(),
            _k("ascent", "table", REQUIRED, "", "the problem"),
            _k("ascent.objective", "string", "max-final-mass",
               _choices(("max-final-mass", "min-time")), "what is optimized"),
            _k("ascent.earth", "string", "flat", '`"flat"`', "flat Earth, vacuum, homogeneous "
               "gravity"),
            _k("target", "table", REQUIRED, "", "the final state (downrange free)"),
            _k("target.altitude_m", "number", REQUIRED, "(0, 1e6]", "final altitude"),
            _k("target.horizontal_velocity_m_s", "number", REQUIRED, "[0, 2e4]",
               "final horizontal speed"),
            _k("target.vertical_velocity_m_s", "number", 0.0, "[-2e4, 2e4]",
               "final vertical speed"),
            _k("horizon", "table", OPTIONAL, "", "the transcription (Radau collocation)"),
            _k("horizon.intervals", "integer", 30, "[2, 400]", "number of intervals"),
            _k("horizon.degree", "integer", 3, "[1, 9]", "collocation degree"),
            _k("horizon.final_time_guess_s", "number", "0.8 x the burn time",
               "(0, burn time]", "initial guess of the free final time"),
            _k("verify", "table", OPTIONAL, "", "the flight of the optimal pitch by the "
               "19-state rigid rocket"),
            _k("verify.step_s", "number", 0.01, "[1e-4, 1]", "its RK4 step"),
            _k("verify.natural_frequency_rad_s", "number", 3.0, "(0, 50]",
               "its attitude loop"),
            _k("verify.damping_ratio", "number", 0.9, "(0, 5]", "its attitude loop damping"),
            _k("solver", "table", OPTIONAL, "", "IPOPT"),
            _k("solver.tol", "number", 1e-9, "[1e-14, 1e-2]", "convergence tolerance"),
            _k("solver.max_iter", "integer", 500, "[1, 1e5]", "iteration limit")]
    return FileFormat(
        name="rocket_ascent", title="Rocket ascent problems", files="ocp/rocket_*.toml",
        loader="rvd.rocket.ascent.load_ascent_problem",
        doc="An optimal ascent solved by `rvd solve` (recognised by its top-level [rocket] "
            "table; the vehicle needs a constant mass flow). Declared by hand from the loader; "
            "the test checks the loader reads exactly these keys.",
        keys=tuple(keys))


@cache
def formats() -> dict[str, FileFormat]:
    """Every file format: name -> :class:`FileFormat` (built once, from the validators'
    tables and, for the aircraft and rocket files, declared from their loaders)."""
    return {f.name: f for f in (_problem(), _scenario(), _vehicle(), _gravity(),
                                _atmosphere(), _aircraft(), _rocket_vehicle(),
                                _rocket_scenario(), _rocket_ascent())}


# --------------------------------------------------------------------------------------------
# The reference page
# --------------------------------------------------------------------------------------------


def _default_text(value: Any) -> str:
    if value is REQUIRED:
        return "**required**"
    if value is OPTIONAL:
        return "optional"
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    if isinstance(value, str):
        return f'`"{value}"`' if value and not value.startswith("the ") else (value or '`""`')
    if isinstance(value, float):
        return f"`{_g(value)}`"
    return f"`{value}`".replace("'", '"')


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\\\\|", "\\|") if text else ""


def format_reference_markdown() -> str:
    """The file-format reference page (MyST Markdown): one table per format, one row per key
    with its type, unit, default, range, meaning and when it applies."""
    lines = ["# File formats", "",
             "<!-- generated by rvd.schema.format_reference_markdown(); do not edit: the docs "
             "build writes this page, tests/test_docs_schema.py checks it -->", "",
             "Every file is UTF-8 TOML of at most 1 MB (a leading byte-order mark is dropped). "
             "Unknown keys are errors (with the closest known key as a hint), and so is a value "
             "outside its range: the command exits 2 with one line naming the file and the key. "
             "Units are SI and in the key's name; angles in files are in degrees (`_deg`). "
             "`[]` marks an array of tables (`[[constraint]]`). This page is generated from "
             "{py:mod}`rvd.schema`, which reads the limits from the validators' own tables, so "
             "the two cannot drift.", ""]
    for f in formats().values():
        lines += [f"({f.name}-format)=", f"## {f.title}: `{f.files}`", "",
                  f"{f.doc} Read by {{py:func}}`{f.loader}`.", "",
                  "| key | type | unit | default | range | meaning | applies when |",
                  "|---|---|---|---|---|---|---|"]
        for k in f.keys:
            shown = f"`[{k.key}]`" if k.type in ("table",) else f"`{k.key}`"
            lines.append(f"| {shown} | {k.type} | {k.unit} | {_default_text(k.default)} | "
                         f"{_cell(k.range)} | {_cell(k.doc)} | {_cell(k.when)} |")
        lines.append("")
    return "\n".join(lines)
