"""Two-vehicle 6-DOF set (Henderson §4, rvd.dynamics.sixdof) against independent truths:
inertially propagated orbits, closed-form drag and contact-force accelerations computed in
numpy, the rigid body with a gravity-gradient torque flown along an inertial orbit, and the
cited atmosphere table (rvd.dynamics.atmosphere)."""

import casadi as ca
import numpy as np
import pytest

from rvd import gravity
from rvd.constants import OMEGA_EARTH
from rvd.dynamics import atmosphere as atm
from rvd.dynamics import attitude as att
from rvd.dynamics import relative_motion as rm
from rvd.dynamics import sixdof as sd
from rvd.errors import InputError
from rvd.integrators import propagate, step_function
from rvd.orbit import state_from_elements

RNG_SEED = 7101992
A_LEO = 6778.137e3  # [m] Henderson's 190 NM orbit
INERTIA_1 = np.array([[1.2e4, -300.0, 150.0], [-300.0, 2.0e4, -500.0], [150.0, -500.0, 2.6e4]])
INERTIA_2 = np.array([[9.0e4, 800.0, 0.0], [800.0, 7.0e4, 1200.0], [0.0, 1200.0, 5.0e4]])
SL = sd.STATE_SLICES


def unit_quaternion(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def np_dcm(q):
    """Hamilton, scalar-first quaternion -> rotation matrix (numpy, Rodrigues form)."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    q0, v = q[0], q[1:]
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return (q0 * q0 - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * q0 * vx


def np_lvlh(r, v):
    """Henderson's a_o (LVLH -> ECI), numpy: z to the centre, y = -orbit normal, x = y x z."""
    z = -r / np.linalg.norm(r)
    h = np.cross(r, v)
    y = -h / np.linalg.norm(h)
    return np.column_stack([np.cross(y, z), y, z])


def np_density(altitude, table):
    """The table's piecewise exponential, numpy (band = last base at or below h)."""
    k = max(int(np.searchsorted(table.base_altitude_m, altitude, side="right")) - 1, 0)
    return table.density_kg_m3[k] * np.exp(-(altitude - table.base_altitude_m[k])
                                           / table.scale_height_m[k])


def target_orbit(field, altitude=None):
    radius = A_LEO if altitude is None else field.radius + altitude
    return state_from_elements(radius, 0.0005, np.radians(51.6), 0.3, 0.2, 0.1, field.mu)


def parameters(**overrides):
    values = {"mass_1": 5.0e3, "inertia_1": INERTIA_1, "mass_2": 2.0e4, "inertia_2": INERTIA_2}
    values.update(overrides)
    return sd.parameter_vector(values)


def state(field, x_o, rng, rel1, rel2, omega1=(0.01, -0.02, 0.015), omega2=(0.0, 0.0, 0.0)):
    return sd.initial_state({
        "r_o_eci": x_o[0:3], "v_o_eci": x_o[3:6],
        "r_o1_lvlh": rel1[0:3], "v_o1_lvlh": rel1[3:6], "r_o2_lvlh": rel2[0:3],
        "v_o2_lvlh": rel2[3:6], "q_eci_from_body1": unit_quaternion(rng),
        "q_eci_from_body2": unit_quaternion(rng), "omega_body1": omega1, "omega_body2": omega2})


@pytest.fixture(scope="module")
def models():
    return {name: sd.sixdof_model(gravity.load_field(name)) for name in ("point_mass", "j2")}


# --------------------------------------------------------------------------------------------
# Translation against inertial orbits
# --------------------------------------------------------------------------------------------


def test_translation_equals_two_inertially_propagated_orbits_with_j2(models):
    field = gravity.load_field("j2")
    rng = np.random.default_rng(RNG_SEED)
    x_o = target_orbit(field)
    rel1 = np.array([-800.0, 300.0, 500.0, 0.05, -0.1, 0.2])  # ~1 km from (o)
    rel2 = np.array([1200.0, -400.0, -300.0, -0.1, 0.05, -0.15])
    x0 = state(field, x_o, rng, rel1, rel2, omega2=(0.02, 0.01, -0.03))
    p = parameters()
    u = sd.control_vector({"n_body1": [0.5, -0.2, 0.1], "n_body2": [1.0, 2.0, -1.0]})
    period = 2 * np.pi * np.sqrt(A_LEO**3 / field.mu)
    t = np.linspace(0.0, period / 2, 5)
    xs = propagate(models["j2"].f, x0, t, u=u, p=p, rtol=1e-13, atol=1e-10)

    # truth: three bodies propagated alone in ECI (no LVLH kinematics), then mapped into LVLH
    to_lvlh, to_eci = rm.inertial_functions(field)
    inertial = rm.inertial_point_model(field).f
    truth = {}
    for key, rel in (("o", None), (1, rel1), (2, rel2)):
        x_eci = x_o if rel is None else np.asarray(to_eci(rel, x_o, 0.0)).ravel()
        truth[key] = propagate(inertial, np.r_[x_eci, 0.0], t, u=np.zeros(3), rtol=1e-13,
                               atol=1e-10)
    for k in range(len(t)):
        for n in (1, 2):
            lvlh = np.asarray(to_lvlh(truth[n][k, 0:6], truth["o"][k, 0:6],
                                      truth["o"][k, 6])).ravel()
            # CVODES at rtol 1e-13 on 7e6-m inertial positions: ~1e-6 m each after half an
            # orbit; 1e-5 m / 1e-8 m/s leaves the room of three independent runs
            assert np.abs(xs[k, SL[f"r_o{n}_lvlh"]] - lvlh[0:3]).max() < 1e-5, (k, n)
            assert np.abs(xs[k, SL[f"v_o{n}_lvlh"]] - lvlh[3:6]).max() < 1e-8, (k, n)
        assert np.abs(xs[k, SL["r_o_eci"]] - truth["o"][k, 0:3]).max() < 1e-5
    # the J2 truth is not a point-mass one: the same start in point-mass gravity ends far off
    xs_pm = propagate(models["point_mass"].f, x0, t[[0, -1]], u=u, p=p, rtol=1e-13, atol=1e-10)
    assert np.abs(xs_pm[-1, SL["r_o1_lvlh"]] - xs[-1, SL["r_o1_lvlh"]]).max() > 1e-3


# --------------------------------------------------------------------------------------------
# Contact force and drag: xdot against numpy closed forms
# --------------------------------------------------------------------------------------------


def xdot(model, x, u, p):
    return np.asarray(model.f(x, u, p)).ravel()


def test_body_force_enters_lvlh_as_b_f_over_m(models):
    model = models["j2"]
    field = gravity.load_field("j2")
    rng = np.random.default_rng(RNG_SEED + 1)
    x_o = target_orbit(field)
    p = parameters()
    C_o = np_lvlh(x_o[0:3], x_o[3:6])
    for _ in range(5):
        x = state(field, x_o, rng, rng.normal(size=6) * [300, 300, 300, 0.1, 0.1, 0.1],
                  rng.normal(size=6) * [300, 300, 300, 0.1, 0.1, 0.1])
        f1 = np.array([40.0, 0.0, 0.0])  # along body-1 x
        f2 = rng.normal(size=3) * 50
        base = xdot(model, x, sd.control_vector(), p)
        pushed = xdot(model, x, sd.control_vector({"f_body1": f1, "f_body2": f2}), p)
        b1 = C_o.T @ np_dcm(x[SL["q_eci_from_body1"]])  # b_1 = a_o^T a_1 (body 1 -> LVLH)
        b2 = C_o.T @ np_dcm(x[SL["q_eci_from_body2"]])
        dv1 = pushed[SL["v_o1_lvlh"]] - base[SL["v_o1_lvlh"]]
        dv2 = pushed[SL["v_o2_lvlh"]] - base[SL["v_o2_lvlh"]]
        # 8e-3 m/s^2 pushes against ~1e-3 m/s^2 frame terms: differences to ~1e-16 relative
        assert np.allclose(dv1, b1 @ f1 / 5.0e3, rtol=1e-10, atol=1e-15)
        assert np.allclose(dv2, b2 @ f2 / 2.0e4, rtol=1e-10, atol=1e-15)
        # the transposed DCM (LVLH -> body read as body -> LVLH) is a different vector
        assert np.linalg.norm(dv1 - b1.T @ f1 / 5.0e3) > 0.1 * np.linalg.norm(dv1)
        # a force is not a torque and moves no other block
        others = np.ones(sd.NX, bool)
        others[SL["v_o1_lvlh"]] = others[SL["v_o2_lvlh"]] = False
        assert np.array_equal(pushed[others], base[others])


def test_drag_is_minus_half_rho_v_v_cd_area_over_m_along_the_air_relative_velocity(models):
    model = models["point_mass"]
    field = gravity.load_field("point_mass")
    table = atm.default_table()
    rng = np.random.default_rng(RNG_SEED + 2)
    x_o = target_orbit(field, altitude=400e3)
    rel1 = np.array([50.0, 20.0, -30.0, 0.1, 0.0, 0.05])
    x = state(field, x_o, rng, rel1, np.zeros(6))
    cd_area, mass, r_cp = 2.2 * 10.0, 5.0e3, np.array([0.5, -0.2, 0.1])
    with_drag = xdot(model, x, sd.control_vector(), parameters(cd_area_1=cd_area, r_cp_1=r_cp))
    without = xdot(model, x, sd.control_vector(), parameters())

    # numpy: X_1 = X_o + a_o r, V_1 = V_o + a_o (v + w x r), w = (0, -h/r^2, 0) (central field)
    C_o = np_lvlh(x_o[0:3], x_o[3:6])
    w_o = np.array([0.0, -np.linalg.norm(np.cross(x_o[0:3], x_o[3:6]))
                    / np.linalg.norm(x_o[0:3]) ** 2, 0.0])
    r1 = x_o[0:3] + C_o @ rel1[0:3]
    v1 = x_o[3:6] + C_o @ (rel1[3:6] + np.cross(w_o, rel1[0:3]))
    v_air = v1 - np.cross([0.0, 0.0, OMEGA_EARTH], r1)
    rho = np_density(np.linalg.norm(r1) - field.radius, table)
    a_drag_eci = -0.5 * rho * np.linalg.norm(v_air) * v_air * cd_area / mass
    a_drag_lvlh = C_o.T @ a_drag_eci
    got = with_drag[SL["v_o1_lvlh"]] - without[SL["v_o1_lvlh"]]
    # a 5e-7 m/s^2 difference of two ~1e-3 m/s^2 sums: ~1e-12 relative is round-off
    assert np.allclose(got, a_drag_lvlh, rtol=1e-9, atol=0)
    # it decelerates along the air-relative velocity (antiparallel to 1e-12 rad) ...
    v_air_lvlh = C_o.T @ v_air
    cosine = got @ v_air_lvlh / np.linalg.norm(got) / np.linalg.norm(v_air_lvlh)
    assert cosine < -1 + 1e-12
    # ... not along the inertial velocity: the rotating atmosphere turns it by ~omega_E R / V
    v_in_lvlh = C_o.T @ v1
    cos_inertial = got @ v_in_lvlh / np.linalg.norm(got) / np.linalg.norm(v_in_lvlh)
    assert cos_inertial > -1 + 1e-4
    # aerodynamic torque r_cp x F_body, F_body = a_1^T F_eci; Euler's equation is linear in it
    a1 = np_dcm(x[SL["q_eci_from_body1"]])
    torque = np.cross(r_cp, a1.T @ (mass * a_drag_eci))
    dw = with_drag[SL["omega_body1"]] - without[SL["omega_body1"]]
    assert np.allclose(dw, np.linalg.solve(INERTIA_1, torque), rtol=1e-9, atol=0)
    # vehicle 2 (cd_area_2 = 0) feels none of it
    assert np.array_equal(with_drag[SL["v_o2_lvlh"]], without[SL["v_o2_lvlh"]])


def test_atmosphere_table_is_vallado_table_8_4():
    table = atm.load_exponential_table()
    density = atm.density_function(table)
    assert density.name() == "rvd_atmosphere_exponential_density"
    # Vallado (2013) Table 8-4, typed here from the book: (h0 [km], rho0 [kg/m^3], H [km])
    for h0_km, rho0, scale_km in ((0, 1.225, 7.249), (100, 5.297e-7, 5.877),
                                  (400, 3.725e-12, 58.515), (1000, 3.019e-15, 268.00)):
        assert float(density(h0_km * 1e3)) == pytest.approx(rho0, rel=1e-14)
        mid = h0_km * 1e3 + 5e3
        assert float(density(mid)) == pytest.approx(rho0 * np.exp(-5.0 / scale_km), rel=1e-13)
    # Vallado adjusted the scale heights for a nearly continuous density: a typo in the file
    # would show as a jump at a band base (largest real one 0.14 %, at 25 km)
    h, r, H = table.base_altitude_m, table.density_kg_m3, table.scale_height_m
    jumps = r[:-1] * np.exp(-(h[1:] - h[:-1]) / H[:-1]) / r[1:] - 1
    assert np.abs(jumps).max() < 2e-3
    # below 0 the first band, above 1000 km the last band continues
    assert float(density(-1e3)) == pytest.approx(1.225 * np.exp(1.0 / 7.249), rel=1e-13)
    assert float(density(1200e3)) == pytest.approx(3.019e-15 * np.exp(-200 / 268.0), rel=1e-13)
    # SX, MX and plain numbers alike
    h_mx = ca.MX.sym("h")
    f_mx = ca.Function("rho_mx", [h_mx], [atm.exponential_density(h_mx, table)])
    assert float(f_mx(425e3)) == pytest.approx(float(atm.exponential_density(425e3, table)),
                                               rel=1e-15)


def test_atmosphere_loader_rejects_bad_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nbase_altitude_m = [0.0, 10.0]\ndensity_kg_m3 = [1.0]\n'
                   'scale_height_m = [1.0, 2.0]\n')
    with pytest.raises(InputError, match="entries"):
        atm.load_exponential_table(bad)
    bad.write_text('base_altitude_m = [10.0, 0.0]\ndensity_kg_m3 = [1.0, 1.0]\n'
                   'scale_height_m = [1.0, 2.0]\n')
    with pytest.raises(InputError, match="increasing"):
        atm.load_exponential_table(bad)
    with pytest.raises(InputError, match="atmosphere file .* does not exist"):
        atm.load_exponential_table(tmp_path / "missing.toml")


# --------------------------------------------------------------------------------------------
# Rotation
# --------------------------------------------------------------------------------------------


def test_quaternions_stay_unit_over_many_rkg_steps():
    field = gravity.load_field("point_mass")
    rng = np.random.default_rng(RNG_SEED + 3)
    x_o = target_orbit(field)
    x0 = state(field, x_o, rng, np.zeros(6), np.zeros(6), omega1=(0.2, -0.15, 0.1),
               omega2=(-0.05, 0.3, 0.1))
    p = parameters()
    n_steps, h = 3000, 1.0
    step = sd.sixdof_rkg_step_function(field, atm.default_table())
    xs = np.asarray(step.mapaccum(n_steps)(x0, sd.control_vector(), p, h)).T
    plain = step_function(sd.sixdof_function(field, atm.default_table(), quat_gain=0.0), "rkg")
    xs_plain = np.asarray(plain.mapaccum(n_steps)(x0, sd.control_vector(), p, h)).T
    for n in (1, 2):
        norms = np.linalg.norm(xs[:, SL[f"q_eci_from_body{n}"]], axis=1)
        assert np.abs(norms - 1).max() < 1e-14  # renormalized each step: a few ulp
        drift = np.linalg.norm(xs_plain[:, SL[f"q_eci_from_body{n}"]], axis=1)
        # without renormalization (and zero gain) RKG shrinks |q| by ~(|w|h/2)^6/144 per step
        assert np.abs(drift - 1).max() > 1e-6
    inv = sd.sixdof_model(field).invariants
    assert max(abs(float(i.function(xs[-1]))) for i in inv) < 1e-14
    assert max(abs(float(i.function(xs_plain[-1]))) for i in inv) > 1e-6


def rigid_body_on_orbit_function(field, quat_gain):
    """Truth model: one body's inertial orbit (X, V), its attitude by attitude.rigid_body_xdot
    with torque n + N_G(a^T X), and the Greenwich angle. No LVLH frame anywhere."""
    x = ca.SX.sym("x", 14)  # X (3), V (3), q (4), w (3), greenwich angle
    u = ca.SX.sym("n_body", 3)
    p = ca.SX.sym("inertia", 9)
    inertia = ca.reshape(p, 3, 3)
    q = x[6:10]
    a = att.frames.dcm_from_quat(q / ca.norm_2(q))
    torque = u + att.gravity_gradient_torque(a.T @ x[0:3], inertia, field.mu)
    g = field.eci_function()(x[0:3], x[13])[0]
    rot = att.rigid_body_function(quat_gain)(x[6:13], torque, p)
    return ca.Function("truth", [x, u, p], [ca.vertcat(x[3:6], g, rot, OMEGA_EARTH)])


def test_rotation_equals_rigid_body_with_gravity_gradient_on_its_orbit(models):
    field = gravity.load_field("j2")
    rng = np.random.default_rng(RNG_SEED + 4)
    x_o = target_orbit(field)
    rel1 = np.array([500.0, -200.0, 300.0, 0.1, 0.05, -0.1])
    x0 = state(field, x_o, rng, rel1, np.zeros(6), omega1=(0.02, -0.01, 0.03))
    p = parameters()
    n1 = np.array([0.02, -0.01, 0.005])
    t = np.linspace(0.0, 3000.0, 4)
    xs = propagate(models["j2"].f, x0, t, u=sd.control_vector({"n_body1": n1}), p=p,
                   rtol=1e-12, atol=1e-12)
    _, to_eci = rm.inertial_functions(field)
    x1_eci = np.asarray(to_eci(rel1, x_o, 0.0)).ravel()
    truth0 = np.r_[x1_eci, x0[SL["q_eci_from_body1"]], x0[SL["omega_body1"]], 0.0]
    inertia = INERTIA_1.ravel(order="F")
    truth = propagate(rigid_body_on_orbit_function(field, sd.DEFAULT_QUAT_NORM_GAIN), truth0, t,
                      u=n1, p=inertia, rtol=1e-12, atol=1e-12)
    torque_free = propagate(att.rigid_body_function(), truth0[6:13], t, u=n1, p=inertia,
                            rtol=1e-12, atol=1e-12)
    for k in range(len(t)):
        # both CVODES runs at 1e-12 over 3000 s; rates ~0.04 rad/s
        assert np.abs(xs[k, SL["q_eci_from_body1"]] - truth[k, 6:10]).max() < 1e-8
        assert np.abs(xs[k, SL["omega_body1"]] - truth[k, 10:13]).max() < 1e-10
    # the gravity-gradient torque is really in play: without it the rates end elsewhere
    assert np.abs(torque_free[-1, 4:7] - truth[-1, 10:13]).max() > 1e-6


# --------------------------------------------------------------------------------------------
# Layout, names, helpers
# --------------------------------------------------------------------------------------------


def test_blocks_names_and_registry_entries(models):
    model = models["j2"]
    assert model.name == "sixdof_j2" and model.f.name() == "rvd_sixdof_j2_xdot"
    assert [b.name for b in model.states] == [
        "r_o1_lvlh", "v_o1_lvlh", "q_eci_from_body1", "omega_body1",
        "r_o2_lvlh", "v_o2_lvlh", "q_eci_from_body2", "omega_body2",
        "r_o_eci", "v_o_eci", "greenwich_angle"]
    assert [b.size for b in model.states] == [3, 3, 4, 3, 3, 3, 4, 3, 3, 3, 1]
    assert [b.name for b in model.controls] == ["f_body1", "n_body1", "f_body2", "n_body2"]
    assert [b.name for b in model.parameters] == [
        "mass_1", "inertia_1", "cd_area_1", "r_cp_1", "mass_2", "inertia_2", "cd_area_2",
        "r_cp_2"]
    assert (model.nx, model.nu, model.n_p) == (sd.NX, sd.NU, sd.NP) == (33, 12, 28)
    assert sd.GREENWICH_BLOCK == rm.GREENWICH_BLOCK  # the one written out in sixdof
    assert model.state_labels == sd.STATE_NAMES and model.state_units == sd.STATE_UNITS
    assert model.control_units == sd.CONTROL_UNITS
    assert [i.name for i in model.invariants] == ["q_eci_from_body1_norm",
                                                   "q_eci_from_body2_norm"]
    step = sd.sixdof_rkg_step_function(gravity.load_field("j2"), atm.default_table())
    assert step.name() == "rvd_sixdof_j2_rkg_step"
    assert step.name_in() == ["x0", "u", "p", "h"] and step.name_out() == ["xf"]
    entries = sd.registry_entries() + att.registry_entries() + atm.registry_entries()
    names = [e[0] for e in entries]
    assert len(names) == len(set(names))
    assert {"rvd_sixdof_point_mass_xdot", "rvd_sixdof_j2_rkg_step"} <= set(names)
    for name, build, description, source, model_name, units in sd.registry_entries():
        f = build()
        assert f.name() == name and description and source
        assert model_name in sd.registry_models()
        for io in (*f.name_in(), *f.name_out()):
            assert io in units or io in ("x", "u", "p", "xdot", "x0", "xf")
    built = sd.registry_models()["sixdof_j2"]
    assert built() is built()  # cached: one object for the registry's two caches
    assert sd.registry_entries()[0][1]() is sd.registry_models()["sixdof_point_mass"]().f


def test_initial_state_and_parameter_helpers():
    x = sd.initial_state({"r_o_eci": [7e6, 0, 0], "v_o_eci": [0, 7.5e3, 0],
                          "q_eci_from_body1": [2.0, 0, 0, 0]})
    assert x.shape == (33,) and np.array_equal(x[SL["q_eci_from_body1"]], [1.0, 0, 0, 0])
    assert np.array_equal(x[SL["q_eci_from_body2"]], [1.0, 0, 0, 0])
    with pytest.raises(InputError, match="must be given"):
        sd.initial_state({"r_o_eci": [7e6, 0, 0]})
    with pytest.raises(InputError, match="no block"):
        sd.initial_state({"r_o_eci": [7e6, 0, 0], "v_o_eci": [0, 7.5e3, 0], "q1": [1, 0, 0, 0]})
    with pytest.raises(InputError, match="components"):
        sd.initial_state({"r_o_eci": [7e6, 0], "v_o_eci": [0, 7.5e3, 0]})
    p = sd.parameter_vector({"mass_1": 1.0, "inertia_1": INERTIA_1, "mass_2": 2.0,
                             "inertia_2": INERTIA_2})
    assert np.array_equal(p[sd.PARAMETER_SLICES["inertia_1"]], INERTIA_1.ravel(order="F"))
    with pytest.raises(InputError, match="positive"):
        sd.parameter_vector({"mass_1": 0.0, "inertia_1": INERTIA_1, "mass_2": 2.0,
                             "inertia_2": INERTIA_2})
