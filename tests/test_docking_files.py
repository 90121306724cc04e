"""Vehicle and docking-scenario files: the shipped files load, positions are measured from the
centre of mass, the allocation table is exact and propellant-optimal, and every bad input is one
InputError naming the file and the key."""

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rvd.docking.scenario import (
    C_TDOCK_FROM_CDOCK_MATED,
    Gate,
    Guidance,
    aligned_attitude,
    chaser_start,
    load_scenario,
    scenarios_dir,
)
from rvd.docking.vehicles import (
    WRENCH_AXES,
    DockingPort,
    Thruster,
    Vehicle,
    allocate,
    allocation_table,
    check_controllability,
    load_vehicle,
    vehicles_dir,
)
from rvd.errors import InputError

CHASER = vehicles_dir() / "chaser.toml"
TARGET = vehicles_dir() / "target.toml"
SCENARIOS = sorted(p for p in scenarios_dir().glob("*.toml") if not p.name.startswith("rocket_"))
#: B @ T reproduces a unit wrench to round-off: entries of B are ~1e2..1e3, duties ~1e-3.
EXACT = 1e-9


def edited(tmp_path: Path, source: Path, *edits, name: str | None = None) -> Path:
    """A copy of a shipped file in tmp_path with text edits (old, new[, count]); each ``old``
    must occur in the file, so that a stale edit fails loudly instead of testing nothing."""
    text = source.read_text()
    for old, new, *count in edits:
        assert old in text, f"{old!r} is not in {source.name}: the test's edit is stale"
        text = text.replace(old, new, *count) if count else text.replace(old, new, 1)
    path = tmp_path / (name or source.name)
    path.write_text(text)
    return path


def signed_unit(j: int) -> np.ndarray:
    e = np.zeros(6)
    e[j // 2] = 1.0 if j % 2 == 0 else -1.0
    return e


# --------------------------------------------------------------------------------------------
# Shipped files
# --------------------------------------------------------------------------------------------


def test_shipped_vehicles_load_with_plausible_numbers():
    chaser, target = load_vehicle("chaser"), load_vehicle(TARGET)
    assert chaser.name == "chaser" and target.name == "target"
    assert 7000 <= chaser.mass_kg <= 10000 and 20000 <= target.mass_kg <= 100000
    assert len(chaser.thrusters) >= 12 and len(target.thrusters) >= 12
    for v in (chaser, target):
        assert np.allclose(v.inertia_kg_m2, v.inertia_kg_m2.T)
        assert np.all(np.linalg.eigvalsh(v.inertia_kg_m2) > 0)
        # asymmetric (three distinct moments) with products of inertia
        assert len(set(np.round(np.diag(v.inertia_kg_m2)))) == 3
        assert np.count_nonzero(v.inertia_kg_m2 - np.diag(np.diag(v.inertia_kg_m2))) == 6
        assert np.linalg.norm(v.center_of_mass_m) > 0.1  # the CM subtraction matters
        for th in v.thrusters:
            assert np.linalg.norm(th.direction) == pytest.approx(1.0, abs=1e-15)
            assert 100 <= th.max_thrust_n <= 500 and 0.1 <= th.min_impulse_bit_n_s <= 1.0
        check_controllability(v)  # positively spans all 12 signed axes
    assert v.cd_area_m2 == pytest.approx(v.mass_kg / v.ballistic_coefficient_kg_m2)
    # ports: x out of the vehicle. Chaser forward (+x, identity); target aft (-x, 180 deg about z)
    assert np.array_equal(chaser.port("forward").C_body_from_port, np.eye(3))
    aft = target.port("aft").C_body_from_port
    assert np.allclose(aft, np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    assert aft[:, 0] @ target.port("aft").position_m > 0  # the port axis points away from the CM
    with pytest.raises(InputError, match="has no port 'nose'.*'forward', 'aft'"):
        target.port("nose")


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_loads_and_has_a_comment_header(path):
    assert path.read_text().startswith("# ")  # what it demonstrates
    s = load_scenario(path)
    assert s.name == path.stem
    assert s.orbit.gravity == "j2" and s.drag
    assert s.orbit.semi_major_axis_m - 6378136.3 == pytest.approx(400e3)
    assert 20 <= s.chaser.port_position_m[0] <= 40
    assert 0.3 <= np.linalg.norm(s.chaser.port_position_m[1:]) <= 1.5
    assert 0 < np.degrees(np.abs(s.chaser.attitude_error_rad)).max() <= 5


def test_the_three_attitude_modes_are_shipped():
    modes = {p.stem: load_scenario(p).target for p in SCENARIOS}
    assert modes["lvlh_hold"].attitude == "lvlh"
    assert modes["inertial_hold"].attitude == "inertial"
    rotating = modes["rotating_target"]
    assert rotating.attitude == "rotating"
    assert np.degrees(rotating.rate_rad_s) == pytest.approx([0.5, 0.0, 0.0])
    # the rates of the two hold modes follow from the mode: nothing is stored
    assert not modes["lvlh_hold"].rate_rad_s.any() and modes["lvlh_hold"].hold_gain_1_s == 0.5


# --------------------------------------------------------------------------------------------
# Positions from the centre of mass; the thrust matrix
# --------------------------------------------------------------------------------------------


def test_every_position_is_the_structural_position_minus_the_centre_of_mass():
    raw = tomllib.loads(CHASER.read_text())
    v = load_vehicle(CHASER)
    cm = np.array(raw["center_of_mass_m"])
    assert np.array_equal(v.center_of_mass_m, cm)  # kept as given, structural frame
    for port, raw_port in zip(v.ports, raw["port"], strict=True):
        assert np.allclose(port.position_m, np.array(raw_port["position_m"]) - cm, atol=1e-15)
    for th, raw_th in zip(v.thrusters, raw["thruster"], strict=True):
        assert np.allclose(th.position_m, np.array(raw_th["position_m"]) - cm, atol=1e-15)
    cp = np.array(raw["aero"]["center_of_pressure_m"])
    assert np.allclose(v.center_of_pressure_m, cp - cm, atol=1e-15)
    # by hand from the file: forward port at 8.6 m, CM at 3.4 m -> 5.2 m ahead of the CM
    assert v.port("forward").position_m == pytest.approx([5.2, -0.03, 0.05], abs=1e-12)


def test_thrust_matrix_column_is_force_and_torque_about_the_cm():
    v = load_vehicle(CHASER)
    k = [th.name for th in v.thrusters].index("aft1_my")
    # by hand: at (0.3, 1.4, 1.4) in the structural frame, CM (3.4, 0.03, -0.05): arm
    # s = (-3.1, 1.37, 1.45); force 220 N along -y; s x (0, -1, 0) = (s_z, 0, -s_x)
    expected = 220.0 * np.array([0.0, -1.0, 0.0, 1.45, 0.0, 3.1])
    assert v.thrust_matrix[:, k] == pytest.approx(expected, abs=1e-12)
    assert v.thrust_matrix.shape == (6, len(v.thrusters))


# --------------------------------------------------------------------------------------------
# Allocation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["chaser", "target"])
def test_allocation_table_reproduces_every_signed_unit_wrench_exactly(name):
    v = load_vehicle(name)
    table = allocation_table(v)
    assert table.shape == (len(v.thrusters), 12)
    assert table.min() >= 0.0
    for j in range(12):
        assert np.abs(v.thrust_matrix @ table[:, j] - signed_unit(j)).max() <= EXACT, \
            WRENCH_AXES[j]
    # the online allocation of a combined wrench is exact and non-negative
    w = np.array([3.0, -2.0, 0.5, 10.0, -4.0, 1.0])
    t = allocate(table, w)
    assert t.min() >= 0.0 and np.abs(v.thrust_matrix @ t - w).max() <= 10 * EXACT


def cube_vehicle(arm: float = 0.5, thrust: float = 100.0, drop: tuple[str, ...] = ()
                 ) -> Vehicle:
    """12 thrusters in pairs: two per signed axis, offset by +-arm across it, so that a pair
    fired together is a pure force and one thruster of it with the opposite one of the
    opposite pair is a pure torque (x-thrusters turn about y, y-thrusters about z, z-thrusters
    about x). The CM is at the origin."""
    thrusters = []
    for axis in range(3):
        offset_axis = (axis + 2) % 3  # x -> offset along z, y -> along x, z -> along y
        for sign in (1.0, -1.0):
            for side in (1.0, -1.0):
                d = np.zeros(3)
                d[axis] = sign
                s = -1.0 * d  # behind the thruster's own push, 1 m from the CM
                s[offset_axis] = side * arm
                name = f"{'+' if sign > 0 else '-'}{'xyz'[axis]}{'ab'[side < 0]}"
                if name[:2] not in drop:
                    thrusters.append(Thruster(name, s, d, thrust, 0.1))
    port = DockingPort("forward", np.array([1.0, 0.0, 0.0]), np.eye(3))
    return Vehicle("cube", "", 100.0, np.eye(3) * 10.0, np.zeros(3), 100.0, np.zeros(3),
                   (port,), tuple(thrusters), "<cube>")


def test_allocation_table_is_the_hand_computed_optimum_for_a_cube_layout():
    arm, thrust = 0.5, 100.0
    v = cube_vehicle(arm, thrust)
    table = allocation_table(v)
    names = [th.name for th in v.thrusters]
    cost = thrust * table.sum(axis=0)  # total impulse per unit wrench: sum F_k t_k
    # Lower bounds by hand: thruster k adds at most F t_k to a force component and at most
    # F t_k * arm to a torque component, so a unit force costs sum F t_k >= 1 and a unit torque
    # >= 1 / arm. The pairs reach them:
    assert cost[:6] == pytest.approx(np.ones(6), rel=1e-12)
    assert cost[6:] == pytest.approx(np.full(6, 1 / arm), rel=1e-12)
    # +Fx: the two +x thrusters at 1 / (2F) each, nothing else (the unique optimum)
    hand = np.zeros(len(names))
    hand[[names.index("+xa"), names.index("+xb")]] = 1 / (2 * thrust)
    assert table[:, 0] == pytest.approx(hand, abs=1e-15)
    # +Ty: the x-thrusters' arm is along z: +x at z = +arm and -x at z = -arm
    hand = np.zeros(len(names))
    hand[[names.index("+xa"), names.index("-xb")]] = 1 / (2 * arm * thrust)
    assert table[:, WRENCH_AXES.index("+Ty")] == pytest.approx(hand, abs=1e-15)
    # a feasible but wasteful alternative by hand: +Fx with the -x pair also firing a little
    wasteful = table[:, 0].copy()
    wasteful[[names.index("+xa"), names.index("+xb"), names.index("-xa"),
              names.index("-xb")]] += 0.001
    assert np.abs(v.thrust_matrix @ wasteful - signed_unit(0)).max() <= EXACT
    assert thrust * wasteful.sum() > cost[0]


def test_a_layout_without_minus_x_thrusters_is_refused_naming_the_axes():
    v = cube_vehicle(drop=("-x",))
    # by hand: -x force is gone, and so is y torque of either sign: only the x-thrusters turn
    # the cube about y, and without the -x pair each such torque comes with a +x force
    with pytest.raises(InputError, match=r"cannot produce -x force, \+y torque, -y torque \("):
        check_controllability(v)
    with pytest.raises(InputError, match="cannot produce -x force"):
        allocation_table(v)
    check_controllability(cube_vehicle())  # the full cube passes


# --------------------------------------------------------------------------------------------
# Bad vehicle files
# --------------------------------------------------------------------------------------------


BAD_VEHICLE = [
    ("non-symmetric inertia", [("[-120.0, 47200.0, -85.0]", "[-125.0, 47200.0, -85.0]")],
     r"inertia_kg_m2 is not symmetric: \[0\]\[1\] = -120 but \[1\]\[0\] = -125"),
    ("not positive-definite", [("[310.0, -85.0, 50100.0]", "[310.0, -85.0, -50100.0]")],
     r"inertia_kg_m2 is not positive-definite \(eigenvalues -5"),
    ("triangle inequality", [("[310.0, -85.0, 50100.0]", "[310.0, -85.0, 70000.0]")],
     r"inertia_kg_m2 is not physically realizable.*triangle inequality I1 \+ I2 >= I3"),
    ("unnormalized quaternion", [("q_body_from_port = [1.0, 0.0, 0.0, 0.0]",
                                  "q_body_from_port = [1.0, 0.0, 0.0, 0.1]")],
     r"port\[0\]\.q_body_from_port = .* is not normalized \(norm = 1\.00498"),
    ("zero thruster direction", [("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 0.0]")],
     r"thruster\[0\]\.direction = .* has zero length"),
    ("misspelt required key", [("center_of_pressure_m", "centre_of_pressure_m")],
     r"missing key 'aero\.center_of_pressure_m' \(found unknown key "
     r"'aero\.centre_of_pressure_m': misspelt\?\)"),
    ("misspelt optional key", [("\ndescription = ", "\ndescripton = ")],
     r"unknown key 'descripton' \(did you mean 'description'\?\)"),
    ("mass above 1e6 kg", [("mass_kg = 8200.0", "mass_kg = 2.0e6")], "mass_kg = 2e"),
    ("zero thrust", [("max_thrust_n = 220.0", "max_thrust_n = 0.0")],
     r"thruster\[0\]\.max_thrust_n must be positive"),
    ("negative MIB", [("min_impulse_bit_n_s = 0.4", "min_impulse_bit_n_s = -0.4")],
     r"thruster\[0\]\.min_impulse_bit_n_s must not be negative"),
    ("duplicate thruster name", [('name = "aft1_my"', 'name = "aft1_px"')],
     r"thruster\[1\]\.name = 'aft1_px': a second thruster of that name"),
    ("no port", [("[[port]]", "[[ports]]")], "at least one docking port"),
    ("non-finite inertia", [("[13500.0, -120.0, 310.0]", "[nan, -120.0, 310.0]")],
     r"inertia_kg_m2\[0\]\[0\] must be a finite number"),
    ("zero ballistic coefficient", [("ballistic_coefficient_kg_m2 = 300.0",
                                     "ballistic_coefficient_kg_m2 = 0.0")],
     r"aero\.ballistic_coefficient_kg_m2 must be positive"),
]


@pytest.mark.parametrize(("edits", "match"), [b[1:] for b in BAD_VEHICLE],
                         ids=[b[0] for b in BAD_VEHICLE])
def test_a_bad_vehicle_file_is_one_input_error_naming_the_file_and_key(tmp_path, edits, match):
    path = edited(tmp_path, CHASER, *edits)
    with pytest.raises(InputError, match=match) as err:
        load_vehicle(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message


def test_the_inertia_checks_refuse_only_beyond_their_tolerance(tmp_path):
    # an asymmetry of ~1e-16 relative (print round-off) is accepted and symmetrized
    v = load_vehicle(edited(tmp_path, CHASER, ("[-120.0, 47200.0, -85.0]",
                                               "[-120.00000000001, 47200.0, -85.0]")))
    assert np.array_equal(v.inertia_kg_m2, v.inertia_kg_m2.T)
    # a flat plate is the triangle inequality's equality case (I3 = I1 + I2): accepted ...
    def plate(izz):
        return (("[13500.0, -120.0, 310.0]", "[10000.0, 0.0, 0.0]"),
                ("[-120.0, 47200.0, -85.0]", "[0.0, 40000.0, 0.0]"),
                ("[310.0, -85.0, 50100.0]", f"[0.0, 0.0, {izz}]"))
    v = load_vehicle(edited(tmp_path, CHASER, *plate("50000.0")))
    assert np.diag(v.inertia_kg_m2) == pytest.approx([1e4, 4e4, 5e4])
    # ... and 1e-6 relative beyond it is refused
    with pytest.raises(InputError, match="triangle inequality"):
        load_vehicle(edited(tmp_path, CHASER, *plate("50000.05")))


def test_a_thruster_layout_missing_minus_x_force_is_refused(tmp_path):
    # the four forward braking thrusters turned around: nothing pushes the chaser aft
    path = edited(tmp_path, CHASER, ("direction = [-1.0,", "direction = [1.0,", 4))
    vehicle = load_vehicle(path)  # a valid file: whether it can fly is a separate question
    with pytest.raises(InputError, match=r"thruster: .* cannot produce -x force \(") as err:
        check_controllability(vehicle)
    assert str(err.value).startswith(str(path)) and "+x force" not in str(err.value)
    # a scenario with it as the chaser (a path relative to the scenario's folder)
    scenario = edited(tmp_path, scenarios_dir() / "lvlh_hold.toml",
                      ('[chaser]\nvehicle = "chaser"', f'[chaser]\nvehicle = "{path.name}"'))
    with pytest.raises(InputError, match=r"chaser\.vehicle: .*cannot produce -x force"):
        load_scenario(scenario)


def test_a_missing_vehicle_file_spells_out_the_name_resolution(tmp_path):
    with pytest.raises(InputError) as err:
        load_vehicle("no_such_vehicle")
    expected = vehicles_dir() / "no_such_vehicle.toml"
    assert re.fullmatch(
        rf"vehicle file '{re.escape(str(expected))}' does not exist \(the name "
        r"'no_such_vehicle' is looked up as models_dir\(\)/vehicles/no_such_vehicle\.toml; "
        r"shipped vehicles: chaser, target\)", str(err.value))
    scenario = edited(tmp_path, scenarios_dir() / "lvlh_hold.toml",
                      ('vehicle = "target"', 'vehicle = "parts/missing.toml"'))
    with pytest.raises(InputError, match=(
            rf"^{re.escape(str(scenario))}: target\.vehicle: vehicle file "
            rf"'{re.escape(str(tmp_path / 'parts' / 'missing.toml'))}' does not exist \(a path "
            r"relative to the folder")):
        load_scenario(scenario)


# --------------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------------


LVLH = scenarios_dir() / "lvlh_hold.toml"
ROTATING = scenarios_dir() / "rotating_target.toml"

BAD_SCENARIO = [
    ("misspelt guidance key", LVLH, [("\n[chaser]", "\n[guidance]\ncontrol_rate_hx = 5.0\n"
                                                    "\n[chaser]")],
     r"unknown key 'guidance\.control_rate_hx' \(did you mean 'guidance\.control_rate_hz'\?\)"),
    ("rates not a multiple", LVLH, [("\n[chaser]", "\n[guidance]\nintegration_rate_hz = 25.0\n"
                                                   "\n[chaser]")],
     r"guidance\.integration_rate_hz = 25 Hz is not an integer multiple of "
     r"guidance\.control_rate_hz = 10 Hz"),
    ("control rate above 1 kHz", LVLH, [("\n[chaser]", "\n[guidance]\ncontrol_rate_hz = 2000.0"
                                                       "\n\n[chaser]")],
     r"guidance\.control_rate_hz = 2000 Hz is outside \(0, 1000\]"),
    ("time limit above 1e5 s", LVLH, [("time_limit_s = 1500.0", "time_limit_s = 2.0e5")],
     r"time_limit_s = 200000 s is outside \[1, 100000\]"),
    ("time limit below 1 s", LVLH, [("time_limit_s = 1500.0", "time_limit_s = 0.5")],
     r"time_limit_s = 0.5 s is outside"),
    ("port beyond 1 km", LVLH, [("port_position_m = [30.0,", "port_position_m = [3000.0,")],
     r"chaser\.port_position_m = \[3000\.0, 0\.8, -0\.6\] is 3000 m from the target port "
     r"\(above 1000 m"),
    ("chaser behind the port", LVLH, [("port_position_m = [30.0,", "port_position_m = [-30.0,")],
     r"chaser\.port_position_m\[0\] = -30 m: the chaser port must start in front"),
    ("rate for a hold mode", LVLH, [('attitude = "lvlh"',
                                     'attitude = "lvlh"\nrate_deg_s = [0.5, 0.0, 0.0]')],
     r"target\.rate_deg_s applies to attitude = 'rotating' only"),
    ("rotating without a rate", ROTATING, [("rate_deg_s = [0.5, 0.0, 0.0]\n", "")],
     r"missing key 'target\.rate_deg_s'"),
    ("rotating at zero rate", ROTATING, [("rate_deg_s = [0.5,", "rate_deg_s = [0.0,")],
     r"target\.rate_deg_s must not be zero"),
    ("rate above 10 deg/s", ROTATING, [("rate_deg_s = [0.5,", "rate_deg_s = [12.0,")],
     r"target\.rate_deg_s = .* above 10 deg/s"),
    ("chaser rate above 10 deg/s", ROTATING, [("rate_error_deg_s = [0.5,",
                                               "rate_error_deg_s = [11.0,")],
     r"chaser\.rate_error_deg_s = .* above 10 deg/s"),
    ("pitch beyond 90 deg", LVLH, [("attitude_error_deg = [3.0, -2.0,",
                                    "attitude_error_deg = [3.0, -95.0,")],
     r"chaser\.attitude_error_deg\[1\] \(pitch\) = -95 deg is outside \[-90, 90\]"),
    ("egm96 gravity", LVLH, [('gravity = "j2"', 'gravity = "egm96"')],
     r"orbit\.gravity = 'egm96': the docking simulation integrates 'point_mass' or 'j2'"),
    ("drag not a bool", LVLH, [("drag = true", 'drag = "yes"')],
     r"orbit\.drag must be true or false"),
    ("misspelt orbit key", LVLH, [("inclination_deg", "inclnation_deg")],
     r"unknown key 'orbit\.inclnation_deg' \(did you mean 'orbit\.inclination_deg'\?\)"),
    ("unknown port", LVLH, [('port = "forward"\nattitude', 'port = "forwrd"\nattitude')],
     r"target\.port: vehicle 'target' has no port 'forwrd' \(its ports: 'forward', 'aft'\)"),
    ("unknown attitude mode", LVLH, [('attitude = "lvlh"', 'attitude = "sun"')],
     r"target\.attitude = 'sun' is not one of"),
    ("negative capture offset", LVLH, [("\n[chaser]", "\n[capture]\nmax_lateral_offset_m = -0.1"
                                                      "\n\n[chaser]")],
     r"capture\.max_lateral_offset_m = -0.1 m is outside \(0, 1\]"),
    ("capture min above max", LVLH, [("\n[chaser]", "\n[capture]\nmin_closing_speed_m_s = 0.2"
                                                    "\n\n[chaser]")],
     r"capture\.min_closing_speed_m_s = 0.2 m/s must be below"),
    ("gate faster closer in", LVLH, [("\n[chaser]", "\n[[guidance.gate]]\nrange_m = 20.0\n"
                                                    "max_closing_speed_m_s = 0.1\n"
                                                    "[[guidance.gate]]\nrange_m = 5.0\n"
                                                    "max_closing_speed_m_s = 0.2\n\n[chaser]")],
     r"guidance\.gate\[1\]\.max_closing_speed_m_s = 0.2 m/s at 5 m is above the 0.1 m/s"),
    ("time constant below the control period", LVLH,
     [("\n[chaser]", "\n[guidance]\nrate_time_constant_s = 0.05\n\n[chaser]")],
     r"guidance\.rate_time_constant_s = 0.05 s is shorter than the control period 0.1 s"),
    ("contact speed above the innermost gate", LVLH,
     [("\n[chaser]", "\n[guidance]\ncontact_speed_m_s = 0.06\n\n[chaser]")],
     r"guidance\.contact_speed_m_s = 0.06 m/s is above the innermost gate's 0.05 m/s"),
    ("contact speed not a capture", LVLH,
     [("\n[chaser]", "\n[capture]\nmin_closing_speed_m_s = 0.04\n\n[chaser]")],
     r"guidance\.contact_speed_m_s = 0.03 m/s is outside the capture closing-speed interval"),
    ("hold gain for a rotating target", ROTATING, [("rate_deg_s = [0.5, 0.0, 0.0]",
                                                    "rate_deg_s = [0.5, 0.0, 0.0]\n"
                                                    "hold_gain_1_s = 0.5")],
     r"target\.hold_gain_1_s applies to attitude = 'lvlh' or 'inertial'"),
    ("a bad target vehicle", LVLH, [('vehicle = "target"', 'vehicle = "bad_target.toml"')],
     r"target\.vehicle: .*bad_target\.toml: inertia_kg_m2 is not symmetric"),
]


@pytest.mark.parametrize(("source", "edits", "match"), [b[1:] for b in BAD_SCENARIO],
                         ids=[b[0] for b in BAD_SCENARIO])
def test_a_bad_scenario_file_is_one_input_error_naming_the_file_and_key(tmp_path, source, edits,
                                                                        match):
    edited(tmp_path, TARGET, ("[1200.0, 1520000.0,", "[1300.0, 1520000.0,"),
           name="bad_target.toml")
    path = edited(tmp_path, source, *edits)
    with pytest.raises(InputError, match=match) as err:
        load_scenario(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message


def test_gates_are_a_piecewise_constant_cap_by_range():
    g = Guidance()
    assert g.gates == (Gate(3.0, 0.05), Gate(10.0, 0.08), Gate(30.0, 0.10))
    # the gate with the smallest range_m >= range applies ("inside 10 m: at most 0.08 m/s");
    # beyond all gates, the outermost one
    for range_m, cap in [(100.0, 0.10), (30.0, 0.10), (10.01, 0.10), (10.0, 0.08),
                         (3.01, 0.08), (3.0, 0.05), (0.0, 0.05)]:
        assert g.closing_speed_limit(range_m) == cap, range_m
    assert g.integration_substeps == 5 and g.control_period_s == pytest.approx(0.1)
    assert g.corridor_half_angle_rad == pytest.approx(math.radians(5.0))


def test_custom_gates_replace_the_defaults_and_are_sorted(tmp_path):
    path = edited(tmp_path, LVLH, ("\n[chaser]", "\n[[guidance.gate]]\nrange_m = 5.0\n"
                                   "max_closing_speed_m_s = 0.03\n[[guidance.gate]]\n"
                                   "range_m = 50.0\nmax_closing_speed_m_s = 0.2\n\n[chaser]"))
    g = load_scenario(path).guidance
    assert g.gates == (Gate(5.0, 0.03), Gate(50.0, 0.2))
    assert g.closing_speed_limit(20.0) == 0.2 and g.closing_speed_limit(4.0) == 0.03


# --------------------------------------------------------------------------------------------
# The initial state from the port-relative data
# --------------------------------------------------------------------------------------------


def test_aligned_attitude_faces_the_ports_with_z_shared():
    chaser, target = load_vehicle("chaser"), load_vehicle("target")
    c1 = chaser.port("forward")
    for port in target.ports:
        C = aligned_attitude(c1, port)
        chaser_axis_tgt = C @ c1.C_body_from_port[:, 0]
        assert chaser_axis_tgt == pytest.approx(-port.C_body_from_port[:, 0], abs=1e-15)
        assert C @ c1.C_body_from_port[:, 2] == pytest.approx(port.C_body_from_port[:, 2])
    # chaser nose-first toward the target's aft port (on -x): body axes = target axes
    assert aligned_attitude(c1, target.port("aft")) == pytest.approx(np.eye(3), abs=1e-15)
    assert np.array_equal(C_TDOCK_FROM_CDOCK_MATED, np.diag([-1.0, -1.0, 1.0]))


def test_chaser_start_matches_the_hand_computed_geometry():
    s = load_scenario(LVLH)
    flat = dataclasses.replace(s.chaser, attitude_error_rad=np.zeros(3),
                               rate_error_rad_s=np.zeros(3))
    start = chaser_start(dataclasses.replace(s, chaser=flat))
    # by hand from the files: target forward port 16.6 - 7.8 = 8.8 m ahead of its CM, the
    # chaser 30 m in front of it, facing back, its port 8.6 - 3.4 = 5.2 m ahead of its CM;
    # lateral: target CM (0.04, 0.12), offset (0.8, -0.6), chaser CM (0.03, -0.05) mirrored
    # in y (the 180 deg flip about z) and kept in z
    assert start.r_ct_tgt == pytest.approx([8.8 + 30.0 + 5.2, -0.04 + 0.8 - 0.03,
                                            -0.12 - 0.6 - 0.05], abs=1e-12)
    assert start.C_tgt_from_body == pytest.approx(np.diag([-1.0, -1.0, 1.0]), abs=1e-15)
    # the port centres coincide through the loop of henderson (5.8) when p = 0
    at_port = dataclasses.replace(flat, port_position_m=np.zeros(3))
    start = chaser_start(dataclasses.replace(s, chaser=at_port))
    d1, d2 = s.chaser.port.position_m, s.target.port.position_m
    assert start.r_ct_tgt + start.C_tgt_from_body @ d1 == pytest.approx(d2, abs=1e-12)
    # yawing at +w about the chaser's z with its port held still: the CM swings about the
    # port, -5.2 w along body y = +5.2 w along target y
    w = 0.01
    spin = dataclasses.replace(at_port, rate_error_rad_s=np.array([0.0, 0.0, w]))
    v = chaser_start(dataclasses.replace(s, chaser=spin)).v_ct_tgt
    # w x d1 = (0.03 w, 5.2 w, 0); -C (w x d1) with C = diag(-1, -1, 1)
    assert v == pytest.approx([0.03 * w, 5.2 * w, 0.0], abs=1e-12)
