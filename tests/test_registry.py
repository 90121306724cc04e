"""The Function registry (rvd.registry) and ``rvd functions``: every listed name, shape and unit
against the Function itself, the cache, the RK4/RKG steps of CW against the matrix exponential
to the order-4 truncation error, close-match suggestions, and the JSON listing."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.linalg import expm

import rvd
from rvd import cli, gravity, registry
from rvd.dynamics import relative_motion as rm
from rvd.errors import InputError
from rvd.modeling import units_text, vector_block
from rvd.orbit import state_from_elements

MU = gravity.load_field("point_mass").mu
N_MEAN = np.sqrt(MU / 6778.137e3**3)  # ~1.13e-3 rad/s


@pytest.fixture(scope="module")
def infos():
    """Every FunctionInfo; builds every Function once for the module (EGM96 ~0.8 s)."""
    return registry.functions()


def expected_names():
    names = ["rvd_cw_xdot", "rvd_cw_aug_xdot", "rvd_cw_zoh", "rvd_rel_linear_xdot",
             "rvd_lvlh_rates",
             "rvd_cw_aug_xdot_rk4_step", "rvd_cw_aug_xdot_rkg_step"]
    for f in ("point_mass", "j2", "egm96"):
        names += [f"rvd_gravity_{f}_accel", f"rvd_gravity_{f}_px", f"rvd_gravity_{f}_potential",
                  f"rvd_gravity_{f}_accel_eci", f"rvd_ref_{f}", f"rvd_inertial_{f}_aug_xdot",
                  f"rvd_lvlh_from_inertial_{f}", f"rvd_inertial_from_lvlh_{f}"]
        for m in ("linear", "nonlinear"):
            names += [f"rvd_rel_{m}_{f}_{k}" for k in ("xdot", "aug_xdot", "tv_xdot")]
            names += [f"rvd_rel_{m}_{f}_aug_xdot_{s}_step" for s in ("rk4", "rkg")]
    # attitude, atmosphere, two-vehicle 6-DOF and docking-port control parameters
    names += ["rvd_euler_omegadot", "rvd_gravity_gradient_torque", "rvd_quat_qdot",
              "rvd_rigid_body_xdot", "rvd_rigid_body_quat_norm_error",
              "rvd_atmosphere_exponential_density"]
    for f in ("point_mass", "j2"):
        names += [f"rvd_sixdof_{f}_{k}" for k in ("xdot", "rkg_step", "quat1_norm_error",
                                                 "quat2_norm_error")]
    names += [f"rvd_docking_{k}" for k in (
        "port_position", "port_velocity", "port_acceleration", "commanded_rate",
        "translation_command", "desired_attitude", "attitude_control", "eigen_axis_angle",
        "commanded_body_rate", "rate_command", "feedforward_body_rate",
        "relative_angular_velocity")]
    # flat-Earth aircraft and strapdown INS (Lovren & Pieper 1997)
    names += ["rvd_aircraft_xdot", "rvd_aircraft_terms", "rvd_aircraft_force_equations",
              "rvd_aircraft_omegadot", "rvd_sins_nav_xdot", "rvd_sins_C_wind_from_body",
              "rvd_sins_gravity_wind", "rvd_sins_gyro_error", "rvd_sins_accel_error",
              "rvd_sins_linear_model"]
    # the rigid variable-mass rocket (Cornelisse ch. 4)
    for m, invariant in (("rigid", "orthogonality_residual"), ("rigid_quat", "quat_norm_error"),
                         ("rigid_uniform", "orthogonality_residual")):
        names += [f"rvd_rocket_{m}_xdot", f"rvd_rocket_{m}_{invariant}"]
    names += ["rvd_rocket_ascent_flat_xdot", "rvd_rocket_C_ecef_from_eci",
              "rvd_rocket_C_ned_from_ecef", "rvd_rocket_C_body_from_ned",
              "rvd_rocket_euler_angles", "rvd_rocket_euler_rates", "rvd_rocket_horizon_rate",
              "rvd_rocket_orthogonality_error", "rvd_rocket_latitude_longitude"]
    return names


def test_every_entry_lists_its_functions_names_shapes_and_units(infos):
    assert sorted(i.name for i in infos) == sorted(expected_names())
    for info in infos:
        f = registry.function(info.name)
        assert f.name() == info.name
        assert [n for n, _, _ in info.inputs] == f.name_in(), info.name
        assert [n for n, _, _ in info.outputs] == f.name_out(), info.name
        assert [s for _, s, _ in info.inputs] == [f.size_in(i) for i in range(f.n_in())]
        assert [s for _, s, _ in info.outputs] == [f.size_out(i) for i in range(f.n_out())]
        for name, _, unit in (*info.inputs, *info.outputs):
            assert isinstance(unit, str) and unit.strip(), (info.name, name)
        assert info.description and info.source, info.name


def test_units_of_named_inputs_agree_with_the_model_blocks():
    # The unit table (keyed by name) and the model descriptions (units per block) are written
    # separately; wherever a model Function's input/output has a table name, they must agree.
    compared = 0
    for model in registry.models():
        for i, kind in enumerate(("x", "u", "p")):
            name = model.f.name_in(i)
            if name in registry.UNITS:
                assert registry.UNITS[name] == model.units_text(kind), (model.name, name)
                compared += 1
        if model.f.name_out(0) in registry.UNITS:
            assert registry.UNITS[model.f.name_out(0)] == model.units_text("x", rate=True)
            compared += 1
    assert compared == 6 * 4  # the six _tv models: x_ct_lvlh, a_cmd_lvlh, p_ref_*, xdot_ct_lvlh
    # the placeholder x of rvd_cw_aug_xdot takes its units from the cw blocks
    assert registry.unit("rvd_cw_aug_xdot", "x") == registry.UNITS["x_ct_lvlh"]
    assert registry.unit("rvd_rel_nonlinear_j2_aug_xdot_rkg_step", "h") == "s"
    assert registry.unit("rvd_gravity_j2_potential", "u") == "m^2/s^2"  # not the control u
    # discriminate: blocks in the wrong order give other units
    swapped = (vector_block("v_ct_lvlh", "m/s"), vector_block("r_ct_lvlh", "m"))
    assert units_text(swapped) != registry.UNITS["x_ct_lvlh"]


def test_function_is_cached_and_shared_with_the_model_descriptions():
    f = registry.function("rvd_cw_xdot")
    assert registry.function("rvd_cw_xdot") is f
    assert rvd.function is registry.function and rvd.functions is registry.functions
    assert registry.model("cw").f is registry.function("rvd_cw_aug_xdot")
    tv = registry.model("rel_linear_j2_tv")
    assert tv is registry.model("rel_linear_j2_tv")
    assert tv.f is registry.function("rvd_rel_linear_j2_tv_xdot")
    assert [m.name for m in registry.models()] == registry.model_names()


def test_import_builds_nothing():
    code = (
        "import sys, rvd\n"
        "assert 'casadi' not in sys.modules and 'rvd.registry' not in sys.modules\n"
        "from rvd import registry\n"
        "names = registry.function_names(), registry.model_names()\n"
        "assert not registry._FUNCTIONS and not registry._MODELS\n"
        "assert 'rvd.dynamics.relative_motion' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def cw_matrix(n):
    """Henderson (2.20) written out: x'' = 2n z', y'' = -n^2 y, z'' = 3n^2 z - 2n x'."""
    A = np.zeros((6, 6))
    A[0:3, 3:6] = np.eye(3)
    A[3, 5] = 2 * n
    A[4, 1] = -n * n
    A[5, 2] = 3 * n * n
    A[5, 3] = -2 * n
    B = np.vstack([np.zeros((3, 3)), np.eye(3)])
    return A, B


@pytest.mark.parametrize("method", ["rk4", "rkg"])
def test_cw_step_matches_expm_to_the_order_4_truncation_error(method):
    # For z' = M z (z = (x, a), a held), any 4-stage order-4 RK step is the degree-4 Taylor
    # polynomial of exp(M h), so its error is -(M h)^5 z / 5! + O((n h)^6).
    h = 10.0
    A, B = cw_matrix(N_MEAN)
    M = np.zeros((9, 9))
    M[0:6, 0:6], M[0:6, 6:9] = A, B
    x0 = np.array([-1000.0, 50.0, 200.0, 0.3, -0.05, 0.1])
    a = np.array([1e-3, -2e-3, 5e-4])
    z0 = np.r_[x0, a]
    exact = (expm(M * h) @ z0)[0:6]
    step = registry.function(f"rvd_cw_aug_xdot_{method}_step")
    assert step.name_in() == ["x0", "u", "p", "h"]
    got = np.asarray(step(x0, a, N_MEAN, h)).ravel()
    predicted = -(np.linalg.matrix_power(M * h, 5) @ z0)[0:6] / 120.0
    err = got - exact
    assert np.linalg.norm(predicted) > 1e-10  # (n h)^5 ~ 2e-10: the error is measurable
    # 2 %: the next term is ~ n h / 6 ~ 0.2 % of the leading one; 1e-13 m: rounding of |x0|
    assert np.linalg.norm(err - predicted) <= 0.02 * np.linalg.norm(predicted) + 1e-13 * 1e3
    # discriminate: a first-order (Euler) step is far outside that bound
    euler = x0 + h * (A @ x0 + B @ a)
    assert np.linalg.norm(euler - exact) > 1e3 * np.linalg.norm(predicted)


def test_converters_are_field_qualified_and_equal_the_module_functions():
    field = gravity.load_field("j2")
    to_lvlh, to_eci = rm.inertial_functions(field)
    assert (to_lvlh.name(), to_eci.name()) == ("rvd_lvlh_from_inertial", "rvd_inertial_from_lvlh")
    x_tgt = state_from_elements(6.9e6, 0.01, 0.9, 0.3, 0.2, 0.1, field.mu)
    x_rel = np.array([100.0, -20.0, 30.0, 0.1, 0.2, -0.3])
    x_c = np.asarray(to_eci(x_rel, x_tgt, 0.4)).ravel()
    reg_eci = registry.function("rvd_inertial_from_lvlh_j2")
    reg_lvlh = registry.function("rvd_lvlh_from_inertial_j2")
    assert np.array_equal(np.asarray(reg_eci(x_rel, x_tgt, 0.4)).ravel(), x_c)
    assert np.array_equal(np.asarray(reg_lvlh(x_c, x_tgt, 0.4)),
                          np.asarray(to_lvlh(x_c, x_tgt, 0.4)))
    with pytest.raises(InputError, match="rvd_lvlh_from_inertial_"):
        registry.function("rvd_lvlh_from_inertial")


def test_unknown_names_raise_input_error_with_a_suggestion():
    with pytest.raises(InputError, match="did you mean 'rvd_cw_xdot'") as exc:
        registry.function("rvd_cw_xdto")
    assert "\n" not in str(exc.value) and exc.value.exit_code == 2
    with pytest.raises(InputError, match="'rel_nonlinear_j2_aug'"):
        registry.model("rel_nonlinear_j2_agu")
    with pytest.raises(InputError, match="unknown Function 'zzz' \\("):
        registry.function("zzz")


def test_rvd_functions_json_lists_units(infos, capsys):
    assert cli.main(["functions", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert [e["name"] for e in listing] == [i.name for i in infos]
    cw = next(e for e in listing if e["name"] == "rvd_cw_xdot")
    assert set(cw) == {"name", "description", "source", "inputs", "outputs"}
    assert "(2.20)" in cw["source"]
    assert cw["inputs"] == [
        {"name": "x_ct_lvlh", "shape": [6, 1], "unit": "m (0:3), m/s (3:6)"},
        {"name": "a_cmd_lvlh", "shape": [3, 1], "unit": "m/s^2"},
        {"name": "n", "shape": [1, 1], "unit": "rad/s"},
    ]
    assert cw["outputs"] == [{"name": "xdot_ct_lvlh", "shape": [6, 1],
                              "unit": "m/s (0:3), m/s^2 (3:6)"}]


def test_rvd_functions_one_name_and_a_bad_name(capsys):
    assert cli.main(["functions", "rvd_ref_egm96"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("rvd_ref_egm96 ")
    assert "px_lvlh" in out and "(3, 3)" in out and "1/s^2" in out
    assert cli.main(["functions", "rvd_ref_egm69"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'rvd_ref_egm69'" in err[0] and "'rvd_ref_egm96'" in err[0]


def test_rvd_model_is_the_lookup_even_after_the_model_module_is_imported():
    """``rvd.model(name)`` once shadowed itself: the module of the model descriptions was
    ``rvd.model`` too, and importing it (as the registry does) replaced the function by the
    module. The module is ``rvd.modeling`` now."""
    import subprocess
    import sys

    code = ("import rvd, rvd.modeling, rvd.registry; m = rvd.model('cw'); "
            "assert m is rvd.registry.model('cw'); print(type(m).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "ModelDescription"
