r"""Dense check of an approach plan between its nodes, on the verified (CVODES) trajectory.

A transcription enforces path constraints at its collocation points only; between them the
flown path may leave a cone or enter a keep-out zone. This module re-flies the plan's controls
on the exact nonlinear truth model with CVODES, reports the states at ``points_per_interval``
equally spaced points inside every interval (plus the nodes), and evaluates each constraint's
exact margin (:meth:`rvd.approach.constraints.PathConstraint.margin_function`, ``eps = 0``)
on all of them.

* :func:`fly_dense` -> :class:`DenseTrajectory`: one CVODES call per interval, the dense
  points its output grid, so that CVODES is restarted only at the nodes, as in a
  node-to-node flight such as :func:`rvd.approach.solve.verify`'s: the node states agree with
  it to ~1e-10 of each state's norm at ``rtol = 1e-10`` (bit for bit with no dense points).
  Restarting CVODES at every dense point instead, as :func:`rvd.integrators.propagate` on
  the dense grid would, costs ~25x the time and moves the terminal state by ~1e-6 relative.
* :func:`dense_margins`: smallest margin per constraint over its window (and range, for the
  range-gated plume constraint), in the constraint's unit.
* :func:`distance_to_ellipsoid`: the true signed Euclidean distance to an axis-aligned
  ellipsoid (the keep-out-ellipsoid margin is a scaled algebraic form, exact only along the
  shortest axis).

Source: not in the seeds. The distance to an ellipsoid follows D. Eberly, *Distance from a
Point to an Ellipse, an Ellipsoid, or a Hyperellipsoid*, Geometric Tools (2013, rev. 2020),
§2.9 and §3 (robust bisection of the Lagrange-multiplier equation, closed forms on the
coordinate planes).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from rvd.approach.constraints import PathConstraint
from rvd.integrators import check_dynamics, time_scaled_cvodes

# The private helpers keep the dense flight on exactly the recipe of propagate/
# truth_step_function (signature check, Adams-Moulton CVODES), so that its node states are
# those of verify.
from rvd.transcription.grid import CONTROLS

__all__ = ["INTERPOLATIONS", "DenseTrajectory", "dense_margins", "distance_to_ellipsoid",
           "fly_dense"]

#: Control interpolations :func:`fly_dense` accepts (a transcription's ``control``).
INTERPOLATIONS = CONTROLS  # the control parametrizations (rvd.transcription.grid)

_MAX_NUM_STEPS = 100_000
_DENSE_CACHE: OrderedDict[tuple, tuple[ca.Function, ca.Function]] = OrderedDict()
_DENSE_CACHE_SIZE = 16


# --------------------------------------------------------------------------------------------
# Dense flight
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DenseTrajectory:
    """Truth states at the nodes and at equally spaced points inside every interval.

    Attributes:
        t_s: times (n,) [s], strictly increasing; the node times are exactly ``t_nodes``.
        x: truth states (n, nx) (for the augmented relative model: r_ct_lvlh, v_ct_lvlh,
            r_tgt_eci, v_tgt_eci, greenwich_angle).
        a_cmd_lvlh: applied acceleration at each point (n, 3) [m/s^2]. Linear controls: the
            interpolated value. Zero-order hold: the value of the interval the point lies in;
            at a node, the interval that starts there (the last node: the last interval's).
        node_rows: indices (N + 1,) of the rows that are nodes (``t_s[node_rows] == t_nodes``).
    """

    t_s: np.ndarray
    x: np.ndarray
    a_cmd_lvlh: np.ndarray
    node_rows: np.ndarray | None = None

    @property
    def r_ct_lvlh(self) -> np.ndarray:
        """Chaser position relative to the target, LVLH (n, 3) [m] (columns 0-2 of ``x``)."""
        return self.x[:, 0:3]

    @property
    def v_ct_lvlh(self) -> np.ndarray:
        """Chaser velocity relative to the target, rate in LVLH (n, 3) [m/s] (columns 3-5)."""
        return self.x[:, 3:6]


def _linear_control_dynamics(truth: ca.Function) -> ca.Function:
    """Truth dynamics with a control linear in time over one interval: x = (x_truth, s),
    u = (a_start, a_end), p = (p_truth, h), a(s) = a_start + (a_end - a_start) s / h
    (s: time since the interval's start; the form of ``solve._truth_with_linear_control``)."""
    nx, nu, n_p = check_dynamics(truth)
    x = ca.SX.sym("x_truth_s", nx + 1)
    u = ca.SX.sym("a_start_end", 2 * nu)
    p = ca.SX.sym("p_truth_h", n_p + 1)
    h = p[n_p]
    a = u[0:nu] + (u[nu:2 * nu] - u[0:nu]) * x[nx] / h
    xdot = truth(x[0:nx], a, p[0:n_p])
    return ca.Function(f"{truth.name()}_linear_control", [x, u, p], [ca.vertcat(xdot, 1.0)],
                       ["x", "u", "p"], ["xdot"])


def _dense_step_function(f: ca.Function, points_per_interval: int, rtol: float,
                         atol: float) -> ca.Function:
    r"""CVODES over one interval of length ``h``, output at the fractions
    :math:`j/(m+1)`, :math:`j = 1..m+1` (the last column is the interval's end):

    .. math:: \frac{dx}{d\tau} = h\,f(x, u, p),\quad \tau\in[0, 1]

    as :func:`rvd.integrators.truth_step_function`, with an output grid.
    ``(x0, u, p, h) -> x_grid`` (nx, m + 1)."""
    nx, nu, n_p = check_dynamics(f)
    m = int(points_per_interval)
    tout = [j / (m + 1) for j in range(1, m + 1)] + [1.0]
    integ = time_scaled_cvodes(f, tout, rtol, atol, _MAX_NUM_STEPS,
                               f"{f.name()}_cvodes_dense", "fly_dense")
    x0 = ca.MX.sym("x0", nx)
    u = ca.MX.sym("u", nu)
    p = ca.MX.sym("p", n_p)
    h = ca.MX.sym("h")
    xs = integ(x0=x0, p=ca.vertcat(u, p, h))["xf"]
    return ca.Function(f"{f.name()}_cvodes_dense_step", [x0, u, p, h], [xs],
                       ["x0", "u", "p", "h"], ["x_grid"])


def _cached_step(truth: ca.Function, interpolation: str, m: int, rtol: float,
                 atol: float) -> ca.Function:
    key = (truth.name(), id(truth), interpolation, m, float(rtol), float(atol))
    hit = _DENSE_CACHE.get(key)
    if hit is not None and hit[0] is truth:
        _DENSE_CACHE.move_to_end(key)
        return hit[1]
    f = truth if interpolation == "zoh" else _linear_control_dynamics(truth)
    step = _dense_step_function(f, m, rtol, atol)
    _DENSE_CACHE[key] = (truth, step)
    while len(_DENSE_CACHE) > _DENSE_CACHE_SIZE:
        _DENSE_CACHE.popitem(last=False)
    return step


def fly_dense(truth: ca.Function, x0: np.ndarray, t_nodes: np.ndarray, accel: np.ndarray,
              interpolation: str, points_per_interval: int = 50, rtol: float = 1e-10,
              atol: float = 1e-9, p: np.ndarray | None = None) -> DenseTrajectory:
    r"""Re-fly the controls on ``truth`` with CVODES; states at the nodes and in between.

    .. math::
        \dot x = f(x, a(t), p),\qquad
        a(t) = \begin{cases} a_k & \text{zoh} \\
        a_k + (a_{k+1} - a_k)\,\frac{t - t_k}{t_{k+1} - t_k} & \text{linear}\end{cases}
        \quad t \in [t_k, t_{k+1}]

    Every interval is one CVODES call (restarted at the node, where a ZOH control jumps),
    its output grid the ``m = points_per_interval`` points
    :math:`t_k + j\,(t_{k+1} - t_k)/(m+1)`, :math:`j = 1..m`, and the next node. The node
    states are thus those of a node-to-node flight (``verify``) to the integration tolerance
    (identical with ``points_per_interval = 0``).

    Args:
        truth: dynamics ``f(x, u, p) -> xdot`` (e.g.
            :func:`rvd.dynamics.relative_motion.augmented_function`); ``u`` = a_cmd_lvlh.
        x0: initial truth state (nx,).
        t_nodes: node times (N + 1,) [s], strictly increasing, N >= 1.
        accel: controls [m/s^2]: ``"zoh"`` (N, nu), row k held on [t_k, t_{k+1});
            ``"linear"`` (N + 1, nu), one row per node.
        interpolation: ``"zoh"`` or ``"linear"``.
        points_per_interval: points strictly inside each interval (0: the nodes only).
        rtol, atol: CVODES tolerances (those of ``verify``).
        p: ``truth``'s parameters (omit when it has none).

    Returns:
        :class:`DenseTrajectory` with n = N (m + 1) + 1 rows.

    Raises:
        ValueError: a bad argument (the message names it).
        RuntimeError: CVODES failed (the message gives the interval) or a state is not finite.
    """
    nx, nu, n_p = check_dynamics(truth)
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {list(INTERPOLATIONS)}; "
                         f"got {interpolation!r}")
    if isinstance(points_per_interval, bool) or not isinstance(points_per_interval,
                                                               int | np.integer) \
            or points_per_interval < 0:
        raise ValueError(f"points_per_interval must be a non-negative int; "
                         f"got {points_per_interval!r}")
    m = int(points_per_interval)
    t = np.asarray(t_nodes, float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"t_nodes must be >= 2 finite, strictly increasing times; got {t}")
    n_int = t.size - 1
    a = np.asarray(accel, float)
    rows = n_int if interpolation == "zoh" else n_int + 1
    if a.shape != (rows, nu):
        raise ValueError(f"accel must have shape ({rows}, {nu}) for {interpolation!r} controls "
                         f"on {n_int} intervals; got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("accel must be finite")
    x_start = np.asarray(x0, float).ravel()
    if x_start.shape != (nx,) or not np.all(np.isfinite(x_start)):
        raise ValueError(f"x0 must be a finite vector of length {nx}; got {np.shape(x0)}")
    if p is None:
        if n_p:
            raise ValueError(f"p is required: {truth.name()!r} takes {n_p} parameters")
        p_vec = np.zeros(0)
    else:
        p_vec = np.asarray(p, float).ravel()
        if p_vec.shape != (n_p,):
            raise ValueError(f"p must have length {n_p}; got {p_vec.shape}")

    step = _cached_step(truth, interpolation, m, rtol, atol)
    h = np.diff(t)
    frac = np.arange(m + 1) / (m + 1)                      # j = 0..m within an interval
    t_s = np.empty(n_int * (m + 1) + 1)
    t_s[:-1] = (t[:-1, None] + h[:, None] * frac[None, :]).ravel()
    node_rows = np.arange(n_int + 1) * (m + 1)
    t_s[node_rows] = t                                     # the nodes exactly
    x_out = np.empty((t_s.size, nx))
    x_out[0] = x_start
    x_k = x_start
    for k in range(n_int):
        if interpolation == "zoh":
            args = (x_k, a[k], p_vec, h[k])
        else:
            args = (np.r_[x_k, 0.0], np.r_[a[k], a[k + 1]], np.r_[p_vec, h[k]], h[k])
        try:
            xs = np.asarray(step(*args), float)
        except RuntimeError as err:
            raise RuntimeError(
                f"fly_dense: CVODES failed on interval {k} [{t[k]!r}, {t[k + 1]!r}] s of "
                f"{truth.name()!r} (rtol={rtol}, atol={atol}): {err}") from err
        xs = xs.reshape(-1, m + 1)[:nx].T                  # (m + 1, nx), truth states only
        if not np.all(np.isfinite(xs)):
            raise RuntimeError(f"fly_dense: non-finite state on interval {k} "
                               f"[{t[k]!r}, {t[k + 1]!r}] s of {truth.name()!r}")
        x_out[node_rows[k] + 1:node_rows[k + 1] + 1] = xs
        x_k = xs[-1]

    if interpolation == "zoh":
        a_out = np.vstack([np.repeat(a, m + 1, axis=0), a[-1:]])
    else:
        a_out = np.vstack([(a[:-1, None, :] + frac[None, :, None]
                            * (a[1:] - a[:-1])[:, None, :]).reshape(-1, nu), a[-1:]])
        a_out[node_rows] = a
    return DenseTrajectory(t_s=t_s, x=x_out, a_cmd_lvlh=a_out, node_rows=node_rows)


# --------------------------------------------------------------------------------------------
# Margins at the dense points
# --------------------------------------------------------------------------------------------


def dense_margins(constraints: Iterable[PathConstraint], traj: DenseTrajectory,
                  horizon_s: float, tol: float = 1e-6) -> dict[str, dict[str, Any]]:
    """Smallest exact margin (``eps = 0``) of each constraint over the dense points.

    A constraint is checked at the points inside its window (``c.in_window(t, horizon_s)``)
    and, if range-gated (plume impingement), at those of them inside its range
    (``c.inside``). Its ``margin_function()`` is evaluated on all of them at once
    (``Function.map``).

    Args:
        constraints: :class:`~rvd.approach.constraints.PathConstraint` objects.
        traj: from :func:`fly_dense`.
        horizon_s: the plan's duration [s] (scales the window's time tolerance).
        tol: a margin ``>= -tol`` counts as satisfied, in the constraint's own unit
            (m, m/s or m/s^2; default 1e-6, the threshold of the node report
            ``solve.constraint_margins``, far below any corridor size). Mind the flight's
            own error: at rtol 1e-10 CVODES leaves ~1e-5 m in r_ct_lvlh after a ~1 km,
            3000 s approach on the 13-state model, so margins within that of zero are not
            resolved (tighten rtol, or tighten the margin by more than that).

    Returns:
        ``{c.label: {"min_margin", "unit", "at_time_s", "satisfied", "points"}}``:
        ``min_margin`` in ``unit`` (< 0: violated), ``at_time_s`` where it occurs,
        ``points`` the number of points checked. No point to check (window or range never
        reached): ``min_margin = inf``, ``at_time_s = nan``, satisfied. A margin that is not
        a number (e.g. a closing speed evaluated exactly at its point) makes ``min_margin``
        nan and ``satisfied`` False, at the first such point.
    """
    t_s = np.asarray(traj.t_s, float)
    r, v, a = traj.r_ct_lvlh, traj.v_ct_lvlh, traj.a_cmd_lvlh
    out: dict[str, dict[str, Any]] = {}
    for c in constraints:
        mask = np.fromiter((c.in_window(float(tk), horizon_s) for tk in t_s), bool, t_s.size)
        if c.range_gated:
            inside = getattr(c, "inside", None)
            if inside is None:
                raise TypeError(f"{c.label} is range-gated but has no inside() method")
            mask &= np.asarray(inside(r), bool)
        idx = np.flatnonzero(mask)
        entry: dict[str, Any] = {"min_margin": math.inf, "unit": c.unit,
                                 "at_time_s": math.nan, "satisfied": True,
                                 "points": int(idx.size)}
        if idx.size:
            fun = c.margin_function(0.0, 0.0).map(int(idx.size))
            values = np.asarray(fun(r[idx].T, v[idx].T, a[idx].T), float).ravel()
            bad = np.flatnonzero(~np.isfinite(values) & ~np.isposinf(values))
            k = int(bad[0]) if bad.size else int(np.argmin(values))
            entry.update(min_margin=float(values[k]), at_time_s=float(t_s[idx[k]]),
                         satisfied=bool(values[k] >= -tol))
        out[c.label] = entry
    return out


# --------------------------------------------------------------------------------------------
# True distance to an ellipsoid
# --------------------------------------------------------------------------------------------

_MAX_BISECTIONS = 1100  # > 53 + 1021: bisection down to the smallest subnormal (Eberly)


def _bisect(numer: tuple[float, ...], ratios: tuple[float, ...], s0: float, s1: float) -> float:
    r"""Root in ``[s0, s1]`` of the decreasing
    :math:`F(s) = \sum_i (n_i / (s + r_i))^2 - 1` (Eberly's GetRoot), to the last bit."""
    s = s0
    for _ in range(_MAX_BISECTIONS):
        s = 0.5 * (s0 + s1)
        if s in (s0, s1):
            break
        g = sum((n / (s + rr)) ** 2 for n, rr in zip(numer, ratios, strict=True)) - 1.0
        if g > 0.0:
            s0 = s
        elif g < 0.0:
            s1 = s
        else:
            break
    return s


def _distance_ellipse(e0: float, e1: float, y0: float, y1: float) -> float:
    """Unsigned distance from (y0, y1) >= 0 to the ellipse with semi-axes e0 >= e1 > 0."""
    if y1 > 0.0:
        if y0 > 0.0:
            z0, z1 = y0 / e0, y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            if g == 0.0:
                return 0.0
            r0 = (e0 / e1) ** 2
            s1 = 0.0 if g < 0.0 else math.hypot(r0 * z0, z1) - 1.0
            s = _bisect((r0 * z0, z1), (r0, 1.0), z1 - 1.0, s1)
            x0, x1 = r0 * y0 / (s + r0), y1 / (s + 1.0)
            return math.hypot(x0 - y0, x1 - y1)
        return abs(y1 - e1)                                # on the minor axis
    numer0, denom0 = e0 * y0, e0 * e0 - e1 * e1            # on the major axis
    if numer0 < denom0:
        xde0 = numer0 / denom0
        x0, x1 = e0 * xde0, e1 * math.sqrt(1.0 - xde0 * xde0)
        return math.hypot(x0 - y0, x1)
    return abs(y0 - e0)


def _distance_ellipsoid(e: tuple[float, float, float], y: tuple[float, float, float]) -> float:
    """Unsigned distance from y >= 0 (componentwise) to the ellipsoid e0 >= e1 >= e2 > 0."""
    e0, e1, e2 = e
    y0, y1, y2 = y
    if y2 > 0.0:
        if y1 > 0.0:
            if y0 > 0.0:
                z0, z1, z2 = y0 / e0, y1 / e1, y2 / e2
                g = z0 * z0 + z1 * z1 + z2 * z2 - 1.0
                if g == 0.0:
                    return 0.0
                r0, r1 = (e0 / e2) ** 2, (e1 / e2) ** 2
                n0, n1 = r0 * z0, r1 * z1
                s1 = 0.0 if g < 0.0 else math.sqrt(n0 * n0 + n1 * n1 + z2 * z2) - 1.0
                s = _bisect((n0, n1, z2), (r0, r1, 1.0), z2 - 1.0, s1)
                x0, x1, x2 = r0 * y0 / (s + r0), r1 * y1 / (s + r1), y2 / (s + 1.0)
                return math.sqrt((x0 - y0) ** 2 + (x1 - y1) ** 2 + (x2 - y2) ** 2)
            return _distance_ellipse(e1, e2, y1, y2)       # y0 = 0: the nearest has x0 = 0
        if y0 > 0.0:
            return _distance_ellipse(e0, e2, y0, y2)       # y1 = 0
        return abs(y2 - e2)                                # on the shortest axis
    # y2 = 0: the nearest point may leave the plane (points inside, near the centre)
    denom0, denom1 = e0 * e0 - e2 * e2, e1 * e1 - e2 * e2
    numer0, numer1 = e0 * y0, e1 * y1
    if numer0 < denom0 and numer1 < denom1:
        xde0, xde1 = numer0 / denom0, numer1 / denom1
        discr = 1.0 - xde0 * xde0 - xde1 * xde1
        if discr > 0.0:
            x0, x1, x2 = e0 * xde0, e1 * xde1, e2 * math.sqrt(discr)
            return math.sqrt((x0 - y0) ** 2 + (x1 - y1) ** 2 + x2 * x2)
    return _distance_ellipse(e0, e1, y0, y1)


def distance_to_ellipsoid(p, center, semi_axes) -> float | np.ndarray:
    r"""Signed Euclidean distance from ``p`` to the surface of an axis-aligned ellipsoid.

    .. math::
        d(p) = \pm\min_{x:\ \sum_i ((x_i - c_i)/a_i)^2 = 1} \|p - x\|,
        \quad + \text{ outside},\ - \text{ inside}

    The nearest point satisfies the Lagrange condition :math:`x_i = a_i^2 y_i/(a_i^2 + t)`
    (``y = |p - c|`` reflected into the first octant, axes sorted so that
    :math:`a_0 \ge a_1 \ge a_2`); the multiplier is the unique root of a monotone function on
    a bracket, found by bisection to the last bit; points on a coordinate plane use Eberly's
    closed forms (the nearest point of an interior point near the centre may lie off the
    plane of the two longest axes).

    Args:
        p: point(s) [m], (3,) or (n, 3).
        center: ellipsoid centre (3,) [m].
        semi_axes: positive semi-axes (3,) [m], along the frame's axes.

    Returns:
        A float for one point, an (n,) array for rows of points.

    Source: Eberly (2013), *Distance from a Point to an Ellipse, an Ellipsoid, or a
    Hyperellipsoid*, §2.9 (ellipse) and §3 (ellipsoid), ``DistancePointEllipsoid`` and
    ``GetRoot``.
    """
    pts = np.asarray(p, float)
    single = pts.ndim == 1
    pts = np.atleast_2d(pts)
    c = np.asarray(center, float).ravel()
    e = np.asarray(semi_axes, float).ravel()
    if pts.shape[1:] != (3,) or pts.ndim != 2 or c.shape != (3,) or e.shape != (3,):
        raise ValueError(f"p must be (3,) or (n, 3), center and semi_axes (3,); got "
                         f"{np.shape(p)}, {np.shape(center)}, {np.shape(semi_axes)}")
    if not (np.all(np.isfinite(e)) and np.all(e > 0)):
        raise ValueError(f"semi_axes must be positive and finite; got {e}")
    order = np.argsort(-e, kind="stable")
    e_sorted = tuple(float(v) for v in e[order])
    d = pts - c
    y = np.abs(d)[:, order]
    inside = np.sum((d / e) ** 2, axis=1) < 1.0
    dist = np.array([_distance_ellipsoid(e_sorted, tuple(float(v) for v in row)) for row in y])
    dist = np.where(inside, -dist, dist)
    return float(dist[0]) if single else dist
