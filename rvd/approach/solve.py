"""Solve an approach problem, explain failures, verify the answer against the truth model.

:func:`solve_problem` is the one entry point (the ``rvd solve`` command calls it): check the
problem's size (:mod:`rvd.approach.limits`; ``force=True`` lifts the limits) and warm start
(:func:`validate_warm_start`), build the OCP, run the solver (IPOPT by default, fatrop with
the stage structure, HiGHS for problems that transcribe to an LP/QP, Clarabel for SOCPs),
map the solver's status to a result status with a diagnosis (which constraint group, at what
time, by how much), then re-integrate the returned controls with CVODES on the exact
nonlinear model (2.9) and report the terminal miss and the constraint margins in physical
units.

Result statuses (:attr:`ApproachResult.status`):

* ``"optimal"``: the solver converged, the point is feasible and (when verified) the flown
  plan meets the problem's verification tolerances;
* ``"unverified"``: the solver converged but the verification did not confirm the plan: the
  terminal miss on the truth model exceeds ``[verification] position_tolerance_m`` or
  ``velocity_tolerance_m_s`` (the message says by how much), a constraint with ``enforce =
  "dense"`` is still violated between the nodes, or the re-integration itself failed;
* ``"infeasible"``: the solver reports infeasibility *and* its last point violates a
  constraint row by more than :data:`ROUND_OFF` x the solver tolerance (in the row's own
  scale). An infeasibility claim at a point that is feasible to that accuracy (a solver
  stalling on a degenerate row, not a proof) is retried (:meth:`ApproachSolver._retry`):
  IPOPT warm-started from that point with ``mu_init`` 1e-5, then another solver of the class
  (Clarabel for a second-order cone program, fatrop for a stage-structured NLP, else IPOPT
  with ``nlp_scaling_method = "none"``); solved by a retry, the result is ``"optimal"`` and
  its message names the retry; not solved, it is ``"failed"`` (not proven infeasible);
* ``"failed"``: anything else (iteration limit, restoration failure, solver error).

Reported quantities mean what their names say: ``burn_time_s`` is the time during which the
thrust magnitude (largest axis for per-axis thrusters, the norm for a norm limit) exceeds
:data:`BURN_THRESHOLD` x the plan's own peak (exact for ZOH and linear controls);
``equivalent_burn_time_s`` = delta-v / peak, the burn time of the same delta-v flown at the
peak (equal to ``burn_time_s`` for a bang-coast-bang plan on one axis); ``peak_accel_m_s2``
is the largest thrust magnitude of the plan in the same measure. Margins of keep-out
ellipsoids and approach cones are true signed Euclidean distances [m] to the surface
(:func:`rvd.approach.dense.distance_to_ellipsoid`, :func:`distance_to_cone`), at the nodes
and between them; the NLP keeps its scaled row forms.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from rvd.approach import ocp as ocp_mod
from rvd.approach.auto import resolve
from rvd.approach.dense import dense_margins, distance_to_ellipsoid, fly_dense
from rvd.approach.limits import check_size
from rvd.approach.problem import Problem, check_solver_options
from rvd.errors import InputError
from rvd.transcription.solvers import SOLVER_TYPES, Ipopt, iterations

SOLVERS = tuple(SOLVER_TYPES)

#: thrust above this fraction of the plan's peak counts as burning (``burn_time_s``)
BURN_THRESHOLD = 1e-3
#: an infeasibility claim at a point whose worst row violation (scaled by the row's scale) is
#: at most ROUND_OFF x the solver tolerance is not believed: the solve is retried
ROUND_OFF = 100.0
#: the "is max_accel too small?" hint only above HINT_ABOVE x the solver tolerance (scaled)
HINT_ABOVE = 1e4
#: IPOPT's barrier parameter for the warm retry from the last point of a doubtful claim
RETRY_MU_INIT = 1e-5

_IPOPT_INFEASIBLE = {"Infeasible_Problem_Detected", "Restoration_Failed",
                     "Converged_To_Local_Infeasibility", "Error_In_Step_Computation"}


@dataclass
class ApproachResult:
    """Everything ``rvd solve`` reports; :meth:`to_json` gives the pinned JSON keys."""

    problem: Problem
    status: str
    message: str
    solver: str
    return_status: str
    t_s: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    accel_m_s2: np.ndarray
    control_interpolation: str
    delta_v_m_s: float
    objective: float
    iterations: int
    solve_time_s: float
    build_time_s: float
    max_constraint_violation: float
    burn_time_s: float
    peak_accel_m_s2: float
    margins: dict[str, dict[str, Any]] = field(default_factory=dict)
    verification: dict[str, Any] = field(default_factory=dict)
    worst_violations: list[dict[str, Any]] = field(default_factory=list)
    w: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    structure: tuple = ()
    method: str = ""
    method_reason: str = ""
    #: the verified (truth-model) trajectory at the dense points: (t_s, r_ct_lvlh), or None
    verified_trajectory: tuple | None = None
    #: delta-v / peak accel [s]: the burn time of the delta-v flown at the plan's peak
    equivalent_burn_time_s: float = math.nan
    #: worst constraint-row violation in the NLP's scaled units (row value / row scale)
    max_scaled_violation: float = math.nan
    #: the retries of a doubtful infeasibility claim, in order (empty: none)
    retries: list[str] = field(default_factory=list)
    #: per constraint, how far its NLP row form (e.g. a keep-out ellipsoid's scaled margin)
    #: falls short at the dense points, in that row's units (what enforce = "dense" tightens)
    dense_row_shortfall: dict[str, float] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    def to_json(self) -> dict[str, Any]:
        p = self.problem
        return {
            "name": p.name,
            "status": self.status,
            "message": self.message,
            "delta_v_m_s": self.delta_v_m_s,
            "objective": self.objective,
            "objective_kind": p.objective_kind,
            "objective_weights": dict(p.objective_weights),
            "t_s": self.t_s.tolist(),
            "position_m": self.position_m.tolist(),
            "velocity_m_s": self.velocity_m_s.tolist(),
            "accel_m_s2": self.accel_m_s2.tolist(),
            "control_interpolation": self.control_interpolation,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "max_constraint_violation": self.max_constraint_violation,
            "verification": dict(self.verification),
            "burn_time_s": self.burn_time_s,
            "equivalent_burn_time_s": self.equivalent_burn_time_s,
            "peak_accel_m_s2": self.peak_accel_m_s2,
            "max_scaled_violation": self.max_scaled_violation,
            "solver_retries": list(self.retries),
            "duration_s": self.duration_s,
            "constraint_margins": dict(self.margins),
            "solver": self.solver,
            "solver_return_status": self.return_status,
            "model": p.model,
            "method": self.method or p.horizon.method,
            "method_reason": self.method_reason,
            "intervals": p.horizon.intervals,
            "worst_violations": list(self.worst_violations),
        }


# --------------------------------------------------------------------------------------------
# Post-processing: delta-v from the controls, margins, verification
# --------------------------------------------------------------------------------------------


def _abs_integral_linear(a0: np.ndarray, a1: np.ndarray, h: float) -> np.ndarray:
    """Exact integral of |a0 + (a1 - a0) s/h| over [0, h], componentwise."""
    same = a0 * a1 >= 0
    denom = np.where(same, 1.0, np.abs(a0) + np.abs(a1))
    return np.where(same, 0.5 * h * (np.abs(a0) + np.abs(a1)),
                    0.5 * h * (a0**2 + a1**2) / denom)


def delta_v(accel: np.ndarray, h: np.ndarray, limit: str, interpolation: str) -> float:
    """Delta-v of the controls [m/s]: per-axis limit, sum over axes of the integral of
    :math:`|a_i|`; norm limit, the integral of :math:`\\|a\\|` (exact for ZOH and, per axis,
    for linear interpolation; 16-point Gauss-Legendre per interval for a linear norm)."""
    if interpolation == "zoh":
        if limit == "per-axis":
            return float(np.sum(h[:, None] * np.abs(accel)))
        return float(np.sum(h * np.linalg.norm(accel, axis=1)))
    a0, a1 = accel[:-1], accel[1:]
    if limit == "per-axis":
        return float(np.sum(_abs_integral_linear(a0, a1, h[:, None])))
    nodes, weights = np.polynomial.legendre.leggauss(16)
    s = 0.5 * (nodes + 1.0)
    total = 0.0
    for k in range(len(h)):
        vals = a0[k][None, :] + s[:, None] * (a1[k] - a0[k])[None, :]
        total += 0.5 * h[k] * float(weights @ np.linalg.norm(vals, axis=1))
    return total


def thrust_magnitude(accel: np.ndarray, limit: str) -> np.ndarray:
    """Thrust magnitude per row [m/s^2] in the measure of the thrust limit: the largest axis
    ``max_i |a_i|`` (per-axis thrusters) or the norm ``||a||`` (one gimballed thruster)."""
    a = np.atleast_2d(np.asarray(accel, float))
    return np.max(np.abs(a), axis=1) if limit == "per-axis" else np.linalg.norm(a, axis=1)


def burn_time(accel: np.ndarray, h: np.ndarray, limit: str, interpolation: str,
              threshold: float) -> float:
    r"""Time [s] during which the thrust magnitude (:func:`thrust_magnitude`) exceeds
    ``threshold``; exact for both interpolations.

    ZOH: the sum of the interval lengths whose held thrust exceeds it. Linear controls: on
    each interval the set where :math:`\max_i |a_i(s)| \le \theta` (an intersection of
    intervals, each :math:`|a_i|` being linear) or :math:`\|a(s)\|^2 \le \theta^2` (a
    convex quadratic in s) is one sub-interval; the burn is the rest."""
    a = np.asarray(accel, float)
    if interpolation == "zoh":
        return float(np.sum(h[thrust_magnitude(a, limit) > threshold]))
    total = 0.0
    for k in range(len(h)):
        a0, a1 = a[k], a[k + 1]
        da = a1 - a0
        lo, hi = 0.0, 1.0  # the coast set {s in [0, 1]: |a(s)| <= threshold}
        if limit == "per-axis":
            for i in range(a.shape[1]):
                # -thr <= a0_i + s da_i <= thr
                if da[i] == 0.0:
                    if abs(a0[i]) > threshold:
                        lo, hi = 1.0, 0.0
                    continue
                s1, s2 = sorted(((-threshold - a0[i]) / da[i], (threshold - a0[i]) / da[i]))
                lo, hi = max(lo, s1), min(hi, s2)
        else:
            qa, qb, qc = da @ da, 2.0 * (a0 @ da), a0 @ a0 - threshold**2
            if qa == 0.0:
                if qc > 0.0:
                    lo, hi = 1.0, 0.0
            else:
                disc = qb * qb - 4.0 * qa * qc
                if disc < 0.0:
                    lo, hi = 1.0, 0.0
                else:
                    root = math.sqrt(disc)
                    lo, hi = max(lo, (-qb - root) / (2 * qa)), min(hi, (-qb + root) / (2 * qa))
        total += h[k] * (1.0 - max(hi - lo, 0.0))
    return float(total)


def distance_to_cone(p, apex, axis, half_angle: float) -> float | np.ndarray:
    r"""Signed Euclidean distance [m] from ``p`` to the surface of the solid cone of
    ``half_angle`` about the unit ``axis`` from ``apex`` (+ inside, - outside).

    With :math:`d = p - a`, :math:`\rho = \|d\|` and :math:`\theta` the angle between
    :math:`d` and the axis, the nearest surface point lies on the generator in the plane of
    :math:`d` and the axis:

    .. math:: d_{cone} = \begin{cases} \rho\,\sin(\alpha - \theta) &
              \theta - \alpha \le \pi/2 \\ -\rho & \text{else (nearest: the apex)}
              \end{cases}

    (the approach-cone row :math:`\rho(\cos\theta - \cos\alpha)` has its sign, not its
    size). Returns a float for one point (3,), an array for rows (n, 3)."""
    pts = np.asarray(p, float)
    single = pts.ndim == 1
    d = np.atleast_2d(pts) - np.asarray(apex, float)
    e = np.asarray(axis, float)
    e = e / np.linalg.norm(e)
    rho = np.linalg.norm(d, axis=1)
    theta = np.arctan2(np.linalg.norm(np.cross(d, e), axis=1), d @ e)
    delta = half_angle - theta
    dist = np.where(delta >= -0.5 * math.pi, rho * np.sin(delta), -rho)
    return float(dist[0]) if single else dist


#: constraint kinds whose reported margin is the true distance of :func:`true_distance`
TRUE_DISTANCE_KINDS = ("keep-out-ellipsoid", "approach-cone")


def true_distance(c, r_ct_lvlh: np.ndarray) -> np.ndarray | None:
    """The signed distance [m] of positions (n, 3) to constraint ``c``'s boundary (+ where it
    holds) for the geometric kinds whose NLP margin is not a distance (keep-out ellipsoid,
    approach cone); None for the others (their margins are exact in their units)."""
    prm = c.params
    if c.kind == "keep-out-ellipsoid":
        return np.atleast_1d(distance_to_ellipsoid(np.atleast_2d(r_ct_lvlh), prm["center_m"],
                                                   prm["semi_axes_m"]))
    if c.kind == "approach-cone":
        return np.atleast_1d(distance_to_cone(np.atleast_2d(r_ct_lvlh), prm["apex_m"],
                                              prm["axis"], prm["half_angle_rad"]))
    return None


#: points per interval of the dense check between nodes on the verified trajectory
DENSE_POINTS = 50


def verify(model: ocp_mod.ApproachModel, t: np.ndarray, accel: np.ndarray,
           interpolation: str, *, points_per_interval: int = DENSE_POINTS) -> dict[str, Any]:
    """Re-integrate the controls with CVODES on the exact nonlinear model (2.9), at
    ``points_per_interval`` points inside every interval as well as the nodes; the terminal
    miss, and (key ``"dense"``) the trajectory for the dense constraint check. If CVODES
    fails (e.g. too much work over a very long interval) the misses are nan,
    ``within_tolerance`` is False and ``"error"`` says why (the result is then
    ``"unverified"``)."""
    prob = model.problem
    try:
        traj = fly_dense(model.truth, model.truth_x0(), np.asarray(t, float), accel,
                         interpolation, points_per_interval=points_per_interval, rtol=1e-10,
                         atol=1e-9)
    except (RuntimeError, ValueError) as exc:  # CVODES gave up (e.g. CV_TOO_MUCH_WORK)
        return {
            "model": f"nonlinear (2.9), {model.field.name} gravity, CVODES rtol 1e-10",
            "terminal_position_miss_m": math.nan, "terminal_velocity_miss_m_s": math.nan,
            "position_tolerance_m": prob.position_tolerance_m,
            "velocity_tolerance_m_s": prob.velocity_tolerance_m_s,
            "within_tolerance": False, "dense_points_per_interval": int(points_per_interval),
            "error": " ".join(str(exc).split())[:300],
        }
    x_end = traj.x[-1]
    d = model.truth_model
    miss_r = float(np.linalg.norm(d.get("r_ct_lvlh", x=x_end) - np.asarray(prob.final_position_m)))
    miss_v = float(np.linalg.norm(d.get("v_ct_lvlh", x=x_end)
                                  - np.asarray(prob.final_velocity_m_s)))
    return {
        "model": f"nonlinear (2.9), {model.field.name} gravity, CVODES rtol 1e-10",
        "terminal_position_miss_m": miss_r,
        "terminal_velocity_miss_m_s": miss_v,
        "position_tolerance_m": prob.position_tolerance_m,
        "velocity_tolerance_m_s": prob.velocity_tolerance_m_s,
        "within_tolerance": bool(miss_r <= prob.position_tolerance_m
                                 and miss_v <= prob.velocity_tolerance_m_s),
        "dense_points_per_interval": int(points_per_interval),
        "dense": traj,
    }


def add_dense_margins(result: ApproachResult, horizon_s: float) -> None:
    """Merge the dense check of the verified trajectory into ``result.margins``: each
    constraint's ``satisfied`` holds only if it holds at the nodes *and* between them.

    Keep-out ellipsoids and approach cones report the true signed distance [m]
    (:func:`true_distance`) at the dense points; how far their NLP row form falls short goes
    to ``result.dense_row_shortfall`` (what ``enforce = "dense"`` tightens)."""
    traj = result.verification.pop("dense", None)
    if traj is None:
        return
    result.verified_trajectory = (traj.t_s, traj.r_ct_lvlh)
    constraints = result.problem.constraints
    dense = dense_margins(constraints, traj, horizon_s)
    by_label = {c.label: c for c in constraints}
    for label, d in dense.items():
        row_min = float(d["min_margin"])
        result.dense_row_shortfall[label] = -row_min if math.isfinite(row_min) and row_min < 0 \
            else 0.0
        c = by_label.get(label)
        if c is not None and d["points"] and c.kind in TRUE_DISTANCE_KINDS:
            t_s = np.asarray(traj.t_s, float)
            mask = np.fromiter((c.in_window(float(tk), horizon_s) for tk in t_s), bool,
                               t_s.size)
            idx = np.flatnonzero(mask)
            dist = true_distance(c, traj.r_ct_lvlh[idx])
            k = int(np.argmin(dist))
            d = dict(d, min_margin=float(dist[k]), at_time_s=float(t_s[idx[k]]),
                     satisfied=bool(dist[k] >= -1e-6))
        m = result.margins.setdefault(label, {"min_margin": math.inf, "unit": d["unit"],
                                              "at_time_s": math.nan, "satisfied": True})
        m["dense_min_margin"] = d["min_margin"]
        m["dense_at_time_s"] = d["at_time_s"]
        m["node_satisfied"] = m["satisfied"]
        m["satisfied"] = bool(m["satisfied"] and d["satisfied"])


def constraint_margins(ocp: ocp_mod.ApproachOCP, w: np.ndarray) -> dict[str, dict[str, Any]]:
    """Smallest margin of each constraint over its points, in physical units (< 0: violated).

    Margins are evaluated with the exact (unsmoothed) norms; range-gated constraints only at
    the points inside their range. Keep-out ellipsoids and approach cones: the true signed
    distance [m] to the surface (:func:`true_distance`), not the NLP's row form."""
    traj, b = ocp.traj, ocp.builder
    out: dict[str, dict[str, Any]] = {}
    for c in ocp.problem.constraints:
        g = ocp.geometry(c)
        exprs, times, positions = [], [], []
        for i in ocp_mod.constraint_points(ocp, c):
            pt = traj.points[i]
            m = c.margin(ocp.quantities(pt.x, pt.u), g, 0.0, 0.0)
            r = ocp.quantities(pt.x, None)["r_ct_lvlh"]
            if c.range_gated:
                d = r - g["point_m"]
                m = ca.if_else(ca.norm_2(d) <= c.range_m, m, math.inf)
            exprs.append(m)
            times.append(pt.time)
            positions.append(r)
        if not exprs:
            continue
        triple = ocp.expr(("margins", c.label), lambda e=exprs, t=times, r=positions: [
            ca.vertcat(*e), ca.vertcat(*t), ca.horzcat(*r)])
        m_v, t_v, r_v = b.value(triple, w)
        values, t_vals = (np.atleast_1d(np.asarray(v, float)).ravel() for v in (m_v, t_v))
        dist = true_distance(c, np.asarray(r_v, float).reshape(3, -1).T)
        if dist is not None:
            values = dist
        k = int(np.argmin(values))
        out[c.label] = {"min_margin": float(values[k]), "unit": c.unit,
                        "at_time_s": float(t_vals[k]), "satisfied": bool(values[k] >= -1e-6)}
    return out


# --------------------------------------------------------------------------------------------
# Solving
# --------------------------------------------------------------------------------------------


def solver_for(problem: Problem, name: str | None = None):
    """The solver object of ``problem`` (``[solver]`` name and options, or ``name``); the
    options are checked against :data:`rvd.approach.problem.SOLVER_OPTION_RANGES` first."""
    name = name or problem.solver
    if name not in SOLVER_TYPES:
        raise InputError(f"solver {name!r} is not one of {list(SOLVER_TYPES)}")
    check_solver_options(dict(problem.solver_options))
    spec = SOLVER_TYPES[name](**dict(problem.solver_options))
    if isinstance(spec, Ipopt) and "fuel-l2" in problem.objective_weights:
        # the smooth L2 cone rows sigma^2 >= a.a are degenerate on coast arcs: a warm start
        # does better with a larger barrier and smaller pushes there (see Ipopt.warm_mu_init)
        spec = dataclasses.replace(spec, warm_mu_init=L2_WARM_MU_INIT,
                                   warm_bound_push=L2_WARM_BOUND_PUSH)
    return spec


#: IPOPT's warm start on fuel-l2 problems (out-of-plane, 2 % longer horizon, iterations warm /
#: cold: 108/121; with the defaults 1e-6 / 1e-4: 160/121)
L2_WARM_MU_INIT = 1e-4
L2_WARM_BOUND_PUSH = 1e-6


# --------------------------------------------------------------------------------------------
# Warm starts
# --------------------------------------------------------------------------------------------

#: a warm-start value farther than this many times the problem's range (speed) scale is
#: refused as implausible (1e30 or an unrelated problem's numbers), not fed to the solver
WARM_MAGNITUDE = 1e3


def _warm_array(value, key: str, where: str, width: int | None) -> np.ndarray:
    """``value`` as a float array of shape (n,) or (n, width); numbers only."""
    shape = f"(n, {width}) array" if width else "array"
    if isinstance(value, np.ndarray):
        if value.dtype == bool or not np.issubdtype(value.dtype, np.number):
            raise InputError(f"{where}: {key} must be a numeric {shape}, got {value.dtype}")
        arr = value.astype(float)
    elif isinstance(value, list | tuple):
        def number(v, at: str) -> float:
            if isinstance(v, bool) or not isinstance(v, int | float | np.number):
                raise InputError(f"{where}: {at} must be a number, got {v!r:.60}")
            return float(v)

        if width is None:
            arr = np.array([number(v, f"{key}[{i}]") for i, v in enumerate(value)], float)
        else:
            rows = []
            for i, row in enumerate(value):
                if not isinstance(row, list | tuple | np.ndarray) or len(row) != width:
                    raise InputError(f"{where}: {key}[{i}] must be {width} numbers, got "
                                     f"{row!r:.60}")
                rows.append([number(v, f"{key}[{i}][{j}]") for j, v in enumerate(row)])
            arr = np.array(rows, float).reshape(-1, width)
    else:
        raise InputError(f"{where}: {key} must be an {shape}, got {type(value).__name__}")
    expected = 1 if width is None else 2
    if arr.ndim != expected or (width is not None and arr.shape[1] != width):
        raise InputError(f"{where}: {key} must be an {shape}, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr).reshape(arr.shape[0], -1).all(axis=1)) \
        if arr.size else np.zeros(0, int)
    if bad.size:
        raise InputError(f"{where}: {key}[{bad[0]}] is not finite "
                         f"({arr[bad[0]].tolist()})")
    return arr


def validate_warm_start(problem: Problem, data, *, source: str = "warm start"
                        ) -> dict[str, np.ndarray]:
    """Check a warm start (the dict of a previous ``rvd solve --json``: ``t_s``,
    ``position_m``, ``velocity_m_s``, optionally ``name``) against ``problem``; the arrays as
    numpy arrays, or :class:`InputError` (exit 2) naming ``source`` and the reason.

    Refused: anything but a mapping (JSON ``null``, a string, a list); a missing key; values
    that are not arrays of numbers; ``t_s`` of shape (n,) with n < 2 and positions or
    velocities not (n, 3); a value that is not finite or is implausibly large (more than
    :data:`WARM_MAGNITUDE` times the problem's range or speed scale, e.g. 1e30); ``t_s`` not
    strictly increasing, not starting at 0 or not ending at the fixed horizon (1e-6 relative;
    for a free final time: within ``[min_duration_s, max_duration_s]``); a warm start of
    another problem: a different ``name`` *and* boundary states that differ from the
    problem's by more than its verification tolerance or 1e-3 of its range (speed) scale.
    A matching name with other boundary states is accepted (an edited file)."""
    where = source
    if isinstance(data, ApproachResult):
        data = {**_warm_dict(data), "name": data.problem.name}
    if not isinstance(data, Mapping):
        kind = "null" if data is None else type(data).__name__
        raise InputError(f"{where}: must be an object with t_s, position_m and velocity_m_s "
                         f"(the JSON of a previous solve), got {kind}")
    missing = [k for k in ("t_s", "position_m", "velocity_m_s") if k not in data]
    if missing:
        raise InputError(f"{where}: no key {missing[0]!r} (a warm start needs t_s, position_m "
                         "and velocity_m_s)")
    t = _warm_array(data["t_s"], "t_s", where, None)
    r = _warm_array(data["position_m"], "position_m", where, 3)
    v = _warm_array(data["velocity_m_s"], "velocity_m_s", where, 3)
    n = t.size
    if n < 2:
        raise InputError(f"{where}: t_s needs at least 2 times, got {n}")
    for key, arr in (("position_m", r), ("velocity_m_s", v)):
        if arr.shape[0] != n:
            raise InputError(f"{where}: {key} has {arr.shape[0]} rows but t_s has {n} times")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0])
        raise InputError(f"{where}: t_s must be strictly increasing (t_s[{i + 1}] = "
                         f"{t[i + 1]:g} s after t_s[{i}] = {t[i]:g} s)")
    hz = problem.horizon
    T = hz.duration_s if hz.duration_s is not None else hz.max_duration_s
    tol_t = 1e-6 * T
    if abs(t[0]) > tol_t:
        raise InputError(f"{where}: t_s must start at 0, got {t[0]:g} s")
    if hz.duration_s is not None and abs(t[-1] - hz.duration_s) > tol_t:
        raise InputError(f"{where}: t_s ends at {t[-1]:g} s but the horizon is "
                         f"{hz.duration_s:g} s (horizon.duration_s)")
    if hz.free and not hz.min_duration_s - tol_t <= t[-1] <= hz.max_duration_s + tol_t:
        raise InputError(f"{where}: t_s ends at {t[-1]:g} s, outside the horizon "
                         f"[{hz.min_duration_s:g}, {hz.max_duration_s:g}] s")
    field_mu = ocp_mod._field(problem.target.gravity, problem.target.gravity_degree).mu
    from rvd.orbit import mean_motion

    range_scale, speed_scale = ocp_mod.scales(problem, mean_motion(
        problem.target.semi_major_axis_m, field_mu))
    for key, arr, scale, unit in (("position_m", r, range_scale, "m"),
                                  ("velocity_m_s", v, speed_scale, "m/s")):
        size = np.linalg.norm(arr, axis=1)
        if np.any(size > WARM_MAGNITUDE * scale):
            i = int(np.argmax(size))
            raise InputError(f"{where}: {key}[{i}] has magnitude {size[i]:.3g} {unit}, more "
                             f"than {WARM_MAGNITUDE:g} x this problem's scale ({scale:.3g} "
                             f"{unit}): not a trajectory of this problem")
    name = data.get("name")
    if name != problem.name:
        tol_r = max(problem.position_tolerance_m, 1e-3 * range_scale)
        tol_v = max(problem.velocity_tolerance_m_s, 1e-3 * speed_scale)
        offs = [("initial position", r[0], problem.initial_position_m, tol_r, "m"),
                ("initial velocity", v[0], problem.initial_velocity_m_s, tol_v, "m/s"),
                ("final position", r[-1], problem.final_position_m, tol_r, "m"),
                ("final velocity", v[-1], problem.final_velocity_m_s, tol_v, "m/s")]
        for what, got, want, tol, unit in offs:
            off = float(np.linalg.norm(got - np.asarray(want, float)))
            if off > tol:
                named = f"for {name!r}" if isinstance(name, str) else "unnamed"
                raise InputError(f"{where} is for another problem: {named} (this is "
                                 f"{problem.name!r}), and its {what} is {off:.3g} {unit} off "
                                 f"this problem's (tolerance {tol:.3g} {unit})")
    return {"t_s": t, "position_m": r, "velocity_m_s": v}


# --------------------------------------------------------------------------------------------
# Status, diagnosis
# --------------------------------------------------------------------------------------------


def _status(name: str, stats: dict, violation: float, tol_violation: float) -> tuple[str, str]:
    ret = str(stats.get("return_status", stats.get("unified_return_status", "")))
    if stats.get("success", False) and violation <= tol_violation:
        return "optimal", ret
    if name == "highs":
        infeasible = "infeasible" in ret.lower()
        return ("infeasible" if infeasible else "failed"), ret
    if ret in _IPOPT_INFEASIBLE or (violation > tol_violation and "Iterations" not in ret):
        return "infeasible", ret
    return "failed", ret


def _hint_applies(worst: list[dict], scaled: float, tol: float) -> bool:
    """The "max_accel too small?" hint: only for a violation well above the solver's
    tolerance (:data:`HINT_ABOVE`) whose worst group is the dynamics or the final state."""
    return (bool(worst) and scaled > HINT_ABOVE * tol
            and worst[0]["group"] in ("dynamics", "final-state"))


def _describe_failure(status: str, name: str, ret: str, worst: list[dict], stats: dict,
                      problem: Problem, scaled: float = math.inf, tol: float = 1e-8) -> str:
    if status == "failed" and "Iterations" in ret:
        head = (f"{name} reached its iteration limit ({stats.get('iter_count', '?')} "
                "iterations) without converging")
    elif status == "failed" and "Restoration" in ret:
        head = f"{name}'s restoration phase failed"
    elif status == "infeasible":
        head = f"the problem is infeasible ({name}: {ret})"
    else:
        head = f"{name} failed ({ret})"
    if name == "fatrop" and "fuel-l2" in problem.objective_weights:
        head += (" (fatrop stalls on the degenerate L2 thrust cone sigma^2 >= a.a on coast "
                 "arcs; solver.name = 'ipopt' solves it)")
    shown = [v for v in worst if v["scaled_violation"] > tol]
    if not shown:
        if worst and math.isfinite(scaled):
            return head + (f"; its last point violates no constraint row by more than "
                           f"{scaled:.2g} (scaled; solver tolerance {tol:g})")
        return head
    lines = [head + "; worst violated constraints, by group:"]
    for v in shown[:6]:
        lines.append(f"  {v['group']}: violated by {v['violation']:.4g} (physical units; "
                     f"{v['scaled_violation']:.2g} of its scale) at t = {v['time_s']:.1f} s")
    if status == "infeasible" and _hint_applies(worst, scaled, tol):
        # (an iteration limit or a solver failure proves nothing about the thrust)
        lines.append(f"  (the dynamics cannot join the initial and final states: is "
                     f"thrust.max_accel_m_s2 = {problem.max_accel_m_s2:g} m/s^2 too small for "
                     "the duration, or a corridor too tight?)")
    return "\n".join(lines)


def _scaled_row_violations(ocp: ocp_mod.ApproachOCP, w: np.ndarray) -> np.ndarray:
    """Violation of every row of the NLP in its scaled form (row value / row scale, what the
    solver's tolerance applies to), in :meth:`NLPBuilder.rows` order."""
    b = ocp.builder
    if b.n_g == 0:
        return np.zeros(0)
    g_expr = ocp.expr("g_scaled", lambda: b.nlp()["g"])
    g = np.atleast_1d(np.asarray(b.value(g_expr, w), float)).ravel()
    bounds = b.bounds()
    viol = np.maximum(np.maximum(bounds.lbg - g, g - bounds.ubg), 0.0)
    return np.where(np.isnan(viol), math.inf, viol)


def _worst_by_group(ocp: ocp_mod.ApproachOCP, w: np.ndarray,
                    scaled: np.ndarray | None = None) -> list[dict]:
    """Each violated group's worst row, worst (scaled) first: group, stage, time, the
    violation in physical units and in the row's scale."""
    scaled = _scaled_row_violations(ocp, w) if scaled is None else scaled
    rows = ocp.builder.rows()
    first: dict[str, int] = {}
    for i in np.argsort(-scaled, kind="stable"):
        if scaled[i] <= 0:
            break
        first.setdefault(rows[i].group, int(i))
    out = []
    for group, i in first.items():
        info = rows[i]
        t = info.time
        try:
            t_val = (math.nan if t is None else float(t) if isinstance(t, float | int)
                     else float(ocp.builder.value(t, w)))
        except Exception:  # noqa: BLE001 - a missing time is only cosmetic here
            t_val = math.nan
        out.append({"group": group, "stage": int(info.stage), "time_s": t_val,
                    "violation": float(scaled[i] * info.scale),
                    "scaled_violation": float(scaled[i])})
    return out


class ApproachSolver:
    """One approach-problem structure built once, solved many times.

    ``ApproachSolver(problem)`` transcribes ``problem`` into a parametric NLP and constructs
    its solver; :meth:`solve` solves it for ``problem`` or for any other problem of the same
    structure (:func:`rvd.approach.ocp.structure_key`: same model, method, grid, objective
    and constraint kinds) with new boundary states, horizon length, thrust limit, target
    orbit, corridor geometry or waypoint states, without rebuilding. A previous
    :class:`ApproachResult` of the same structure warm-starts IPOPT from its primal-dual point;
    a dict (a previous solve's JSON) is checked by :func:`validate_warm_start` and gives the
    initial guess.

    The problem's size is checked first (:func:`rvd.approach.limits.check_size`:
    :class:`InputError` beyond :data:`rvd.approach.limits.LIMITS`); ``force=True`` lifts the
    limits. An :class:`InputError` of the build names the problem file (``problem.source``).

    Attributes:
        build_time_s: transcription and solver construction [s].
        builds: 1 (the number of NLP structures this object built).
        size: the :class:`~rvd.approach.limits.SizeEstimate` checked before the build.
    """

    def __init__(self, problem: Problem, *, solver: str | None = None, guess: str | None = None,
                 warm=None, force: bool = False):
        t0 = time.perf_counter()
        if solver is not None:
            problem = dataclasses.replace(problem, solver=solver)
        self.solver_override = solver
        problem, self.method_reason = resolve(problem)
        warm_guess = _warm_dict(warm, problem)  # its errors name the warm start, not the file
        try:
            self.size = check_size(problem, force=force)
            self.spec = solver_for(problem)
            self.guess = guess
            self.ocp = ocp_mod.build_ocp(problem, warm=warm_guess, guess=guess,
                                         solver=self.spec.name)
            self.built = self.ocp.builder.solver(self.spec)
        except InputError as exc:
            raise _with_source(exc, problem) from None
        self.build_time_s = time.perf_counter() - t0
        self.builds = 1
        self._fresh = True  # the builder holds the build problem's guesses
        self._build_reported = False
        self._retry_solvers: dict[str, Any] = {}

    @property
    def structure(self) -> tuple:
        return self.ocp.structure

    def resolve(self, problem: Problem) -> Problem:
        """``problem`` with this solver's override and ``"auto"`` method/solver resolved."""
        if self.solver_override is not None:
            problem = dataclasses.replace(problem, solver=self.solver_override)
        return resolve(problem)[0]

    def accepts(self, problem: Problem) -> bool:
        """Can this build solve ``problem`` (same structure)?"""
        return ocp_mod.structure_key(self.resolve(problem)) == self.ocp.structure

    def solve(self, problem: Problem | None = None, *, warm_start=None,
              verify_solution: bool = True) -> ApproachResult:
        """Solve for ``problem`` (default: the build's), warm-started from ``warm_start`` (an
        :class:`ApproachResult` of this structure: primal-dual warm start; a JSON dict, checked
        by :func:`validate_warm_start`, or a result of another structure: its trajectory as
        the initial guess)."""
        ocp = self.ocp
        t_start = time.perf_counter()
        if problem is not None and problem is not ocp.problem:
            problem = self.resolve(problem)
        target = problem if problem is not None else ocp.problem
        warm = _warm_dict(warm_start, target)
        if problem is not None and (problem is not ocp.problem or not self._fresh):
            ocp.update(problem, warm=warm, guess=self.guess)
        elif warm_start is not None and not _same_structure(warm_start, ocp):
            ocp.update(ocp.problem, warm=warm, guess=self.guess)
        self._fresh = False
        problem = ocp.problem
        update_time = time.perf_counter() - t_start

        x0 = lam_x = lam_g = None
        active = {ci: np.zeros(len(pts)) for ci, (_, pts) in ocp.gates.items()}
        if _same_structure(warm_start, ocp):
            x0, lam_x, lam_g = warm_start.w, warm_start.lam_x, warm_start.lam_g
            # range-gated rows active where the warm trajectory was inside the range
            for ci, (name, pts) in ocp.gates.items():
                active[ci] = _gate_points(ocp, ci, pts, x0).astype(float)
                ocp.builder.set_parameter(name, active[ci])
        sol = self.built.solve(x0=x0, lam_x0=lam_x, lam_g0=lam_g)
        solve_time = sol.stats.get("t_wall_total", None)
        solve_time = time.perf_counter() - t_start - update_time if solve_time is None else \
            float(solve_time)
        iters = iterations(sol.stats)

        # Range-gated constraints (plume impingement): activate their rows where the
        # trajectory is inside the range and re-solve from the last point (primal-dual),
        # until the set of points inside stops growing.
        plume_rounds = 0
        while ocp.gates:
            grew = False
            for ci, (name, pts) in ocp.gates.items():
                inside = _gate_points(ocp, ci, pts, sol.w)
                new = inside & (active[ci] == 0)
                if new.any():
                    active[ci][new] = 1.0
                    ocp.builder.set_parameter(name, active[ci])
                    grew = True
            if not grew or plume_rounds >= 8:
                break
            t_b = time.perf_counter()
            sol = self.built.solve(x0=sol.w, lam_x0=sol.lam_x, lam_g0=sol.lam_g)
            solve_time += _solve_seconds(sol, time.perf_counter() - t_b)
            iters += iterations(sol.stats)
            plume_rounds += 1
        build_time = 0.0 if self._build_reported else self.build_time_s
        result = _result(ocp, self.spec.name, sol, iters, solve_time, build_time, plume_rounds,
                         tol=self.spec.tol)
        self._build_reported = True  # the build time goes with the first result only
        if result.status != "optimal" and _doubtful_claim(result, self.spec.tol):
            result, sol = self._retry(result, sol)
        result.method_reason = self.method_reason
        if verify_solution and result.status == "optimal":
            result.verification = verify(ocp.model, result.t_s, result.accel_m_s2,
                                         ocp.traj.control)
            add_dense_margins(result, result.duration_s)
            result = self._tighten(result, sol)
            _judge_verification(result)
        return result

    # ---------------------------------------------------------------- doubtful claims

    def _retry_plan(self, result: ApproachResult) -> list[tuple[str, Any, bool]]:
        """The retries of a doubtful infeasibility claim: (description, solver object,
        start from the last primal-dual point?)."""
        from rvd.transcription.solvers import Clarabel, Fatrop, Ipopt

        b, spec, problem = self.ocp.builder, self.spec, self.ocp.problem
        plan: list[tuple[str, Any, bool]] = []
        if isinstance(spec, Ipopt):
            plan.append((f"ipopt warm-started from that point with mu_init {RETRY_MU_INIT:g}",
                         dataclasses.replace(spec, warm_mu_init=RETRY_MU_INIT), True))
        common = {k: v for k, v in problem.solver_options.items() if k != "print_level"}
        if spec.name != "clarabel" and not b.conic_issues(first_only=True):
            plan.append(("clarabel (the problem is a second-order cone program)",
                         Clarabel(**common), False))
        elif (spec.name != "fatrop" and "fuel-l2" not in problem.objective_weights
              and not b.stage_structure_issues()):
            plan.append(("fatrop from that point", Fatrop(**common), False))
        elif isinstance(spec, Ipopt):
            plan.append(("ipopt from that point with nlp_scaling_method = 'none'",
                         spec.with_casadi_options({"ipopt.nlp_scaling_method": "none"}),
                         False))
        if not isinstance(spec, Ipopt):
            plan.append(("ipopt from that point", Ipopt(**common), False))
        return plan

    def _retry(self, result: ApproachResult, sol):
        """Retry a doubtful infeasibility claim (:func:`_doubtful_claim`) by
        :meth:`_retry_plan`; the first retry that solves gives the result (its message names
        it), else the original result becomes ``"failed"`` (not proven infeasible)."""
        ocp = self.ocp
        claim = (f"{result.solver} reported {result.return_status} at a point violating no "
                 f"constraint row by more than {result.max_scaled_violation:.2g} (scaled; "
                 f"solver tolerance {self.spec.tol:g})")
        iters, solve_time = result.iterations, result.solve_time_s
        tried = []
        for what, spec, primal_dual in self._retry_plan(result):
            t0 = time.perf_counter()
            try:
                built = self._retry_solvers.get(what)
                if built is None:
                    built = self._retry_solvers[what] = ocp.builder.solver(spec)
                new_sol = built.solve(x0=sol.w, lam_x0=sol.lam_x if primal_dual else None,
                                      lam_g0=sol.lam_g if primal_dual else None)
            except (InputError, RuntimeError) as exc:  # this solver cannot take it
                tried.append(f"{what}: {' '.join(str(exc).split())[:80]}")
                continue
            solve_time += time.perf_counter() - t0
            iters += iterations(new_sol.stats)
            new = _result(ocp, spec.name, new_sol, iters, solve_time, result.build_time_s, 0,
                          tol=spec.tol)
            tried.append(f"{what}: {new.status} ({new.return_status})")
            new.retries = list(tried)
            if new.status == "optimal":
                new.message = f"solved by a retry ({claim}; solved by {what})"
                return new, new_sol
        result.retries = tried
        result.status = "failed"
        result.message = (f"{claim}: not a proof of infeasibility, but the retries did not "
                          "solve it either (" + "; ".join(tried) + ")")
        return result, sol

    def _tighten(self, result: ApproachResult, sol) -> ApproachResult:
        """``enforce = "dense"``: while a constraint fails its dense check on the verified
        trajectory, tighten its rows by the shortfall of their row form (x 1.2, plus 1e-6 of
        the range scale) and re-solve from the last point (at most 6 rounds)."""
        ocp = self.ocp
        dense = [c for c in ocp.problem.constraints if c.enforce == "dense"]
        rounds, extra_iters, extra_time = 0, 0, 0.0
        while dense and rounds < 6 and result.status == "optimal":
            short = {c: result.dense_row_shortfall.get(c.label, 0.0) for c in dense
                     if not result.margins[c.label]["satisfied"]}
            if not short:
                break
            for c, amount in short.items():
                name = f"constraint[{c.index}].tightening"
                value = float(ocp.builder.parameter_value(name)[0])
                ocp.builder.set_parameter(name, value + 1.2 * max(amount, 0.0)
                                          + 1e-6 * ocp.range_scale)
            t0 = time.perf_counter()
            sol = self.built.solve(x0=sol.w, lam_x0=sol.lam_x, lam_g0=sol.lam_g)
            extra_time += _solve_seconds(sol, time.perf_counter() - t0)
            extra_iters += iterations(sol.stats)
            rounds += 1
            new = _result(ocp, self.spec.name, sol, result.iterations + extra_iters,
                          result.solve_time_s + extra_time, result.build_time_s, 0,
                          tol=self.spec.tol)
            new.method_reason = result.method_reason
            if new.status == "optimal":
                new.verification = verify(ocp.model, new.t_s, new.accel_m_s2, ocp.traj.control)
                add_dense_margins(new, new.duration_s)
            result = new
        if rounds:
            tight = ", ".join(f"{c.label} by {float(ocp.builder.parameter_value(f'constraint[{c.index}].tightening')[0]):.3g} {c.unit}" for c in dense)  # noqa: E501
            result.message += f" (tightened for the dense check over {rounds} re-solve(s): " \
                              f"{tight})"
        return result


def _solve_seconds(sol, wall: float) -> float:
    """The solver's own wall time when it reports one (so a solver instance constructed on
    first use, e.g. IPOPT's warm-start instance, counts as build, not solve), else ``wall``."""
    t = sol.stats.get("t_wall_total")
    return float(t) if t is not None else wall


def _doubtful_claim(result: ApproachResult, tol: float) -> bool:
    """An "infeasible" verdict at a point whose worst row violation (scaled) is at most
    :data:`ROUND_OFF` x the solver tolerance: the solver stalled, it proved nothing."""
    return (result.status == "infeasible" and math.isfinite(result.max_scaled_violation)
            and result.max_scaled_violation <= ROUND_OFF * tol)


def _judge_verification(result: ApproachResult) -> None:
    """An optimal result whose verification misses the problem's tolerances, whose
    ``enforce = "dense"`` constraints still fail between the nodes, or whose re-integration
    failed becomes ``"unverified"``; the message says what and by how much."""
    v = result.verification
    if result.status != "optimal" or not v:
        return
    p = result.problem
    misses = []
    if v.get("error"):
        misses.append(f"the truth-model re-integration failed ({v['error']})")
    else:
        for key, tol_key, unit in (("terminal_position_miss_m", "position_tolerance_m", "m"),
                                   ("terminal_velocity_miss_m_s", "velocity_tolerance_m_s",
                                    "m/s")):
            miss, tol = v[key], v[tol_key]
            if not miss <= tol:
                misses.append(f"the verified terminal {key.split('_')[1]} miss {miss:.4g} {unit} "
                              f"exceeds [verification] {tol_key} = {tol:g} {unit} by "
                              f"{miss - tol:.3g} {unit} ({miss / tol:.3g} x)")
    for c in p.constraints:
        m = result.margins.get(c.label)
        if c.enforce == "dense" and m is not None and not m["satisfied"]:
            worst = min(m["min_margin"], m.get("dense_min_margin", math.inf))
            misses.append(f"{c.label} (enforce = 'dense') is still violated by {-worst:.3g} "
                          f"{c.unit} on the verified trajectory")
    if misses:
        result.status = "unverified"
        result.message = "solved but not verified: " + "; ".join(misses)


def _with_source(exc: InputError, problem: Problem) -> InputError:
    """``exc`` with the problem file's path in front (once)."""
    source = getattr(problem, "source", "") or ""
    text = str(exc)
    if not source or source.startswith("<") or text.startswith(source):
        return exc
    return InputError(f"{source}: {text}")


def _warm_dict(warm, problem: Problem | None = None):
    """The warm start as the dict :func:`rvd.approach.ocp.guess_function` takes: an
    :class:`ApproachResult`'s trajectory as is, anything else through
    :func:`validate_warm_start` (against ``problem``)."""
    if warm is None:
        return None
    if isinstance(warm, ApproachResult):
        return {"t_s": warm.t_s, "position_m": warm.position_m,
                "velocity_m_s": warm.velocity_m_s}
    if problem is None:
        raise InputError("a warm-start dict needs the problem to check it against")
    return validate_warm_start(problem, warm)


def _same_structure(warm, ocp) -> bool:
    return (isinstance(warm, ApproachResult) and warm.w is not None
            and warm.structure == ocp.structure and warm.w.size == ocp.builder.n_w
            and warm.lam_g is not None and warm.lam_g.size == ocp.builder.n_g)


def _gate_points(ocp, ci: int, pts: list[int], w: np.ndarray) -> np.ndarray:
    """Which of a range-gated constraint's points are within 1.05 x its range (5 % catches
    points about to enter)."""
    c = next(c for c in ocp.problem.constraints if c.index == ci)
    positions = [ocp.quantities(ocp.traj.points[i].x, None)["r_ct_lvlh"] for i in pts]
    values = np.asarray(ocp.builder.value(ocp.expr(("gate", ci), lambda: ca.horzcat(*positions)),
                                          w), float).reshape(3, -1)
    return c.inside(values.T, factor=1.05)


def _result(ocp, name: str, sol, iters: int, solve_time: float, build_time: float,
            plume_rounds: int, tol: float = 1e-8) -> ApproachResult:
    problem, b, traj, ctrl = ocp.problem, ocp.builder, ocp.traj, ocp.ctrl
    w = sol.w
    scaled = _scaled_row_violations(ocp, w)
    max_scaled = float(np.max(scaled)) if scaled.size else 0.0
    violations = b.violations(w)
    max_violation = max((v.violation for v in violations), default=0.0)
    tol_violation = 1e-6 * max(1.0, ocp.range_scale) if name != "highs" else 1e-5 * ocp.range_scale
    status, ret = _status(name, sol.stats, max_violation, tol_violation)
    worst = _worst_by_group(ocp, w, scaled) if status != "optimal" else []
    message = ("solved" if status == "optimal"
               else _describe_failure(status, name, ret, worst, sol.stats, problem, max_scaled,
                                      tol))
    if plume_rounds and status == "optimal":
        message += f" (plume-impingement rows added over {plume_rounds} re-solve(s))"

    outputs = ocp.expr("outputs", lambda: [
        ca.vertcat(*traj.t), ca.horzcat(*traj.X), ca.horzcat(*[ctrl.accel(u) for u in traj.U]),
        ocp.objective_value])
    t_v, X_v, A_v, J_v = b.value(outputs, w)
    t = np.atleast_1d(np.asarray(t_v, float)).ravel()
    desc = ocp.model.description
    X = np.asarray(X_v, float).reshape(desc.nx, -1)
    A = np.asarray(A_v, float).reshape(3, -1).T
    h = np.diff(t)
    dv = delta_v(A, h, problem.thrust_limit, traj.control)
    magnitude = thrust_magnitude(A, problem.thrust_limit)
    peak = float(np.max(magnitude)) if magnitude.size else 0.0
    if not math.isfinite(peak):
        peak = math.nan
    # burning: above BURN_THRESHOLD of the plan's own peak (not of the limit, which may be
    # orders of magnitude above what the plan uses); a plan without thrust burns 0 s
    threshold = max(BURN_THRESHOLD * peak, 1e-12 * ctrl.max_accel)
    burn = burn_time(A, h, problem.thrust_limit, traj.control, threshold) \
        if math.isfinite(peak) else math.nan
    equivalent = dv / peak if peak > threshold else 0.0
    objective = float(J_v)
    result = ApproachResult(
        problem=problem, status=status, message=message, solver=name, return_status=ret,
        t_s=t, position_m=X[desc.slice("r_ct_lvlh")].T.copy(),
        velocity_m_s=X[desc.slice("v_ct_lvlh")].T.copy(), accel_m_s2=A,
        control_interpolation=traj.control, delta_v_m_s=dv, objective=objective,
        iterations=iters, solve_time_s=solve_time, build_time_s=build_time,
        max_constraint_violation=float(max_violation), burn_time_s=burn,
        peak_accel_m_s2=peak, worst_violations=worst, w=w, lam_x=sol.lam_x, lam_g=sol.lam_g,
        structure=ocp.structure, method=problem.horizon.method,
        equivalent_burn_time_s=float(equivalent), max_scaled_violation=max_scaled,
    )
    result.margins = constraint_margins(ocp, w)
    return result


def solve_problem(problem: Problem, *, warm_start: ApproachResult | dict | None = None,
                  solver: str | None = None, guess: str | None = None,
                  verify_solution: bool = True, force: bool = False) -> ApproachResult:
    """Build, solve and verify ``problem``; never raises on an infeasible, failed or
    unverified solve (the result's ``status`` says so), raises :class:`InputError` on bad
    input: a problem beyond the size limits (:mod:`rvd.approach.limits`; ``force=True`` lifts
    them), a warm-start dict that :func:`validate_warm_start` refuses."""
    approach = ApproachSolver(problem, solver=solver, guess=guess, warm=warm_start, force=force)
    return approach.solve(warm_start=warm_start, verify_solution=verify_solution)
