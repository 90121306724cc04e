"""Tests for rvd.approach.dense: the dense re-flight of a plan and the margins between nodes.

Truths used: the Clohessy-Wiltshire closed-form transition matrix (tests/references.py) for a
zero-thrust flight on the exact nonlinear model, with its error falling as range^2; an
independent node-to-node CVODES propagation; the closed-form cubic (quadratic) of a free point
mass under a linear (piecewise-constant) acceleration; straight-line and parabolic paths whose
closest approach to a keep-out sphere and exit from a cone are known in closed form; a
brute-force minimisation of the distance to an ellipsoid over its surface, and |p - c| - R for
a sphere.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from references import cw_stm_closed_form
from scipy.optimize import minimize

from rvd import gravity
from rvd.approach.constraints import (
    ApproachCone,
    KeepOutEllipsoid,
    KeepOutSphere,
    PlumeImpingement,
)
from rvd.approach.dense import dense_margins, distance_to_ellipsoid, fly_dense
from rvd.dynamics import relative_motion as rm
from rvd.integrators import propagate
from rvd.orbit import mean_motion, state_from_elements

# Test-problem numbers (not library constants)
R_ORBIT = 6778.137e3  # [m] circular target orbit radius (400 km LEO)


def free_point_mass() -> ca.Function:
    """x = (r, v), u = a: r' = v, v' = a (no gravity), p empty."""
    x = ca.SX.sym("x", 6)
    u = ca.SX.sym("a_cmd_lvlh", 3)
    p = ca.SX.sym("p", 0)
    return ca.Function("free_point_mass", [x, u, p], [ca.vertcat(x[3:6], u)],
                       ["x", "u", "p"], ["xdot"])


# --------------------------------------------------------------------------------------------
# fly_dense
# --------------------------------------------------------------------------------------------


def _cw_case(scale: float):
    field = gravity.load_field("point_mass")
    f = rm.augmented_function("nonlinear", field)
    x_tgt = state_from_elements(R_ORBIT, 0.0, math.radians(51.6), 0.4, 0.0, 0.7, field.mu)
    x_rel0 = scale * np.array([-80.0, 20.0, 50.0, 0.05, -0.02, 0.03])  # ~100 m, ~6 cm/s
    t_nodes = np.linspace(0.0, 1000.0, 11)
    x0 = np.r_[x_rel0, x_tgt, 0.0]
    traj = fly_dense(f, x0, t_nodes, np.zeros((10, 3)), "zoh")
    n = mean_motion(R_ORBIT, field.mu)
    cw = np.array([cw_stm_closed_form(n, tk) @ x_rel0 for tk in traj.t_s])
    return f, x0, t_nodes, traj, cw, n


def test_fly_dense_zero_thrust_matches_cw_closed_form_to_linearization_error():
    f, x0, t_nodes, traj, cw, n = _cw_case(1.0)
    m = 50
    assert traj.x.shape == (10 * (m + 1) + 1, 13)
    assert np.array_equal(traj.t_s[traj.node_rows], t_nodes)
    assert np.all(np.diff(traj.t_s) > 0)
    err = np.abs(traj.r_ct_lvlh - cw[:, 0:3]).max()
    rho = np.linalg.norm(traj.r_ct_lvlh, axis=1).max()
    # CW drops the second-order gravity term, |da| <~ 3 n^2 rho^2 / r; over t it moves the
    # position by <~ da t^2 / 2 (bound taken without the 1/2, for the CW coupling over n t ~ 1)
    bound = 3 * n**2 * rho**2 * t_nodes[-1] ** 2 / R_ORBIT
    assert err <= bound, (err, bound)
    # the residual is the physics, not the integrator: it scales as range^2
    *_, traj_half, cw_half, _ = _cw_case(0.5)
    err_half = np.abs(traj_half.r_ct_lvlh - cw_half[:, 0:3]).max()
    assert 3.6 <= err / err_half <= 4.4, err / err_half
    # discriminates: the same states labelled one dense step late miss by ~0.4 m >> bound
    late = np.array([cw_stm_closed_form(n, tk + traj.t_s[1]) @ x0[0:6] for tk in traj.t_s])
    assert np.abs(traj.r_ct_lvlh - late[:, 0:3]).max() > 10 * bound


def test_fly_dense_nodes_equal_an_independent_node_to_node_propagation():
    f, x0, t_nodes, traj, _, _ = _cw_case(1.0)
    ref = propagate(f, x0, t_nodes, u=np.zeros(3), rtol=1e-10, atol=1e-9)
    nodes = traj.x[traj.node_rows]
    for sl in (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 13)):
        scale = np.linalg.norm(ref[:, sl], axis=1).max()
        # both CVODES at rtol 1e-10: they differ only by their step sequences (~rtol), and
        # verify's terminal state is to be reproduced to ~1e-9 relative
        assert np.abs(nodes[:, sl] - ref[:, sl]).max() <= 1e-9 * scale
    # discriminates: the rows just before the nodes are ~2 s (~0.1 m) off
    before = traj.x[traj.node_rows[1:] - 1, 0:3]
    assert np.abs(before - ref[1:, 0:3]).max() > 1e-3


def _cubic_reference(t_nodes, accel, x0, t_query, interpolation):
    """Closed-form r, v, a of a free point mass, chained interval by interval."""
    r, v = x0[0:3].astype(float), x0[3:6].astype(float)
    out = np.empty((t_query.size, 9))
    k_of = np.clip(np.searchsorted(t_nodes, t_query, side="right") - 1, 0, t_nodes.size - 2)
    starts = [(r.copy(), v.copy())]
    for k in range(t_nodes.size - 1):
        h = t_nodes[k + 1] - t_nodes[k]
        a0 = accel[k]
        jerk = (accel[k + 1] - accel[k]) / h if interpolation == "linear" else np.zeros(3)
        r = r + v * h + a0 * h**2 / 2 + jerk * h**3 / 6
        v = v + a0 * h + jerk * h**2 / 2
        starts.append((r.copy(), v.copy()))
    for i, (tq, k) in enumerate(zip(t_query, k_of, strict=True)):
        h = t_nodes[k + 1] - t_nodes[k]
        s = tq - t_nodes[k]
        a0 = accel[k]
        jerk = (accel[k + 1] - accel[k]) / h if interpolation == "linear" else np.zeros(3)
        rk, vk = starts[k]
        out[i, 0:3] = rk + vk * s + a0 * s**2 / 2 + jerk * s**3 / 6
        out[i, 3:6] = vk + a0 * s + jerk * s**2 / 2
        out[i, 6:9] = a0 + jerk * s
    return out


@pytest.mark.parametrize("interpolation", ["linear", "zoh"])
def test_fly_dense_free_point_mass_gives_the_closed_form_polynomial(interpolation):
    f = free_point_mass()
    t_nodes = np.array([0.0, 7.0, 10.0, 21.5, 30.0])  # unequal intervals
    rows = 5 if interpolation == "linear" else 4
    accel = np.random.default_rng(3).uniform(-0.05, 0.05, (rows, 3))
    x0 = np.array([5.0, -3.0, 2.0, 0.2, 0.1, -0.3])
    traj = fly_dense(f, x0, t_nodes, accel, interpolation, points_per_interval=20,
                     rtol=1e-12, atol=1e-12)
    accel_full = accel if interpolation == "linear" else np.vstack([accel, accel[-1:]])
    ref = _cubic_reference(t_nodes, accel_full, x0, traj.t_s, interpolation)
    # CVODES at rtol = atol = 1e-12 (local error control; at the default atol 1e-9 its
    # start-up steps leave ~4e-9 m): global error ~1e-11 on states of ~10 m, 1e-9 with margin
    assert np.abs(traj.x - ref[:, 0:6]).max() <= 1e-9
    # the applied acceleration is the interpolated (held) one, exactly
    assert np.abs(traj.a_cmd_lvlh - ref[:, 6:9]).max() <= 1e-15
    # discriminates: the other interpolation of the same rows misses by >> 1e-9
    other = "zoh" if interpolation == "linear" else "linear"
    accel_other = accel[:-1] if other == "zoh" else np.vstack([accel, accel[-1:]])
    traj_other = fly_dense(f, x0, t_nodes, accel_other, other, points_per_interval=20)
    assert np.abs(traj_other.x - ref[:, 0:6]).max() > 1e-3


def test_fly_dense_rejects_wrongly_shaped_controls():
    with pytest.raises(ValueError, match="accel must have shape"):
        fly_dense(free_point_mass(), np.zeros(6), np.array([0.0, 1.0]), np.zeros((1, 3)),
                  "linear")


# --------------------------------------------------------------------------------------------
# dense_margins
# --------------------------------------------------------------------------------------------

SPHERE_R = 10.0  # [m]
SPHERE_C = np.array([5.0, -3.0, 2.0])
SPEED = 3.0  # [m/s] along x
T_CLOSEST = 15.0  # [s], between the nodes at 10 and 20 s


def _chord(points_per_interval: int):
    """Constant-velocity line passing 0.9 R from the sphere's centre at t = 15 s."""
    t_nodes = np.array([0.0, 10.0, 20.0, 30.0])
    r0 = SPHERE_C + np.array([-SPEED * T_CLOSEST, 0.9 * SPHERE_R, 0.0])
    x0 = np.r_[r0, SPEED, 0.0, 0.0]
    return fly_dense(free_point_mass(), x0, t_nodes, np.zeros((3, 3)), "zoh",
                     points_per_interval)


def _sphere_margin_closed_form(t):
    along = SPEED * (np.asarray(t) - T_CLOSEST)
    return np.sqrt(along**2 + (0.9 * SPHERE_R) ** 2) - SPHERE_R


def test_dense_margins_catch_a_chord_through_a_keep_out_sphere():
    sphere = KeepOutSphere(index=0, center_m=tuple(SPHERE_C), radius_m=SPHERE_R)
    traj = _chord(50)
    out = dense_margins([sphere], traj, horizon_s=30.0)[sphere.label]
    # the nodes are all outside
    assert np.all(_sphere_margin_closed_form(traj.t_s[traj.node_rows]) > 7.0)
    expected_grid_min = _sphere_margin_closed_form(traj.t_s).min()
    # the straight line is flown to round-off: the margin at the dense points is the closed form
    assert out["min_margin"] == pytest.approx(expected_grid_min, abs=1e-9)
    # and the closest approach, 0.9 R - R, to the grid resolution: the nearest dense point
    # is at most half a step (SPEED * dt / 2) along the line from it
    dt = 10.0 / 51
    resolution = (SPEED * dt / 2) ** 2 / (2 * 0.9 * SPHERE_R)
    assert -0.1 * SPHERE_R <= out["min_margin"] <= -0.1 * SPHERE_R + resolution
    assert abs(out["at_time_s"] - T_CLOSEST) <= dt / 2 + 1e-12
    assert out["satisfied"] is False
    assert out["unit"] == "m" and out["points"] == traj.t_s.size
    # an odd grid (49 points) samples the closest approach itself
    assert dense_margins([sphere], _chord(49), 30.0)[sphere.label]["min_margin"] == \
        pytest.approx(-0.1 * SPHERE_R, abs=1e-9)
    # the wrong variant, nodes only, misses it
    nodes_only = dense_margins([sphere], _chord(0), 30.0)[sphere.label]
    assert nodes_only["satisfied"] is True
    assert nodes_only["min_margin"] == pytest.approx(math.hypot(15.0, 9.0) - 10.0, abs=1e-9)


def test_dense_margins_catch_an_arc_leaving_an_approach_cone():
    # parabola y = v0 t - a t^2 / 2 at x = 100 m: on the cone's axis at both nodes, 30 m off
    # it at mid-interval (tan 16.7 deg > tan 10 deg)
    T, y_max, x_hold = 20.0, 30.0, 100.0
    a_y = 8 * y_max / T**2
    x0 = np.array([x_hold, 0.0, 0.0, 0.0, a_y * T / 2, 0.0])
    half_angle = math.radians(10.0)
    cone = ApproachCone(index=1, apex_m=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0),
                        half_angle_rad=half_angle)

    def margin_closed_form(t):
        y = a_y * T / 2 * t - a_y * t**2 / 2
        return x_hold - math.cos(half_angle) * np.sqrt(x_hold**2 + y**2)

    f = free_point_mass()
    traj = fly_dense(f, x0, np.array([0.0, T]), np.array([[0.0, -a_y, 0.0]]), "zoh")
    out = dense_margins([cone], traj, T)[cone.label]
    assert np.all(margin_closed_form(traj.t_s[traj.node_rows]) > 1.0)
    # a quadratic flown by CVODES to round-off
    assert out["min_margin"] == pytest.approx(margin_closed_form(traj.t_s).min(), abs=1e-9)
    worst = margin_closed_form(T / 2)  # -2.82 m
    # grid resolution: m'' (T/2) (dt/2)^2 / 2 with m'' = cos(alpha) y a_y / |r| there
    dt = T / 51
    curvature = math.cos(half_angle) * y_max * a_y / math.hypot(x_hold, y_max)
    assert worst <= out["min_margin"] <= worst + curvature * (dt / 2) ** 2  # (1/2 as margin)
    assert out["satisfied"] is False
    nodes_only = fly_dense(f, x0, np.array([0.0, T]), np.array([[0.0, -a_y, 0.0]]), "zoh", 0)
    assert dense_margins([cone], nodes_only, T)[cone.label]["satisfied"] is True


def test_dense_margins_respect_windows_and_plume_range():
    traj = _chord(50)
    t = traj.t_s
    early = KeepOutSphere(index=0, center_m=tuple(SPHERE_C), radius_m=SPHERE_R, to_time_s=12.0)
    late = KeepOutSphere(index=1, center_m=tuple(SPHERE_C), radius_m=SPHERE_R,
                         from_time_s=40.0)
    plume = PlumeImpingement(index=2, range_m=20.0, half_angle_rad=math.radians(30.0),
                             point_m=tuple(SPHERE_C))
    out = dense_margins([early, late, plume], traj, horizon_s=30.0)
    e = out[early.label]
    assert e["points"] == int(np.sum(t <= 12.0)) and e["satisfied"] is True
    assert e["min_margin"] == pytest.approx(_sphere_margin_closed_form(t[t <= 12.0]).min(),
                                            abs=1e-9)
    lt = out[late.label]  # window never reached: nothing checked, vacuously satisfied
    assert lt["points"] == 0 and lt["min_margin"] == math.inf and lt["satisfied"] is True
    assert math.isnan(lt["at_time_s"])
    p = out[plume.label]
    # inside 20 m of the point: |along| <= sqrt(20^2 - 9^2), closed form
    n_inside = int(np.sum(np.abs(SPEED * (t - T_CLOSEST)) <= math.sqrt(20.0**2 - 9.0**2)))
    assert p["points"] == n_inside and 0 < n_inside < t.size
    assert p["unit"] == "m/s^2" and p["min_margin"] == 0.0  # zero thrust: margin exactly 0


def test_dense_margins_flag_a_plume_violation_only_inside_the_range():
    # thrust +y (exhaust -y) while 9 m on the +y side of the point: exhaust aimed at it
    traj = _chord(50)
    thrusting = type(traj)(t_s=traj.t_s, x=traj.x,
                           a_cmd_lvlh=np.tile([0.0, 1e-3, 0.0], (traj.t_s.size, 1)),
                           node_rows=traj.node_rows)
    plume = PlumeImpingement(index=0, range_m=20.0, half_angle_rad=math.radians(30.0),
                             point_m=tuple(SPHERE_C))
    out = dense_margins([plume], thrusting, 30.0)[plume.label]
    # margin = cos(alpha) |a| - a.(r - p)/|r - p| = |a| (cos(alpha) - 9 / |r - p|) in closed
    # form, smallest at the dense point nearest the closest approach (-1.3e-4 m/s^2)
    along = SPEED * (traj.t_s - T_CLOSEST)
    dist = np.hypot(along, 9.0)
    closed = 1e-3 * (math.cos(math.radians(30.0)) - 9.0 / dist[dist <= 20.0])
    assert out["min_margin"] == pytest.approx(closed.min(), abs=1e-12)  # 1e-9 of |a|
    assert out["satisfied"] is False
    # the same thrust with a range (8 m) the path never enters: nothing to check
    far = PlumeImpingement(index=0, range_m=8.0, half_angle_rad=math.radians(30.0),
                           point_m=tuple(SPHERE_C))
    assert dense_margins([far], thrusting, 30.0)[far.label]["points"] == 0


# --------------------------------------------------------------------------------------------
# distance_to_ellipsoid
# --------------------------------------------------------------------------------------------

ELL_C = np.array([3.0, -2.0, 5.0])
ELL_A = np.array([7.0, 4.0, 12.0])  # deliberately unsorted


def _brute_force_distance(p, center, semi_axes):
    """min over the surface x(u) = c + a * u / |u|, u in R^3 (no pole singularity), BFGS
    from the 8 best of 4000 quasi-uniform directions."""
    k = np.arange(4000) + 0.5
    phi = np.arccos(1 - 2 * k / 4000)
    theta = math.pi * (1 + 5**0.5) * k
    dirs = np.c_[np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)]

    def dist2(u):
        x = center + semi_axes * u / np.linalg.norm(u)
        return float(np.sum((p - x) ** 2))

    d2 = np.sum((p - (center + semi_axes * dirs)) ** 2, axis=1)
    best = math.inf
    for i in np.argsort(d2)[:8]:
        res = minimize(dist2, dirs[i], method="BFGS", options={"gtol": 1e-14})
        best = min(best, res.fun, d2[i])
    return math.sqrt(best)


def _ellipsoid_test_points():
    rng = np.random.default_rng(7)
    dirs = rng.standard_normal((12, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    surface = ELL_C + ELL_A * dirs
    outside = ELL_C + (surface - ELL_C) * rng.uniform(1.05, 3.0, (12, 1))
    inside = ELL_C + (surface - ELL_C) * rng.uniform(0.05, 0.95, (12, 1))
    special = ELL_C + np.array([
        [0.0, 0.0, 0.0],            # the centre: nearest is the shortest semi-axis (4 m)
        [0.0, 9.0, 0.0],            # on the shortest axis, outside
        [20.0, 0.0, 0.0],           # on the middle axis, outside
        [1.0, 0.0, 0.0],            # on the middle axis, inside
        [0.0, 0.0, -2.0],           # on the longest axis, inside
        [2.0, 0.0, 3.0],            # plane of the two longest axes, inside: nearest off-plane
        [9.0, 0.0, 14.0],           # that plane, outside
        [0.0, 1.0, 15.0],           # plane of the shortest and longest axes, outside
        [-3.0, -1.0, 0.0],          # plane of the middle and shortest axes, inside
    ])
    return np.vstack([outside, inside, special])


def test_distance_to_ellipsoid_matches_brute_force_surface_minimisation():
    pts = _ellipsoid_test_points()
    got = distance_to_ellipsoid(pts, ELL_C, ELL_A)
    inside = np.sum(((pts - ELL_C) / ELL_A) ** 2, axis=1) < 1
    assert got.shape == (pts.shape[0],)
    assert np.array_equal(got < 0, inside)
    for p, d in zip(pts, got, strict=True):
        ref = _brute_force_distance(p, ELL_C, ELL_A)
        # BFGS on |p - x|^2 finds the minimum to ~1e-14 relative in d^2; 1e-8 m on ~10 m
        assert abs(abs(d) - ref) <= 1e-8, (p, d, ref)
    assert distance_to_ellipsoid(ELL_C, ELL_C, ELL_A) == pytest.approx(-4.0, abs=1e-15)
    # discriminates: the keep-out-ellipsoid margin (a_min (|q| - 1), exact along the shortest
    # axis only) is not the distance; it is off by metres at these points
    scaled = np.array([float(KeepOutEllipsoid(index=0, center_m=tuple(ELL_C),
                                              semi_axes_m=tuple(ELL_A)).margin_function()(
        p, np.zeros(3), np.zeros(3))) for p in pts])
    assert np.abs(scaled - got).max() > 1.0


def test_distance_to_sphere_is_range_minus_radius():
    rng = np.random.default_rng(11)
    center, radius = np.array([1.0, 2.0, -3.0]), 6.5
    pts = center + rng.uniform(-20, 20, (200, 3))
    got = distance_to_ellipsoid(pts, center, np.full(3, radius))
    exact = np.linalg.norm(pts - center, axis=1) - radius
    # bisection to the last bit: a few ulps of the ~20 m range
    assert np.abs(got - exact).max() <= 1e-13 * 20
    assert distance_to_ellipsoid(center + [0.0, 0.0, 2.0], center, np.full(3, radius)) == \
        pytest.approx(-4.5, abs=1e-15)
