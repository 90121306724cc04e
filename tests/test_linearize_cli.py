"""``rvd linearize`` (issue 10): the pinned interface (models/aircraft/navion.toml, the JSON keys
trim, state_names, control_names, A, B, eigenvalues), in-process and in a subprocess, and the
bad-input exits: a missing derivative, a speed below the stall speed, an unreachable trim
(exit 2), a trim that does not converge (exit 3); no output file on failure."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rvd.cli import main
from rvd.sins.aircraft import load_aircraft
from rvd.sins.linearize import linearize, trim

ROOT = Path(__file__).resolve().parent.parent
NAVION = ROOT / "models" / "aircraft" / "navion.toml"


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_navion_json_has_the_pinned_keys_and_the_library_numbers(tmp_path, capsys):
    out = tmp_path / "lin.json"
    code, stdout, err = run(["linearize", NAVION, "--speed-m-s", 53.6448, "--altitude-m", 0,
                             "--json", out], capsys)
    assert code == 0, err
    assert "short_period" in stdout and "A (9 x 9)" in stdout
    doc = json.loads(out.read_text())
    assert {"trim", "state_names", "control_names", "A", "B", "eigenvalues"} <= set(doc)
    assert doc["state_names"] == ["dV", "dbeta", "dalpha", "dp", "dq", "dr", "phi_x", "phi_y",
                                  "phi_z"]
    assert doc["control_names"] == ["aileron", "elevator", "rudder", "throttle"]
    A, B = np.array(doc["A"]), np.array(doc["B"])
    assert A.shape == (9, 9) and B.shape == (9, 4)
    assert all(len(e) == 2 for e in doc["eigenvalues"]) and len(doc["eigenvalues"]) == 9
    # the same numbers as the library at that trim
    tr = trim(load_aircraft(NAVION), 53.6448, 0.0)
    lin = linearize(tr)
    assert np.array_equal(A, lin.A) and np.array_equal(B, lin.B)
    assert doc["trim"]["angle_of_attack_deg"] == pytest.approx(-0.0544, abs=1e-4)
    assert doc["trim"]["throttle"] == pytest.approx(0.37427, abs=1e-5)
    lam = [complex(*e) for e in doc["eigenvalues"]]
    assert any(abs(z - complex(-8.433, 0)) < 1e-2 for z in lam)  # the roll subsidence


def test_json_to_stdout_and_summary_to_stderr_in_a_turn(capsys):
    code, stdout, err = run(["linearize", "navion", "--speed-m-s", 50, "--altitude-m", 1500,
                             "--turn-rate-deg-s", 6, "--json", "-"], capsys)
    assert code == 0, err
    doc = json.loads(stdout)
    assert doc["trim"]["turn_rate_deg_s"] == pytest.approx(6.0)
    assert doc["trim"]["roll_deg"] > 20
    assert "navion: trim at V = 50 m/s" in err


def test_subprocess_run(tmp_path):
    out = tmp_path / "climb.json"
    proc = subprocess.run([sys.executable, "-m", "rvd", "linearize", str(NAVION),
                           "--speed-m-s", "40", "--flight-path-angle-deg", "3", "--json",
                           str(out), "--quiet"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    doc = json.loads(out.read_text())
    assert doc["trim"]["flight_path_angle_deg"] == pytest.approx(3.0)
    assert math.isclose(doc["trim"]["pitch_deg"] - doc["trim"]["angle_of_attack_deg"], 3.0,
                        abs_tol=1e-9)


def write_variant(tmp_path, edit) -> Path:
    text = NAVION.read_text()
    path = tmp_path / "variant.toml"
    path.write_text(edit(text))
    return path


@pytest.mark.parametrize("case, args, code, words", [
    ("missing", ["--speed-m-s", 50], 2, "missing aerodynamic derivative aero.CM_q"),
    ("stall", ["--speed-m-s", 24], 2, "below the stall speed"),
    ("unreachable", ["--speed-m-s", 150], 2, "unreachable: it needs throttle"),
    ("no_converge", ["--speed-m-s", 50, "--trim-iterations", 1], 3, "did not converge"),
    ("altitude", ["--speed-m-s", 50, "--altitude-m", 20000], 2, "--altitude-m"),
])
def test_bad_input_exits(tmp_path, capsys, case, args, code, words):
    aircraft = NAVION
    if case == "missing":
        aircraft = write_variant(tmp_path, lambda t: t.replace("CM_q = -9.96\n", ""))
    out = tmp_path / "never.json"
    got, stdout, err = run(["linearize", aircraft, *args, "--json", out], capsys)
    assert got == code
    assert words in err
    assert len(err.strip().splitlines()) <= 3 and "Traceback" not in err
    assert not out.exists()


def test_speed_is_required(capsys):
    with pytest.raises(SystemExit) as exc:  # argparse's usage error: how `rvd` exits
        main(["linearize", str(NAVION)])
    assert exc.value.code == 2
    assert "--speed-m-s" in capsys.readouterr().err


def test_json_never_replaces_the_aircraft_file_given_by_name(tmp_path, monkeypatch, capsys):
    # a bare name is looked up in models_dir()/aircraft: a copy here, so a regression cannot
    # overwrite the shipped file
    (tmp_path / "aircraft").mkdir()
    copy = tmp_path / "aircraft" / "navion.toml"
    copy.write_bytes(NAVION.read_bytes())
    monkeypatch.setenv("RVD_MODELS_DIR", str(tmp_path))
    code, _, err = run(["linearize", "navion", "--speed-m-s", 40, "--json", copy], capsys)
    assert code == 2 and "refusing to overwrite an input" in err
    assert copy.read_bytes() == NAVION.read_bytes()
