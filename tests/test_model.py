"""Model descriptions (rvd.modeling; the *_model functions of rvd.dynamics.relative_motion)
against independent truths: the CasADi symbols each named block covers, kinematic identities
read by block name, Henderson (2.20) as (2.15) with (2.17)-(2.19) on a circular point-mass
orbit, and the 6-state time-varying forms against the 13-state augmented ones."""

import casadi as ca
import numpy as np
import pytest

from rvd import gravity
from rvd.constants import OMEGA_EARTH
from rvd.dynamics import relative_motion as rm
from rvd.errors import InputError
from rvd.modeling import ModelDescription, rate_unit, units_text, vector_block
from rvd.orbit import Ephemeris, mean_motion, state_from_elements

FIELDS = ("point_mass", "j2", "egm96")
A_LEO = 6778.137e3  # [m] the 190 NM orbit of Henderson's examples


@pytest.fixture(scope="module")
def fields():
    return {name: gravity.load_field(name) for name in FIELDS}


@pytest.fixture(scope="module")
def all_models(fields):
    """Every description, each built once (the EGM96 ones take ~0.1 s each)."""
    out = [rm.cw_model()]
    for field in fields.values():
        for m in ("linear", "nonlinear"):
            out += [rm.augmented_model(m, field), rm.reference_parameter_model(m, field)]
        out.append(rm.inertial_point_model(field))
    return out


def block_values(field, rng):
    """A physical value for every block name the relative-motion models use."""
    mu = field.mu
    x_tgt = state_from_elements(A_LEO, 0.001, 0.9, 0.3, 0.2, 0.1, mu)
    n = mean_motion(A_LEO, mu)
    return {
        "r_ct_lvlh": rng.normal(size=3) * 1e3, "v_ct_lvlh": rng.normal(size=3),
        "a_cmd_lvlh": rng.normal(size=3) * 1e-3, "n": n,
        "r_tgt_eci": x_tgt[0:3], "v_tgt_eci": x_tgt[3:6], "greenwich_angle": 0.7,
        "r_eci": x_tgt[0:3], "v_eci": x_tgt[3:6], "a_eci": rng.normal(size=3) * 1e-3,
        "px_lvlh": (n * n * rng.normal(size=(3, 3))).ravel(order="F"),
        "omega_lvlh": np.array([0.0, -n, 1e-7]), "omegadot_lvlh": np.array([0.0, 1e-9, 0.0]),
    }


def evaluate(model, values):
    args = [model.pack(kind, {b.name: values[b.name] for b in model.blocks(kind)})
            for kind in ("x", "u", "p")]
    return args, np.asarray(model.f(*args)).ravel()


# --------------------------------------------------------------------------------------------
# Names and slices
# --------------------------------------------------------------------------------------------


def test_module_constants_are_the_literal_names_and_the_blocks_labels():
    # written out here, not derived: what plots and C headers have always read
    state = ("r_ct_lvlh_x", "r_ct_lvlh_y", "r_ct_lvlh_z", "v_ct_lvlh_x", "v_ct_lvlh_y",
             "v_ct_lvlh_z")
    assert rm.STATE_NAMES == state == rm.cw_model().state_labels
    assert rm.STATE_UNITS == ("m",) * 3 + ("m/s",) * 3 == rm.cw_model().state_units
    assert rm.CONTROL_NAMES == ("a_cmd_lvlh_x", "a_cmd_lvlh_y", "a_cmd_lvlh_z")
    assert rm.CONTROL_UNITS == ("m/s^2",) * 3 == rm.cw_model().control_units
    aug = rm.augmented_model("nonlinear", gravity.load_field("j2"))
    assert aug.state_labels == rm.AUGMENTED_STATE_NAMES
    assert aug.state_units == rm.AUGMENTED_STATE_UNITS


def test_slices_tile_the_function_inputs(all_models):
    for model in all_models:
        for i, kind in enumerate(("x", "u", "p")):
            stop = 0
            for b in model.blocks(kind):
                assert model.slice(b.name) == slice(stop, stop + b.size), (model.name, b.name)
                assert model.vector_of(b.name) == kind
                stop += b.size
            assert stop == model.f.numel_in(i), (model.name, kind)
        assert model.f.size_out(0) == (model.nx, 1)


def symbol_names(f, i, sl):
    return [str(s) for s in ca.vertsplit(f.sx_in(i)[sl])]


def test_time_varying_models_blocks_cover_the_symbols_of_their_name(fields):
    # The _tv Functions name every SX symbol after its block (px_lvlh_0 ... greenwich_angle),
    # so the slice of each block must pick exactly the symbols of that name.
    for m in ("linear", "nonlinear"):
        model = rm.reference_parameter_model(m, fields["j2"])
        assert model.f.name() == f"rvd_rel_{m}_j2_tv_xdot"
        assert model.f.name_in() == ["x_ct_lvlh", "a_cmd_lvlh",
                                     "p_ref_lvlh" if m == "linear" else "p_ref_eci"]
        assert model.f.name_out() == ["xdot_ct_lvlh"]
        assert model.time_varying_parameters
        for b in model.parameters:
            names = symbol_names(model.f, 2, model.slice(b.name))
            assert all(s.startswith(b.name) for s in names), (b.name, names)
    # discriminate: swap the names of two same-size blocks and the check fails
    good = rm.reference_parameter_model("linear", fields["j2"])
    px, omega, omega_dot = good.parameters
    swapped = ModelDescription("swapped", good.f, good.states, good.controls,
                               (px, vector_block("omegadot_lvlh", "rad/s^2"),
                                vector_block("omega_lvlh", "rad/s")))
    names = symbol_names(swapped.f, 2, swapped.slice("omega_lvlh"))
    assert not all(s.startswith("omega_lvlh") for s in names)


def test_non_time_varying_models_flag_and_names(fields):
    assert not rm.cw_model().time_varying_parameters
    assert rm.cw_model().f.name() == "rvd_cw_aug_xdot"
    for m in ("linear", "nonlinear"):
        aug = rm.augmented_model(m, fields["egm96"])
        assert (aug.name, aug.f.name()) == (f"rel_{m}_egm96_aug", f"rvd_rel_{m}_egm96_aug_xdot")
        assert not aug.time_varying_parameters and aug.n_p == 0
    inert = rm.inertial_point_model(fields["j2"])
    assert (inert.name, inert.f.name()) == ("inertial_j2_aug", "rvd_inertial_j2_aug_xdot")


# --------------------------------------------------------------------------------------------
# Kinematic identities, read by block name
# --------------------------------------------------------------------------------------------


def test_position_rates_are_the_velocity_blocks_and_the_greenwich_rate(all_models, fields):
    # d/dt r_<...> = v_<...> for every (r_, v_) pair of state blocks, and
    # d/dt greenwich_angle = Earth rate: identities of the definitions, not of the dynamics.
    rng = np.random.default_rng(3)
    checked = 0
    for model in all_models:
        field = next((fields[f] for f in FIELDS if f"_{f}_" in f"_{model.name}_"),
                     fields["point_mass"])
        (x, _, _), xdot = evaluate(model, block_values(field, rng))
        for b in model.states:
            if b.name.startswith("r_"):
                v_name = "v_" + b.name[2:]
                assert np.array_equal(xdot[model.slice(b.name)], model.get(v_name, x=x))
                checked += 1
        if model.has("greenwich_angle") and model.vector_of("greenwich_angle") == "x":
            assert xdot[model.slice("greenwich_angle")][0] == OMEGA_EARTH
    assert checked == 1 + 6 * 2 + 6 + 3  # cw; 6 aug x (r_ct, r_tgt); 6 tv; 3 inertial


def test_swapped_state_block_names_fail_the_kinematic_identity():
    cw = rm.cw_model()
    r, v = cw.states
    wrong = ModelDescription("cw_swapped", cw.f, (vector_block("v_ct_lvlh", "m/s"),
                                                  vector_block("r_ct_lvlh", "m")),
                             cw.controls, cw.parameters)
    rng = np.random.default_rng(4)
    values = block_values(gravity.load_field("point_mass"), rng)
    (x, _, _), xdot = evaluate(cw, values)
    assert np.array_equal(xdot[cw.slice("r_ct_lvlh")], cw.get("v_ct_lvlh", x=x))
    assert not np.allclose(xdot[wrong.slice("r_ct_lvlh")], wrong.get("v_ct_lvlh", x=x))


# --------------------------------------------------------------------------------------------
# Time-varying reference parameters
# --------------------------------------------------------------------------------------------


def circular_ephemeris(field, e=0.0):
    x0 = state_from_elements(A_LEO, e, np.radians(51.6), 0.2, 0.0, 0.4, field.mu)
    # rtol 1e-14: |r| stays within ~2e-13 of a over one orbit, below the 1e-12 checks
    return Ephemeris(field, x0, rtol=1e-14, atol=1e-10)


def test_tv_linear_on_circular_point_mass_orbit_is_cw_henderson_2_20(fields):
    # Henderson (2.20) is (2.15) with (2.17) Px = -n^2 diag(1, 1, -2), (2.18)
    # omega = (0, -n, 0) and (2.19) omegadot = 0 on a circular point-mass orbit.
    field = fields["point_mass"]
    n = mean_motion(A_LEO, field.mu)
    tv = rm.reference_parameter_model("linear", field)
    cw = rm.cw_model()
    p_of_t = rm.reference_parameters("linear", field, circular_ephemeris(field))
    rng = np.random.default_rng(5)
    for t in (0.0, 1234.5, 5400.0):  # up to about one orbit (5553 s)
        p = p_of_t(t)
        assert p.shape == (tv.n_p,)
        # the reference quantities by block name (px column-major), against (2.17)-(2.19)
        px = tv.get("px_lvlh", p=p).reshape(3, 3, order="F")
        px_2_17 = -n * n * np.diag([1.0, 1.0, -2.0])
        # 1e-12 of |Px|: mu/r^3 carries 3x the ephemeris' radius error (< 2e-13 in one orbit)
        assert np.abs(px - px_2_17).max() <= 1e-12 * np.abs(px_2_17).max()
        assert np.abs(tv.get("omega_lvlh", p=p) - [0.0, -n, 0.0]).max() <= 1e-12 * n
        assert np.abs(tv.get("omegadot_lvlh", p=p)).max() <= 1e-12 * n * n
        x = np.r_[rng.normal(size=3) * 1e3, rng.normal(size=3)]
        u = rng.normal(size=3) * 1e-3
        got = np.asarray(tv.f(x, u, p)).ravel()
        want = np.asarray(cw.f(x, u, n)).ravel()
        accel_scale = n * n * np.linalg.norm(x[0:3]) + n * np.linalg.norm(x[3:6]) + 1e-3
        assert np.array_equal(got[0:3], want[0:3])
        # 1e-12: the ephemeris' radius error (~2e-13) enters n^2 three times over
        assert np.abs(got[3:6] - want[3:6]).max() <= 1e-12 * accel_scale, t
    # discriminate: an orbit with e = 1e-3 is not CW with its mean motion
    p_ell = rm.reference_parameters("linear", field, circular_ephemeris(field, e=1e-3))(900.0)
    x = np.r_[1e3, -500.0, 300.0, 0.1, 0.2, -0.1]
    diff = np.asarray(tv.f(x, np.zeros(3), p_ell) - cw.f(x, np.zeros(3), n)).ravel()
    assert np.abs(diff[3:6]).max() > 1e-4 * (n * n * 1e3)


@pytest.mark.parametrize("model_name", ["linear", "nonlinear"])
def test_tv_equals_augmented_rows_at_the_same_target_state(fields, model_name):
    # EGM96 is not axisymmetric, so the Greenwich-angle slot of p really matters.
    field = fields["egm96"]
    tv = rm.reference_parameter_model(model_name, field)
    aug = rm.augmented_model(model_name, field)
    x0 = state_from_elements(6.9e6, 0.01, 0.9, 0.3, 0.2, 0.1, field.mu)
    p = rm.reference_parameters("nonlinear", field, Ephemeris(field, x0))(600.0)
    p_tv = rm.reference_parameters(model_name, field, Ephemeris(field, x0))(600.0)
    target = {name: rm.reference_parameter_model("nonlinear", field).get(name, p=p)
              for name in ("r_tgt_eci", "v_tgt_eci", "greenwich_angle")}
    assert target["greenwich_angle"][0] == pytest.approx(600.0 * OMEGA_EARTH, rel=1e-12)
    x_rel = np.array([800.0, -300.0, 500.0, 0.1, -0.2, 0.3])
    u = np.array([1e-4, 2e-4, -1e-4])
    x_aug = aug.pack("x", {"r_ct_lvlh": x_rel[0:3], "v_ct_lvlh": x_rel[3:6], **target})
    want = np.asarray(aug.f(x_aug, u, np.zeros(0))).ravel()
    rows = np.arange(aug.nx)
    rel_rows = np.r_[rows[aug.slice("r_ct_lvlh")], rows[aug.slice("v_ct_lvlh")]]
    got = np.asarray(tv.f(x_rel, u, p_tv)).ravel()
    assert np.array_equal(got[0:3], want[rel_rows][0:3])
    # 1e-14 of |accel|: the same operations in two SX graphs (rounding order may differ)
    accel = want[rel_rows][3:6]
    assert np.abs(got[3:6] - accel).max() <= 1e-14 * np.abs(accel).max()
    if model_name == "nonlinear":  # the Greenwich slot is read: zeroing it changes the answer
        q = p_tv.copy()
        q[tv.slice("greenwich_angle")] = 0.0
        moved = np.asarray(tv.f(x_rel, u, q)).ravel()
        # the tesseral terms turned back by 0.044 rad move the relative gravity by ~7e-6
        assert np.abs(moved - got)[3:6].max() > 1e-6 * np.abs(got[3:6]).max()


def test_bad_model_and_mismatched_ephemeris_raise_input_error(fields):
    with pytest.raises(InputError, match="'linear' or 'nonlinear'"):
        rm.reference_parameter_model("cw", fields["j2"])
    with pytest.raises(InputError, match="'linear' or 'nonlinear'"):
        rm.augmented_model("exact", fields["j2"])
    eph = Ephemeris(fields["j2"], state_from_elements(A_LEO, 0, 0.9, 0, 0, 0, fields["j2"].mu))
    with pytest.raises(InputError, match="propagated in field 'j2'"):
        rm.reference_parameters("linear", fields["point_mass"], eph)


# --------------------------------------------------------------------------------------------
# Helpers of rvd.modeling
# --------------------------------------------------------------------------------------------


def test_units_text_and_rate_unit():
    cw = rm.cw_model()
    assert cw.units_text("x") == "m (0:3), m/s (3:6)"
    assert cw.units_text("x", rate=True) == "m/s (0:3), m/s^2 (3:6)"
    assert cw.units_text("u") == "m/s^2" and cw.units_text("p") == "rad/s"
    aug = rm.augmented_model("linear", gravity.load_field("point_mass"))
    assert aug.units_text("x") == "m (0:3), m/s (3:6), m (6:9), m/s (9:12), rad (12)"
    assert aug.units_text("p") == "(empty)"
    assert [rate_unit(u) for u in ("m", "m/s", "rad/s^2", "1")] == ["m/s", "m/s^2", "rad/s^3",
                                                                     "1/s"]
    same = (vector_block("a", "m"), vector_block("b", "m"))
    assert units_text(same) == "m"  # adjacent equal units merge


def test_pack_checks_names_and_sizes():
    cw = rm.cw_model()
    x = cw.pack("x", {"v_ct_lvlh": [4, 5, 6], "r_ct_lvlh": [1, 2, 3]})
    assert x.tolist() == [1, 2, 3, 4, 5, 6]
    with pytest.raises(InputError, match="'v_ct_lvlh' not given"):
        cw.pack("x", {"r_ct_lvlh": [1, 2, 3]})
    with pytest.raises(InputError, match="3 components, got 2"):
        cw.pack("x", {"r_ct_lvlh": [1, 2], "v_ct_lvlh": [4, 5, 6]})
    with pytest.raises(InputError, match="x: no block"):
        cw.pack("x", {"r_ct_lvlh": [1, 2, 3], "v_ct_lvlh": [4, 5, 6], "n": 1})
