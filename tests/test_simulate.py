"""Closed-loop docking (:mod:`rvd.docking.simulate`): the shipped scenarios dock inside a typical
docking mechanism's capture envelope, and the run is checked against truths the code does not
produce itself: hand geometry of the initial state (Hamilton DCMs written here, the vehicle
files read with tomllib), the mating convention (with its wrong variant shown to fail), the
located contact against the recorded positions, a recount of the propellant delta-v and a lower
bound on it, conservation of angular momentum up to the gravity-gradient torque, and the
thruster authority claims against linear programs on the vehicle files' layouts.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from rvd.docking import guidance
from rvd.docking import simulate as sim
from rvd.docking.scenario import load_scenario, scenarios_dir
from rvd.docking.vehicles import vehicles_dir
from rvd.dynamics import atmosphere, sixdof
from rvd.gravity import load_field
from rvd.modeling import block_slices

SCENARIOS = sorted(p for p in scenarios_dir().glob("*.toml") if not p.name.startswith("rocket_"))
STEMS = [p.stem for p in SCENARIOS]
ROTATING = scenarios_dir() / "rotating_target.toml"
LVLH = scenarios_dir() / "lvlh_hold.toml"
CHASER = vehicles_dir() / "chaser.toml"

#: A typical docking mechanism's capture envelope (literal: not the scenario's [capture] table).
MAX_CLOSING_M_S = 0.15
MAX_LATERAL_M = 0.1
MAX_MISALIGNMENT_DEG = 5.0
MAX_RELATIVE_RATE_DEG_S = 0.5

#: The mating flip, written here from the convention (port x out of each vehicle; mated, the
#: chaser port frame is the target port frame turned 180 deg about the shared z axis).
FLIP = np.diag([-1.0, -1.0, 1.0])
X_AXIS, Z_AXIS = np.eye(3)[0], np.eye(3)[2]
MU_EARTH = 3.986004418e14  # m^3/s^2 (WGS-84): only for the orbital rate of hand bounds


# --------------------------------------------------------------------------------------------
# Hand formulas (numpy, written here; none of them calls rvd)
# --------------------------------------------------------------------------------------------


def dcm(q) -> np.ndarray:
    """C_a_from_b of a Hamilton, scalar-first unit quaternion q_a_from_b."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def frame_rotation(axis: int, angle: float) -> np.ndarray:
    """Elementary passive rotation about axis 0, 1 or 2 (components in the turned frame)."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = np.eye(3)
    out[i, i] = out[j, j] = c
    out[i, j], out[j, i] = s, -s
    return out


def euler321(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """C_body_from_ref of the 3-2-1 sequence: yaw about z, then pitch about y, then roll about x."""
    return frame_rotation(0, roll) @ frame_rotation(1, pitch) @ frame_rotation(2, yaw)


def lvlh_axes(r, v) -> np.ndarray:
    """C_eci_from_lvlh: z toward the Earth centre, y along the negative orbit normal, x = y x z."""
    z = -r / np.linalg.norm(r)
    h = np.cross(r, v)
    y = -h / np.linalg.norm(h)
    return np.column_stack([np.cross(y, z), y, z])


def rotation_angle(C) -> float:
    """The angle of a rotation matrix [rad] (Euler's theorem: trace = 1 + 2 cos angle)."""
    return math.acos(min(1.0, max(-1.0, (np.trace(C) - 1.0) / 2.0)))


def vehicle_file(name_or_path, folder: Path | None = None) -> dict:
    """A vehicle file's TOML: a bare name in models/vehicles/, or a path (relative: to
    ``folder``, the scenario's folder)."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = vehicles_dir() / f"{name_or_path}.toml"
    elif folder is not None and not path.is_absolute():
        path = folder / path
    return tomllib.loads(path.read_text())


def port_geometry(vehicle: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(d, c): the port centre from the CM (body axes) and C_body_from_port, from the file."""
    port = next(p for p in vehicle["port"] if p["name"] == name)
    d = np.array(port["position_m"]) - np.array(vehicle["center_of_mass_m"])
    return d, dcm(port["q_body_from_port"])


def thrust_matrix(vehicle: dict, scale: float = 1.0) -> np.ndarray:
    """(6, K) full-thrust wrench of each thruster about the CM, body axes, from the file."""
    cm = np.array(vehicle["center_of_mass_m"])
    cols = []
    for th in vehicle["thruster"]:
        d = np.array(th["direction"], float)
        d = d / np.linalg.norm(d)
        force = scale * th["max_thrust_n"]
        cols.append(np.concatenate([force * d, force * np.cross(np.array(th["position_m"]) - cm,
                                                                 d)]))
    return np.array(cols).T


def wrench_reach(B: np.ndarray, wrench: np.ndarray) -> float:
    """The largest s with B t = s * wrench for some duties 0 <= t <= 1 (an LP): s < 1 means the
    layout cannot give that wrench at all."""
    K = B.shape[1]
    cost = np.zeros(K + 1)
    cost[-1] = -1.0
    res = linprog(cost, A_eq=np.hstack([B, -wrench[:, None]]), b_eq=np.zeros(6),
                  bounds=[(0.0, 1.0)] * K + [(0.0, None)], method="highs")
    assert res.status == 0, res.message
    return float(res.x[-1])


def follow_wrench(chaser: dict, target: dict, chaser_port: str, target_port: str,
                  port_position, rate_deg_s) -> np.ndarray:
    """The body-1 wrench [N; N m] that keeps the aligned chaser rigidly co-moving with the
    torque-free target at t = 0 (its port held at ``port_position`` in the target port frame):
    force m1 (w2dot x r + w2 x (w2 x r)), torque I1 w1dot + w1 x I1 w1 with
    w2dot = -I2^-1 (w2 x I2 w2) (Euler's equations) and w1 = C^T w2. The tidal acceleration
    (~3 n^2 r ~ 1e-4 m/s^2) is left out."""
    d1, c1 = port_geometry(chaser, chaser_port)
    d2, c2 = port_geometry(target, target_port)
    C = c2 @ FLIP @ c1.T  # C_tgt_from_body1 of the aligned chaser
    r = d2 + c2 @ np.asarray(port_position, float) - C @ d1  # chaser CM from target CM, tgt axes
    I1, I2 = np.array(chaser["inertia_kg_m2"]), np.array(target["inertia_kg_m2"])
    w2 = np.radians(rate_deg_s)
    w2dot = np.linalg.solve(I2, -np.cross(w2, I2 @ w2))
    accel = np.cross(w2dot, r) + np.cross(w2, np.cross(w2, r))
    w1, w1dot = C.T @ w2, C.T @ w2dot
    return np.concatenate([chaser["mass_kg"] * C.T @ accel,
                           I1 @ w1dot + np.cross(w1, I1 @ w1)])


def edited(tmp: Path, source: Path, *edits, name: str | None = None) -> Path:
    """A copy of a shipped file with text edits (old, new); a stale edit fails loudly."""
    text = source.read_text()
    for old, new in edits:
        assert old in text, f"{old!r} is not in {source.name}: the test's edit is stale"
        text = text.replace(old, new, 1)
    path = tmp / (name or source.name)
    path.write_text(text)
    return path


def tumbling(tmp: Path, rate: str, *edits) -> Path:
    """rotating_target.toml with the target's rate ``rate`` ("[a, b, c]", deg/s) and the chaser
    starting aligned and co-rotating (no rate error)."""
    return edited(tmp, ROTATING, ("rate_deg_s = [0.5, 0.0, 0.0]", f"rate_deg_s = {rate}"),
                  ("rate_error_deg_s = [0.5, 0.0, 0.0]", "rate_error_deg_s = [0.0, 0.0, 0.0]"),
                  *edits, name=f"tumble_{re.sub(r'[^0-9]+', '_', rate)}{len(edits)}.toml")


def assert_inside_typical_envelope(contact: dict) -> None:
    assert 0.0 < contact["closing_speed_m_s"] <= MAX_CLOSING_M_S, contact
    assert contact["lateral_offset_m"] <= MAX_LATERAL_M, contact
    assert contact["angular_misalignment_deg"] <= MAX_MISALIGNMENT_DEG, contact
    assert contact["relative_rate_deg_s"] <= MAX_RELATIVE_RATE_DEG_S, contact


# --------------------------------------------------------------------------------------------
# Fixtures: each closed-loop run once per module
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def shipped() -> dict:
    """stem -> (scenario, result) of every shipped scenario (~1 s in all)."""
    out = {}
    for path in SCENARIOS:
        scenario = load_scenario(path)
        out[path.stem] = (scenario, sim.simulate(scenario))
    return out


@pytest.fixture(scope="module")
def model_of():
    cache = {}

    def get(scenario):
        name = scenario.orbit.gravity
        if name not in cache:
            field = load_field(name)
            cache[name] = (field, sixdof.sixdof_model(field, atmosphere.default_table()))
        return cache[name]

    return get


@pytest.fixture(scope="module")
def tmp_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("simulate")


# --------------------------------------------------------------------------------------------
# Every shipped scenario docks
# --------------------------------------------------------------------------------------------


def test_the_shipped_scenarios_cover_the_three_target_attitude_modes():
    modes = sorted(load_scenario(p).target.attitude for p in SCENARIOS)
    assert len(SCENARIOS) >= 3
    assert set(modes) == {"lvlh", "inertial", "rotating"}


@pytest.mark.parametrize("stem", STEMS)
def test_every_shipped_scenario_docks_inside_a_typical_capture_envelope(shipped, stem):
    _, result = shipped[stem]
    assert result.status == "docked", result.reason
    assert_inside_typical_envelope(result.contact)
    # The lateral offset at contact is reported in the chaser port axes; the last recorded
    # position is in the target port axes. The two frames differ by the misalignment, so the
    # lateral magnitudes agree within |r| * misalignment (plus round-off).
    r = result.port_position_m[-1]
    theta = math.radians(result.contact["angular_misalignment_deg"])
    assert abs(result.contact["lateral_offset_m"] - np.hypot(r[1], r[2])) \
        <= np.linalg.norm(r) * theta + 1e-12


# --------------------------------------------------------------------------------------------
# Initial state: hand geometry
# --------------------------------------------------------------------------------------------


def _hand_state(scenario, x0):
    """The vehicles' attitudes, positions and the ports, from the 33-state by hand."""
    get = {name: np.asarray(x0)[sl] for name, sl in sixdof.STATE_SLICES.items()}
    a_o = lvlh_axes(get["r_o_eci"], get["v_o_eci"])
    a1, a2 = dcm(get["q_eci_from_body1"]), dcm(get["q_eci_from_body2"])
    chaser = vehicle_file(scenario.chaser.vehicle.source)
    target = vehicle_file(scenario.target.vehicle.source)
    d1, c1 = port_geometry(chaser, scenario.chaser.port.name)
    d2, c2 = port_geometry(target, scenario.target.port.name)
    return get, a_o, a1, a2, d1, c1, d2, c2


@pytest.mark.parametrize("path", SCENARIOS, ids=STEMS)
def test_initial_state_puts_the_chaser_port_where_the_scenario_file_says(path, model_of):
    scenario = load_scenario(path)
    field, model = model_of(scenario)
    x0 = sim.initial_state(scenario, field, model)
    get, a_o, a1, a2, d1, c1, d2, c2 = _hand_state(scenario, x0)
    data = tomllib.loads(path.read_text())
    chaser_data, target_data = data["chaser"], data["target"]

    # the target's CM is at the geodesic point at t = 0
    assert np.array_equal(get["r_o2_lvlh"], np.zeros(3))
    # the chaser port relative to the target port, target port axes: 1e-9 m is round-off of
    # ~40 m vectors through four rotations (the orbit radius never enters: r_o1 is relative)
    X1, X2 = a_o @ get["r_o1_lvlh"], a_o @ get["r_o2_lvlh"]
    p = c2.T @ a2.T @ ((X1 + a1 @ d1) - (X2 + a2 @ d2))
    assert p == pytest.approx(chaser_data["port_position_m"], abs=1e-9)

    # attitudes: the target's offset from LVLH (3-2-1), and the chaser's from the aligned
    # (mated) attitude a2 c2 F c1^T (3-2-1); 1e-12 is round-off of products of unit matrices
    offset = np.radians(target_data.get("attitude_offset_deg", [0.0, 0.0, 0.0]))
    assert a2.T @ a_o == pytest.approx(euler321(*offset), abs=1e-12)
    a1_aligned = a2 @ c2 @ FLIP @ c1.T
    error = np.radians(chaser_data.get("attitude_error_deg", [0.0, 0.0, 0.0]))
    assert a1.T @ a1_aligned == pytest.approx(euler321(*error), abs=1e-12)
    # discriminate: the transposed error (the inverse rotation) is not what the file means
    assert np.abs(a1_aligned.T @ a1 - euler321(*error)).max() > 1e-3

    # rates: the chaser's relative to the aligned attitude's (= the target's) is the file's
    w1, w2 = get["omega_body1"], get["omega_body2"]
    rate_error = np.radians(chaser_data.get("rate_error_deg_s", [0.0, 0.0, 0.0]))
    assert w1 - a1.T @ a2 @ w2 == pytest.approx(rate_error, abs=1e-15)  # rad/s, round-off
    mode = target_data["attitude"]
    if mode == "rotating":
        assert w2 == pytest.approx(np.radians(target_data["rate_deg_s"]), abs=1e-15)
    elif mode == "inertial":
        assert np.array_equal(w2, np.zeros(3))
    else:  # LVLH: the frame's in-plane rate -|r x v| / r^2 about LVLH y
        r, v = get["r_o_eci"], get["v_o_eci"]
        n = np.linalg.norm(np.cross(r, v)) / (r @ r)
        w_lvlh = a_o.T @ a2 @ w2
        assert w_lvlh[1] == pytest.approx(-n, rel=1e-12)  # exact in-plane part
        # the J2 out-of-plane acceleration (~1e-3 g) turns LVLH about z at ~1e-3 n
        assert abs(w_lvlh[0]) < 1e-12 and abs(w_lvlh[2]) < 1e-2 * n


@pytest.mark.parametrize("stem", STEMS)
def test_the_first_record_is_the_scenario_file_initial_state(shipped, stem):
    scenario, result = shipped[stem]
    data = tomllib.loads(Path(scenario.source).read_text())["chaser"]
    # 1e-9 m / 1e-12 m/s: round-off; the record comes from the guidance Function's own
    # (automatically differentiated) measurement, not from initial_state's formulas
    assert result.port_position_m[0] == pytest.approx(data["port_position_m"], abs=1e-9)
    assert result.port_velocity_m_s[0] == pytest.approx(
        data.get("port_velocity_m_s", [0.0, 0.0, 0.0]), abs=1e-12)
    # the misalignment is the rotation angle of the file's 3-2-1 error (Euler's theorem)
    error = euler321(*np.radians(data.get("attitude_error_deg", [0.0, 0.0, 0.0])))
    assert result.attitude_error_deg[0] == pytest.approx(math.degrees(rotation_angle(error)),
                                                         abs=1e-9)
    assert result.relative_rate_deg_s[0] == pytest.approx(
        np.linalg.norm(data.get("rate_error_deg_s", [0.0, 0.0, 0.0])), abs=1e-12)
    assert result.t_s[0] == 0.0


@pytest.mark.parametrize("path", SCENARIOS, ids=STEMS)
def test_the_mating_flip_makes_the_mated_ports_face_each_other(path, model_of):
    """Mated ports face each other: their x axes (out of each vehicle) are opposite, their z
    axes shared, and the chaser's CM is outside the target (in front of the target port). The
    variant without the 180 deg flip gives parallel x axes and fails every one of these."""
    scenario = load_scenario(path)
    field, model = model_of(scenario)
    x0 = sim.initial_state(scenario, field, model)
    _, _, a1, a2, d1, c1, d2, c2 = _hand_state(scenario, x0)

    def faces(a1_mated) -> bool:
        x1, x2 = a1_mated @ c1 @ X_AXIS, a2 @ c2 @ X_AXIS
        z1, z2 = a1_mated @ c1 @ Z_AXIS, a2 @ c2 @ Z_AXIS
        cm1_ahead = x2 @ (-a1_mated @ d1)  # the chaser CM from the (common) port centre
        return bool(np.isclose(x1 @ x2, -1.0, atol=1e-12) and np.isclose(z1 @ z2, 1.0,
                                                                          atol=1e-12)
                    and cm1_ahead > 0.5 * np.linalg.norm(d1))

    error = euler321(*scenario.chaser.attitude_error_rad)
    a1_aligned = a1 @ error  # a1 = a1_aligned C_body1_from_aligned^T, undone by hand
    assert faces(a1_aligned)
    assert faces(a2 @ c2 @ FLIP @ c1.T)  # the convention, written from the port frames
    assert not faces(a2 @ c2 @ c1.T)  # the wrong variant: no flip
    # the two modules that carry the flip carry this one
    assert np.array_equal(guidance.C_PORT_FROM_MATED, FLIP)
    # and the simulated chaser starts facing the port but for its attitude error: the port
    # axes' cosine is -(c1 e_x) . (E^T c1 e_x), i.e. -cos(pitch) cos(yaw) for an identity c1
    x1, x2 = a1 @ c1 @ X_AXIS, a2 @ c2 @ X_AXIS
    yaw, pitch, _ = scenario.chaser.attitude_error_rad
    assert np.allclose(c1, np.eye(3))  # both shipped chaser ports: port axes = body axes
    assert x1 @ x2 == pytest.approx(-math.cos(pitch) * math.cos(yaw), abs=1e-12)


# --------------------------------------------------------------------------------------------
# Contact detection
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("stem", STEMS)
def test_contact_is_located_in_the_last_period_where_the_axial_separation_is_zero(shipped,
                                                                                   stem):
    scenario, result = shipped[stem]
    dt = 1.0 / scenario.guidance.control_rate_hz
    t, x = result.t_s, result.port_position_m[:, 0]
    t_contact = result.contact["time_s"]
    assert t[-1] == t_contact
    assert t[-2] == result.period_t_s[-1]
    assert result.period_t_s[-1] <= t_contact <= result.period_t_s[-1] + dt
    # no earlier crossing was missed: in front of the port at every period start
    assert np.all(x[:-1] > 0)
    # at contact the axial separation is ~0: 1 mm bounds the linear interpolation inside a
    # 0.02 s step at <= 0.15 m/s plus the misalignment's share of a mm-sized lateral offset
    assert abs(x[-1]) < 1e-3
    # independent: the constant-speed time to go from the last period start, with the speed
    # measured from the recorded positions one period earlier. 1e-3 s: the speed changes by
    # < 1e-3 m/s over 0.1 s (below), i.e. < 3 % of a 0.03 m/s speed over <= 0.1 s to go
    speed = (x[-3] - x[-2]) / (t[-2] - t[-3])
    assert t_contact - t[-2] == pytest.approx(x[-2] / speed, abs=1e-3)
    # the closing speed at contact against that measured speed: 1e-3 m/s is an acceleration
    # of 0.01 m/s^2 (a tenth of the chaser's full-thrust 0.1 m/s^2) held for 0.1 s
    assert result.contact["closing_speed_m_s"] == pytest.approx(speed, abs=1e-3)


# --------------------------------------------------------------------------------------------
# Delta-v accounting
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("stem", STEMS)
def test_delta_v_is_the_sum_of_the_impulses_over_the_mass(shipped, stem):
    scenario, result = shipped[stem]
    chaser = vehicle_file(scenario.chaser.vehicle.source)
    thrust = np.array([th["max_thrust_n"] for th in chaser["thruster"]])
    bit = np.array([th["min_impulse_bit_n_s"] for th in chaser["thruster"]])
    on = result.on_time_s
    assert on.shape == (len(result.period_t_s), len(chaser["thruster"]))
    # a recount from the per-period on-times and the file's thrusts and mass (rel 1e-12:
    # the same sum in another order)
    assert result.delta_v_m_s == pytest.approx((on * thrust).sum() / chaser["mass_kg"],
                                               rel=1e-12)
    # every firing lies within its period and gives at least the minimum impulse bit
    # (1e-12: round-off of an on-time equal to one bit)
    dt = 1.0 / scenario.guidance.control_rate_hz
    assert on.min() >= 0.0 and on.max() <= dt + 1e-12
    fired = on > 0
    assert np.all((on * thrust)[fired] >= np.broadcast_to(bit, on.shape)[fired] - 1e-12)


def test_delta_v_is_at_least_the_closing_speed_changes_of_the_approach(shipped):
    """Lower bound (inertial_hold: the target port frame is inertial). The closing speed goes
    from v0 (file) up to its peak and down to the contact speed: that needs at least
    (peak - v0) + (peak - v_contact) of axial acceleration, of which thrust gives at most
    delta-v (|sum of forces| <= sum of |forces|); the rest could come from the tidal
    acceleration (<= 3 n^2 R), the differential drag, and the swing of the chaser port about
    the chaser's CM while it turns."""
    scenario, result = shipped["inertial_hold"]
    assert scenario.target.attitude == "inertial"
    chaser = vehicle_file(scenario.chaser.vehicle.source)
    target = vehicle_file(scenario.target.vehicle.source)
    d1, c1 = port_geometry(chaser, scenario.chaser.port.name)
    d2, _ = port_geometry(target, scenario.target.port.name)
    x, t = result.port_position_m[:-1, 0], result.period_t_s
    idx = np.arange(0, len(t), 50)  # 5 s windows: a window mean is a speed actually taken
    peak = float(np.max(-np.diff(x[idx]) / np.diff(t[idx])))
    v0 = -float(tomllib.loads(Path(scenario.source).read_text())["chaser"]
                ["port_velocity_m_s"][0])
    needed = (peak - v0) + (peak - result.contact["closing_speed_m_s"])

    duration = result.t_s[-1]
    a = float(tomllib.loads(Path(scenario.source).read_text())["orbit"]["altitude_m"]) \
        + 6378137.0
    n2 = MU_EARTH / a**3
    separation = np.linalg.norm(result.port_position_m, axis=1).max() \
        + np.linalg.norm(d1) + np.linalg.norm(d2)
    tidal = 3.0 * n2 * separation * duration
    # differential drag: 1/2 rho v^2 (1/beta1 + 1/beta2), rho <= 1e-11 kg/m^3 at 400 km
    beta1 = chaser["aero"]["ballistic_coefficient_kg_m2"]
    beta2 = target["aero"]["ballistic_coefficient_kg_m2"]
    drag = 0.5 * 1e-11 * (MU_EARTH / a) * (1 / beta1 + 1 / beta2) * duration
    # swing: d/dt of the axial component of a1 d1 is at most |w| |d1| sin(tilt of d1 from
    # the port axis), |w| the chaser's rate (relative = inertial: the target holds still),
    # tilt <= misalignment + d1's own angle from the chaser port axis; four speeds enter
    # `needed`
    off_axis = math.acos(abs(d1 @ (c1 @ X_AXIS)) / np.linalg.norm(d1))
    swing = (np.radians(result.relative_rate_deg_s.max()) * np.linalg.norm(d1)
             * math.sin(np.radians(result.attitude_error_deg.max()) + off_axis))
    bound = needed - tidal - drag - 4 * swing
    assert bound > 0.05  # the bound says something (the peak is a gate speed, ~0.1 m/s)
    assert result.delta_v_m_s >= bound


# --------------------------------------------------------------------------------------------
# Angular momentum of the torque-free target
# --------------------------------------------------------------------------------------------


def test_torque_free_angular_momentum_changes_only_by_the_gravity_gradient_torque(tmp_dir,
                                                                                 model_of):
    """A target tumbling about a non-principal axis with no torque but gravity's (drag off),
    and a chaser with a zeroed thrust matrix (the guidance still commands, nothing pushes): in
    ECI, h = a I w of each vehicle changes by exactly the integral of a N_gg, the gravity-
    gradient torque written here (3 mu / R^5) r x (I r), r the CM in body axes."""
    path = tumbling(tmp_dir, "[0.5, 0.5, 0.0]", ("drag = true", "drag = false"))
    scenario = load_scenario(path)
    field, model = model_of(scenario)
    K, G = len(scenario.chaser.vehicle.thrusters), len(scenario.guidance.gates)
    x0 = sim.initial_state(scenario, field, model)
    p = sim.model_parameters(scenario, model)
    p_loop = np.array(sim.loop_parameters(scenario, x0, model), float).reshape(-1)
    p_loop[block_slices(guidance.loop_blocks(K, G))["thrust_matrix"]] = 0.0
    n_sub = round(scenario.guidance.integration_rate_hz / scenario.guidance.control_rate_hz)
    periods, dt = 300, 1.0 / scenario.guidance.control_rate_hz
    step = guidance.period_function(field, atmosphere.default_table(), K, G, n_sub)
    X = np.asarray(step.mapaccum("test_free_flight", periods, 2)(x0, np.zeros(K), p,
                                                                p_loop)[0])
    states = np.column_stack([x0, X])
    sl = sixdof.STATE_SLICES

    def momentum_and_torque(n: int, inertia, transpose=False):
        h, torque = [], []
        for xk in states.T:
            a = dcm(xk[sl[f"q_eci_from_body{n}"]])
            a = a.T if transpose else a
            r_o = xk[sl["r_o_eci"]]
            r_body = a.T @ (r_o + lvlh_axes(r_o, xk[sl["v_o_eci"]]) @ xk[sl[f"r_o{n}_lvlh"]])
            n_gg = 3 * field.mu / np.linalg.norm(r_body) ** 5 * np.cross(r_body,
                                                                         inertia @ r_body)
            h.append(a @ inertia @ xk[sl[f"omega_body{n}"]])
            torque.append(a @ n_gg)
        h, torque = np.array(h), np.array(torque)
        impulse = np.vstack([np.zeros(3), np.cumsum(0.5 * (torque[1:] + torque[:-1]) * dt,
                                                    axis=0)])  # trapezoid
        return h - h[0], impulse, np.linalg.norm(torque, axis=1).sum() * dt

    for n, vehicle in ((2, scenario.target.vehicle), (1, scenario.chaser.vehicle)):
        inertia = np.array(vehicle_file(vehicle.source)["inertia_kg_m2"])
        dh, impulse, total = momentum_and_torque(n, inertia)
        assert total > 0.05  # N m s: the gravity-gradient torque is there to be accounted for
        # |dh| <= integral |N_gg| dt (1 % margin: the sum is a rectangle rule)
        assert np.linalg.norm(dh, axis=1).max() <= 1.01 * total
        # the vector balance: 1e-5 of the impulse covers the trapezoid rule on a torque that
        # varies on the tumble period (~10 min) at 0.1 s samples (relative error ~1e-8) and
        # the RKG error of 0.02 s steps
        assert np.abs(dh - impulse).max() <= 1e-5 * total
        # discriminate: the transposed DCM (h in the wrong frame) breaks the balance
        dh_wrong, impulse_wrong, _ = momentum_and_torque(n, inertia, transpose=True)
        assert np.abs(dh_wrong - impulse_wrong).max() > 100 * 1e-5 * total


# --------------------------------------------------------------------------------------------
# Tumbling targets and the thruster authority
# --------------------------------------------------------------------------------------------


def _follow_reach(scenario_path: Path, rate_deg_s, scale: float = 1.0) -> float:
    data = tomllib.loads(scenario_path.read_text())
    chaser = vehicle_file(data["chaser"]["vehicle"], scenario_path.parent)
    target = vehicle_file(data["target"]["vehicle"], scenario_path.parent)
    wrench = follow_wrench(chaser, target, data["chaser"]["port"], data["target"]["port"],
                           data["chaser"]["port_position_m"], rate_deg_s)
    return wrench_reach(thrust_matrix(chaser, scale), wrench)


@pytest.mark.parametrize("rate", [[0.5, 0.5, 0.0], [1.0, 1.0, 0.0]], ids=str)
def test_a_target_tumbling_within_the_thruster_authority_is_docked(tmp_dir, rate):
    """Rates about two axes, i.e. about a non-principal axis of the shipped target (I w is not
    along w). Following its port is within the layout's reach (LP: 10x and more), so the
    closed loop must dock inside the envelope (the issue also accepts "missed" for loss of
    authority, which the LP contradicts for these rates)."""
    inertia = np.array(vehicle_file("target")["inertia_kg_m2"])
    w = np.array(rate)
    assert math.degrees(math.acos(w @ inertia @ w / np.linalg.norm(w)
                                  / np.linalg.norm(inertia @ w))) > 10  # tumbles
    path = tumbling(tmp_dir, str(rate))
    assert _follow_reach(path, rate) > 5
    result = sim.simulate(load_scenario(path))
    assert result.status == "docked", result.reason
    assert_inside_typical_envelope(result.contact)


def test_a_tumble_beyond_the_thruster_authority_is_missed_for_it(tmp_dir):
    """[4, 4, 0] deg/s: the wrench that merely keeps the chaser co-moving in front of the port
    is outside the layout (LP: reach < 1, from the vehicle file); the closed loop must say
    "missed" and name the thruster authority, and the authority it quotes must be true."""
    rate = [4.0, 4.0, 0.0]
    path = tumbling(tmp_dir, str(rate))
    assert _follow_reach(path, rate) < 0.8  # 20 % margin for the neglected tidal term
    scenario = load_scenario(path)
    result = sim.simulate(scenario)
    assert result.status == "missed"
    assert "thruster authority" in result.reason, result.reason
    assert result.contact["time_s"] is None
    # the abort rule: more than full thrust asked for SATURATION_ABORT_S on end
    dt = 1.0 / scenario.guidance.control_rate_hz
    last = int(round(sim.SATURATION_ABORT_S / dt))
    assert np.all(result.saturation[-last:] > 1.0)
    # "the layout gives at least A m/s^2 along every axis": A is at most the LP maximum of a
    # pure force along each of the six signed axes (zero torque, duties in [0, 1])
    quoted = float(re.search(r"at least ([0-9.]+) m/s\^2 along every axis",
                             result.reason).group(1))
    chaser = vehicle_file("chaser")
    B = thrust_matrix(chaser)
    for axis in range(3):
        for sign in (1.0, -1.0):
            e = np.zeros(6)
            e[axis] = sign
            reach = wrench_reach(B, e)  # newtons along that axis, nothing else
            assert quoted <= reach / chaser["mass_kg"] + 5e-5  # 5e-5: the quote's 4 decimals


def test_thruster_authority_scales_with_the_thrust(tmp_dir):
    """authority() of a layout with every thrust divided by 20 is exactly 1/20 of the shipped
    one (the allocation is linear in the thrust): closed form, not a copied number."""
    weak = edited(tmp_dir, CHASER, *[("max_thrust_n = 220.0", "max_thrust_n = 11.0")] * 24,
                  name="weak_chaser.toml")
    assert "220.0" not in weak.read_text()
    from rvd.docking.vehicles import load_vehicle

    force, torque = sim.authority(load_vehicle(CHASER))
    force_weak, torque_weak = sim.authority(load_vehicle(weak))
    assert force_weak == pytest.approx(force / 20, rel=1e-9)  # LP round-off
    assert torque_weak == pytest.approx(torque / 20, rel=1e-9)


@pytest.fixture(scope="module")
def weak_lvlh(tmp_dir) -> Path:
    edited(tmp_dir, CHASER, *[("max_thrust_n = 220.0", "max_thrust_n = 11.0")] * 24,
           name="weak.toml")
    return edited(tmp_dir, LVLH, ('vehicle = "chaser"', 'vehicle = "weak.toml"'),
                  name="weak_lvlh.toml")


def test_a_weak_chaser_that_can_follow_the_port_is_not_declared_beyond_authority(weak_lvlh):
    """The 20x weaker chaser (11 N thrusters) saturates for ~35 s while it removes its initial
    attitude error: a transient, not a loss of authority (following the LVLH-held port needs
    ~1 % of the weak layout, LP below). It must dock inside the envelope, not be aborted.
    (Found as a bug: the abort rule once counted any saturation.)"""
    data = tomllib.loads(weak_lvlh.read_text())
    # the LVLH-held target turns at the orbital rate n ~ 0.0645 deg/s about -y (body axes)
    n_deg = math.degrees(math.sqrt(MU_EARTH / (data["orbit"]["altitude_m"] + 6378137.0) ** 3))
    assert _follow_reach(weak_lvlh, [0.0, -n_deg, 0.0], 1.0) > 20
    result = sim.simulate(load_scenario(weak_lvlh))
    assert result.status == "docked", result.reason
    assert_inside_typical_envelope(result.contact)


# --------------------------------------------------------------------------------------------
# Time limit
# --------------------------------------------------------------------------------------------


def test_a_short_time_limit_times_out(tmp_dir):
    path = edited(tmp_dir, LVLH, ("time_limit_s = 1500.0", "time_limit_s = 20.0"),
                  name="short.toml")
    scenario = load_scenario(path)
    result = sim.simulate(scenario)
    assert result.status == "timeout"
    assert "time limit" in result.reason
    assert all(v is None for v in result.contact.values())
    dt = 1.0 / scenario.guidance.control_rate_hz
    assert result.t_s[-1] == pytest.approx(20.0, abs=1e-9)  # the record ends at the limit
    assert 20.0 - dt - 1e-9 <= result.t_s[-2] < 20.0  # the last period start before it
    # 20 s at <= 0.1 m/s cannot cover the 30 m: still far from the port
    assert result.port_position_m[-1][0] > 30.0 - 0.1 * 20.0
