"""`rvd simulate models/scenarios/rocket_*.toml` and `rvd solve ocp/rocket_*.toml`: exit 0 and
the pinned JSON keys; a flat-Earth vacuum vertical flight's burnout speed against Tsiolkovsky
minus the gravity loss (closed form); bad vehicle and scenario files exit 2 with one line naming
the key and write nothing."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rvd.cli import main

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted((ROOT / "models" / "scenarios").glob("rocket_*.toml"))
SOUNDING = ROOT / "models" / "vehicles" / "rocket_sounding.toml"
STAGE = ROOT / "models" / "vehicles" / "rocket_stage.toml"
PROGRAMME = ROOT / "models" / "scenarios" / "rocket_stage_pitch_programme.toml"
PINNED_SERIES = ("t_s", "altitude_m", "speed_m_s", "mass_kg", "flight_path_angle_deg")


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def edited(source: Path, dest: Path, *edits) -> Path:
    text = source.read_text()
    for old, new in edits:
        assert old in text, f"{old!r} is not in {source.name}: the test's edit is stale"
        text = text.replace(old, new, 1)
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(text)
    return dest


def test_three_rocket_scenarios_are_shipped():
    assert {p.stem for p in SCENARIOS} >= {"rocket_sounding_ascent", "rocket_stage_gravity_turn",
                                           "rocket_stage_pitch_programme"}


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_rocket_scenarios_fly_and_write_the_pinned_json(path, tmp_path, capsys):
    out = tmp_path / "run.json"
    png = tmp_path / "run.png"
    code, stdout, err = run(["simulate", path, "--json", out, "--plot", png], capsys)
    assert code == 0, err
    doc = json.loads(out.read_text())
    n = len(doc["t_s"])
    assert n > 10
    for key in PINNED_SERIES:
        assert isinstance(doc[key], list) and len(doc[key]) == n, key
    assert isinstance(doc["orthogonality_error_max"], float)
    assert 0.0 <= doc["orthogonality_error_max"] < 1e-9  # RK4 at 0.01-0.02 s keeps A_V orthogonal
    assert doc["status"] in {"burnout", "apogee", "impact", "time limit"}
    assert png.read_bytes().startswith(b"\x89PNG")
    t, alt, mass = (np.array(doc[k], float) for k in ("t_s", "altitude_m", "mass_kg"))
    assert np.all(np.diff(t) > 0) and np.all(np.diff(mass) <= 1e-9)
    # independent of the integration: the mass follows the vehicle file's constant mass flow
    vehicle = SOUNDING if "sounding" in path.stem else STAGE
    mdot = 32.0 if vehicle == SOUNDING else 60.0
    tb = 25.0 if vehicle == SOUNDING else 155.0
    total = 1200.0 if vehicle == SOUNDING else 12000.0
    np.testing.assert_allclose(mass, total - mdot * np.minimum(t, tb), atol=1e-6)
    if doc["status"] == "apogee":
        assert abs(doc["altitude_rate_m_s"][-1]) < 1e-6 and alt[-1] == alt.max()
        assert abs(doc["flight_path_angle_deg"][-1]) < 1e-6
    assert "orthogonality error" in stdout


def test_vertical_vacuum_flight_gains_tsiolkovsky_minus_the_gravity_loss(tmp_path, capsys):
    scen = tmp_path / "rocket_vertical.toml"
    scen.write_text(
        f'[rocket]\nvehicle = "{SOUNDING}"\n[launch]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\n'
        'azimuth_deg = 0.0\nelevation_deg = 90.0\n[environment]\nearth = "flat"\n'
        'atmosphere = false\n[guidance]\nmode = "none"\n[run]\nstop = "burnout"\n'
        'step_s = 0.01\n')
    out = tmp_path / "v.json"
    code, _, err = run(["simulate", scen, "--json", out, "--quiet"], capsys)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["status"] == "burnout" and doc["t_s"][-1] == 25.0
    c = 2300.0 + 40000.0 * 0.08 / 32.0  # V_e + p_e A_e / mdot in vacuum
    dv = c * math.log(1200.0 / 400.0) - 9.80665 * 25.0
    assert abs(doc["speed_m_s"][-1] - dv) < 1e-6  # RK4 at 0.01 s, smooth burn: ~1e-9 m/s
    assert abs(doc["flight_path_angle_deg"][-1] - 90.0) < 1e-9
    assert doc["attitude_singular_samples"] == len(doc["t_s"])  # vertical all along: reported
    assert all(v is None for v in doc["yaw_deg"])


def test_json_to_stdout_is_valid_json(capsys):
    code, out, err = run(["simulate", PROGRAMME, "--json", "-"], capsys)
    assert code == 0
    assert json.loads(out)["status"] == "burnout"
    assert "rocket rocket_stage" in err


BAD_VEHICLE = [
    ("mass_flow_kg_s = 32.0", "mass_flow_kg_s = -32.0", "propulsion.mass_flow_kg_s: negative"),
    ("propellant_kg = 800.0", "propellant_kg = 1300.0", "mass.propellant_kg: 1300 kg is not "
                                                        "below mass.total_kg"),
    ("full_kg_m2 = [24.0, 6400.0, 6400.0]", "full_kg_m2 = [24.0, -6400.0, 6400.0]",
     "inertia.full_kg_m2: the inertia must be positive definite"),
    ("full_kg_m2 = [24.0, 6400.0, 6400.0]", "full_kg_m2 = [24.0, 100.0, 6400.0]",
     "triangle inequality"),
    ("burn_time_s = 25.0", "burn_time_s = 30.0", "more than mass.propellant_kg"),
    ("burn_time_s = 25.0", "burn_time_s = 25.0\nthrust_curve = [[0, 1], [2, 1]]",
     "not both"),
    ("exhaust_velocity_m_s = 2300.0", "exhaust_velocty_m_s = 2300.0", "did you mean it for"),
    ("max_gimbal_deg = 0.0", "max_gimbal_deg = 0.0\nthrottle = 1", "unknown key"),
]


@pytest.mark.parametrize("old,new,message", BAD_VEHICLE, ids=[c[2][:24] for c in BAD_VEHICLE])
def test_bad_vehicle_files_exit_2_with_one_line_naming_the_key(old, new, message, tmp_path,
                                                                capsys):
    edited(SOUNDING, tmp_path / "v" / "bad.toml", (old, new))
    scen = edited(ROOT / "models" / "scenarios" / "rocket_sounding_ascent.toml",
                  tmp_path / "s" / "rocket_bad.toml",
                  ('vehicle = "rocket_sounding"', 'vehicle = "../v/bad.toml"'))
    out = tmp_path / "out.json"
    code, _, err = run(["simulate", scen, "--json", out], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert message in lines[0] and "rocket.vehicle" in lines[0]
    assert not out.exists()


def test_a_thrust_curve_with_a_negative_mass_flow_is_refused(tmp_path, capsys):
    vehicle = edited(SOUNDING, tmp_path / "bad.toml",
                     ("mass_flow_kg_s = 32.0\nburn_time_s = 25.0",
                      "thrust_curve = [[0.0, 30.0], [10.0, -1.0], [20.0, 0.0]]"))
    scen = edited(ROOT / "models" / "scenarios" / "rocket_sounding_ascent.toml",
                  tmp_path / "rocket_s.toml", ('vehicle = "rocket_sounding"',
                                               f'vehicle = "{vehicle}"'))
    code, _, err = run(["simulate", scen], capsys)
    assert code == 2 and "negative mass flow -1 kg/s at t = 10 s" in err


BAD_SCENARIO = [
    ("time_s = [0.0, 10.0, 30.0, 60.0, 100.0, 155.0]",
     "time_s = [0.0, 10.0, 30.0, 60.0, 100.0, 150.0]", "guidance.time_s: the pitch programme "
                                                       "covers [0, 150] s, outside its table"),
    ("pitch_deg = [90.0, 90.0, 80.0, 62.0, 45.0, 30.0]",
     "pitch_deg = [90.0, 90.0, 80.0, 62.0, 45.0]", "guidance.pitch_deg"),
    ("pitch_deg = [90.0, 90.0, 80.0, 62.0, 45.0, 30.0]",
     "pitch_deg = [90.0, 95.0, 80.0, 62.0, 45.0, 30.0]", "in [-90, 90] deg"),
    ('stop = "burnout"', 'stop = "orbit"', "run.stop: must be one of"),
    ("latitude_deg = 5.2", "latitude_deg = 95.2", "launch.latitude_deg: must be in"),
]


@pytest.mark.parametrize("old,new,message", BAD_SCENARIO, ids=[c[2][:24] for c in BAD_SCENARIO])
def test_bad_scenarios_exit_2_naming_the_key(old, new, message, tmp_path, capsys):
    scen = edited(PROGRAMME, tmp_path / "rocket_bad.toml", (old, new))
    out = tmp_path / "out.json"
    code, _, err = run(["simulate", scen, "--json", out], capsys)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_rvd_solve_runs_the_rocket_ascent_problem(tmp_path, capsys):
    out = tmp_path / "a.json"
    code, stdout, err = run(["solve", ROOT / "ocp" / "rocket_linear_tangent.toml", "--json",
                             out], capsys)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["status"] == "optimal"
    assert len(doc["t_s"]) == len(doc["pitch_deg"]) == 31
    assert abs(doc["altitude_m"][-1] - 1e5) < 1e-3 and abs(doc["v_vertical_m_s"][-1]) < 1e-6
    # the mass left is m0 - mdot T: the constant mass flow (vehicle file) over the final time
    assert abs(doc["final_mass_kg"] - (12000.0 - 60.0 * doc["final_time_s"])) < 1e-6
    assert "linear tangent" in stdout
    code, _, err = run(["solve", ROOT / "ocp" / "rocket_linear_tangent.toml", "--solver",
                        "fatrop"], capsys)
    assert code == 2 and "--solver fatrop" in err


def test_a_too_coarse_step_is_an_integration_failure_exit_3_writing_nothing(tmp_path, capsys):
    # RK4 at 1 s on the sounding rocket's ~4 rad/s aerodynamic pitch oscillation is unstable;
    # the orthogonality monitor (4.1-17) catches it
    scen = edited(ROOT / "models" / "scenarios" / "rocket_sounding_ascent.toml",
                  tmp_path / "rocket_coarse.toml", ("step_s = 0.01", "step_s = 1.0"))
    out = tmp_path / "out.json"
    code, _, err = run(["simulate", scen, "--json", out], capsys)
    assert code == 3
    assert "orthogonality error" in err and "run.orthogonality_tolerance" in err
    assert not out.exists()
