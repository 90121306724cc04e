"""`rvd sweep`: every point against an independent `rvd solve` of the edited file, one build per
structure, the grid and its serpentine order, warm starts that must cut IPOPT's iterations,
infeasible and invalid points, every kind of bad input (exit 2, nothing written), the JSON."""

import copy
import itertools
import json
import math
import tomllib
from pathlib import Path

import pytest

from rvd.approach import solve_problem
from rvd.approach.sweep import (
    INTEGER_KEYS,
    MAX_POINTS,
    parse_vary,
    plot_sweep,
    run_sweep,
    serpentine,
)
from rvd.cli import main
from rvd.config import load_problem, parse_problem
from rvd.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
PNG = b"\x89PNG\r\n\x1a\n"


def run(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for these plain strings
    if isinstance(v, float) and math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def toml_dumps(data: dict, prefix: str = "") -> str:
    """Enough TOML for the problem files (scalars, arrays, tables, arrays of tables)."""
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v, many in tables:
        name = f"{prefix}{k}"
        for table in (v if many else [v]):
            lines.append(f"\n[[{name}]]" if many else f"\n[{name}]")
            lines.append(toml_dumps(table, f"{name}."))
    return "\n".join(lines)


def write_problem(path: Path, data: dict) -> Path:
    text = toml_dumps(data) + "\n"
    assert tomllib.loads(text) == data  # the writer round-trips
    path.write_text(text)
    return path


def edited_copy(tmp_path: Path, old: str, new: str, name: str = "edited.toml") -> Path:
    """The shipped V-bar file with one line's text replaced (the independent path: no dict
    surgery, the file as a user would edit it)."""
    text = VBAR.read_text()
    assert text.count(old) == 1, old
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


# --------------------------------------------------------------------------------------------
# Each point is `rvd solve` of the file with that value set; builds per structure
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("key", "start", "stop", "old", "new", "builds"),
    [
        ("horizon.duration_s", 1800.0, 3600.0, "duration_s = 2700.0", "duration_s = {!r}", 1),
        ("thrust.max_accel_m_s2", 0.003, 0.006, "max_accel_m_s2 = 0.005",
         "max_accel_m_s2 = {!r}", 1),
        # (from -1400 m the CW plan misses the exact dynamics by 2.1 m > the 2 m tolerance:
        # "unverified", honestly; the range stays where CW is good enough)
        ("initial.position_m[0]", -1300.0, -700.0, "position_m = [-1000.0, 0.0, 0.0]",
         "position_m = [{!r}, 0.0, 0.0]", 1),
        # structural: one build per value
        ("horizon.intervals", 20, 40, "intervals = 100", "intervals = {!r}", 3),
    ],
)
def test_each_point_equals_rvd_solve_of_the_edited_file(tmp_path, key, start, stop, old, new,
                                                        builds):
    sweep = run_sweep(VBAR, [(key, start, stop, 3)])
    assert sweep.builds == builds
    assert len(sweep.points) == 3
    for point in sweep.points:
        value = point.values[key]
        single = solve_problem(load_problem(edited_copy(tmp_path, old, new.format(value))))
        assert point.status == single.status == "optimal", point.message
        # 1e-6: HiGHS' LP tolerances; the reused build keeps the first point's scaling
        assert point.delta_v_m_s == pytest.approx(single.delta_v_m_s, rel=1e-6)
        # the same truth-model check (from 1400 m, CW's own error exceeds the file's 2 m)
        assert point.verified is single.verification["within_tolerance"]
    dvs = [p.delta_v_m_s for p in sweep.points]
    assert max(dvs) - min(dvs) > 1e-3 * max(dvs)  # the key did change the answer


def test_two_key_grid_has_every_combination_in_serpentine_order():
    vary = [("horizon.duration_s", 1800.0, 3600.0, 3), ("thrust.max_accel_m_s2", 0.003, 0.005, 2)]
    sweep = run_sweep(VBAR, vary, verify=False)
    assert sweep.builds == 1
    assert len(sweep.points) == 6
    combos = {tuple(p.values.values()) for p in sweep.points}
    assert combos == set(itertools.product([1800.0, 2700.0, 3600.0], [0.003, 0.005]))
    assert all(p.status == "optimal" for p in sweep.points)
    by_order = sorted(sweep.points, key=lambda p: p.order)
    for a, b in itertools.pairwise(by_order):  # consecutive solves are grid neighbours
        assert sum(abs(i - j) for i, j in zip(a.grid_index, b.grid_index, strict=True)) == 1
    assert by_order[0].warm_started_from is None
    assert all(p.warm_started_from is not None for p in by_order[1:])


def test_warm_start_neighbour_is_nearest_in_normalized_coordinates():
    """Thrust over 3 values (normalized step 0.5, 1e-3 m/s^2), duration over 5 (step 0.25,
    450 s). At (thrust 0.004, duration 3150 s) the solved points are all of thrust 0.003 and
    (0.004, 3600): normalized, (0.004, 3600) is nearest (0.25 vs 0.5); in raw units it would
    be (0.003, 3150) (1e-3 vs 450)."""
    vary = [("thrust.max_accel_m_s2", 0.003, 0.005, 3), ("horizon.duration_s", 1800.0, 3600.0, 5)]
    sweep = run_sweep(VBAR, vary, verify=False)
    point = next(p for p in sweep.points if p.grid_index == (1, 3))
    assert point.values == {"thrust.max_accel_m_s2": 0.004, "horizon.duration_s": 3150.0}
    assert point.order == 6  # row 0 forward (5 points), then row 1 backward: (1, 4), (1, 3)
    assert point.warm_started_from == 1 * 5 + 4


def test_serpentine_visits_every_index_one_step_at_a_time():
    for shape in [(1,), (4,), (3, 2), (2, 3, 4), (3, 1, 2)]:
        order = serpentine(shape)
        assert sorted(order) == list(itertools.product(*(range(n) for n in shape)))
        for a, b in itertools.pairwise(order):
            assert sum(abs(i - j) for i, j in zip(a, b, strict=True)) == 1


def test_parse_vary_and_count_one():
    assert parse_vary("initial.position_m[0]=-1200:-800:3") == ("initial.position_m[0]",
                                                                 -1200.0, -800.0, 3)
    assert parse_vary(" constraint[1].half_angle_deg = 5:10:2") == (
        "constraint[1].half_angle_deg", 5.0, 10.0, 2)
    sweep = run_sweep(VBAR, [parse_vary("horizon.duration_s=2000:3000:1")], verify=False)
    assert [p.values for p in sweep.points] == [{"horizon.duration_s": 2000.0}]


def test_integer_keys_are_what_parse_problem_reads_as_integers():
    """Each INTEGER_KEYS entry is refused by parse_problem as a float (so rounding is right)."""
    base = tomllib.loads(VBAR.read_text())
    for key in INTEGER_KEYS:
        table, name = key.split(".")
        data = copy.deepcopy(base)
        data.setdefault(table, {})[name] = 3.5
        if name == "gravity_degree":
            data["target"]["gravity"] = "egm96"
        with pytest.raises(InputError, match=f"{key} must be an integer"):
            parse_problem(data)
    sweep = run_sweep(VBAR, [("horizon.intervals", 20, 30, 3)], verify=False)
    assert [p.values["horizon.intervals"] for p in sweep.points] == [20, 25, 30]
    assert all(isinstance(p.values["horizon.intervals"], int) for p in sweep.points)


def test_a_key_missing_from_the_file_but_known_is_created():
    """horizon.degree is not in the V-bar file; parse_problem knows it (only a typo is an
    error, see test_bad_input)."""
    sweep = run_sweep(VBAR, [("horizon.degree", 2, 3, 2)], verify=False)
    assert sweep.keys[0].created
    assert [p.status for p in sweep.points] == ["optimal", "optimal"]


# --------------------------------------------------------------------------------------------
# Infeasible and invalid points; the CLI and its JSON
# --------------------------------------------------------------------------------------------


def test_infeasible_point_is_marked_and_the_others_solve(tmp_path, capsys):
    out_json, out_png = tmp_path / "s.json", tmp_path / "s.png"
    code, out, err = run(["sweep", VBAR, "--vary", "thrust.max_accel_m_s2=1e-5:0.005:3",
                          "--json", out_json, "--plot", out_png], capsys)
    assert code == 0, err
    assert err == ""  # stderr is not a TTY here: no progress bar
    data = json.loads(out_json.read_text())
    # the pinned keys and types
    assert {"file", "keys", "builds", "build_time_s", "points"} <= set(data)
    assert data["file"] == str(VBAR) and data["keys"] == ["thrust.max_accel_m_s2"]
    assert isinstance(data["builds"], int) and data["builds"] == 1
    assert isinstance(data["build_time_s"], float) and data["build_time_s"] > 0
    assert len(data["points"]) == 3
    for p in data["points"]:
        assert {"values", "status", "delta_v_m_s", "solve_time_s", "iterations",
                "message"} <= set(p)
        assert set(p["values"]) == {"thrust.max_accel_m_s2"}
        assert p["status"] in ("optimal", "infeasible", "failed", "invalid")
        assert p["delta_v_m_s"] is None or isinstance(p["delta_v_m_s"], float)
        assert isinstance(p["solve_time_s"], float) and isinstance(p["iterations"], int)
        assert isinstance(p["message"], str)
    # 1e-5 m/s^2 over 2700 s gives at most 0.027 m/s per axis: cannot close 990 m and stop
    statuses = [p["status"] for p in data["points"]]
    assert statuses == ["infeasible", "optimal", "optimal"]
    assert data["points"][0]["delta_v_m_s"] is None and "infeasible" in data["points"][0][
        "message"]
    assert all(isinstance(p["delta_v_m_s"], float) for p in data["points"][1:])
    assert "infeasible" in out and "3 points (2 optimal, 1 infeasible)" in out
    assert out_png.read_bytes()[:8] == PNG


def test_no_point_solved_exits_3(tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, out, err = run(["sweep", VBAR, "--vary", "thrust.max_accel_m_s2=1e-6:1e-5:2",
                          "--json", out_json, "--quiet"], capsys)
    assert code == 3
    assert out == "" and err.count("\n") == 1 and "no point of the sweep solved" in err
    data = json.loads(out_json.read_text())  # not bad input: the record is written
    assert [p["status"] for p in data["points"]] == ["infeasible", "infeasible"]


def test_invalid_point_is_marked_not_fatal(tmp_path, capsys):
    out_json = tmp_path / "s.json"
    code, out, err = run(["sweep", VBAR, "--vary", "horizon.duration_s=-300:2700:2",
                          "--json", out_json, "--quiet"], capsys)
    assert code == 0, err
    points = json.loads(out_json.read_text())["points"]
    assert points[0]["status"] == "invalid"
    assert "horizon.duration_s must be positive" in points[0]["message"]
    assert points[0]["delta_v_m_s"] is None and points[0]["iterations"] == 0
    assert points[1]["status"] == "optimal"


def test_quiet_prints_nothing_and_long_tables_are_condensed(capsys):
    code, out, err = run(["sweep", VBAR, "--vary", "horizon.duration_s=1800:3600:41",
                          "--quiet", "--no-verify"], capsys)
    assert code == 0 and out == "" and err == ""
    code, out, err = run(["sweep", VBAR, "--vary", "horizon.duration_s=1800:3600:41",
                          "--no-verify"], capsys)
    assert code == 0
    assert "... 21 more points ..." in out and "41 points (41 optimal)" in out
    rows = [line for line in out.splitlines() if "optimal" in line and "points" not in line]
    assert len(rows) == 20 and rows[0].split()[0] == "1800" and rows[-1].split()[0] == "3600"


def test_plot_two_and_three_keys(tmp_path, capsys):
    out_png = tmp_path / "two.png"
    code, _, err = run(["sweep", VBAR, "--vary", "horizon.duration_s=1200:3600:3",
                        "--vary", "thrust.max_accel_m_s2=0.0005:0.005:3", "--plot", out_png,
                        "--quiet", "--no-verify"], capsys)
    assert code == 0, err
    assert out_png.read_bytes()[:8] == PNG
    three = run_sweep(VBAR, [("horizon.duration_s", 1800.0, 3600.0, 2),
                             ("thrust.max_accel_m_s2", 0.003, 0.005, 2),
                             ("initial.position_m[0]", -1000.0, -800.0, 2)], verify=False)
    plot_sweep(three, tmp_path / "three.png")
    assert (tmp_path / "three.png").read_bytes()[:8] == PNG
    assert sorted(p.name for p in tmp_path.iterdir()) == ["three.png", "two.png"]  # no temp


# --------------------------------------------------------------------------------------------
# Bad input: exit 2, one line naming the key, nothing written, nothing solved
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vary", "match"),
    [
        (["initial.positon_m=0:1:2"], "initial.positon_m"),            # misspelt: unknown
        (["targte.altitude_m=4e5:5e5:2"], "targte"),                   # table that does not exist
        (["horizon.method=0:1:2"], "only numeric keys"),               # string, not in the file
        (["name=0:1:2"], "only numeric keys"),                         # string, in the file
        (["initial.position_m=0:1:2"], "initial.position_m"),          # a whole array
        (["initial.position_m[3]=0:1:2"], "initial.position_m"),       # index out of range
        (["constraint[1].half_angle_deg=5:10:2"], "constraint"),       # no such table
        (["horizon.duration_s=1800:3600:0"], "COUNT must be >= 1"),
        (["horizon.duration_s=1800:3600"], "START:STOP:COUNT"),
        (["horizon.duration_s=1800:3600:5:1"], "START:STOP:COUNT"),
        (["horizon.duration_s=a:3600:5"], "START must be a number"),
        (["horizon.duration_s=1800:3600:2.5"], "COUNT must be an integer"),
        (["horizon.duration_s"], "KEY=START:STOP:COUNT"),
        (["horizon..duration_s=1:2:2"], "malformed"),
        (["horizon.intervals=10:20:4"], "horizon.intervals is an integer key"),
        (["horizon.duration_s=1800:3600:2", "horizon.duration_s=1:2:2"], "given twice"),
        (["horizon.duration_s=1800:3600:101", "thrust.max_accel_m_s2=0.001:0.005:100"],
         f"more than {MAX_POINTS} points"),
        ([], "--vary"),
    ],
)
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys, monkeypatch, vary,
                                                   match):
    import rvd.approach.solve

    def no_solve(*args, **kwargs):
        raise AssertionError("bad input must be refused before any build")

    monkeypatch.setattr(rvd.approach.solve, "ApproachSolver", no_solve)
    out_json, out_png = tmp_path / "s.json", tmp_path / "s.png"
    args = ["sweep", VBAR, *itertools.chain.from_iterable(("--vary", v) for v in vary),
            "--json", out_json, "--plot", out_png]
    code, out, err = run(args, capsys)
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and err.startswith("rvd sweep: error:")
    assert match in err
    key = vary[0].partition("=")[0] if vary else ""
    if key and "=" in vary[0] and "malformed" not in match:
        assert key in err  # the line names the key
    assert list(tmp_path.iterdir()) == []


def test_missing_file_and_output_folder_are_bad_input(tmp_path, capsys):
    code, _, err = run(["sweep", tmp_path / "nope.toml", "--vary", "horizon.duration_s=1:2:2"],
                       capsys)
    assert code == 2 and "does not exist" in err
    code, _, err = run(["sweep", VBAR, "--vary", "horizon.duration_s=1:2:2", "--json",
                        tmp_path / "no" / "s.json"], capsys)
    assert code == 2 and "--json" in err


# --------------------------------------------------------------------------------------------
# Warm starts pay (IPOPT)
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ipopt_vbar(tmp_path_factory) -> Path:
    """The V-bar problem with Radau collocation and IPOPT, 40 intervals."""
    data = tomllib.loads(VBAR.read_text())
    data["horizon"].update(intervals=40, method="radau")
    data["solver"] = {"name": "ipopt"}
    return write_problem(tmp_path_factory.mktemp("ipopt") / "vbar_ipopt.toml", data)


def test_warm_starts_cut_ipopt_iterations(ipopt_vbar):
    """Measured (IPOPT 3.14, MUMPS): a cold solve of one point takes 11 iterations; the
    10-point duration sweep 2700:3600 takes 59 warm-started (11 for the first, cold, point,
    then 8, 10, 5, 5, 4, 4, 4, 4, 4) against 117 with warm=False. Warm-start ratio ~0.5;
    bound 0.7 leaves room for another IPOPT/MUMPS build's iteration counts."""
    vary = [("horizon.duration_s", 2700.0, 3600.0, 10)]
    warm = run_sweep(ipopt_vbar, vary, verify=False)
    cold = run_sweep(ipopt_vbar, vary, verify=False, warm=False)
    assert warm.builds == cold.builds == 1
    assert all(p.status == "optimal" for p in warm.points + cold.points)
    one_cold = solve_problem(load_problem(ipopt_vbar), verify_solution=False)
    assert one_cold.solver == "ipopt" and one_cold.iterations == cold.points[0].iterations
    assert warm.iterations < 0.7 * 10 * one_cold.iterations
    assert warm.iterations < 0.7 * cold.iterations  # fails if the warm start were ignored
    assert [p.warm_started_from for p in warm.points] == [None, *range(9)]
    assert all(p.warm_started_from is None for p in cold.points)
    for w, c in zip(warm.points, cold.points, strict=True):
        # both at IPOPT's tol 1e-8 on an O(1) scaled objective
        assert w.delta_v_m_s == pytest.approx(c.delta_v_m_s, rel=1e-6)


def test_progress_bar_on_a_tty_only(capsys, monkeypatch):
    import io
    import sys

    class FakeTTY(io.StringIO):
        def isatty(self):
            return True

    tty = FakeTTY()
    monkeypatch.setattr(sys, "stderr", tty)
    code = main(["sweep", str(VBAR), "--vary", "horizon.duration_s=1800:3600:3", "--no-verify"])
    assert code == 0
    text = tty.getvalue()
    assert text.count("\r") == 3 and text.endswith("\n")  # one line, rewritten
    assert "\rsweep 1/3 [=======.............] horizon.duration_s=1800 optimal" in text
    assert "\rsweep 3/3 [====================] horizon.duration_s=3600 optimal" in text
    assert "optimal" in capsys.readouterr().out  # the table on stdout
    tty.seek(0), tty.truncate()
    assert main(["sweep", str(VBAR), "--vary", "horizon.duration_s=1800:3600:3", "--quiet",
                 "--no-verify"]) == 0
    assert tty.getvalue() == ""
