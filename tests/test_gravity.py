"""Gravity fields and Px against independent truths: closed forms, a second algorithm
(Montenbruck-Gill explicit sums in rvd.gravity_numpy), Henderson's hand partials, central
differences and published values."""

import casadi as ca
import numpy as np
import pytest

from rvd import frames, gravity
from rvd import gravity_numpy as gn

RNG = np.random.default_rng(20261214)
FIELDS = [("point_mass", None, None), ("j2", None, None), ("egm96", 2, 0), ("egm96", 4, 4),
          ("egm96", 8, 8), ("egm96", 12, 12), ("egm96", 7, 3)]


def random_positions(count=12, r_min=6.6e6, r_max=4.2e7):
    dirs = RNG.normal(size=(count, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    radii = RNG.uniform(r_min, r_max, size=count)
    poles = [np.array([0.0, 0.0, 7.0e6]), np.array([0.0, 0.0, -6.9e6])]
    return [*list(dirs * radii[:, None]), *poles]


POSITIONS = random_positions()


@pytest.fixture(scope="module", params=FIELDS, ids=lambda p: f"{p[0]}-{p[1]}x{p[2]}")
def field(request):
    return gravity.load_field(*request.param)


def test_point_mass_matches_b1_and_gradient_of_potential():
    pm = gravity.load_field("point_mass")
    for r in POSITIONS:
        g = pm.acceleration(r)
        assert np.allclose(g, -pm.mu * r / np.linalg.norm(r) ** 3, rtol=1e-15, atol=0)
        # central difference of the potential, step 1 m: truncation ~ (1 m / r)^2 ~ 1e-13
        fd = np.array([(pm.potential(r + e) - pm.potential(r - e)) / 2 for e in np.eye(3)])
        assert np.allclose(fd, g, rtol=0, atol=1e-8 * np.linalg.norm(g))


def test_j2_constant_is_egm96_value_not_the_seed_misprint():
    j2 = gravity.load_field("j2")
    # EGM96 (Lemoine et al. 1998): J2 = -sqrt(5) Cbar_20 = 1.0826266836e-3. The seed prints
    # -1.0826271e-2, wrong in sign and magnitude (digest, Appendix B correction).
    assert j2.j2 == pytest.approx(1.0826266836e-3, rel=1e-10)


def test_j2_sign_oblate_earth_pulls_harder_at_equator():
    # Oblateness adds mass at the equator: radial gravity on the equator is stronger than the
    # point mass by 3/2 J2 mu/r^2 (R/r)^2; over the pole weaker by 3 J2 mu/r^2 (R/r)^2. A J2
    # with the seed's sign (or magnitude) fails both.
    j2, pm = gravity.load_field("j2"), gravity.load_field("point_mass")
    r = 7.0e6
    scale = j2.mu / r**2 * j2.j2 * (j2.radius / r) ** 2
    eq = np.array([r, 0, 0])
    pole = np.array([0, 0, r])
    assert -(j2.acceleration(eq) - pm.acceleration(eq))[0] == pytest.approx(1.5 * scale, rel=1e-12)
    assert (j2.acceleration(pole) - pm.acceleration(pole))[2] == pytest.approx(3 * scale, rel=1e-12)


@pytest.mark.parametrize("r", POSITIONS[:6])
def test_degree2_zonal_harmonics_equal_j2_closed_form(r):
    j2 = gravity.load_field("j2")
    sh20 = gravity.load_field("egm96", degree=2, order=0)
    g_closed = j2.acceleration(r)
    # 1e-14: the two differ only in round-off of a few dozen flops on O(1) numbers
    assert np.linalg.norm(sh20.acceleration(r) - g_closed) <= 1e-14 * np.linalg.norm(g_closed)
    # and the numpy closed form, written independently
    assert np.allclose(gn.j2_acceleration(r, j2.mu, j2.j2, j2.radius), g_closed, rtol=1e-14)


@pytest.mark.parametrize(("degree", "order"), [(2, 0), (4, 4), (8, 8), (12, 12), (7, 3)])
def test_harmonics_match_montenbruck_gill_explicit_sums(degree, order):
    field = gravity.load_field("egm96", degree, order)
    ref = gn.HarmonicField(field.mu, field.radius, field.C, field.S, field.degree, field.order)
    for r in POSITIONS:
        g = field.acceleration(r)
        # 1e-13: different recursions (normalized potential + AD vs unnormalized explicit sums)
        # agree to round-off; the non-central part is 1e-3 of |g|, so this is 1e-10 of it
        assert np.linalg.norm(g - ref.acceleration(r)) <= 1e-13 * np.linalg.norm(g)


def test_no_singularity_at_the_poles():
    e = gravity.load_field("egm96")
    pole = np.array([0.0, 0.0, 7.0e6])
    g_pole = e.acceleration(pole)
    near = e.acceleration(pole + np.array([1e-3, -1e-3, 0]))
    assert np.all(np.isfinite(g_pole)) and np.all(np.isfinite(e.px_ecef(pole)))
    # |dG/dX| ~ 2 mu/r^3 ~ 2.3e-6 /s^2, so a 1.4 mm move changes G by ~3e-9 m/s^2
    assert np.allclose(g_pole, near, rtol=0, atol=1e-8)


def test_published_surface_gravitation_at_equator():
    # Normal gravity on the equator gamma_e = 9.7803253359 m/s^2 (WGS-84, NIMA TR8350.2)
    # includes the centrifugal term omega^2 a = 0.0339 m/s^2, so gravitation is ~9.8142 m/s^2;
    # anomalies of degree <= 12 stay well below 2e-3 m/s^2.
    e = gravity.load_field("egm96")
    g = np.linalg.norm(e.acceleration([e.radius, 0.0, 0.0]))
    assert g == pytest.approx(9.7803253359 + 7.292115e-5**2 * 6378137.0, abs=2e-3)


def test_px_symmetric_and_traceless(field):
    for r in POSITIONS:
        P = field.px_ecef(r)
        scale = np.abs(P).max()
        # Px is the Hessian of a harmonic potential: symmetric, and Laplace gives trace 0.
        # 1e-12 relative: round-off only.
        assert np.abs(P - P.T).max() <= 1e-12 * scale
        assert abs(np.trace(P)) <= 1e-12 * scale


def test_symmetry_and_trace_tests_catch_a_non_conservative_field():
    # The deliberately wrong variant: phi_z written with the x-y factor (1 - 5 z^2/R^2).
    # Its Jacobian is neither symmetric nor traceless, so the test above would fail on it.
    j2 = gravity.load_field("j2")
    r = ca.SX.sym("r", 3)
    rr = ca.sumsqr(r)
    c = 1.5 * j2.j2 * j2.radius**2 / rr
    phi = c * (1 - 5 * r[2] ** 2 / rr)
    g_wrong = -j2.mu / rr**1.5 * (1 + phi) * r
    P = np.asarray(ca.Function("P", [r], [ca.jacobian(g_wrong, r)])(POSITIONS[0]))
    scale = np.abs(P).max()
    assert np.abs(P - P.T).max() > 1e-6 * scale or abs(np.trace(P)) > 1e-6 * scale


def _numpy_acceleration(field):
    """The independent numpy acceleration of a field (closed form or explicit sums)."""
    if field.kind == "j2":
        return lambda r: gn.j2_acceleration(r, field.mu, field.j2, field.radius)
    ref = gn.HarmonicField(field.mu, field.radius, field.C, field.S, field.degree, field.order)
    return ref.acceleration


def test_automatic_px_equals_central_differences(field):
    accel = _numpy_acceleration(field)
    for r in POSITIONS:
        P = field.px_ecef(r)
        # step 10 m: truncation ~ h^2 |d3G| ~ 1e-8 relative; round-off ~ 1e-16 |G| / h
        P_fd = np.column_stack([(accel(r + 10 * e) - accel(r - 10 * e)) / 20 for e in np.eye(3)])
        assert np.abs(P - P_fd).max() <= 1e-7 * np.abs(P).max()


def test_automatic_px_equals_henderson_c3_c11_for_j2():
    j2 = gravity.load_field("j2")
    for r in POSITIONS:
        P = j2.px_ecef(r)
        P_h = gn.j2_px_henderson(r, j2.mu, j2.j2, j2.radius)
        assert np.abs(P - P_h).max() <= 1e-13 * np.abs(P).max()


def _reference_state(radius=6778e3, inc_deg=51.6, u=0.7, mu=3.986004418e14):
    inc = np.radians(inc_deg)
    v = np.sqrt(mu / radius)
    r = radius * np.array([np.cos(u), np.sin(u) * np.cos(inc), np.sin(u) * np.sin(inc)])
    vv = v * np.array([-np.sin(u), np.cos(u) * np.cos(inc), np.cos(u) * np.sin(inc)])
    return r, vv


def test_px_lvlh_point_mass_is_henderson_c2_at_the_origin():
    pm = gravity.load_field("point_mass")
    r, v = _reference_state()
    P = gravity.px_lvlh(pm, r, v)
    expected = -pm.mu / np.linalg.norm(r) ** 3 * np.diag([1.0, 1.0, -2.0])  # (C.2) = (2.17)
    assert np.allclose(P, expected, rtol=0, atol=1e-13 * np.abs(expected).max())


def test_px_lvlh_j2_equals_henderson_c3_c12_in_lvlh():
    j2 = gravity.load_field("j2")
    r, v = _reference_state()
    a_o = np.asarray(frames.C_eci_from_lvlh(r, v))
    P = gravity.px_lvlh(j2, r, v)
    P_h = gn.j2_px_henderson(np.zeros(3), j2.mu, j2.j2, j2.radius, a_o=a_o, r_o=r)  # (C.12)
    assert np.abs(P - P_h).max() <= 1e-13 * np.abs(P).max()
    # the similarity transform the other way round (a_o P a_o^T) is a different matrix
    P_wrong = a_o @ j2.px_ecef(r) @ a_o.T
    assert np.abs(P_wrong - P_h).max() > 1e-3 * np.abs(P).max()


def test_px_lvlh_uses_greenwich_angle_for_tesseral_fields():
    e = gravity.load_field("egm96", 8, 8)
    r, v = _reference_state()
    theta = 1.234
    ref = gn.HarmonicField(e.mu, e.radius, e.C, e.S, 8, 8)
    Ce = np.asarray(frames.C_ecef_from_eci(theta))
    a_o = np.asarray(frames.C_eci_from_lvlh(r, v))
    expected = a_o.T @ Ce.T @ ref.px(Ce @ r, step=10.0) @ Ce @ a_o
    P = gravity.px_lvlh(e, r, v, greenwich_angle_rad=theta)
    assert np.abs(P - expected).max() <= 1e-7 * np.abs(P).max()
    # at another Greenwich angle the tesseral part differs by more than that
    P0 = gravity.px_lvlh(e, r, v, greenwich_angle_rad=0.0)
    assert np.abs(P0 - expected).max() > 1e-6 * np.abs(P).max()


def test_functions_are_named_for_c():
    e = gravity.load_field("egm96", 4, 4)
    f = e.px_function()
    assert f.name() == "rvd_gravity_egm96_4x4_px"
    assert f.name_in() == ["r_ecef"] and f.name_out() == ["g_ecef", "px_ecef"]
    # callable on MX symbols (for NLPs) as well as numbers
    r = ca.MX.sym("r", 3)
    assert e.acceleration_expr(r).shape == (3, 1)


def test_load_from_toml_and_icgem_paths(tmp_path):
    e = gravity.load_field("egm96", 4, 4)
    lines = ["begin_of_head", "modelname test4", "earth_gravity_constant 3.986004418e14",
             "radius 6378136.3", "max_degree 4", "norm fully_normalized", "end_of_head"]
    for n in range(2, 5):
        for m in range(n + 1):
            lines.append(f"gfc {n} {m} {e.C[n, m]:.15e} {e.S[n, m]:.15e} 0 0")
    path = tmp_path / "test4.gfc"
    path.write_text("\n".join(lines) + "\n")
    g = gravity.load_field(str(path))
    r = POSITIONS[1]
    assert np.allclose(g.acceleration(r), e.acceleration(r), rtol=1e-15)
    toml_path = gravity.models_dir() / "gravity" / "egm96.toml"
    assert gravity.load_field(str(toml_path), 4, 4).acceleration(r) == pytest.approx(
        e.acceleration(r), rel=1e-15)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: gravity.load_field("egm2008"), "unknown gravity field 'egm2008'"),
        (lambda: gravity.load_field("egm96", degree=13), "degree 13 is above"),
        (lambda: gravity.load_field("egm96", degree=4, order=5), "order 5 must not exceed"),
        (lambda: gravity.load_field("egm96", degree=-1), "degree must be a non-negative"),
        (lambda: gravity.load_field("j2", degree=4), "degree/order apply"),
        (lambda: gravity.load_field("/nonexistent/file.toml"), "does not exist"),
        (lambda: gravity.load_field("j2").acceleration([np.nan, 0, 7e6]), "must be finite"),
        (lambda: gravity.load_field("j2").acceleration([np.inf, 0, 7e6]), "must be finite"),
        (lambda: gravity.load_field("j2").acceleration([6.0e6, 0, 0]), "below the surface"),
        (lambda: gravity.load_field("egm96").acceleration([0, 0, 6.35e6]), "below the surface"),
        (lambda: gravity.load_field("j2").acceleration([7e6, 0]), r"shape \(3,\)"),
        (lambda: gravity.px_lvlh(gravity.load_field("j2"), [7e6, 0, 0], [7e3, 0, 0]),
         "parallel"),
        (lambda: gravity.px_lvlh(gravity.load_field("j2"), [6e6, 0, 0], [0, 7e3, 0]),
         "below the surface"),
    ],
)
def test_bad_input_is_a_clear_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_malformed_coefficient_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('gm_m3_s2 = 3.9e14\nradius_m = 6.4e6\nmax_degree = 2\ncoefficents = []\n')
    with pytest.raises(ValueError, match="unknown key"):
        gravity.load_field(str(bad))
    worse = tmp_path / "worse.toml"
    worse.write_text("gm_m3_s2 = = 3\n")
    with pytest.raises(ValueError, match="malformed TOML"):
        gravity.load_field(str(worse))
