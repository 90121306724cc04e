"""Issue 7, library side: problem files that are not text, physical ranges, size limits,
honest results (unverified, burn time, true-distance margins), warm-start validation and
checked infeasibility claims. Each test fails on the code before the fix."""

import copy
import dataclasses
import math
import re
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rvd.approach import solve as solve_mod
from rvd.approach import solve_problem
from rvd.approach.constraints import KeepOutEllipsoid, keep_out_ellipsoid_margin
from rvd.approach.limits import LIMITS, check_size, estimate_size
from rvd.approach.ocp import build_model, build_ocp
from rvd.approach.solve import (
    ApproachSolver,
    distance_to_cone,
    solver_for,
    validate_warm_start,
)
from rvd.approach.summary import summary_table, warning_lines
from rvd.config import load_problem, parse_problem
from rvd.errors import InputError

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
FLYAROUND = ROOT / "ocp" / "flyaround_keepout.toml"
OUT_OF_PLANE = ROOT / "ocp" / "out_of_plane_correction.toml"
SHIPPED = sorted(p for p in (ROOT / "ocp").glob("*.toml") if not p.name.startswith("rocket_"))


def vbar_data() -> dict:
    return tomllib.loads(VBAR.read_text())


def horizon(problem, **changes):
    return dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, **changes))


# --------------------------------------------------------------------------------------------
# 1. Problem files that are not text; every file error names the file
# --------------------------------------------------------------------------------------------


def test_non_utf8_file_is_one_input_error_naming_the_file(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(VBAR.read_text().replace("V-bar", "V-bar \u00e9").encode("latin-1"))
    with pytest.raises(InputError, match=r"latin1\.toml: not UTF-8 text \(byte 0xe9 at offset"):
        load_problem(path)
    utf16 = tmp_path / "utf16.toml"
    utf16.write_bytes(VBAR.read_text().encode("utf-16"))  # what some editors save
    with pytest.raises(InputError, match=r"utf16\.toml: UTF-16 text .* save it as UTF-8"):
        load_problem(utf16)


def test_binary_file_is_refused_naming_the_file(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b'name = "x"\n' + bytes(range(256)))
    with pytest.raises(InputError, match=r"binary\.toml: not a text file \(NUL byte at offset"):
        load_problem(path)


def test_utf8_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + VBAR.read_bytes())
    assert load_problem(path) == dataclasses.replace(load_problem(VBAR), source=str(path))


def test_file_errors_name_the_file(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * 2_000_000 + b"\n")
    with pytest.raises(InputError, match=r"big\.toml: .* too large"):
        load_problem(big)
    with pytest.raises(InputError, match="is not a file"):
        load_problem(tmp_path)
    with pytest.raises(InputError, match="does not exist"):  # a NUL in the path: no traceback
        load_problem("a\0b.toml")
    # errors of the build (after the file was read) name the file too
    path = tmp_path / "waypoint.toml"
    path.write_text(VBAR.read_text() + "\n[[waypoint]]\ntime_s = 1000.0\n"
                    "position_m = [-500.0, 0.0, 0.0]\n")  # 1000 s is not on the 27 s grid
    with pytest.raises(InputError, match=r"waypoint\.toml: waypoint\[0\]\.time_s .* not on"):
        solve_problem(load_problem(path), verify_solution=False)


def test_control_characters_in_name_and_description():
    data = vbar_data()
    data["name"] = "vbar\x1b[2J"  # a terminal escape: clears the screen when echoed
    with pytest.raises(InputError, match="name must be printable"):
        parse_problem(data)
    data = vbar_data()
    data["name"] = "vbar\u202e"  # right-to-left override (a format character)
    with pytest.raises(InputError, match="name must be printable"):
        parse_problem(data)
    data = vbar_data()
    data["description"] = "two\nlines\twith tabs"
    assert parse_problem(data).description == "two lines with tabs"
    data["description"] = "bell\x07"
    with pytest.raises(InputError, match="description holds the control character U\\+0007"):
        parse_problem(data)


# --------------------------------------------------------------------------------------------
# 2. Physical ranges
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("key", "value", "match"), [
    ("inclination_deg", 500.0, r"target\.inclination_deg = 500 is outside \[0, 180\]"),
    ("inclination_deg", -90.0, r"target\.inclination_deg = -90 is outside \[0, 180\]"),
    ("raan_deg", 361.0, r"target\.raan_deg = 361 is outside \[-360, 360\]"),
    ("arg_perigee_deg", -400.0, r"target\.arg_perigee_deg"),
    ("true_anomaly_deg", 1e6, r"target\.true_anomaly_deg"),
])
def test_angles_outside_their_range_are_refused(key, value, match):
    data = vbar_data()
    data["target"][key] = value
    with pytest.raises(InputError, match=match):
        parse_problem(data)


def test_angles_at_the_ends_of_their_ranges_are_accepted():
    data = vbar_data()
    data["target"].update(inclination_deg=180.0, raan_deg=-360.0, true_anomaly_deg=360.0)
    t = parse_problem(data).target
    assert t.inclination_rad == pytest.approx(math.pi) and t.raan_rad == pytest.approx(-2 * math.pi)


def test_gravity_degree_above_the_field_is_refused_naming_the_key():
    data = vbar_data()
    data["dynamics"]["model"] = "nonlinear"
    data["target"].update(gravity="egm96", gravity_degree=30)
    with pytest.raises(InputError, match=r"target\.gravity_degree = 30 is above what the egm96"):
        parse_problem(data)
    data["target"].update(gravity="j2", gravity_degree=4)
    with pytest.raises(InputError, match=r"target\.gravity_degree applies to gravity = 'egm96'"):
        parse_problem(data)


@pytest.mark.parametrize(("option", "value"), [
    ("print_level", 20), ("print_level", -1), ("tol", 0.0), ("tol", 1.0), ("tol", 1e-300),
    ("max_iter", 0), ("max_iter", 10**12), ("max_iter", 2.5),
])
def test_out_of_range_solver_option_is_refused(option, value):
    data = vbar_data()
    data["solver"] = {"name": "ipopt", option: value}
    with pytest.raises(InputError, match=rf"solver\.{option}"):
        parse_problem(data)


def test_out_of_range_solver_option_never_reaches_ipopt(capfd):
    # a Problem built in code (or changed by dataclasses.replace) is checked again when its
    # solver is made: before the fix IPOPT printed its option help on stdout and raised
    p = dataclasses.replace(load_problem(VBAR), solver="ipopt",
                            solver_options={"print_level": 99})
    with pytest.raises(InputError, match=r"print_level = 99 is outside \[0, 12\]"):
        solver_for(p)
    with pytest.raises(InputError, match="print_level"):
        solve_problem(p, verify_solution=False)
    assert capfd.readouterr().out == ""


# --------------------------------------------------------------------------------------------
# 3. Size limits up front
# --------------------------------------------------------------------------------------------


def test_ten_million_intervals_are_refused_quickly_naming_limit_and_estimate():
    p = horizon(load_problem(VBAR), intervals=10_000_000)
    t0 = time.perf_counter()
    with pytest.raises(InputError) as info:
        solve_problem(p)
    elapsed = time.perf_counter() - t0
    assert elapsed < 1.0  # nothing was built (before the fix: minutes, then out of memory)
    text = str(info.value)
    assert "horizon.intervals 10000000 is above the limit 20000" in text
    assert "decision variables" in text and "memory" in text and "--force" in text
    assert f"{120_000_006:.3g}" in text  # exact ZOH: 10^7 x (6 + 6) + 6 variables


def test_force_passes_the_size_check_without_building():
    p = horizon(load_problem(VBAR), intervals=10_000_000)
    with pytest.raises(InputError, match="too large"):
        check_size(p)
    estimate = check_size(p, force=True)  # solve_problem(..., force=True) passes this on
    assert estimate.intervals == 10_000_000 and estimate.memory_bytes > LIMITS["memory_bytes"]


def test_substeps_and_constraint_counts_are_bounded():
    fly = load_problem(FLYAROUND)
    with pytest.raises(InputError, match="horizon.substeps 100000 is above the limit 1000"):
        check_size(horizon(fly, substeps=100_000))
    # 100 intervals x 200 substeps with a path row at every substep: ~7 GB measured
    with pytest.raises(InputError, match="memory to build"):
        check_size(horizon(fly, substeps=200))
    many = dataclasses.replace(fly, constraints=fly.constraints * 2000)
    with pytest.raises(InputError, match=r"\[\[constraint\]\] tables 2000 is above the limit 200"):
        check_size(many)


def test_horizon_of_many_orbits_is_bounded():
    # 1e9 s: ~1.8e5 orbits, 1800 per interval; CVODES gave up with a traceback before
    p = horizon(load_problem(VBAR), duration_s=1e9)
    with pytest.raises(InputError, match="target orbits per interval 1.8e\\+03 is above the "
                                         "limit 20"):
        check_size(p)
    check_size(horizon(load_problem(VBAR), duration_s=10 * 5553.0))  # 10 orbits: fine


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
@pytest.mark.parametrize("control", ["zoh", "linear"])
def test_size_estimate_counts_what_the_builder_creates(path, control):
    # independent count: the builder's own n_w and n_g (stagewise layouts: exact)
    p = horizon(load_problem(path), intervals=7, control=control)
    if p.horizon.method in ("auto", "exact-zoh"):
        p = horizon(p, method="radau")
    p = dataclasses.replace(p, solver="ipopt")
    ocp = build_ocp(p)
    e = estimate_size(p)
    assert (e.decision_variables, e.constraint_rows) == (ocp.builder.n_w, ocp.builder.n_g)


# --------------------------------------------------------------------------------------------
# 4. Honest results
# --------------------------------------------------------------------------------------------


def test_verification_miss_beyond_tolerance_is_unverified():
    p = dataclasses.replace(load_problem(VBAR), position_tolerance_m=1e-9)
    r = solve_problem(p)
    miss = r.verification["terminal_position_miss_m"]
    assert miss > 1e-3  # CW against the exact nonlinear motion: ~0.1 m over this arc
    assert r.status == "unverified"
    assert "exceeds [verification] position_tolerance_m = 1e-09 m by" in r.message
    assert f"{miss - 1e-9:.3g} m" in r.message
    assert any("unverified" in line for line in warning_lines(r))
    assert "unverified" in summary_table(r)


def test_failed_re_integration_is_unverified_not_a_traceback(monkeypatch):
    def gives_up(*args, **kwargs):
        raise RuntimeError("CVODES: CV_TOO_MUCH_WORK at t = 12.5")

    monkeypatch.setattr(solve_mod, "fly_dense", gives_up)
    r = solve_problem(load_problem(VBAR))
    assert r.status == "unverified"
    assert "re-integration failed (CVODES: CV_TOO_MUCH_WORK at t = 12.5)" in r.message
    assert "not computed" in summary_table(r)


def test_burn_time_is_the_time_with_thrust_for_a_large_thrust_limit():
    # max_accel = 5 m/s^2, far above what the plan uses (~2e-3): the old threshold
    # 1e-3 x max_accel counted no burn at all ("burn time 0.0 s")
    p = horizon(dataclasses.replace(load_problem(VBAR), max_accel_m_s2=5.0), intervals=20)
    r = solve_problem(p)
    assert r.status == "optimal" and r.solver == "highs"  # an LP vertex: coasts exactly 0
    h = np.diff(r.t_s)
    thrusting = np.any(r.accel_m_s2 != 0.0, axis=1)
    assert thrusting.sum() == 4  # two z burns at the peak and two small x burns
    assert r.burn_time_s == pytest.approx(h[thrusting].sum(), rel=1e-12)
    # the z axis is bang-coast-bang at the peak: its delta-v is peak x its burn time
    z_burn = h[r.accel_m_s2[:, 2] != 0].sum()
    dv_z = np.sum(np.abs(r.accel_m_s2[:, 2]) * h)
    assert dv_z == pytest.approx(r.peak_accel_m_s2 * z_burn, rel=1e-9)
    assert r.equivalent_burn_time_s == pytest.approx(r.delta_v_m_s / r.peak_accel_m_s2)
    assert r.peak_accel_m_s2 == pytest.approx(np.max(np.abs(r.accel_m_s2)), rel=1e-12)


def test_burn_time_of_linear_controls_is_exact():
    # a(t) linear from 0 to 1 over one 10 s interval, threshold 0.25: burning for 7.5 s
    a = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    assert solve_mod.burn_time(a, np.array([10.0]), "per-axis", "linear", 0.25) == \
        pytest.approx(7.5)
    b = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])  # |a| <= 0.5 on the middle half
    assert solve_mod.burn_time(b, np.array([10.0]), "norm", "linear", 0.5) == pytest.approx(5.0)


def _ellipsoid_grid(th, ph, pole, semi, center):
    th, ph = np.meshgrid(th, ph, indexing="ij")
    unit = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    if pole == 0:
        unit = unit[..., [2, 1, 0]]
    return th, ph, unit * semi + center


def _brute_force_ellipsoid_distance(p, center, semi):
    """Signed (+ outside) min distance from p to the ellipsoid surface by sampling it, then
    refining around the best sample (a 200 x 400 grid, then 5 levels of +-2 cells at
    101 x 101, each 1/25 of the cell before: the last is ~1e-9 rad, a few um on these sizes);
    twice, with the parametrization's poles on the z and on the x axis (near a pole the
    refinement window is a thin wedge), the smaller wins."""
    best = math.inf
    for pole in (2, 0):
        th, ph = np.linspace(0, np.pi, 200), np.linspace(-np.pi, np.pi, 400)
        cell = np.pi / 200
        for _ in range(6):
            th_g, ph_g, pts = _ellipsoid_grid(th, ph, pole, semi, center)
            d = np.linalg.norm(pts - p, axis=-1)
            k = np.unravel_index(np.argmin(d), d.shape)
            th = np.linspace(th_g[k] - 2 * cell, th_g[k] + 2 * cell, 101)
            ph = np.linspace(ph_g[k] - 2 * cell, ph_g[k] + 2 * cell, 101)
            cell /= 25
        best = min(best, float(d[k]))
    inside = np.sum(((p - center) / semi) ** 2) < 1.0
    return -best if inside else best


def test_keep_out_ellipsoid_margin_is_the_true_distance():
    # one ellipsoid the fly-around must go around (binding: margin ~0) and one above the
    # target that it passes at a distance (where the NLP's scaled row form is not one)
    fly = horizon(load_problem(FLYAROUND), intervals=50)
    binding = KeepOutEllipsoid(index=0, center_m=(0.0, 0.0, 0.0), semi_axes_m=(250.0, 120.0,
                                                                              150.0))
    far = KeepOutEllipsoid(index=1, center_m=(0.0, 0.0, -250.0), semi_axes_m=(200.0, 80.0,
                                                                             40.0))
    r = solve_problem(dataclasses.replace(fly, constraints=(binding, far)))
    assert r.status == "optimal", r.message
    model = build_model(r.problem)
    traj = solve_mod.fly_dense(model.truth, model.truth_x0(), r.t_s, r.accel_m_s2, "zoh",
                               points_per_interval=solve_mod.DENSE_POINTS, rtol=1e-10,
                               atol=1e-9)
    for c in (binding, far):
        m = r.margins[c.label]
        center, semi = np.asarray(c.center_m), np.asarray(c.semi_axes_m)
        # nodes: the smallest brute-force distance over the nodes (the first one is fixed)
        truth = [_brute_force_ellipsoid_distance(x, center, semi) for x in r.position_m[1:]]
        k = int(np.argmin(truth)) + 1
        assert m["min_margin"] == pytest.approx(min(truth), abs=1e-5)  # 1e-5 m: sampling
        assert m["at_time_s"] == pytest.approx(r.t_s[k])
        # between the nodes: the brute-force distance of the flown point it names
        j = int(np.argmin(np.abs(traj.t_s - m["dense_at_time_s"])))
        assert m["dense_min_margin"] == pytest.approx(
            _brute_force_ellipsoid_distance(traj.r_ct_lvlh[j], center, semi), abs=1e-5)
        assert m["dense_min_margin"] <= m["min_margin"] + 1e-9
    assert abs(r.margins[binding.label]["min_margin"]) < 1e-3  # it is active
    # the far one discriminates: the row form a_min (sqrt(q) - 1) (the old report) is off
    m = r.margins[far.label]
    x = r.position_m[int(np.argmin(np.abs(r.t_s - m["at_time_s"])))]
    row = float(keep_out_ellipsoid_margin(x, np.asarray(far.center_m),
                                          np.asarray(far.semi_axes_m), 0.0))
    assert m["min_margin"] > 10.0 and abs(row - m["min_margin"]) > 10.0


def test_approach_cone_distance_matches_brute_force():
    rng = np.random.default_rng(7)
    apex, axis, alpha = np.array([1.0, -2.0, 0.5]), np.array([0.0, 0.0, 1.0]), 0.35

    def surface(s, psi):
        S, PSI = np.meshgrid(s, psi, indexing="ij")
        return S, PSI, apex + np.stack([S * np.sin(alpha) * np.cos(PSI),
                                        S * np.sin(alpha) * np.sin(PSI),
                                        S * np.cos(alpha)], axis=-1)

    points = apex + rng.uniform(-10, 10, size=(25, 3))
    got = distance_to_cone(points, apex, axis, alpha)
    for p, g in zip(points, got, strict=True):
        # brute force: a 401 x 361 grid of the surface (s <= 40 m), refined 4 times around
        # the best sample (+-2 cells at 81 x 81); the apex is the grid's s = 0 row
        s, psi = np.linspace(0.0, 40.0, 401), np.linspace(-np.pi, np.pi, 361)
        ds, dpsi = 0.1, np.pi / 180
        for _ in range(5):
            S, PSI, pts = surface(s, psi)
            dist = np.linalg.norm(pts - p, axis=-1)
            k = np.unravel_index(np.argmin(dist), dist.shape)
            s = np.linspace(max(S[k] - 2 * ds, 0.0), S[k] + 2 * ds, 81)
            psi = np.linspace(PSI[k] - 2 * dpsi, PSI[k] + 2 * dpsi, 81)
            ds, dpsi = ds / 20, dpsi / 20
        d = p - apex
        inside = d @ axis >= np.cos(alpha) * np.linalg.norm(d)
        assert abs(g) == pytest.approx(dist[k], abs=1e-6) and (g >= 0) == inside


# --------------------------------------------------------------------------------------------
# 4b. Warm starts
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def vbar_result():
    return solve_problem(load_problem(VBAR), verify_solution=False)


def _warm(result, **changes):
    data = {k: copy.deepcopy(v) for k, v in result.to_json().items()
            if k in ("name", "t_s", "position_m", "velocity_m_s")}
    data.update(changes)
    return data


def test_own_warm_start_is_accepted(vbar_result):
    problem = load_problem(VBAR)
    checked = validate_warm_start(problem, _warm(vbar_result))
    assert checked["position_m"].shape == (vbar_result.t_s.size, 3)
    r = solve_problem(problem, warm_start=_warm(vbar_result), verify_solution=False)
    assert r.status == "optimal"


def test_bad_warm_starts_are_input_errors_with_their_reason(vbar_result):
    problem = load_problem(VBAR)
    good = _warm(vbar_result)
    n = len(good["t_s"])
    nan_rows = copy.deepcopy(good["position_m"])
    nan_rows[5][1] = math.nan
    huge = copy.deepcopy(good["velocity_m_s"])
    huge[3][0] = 1e30
    other = _warm(vbar_result, name="flyaround_keepout",
                  position_m=[[x - 300.0, y, z] for x, y, z in good["position_m"]])
    cases = [
        (None, "got null"),
        ("a string", "got str"),
        ([1, 2, 3], "got list"),
        ({"t_s": [0.0, 1.0]}, "no key 'position_m'"),
        (dict(good, t_s=[]), "at least 2 times"),
        (dict(good, t_s=None), "t_s must be an array"),
        (dict(good, position_m=[[0.0, 1.0]] * n), r"position_m\[0\] must be 3 numbers"),
        (dict(good, velocity_m_s=good["velocity_m_s"][:-1]), "velocity_m_s has"),
        (dict(good, t_s=good["t_s"][::-1]), "t_s must be strictly increasing"),
        (dict(good, t_s=[t + 10.0 for t in good["t_s"]]), "t_s must start at 0"),
        (dict(good, t_s=[t * 1.5 for t in good["t_s"]]), "the horizon is 2700 s"),
        (dict(good, position_m=nan_rows), r"position_m\[5\] is not finite"),
        (dict(good, velocity_m_s=huge), r"velocity_m_s\[3\] has magnitude 1e\+30"),
        (dict(good, t_s=[True] * n), r"t_s\[0\] must be a number"),
        (other, "is for another problem: for 'flyaround_keepout'"),
    ]
    for data, match in cases:
        with pytest.raises(InputError, match=match):
            validate_warm_start(problem, data, source="prev.json")
    # another name but the same boundary states: accepted (a renamed file)
    validate_warm_start(problem, dict(good, name="renamed"))
    # through the solve: an input error (exit 2), not an infeasible solve (exit 3)
    with pytest.raises(InputError, match="not finite"):
        solve_problem(problem, warm_start=dict(good, position_m=nan_rows))


# --------------------------------------------------------------------------------------------
# 5. Infeasibility claims checked
# --------------------------------------------------------------------------------------------


def _radau_ipopt(path, intervals):
    p = load_problem(path)
    return dataclasses.replace(horizon(p, method="radau", intervals=intervals), solver="ipopt")


def test_false_infeasible_of_the_issue_is_retried_and_solved(monkeypatch):
    # The issue's case: out_of_plane_correction, where IPOPT at its default mu_init 0.1
    # reports Infeasible_Problem_Detected at a point feasible to ~1e-15 (Radau N = 200;
    # the shipped mu_init 1e-3 hides it, so the test restores 0.1).
    original = solve_mod.solver_for
    monkeypatch.setattr(solve_mod, "solver_for", lambda problem, name=None: dataclasses.replace(
        original(problem, name), mu_init=0.1))
    r = solve_problem(_radau_ipopt(OUT_OF_PLANE, 200))
    assert r.status == "optimal", r.message
    assert "Infeasible_Problem_Detected" in r.message and "solved by ipopt warm-started" in \
        r.message and r.retries
    assert r.verification["within_tolerance"]
    assert r.delta_v_m_s == pytest.approx(0.17242, rel=1e-4)  # the N = 200..400 optimum


def _claim_infeasible_first(monkeypatch, solver: ApproachSolver, count: int):
    """The solver's first ``count`` solves report Infeasible_Problem_Detected with the
    (feasible) point they found."""
    real = solver.built.solve
    calls = {"n": 0}

    def fake(**kwargs):
        sol = real(**kwargs)
        calls["n"] += 1
        if calls["n"] <= count:
            stats = dict(sol.stats, success=False, return_status="Infeasible_Problem_Detected")
            sol = dataclasses.replace(sol, success=False, stats=stats,
                                      return_status="Infeasible_Problem_Detected")
        return sol

    monkeypatch.setattr(solver.built, "solve", fake)


def test_retry_path_and_hints_only_when_they_apply(monkeypatch):
    p = _radau_ipopt(VBAR, 30)
    # (a) a claim at a feasible point, solved by the first retry
    s = ApproachSolver(p)
    _claim_infeasible_first(monkeypatch, s, 1)
    r = s.solve(verify_solution=False)
    assert r.status == "optimal" and "solved by a retry" in r.message

    class Refusing:
        def __init__(self, built):
            self.built = built

        def solve(self, **kwargs):
            sol = self.built.solve(**kwargs)
            return dataclasses.replace(sol, success=False,
                                       stats=dict(sol.stats, success=False,
                                                  return_status="Infeasible_Problem_Detected"),
                                       return_status="Infeasible_Problem_Detected")

    builder_type = type(ApproachSolver(p).ocp.builder)
    real_solver = builder_type.solver

    # (b) the IPOPT retry claims it too: the other solver of the class (the LP is a cone
    # program: Clarabel) solves it
    s = ApproachSolver(p)
    _claim_infeasible_first(monkeypatch, s, 1)
    monkeypatch.setattr(builder_type, "solver", lambda self, spec=None: (
        Refusing(real_solver(self, spec)) if spec.name == "ipopt" else real_solver(self, spec)))
    r = s.solve(verify_solution=False)
    assert r.status == "optimal" and r.solver == "clarabel" and "solved by clarabel" in r.message
    assert r.delta_v_m_s == pytest.approx(solve_problem(p, verify_solution=False).delta_v_m_s,
                                          rel=1e-6)  # IPOPT tol 1e-8 vs Clarabel 1e-9

    # (c) every retry fails too: "failed" (not proven infeasible), and no max_accel hint
    s = ApproachSolver(p)
    _claim_infeasible_first(monkeypatch, s, 1)
    monkeypatch.setattr(builder_type, "solver",
                        lambda self, spec=None: Refusing(real_solver(self, spec)))
    r = s.solve(verify_solution=False)
    assert r.status == "failed" and "not a proof of infeasibility" in r.message
    assert len(r.retries) == 2  # ipopt warm with small mu, then the other solver of the class
    assert "max_accel" not in r.message
    monkeypatch.undo()

    # (d) a genuinely unreachable final state: infeasible, with the hint
    tiny = dataclasses.replace(p, max_accel_m_s2=1e-6)
    r = solve_problem(tiny, verify_solution=False)
    assert r.status == "infeasible" and not r.retries
    assert r.max_scaled_violation > solve_mod.HINT_ABOVE * 1e-8
    assert "is thrust.max_accel_m_s2 = 1e-06 m/s^2 too small" in r.message


def test_long_margin_lists_are_condensed():
    fly = horizon(load_problem(FLYAROUND), intervals=20)
    spheres = tuple(dataclasses.replace(fly.constraints[0], index=i, enforce="nodes",
                                        radius_m=100.0 + i) for i in range(15))
    r = solve_problem(dataclasses.replace(fly, constraints=spheres), verify_solution=False)
    assert r.status == "optimal", r.message
    text = summary_table(r)
    margin_lines = [line for line in text.splitlines() if line.startswith("margin ")]
    assert len(margin_lines) == 11  # the worst 10 and one line counting the rest
    assert "5 more constraints" in margin_lines[-1]
    # the worst (largest sphere, index 14) is listed first
    assert "constraint[14]" in margin_lines[0]


@pytest.mark.parametrize("old,new,match", [
    ("max_accel_m_s2 = 0.005", "max_accel_m_s2 = 1e300", "thrust.max_accel_m_s2"),
    ("position_m = [-1000.0, 0.0, 0.0]", "position_m = [-1e9, 0.0, 0.0]", "initial.position_m"),
    ("velocity_m_s = [0.0, 0.0, 0.0]\n\n[final]", "velocity_m_s = [0.0, 5e3, 0.0]\n\n[final]",
     "initial.velocity_m_s"),
])
def test_magnitudes_beyond_physical_sense_are_bad_input(tmp_path, old, new, match):
    """Found by the fuzz test: 1e300 m/s^2 reached IPOPT (NaN in the Jacobian, CasADi warnings
    on stderr, and a hint asking whether 1e300 was too small)."""
    from rvd.config import load_problem

    text = (ROOT / "ocp" / "vbar_approach.toml").read_text()
    assert old in text
    path = tmp_path / "p.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(InputError, match=re.escape(match)):
        load_problem(path)


def test_no_thrust_hint_for_an_iteration_limit():
    """Found by the fuzz test: the 'is max_accel too small?' hint followed an iteration limit,
    where nothing about the thrust was shown."""
    from rvd.approach import solve_problem
    from rvd.config import load_problem

    p = load_problem(ROOT / "ocp" / "rbar_cone_approach.toml")
    p = dataclasses.replace(p, solver="ipopt", solver_options={"max_iter": 2})
    r = solve_problem(p, verify_solution=False)
    assert r.status == "failed" and "iteration limit" in r.message
    assert "too small" not in r.message
