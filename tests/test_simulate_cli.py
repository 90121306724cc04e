"""`rvd simulate FILE.toml [--json OUT] [--plot OUT.png] [--quiet]`: exit 0 docked, 3 missed or
timed out (the JSON and the figure still written), 2 bad input with one line naming the file
and the key; the pinned JSON keys, their shapes and their consistency, and the delta-v recounted
from the JSON and the vehicle file.

In-process runs call :func:`rvd.cli.main`; one bad-input case runs ``python -m rvd`` in a
subprocess. Bad vehicle files are shipped text with one edit, in tmp_path, named by a scenario
through a path relative to the scenario's folder.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from rvd.cli import main
from rvd.docking.scenario import load_scenario, scenarios_dir
from rvd.docking.vehicles import vehicles_dir

LVLH = scenarios_dir() / "lvlh_hold.toml"
ROTATING = scenarios_dir() / "rotating_target.toml"
CHASER = vehicles_dir() / "chaser.toml"
TARGET = vehicles_dir() / "target.toml"
PNG = b"\x89PNG\r\n\x1a\n"

PINNED = {"status", "contact", "delta_v_m_s", "t_s", "port_position_m", "attitude_error_deg"}
CONTACT_KEYS = {"time_s", "closing_speed_m_s", "lateral_offset_m", "lateral_speed_m_s",
                "angular_misalignment_deg", "relative_rate_deg_s"}
STATUSES = {"docked", "missed", "timeout"}


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def edited(source: Path, dest: Path, *edits) -> Path:
    """``source`` copied to ``dest`` with text edits (old, new); a stale edit fails loudly."""
    text = source.read_text()
    for old, new in edits:
        assert old in text, f"{old!r} is not in {source.name}: the test's edit is stale"
        text = text.replace(old, new, 1)
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(text)
    return dest


def is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@pytest.fixture(autouse=True)
def report_home(tmp_path, monkeypatch) -> Path:
    """Internal-error reports (there should be none) go under tmp_path."""
    home = tmp_path / "state"
    monkeypatch.setenv("XDG_STATE_HOME", str(home))
    return home


def check_pinned_json(data: dict, scenario_path: Path) -> None:
    """The pinned keys, their types and shapes, and their consistency."""
    assert PINNED <= set(data)
    assert data["status"] in STATUSES
    assert set(data["contact"]) == CONTACT_KEYS
    assert is_number(data["delta_v_m_s"]) and data["delta_v_m_s"] >= 0
    t, pos, att = data["t_s"], data["port_position_m"], data["attitude_error_deg"]
    assert len(t) == len(pos) == len(att) >= 2
    assert all(is_number(v) for v in t) and all(is_number(v) for v in att)
    assert all(isinstance(r, list) and len(r) == 3 and all(is_number(v) for v in r) for r in pos)
    assert t[0] == 0.0 and all(b > a for a, b in zip(t, t[1:], strict=False))
    assert all(v >= 0 for v in att)  # an angle of rotation
    # the first row is the scenario file's [chaser] port_position_m (1e-9 m: round-off)
    start = tomllib.loads(scenario_path.read_text())["chaser"]["port_position_m"]
    assert pos[0] == pytest.approx(start, abs=1e-9)
    if data["status"] == "docked":
        assert all(is_number(data["contact"][k]) for k in CONTACT_KEYS)
        assert t[-1] == data["contact"]["time_s"]


def recount_delta_v(data: dict, vehicle_path: Path) -> float:
    """sum over periods and thrusters of on-time x full thrust / mass, from the JSON's
    thruster_on_time_s and the vehicle file (thrusters matched by name)."""
    vehicle = tomllib.loads(vehicle_path.read_text())
    thrust = {th["name"]: th["max_thrust_n"] for th in vehicle["thruster"]}
    assert data["thrusters"] == [th["name"] for th in vehicle["thruster"]]
    on = data["thruster_on_time_s"]
    assert len(on) == len(data["thruster_period_start_s"])
    impulse = sum(row[k] * thrust[name] for row in on
                  for k, name in enumerate(data["thrusters"]))
    return impulse / vehicle["mass_kg"]


# --------------------------------------------------------------------------------------------
# Docked: exit 0
# --------------------------------------------------------------------------------------------


def test_a_docked_run_exits_0_and_writes_the_pinned_json_and_a_figure(tmp_path, capsys):
    out_json, out_png = tmp_path / "run.json", tmp_path / "run.png"
    code, out, err = run(["simulate", LVLH, "--json", out_json, "--plot", out_png], capsys)
    assert code == 0, err
    assert err == ""
    assert "docked" in out and "delta-v" in out
    data = json.loads(out_json.read_text())
    check_pinned_json(data, LVLH)
    assert data["status"] == "docked"
    contact = data["contact"]
    # a typical mechanism's capture envelope (literal limits)
    assert 0 < contact["closing_speed_m_s"] <= 0.15
    assert contact["lateral_offset_m"] <= 0.1
    assert contact["angular_misalignment_deg"] <= 5.0
    assert contact["relative_rate_deg_s"] <= 0.5
    # contact in the period after the last recorded period start (control period from the
    # scenario: the default 10 Hz)
    period = 1.0 / data["control_rate_hz"]
    assert data["thruster_period_start_s"][-1] == data["t_s"][-2]
    assert 0 <= contact["time_s"] - data["t_s"][-2] <= period
    assert abs(data["port_position_m"][-1][0]) < 1e-3  # axial separation ~0 at contact
    # delta-v recounted from the JSON's on-times and the vehicle file (rel 1e-12: the same
    # sum in another order)
    assert data["delta_v_m_s"] == pytest.approx(recount_delta_v(data, CHASER), rel=1e-12)
    assert len(data["thruster_on_time_s"]) == len(data["t_s"]) - 1  # periods + the contact
    assert out_png.read_bytes()[:8] == PNG


def test_quiet_with_json_to_stdout_prints_only_the_json(capsys):
    code, out, err = run(["simulate", ROTATING, "--json", "-", "--quiet"], capsys)
    assert code == 0, err
    assert err == ""
    data = json.loads(out)
    check_pinned_json(data, ROTATING)
    assert data["status"] == "docked"


# --------------------------------------------------------------------------------------------
# Missed, timeout: exit 3, the record still written
# --------------------------------------------------------------------------------------------


def test_a_tumble_beyond_the_thruster_authority_exits_3_and_still_writes_the_json(tmp_path,
                                                                                   capsys):
    """A target tumbling at [4, 4, 0] deg/s: merely following its port is beyond the chaser's
    layout (tests/test_simulate.py shows it with a linear program on the vehicle file)."""
    path = edited(ROTATING, tmp_path / "tumble.toml",
                  ("rate_deg_s = [0.5, 0.0, 0.0]", "rate_deg_s = [4.0, 4.0, 0.0]"),
                  ("rate_error_deg_s = [0.5, 0.0, 0.0]", "rate_error_deg_s = [0.0, 0.0, 0.0]"))
    out_json, out_png = tmp_path / "tumble.json", tmp_path / "tumble.png"
    code, out, err = run(["simulate", path, "--json", out_json, "--plot", out_png, "--quiet"],
                         capsys)
    assert code == 3
    line = one_line(err)
    assert line.startswith("rvd simulate: error: missed: ")
    assert "thruster authority" in line
    assert "missed" in out  # the summary even with --quiet
    data = json.loads(out_json.read_text())
    check_pinned_json(data, path)
    assert data["status"] == "missed"
    assert "thruster authority" in data["reason"]
    assert all(v is None for v in data["contact"].values())
    assert data["delta_v_m_s"] == pytest.approx(recount_delta_v(data, CHASER), rel=1e-12)
    assert out_png.read_bytes()[:8] == PNG


def test_a_short_time_limit_exits_3_with_status_timeout(tmp_path, capsys):
    path = edited(LVLH, tmp_path / "short.toml", ("time_limit_s = 1500.0", "time_limit_s = 20.0"))
    out_json = tmp_path / "short.json"
    code, out, err = run(["simulate", path, "--json", out_json], capsys)
    assert code == 3
    line = one_line(err)
    assert line.startswith("rvd simulate: error: timeout: ") and "time limit" in line
    data = json.loads(out_json.read_text())
    check_pinned_json(data, path)
    assert data["status"] == "timeout"
    assert all(v is None for v in data["contact"].values())
    assert data["t_s"][-1] == pytest.approx(20.0, abs=1e-9)  # the record ends at the limit
    assert all(b > a for a, b in zip(data["t_s"], data["t_s"][1:], strict=False))


def test_a_run_beyond_the_size_limits_is_refused_unless_forced(tmp_path, capsys):
    # 1e5 s at 10 Hz control and 50 Hz integration: 1e6 periods, 5e6 steps (limits 2e5, 2e6)
    path = edited(LVLH, tmp_path / "long.toml", ("time_limit_s = 1500.0",
                                                 "time_limit_s = 100000.0"))
    out_json = tmp_path / "long.json"
    code, out, err = run(["simulate", path, "--json", out_json], capsys)
    assert code == 2 and not out and not out_json.exists()
    line = one_line(err)
    assert "time_limit_s" in line and "--force" in line


# --------------------------------------------------------------------------------------------
# Bad input: exit 2, one line naming the file and the key, nothing written
# --------------------------------------------------------------------------------------------

BAD_VEHICLES = [
    pytest.param("chaser", CHASER, ("[-120.0, 47200.0, -85.0],", "[-150.0, 47200.0, -85.0],"),
                 "inertia_kg_m2 is not symmetric", id="non-symmetric-inertia"),
    pytest.param("target", TARGET, ("[290000.0, 1200.0, -8000.0],",
                                    "[-290000.0, 1200.0, -8000.0],"),
                 "inertia_kg_m2 is not positive-definite", id="non-positive-definite-inertia"),
    pytest.param("target", TARGET, ("q_body_from_port = [1.0, 0.0, 0.0, 0.0]",
                                    "q_body_from_port = [1.0, 0.0, 0.0, 0.1]"),
                 "port[0].q_body_from_port = [1.0, 0.0, 0.0, 0.1] is not normalized",
                 id="unnormalized-quaternion"),
    pytest.param("chaser", CHASER, ("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 0.0]"),
                 "thruster[0].direction = [0.0, 0.0, 0.0] has zero length",
                 id="zero-length-thruster-direction"),
]


def scenario_naming(tmp_path: Path, role: str, vehicle_ref: str) -> Path:
    """lvlh_hold.toml in tmp_path/scenarios/ with [role].vehicle = vehicle_ref."""
    return edited(LVLH, tmp_path / "scenarios" / "s.toml",
                  (f'vehicle = "{role}"', f'vehicle = "{vehicle_ref}"'))


@pytest.mark.parametrize(("role", "source", "edit", "match"), BAD_VEHICLES)
def test_a_bad_vehicle_file_is_exit_2_with_one_line_naming_the_file_and_the_key(
        tmp_path, capsys, monkeypatch, role, source, edit, match):
    good = edited(source, tmp_path / "vehicles" / "good.toml")
    edited(source, tmp_path / "vehicles" / "bad.toml", edit)
    # control: the unedited copy, by the same kind of relative path, loads
    load_scenario(scenario_naming(tmp_path / "control", role, f"../../vehicles/{good.name}"))
    path = scenario_naming(tmp_path, role, "../vehicles/bad.toml")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the path is relative to the scenario's folder, not here
    out_json = tmp_path / "out.json"
    code, out, err = run(["simulate", path, "--json", out_json], capsys)
    assert code == 2
    line = one_line(err)
    assert line.startswith("rvd simulate: error: ")
    assert str(path) in line and f"{role}.vehicle" in line
    assert str(path.parent / "../vehicles/bad.toml") in line  # resolved from its folder
    assert match in line
    assert out == "" and not out_json.exists()


@pytest.mark.parametrize(("ref", "match"), [
    ("no_such_vehicle", "'no_such_vehicle' is looked up as models_dir()/vehicles/"),
    ("../vehicles/missing.toml", "a path relative to the folder"),
], ids=["bare-name", "relative-path"])
def test_a_scenario_naming_a_vehicle_that_does_not_exist_is_exit_2(tmp_path, capsys, ref,
                                                                    match):
    path = scenario_naming(tmp_path, "chaser", ref)
    out_json = tmp_path / "out.json"
    code, out, err = run(["simulate", path, "--json", out_json], capsys)
    assert code == 2
    line = one_line(err)
    assert str(path) in line and "chaser.vehicle" in line and "does not exist" in line
    assert match in line
    assert out == "" and not out_json.exists()


def test_a_missing_scenario_file_is_exit_2(tmp_path, capsys):
    missing = tmp_path / "no_such_scenario.toml"
    code, out, err = run(["simulate", missing, "--json", tmp_path / "out.json"], capsys)
    assert code == 2
    line = one_line(err)
    assert str(missing) in line and "does not exist" in line
    assert out == "" and not (tmp_path / "out.json").exists()


def test_bad_input_through_python_m_rvd_is_one_line_and_exit_2_without_traceback(tmp_path):
    edited(CHASER, tmp_path / "vehicles" / "bad.toml",
           ("[-120.0, 47200.0, -85.0],", "[-150.0, 47200.0, -85.0],"))
    path = scenario_naming(tmp_path, "chaser", "../vehicles/bad.toml")
    out_json = tmp_path / "out.json"
    proc = subprocess.run([sys.executable, "-m", "rvd", "simulate", str(path), "--json",
                           str(out_json)], capture_output=True, text=True, cwd=tmp_path,
                          timeout=120,
                          env={**os.environ, "XDG_STATE_HOME": str(tmp_path / "state")})
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    line = one_line(proc.stderr)
    assert line.startswith("rvd simulate: error: ") and "is not symmetric" in line
    assert proc.stdout == "" and not out_json.exists()
