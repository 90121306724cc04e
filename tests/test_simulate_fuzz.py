"""Issue 7 ("fail-safe CLI") for ``rvd simulate``: a property-based test (hypothesis) of its
error boundary, the sibling of tests/test_cli_fuzz.py (``rvd solve``), whose TOML writer,
mutation strategies, folder snapshot and in-process runner it imports.

Strategies (:func:`sim_cases`) start from a shipped scenario (``models/scenarios/*.toml``;
``lvlh_hold`` drawn twice as often as ``inertial_hold`` and ``rotating_target``) with its
``time_limit_s`` set to 1..30 s, so that a run that starts is short (it ends in a timeout, exit
3, with its outputs written), and mutate

- the vehicle file, sometimes (1 in 3): the shipped chaser (or target) is copied into the
  example folder as ``vehicle.toml`` and the scenario points to it by a path relative to its
  folder (``vehicle.toml``, ``./vehicle.toml``, ``afolder/../vehicle.toml``); the copy gets
  vehicle mutations (:func:`mutated_vehicle`: mass, inertia rows, a port's
  ``q_body_from_port``, a thruster's direction / max_thrust_n / min_impulse_bit_n_s, all or
  some thrusters dropped, a port renamed so that the scenario's port does not exist, a
  thruster renamed (its name is a figure label), ...),
  the generic mutations of the solve fuzzer and sometimes a text or byte mutation;
- the scenario's data: 0..2 scenario-specific changes (:data:`SIM_EXTENSIONS`: valid keys the
  seeds leave out, on every table, ``[[guidance.gate]]`` lists, other attitude modes and
  orbits, a chaser close to the port that docks within the time limit, misplaced and
  misspelt keys, boundary values, names with ``$`` or without a glyph in the figure's font),
  then, in half the examples, 0..3 generic mutations
  (:func:`tests.test_cli_fuzz.mutated_data`: drop, retype, perturb, extreme, unknown key,
  repeat);
- a budget guard (:func:`_budget`), recorded in the steps: a scenario that would integrate
  more than :data:`MAX_STEPS` steps or unroll more than :data:`MAX_SUBSTEPS` substeps per
  control period gets a shorter ``time_limit_s`` / a lower ``integration_rate_hz``;
- its text and bytes (:func:`tests.test_cli_fuzz.encoded`: truncation, BOM, UTF-16/32,
  Latin-1, NUL, a raw control character or byte, CRLF, a duplicated line, 2 MB);
- and the command line: ``--json`` / ``--plot`` (none, new, an existing sentinel file, the
  scenario itself by three spellings, the vehicle file it reads, each other, a folder, a
  missing folder, odd extensions, ``-``, ``""``, ``/dev/null``, a name that is not UTF-8, a
  name too long), ``--engine`` (auto, c, casadi, junk; auto / c only when the closed loop's
  shape is the one already compiled, see :func:`_engine_shape`, else CasADi), ``--quiet``, an
  unknown option, a missing option value, the scenario path (missing, a folder, a symlink, a
  file that is not a scenario), the option order.

Each example runs in a fresh folder (``problem.toml``, the scenario, so that the output paths of
the solve fuzzer mean the same here; ``existing.json`` and ``existing.png`` with sentinel
content, a folder ``afolder``, a symlink ``link-to-problem.json``, maybe ``vehicle.toml``) and
:func:`check_simulate` asserts:

- exit code in {0, 2, 3}; no ``Traceback``; no leaked warning; no temporary left; a bounded
  time (:data:`tests.test_cli_fuzz.BOUND_S` in-process, a timeout as a subprocess);
- exit 2: one line ``rvd simulate: error: ...`` naming the file (and so the key) or the option
  (argparse: the usage, then one line), nothing on stdout, the folder byte-identical (the
  vehicle file too);
- exit 3: the reason on stderr (the last line ``rvd simulate: error: ...``); if it is a
  finished run (``missed: ...`` / ``timeout: ...``) every requested output is written and
  complete (strict JSON with status "missed" or "timeout", the pinned keys, arrays of matching
  lengths; a figure in the format of its extension; with ``--json -`` stdout is that JSON
  alone), else (it failed before the end, e.g. a divergence) nothing is written and stdout is
  empty; either way no other file changes;
- exit 0: status "docked", the contact time set; only the requested outputs changed; with
  ``--quiet`` (and no ``--json -``) stdout is empty;
- never an input replaced (the scenario, and the vehicle file it names).

Budget, measured on 2 cores: :data:`EXAMPLES` (400) derandomized in-process examples ~15 s
(about two thirds fail at parsing, in milliseconds; the others fly 1..30 s of docking in
~0.05 s, a new closed-loop shape costs ~1 s of CasADi graph building, a figure ~0.3 s), 3
subprocess runs of ``python -m rvd simulate`` (2 fixed, 1 drawn) ~3.5 s, two interrupted
subprocess runs (SIGINT, SIGTERM) ~2.7 s, the saved cases ~1.5 s: ~23 s for ``python -m pytest
tests/test_simulate_fuzz.py -q``. ``--engine auto`` / ``c`` are drawn only for the seeds'
closed-loop shape, so a machine without it in ``~/.cache/rvd/c`` compiles it once (~3 s).
``RVD_FUZZ_EXAMPLES=N`` makes an exploratory run of N random (not derandomized) examples.

Saved cases: ``tests/fuzz_cases/simulate/<name>.toml`` (the scenario's exact bytes),
``<name>.args`` (the arguments after ``rvd``, one per line; ``{problem}`` is the scenario's
path, ``{dir}`` its folder; ``# exit: N`` also asserts that exit code, other ``#`` lines are
comments) and optionally ``<name>.vehicle.toml`` (copied to ``{dir}/vehicle.toml``).
:func:`test_saved_case` runs each with the same assertions; a name in :data:`KNOWN_FAILURES`
(a failure reported, not yet fixed) is ``xfail(strict=True)``: it must fail until it is fixed,
and then the entry is removed. The fuzz test itself tolerates a failure that matches one of
:data:`KNOWN_SIGNATURES` (counted as an event), so that it stays green and still catches a new
one. To save a new failure: run with ``RVD_FUZZ_SAVE=/some/folder``; the failing example is
written there as ``last.toml`` / ``last.args`` (/ ``last.vehicle.toml``).
"""

from __future__ import annotations

import contextlib
import copy
import json
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from rvd.outputs import printable
from tests import test_cli_fuzz as cli_fuzz
from tests.test_cli_fuzz import (
    FACTORS,
    INF,
    NAN,
    PDF,
    PNG,
    SENTINEL,
    SUBPROCESS_TIMEOUT_S,
    SVG,
    _is_number,
    _option_values,
    _outputs,
    _snapshot,
    dumps,
    encoded,
    mutated_data,
)

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "models" / "scenarios"
VEHICLES = ROOT / "models" / "vehicles"
CASES = Path(__file__).resolve().parent / "fuzz_cases" / "simulate"

#: in-process examples of the fuzz test
EXAMPLES = 400
#: the budget guard: integration steps a run may take (30 s at the default 50 Hz), and
#: integration substeps per control period (the CasADi graph is unrolled over them)
MAX_STEPS = 1500
MAX_SUBSTEPS = 20

#: seed scenario -> weight
SEEDS = {"lvlh_hold": 2, "inertial_hold": 1, "rotating_target": 1}
SEED_DATA = {name: tomllib.loads((SCENARIOS / f"{name}.toml").read_text(encoding="utf-8"))
             for name in SEEDS}
VEHICLE_DATA = {name: tomllib.loads((VEHICLES / f"{name}.toml").read_text(encoding="utf-8"))
                for name in ("chaser", "target")}
TIME_LIMITS = [1.0, 2.0, 5.0, 10.0, 30.0]

#: Saved cases that fail today (reported, not yet fixed): xfail(strict=True) in
#: :func:`test_saved_case`; remove the name once the fix lands. One line each: why.
KNOWN_FAILURES: set[str] = set()  # none open: each saved case passes
#: (regex on the broken property's first line and stderr, regex on the case's files or None,
#: name): a failure of the fuzz test that matches is a known one (see KNOWN_FAILURES): it does
#: not fail the example, it is counted as an event instead.
KNOWN_SIGNATURES: list[tuple[str, bytes | None, str]] = []


# --------------------------------------------------------------------------------------------
# Strategies
# --------------------------------------------------------------------------------------------

_NEAR = {"port_position_m": [0.3, 0.0, 0.0], "port_velocity_m_s": [-0.03, 0.0, 0.0],
         "attitude_error_deg": [0.0, 0.0, 0.0], "rate_error_deg_s": [0.0, 0.0, 0.0]}

#: (path, value) of scenario-specific changes: valid keys and tables the seeds leave out,
#: boundary values, other modes, misplaced and misspelt keys. ("chaser", "*") = the _NEAR
#: start (docks in ~10 s, within the time limit).
SIM_EXTENSIONS = st.sampled_from([
    (("chaser", "*"), _NEAR),
    (("chaser", "*"), _NEAR),
    (("chaser", "port_position_m"), [1000.0, 0.0, 0.0]),
    (("chaser", "port_position_m"), [0.0, 0.0, 0.0]),
    (("chaser", "port_position_m"), [5e-324, 0.0, 0.0]),
    (("chaser", "port_position_m"), [0.05, 0.5, 0.0]),
    (("chaser", "port_velocity_m_s"), [2.0, 0.0, 0.0]),
    (("chaser", "port_velocity_m_s"), [-1.0, 0.0, 0.0]),
    (("chaser", "attitude_error_deg"), [180.0, 90.0, -180.0]),
    (("chaser", "attitude_error_deg"), [0.0, 90.0001, 0.0]),
    (("chaser", "rate_error_deg_s"), [10.0, 0.0, 0.0]),
    (("chaser", "port"), "aft"),
    (("chaser", "vehicle"), "target"),
    (("chaser", "vehicle"), "../vehicles/chaser.toml"),
    (("chaser", "vehicle"), "no_such_vehicle"),
    (("chaser", "vehicle"), "afolder/"),
    (("chaser", "vehicle"), "existing.json"),
    (("chaser", "vehicle"), "problem.toml"),
    (("chaser", "vehicle"), "/dev/null"),
    (("chaser", "vehicle"), ""),
    (("chaser", "vehicle"), "chaser" * 50),
    (("target", "vehicle"), "x" * 300 + ".toml"),
    (("chaser", "hold_gain_1_s"), 0.5),
    (("target", "vehicle"), "chaser"),
    (("target", "port"), "aft"),
    (("target", "port"), "Forward"),
    (("target", "attitude"), "rotating"),
    (("target", "attitude"), "inertial"),
    (("target", "attitude"), "LVLH"),
    (("target", "rate_deg_s"), [0.5, 0.0, 0.0]),
    (("target", "rate_deg_s"), [10.0, 0.0, 0.0]),
    (("target", "hold_gain_1_s"), 1.0),
    (("target", "attitude_offset_deg"), [180.0, -90.0, 180.0]),
    (("target", "attitude_offset_deg"), [30.0, 10.0, 5.0]),
    (("orbit", "gravity"), "point_mass"),
    (("orbit", "gravity"), "egm96"),
    (("orbit", "drag"), False),
    (("orbit", "drag"), "yes"),
    (("orbit", "altitude_m"), 150000.0),
    (("orbit", "eccentricity"), 0.01),
    (("orbit", "inclination_deg"), 180.0),
    (("orbit",), {"semi_major_axis_m": 6.9e6, "eccentricity": 0.05, "inclination_deg": 51.6,
                  "true_anomaly_deg": 90.0, "gravity": "j2"}),
    (("guidance",), {}),
    (("guidance", "control_rate_hz"), 20.0),
    (("guidance", "control_rate_hz"), 1000.0),
    (("guidance", "control_rate_hz"), 1.0),
    (("guidance", "integration_rate_hz"), 10.0),
    (("guidance", "integration_rate_hz"), 100.0),
    (("guidance", "integration_rate_hz"), 55.0),
    (("guidance", "integration_rate_hz"), 1000.0),
    (("guidance", "position_gain_1_s"), 1.0),
    (("guidance", "velocity_time_constant_s"), 0.1),
    (("guidance", "velocity_time_constant_s"), 100.0),
    (("guidance", "rate_time_constant_s"), 0.05),
    (("guidance", "max_lateral_speed_m_s"), 1.0),
    (("guidance", "corridor_half_angle_deg"), 60.0),
    (("guidance", "attitude_gain_1_s"), 1.0),
    (("guidance", "max_attitude_rate_deg_s"), 10.0),
    (("guidance", "attitude_deadband_deg"), 0.0),
    (("guidance", "attitude_deadband_deg"), 10.0),
    (("guidance", "velocity_deadband_m_s"), 0.1),
    (("guidance", "contact_speed_m_s"), 0.1),
    (("guidance", "contact_speed_m_s"), 0.08),
    (("guidance", "corridor_margin_m"), 1.0),
    (("guidance", "gates"), [{"range_m": 30.0, "max_closing_speed_m_s": 0.1}]),
    (("guidance", "gate"), [{"range_m": 30.0, "max_closing_speed_m_s": 0.1}]),
    (("guidance", "gate"), [{"range_m": 1000.0, "max_closing_speed_m_s": 1.0},
                            {"range_m": 1e-9, "max_closing_speed_m_s": 0.05}]),
    (("guidance", "gate"), [{"range_m": 10.0, "max_closing_speed_m_s": 0.2},
                            {"range_m": 30.0, "max_closing_speed_m_s": 0.1}]),
    (("guidance", "gate"), [{"range_m": 10.0, "max_closing_speed_m_s": 0.05},
                            {"range_m": 10.0, "max_closing_speed_m_s": 0.08}]),
    (("guidance", "gate"), [{"range_m": 3.0, "max_closing_speed_m_s": 0.01}]),
    (("guidance", "gate"), []),
    (("guidance", "gate"), {"range_m": 30.0, "max_closing_speed_m_s": 0.1}),
    (("capture", "max_closing_speed_m_s"), 1.0),
    (("capture", "max_closing_speed_m_s"), 0.03),
    (("capture", "min_closing_speed_m_s"), 0.03),
    (("capture", "min_closing_speed_m_s"), 0.01),
    (("capture", "max_lateral_offset_m"), 1e-9),
    (("capture", "max_lateral_speed_m_s"), 1.0),
    (("capture", "max_misalignment_deg"), 1e-6),
    (("capture", "max_relative_rate_deg_s"), 10.0),
    (("capture", "range_m"), 1.0),
    (("capture",), []),
    (("description",), "caf\u00e9 \u202e\x1b[31m red"),
    (("name",), "x" * 300),
    (("name",), "\x1b]0;title\x07"),
    (("name",), "\u30c9\u30c3\u30ad\u30f3\u30b0 \U0001f680"),
    (("name",), "$\\notacommand$"),
    (("name",), "a$^$b"),
    (("name",), "100$ or 5 $"),
    (("time_limit_s",), 0.5),
    (("time_limit_s",), 1.0),
    (("time_limit_s",), 1e5 + 1),
    (("time_limit_s",), 30),
])


def _apply(data: dict, path: tuple, value) -> bool:
    """Set ``path`` to ``value`` in ``data`` (creating tables); False if a parent is not a
    table (an earlier mutation retyped it)."""
    table = data
    for p in path[:-1]:
        if not isinstance(table, dict):
            return False
        table = table.setdefault(p, {})
    if not isinstance(table, dict):
        return False
    if path[-1] == "*":
        table.update(copy.deepcopy(value))
    else:
        table[path[-1]] = copy.deepcopy(value)
    return True


QUATERNIONS = [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0], [0.7071, 0.0, 0.7071, 0.0],
               [0.5, 0.5, 0.5, 0.5], [1.0, 0.0, 0.0, 1e-10], [2.0, 0.0, 0.0, 0.0],
               [0.0, 0.0, 0.0, 0.0], [NAN, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0],
               [-1.0, 0.0, 0.0, 0.0]]
DIRECTIONS = [[0.0, 0.0, 0.0], [1e-13, 0.0, 0.0], [1e-11, 0.0, 0.0], [-1.0, 0.0, 0.0],
              [1e300, 1e300, 0.0], [NAN, 0.0, 0.0], [1.0, 0.0]]


def _one_of(draw, items: list):
    return draw(st.sampled_from(items)) if items else None


@st.composite
def vehicle_changes(draw, data: dict) -> list[str]:
    """0..2 vehicle-specific mutations of ``data`` (in place); their description."""
    steps = []
    for _ in range(draw(st.integers(0, 2))):
        kind = draw(st.sampled_from(["mass", "inertia", "quaternion", "direction", "thrust",
                                     "mib", "no-thrusters", "some-thrusters", "port-name",
                                     "cm", "aero", "thruster-name"]))
        thrusters = data.get("thruster")
        thrusters = thrusters if isinstance(thrusters, list) else []
        thrusters = [t for t in thrusters if isinstance(t, dict)]
        ports = data.get("port")
        ports = [p for p in ports if isinstance(p, dict)] if isinstance(ports, list) else []
        if kind == "mass":
            mass = data.get("mass_kg")
            new = draw(st.sampled_from([1e-9, 1e-3, 1.0, 1e6, 1e6 + 1, 0.0, -8200.0, INF]))
            if _is_number(mass) and draw(st.booleans()):
                new = mass * draw(st.sampled_from(FACTORS))
            data["mass_kg"] = new
            steps.append(f"vehicle mass_kg = {new!r}")
        elif kind == "inertia":
            rows = copy.deepcopy(data.get("inertia_kg_m2"))
            how = draw(st.sampled_from(["zero-row", "swap", "scale-row", "negate", "triangle",
                                        "2x3", "tiny", "huge", "nan"]))
            if not (isinstance(rows, list) and len(rows) == 3
                    and all(isinstance(r, list) and len(r) == 3 for r in rows)):
                rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            i = draw(st.integers(0, 2))
            if how == "zero-row":
                rows[i] = [0.0, 0.0, 0.0]
            elif how == "swap":
                rows[i], rows[(i + 1) % 3] = rows[(i + 1) % 3], rows[i]
            elif how == "scale-row":
                rows[i] = [v * draw(st.sampled_from([1.0 + 1e-12, 1.001, 10.0, -1.0]))
                           for v in rows[i]]
            elif how == "negate":
                rows[i][i] = -rows[i][i]
            elif how == "triangle":
                rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0 + 1e-6]]
            elif how == "2x3":
                rows = rows[:2]
            elif how == "tiny":
                rows = [[v * 1e-12 for v in r] for r in rows]
            elif how == "huge":
                rows = [[v * 1e30 for v in r] for r in rows]
            else:
                rows[i][i] = NAN
            data["inertia_kg_m2"] = rows
            steps.append(f"vehicle inertia_kg_m2 {how} (row {i})")
        elif kind == "quaternion" and ports:
            port = _one_of(draw, ports)
            port["q_body_from_port"] = q = draw(st.sampled_from(QUATERNIONS))
            steps.append(f"vehicle port {port.get('name')!r} q_body_from_port = {q!r}")
        elif kind == "direction" and thrusters:
            th = _one_of(draw, thrusters)
            th["direction"] = d = draw(st.sampled_from(DIRECTIONS))
            steps.append(f"vehicle thruster {th.get('name')!r} direction = {d!r}")
        elif kind == "thrust" and thrusters:
            new = draw(st.sampled_from([1e-9, 1e-3, 1e5, 1e5 + 1, 0.0, -220.0, INF]))
            targets = thrusters if draw(st.booleans()) else [_one_of(draw, thrusters)]
            for th in targets:
                th["max_thrust_n"] = new
            steps.append(f"vehicle max_thrust_n = {new!r} on {len(targets)} thrusters")
        elif kind == "mib" and thrusters:
            new = draw(st.sampled_from([0.0, 1e-9, 100.0, 2200.0, 2200.1, 1e300, -0.4]))
            targets = thrusters if draw(st.booleans()) else [_one_of(draw, thrusters)]
            for th in targets:
                th["min_impulse_bit_n_s"] = new
            steps.append(f"vehicle min_impulse_bit_n_s = {new!r} on {len(targets)} thrusters")
        elif kind == "no-thrusters":
            data.pop("thruster", None)
            steps.append("vehicle: every thruster dropped")
        elif kind == "some-thrusters" and thrusters:
            n = draw(st.integers(1, len(thrusters) - 1)) if len(thrusters) > 1 else 0
            data["thruster"] = thrusters[:n] if draw(st.booleans()) else thrusters[n:]
            steps.append(f"vehicle: {len(data['thruster'])} thrusters kept")
        elif kind == "port-name" and ports:
            port = _one_of(draw, ports)
            new = draw(st.sampled_from(["forward2", "aft", "", " forward", "forward\x1b",
                                        "x" * 101]))
            port["name"] = new
            steps.append(f"vehicle port renamed {new!r}")
        elif kind == "thruster-name" and thrusters:  # printable: accepted; figure labels
            th = _one_of(draw, thrusters)
            th["name"] = new = draw(st.sampled_from(["$\\bad$", "a$^$b", "\u63a8\u8fdb\u5668",
                                                     "x" * 100, "aft1_px", "$x$"]))
            steps.append(f"vehicle thruster renamed {new!r}")
        elif kind == "cm":
            data["center_of_mass_m"] = c = draw(st.sampled_from(
                [[500.0, 0.0, 0.0], [500.1, 0.0, 0.0], [1e300, 0.0, 0.0], [-3.4, 0.0, 0.0]]))
            steps.append(f"vehicle center_of_mass_m = {c!r}")
        elif kind == "aero":
            if draw(st.booleans()):
                data.pop("aero", None)
                steps.append("vehicle [aero] dropped")
            elif isinstance(data.get("aero"), dict):
                data["aero"]["ballistic_coefficient_kg_m2"] = b = draw(
                    st.sampled_from([0.0, 1e-300, 1e5, 1e5 + 1]))
                steps.append(f"vehicle ballistic_coefficient_kg_m2 = {b!r}")
    return steps


@st.composite
def mutated_vehicle(draw, name: str) -> tuple[bytes, list[str]]:
    """A copy of the shipped vehicle ``name``, mutated: its bytes and the description."""
    data = copy.deepcopy(VEHICLE_DATA[name])
    steps = [f"vehicle.toml: copy of {name}", *draw(vehicle_changes(data))]
    if draw(st.integers(0, 2)) == 0:
        data, more, _ = draw(mutated_data(data))
        steps += [f"vehicle {s}" for s in more]
    raw, text_step = draw(encoded(dumps(data)))
    if text_step:
        steps.append(f"vehicle {text_step}")
    return raw, steps


def _finite(v) -> bool:
    return _is_number(v) and math.isfinite(v)


def _budget(data: dict) -> list[str]:
    """Keep a run that would start short (see :data:`MAX_STEPS`, :data:`MAX_SUBSTEPS`):
    changes ``data`` in place, returns the description. Values the loader refuses anyway are
    left alone."""
    steps = []
    guidance = data.get("guidance", {})
    guidance = guidance if isinstance(guidance, dict) else {}
    control = guidance.get("control_rate_hz", 10.0)
    integration = guidance.get("integration_rate_hz", 50.0)
    rate = 50.0
    if _finite(control) and _finite(integration) and 0 < control <= 1e3 \
            and 0 < integration <= 1e3:
        rate = integration
        ratio = integration / control
        if round(ratio) > MAX_SUBSTEPS and abs(ratio - round(ratio)) <= 1e-9 * ratio:
            rate = guidance["integration_rate_hz"] = control * MAX_SUBSTEPS
            steps.append(f"budget: guidance.integration_rate_hz = {rate!r}")
    limit = data.get("time_limit_s")
    if _finite(limit) and 1.0 <= limit <= 1e5 and limit * rate > MAX_STEPS:
        data["time_limit_s"] = new = max(1.0, MAX_STEPS / rate)
        steps.append(f"budget: time_limit_s {limit!r} -> {new!r}")
    return steps


#: the shape (gravity, gates, substeps, thrusters) of the closed loop of every seed: its C is
#: compiled once (~/.cache/rvd/c); any other shape would compile again (~10 s)
SEED_SHAPE = ("j2", 3, 5, 24)


def _toml(raw: bytes) -> dict | None:
    try:
        return tomllib.loads(raw.decode("utf-8-sig"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None


def _engine_shape(raw: bytes, vehicle: bytes | None) -> tuple | None:
    """The closed loop's shape of the scenario ``raw`` (as far as tomllib reads it), or None
    if it cannot be told; it decides whether --engine auto / c may be drawn."""
    data = _toml(raw)
    if data is None:
        return None
    try:
        orbit, guidance, chaser = (data.get(k, {}) for k in ("orbit", "guidance", "chaser"))
        gravity = orbit.get("gravity", "point_mass")
        gates = len(guidance["gate"]) if "gate" in guidance else 3
        substeps = round(guidance.get("integration_rate_hz", 50.0)
                         / guidance.get("control_rate_hz", 10.0))
        ref = chaser.get("vehicle")
        if ref in ("chaser", "target"):
            thrusters = 24
        elif vehicle is not None and isinstance(ref, str) and ref.endswith("vehicle.toml"):
            thrusters = len((_toml(vehicle) or {}).get("thruster", []))
        else:
            return None
        return (gravity, gates, substeps, thrusters)
    except (AttributeError, TypeError, ValueError, ZeroDivisionError, OverflowError):
        return None


@dataclass(frozen=True)
class SimCase:
    """One example: the scenario's bytes, the arguments after ``rvd`` (``{problem}``,
    ``{dir}`` placeholders), an optional vehicle file (``{dir}/vehicle.toml``), and how it was
    made."""

    scenario: bytes
    argv: tuple[str, ...]
    vehicle: bytes | None = None
    steps: tuple[str, ...] = ()

    def __repr__(self) -> str:
        def text(raw: bytes) -> str:
            s = raw.decode("utf-8", errors="backslashreplace")
            return s if len(s) <= 3000 else s[:3000] + f"... ({len(raw)} bytes)"

        vehicle = "" if self.vehicle is None else \
            f"\n  vehicle=<<<\n{text(self.vehicle)[:1500]}\n>>>"
        return (f"SimCase(steps={list(self.steps)!r},\n  argv={list(self.argv)!r},\n"
                f"  scenario=<<<\n{text(self.scenario)}\n>>>{vehicle})")


ARG_DIMENSIONS = ["json", "plot", "engine", "extra", "file", "missing-value"]
ORDINARY_JSON = [None, None, "{dir}/out.json", "{dir}/existing.json", "-"]
ORDINARY_PLOT = [None, None, None, None, "{dir}/out.png", "{dir}/existing.png",
                 "{dir}/out.svg", "{dir}/out.pdf"]


@st.composite
def sim_cases(draw) -> SimCase:
    seed = draw(st.sampled_from([n for n, w in SEEDS.items() for _ in range(w)]))
    data = copy.deepcopy(SEED_DATA[seed])
    data["time_limit_s"] = limit = draw(st.one_of(st.sampled_from(TIME_LIMITS),
                                                  st.floats(1.0, 30.0)))
    steps = [f"seed {seed}", f"time_limit_s = {limit!r}"]
    vehicle = None
    if draw(st.integers(0, 2)) == 0:
        which = draw(st.sampled_from(["chaser", "chaser", "target"]))
        vehicle, vsteps = draw(mutated_vehicle(which))
        ref = draw(st.sampled_from(["vehicle.toml", "vehicle.toml", "./vehicle.toml",
                                    "afolder/../vehicle.toml"]))
        data[which]["vehicle"] = ref
        steps += [f"{which}.vehicle = {ref!r}", *vsteps]
    for _ in range(draw(st.integers(0, 2))):
        path, value = draw(SIM_EXTENSIONS)
        if _apply(data, path, value):
            steps.append(f"set {'.'.join(path)} = {value!r}"[:200])
    if draw(st.booleans()):  # half the examples: only scenario-specific changes
        data, more, _ = draw(mutated_data(data))
        steps += more
    steps += _budget(data)
    raw, text_step = draw(encoded(dumps(data)))
    if text_step:
        steps.append(text_step)

    # at most two argument dimensions get odd values, often none: about half of the
    # examples that parse get to fly
    n_bad = draw(st.sampled_from([0, 0, 0, 1, 1, 2]))
    bad = draw(st.sets(st.sampled_from(ARG_DIMENSIONS), min_size=n_bad, max_size=n_bad))
    groups: list[list[str]] = []
    paths = {}
    for option, ext, fine in (("--json", ".json", ORDINARY_JSON),
                              ("--plot", ".png", ORDINARY_PLOT)):
        if option[2:] in bad:
            paths[option] = draw(st.one_of(_outputs(ext), st.just("{dir}/vehicle.toml")))
        else:
            paths[option] = draw(st.sampled_from(fine))
    for option, other in (("--json", "--plot"), ("--plot", "--json")):
        if paths[option] == "SAME":
            paths[option] = paths[other] if paths[other] not in (None, "SAME") else \
                f"{{dir}}/same{'.json' if option == '--json' else '.png'}"
    groups += [[option, path] for option, path in paths.items() if path is not None]
    compiled_shape = _engine_shape(raw, vehicle) == SEED_SHAPE
    if "engine" in bad:
        groups.append(["--engine", draw(st.one_of(
            st.text(max_size=8), st.sampled_from(["C", "CasADi", "casadi ", "auto,c", "",
                                                  "-"])))])
    else:
        engine = draw(st.sampled_from(["casadi"] * 6 + ["auto", "c", None]))
        if engine != "casadi" and not compiled_shape:
            engine = "casadi"
        if engine is not None:
            groups.append(["--engine", engine])
    if draw(st.booleans()):
        groups.append(["--quiet"])
    if "extra" in bad:
        groups.append(draw(st.sampled_from([["--bogus"], ["extra.toml"], ["-x"], ["--"],
                                            ["--intervals", "5"], ["--force"],
                                            ["--engine=casadi", "--engine", "C"]])))
    problem = "{problem}"
    if "file" in bad:
        problem = draw(st.sampled_from(["{dir}/no-such.toml", "{dir}/afolder",
                                        "{dir}/link-to-problem.json", "", "-",
                                        "{dir}/existing.json", "/dev/null",
                                        "{dir}/vehicle.toml", "{dir}/" + "x" * 300 + ".toml"]))
    groups = list(draw(st.permutations(groups)))
    groups.insert(draw(st.integers(0, len(groups))), [problem])
    if "missing-value" in bad:
        groups.append([draw(st.sampled_from(["--json", "--plot", "--engine"]))])
    argv = ["simulate", *(a for g in groups for a in g)]
    return SimCase(scenario=raw, argv=tuple(argv), vehicle=vehicle, steps=tuple(steps))


# --------------------------------------------------------------------------------------------
# Running one case and checking it
# --------------------------------------------------------------------------------------------

#: what a finished run's JSON holds at least, pinned
PINNED_KEYS = ("status", "contact", "delta_v_m_s", "t_s", "port_position_m",
               "attitude_error_deg")
_ERROR = "rvd simulate: error: "


def _layout(folder: Path, case: SimCase) -> Path:
    problem = folder / "problem.toml"
    problem.write_bytes(case.scenario)
    (folder / "existing.json").write_bytes(SENTINEL)
    (folder / "existing.png").write_bytes(SENTINEL)
    (folder / "afolder").mkdir()
    (folder / "link-to-problem.json").symlink_to(problem)
    if case.vehicle is not None:
        (folder / "vehicle.toml").write_bytes(case.vehicle)
    return problem


def _save(case: SimCase) -> None:
    folder = os.environ.get("RVD_FUZZ_SAVE")
    if not folder:
        return
    os.makedirs(folder, exist_ok=True)
    Path(folder, "last.toml").write_bytes(case.scenario)
    Path(folder, "last.args").write_text("\n".join(case.argv) + "\n", encoding="utf-8",
                                         errors="surrogateescape")
    if case.vehicle is not None:
        Path(folder, "last.vehicle.toml").write_bytes(case.vehicle)


def _strict_json(text: str | bytes, what: str) -> dict:
    """JSON as a strict reader takes it (no NaN / Infinity tokens)."""
    def refuse(token):
        raise ValueError(f"non-standard token {token}")

    try:
        data = json.loads(text, parse_constant=refuse)
    except ValueError as exc:
        raise AssertionError(f"{what} is not strict JSON: {exc}") from None
    assert isinstance(data, dict), f"{what}: not a JSON object"
    return data


def _check_record(data: dict, statuses: tuple[str, ...], what: str) -> None:
    """A run's JSON: its status, the pinned keys, consistent arrays."""
    missing = [k for k in PINNED_KEYS if k not in data]
    assert not missing, f"{what}: pinned keys missing: {missing}"
    assert data["status"] in statuses, f"{what}: status {data['status']!r}, not in {statuses}"
    n = len(data["t_s"])
    assert n >= 1, f"{what}: empty t_s"
    assert len(data["port_position_m"]) == n and len(data["attitude_error_deg"]) == n, \
        f"{what}: t_s, port_position_m, attitude_error_deg of different lengths"
    assert all(len(row) == 3 for row in data["port_position_m"]), \
        f"{what}: port_position_m rows not of 3"
    assert isinstance(data["delta_v_m_s"], int | float) and data["delta_v_m_s"] >= 0, \
        f"{what}: delta_v_m_s = {data['delta_v_m_s']!r}"
    contact = data["contact"]
    assert isinstance(contact, dict) and "time_s" in contact, f"{what}: contact {contact!r}"
    if data["status"] == "docked":
        assert contact["time_s"] is not None, f"{what}: docked without a contact time"
    if data["status"] == "timeout":
        assert contact["time_s"] is None, f"{what}: a timeout with a contact time"


def _changed(before: dict, after: dict) -> list[str]:
    return sorted(set(before) ^ set(after)
                  | {p for p in before if p in after and before[p] != after[p]})


def check_simulate(case: SimCase, argv: list[str], folder: Path, code, out: str, err: str,
                   before: dict, after: dict, elapsed: float) -> None:
    """The properties every example must have (see the module docstring)."""
    report = (f"\nexit code {code} after {elapsed:.2f} s\nargv: {argv!r}\n"
              f"stderr:\n{err[-3000:]}\nstdout (first 500 chars):\n{out[:500]}\n{case!r}")
    try:
        cli_fuzz.assert_fail_safe(code, out, err, after, elapsed, report)
        changed = _changed(before, after)
        for name in ("problem.toml", "vehicle.toml"):
            assert name not in changed, f"the input {name} was replaced" + report
        outputs = _option_values(argv)
        targets = {}  # the files the outputs name, relative to the folder
        for option, path in outputs.items():
            if path != "-":
                targets[os.path.relpath(os.path.realpath(path), folder)] = option
        lines = err.rstrip("\n").splitlines()

        if code == 2:
            assert out == "", "bad input printed on stdout" + report
            assert not changed, f"files changed by a refused run: {changed}" + report
            if lines and lines[0].startswith("usage:"):  # argparse: the usage, one line
                assert len(lines) <= 8 and re.match(r"rvd( simulate)?: error: ", lines[-1]), \
                    "an argparse error of more than the usage and one line" + report
            else:
                assert len(lines) == 1 and lines[0].startswith(_ERROR), \
                    "bad input not reported in one line" + report
                names = {"scenario file", "--json", "--plot", "--engine"}
                for a in argv[1:]:
                    if len(a) >= 3 and not a.startswith("--"):
                        names |= {a, printable(a)}
                assert any(n in lines[0] for n in names), \
                    "bad input: the line names neither the file nor the option" + report
            return

        if code == 3:
            assert lines and lines[-1].startswith(_ERROR), \
                "exit 3 without the reason as the last line of stderr" + report
            finished = re.match(_ERROR + r"(missed|timeout): ", lines[-1])
            if not finished:  # failed before the run ended: nothing written
                assert out == "", "an unfinished run printed on stdout" + report
                assert not changed, f"files changed by an unfinished run: {changed}" + report
                return
            statuses: tuple[str, ...] = (finished.group(1),)
        else:
            statuses = ("docked",)
            if "--quiet" in argv and outputs.get("--json") != "-":
                assert out == "", "--quiet, docked: something printed on stdout" + report

        # a finished run (0, or 3 with missed / timeout): every output, complete
        for rel in changed:
            assert rel in targets, f"{rel} changed, though not an output" + report
        for rel, option in targets.items():
            assert rel in after and after[rel][0] == "file", f"{option} not written" + report
            content = after[rel][1]
            if option == "--json":
                try:
                    _check_record(_strict_json(content, option), statuses, option)
                except AssertionError as exc:
                    raise AssertionError(f"{exc}{report}") from None
            else:
                magic = {".png": PNG, ".pdf": PDF, ".svg": SVG}[Path(rel).suffix.lower()]
                assert content.startswith(magic), f"{option}: not {magic!r}" + report
        if outputs.get("--json") == "-":
            try:
                _check_record(_strict_json(out, "--json - (stdout)"), statuses, "--json -")
            except AssertionError as exc:
                raise AssertionError(f"{exc}{report}") from None
    except AssertionError as exc:
        what = str(exc).split("\n", 1)[0] + "\n" + err  # the broken property, stderr
        files = case.scenario + b"\n" + (case.vehicle or b"")
        for pattern, in_files, name in KNOWN_SIGNATURES:
            if re.search(pattern, what) and (in_files is None or re.search(in_files, files)) \
                    and case.steps[:1] != ("saved",):
                with contextlib.suppress(Exception):
                    event(f"known failure: {name}")
                raise _KnownFailure(name) from exc
        _save(case)
        raise


class _KnownFailure(Exception):
    """An example failed the way a failure of KNOWN_FAILURES does (the fuzz test tolerates
    it; the saved case's xfail(strict=True) tracks it)."""


def run_case(case: SimCase, *, subprocess_run: bool = False) -> int:
    """Run ``rvd`` on one case in a fresh folder, check it (:func:`check_simulate`), return the
    exit code (the runner of tests/test_cli_fuzz.py with this file's layout and checks)."""
    return cli_fuzz.run_case(case, subprocess_run=subprocess_run, layout=_layout, save=_save,
                             checker=check_simulate, prefix="rvd-simfuzz-")


# --------------------------------------------------------------------------------------------
# The tests
# --------------------------------------------------------------------------------------------

EXPLORE = bool(os.environ.get("RVD_FUZZ_EXAMPLES"))
FUZZ = settings(max_examples=int(os.environ.get("RVD_FUZZ_EXAMPLES") or EXAMPLES),
                deadline=None, derandomize=not EXPLORE, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much],
                print_blob=False)


def _seed_case(name: str, argv: tuple[str, ...], limit: float = 5.0, **chaser) -> SimCase:
    data = copy.deepcopy(SEED_DATA[name])
    data["time_limit_s"] = limit
    data["chaser"].update(chaser)
    return SimCase(dumps(data).encode(), argv, steps=(f"seed {name}, fixed",))


def test_the_toml_writer_round_trips_every_shipped_scenario_and_vehicle():
    for data in [*SEED_DATA.values(), *VEHICLE_DATA.values()]:
        assert tomllib.loads(dumps(data)) == data


def test_every_seed_shape_is_the_compiled_one():
    """--engine auto / c are drawn only for the seeds' closed-loop shape (else a compile)."""
    for name in SEEDS:
        raw = (SCENARIOS / f"{name}.toml").read_bytes()
        assert _engine_shape(raw, None) == SEED_SHAPE, name


def _tolerate_known(case: SimCase, **kw) -> None:
    try:
        run_case(case, **kw)
    except _KnownFailure:
        pass


@FUZZ
@example(case=_seed_case("lvlh_hold", ("simulate", "{problem}", "--engine", "casadi",
                                       "--json", "{dir}/existing.json", "--plot",
                                       "{dir}/out.png")))
@example(case=_seed_case("lvlh_hold", ("simulate", "{problem}", "--engine", "casadi",
                                       "--quiet", "--json", "-"), 30.0, **_NEAR))
@given(case=sim_cases())
def test_mutated_scenarios_and_arguments_fail_safely(case):
    _tolerate_known(case)


@settings(FUZZ, max_examples=1)
@example(case=_seed_case("rotating_target", ("simulate", "{problem}", "--json",
                                             "{dir}/out.json", "--plot",
                                             "{dir}/existing.png"), 2.0))
@example(case=_seed_case("inertial_hold", ("simulate", "{problem}", "--engine", "casadi",
                                           "--json", "-", "--plot", "{dir}/out.svg"),
                         30.0, **_NEAR))
@given(case=sim_cases())
def test_mutated_cases_as_a_subprocess_end_in_time(case):
    """The same properties through ``python -m rvd simulate`` (a real process: a hang is
    caught by the timeout, and anything printed by C code or at interpreter exit is seen)."""
    if any("\x00" in a for a in case.argv):  # not representable in a process's argv
        case = SimCase(case.scenario, tuple(a.replace("\x00", "?") for a in case.argv),
                       case.vehicle, case.steps)
    _tolerate_known(case, subprocess_run=True)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_run_exits_130_and_writes_nothing(signum):
    """Ctrl-C (or a SIGTERM) in the middle of a long run (1000 m out, a 2e4 s limit, the most
    the size limits allow at 10/50 Hz: ~20 s of flying with the CasADi engine): exit 130
    within a few seconds, the folder as it was (no output, no temporary)."""
    case = _seed_case("lvlh_hold", (), 2e4, port_position_m=[1000.0, 0.0, 0.0])
    with tempfile.TemporaryDirectory(prefix="rvd-simfuzz-") as d:
        folder = Path(d) / "work"
        folder.mkdir()
        problem = _layout(folder, case)
        before = _snapshot(folder)
        env = dict(os.environ, XDG_STATE_HOME=str(Path(d) / "state"), PYTHONWARNINGS="")
        proc = subprocess.Popen([sys.executable, "-m", "rvd", "simulate", str(problem),
                                 "--engine", "casadi", "--json", str(folder / "existing.json"),
                                 "--plot", str(folder / "out.png")],
                                cwd=folder, env=env, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + SUBPROCESS_TIMEOUT_S
            # the output set's temporaries exist: the run is inside its interrupt guard
            while not any(".rvd-tmp" in p.name for p in folder.iterdir()):
                assert proc.poll() is None, f"ended early: {proc.communicate()!r}"
                assert time.monotonic() < deadline, "no temporaries appeared"
                time.sleep(0.05)
            time.sleep(1.0)  # into the flight
            proc.send_signal(signum)
            t0 = time.monotonic()
            out, err = proc.communicate(timeout=10.0)
            elapsed = time.monotonic() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        err_text = err.decode("utf-8", errors="backslashreplace")
        assert proc.returncode == 130, (proc.returncode, err_text)
        assert "Traceback" not in err_text, err_text
        assert elapsed < 5.0, f"{elapsed:.1f} s from SIGINT to exit"
        assert out == b"", out
        assert _snapshot(folder) == before, _changed(before, _snapshot(folder))


@pytest.mark.xfail("thruster-direction-1e300" in KNOWN_FAILURES, strict=True,
                   reason="known failure thruster-direction-1e300")
def test_a_huge_thruster_direction_is_normalized_not_zeroed():
    """What the saved case thruster-direction-1e300 cannot see from outside: the direction
    [1e300, 1e300, 0] of its thruster aft4_my is kept as a unit vector (or refused), never
    silently turned into [0, 0, 0] (a thruster that pushes nowhere)."""
    import warnings

    from rvd.docking.vehicles import load_vehicle
    from rvd.errors import InputError

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the overflow warning is a failure too
        try:
            vehicle = load_vehicle(CASES / "thruster-direction-1e300.vehicle.toml")
        except InputError:
            return  # refused: fine as well
    direction = {t.name: t.direction for t in vehicle.thrusters}["aft4_my"]
    assert math.isclose(math.hypot(*direction), 1.0, rel_tol=1e-12), direction


def _saved_cases() -> list[str]:
    return sorted(p.stem for p in CASES.glob("*.toml") if not p.name.endswith(".vehicle.toml"))


def test_every_known_failure_is_a_saved_case():
    assert KNOWN_FAILURES <= set(_saved_cases())
    assert {name for _, _, name in KNOWN_SIGNATURES} <= KNOWN_FAILURES


@pytest.mark.parametrize("name", [
    pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=f"known failure {name}"))
    if name in KNOWN_FAILURES else name for name in _saved_cases()])
def test_saved_case(name):
    """Every case kept under tests/fuzz_cases/simulate/ has the same properties."""
    lines = (CASES / f"{name}.args").read_text(encoding="utf-8",
                                               errors="surrogateescape").rstrip("\n").split("\n")
    expected = [int(line.split(":", 1)[1]) for line in lines if line.startswith("# exit:")]
    vehicle = CASES / f"{name}.vehicle.toml"
    case = SimCase(scenario=(CASES / f"{name}.toml").read_bytes(),
                   argv=tuple(line for line in lines if not line.startswith("#")),
                   vehicle=vehicle.read_bytes() if vehicle.exists() else None,
                   steps=("saved", name))
    code = run_case(case)
    if expected:  # a hand-picked case may also name its one right exit code
        assert code == expected[0], f"exit {code}, expected {expected[0]}"
