"""Problem files (``ocp/*.toml``) -> frozen, validated dataclasses in SI units.

Every error names the key (``horizon.duration_s``, ``constraint[2].half_angle_deg``) and is an
:class:`rvd.errors.InputError` (the CLI exits 2 on it); :func:`load_problem` prefixes it with the
file's path. Unknown keys are errors: they are usually typos. Angles in files carry ``_deg``;
everything here is converted to radians.

The file is UTF-8 TOML of at most :data:`MAX_FILE_BYTES`. A leading UTF-8 byte-order mark
(which many Windows editors write) is accepted and dropped; a file that is not UTF-8, or holds a
NUL byte (a binary file), is refused naming the file and the offset of the first bad byte.
``name`` must be printable (no control or format characters: it is echoed to terminals and
file titles) and at most :data:`MAX_NAME_CHARS` characters; in ``description`` every run of
whitespace (newlines and tabs of a multi-line string included) becomes one space and any other
control or format character is refused.

Physical ranges (refused outside, never wrapped or normalized): ``inclination_deg`` in
[0, 180]; ``raan_deg``, ``arg_perigee_deg``, ``true_anomaly_deg`` in [-360, 360] (kept as
given: an angle and the same angle +- 360 deg give the same orbit); ``eccentricity`` in
[0, 1); the perigee (or the altitude) above the Earth's surface; ``gravity_degree`` (egm96
only) from 2 to the degree the shipped field holds. Solver options: :data:`SOLVER_OPTION_RANGES`
(checked again by :func:`check_solver_options` whenever a solver is made, so no out-of-range
value reaches IPOPT). The size of the NLP is bounded when it is solved
(:mod:`rvd.approach.limits`), not here, so that a command-line override of
``horizon.intervals`` is bounded too.

The pinned schema (issue [2/8]) with the additions marked (+):

.. code-block:: toml

    name = "vbar_approach"            # required
    description = "..."               # optional
    [target]                          # circular: altitude_m; elliptic: semi_major_axis_m +
    altitude_m = 400000.0             #   eccentricity
    inclination_deg = 51.6            # also raan_deg, arg_perigee_deg, true_anomaly_deg
    gravity = "point_mass"            # "point_mass" | "j2" (+ "egm96", with gravity_degree)
    [dynamics]
    model = "cw"                      # "cw" | "linear" | "nonlinear"
    [horizon]
    duration_s = 2700.0               # fixed final time; objective "time": max_duration_s
    intervals = 100
    method = "auto"                   # (+) "auto" (default: by problem class, see
                                      #   rvd.approach.auto) | "trapezoidal" |
                                      #   "hermite-simpson" | "radau" | "multiple-shooting" |
    degree = 3                        #   "exact-zoh"; degree: radau only
    control = "zoh"                   # (+) "zoh" | "linear"
    integrator = "rk4"                # (+) multiple shooting: "rk4" | "rkg"; substeps (+)
    [initial]  position_m, velocity_m_s (LVLH)
    [final]    position_m, velocity_m_s (LVLH)
    [thrust]   max_accel_m_s2, limit = "per-axis" | "norm"
    [objective] kind = "fuel-l1" | "fuel-l2" | "energy" | "time" | (+) "weighted" with
               (+) [objective.weights] fuel-l1 = .., fuel-l2 = .., energy = .., time = ..
    [[constraint]] kind = "approach-cone" | "keep-out-sphere" | "keep-out-ellipsoid" |
               "closing-speed" | "plume-impingement" (see CONSTRAINT_KEYS)
    [[waypoint]] (+) time_s, position_m, optional velocity_m_s: hold points at given times
    [verification] (+) position_tolerance_m, velocity_tolerance_m_s, model
    [solver]   name = (+) "auto" (default) | "ipopt" | "fatrop" | (+) "highs" (LP/QP);
               (+) max_iter, tol,
               initial_guess, print_level
"""

from __future__ import annotations

import difflib
import math
import unicodedata
from pathlib import Path
from typing import Any

from rvd.approach.constraints import CONSTRAINT_TYPES, ENFORCE, PathConstraint
from rvd.approach.objectives import OBJECTIVE_TYPES
from rvd.approach.problem import (
    SOLVER_OPTION_RANGES,
    Horizon,
    Problem,
    TargetOrbit,
    Waypoint,
    check_solver_options,
)
from rvd.datafile import MAX_FILE_BYTES, read_toml
from rvd.dynamics.relative_motion import MODELS as RELATIVE_MODELS
from rvd.errors import InputError
from rvd.gravity import FIELD_NAMES
from rvd.transcription.grid import CONTROLS
from rvd.transcription.shooting import INTEGRATORS
from rvd.transcription.solvers import SOLVER_TYPES
from rvd.transcription.transcribe import METHODS as TRANSCRIPTION_METHODS

MODELS = RELATIVE_MODELS
METHODS = ("auto", *TRANSCRIPTION_METHODS)
SOLVERS = ("auto", *SOLVER_TYPES)
OBJECTIVES = tuple(OBJECTIVE_TYPES)
GRAVITY = FIELD_NAMES
GUESSES = ("straight-line", "cw-natural", "zero")

#: ``name`` is echoed in titles, summaries and file names
MAX_NAME_CHARS = 200
#: angle keys of ``[target]`` and their accepted range [deg]
ANGLE_RANGES_DEG = {"inclination_deg": (0.0, 180.0), "raan_deg": (-360.0, 360.0),
                    "arg_perigee_deg": (-360.0, 360.0), "true_anomaly_deg": (-360.0, 360.0)}

__all__ = ["ANGLE_RANGES_DEG", "CONSTRAINT_KEYS", "MAX_FILE_BYTES", "MAX_NAME_CHARS",
           "SOLVER_OPTION_RANGES", "load_problem", "parse_problem", "read_problem_data"]

_WINDOW = {"from_time_s": ("time", 0.0), "to_time_s": ("time", math.inf),
           "enforce": ("enforce", "nodes")}

#: Keys of each ``[[constraint]]`` kind (besides ``kind``): key -> (type, default); a default
#: of ``None`` means required. Types: "vector" (3 numbers), "positive", "number", "time"
#: (non-negative, may be inf). ``from_time_s``/``to_time_s`` bound when it is enforced;
#: ``enforce = "nodes" | "dense"``: at the transcription's points only, or also between them
#: (the margin is tightened until the dense check of the verified trajectory holds).
CONSTRAINT_KEYS: dict[str, dict[str, tuple[str, Any]]] = {
    # allowed region: angle between (r - apex) and axis <= half angle
    "approach-cone": {"apex_m": ("vector", None), "axis": ("vector", None),
                      "half_angle_deg": ("positive", None), **_WINDOW},
    "keep-out-sphere": {"center_m": ("vector", None), "radius_m": ("positive", None),
                        **_WINDOW},
    "keep-out-ellipsoid": {"center_m": ("vector", None), "semi_axes_m": ("vector", None),
                           **_WINDOW},
    # closing speed -d|r - point|/dt <= slope * |r - point| + offset
    "closing-speed": {"slope_1_s": ("number", None), "offset_m_s": ("number", None),
                      "point_m": ("vector", (0.0, 0.0, 0.0)), **_WINDOW},
    # inside range_m of point_m: no thrust whose exhaust (-thrust) points within half_angle
    # of the direction to that point
    "plume-impingement": {"range_m": ("positive", None), "half_angle_deg": ("positive", None),
                          "point_m": ("vector", (0.0, 0.0, 0.0)), **_WINDOW},
}


# --------------------------------------------------------------------------------------------
# Dataclasses
# --------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------
# Reading helpers: every check names its key
# --------------------------------------------------------------------------------------------


class _Table:
    """A TOML table being read: pops keys so that leftovers can be reported as unknown."""

    def __init__(self, data: Any, path: str):
        if not isinstance(data, dict):
            raise InputError(f"{path or 'file'} must be a table, got {type(data).__name__}")
        self.data = dict(data)
        self.path = path

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = ...) -> Any:
        if name in self.data:
            return self.data.pop(name)
        if default is ...:
            close = difflib.get_close_matches(name, [str(k) for k in self.data], n=1)
            hint = f" (found unknown key {self.key(close[0])!r}: misspelt?)" if close else ""
            raise InputError(f"missing key {self.key(name)!r}{hint}")
        return default

    def string(self, name: str, default: Any = ..., choices=None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise InputError(f"{self.key(name)} must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise InputError(f"{self.key(name)} = {value!r} is not one of {list(choices)}")
        return value

    def number(self, name: str, default: Any = ..., *, positive=False, nonnegative=False,
               allow_inf=False) -> float:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{self.key(name)} must be a number, got {value!r}")
        value = float(value)
        if math.isnan(value) or (math.isinf(value) and not allow_inf):
            raise InputError(f"{self.key(name)} must be finite, got {value!r}")
        if positive and not value > 0:
            raise InputError(f"{self.key(name)} must be positive, got {value!r}")
        if nonnegative and value < 0:
            raise InputError(f"{self.key(name)} must not be negative, got {value!r}")
        return value

    def integer(self, name: str, default: Any = ..., *, minimum: int = 1) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{self.key(name)} must be an integer, got {value!r}")
        if value < minimum:
            raise InputError(f"{self.key(name)} must be >= {minimum}, got {value!r}")
        return value

    def vector(self, name: str, default: Any = ..., length: int = 3) -> tuple[float, ...]:
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise InputError(f"{self.key(name)} must be an array of {length} numbers, "
                             f"got {value!r}")
        if len(value) != length:
            raise InputError(f"{self.key(name)} must have {length} elements, got {len(value)}")
        out = []
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(f"{self.key(name)}[{i}] must be a finite number, got {v!r}")
            out.append(float(v))
        return tuple(out)

    def table(self, name: str, required: bool = True) -> _Table:
        if name not in self.data:
            if required:
                raise InputError(f"missing table [{self.key(name)}]")
            return _Table({}, self.key(name))
        return _Table(self.data.pop(name), self.key(name))

    def done(self) -> None:
        if self.data:
            unknown = ", ".join(repr(self.key(k)) for k in sorted(self.data))
            raise InputError(f"unknown key(s) {unknown} (misspelt?)")


# --------------------------------------------------------------------------------------------
# The problem file
# --------------------------------------------------------------------------------------------


def _read_target(t: _Table) -> TargetOrbit:
    from rvd.constants import R_EARTH

    if t.has("altitude_m"):
        for key in ("semi_major_axis_m", "eccentricity"):
            if t.has(key):
                raise InputError(f"{t.key(key)} conflicts with {t.key('altitude_m')} "
                                 "(altitude_m means a circular orbit)")
        a = R_EARTH + t.number("altitude_m", positive=True)
        _at_most(t.key("altitude_m"), a - R_EARTH, MAX_ORBIT_RADIUS_M, "m")
        e = 0.0
    elif t.has("semi_major_axis_m"):
        a = t.number("semi_major_axis_m", positive=True)
        _at_most(t.key("semi_major_axis_m"), a, MAX_ORBIT_RADIUS_M, "m")
        e = t.number("eccentricity", 0.0, nonnegative=True)
        if e >= 1.0:
            raise InputError(f"{t.key('eccentricity')} must be < 1 (closed orbit), got {e}")
        if a * (1 - e) <= R_EARTH:
            raise InputError(f"target orbit perigee {a * (1 - e) - R_EARTH:.0f} m is below the "
                             f"Earth's surface ({t.key('semi_major_axis_m')}, "
                             f"{t.key('eccentricity')})")
    else:
        raise InputError(f"[{t.path}] needs altitude_m (circular) or semi_major_axis_m and "
                         "eccentricity")
    gravity = t.string("gravity", "point_mass", GRAVITY)
    degree = None
    if t.has("gravity_degree"):
        degree = t.integer("gravity_degree", minimum=2)
        if gravity != "egm96":
            raise InputError(f"{t.key('gravity_degree')} applies to gravity = 'egm96' only "
                             f"(got gravity = {gravity!r})")
        from rvd.gravity import load_field

        held = load_field("egm96").degree
        if degree > held:
            raise InputError(f"{t.key('gravity_degree')} = {degree} is above what the egm96 "
                             f"field holds (degree {held}): use 2..{held}")
    angles = {}
    for key, (low, high) in ANGLE_RANGES_DEG.items():
        value = t.number(key, 0.0)
        if not low <= value <= high:
            raise InputError(f"{t.key(key)} = {value:g} is outside [{low:g}, {high:g}] deg")
        angles[key] = math.radians(value)
    target = TargetOrbit(
        semi_major_axis_m=a,
        eccentricity=e,
        inclination_rad=angles["inclination_deg"],
        raan_rad=angles["raan_deg"],
        arg_perigee_rad=angles["arg_perigee_deg"],
        true_anomaly_rad=angles["true_anomaly_deg"],
        gravity=gravity,
        gravity_degree=degree,
    )
    t.done()
    return target


def _read_horizon(h: _Table, objective_has_time: bool) -> Horizon:
    if objective_has_time:
        if h.has("duration_s"):
            raise InputError(f"{h.key('duration_s')} fixes the final time, but the objective "
                             f"minimizes time: use {h.key('max_duration_s')}")
        duration = None
        max_duration = h.number("max_duration_s", positive=True)
        _at_least(h.key("max_duration_s"), max_duration, MIN_DURATION_S, "s")
        min_duration = h.number("min_duration_s", 0.0, nonnegative=True)
        if min_duration >= max_duration:
            raise InputError(f"{h.key('min_duration_s')} must be below "
                             f"{h.key('max_duration_s')}")
    else:
        duration = h.number("duration_s", positive=True)
        _at_least(h.key("duration_s"), duration, MIN_DURATION_S, "s")
        if h.has("max_duration_s") or h.has("min_duration_s"):
            raise InputError(f"{h.key('max_duration_s')} applies only to an objective with "
                             "time; this problem has a fixed duration_s")
        max_duration, min_duration = None, 0.0
    method = h.string("method", "auto", METHODS)
    degree = h.integer("degree", 3, minimum=1)  # used by "radau" only (ignored otherwise)
    if degree > 9:
        raise InputError(f"{h.key('degree')} must be <= 9, got {degree}")
    horizon = Horizon(
        duration_s=duration,
        max_duration_s=max_duration,
        min_duration_s=min_duration,
        intervals=h.integer("intervals", 100, minimum=1),
        method=method,
        degree=degree,
        control=h.string("control", "zoh", CONTROLS),
        integrator=h.string("integrator", "rk4", INTEGRATORS),
        substeps=h.integer("substeps", 1, minimum=1),
    )
    h.done()
    return horizon


def _read_objective(o: _Table) -> dict[str, float]:
    kind = o.string("kind", choices=(*OBJECTIVES, "weighted"))
    if kind == "weighted":
        w = o.table("weights")
        weights = {}
        for name in OBJECTIVES:
            if w.has(name):
                weights[name] = w.number(name, nonnegative=True)
        w.done()
        weights = {k: v for k, v in weights.items() if v > 0}
        if not weights:
            raise InputError(f"{o.key('weights')} needs at least one positive weight among "
                             f"{list(OBJECTIVES)}")
        if "fuel-l1" in weights and "fuel-l2" in weights:
            raise InputError(f"{o.key('weights')}: fuel-l1 and fuel-l2 model different "
                             "thruster layouts; use one")
    else:
        if o.has("weights"):
            raise InputError(f"{o.key('weights')} applies to kind = 'weighted' only")
        weights = {kind: 1.0}
    o.done()
    return weights


def _read_constraint(c: _Table, index: int) -> PathConstraint:
    kind = c.string("kind", choices=tuple(CONSTRAINT_KEYS))
    params: dict[str, Any] = {}
    for key, (kind_of_value, default) in CONSTRAINT_KEYS[kind].items():
        default = ... if default is None else default
        if kind_of_value == "vector":
            params[key] = c.vector(key, list(default) if default is not ... else ...)
            if key.endswith("_m") and max(abs(v) for v in params[key]) > MAX_RANGE_M:
                raise InputError(f"{c.key(key)} = {list(params[key])}: a component is beyond "
                                 f"{MAX_RANGE_M:g} m (proximity operations)")
            if key == "semi_axes_m":
                _at_least(c.key(key), min(params[key]), MIN_LENGTH_M, "m")
        elif kind_of_value == "enforce":
            params[key] = c.string(key, default, ENFORCE)
        elif kind_of_value == "time":
            params[key] = c.number(key, default, nonnegative=True, allow_inf=True)
        elif kind_of_value == "positive":
            params[key] = c.number(key, default, positive=True)
            if key.endswith("_m"):
                _at_least(c.key(key), params[key], MIN_LENGTH_M, "m")
                _at_most(c.key(key), params[key], MAX_RANGE_M, "m")
        else:
            params[key] = c.number(key, default)
    c.done()
    if kind == "approach-cone":
        norm = math.sqrt(sum(a * a for a in params["axis"]))
        if norm == 0:
            raise InputError(f"{c.key('axis')} must not be the zero vector")
        params["axis"] = tuple(a / norm for a in params["axis"])
        if not params["half_angle_deg"] < 90.0:
            raise InputError(f"{c.key('half_angle_deg')} must be below 90 deg, got "
                             f"{params['half_angle_deg']}")
        params["half_angle_rad"] = math.radians(params.pop("half_angle_deg"))
    if kind == "plume-impingement":
        if not params["half_angle_deg"] <= 90.0:
            raise InputError(f"{c.key('half_angle_deg')} must be <= 90 deg")
        params["half_angle_rad"] = math.radians(params.pop("half_angle_deg"))
    if kind == "keep-out-ellipsoid" and min(params["semi_axes_m"]) <= 0:
        raise InputError(f"{c.key('semi_axes_m')} must be positive")
    if kind == "closing-speed" and params["slope_1_s"] < 0:
        raise InputError(f"{c.key('slope_1_s')} must not be negative")
    if params["from_time_s"] >= params["to_time_s"]:
        raise InputError(f"{c.key('from_time_s')} must be before {c.key('to_time_s')}")
    return CONSTRAINT_TYPES[kind](index=index, **params)


def _read_name(top: _Table) -> str:
    name = top.string("name")
    if not name.strip():
        raise InputError("name must not be empty")
    if not name.isprintable():
        bad = next(ch for ch in name if not ch.isprintable())
        raise InputError(f"name must be printable (it holds {_char_name(bad)} at position "
                         f"{name.index(bad)})")
    if len(name) > MAX_NAME_CHARS:
        raise InputError(f"name must be at most {MAX_NAME_CHARS} characters, got {len(name)}")
    return name


def _read_description(top: _Table) -> str:
    """Whitespace runs (newlines, tabs) -> one space; other control/format characters are
    refused (they would reach terminals and figure titles raw)."""
    text = " ".join(top.string("description", "").split())
    for i, ch in enumerate(text):
        if unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"):
            raise InputError(f"description holds {_char_name(ch)} at position {i}: only "
                             "printable text is allowed")
    return text


def _char_name(ch: str) -> str:
    kind = "control" if unicodedata.category(ch) == "Cc" else "non-printable"
    return f"the {kind} character U+{ord(ch):04X} ({unicodedata.name(ch, 'unnamed')})"


def parse_problem(data: dict, source: str = "<string>") -> Problem:
    """Validate a parsed TOML document (dict) into a :class:`Problem`."""
    top = _Table(data, "")
    name = _read_name(top)
    description = _read_description(top)
    objective_weights = _read_objective(top.table("objective"))
    target = _read_target(top.table("target"))
    dyn = top.table("dynamics", required=False)
    model = dyn.string("model", "cw", MODELS)
    dyn.done()
    if model == "cw" and not target.circular:
        raise InputError("dynamics.model = 'cw' needs a circular target orbit (use 'linear' or "
                         "'nonlinear' for an elliptic one)")
    horizon = _read_horizon(top.table("horizon"), "time" in objective_weights)
    initial = top.table("initial")
    r0, v0 = initial.vector("position_m"), initial.vector("velocity_m_s")
    _check_relative_state("initial", r0, v0)
    initial.done()
    final = top.table("final")
    rf, vf = final.vector("position_m"), final.vector("velocity_m_s")
    _check_relative_state("final", rf, vf)
    final.done()
    thrust = top.table("thrust")
    max_accel = thrust.number("max_accel_m_s2", positive=True)
    _at_least("thrust.max_accel_m_s2", max_accel, MIN_ACCEL_M_S2, "m/s^2")
    if max_accel > MAX_ACCEL_M_S2:
        raise InputError(f"thrust.max_accel_m_s2 = {max_accel:g} m/s^2 is above "
                         f"{MAX_ACCEL_M_S2:g} m/s^2 (10 g): not a rendezvous thruster")
    limit = thrust.string("limit", "per-axis", ("per-axis", "norm"))
    thrust.done()
    if "fuel-l1" in objective_weights and limit != "per-axis":
        raise InputError("objective fuel-l1 models per-axis thrusters: thrust.limit must be "
                         "'per-axis'")
    if "fuel-l2" in objective_weights and limit != "norm":
        raise InputError("objective fuel-l2 models one gimballed thruster: thrust.limit must be "
                         "'norm'")

    raw_constraints = top.raw("constraint", [])
    if not isinstance(raw_constraints, list):
        raise InputError("constraint must be an array of tables ([[constraint]])")
    constraints = tuple(_read_constraint(_Table(c, f"constraint[{i}]"), i)
                        for i, c in enumerate(raw_constraints))
    raw_waypoints = top.raw("waypoint", [])
    if not isinstance(raw_waypoints, list):
        raise InputError("waypoint must be an array of tables ([[waypoint]])")
    waypoints = []
    for i, w in enumerate(raw_waypoints):
        wt = _Table(w, f"waypoint[{i}]")
        time_s = wt.number("time_s", positive=True)
        pos = wt.vector("position_m")
        vel = wt.vector("velocity_m_s") if wt.has("velocity_m_s") else None
        wt.done()
        end = horizon.duration_s if horizon.duration_s is not None else horizon.max_duration_s
        if time_s >= end:
            raise InputError(f"waypoint[{i}].time_s = {time_s} is not inside the horizon "
                             f"(0, {end})")
        if horizon.free:
            raise InputError(f"waypoint[{i}]: waypoints at given times need a fixed "
                             "horizon.duration_s")
        waypoints.append(Waypoint(time_s, pos, vel, i))

    ver = top.table("verification", required=False)
    verification_model = ver.string("model", "nonlinear", ("nonlinear",))
    pos_tol = ver.number("position_tolerance_m", 1.0, positive=True)
    vel_tol = ver.number("velocity_tolerance_m_s", 1e-2, positive=True)
    ver.done()

    sol = top.table("solver", required=False)
    solver = sol.string("name", "auto", SOLVERS)
    options: dict[str, Any] = {}
    for key, (kind, _, _) in SOLVER_OPTION_RANGES.items():
        if sol.has(key):
            options[key] = (sol.integer(key, minimum=-2**63) if kind is int
                            else sol.number(key))
    check_solver_options(options, prefix="solver.")
    guess = sol.string("initial_guess", "straight-line", GUESSES)
    sol.done()
    top.done()

    return Problem(
        name=name, description=description, source=source, target=target, model=model,
        horizon=horizon, initial_position_m=r0, initial_velocity_m_s=v0,
        final_position_m=rf, final_velocity_m_s=vf, max_accel_m_s2=max_accel,
        thrust_limit=limit, objective_weights=objective_weights, constraints=constraints,
        waypoints=tuple(waypoints), solver=solver, solver_options=options,
        initial_guess=guess, verification_model=verification_model,
        position_tolerance_m=pos_tol, velocity_tolerance_m_s=vel_tol,
    )


#: The largest thrust acceleration a problem file may give [m/s^2] (10 g).
MAX_ACCEL_M_S2 = 98.0665
#: The largest relative position and speed of a boundary state: the relative-motion models
#: are for proximity operations, far inside an orbit's radius [m], [m/s].
MAX_RANGE_M = 1.0e6
MAX_SPEED_M_S = 1.0e3


#: The smallest thrust acceleration [m/s^2] (electric propulsion is ~1e-5 .. 1e-4).
MIN_ACCEL_M_S2 = 1e-7
#: The largest target orbit radius (altitude or semi-major axis) [m]: ~2.6 x the Moon's.
MAX_ORBIT_RADIUS_M = 1.0e9
#: The shortest horizon [s] and the smallest corridor length (radius, semi-axis) [m].
MIN_DURATION_S = 1.0
MIN_LENGTH_M = 1e-3


def _at_least(key: str, value: float, low: float, unit: str) -> None:
    if value < low:
        raise InputError(f"{key} = {value:g} {unit} is below {low:g} {unit}")


def _at_most(key: str, value: float, high: float, unit: str) -> None:
    if value > high:
        raise InputError(f"{key} = {value:g} {unit} is above {high:g} {unit}")


def _check_relative_state(table: str, r, v) -> None:
    if max(abs(c) for c in r) > MAX_RANGE_M:
        raise InputError(f"{table}.position_m = {list(r)}: a component is beyond "
                         f"{MAX_RANGE_M:g} m (the relative-motion models are for proximity "
                         "operations)")
    if max(abs(c) for c in v) > MAX_SPEED_M_S:
        raise InputError(f"{table}.velocity_m_s = {list(v)}: a component is beyond "
                         f"{MAX_SPEED_M_S:g} m/s")


def read_problem_data(path: str | Path, kind: str = "problem") -> dict:
    """The raw TOML document (a dict) of a problem file, with the file checks of
    :func:`rvd.datafile.read_toml` (exists, a regular file, at most :data:`MAX_FILE_BYTES`,
    UTF-8 text without NUL bytes, a leading byte-order mark dropped, well-formed TOML); every
    error is an :class:`InputError` naming the file (``kind`` names it in the messages)."""
    return read_toml(path, kind)


def load_problem(path: str | Path) -> Problem:
    """Read and validate an approach-problem file; :class:`InputError` names the file and
    what is wrong. The file rules (UTF-8, a byte-order mark accepted, no NUL) are those of
    :func:`read_problem_data`."""
    data = read_problem_data(path)
    try:
        return parse_problem(data, source=str(path))
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
