"""`rvd solve`: exit codes, messages, pinned JSON keys, no output on failure."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rvd.cli import main

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"

PINNED_KEYS = {"status", "message", "delta_v_m_s", "objective", "t_s", "position_m",
               "velocity_m_s", "accel_m_s2", "control_interpolation", "iterations",
               "solve_time_s", "build_time_s", "max_constraint_violation", "verification"}


def edited_copy(tmp_path, old, new, src=VBAR):
    text = src.read_text()
    assert old in text, old
    path = tmp_path / "problem.toml"
    path.write_text(text.replace(old, new))
    return path


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_vbar_json_has_the_pinned_keys_and_shapes(tmp_path, capsys):
    out_json, out_png = tmp_path / "v.json", tmp_path / "v.png"
    code, out, err = run(["solve", VBAR, "--json", out_json, "--plot", out_png], capsys)
    assert code == 0, err
    assert "delta-v" in out and "verified miss" in out
    data = json.loads(out_json.read_text())
    assert PINNED_KEYS <= set(data)
    n = 100
    assert data["status"] == "optimal" and data["control_interpolation"] == "zoh"
    assert len(data["t_s"]) == n + 1 and len(data["position_m"]) == n + 1
    assert len(data["accel_m_s2"]) == n and all(len(r) == 3 for r in data["accel_m_s2"])
    v = data["verification"]
    assert {"model", "terminal_position_miss_m", "terminal_velocity_miss_m_s"} <= set(v)
    assert out_png.stat().st_size > 10_000
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_quiet_prints_nothing(capsys):
    code, out, err = run(["solve", VBAR, "--quiet"], capsys)
    assert code == 0 and out == "" and err == ""


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("duration_s = 2700.0", "duration_s = -2700.0", "horizon.duration_s must be positive"),
        ("duration_s = 2700.0", "duraton_s = 2700.0", "horizon.duraton_s"),
        ("position_m = [-1000.0, 0.0, 0.0]", "position_m = [-1000.0, 0.0]",
         "initial.position_m must have 3 elements"),
        ('kind = "fuel-l1"', 'kind = "fuel"', "objective.kind = 'fuel' is not one of"),
        ("max_accel_m_s2 = 0.005", 'max_accel_m_s2 = "0.005"',
         "thrust.max_accel_m_s2 must be a number"),
        ('name = "vbar_approach"', "", "missing key 'name'"),
        ("[verification]", "[solver]\nname2 = 1\n[verification]", "solver.name2"),
        ("[verification]",
         '[[constraint]]\nkind = "keep-out-sphere"\ncenter_m = [-1000.0, 0.0, 0.0]\n'
         "radius_m = 50.0\n[verification]", "the initial state violates keep-out-sphere"),
        ("[verification]", '[[constraint]]\nkind = "approach-cone"\napex_m = [0.0, 0.0, 0.0]\n'
                     'axis = [1.0, 0.0, 0.0]\nhalf_angle_deg = 10.0\n[verification]',
         "violates approach-cone"),
    ],
)
def test_bad_input_exit_2_one_line_no_output(tmp_path, capsys, old, new, match):
    path = edited_copy(tmp_path, old, new)
    out_json = tmp_path / "out.json"
    code, out, err = run(["solve", path, "--json", out_json], capsys)
    assert code == 2
    assert match in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out_json.exists()


def test_missing_and_malformed_files_exit_2(tmp_path, capsys):
    code, _, err = run(["solve", tmp_path / "missing.toml"], capsys)
    assert code == 2 and "does not exist" in err
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [\n")
    code, _, err = run(["solve", bad], capsys)
    assert code == 2 and "malformed TOML" in err


def test_unreachable_final_state_exit_3_with_diagnosis(tmp_path, capsys):
    # 1e-6 m/s^2 over 2700 s moves the chaser by at most ~3.6 m: 990 m is out of reach.
    path = edited_copy(tmp_path, "max_accel_m_s2 = 0.005", "max_accel_m_s2 = 1e-6")
    out_json = tmp_path / "out.json"
    code, out, err = run(["solve", path, "--json", out_json], capsys)
    assert code == 3
    assert "infeasible" in err and "t = " in err
    assert "final-state" in err or "dynamics" in err  # which constraint group
    assert "max_accel_m_s2" in err  # and the likely cause
    assert "Traceback" not in err
    assert not out_json.exists()


def test_console_script_runs_without_traceback(tmp_path):
    exe = shutil.which("rvd", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("rvd console script not installed next to this interpreter")
    proc = subprocess.run([exe, "solve", str(tmp_path / "nope.toml")], capture_output=True,
                          text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    proc = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("rvd ")


def test_px_command_matches_library(capsys):
    import numpy as np

    from rvd import gravity

    code, out, err = run(["px", "--field", "egm96", "--degree", "4", "--r-eci", "6730000", "0",
                          "0", "--v-eci", "0", "6790", "3690", "--greenwich-angle", "0.3"],
                         capsys)
    assert code == 0, err
    data = json.loads(out)
    expected = gravity.px_lvlh(gravity.load_field("egm96", 4, 4), [6.73e6, 0, 0],
                               [0, 6790, 3690], 0.3)
    assert np.allclose(data["px_lvlh_1_s2"], expected, rtol=1e-14, atol=0)
    code, out, err = run(["px", "--field", "egm96", "--degree", "13", "--r-eci", "6730000",
                          "0", "0", "--v-eci", "0", "6790", "3690"], capsys)
    assert code == 2 and "degree 13 is above" in err
