r"""Assembly of the approach optimal-control problem from a :class:`rvd.config.Problem`.

Dynamics (the problem's ``[dynamics] model``):

* ``"cw"``: Clohessy-Wiltshire, henderson_1992_nasa_cr185676 Eq. (2.20), state
  ``x_ct_lvlh`` (6), parameter the target's mean motion;
* ``"linear"``: (2.15) with the gravity field's :math:`\bar P_x`, :math:`W`, :math:`\dot W`
  along the target's own (possibly elliptic, J2-perturbed) orbit;
* ``"nonlinear"``: the exact difference form (2.9).

The last two carry the target's inertial state and the Greenwich angle in the state
(:func:`rvd.dynamics.relative_motion.augmented_function`, 13 states; Henderson Appendix A
states 27-32), fixed at t = 0 by the target's orbital elements.

Controls: the decision control ``w`` depends on the objective's thruster model, and the
applied specific force :math:`a` [m/s^2, LVLH] is a linear map of it:

* per-axis thrusters with the L1 fuel objective: :math:`w = (a^+, a^-)`, :math:`a = a^+ - a^-`,
  :math:`0 \le a^\pm \le a_{max}`, fuel :math:`\int \sum_i (a_i^+ + a_i^-)\,dt` (the smooth
  slack form of :math:`\int \|a\|_1 dt`, exact at the optimum);
* one gimballed thruster with the L2 fuel objective: :math:`w = (a, \sigma)`,
  :math:`\sigma^2 \ge a\cdot a`, :math:`0\le\sigma\le a_{max}`, fuel :math:`\int\sigma\,dt`;
* otherwise :math:`w = a`, with :math:`|a_i| \le a_{max}` (per-axis) or
  :math:`a\cdot a\le a_{max}^2` (norm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from rvd import gravity
from rvd.approach import constraints as cons
from rvd.config import Problem
from rvd.dynamics import relative_motion as rm
from rvd.errors import InputError
from rvd.integrators import propagate
from rvd.orbit import Ephemeris, mean_motion, state_from_elements
from rvd.transcription import FreeTime, NLPBuilder, Trajectory, transcribe

#: Relative tolerance on times (waypoints on nodes, constraint windows).
TIME_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# Dynamics and truth model of a problem
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ApproachModel:
    """The dynamics of one problem, in the ``f(x, a_cmd_lvlh, p)`` form.

    ``x`` is ``x_ct_lvlh`` (6) for CW, else the 13-state augmented vector; ``truth`` is the
    exact nonlinear model (2.9) in the problem's gravity field, always 13 states, used to
    verify a solution.
    """

    problem: Problem
    field: gravity.GravityField
    f: ca.Function
    p: object  # parameter values (array), or p(t) for time-varying reference quantities
    x0: np.ndarray
    x_tgt0_eci: np.ndarray
    mean_motion: float
    truth: ca.Function

    @property
    def nx(self) -> int:
        return int(self.f.size1_in(0))

    @property
    def augmented(self) -> bool:
        return self.nx == 13

    def truth_x0(self) -> np.ndarray:
        rel0 = np.r_[self.problem.initial_position_m, self.problem.initial_velocity_m_s]
        return np.r_[rel0, self.x_tgt0_eci, 0.0]

    def target_trajectory(self, t_grid) -> np.ndarray:
        """Target inertial state and Greenwich angle (7) at ``t_grid`` (CVODES truth)."""
        f_tgt = rm.inertial_point_function(self.field)
        return propagate(f_tgt, np.r_[self.x_tgt0_eci, 0.0], t_grid, rtol=1e-11, atol=1e-6)


def build_model(problem: Problem) -> ApproachModel:
    tgt = problem.target
    if tgt.gravity == "egm96":
        field = gravity.load_field("egm96", tgt.gravity_degree, tgt.gravity_degree)
    else:
        if tgt.gravity_degree is not None:
            raise InputError("target.gravity_degree applies to gravity = 'egm96' only")
        field = gravity.load_field(tgt.gravity)
    x_tgt0 = state_from_elements(tgt.semi_major_axis_m, tgt.eccentricity, tgt.inclination_rad,
                                 tgt.raan_rad, tgt.arg_perigee_rad, tgt.true_anomaly_rad,
                                 field.mu)
    n = mean_motion(tgt.semi_major_axis_m, field.mu)
    rel0 = np.r_[problem.initial_position_m, problem.initial_velocity_m_s]
    if problem.model == "cw":
        f, p, x0 = rm.cw_autonomous_function(), np.array([n]), rel0
    elif problem.horizon.free:
        # free final time: the target orbit rides along in the state (13 states)
        f = rm.augmented_function(problem.model, field)
        p, x0 = np.zeros(0), np.r_[rel0, x_tgt0, 0.0]
    else:
        # fixed final time: the target orbit is a known function of time, so its LVLH frame,
        # rates and gravity gradient enter as time-varying parameters (6 states; the
        # linear model (2.15) then transcribes to an LP/QP)
        f, p = _time_varying_dynamics(problem.model, field, Ephemeris(field, x_tgt0))
        x0 = rel0
    truth = rm.augmented_function("nonlinear", field)
    return ApproachModel(problem=problem, field=field, f=f, p=p, x0=x0, x_tgt0_eci=x_tgt0,
                         mean_motion=n, truth=truth)


def _time_varying_dynamics(model: str, field: gravity.GravityField, ephemeris: Ephemeris):
    """``f(x_ct_lvlh, a_cmd_lvlh, p)`` with the reference-orbit quantities in ``p``, and the
    callable ``p(t)`` that supplies them from the target ephemeris.

    ``"linear"``: p = (px_lvlh (9, column-major), omega_lvlh, omegadot_lvlh), Henderson
    (2.15); ``"nonlinear"``: p = (x_tgt_eci, greenwich_angle), the exact form (2.9)."""
    x = ca.SX.sym("x_ct_lvlh", 6)
    a = ca.SX.sym("a_cmd_lvlh", 3)
    ref = rm.reference_function(field)
    if model == "linear":
        p = ca.SX.sym("p", 15)
        xdot = rm.linear_function()(x, a, ca.reshape(p[0:9], 3, 3), p[9:12], p[12:15])

        def p_of_t(t):
            state = ephemeris.state(t)
            _, omega, omega_dot, _, _, px = ref(state[0:6], state[6])
            return np.r_[np.asarray(px).ravel(order="F"), np.asarray(omega).ravel(),
                         np.asarray(omega_dot).ravel()]
    else:
        p = ca.SX.sym("p", 7)
        xdot = rm.relative_function("nonlinear", field)(x, a, p[0:6], p[6])[0]

        def p_of_t(t):
            return ephemeris.state(t)
    f = ca.Function(f"rvd_rel_{model}_{field.c_name}_tv_xdot", [x, a, p], [xdot],
                    ["x", "u", "p"], ["xdot"])
    return f, p_of_t


# --------------------------------------------------------------------------------------------
# Control parametrization
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ControlModel:
    """How the decision control ``w`` maps to the applied acceleration and the fuel rate."""

    kind: str  # "l1" | "l2" | "plain"
    nw: int
    w_lb: np.ndarray
    w_ub: np.ndarray
    max_accel: float
    limit: str

    def accel(self, w):
        """Applied specific force :math:`a` [m/s^2, LVLH] of ``w``."""
        if self.kind == "l1":
            return w[0:3] - w[3:6]
        return w[0:3]

    def fuel_rate(self, w):
        r"""Integrand of the fuel (delta-v) objective: :math:`\sum_i a_i^\pm` or :math:`\sigma`."""
        if self.kind == "l1":
            return ca.sum1(w)
        if self.kind == "l2":
            return w[3]
        raise ValueError("no fuel objective for this control model")


def control_model(problem: Problem) -> ControlModel:
    a = problem.max_accel_m_s2
    weights = problem.objective_weights
    if "fuel-l1" in weights:
        return ControlModel("l1", 6, np.zeros(6), np.full(6, a), a, problem.thrust_limit)
    if "fuel-l2" in weights:
        return ControlModel("l2", 4, np.r_[np.full(3, -a), 0.0], np.full(4, a), a,
                            problem.thrust_limit)
    return ControlModel("plain", 3, np.full(3, -a), np.full(3, a), a, problem.thrust_limit)


def controlled_dynamics(model: ApproachModel, ctrl: ControlModel) -> ca.Function:
    """``f(x, w, p)``: the model's dynamics with the decision control ``w``."""
    x = ca.SX.sym("x", model.nx)
    w = ca.SX.sym("w", ctrl.nw)
    p = ca.SX.sym("p", model.f.size1_in(2))
    xdot = model.f(x, ctrl.accel(w), p)
    return ca.Function(f"{model.f.name()}_{ctrl.kind}", [x, w, p], [xdot], ["x", "w", "p"],
                       ["xdot"])


# --------------------------------------------------------------------------------------------
# The OCP
# --------------------------------------------------------------------------------------------


@dataclass
class ApproachOCP:
    """A transcribed approach problem: the builder, the trajectory and what reads them."""

    problem: Problem
    model: ApproachModel
    ctrl: ControlModel
    builder: NLPBuilder
    traj: Trajectory
    range_scale: float
    velocity_scale: float
    eps: float = 0.0

    @property
    def duration_guess(self) -> float:
        return _horizon_length(self.problem)


def _horizon_length(problem: Problem) -> float:
    h = problem.horizon
    return h.duration_s if h.duration_s is not None else h.max_duration_s


def scales(problem: Problem, n: float) -> tuple[float, float]:
    """Range and velocity scales [m], [m/s] so that the NLP sees O(1) numbers."""
    pts = [problem.initial_position_m, problem.final_position_m]
    pts += [w.position_m for w in problem.waypoints]
    range_scale = max(10.0, *(float(np.linalg.norm(p)) for p in pts))
    T = _horizon_length(problem)
    speeds = [float(np.linalg.norm(problem.initial_velocity_m_s)),
              float(np.linalg.norm(problem.final_velocity_m_s))]
    velocity_scale = max(range_scale * n, range_scale / T, *speeds, 1e-3)
    return range_scale, velocity_scale


def _state_scale(model: ApproachModel, range_scale: float, velocity_scale: float) -> np.ndarray:
    rel = [range_scale] * 3 + [velocity_scale] * 3
    if not model.augmented:
        return np.array(rel)
    a = model.problem.target.semi_major_axis_m
    v = math.sqrt(model.field.mu / a)
    return np.array(rel + [a] * 3 + [v] * 3 + [1.0])


def guess_function(model: ApproachModel, kind: str, T: float, n_points: int, warm=None):
    """``x_guess(t)`` for the transcription: the relative part by ``kind`` (or from a
    previous solution ``warm``: dict with ``t_s``, ``position_m``, ``velocity_m_s``), the
    target part from the target's propagated orbit."""
    prob = model.problem
    r0, rf = np.asarray(prob.initial_position_m), np.asarray(prob.final_position_m)
    x_rel0 = model.x0[0:6]
    if warm is not None:
        t_w = np.asarray(warm["t_s"], float)
        xw = np.hstack([np.asarray(warm["position_m"]), np.asarray(warm["velocity_m_s"])])

        def relative(t):
            t = min(max(t, t_w[0]), t_w[-1])
            return np.array([np.interp(t, t_w, xw[:, i]) for i in range(6)])
    elif kind == "cw-natural":
        from scipy.linalg import expm

        from rvd.approach.convex import cw_matrices

        A = cw_matrices(model.mean_motion)[0]

        def relative(t):
            return expm(A * t) @ x_rel0
    elif kind == "zero":
        def relative(t):
            return np.zeros(6)
    else:  # straight-line, pushed out of keep-out zones
        v_line = (rf - r0) / T
        keep_out = [c for c in prob.constraints if c.kind.startswith("keep-out")]

        def relative(t):
            s = min(max(t / T, 0.0), 1.0)
            return np.r_[_detour(r0 + (rf - r0) * s, rf - r0, keep_out), v_line]

    if not model.augmented:
        return relative
    t_dense = np.linspace(0.0, T, max(4 * n_points, 16) + 1)
    tgt = model.target_trajectory(t_dense)

    def full(t):
        tc = min(max(t, 0.0), T)
        return np.r_[relative(t), [np.interp(tc, t_dense, tgt[:, i]) for i in range(7)]]

    return full


def _detour(r: np.ndarray, path: np.ndarray, keep_out) -> np.ndarray:
    """Move a guess point out of keep-out spheres/ellipsoids, perpendicular to the path (a
    straight-line guess through a keep-out zone would start the solver in the infeasible
    interior). A point on the path through the centre goes toward +z (R-bar, below the
    target: the side where a lower orbit helps a forward transfer)."""
    for c in keep_out:
        ctr = np.asarray(c.params["center_m"])
        semi = (np.full(3, c.params["radius_m"]) if c.kind == "keep-out-sphere"
                else np.asarray(c.params["semi_axes_m"]))
        q = (r - ctr) / semi
        if q @ q >= 1.2**2:
            continue
        d = r - ctr
        if np.linalg.norm(path) > 0:
            e = path / np.linalg.norm(path)
            d_perp = d - (d @ e) * e
        else:
            d_perp = d
        if np.linalg.norm(d_perp) < 1e-6 * semi.max():
            d_perp = np.array([0.0, 0.0, 1.0])
        q_perp = d_perp / semi
        along = d - d_perp
        # scale the perpendicular offset so that the point sits at 1.2x the zone's size
        q_along = along / semi
        need = max(1.2**2 - q_along @ q_along, 0.25)
        r = ctr + along + d_perp * np.sqrt(need / (q_perp @ q_perp))
    return r


def _in_window(params: dict, t: float, T: float) -> bool:
    tol = TIME_TOL * T
    return params["from_time_s"] - tol <= t <= params["to_time_s"] + tol


def constraint_margin(c, x, a, eps: float, eps_a: float):
    """Margin expression (>= 0 where it holds) of problem constraint ``c`` at a point."""
    r, v = x[0:3], x[3:6]
    prm = c.params
    if c.kind == "approach-cone":
        return cons.approach_cone_margin(r, ca.DM(prm["apex_m"]), ca.DM(prm["axis"]),
                                         prm["half_angle_rad"], eps)
    if c.kind == "keep-out-sphere":
        return cons.keep_out_sphere_margin(r, ca.DM(prm["center_m"]), prm["radius_m"], eps)
    if c.kind == "keep-out-ellipsoid":
        return cons.keep_out_ellipsoid_margin(r, ca.DM(prm["center_m"]), prm["semi_axes_m"],
                                              eps)
    if c.kind == "closing-speed":
        return cons.closing_speed_margin(r, v, ca.DM(prm["point_m"]), prm["slope_1_s"],
                                         prm["offset_m_s"], eps)
    if c.kind == "plume-impingement":
        return cons.plume_margin(r, a, ca.DM(prm["point_m"]), prm["half_angle_rad"], eps, eps_a)
    raise InputError(f"unknown constraint kind {c.kind!r}")  # pragma: no cover


def constraint_scale(ocp_scales: tuple[float, float, float], kind: str) -> float:
    range_scale, velocity_scale, accel_scale = ocp_scales
    if kind == "closing-speed":
        return velocity_scale
    if kind == "plume-impingement":
        return accel_scale
    return range_scale


def check_boundary_states(problem: Problem, eps: float) -> None:
    """An initial, final or waypoint state that violates a constraint is an input error."""
    T = _horizon_length(problem)
    checks = [("initial state", 0.0, problem.initial_position_m, problem.initial_velocity_m_s)]
    # a free final time has no known time: the final state is checked against every window
    checks.append(("final state", problem.horizon.duration_s, problem.final_position_m,
                   problem.final_velocity_m_s))
    for w in problem.waypoints:
        checks.append((f"waypoint[{w.index}]", w.time_s, w.position_m, w.velocity_m_s))
    for label, t, r, v in checks:
        for c in problem.constraints:
            if c.kind == "plume-impingement":
                continue  # involves thrust, not the state
            if v is None and c.kind == "closing-speed":
                continue
            if t is not None and not _in_window(c.params, t, T):
                continue
            x = ca.DM(np.r_[r, v if v is not None else np.zeros(3)])
            margin = float(constraint_margin(c, x, ca.DM.zeros(3), eps, 1e-12))
            if margin < -1e-9 * max(1.0, abs(margin)):
                unit = "m/s" if c.kind == "closing-speed" else "m"
                raise InputError(f"the {label} violates {c.label} by {-margin:.6g} {unit}")


def build_ocp(problem: Problem, *, warm=None, guess: str | None = None,
              sym=ca.SX, solver: str | None = None) -> ApproachOCP:
    """Transcribe ``problem`` into an NLP (builder + trajectory), ready to solve."""
    model = build_model(problem)
    ctrl = control_model(problem)
    hz = problem.horizon
    N = hz.intervals
    T_len = _horizon_length(problem)
    range_scale, velocity_scale = scales(problem, model.mean_motion)
    eps = 1e-6 * range_scale
    check_boundary_states(problem, eps)
    if hz.free:
        for c in problem.constraints:
            if c.params["from_time_s"] > 0 or math.isfinite(c.params["to_time_s"]):
                raise InputError(f"{c.label}: from_time_s/to_time_s need a fixed "
                                 "horizon.duration_s (the objective minimizes time)")
    f_w = controlled_dynamics(model, ctrl)
    x_scale = _state_scale(model, range_scale, velocity_scale)
    u_scale = np.full(ctrl.nw, ctrl.max_accel)
    x_final = np.full(model.nx, np.nan)
    x_final[0:6] = np.r_[problem.final_position_m, problem.final_velocity_m_s]
    x_guess = guess_function(model, guess or problem.initial_guess, T_len, N, warm)
    u_guess = np.where(ctrl.w_lb >= 0, 1e-3 * ctrl.max_accel, 0.0)
    if ctrl.kind == "l2":
        u_guess[3] = 1e-3 * ctrl.max_accel
    if hz.free:
        T = FreeTime(lb=max(hz.min_duration_s, 1e-3 * hz.max_duration_s), ub=hz.max_duration_s,
                     init=hz.max_duration_s)
    else:
        T = float(hz.duration_s)

    # Exact ZOH without state path constraints: eliminate the states (condensed LP/QP, the
    # smallest and fastest form); fatrop needs the stagewise structure.
    condensed = (hz.method == "exact-zoh" and not problem.constraints
                 and solver != "fatrop")
    builder = NLPBuilder(sym)
    traj = transcribe(
        builder, f_w, method=hz.method, N=N, T=T, x_scale=x_scale, u_scale=u_scale,
        p=model.p if callable(model.p) else ca.DM(model.p), degree=hz.degree,
        control=hz.control, integrator=hz.integrator,
        n_substeps=hz.substeps, x_guess=x_guess, u_guess=u_guess, u_lb=ctrl.w_lb,
        u_ub=ctrl.w_ub, x_initial=model.x0, x_final=x_final,
        layout="condensed" if condensed else "stagewise",
    )
    ocp = ApproachOCP(problem=problem, model=model, ctrl=ctrl, builder=builder, traj=traj,
                      range_scale=range_scale, velocity_scale=velocity_scale, eps=eps)
    _add_thrust_limits(ocp)
    _add_waypoints(ocp)
    _add_path_constraints(ocp)
    _add_objective(ocp)
    return ocp


def _add_thrust_limits(ocp: ApproachOCP) -> None:
    ctrl, b = ocp.ctrl, ocp.builder
    a2 = ctrl.max_accel**2
    for k, w in enumerate(ocp.traj.U):
        stage = k  # U[k] is a stage-k quantity (node N for linear controls)
        a = ctrl.accel(w)
        if ctrl.kind == "l2":
            # sigma^2 >= a.a with 0 <= sigma <= a_max: degenerate on coast arcs (IPOPT needs
            # ~100 iterations), but the smoothed sigma >= sqrt(a.a + eps^2) - eps is worse:
            # its 1/eps curvature at a = 0 stalls IPOPT for any eps small enough to be exact.
            b.constraint(w[3] ** 2 - ca.dot(a, a), lb=0.0, ub=math.inf, group="thrust-norm",
                         stage=stage, time=ocp.traj.t[k], scale=a2)
        elif ctrl.limit == "norm":
            b.constraint(a2 - ca.dot(a, a), lb=0.0, ub=math.inf, group="thrust-norm",
                         stage=stage, time=ocp.traj.t[k], scale=a2)


def _add_waypoints(ocp: ApproachOCP) -> None:
    prob, traj = ocp.problem, ocp.traj
    T = prob.horizon.duration_s
    for wp in prob.waypoints:
        k_float = wp.time_s / T * traj.N
        k = round(k_float)
        if abs(k - k_float) > 1e-6:
            raise InputError(
                f"waypoint[{wp.index}].time_s = {wp.time_s} s is not on the grid (interval "
                f"{T / traj.N:.6g} s): choose horizon.intervals so that it falls on a node")
        if k in (0, traj.N):
            raise InputError(f"waypoint[{wp.index}].time_s must be strictly inside the horizon")
        x = traj.X[k]
        group = f"waypoint[{wp.index}]"
        ocp.builder.constraint(x[0:3] - ca.DM(wp.position_m), group=group, stage=k,
                               time=wp.time_s, scale=ocp.range_scale)
        if wp.velocity_m_s is not None:
            ocp.builder.constraint(x[3:6] - ca.DM(wp.velocity_m_s), group=group, stage=k,
                                   time=wp.time_s, scale=ocp.velocity_scale)


def _add_path_constraints(ocp: ApproachOCP) -> None:
    prob, traj, b = ocp.problem, ocp.traj, ocp.builder
    T = ocp.duration_guess
    scl = (ocp.range_scale, ocp.velocity_scale, ocp.ctrl.max_accel)
    eps_a = 1e-9 * ocp.ctrl.max_accel
    for c in prob.constraints:
        if c.kind == "plume-impingement":
            continue  # range-gated: added by add_plume_constraints once ranges are known
        for i, pt in enumerate(traj.points):
            t_num = pt.time if isinstance(pt.time, float | int) else None
            if t_num is not None and not _in_window(c.params, float(t_num), T):
                continue
            if i == 0:
                continue  # the fixed initial state, checked before the solve
            margin = constraint_margin(c, pt.x, ocp.ctrl.accel(pt.u), ocp.eps, eps_a)
            b.constraint(margin, lb=0.0, ub=math.inf, group=c.label, stage=pt.stage,
                         time=pt.time, scale=constraint_scale(scl, c.kind))


def add_plume_constraints(ocp: ApproachOCP, inside: set[tuple[int, int]]) -> int:
    """Add the plume rows at the points ``(constraint index, point index)`` in ``inside``
    (the points within the constraint's range); returns how many were added."""
    prob, traj, b = ocp.problem, ocp.traj, ocp.builder
    eps_a = 1e-9 * ocp.ctrl.max_accel
    added = 0
    for c in prob.constraints:
        if c.kind != "plume-impingement":
            continue
        for i, pt in enumerate(traj.points):
            if (c.index, i) not in inside:
                continue
            margin = constraint_margin(c, pt.x, ocp.ctrl.accel(pt.u), ocp.eps, eps_a)
            b.constraint(margin, lb=0.0, ub=math.inf, group=c.label, stage=pt.stage,
                         time=pt.time, scale=ocp.ctrl.max_accel)
            added += 1
    return added


def objective_terms(ocp: ApproachOCP) -> dict[str, tuple]:
    """Each objective term as (physical expression, reference size for scaling)."""
    ctrl, traj = ocp.ctrl, ocp.traj
    T = ocp.duration_guess
    fuel_ref = max(ocp.velocity_scale, 1e-6)
    terms = {}
    for kind in ocp.problem.objective_weights:
        if kind in ("fuel-l1", "fuel-l2"):
            terms[kind] = (traj.quadrature(lambda x, w: ctrl.fuel_rate(w)), fuel_ref)
        elif kind == "energy":
            terms[kind] = (traj.quadrature(lambda x, w: ca.sumsqr(ctrl.accel(w))),
                           fuel_ref**2 / T)
        elif kind == "time":
            terms[kind] = (traj.T, T)
    return terms


def _add_objective(ocp: ApproachOCP) -> None:
    r"""Minimize :math:`J = \sum_k w_k J_k` in physical units (m/s, m^2/s^3, s), scaled by
    :math:`\sum_k w_k J_k^{ref}` so the solver sees an O(1) objective."""
    weights = ocp.problem.objective_weights
    terms = objective_terms(ocp)
    total = sum(weights[k] * terms[k][0] for k in weights)
    ref = sum(weights[k] * terms[k][1] for k in weights)
    ocp.builder.minimize(total, scale=ref)
