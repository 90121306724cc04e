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

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from rvd import gravity
from rvd.approach.problem import Problem
from rvd.dynamics import relative_motion as rm
from rvd.errors import InputError
from rvd.integrators import propagate
from rvd.modeling import ModelDescription
from rvd.orbit import Ephemeris, mean_motion, state_from_elements
from rvd.transcription import FreeTime, NLPBuilder, Trajectory, method_from, transcribe

#: Relative tolerance on times (waypoints on nodes, constraint windows).
TIME_TOL = 1e-9


# --------------------------------------------------------------------------------------------
# Dynamics and truth model of a problem
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ApproachModel:
    """The dynamics of one problem: its :class:`~rvd.modeling.ModelDescription` (``f(x,
    a_cmd_lvlh, p)`` with named blocks: ``r_ct_lvlh``, ``v_ct_lvlh``, and for the 13-state
    forms ``r_tgt_eci``, ``v_tgt_eci``, ``greenwich_angle``), the parameter values (an array,
    or ``p(t)`` for the time-varying reference quantities) and the truth model (the exact
    nonlinear form (2.9) in the problem's gravity field, 13 states) a solution is verified on.
    """

    problem: Problem
    field: gravity.GravityField
    description: ModelDescription
    p: object  # parameter values (array), or p(t) for time-varying reference quantities
    x0: np.ndarray
    x_tgt0_eci: np.ndarray
    mean_motion: float
    truth_model: ModelDescription

    @property
    def f(self) -> ca.Function:
        return self.description.f

    @property
    def truth(self) -> ca.Function:
        """The exact nonlinear relative motion (2.9), 13 states, a solution is verified on."""
        return self.truth_model.f

    @property
    def nx(self) -> int:
        return self.description.nx

    @property
    def carries_target(self) -> bool:
        """The target's inertial state rides along in x (free final time)."""
        d = self.description
        return d.has("r_tgt_eci") and d.vector_of("r_tgt_eci") == "x"

    def state(self, **blocks) -> np.ndarray:
        """A state vector from blocks by name (missing blocks: nan, i.e. free)."""
        x = np.full(self.nx, np.nan)
        for name, value in blocks.items():
            x[self.description.slice(name)] = value
        return x

    def truth_x0(self) -> np.ndarray:
        prob = self.problem
        return self.truth_model.pack("x", {
            "r_ct_lvlh": prob.initial_position_m, "v_ct_lvlh": prob.initial_velocity_m_s,
            "r_tgt_eci": self.x_tgt0_eci[0:3], "v_tgt_eci": self.x_tgt0_eci[3:6],
            "greenwich_angle": 0.0})

    def target_trajectory(self, t_grid) -> np.ndarray:
        """Target inertial state and Greenwich angle (7) at ``t_grid`` (CVODES truth)."""
        f_tgt = rm.inertial_point_function(self.field)
        return propagate(f_tgt, np.r_[self.x_tgt0_eci, 0.0], t_grid, rtol=1e-11, atol=1e-6)


@functools.lru_cache(maxsize=16)
def _field(gravity_name: str, degree: int | None) -> gravity.GravityField:
    if gravity_name == "egm96":
        return gravity.load_field("egm96", degree, degree)
    if degree is not None:
        raise InputError("target.gravity_degree applies to gravity = 'egm96' only")
    return gravity.load_field(gravity_name)


@functools.lru_cache(maxsize=32)
def _models(model: str, free: bool, gravity_name: str, degree: int | None):
    """The (cached) model description of a problem class and its truth model.

    CW: (2.20) with the mean motion as parameter. Free final time: the 13-state augmented
    form (the target orbit rides along in the state). Fixed final time: the 6-state form whose
    reference-orbit quantities (LVLH frame, rates, gravity gradient) are time-varying
    parameters (so the linear model (2.15) transcribes to an LP/QP)."""
    field = _field(gravity_name, degree)
    truth = rm.augmented_model("nonlinear", field)
    if model == "cw":
        return rm.cw_model(), truth
    if free:
        return rm.augmented_model(model, field), truth
    return rm.reference_parameter_model(model, field), truth


def build_model(problem: Problem) -> ApproachModel:
    tgt = problem.target
    field = _field(tgt.gravity, tgt.gravity_degree)
    x_tgt0 = state_from_elements(tgt.semi_major_axis_m, tgt.eccentricity, tgt.inclination_rad,
                                 tgt.raan_rad, tgt.arg_perigee_rad, tgt.true_anomaly_rad,
                                 field.mu)
    n = mean_motion(tgt.semi_major_axis_m, field.mu)
    description, truth = _models(problem.model, problem.horizon.free, tgt.gravity,
                                 tgt.gravity_degree)
    rel0 = {"r_ct_lvlh": problem.initial_position_m, "v_ct_lvlh": problem.initial_velocity_m_s}
    if description.has("n"):
        p = description.pack("p", {"n": n})
    elif description.time_varying_parameters:
        p = rm.reference_parameters(problem.model, field, Ephemeris(field, x_tgt0))
    else:
        p = np.zeros(description.n_p)
    model = ApproachModel(problem=problem, field=field, description=description, p=p,
                          x0=np.zeros(description.nx), x_tgt0_eci=x_tgt0, mean_motion=n,
                          truth_model=truth)
    extra = {}
    if model.carries_target:
        extra = {"r_tgt_eci": x_tgt0[0:3], "v_tgt_eci": x_tgt0[3:6], "greenwich_angle": 0.0}
    object.__setattr__(model, "x0", model.state(**rel0, **extra))
    return model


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
    """A transcribed approach problem, built once per structure (:func:`structure_key`):
    the builder, the trajectory, the names of its parameters, and :meth:`update` that sets
    them (and the bounds and guesses) for another problem of the same structure."""

    problem: Problem
    model: ApproachModel
    ctrl: ControlModel
    builder: NLPBuilder
    traj: Trajectory
    range_scale: float
    velocity_scale: float
    eps: float = 0.0
    structure: tuple = ()
    #: time-varying reference parameters: (parameter name, fraction of the horizon)
    reference_points: list = field(default_factory=list)
    #: per range-gated constraint index: (activation parameter name, point indices)
    gates: dict = field(default_factory=dict)
    _geometry: dict = field(default_factory=dict)
    _exprs: dict = field(default_factory=dict)
    #: the objective J = sum_k w_k J_k in physical units (unscaled)
    objective_value: object = None

    def expr(self, key, make):
        """An expression of the built NLP made once (``make()``) and kept, so that
        :meth:`NLPBuilder.value` evaluates it with one cached Function on every solve."""
        if key not in self._exprs:
            self._exprs[key] = make()
        return self._exprs[key]

    @property
    def duration_guess(self) -> float:
        return _horizon_length(self.problem)

    def update(self, problem: Problem, *, warm=None, guess: str | None = None) -> None:
        """Set parameters, bounds and guesses for ``problem`` (same structure)."""
        key = structure_key(problem)
        if key != self.structure:
            raise InputError("this OCP was built for another problem structure; build a new one")
        model = build_model(problem)
        b, grid = self.builder, self.traj.grid
        T = _horizon_length(problem)
        if b.has_parameter("horizon.duration_s"):
            b.set_parameter("horizon.duration_s", T)
        if b.has_parameter("target.mean_motion_rad_s"):
            b.set_parameter("target.mean_motion_rad_s", model.mean_motion)
        for name, fraction in self.reference_points:
            b.set_parameter(name, model.p(fraction * T))
        ctrl = control_model(problem)
        grid.set_control_bounds(ctrl.w_lb, ctrl.w_ub)
        if b.has_parameter("thrust.max_accel_m_s2"):
            b.set_parameter("thrust.max_accel_m_s2", ctrl.max_accel)
        for c in problem.constraints:
            for g, value in c.geometry_values().items():
                b.set_parameter(f"constraint[{c.index}].{g}", value)
        for wp in problem.waypoints:
            b.set_parameter(f"waypoint[{wp.index}].position_m", wp.position_m)
            if wp.velocity_m_s is not None:
                b.set_parameter(f"waypoint[{wp.index}].velocity_m_s", wp.velocity_m_s)
        for name, _ in self.gates.values():
            b.set_parameter(name, 0.0)
        for c in problem.constraints:
            if c.enforce == "dense":
                b.set_parameter(f"constraint[{c.index}].tightening", 0.0)
        grid.set_boundary(model.x0, _final_state(model))
        x_guess = guess_function(model, guess or problem.initial_guess, T, self.traj.N, warm)
        grid.set_guess(x_guess, _control_guess(ctrl), T_num=T)
        self.problem, self.model, self.ctrl = problem, model, ctrl

    def quantities(self, x, w) -> dict:
        """The named quantities a constraint or cost may ask for at a point."""
        d = self.model.description
        return {"r_ct_lvlh": d.get("r_ct_lvlh", x=x), "v_ct_lvlh": d.get("v_ct_lvlh", x=x),
                "a_cmd_lvlh": None if w is None else self.ctrl.accel(w)}

    def geometry(self, c) -> dict:
        """Constraint ``c``'s geometry parameters (symbols), by field name."""
        return self._geometry[c.index]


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
    """Variable scales by block: the problem's range and speed for the relative state, the
    orbit's radius and circular speed for the target's inertial state."""
    scales = {"r_ct_lvlh": range_scale, "v_ct_lvlh": velocity_scale}
    if model.carries_target:
        a = model.problem.target.semi_major_axis_m
        scales.update(r_tgt_eci=a, v_tgt_eci=math.sqrt(model.field.mu / a), greenwich_angle=1.0)
    return model.description.scale_vector("x", scales)


def guess_function(model: ApproachModel, kind: str, T: float, n_points: int, warm=None):
    """``x_guess(t)`` for the transcription: the relative part by ``kind`` (or from a
    previous solution ``warm``: dict with ``t_s``, ``position_m``, ``velocity_m_s``), the
    target part from the target's propagated orbit."""
    prob = model.problem
    r0, rf = np.asarray(prob.initial_position_m), np.asarray(prob.final_position_m)
    d = model.description
    x_rel0 = np.r_[d.get("r_ct_lvlh", x=model.x0), d.get("v_ct_lvlh", x=model.x0)]
    if warm is not None:
        t_w = np.asarray(warm["t_s"], float)
        xw = np.hstack([np.asarray(warm["position_m"]), np.asarray(warm["velocity_m_s"])])

        def relative(t):
            t = min(max(t, t_w[0]), t_w[-1])
            return np.array([np.interp(t, t_w, xw[:, i]) for i in range(6)])
    elif kind == "cw-natural":
        from scipy.linalg import expm

        A = rm.cw_matrices(model.mean_motion)[0]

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

    if not model.carries_target:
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


def structure_key(problem: Problem) -> tuple:
    """What fixes the NLP's structure: problems with equal keys share one build, and differ
    only in parameter values (boundary states, horizon length, thrust limit, target orbit,
    corridor geometry, waypoint positions)."""
    hz = problem.horizon
    timed = bool(problem.waypoints) or any(
        c.from_time_s > 0 or math.isfinite(c.to_time_s) for c in problem.constraints)
    return (
        problem.model, problem.target.gravity, problem.target.gravity_degree,
        problem.model == "cw" or problem.target.circular,
        hz.free, hz.intervals, hz.method, hz.degree if hz.method == "radau" else None,
        hz.control, hz.integrator, hz.substeps,
        # windows and waypoint times pick nodes: they fix the structure with the horizon
        (hz.duration_s if timed else None),
        tuple(sorted(problem.objective_weights.items())), problem.thrust_limit,
        tuple((type(c).__name__, c.index, c.enforce, c.from_time_s, c.to_time_s)
              for c in problem.constraints),
        tuple((w.time_s, w.velocity_m_s is not None) for w in problem.waypoints),
        problem.solver, tuple(sorted(problem.solver_options.items())),
    )


def _final_state(model: ApproachModel) -> np.ndarray:
    """The fixed final state (the relative blocks; the rest free)."""
    prob = model.problem
    return model.state(r_ct_lvlh=prob.final_position_m, v_ct_lvlh=prob.final_velocity_m_s)


def _control_guess(ctrl: ControlModel) -> np.ndarray:
    u_guess = np.where(ctrl.w_lb >= 0, 1e-3 * ctrl.max_accel, 0.0)
    if ctrl.kind == "l2":
        u_guess[3] = 1e-3 * ctrl.max_accel
    return u_guess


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
            if not c.state_only:
                continue  # involves thrust, not the state
            if v is None and "v_ct_lvlh" in c.needs:
                continue
            if t is not None and not c.in_window(t, T):
                continue
            q = {"r_ct_lvlh": ca.DM(r), "v_ct_lvlh": ca.DM(v if v is not None else np.zeros(3)),
                 "a_cmd_lvlh": ca.DM.zeros(3)}
            margin = float(c.margin(q, None, eps, 1e-12))
            if margin < -1e-9 * max(1.0, abs(margin)):
                raise InputError(f"the {label} violates {c.label} by {-margin:.6g} {c.unit}")


def build_ocp(problem: Problem, *, warm=None, guess: str | None = None,
              sym=ca.SX, solver: str | None = None) -> ApproachOCP:
    """Transcribe ``problem`` into a parametric NLP (builder + trajectory), ready to solve.

    Parameters of the built NLP (re-set by :meth:`ApproachOCP.update`): the horizon length
    (fixed final time), the target's mean motion (CW) or the reference-orbit quantities at
    every point (time-varying models), the thrust limit, every constraint's geometry and the
    waypoints' states; boundary states and control limits are bounds. ``"auto"`` method and
    solver are resolved first (:mod:`rvd.approach.auto`)."""
    from rvd.approach.auto import resolve

    if solver is not None and problem.solver == "auto":
        problem = dataclasses.replace(problem, solver=solver)
    problem = resolve(problem)[0]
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
            if c.from_time_s > 0 or math.isfinite(c.to_time_s):
                raise InputError(f"{c.label}: from_time_s/to_time_s need a fixed "
                                 "horizon.duration_s (the objective minimizes time)")
    builder = NLPBuilder(sym)
    f_w = controlled_dynamics(model, ctrl)
    x_scale = _state_scale(model, range_scale, velocity_scale)
    u_scale = np.full(ctrl.nw, ctrl.max_accel)
    x_final = _final_state(model)
    x_guess = guess_function(model, guess or problem.initial_guess, T_len, N, warm)
    reference_points: list = []
    if hz.free:
        T = FreeTime(lb=max(hz.min_duration_s, 1e-3 * hz.max_duration_s), ub=hz.max_duration_s,
                     init=hz.max_duration_s)
    else:
        T = builder.parameter("horizon.duration_s", value=T_len)
    if problem.model == "cw":
        p = builder.parameter("target.mean_motion_rad_s", value=model.mean_motion)
    elif callable(model.p):
        n_ref = model.f.numel_in(2)

        by_time: dict = {}

        def p(t_nominal: float):
            # one parameter per distinct point time, its value set from the ephemeris
            key = round(t_nominal / T_len, 12)
            if key not in by_time:
                name = f"reference[{len(reference_points)}]"
                reference_points.append((name, t_nominal / T_len))
                by_time[key] = builder.parameter(name, n_ref, value=model.p(t_nominal))
            return by_time[key]
    else:
        p = ca.DM(model.p)

    # Exact ZOH without state path constraints: eliminate the states (condensed LP/QP, the
    # smallest and fastest form); fatrop needs the stagewise structure.
    condensed = (hz.method == "exact-zoh" and not problem.constraints
                 and solver != "fatrop")
    scheme = method_from(hz.method, degree=hz.degree, integrator=hz.integrator,
                         substeps=hz.substeps)
    traj = transcribe(
        builder, f_w, method=scheme, N=N, T=T, T_guess=T_len, x_scale=x_scale,
        u_scale=u_scale, p=p, control=hz.control, x_guess=x_guess, u_guess=_control_guess(ctrl),
        u_lb=ctrl.w_lb, u_ub=ctrl.w_ub, x_initial=model.x0, x_final=x_final,
        layout="condensed" if condensed else "stagewise",
    )
    ocp = ApproachOCP(problem=problem, model=model, ctrl=ctrl, builder=builder, traj=traj,
                      range_scale=range_scale, velocity_scale=velocity_scale, eps=eps,
                      structure=structure_key(problem), reference_points=reference_points)
    for c in problem.constraints:
        ocp._geometry[c.index] = {
            g: builder.parameter(f"constraint[{c.index}].{g}", v.size, value=v)
            for g, v in c.geometry_values().items()}
    _add_thrust_limits(ocp)
    _add_waypoints(ocp)
    _add_path_constraints(ocp)
    _add_objective(ocp)
    return ocp


def _add_thrust_limits(ocp: ApproachOCP) -> None:
    ctrl, b = ocp.ctrl, ocp.builder
    if ctrl.kind != "l2" and ctrl.limit != "norm":
        return  # per-axis limits are bounds
    a_max = b.parameter("thrust.max_accel_m_s2", value=ctrl.max_accel)
    a2 = ctrl.max_accel**2
    for k, w in enumerate(ocp.traj.U):
        stage = k  # U[k] is a stage-k quantity (node N for linear controls)
        a = ctrl.accel(w)
        # the cone ||a|| <= sigma (L2) or ||a|| <= a_max (norm limit); NLP solvers see
        # sigma^2 >= a.a with 0 <= sigma <= a_max: degenerate on coast arcs (IPOPT needs
        # ~100 iterations), but the smoothed sigma >= sqrt(a.a + eps^2) - eps is worse: its
        # 1/eps curvature at a = 0 stalls IPOPT for any eps small enough to be exact. A conic
        # solver (Clarabel) takes the exact cone.
        t = w[3] if ctrl.kind == "l2" else a_max
        b.second_order_cone(t, a, nlp_form=t**2 - ca.dot(a, a), group="thrust-norm",
                            stage=stage, time=ocp.traj.t[k], scale=a2,
                            cone_scale=ctrl.max_accel)


def _add_waypoints(ocp: ApproachOCP) -> None:
    prob, traj, b = ocp.problem, ocp.traj, ocp.builder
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
        r_wp = b.parameter(f"{group}.position_m", 3, value=wp.position_m)
        q = ocp.quantities(x, None)
        b.constraint(q["r_ct_lvlh"] - r_wp, group=group, stage=k, time=traj.t[k],
                     scale=ocp.range_scale)
        if wp.velocity_m_s is not None:
            v_wp = b.parameter(f"{group}.velocity_m_s", 3, value=wp.velocity_m_s)
            b.constraint(q["v_ct_lvlh"] - v_wp, group=group, stage=k, time=traj.t[k],
                         scale=ocp.velocity_scale)


def _scale_of(ocp: ApproachOCP, c) -> float:
    return {"range": ocp.range_scale, "velocity": ocp.velocity_scale,
            "accel": ocp.ctrl.max_accel}[c.scale_kind]


def constraint_points(ocp: ApproachOCP, c) -> list[int]:
    """Indices of the trajectory points where ``c`` is enforced (its time window; never the
    fixed initial state, checked before the solve)."""
    T = ocp.duration_guess
    out = []
    for i, pt in enumerate(ocp.traj.points):
        if i == 0 and c.state_only:
            continue
        t_num = ocp.traj.grid.numeric_time_of(pt.time)  # nan: free time (full windows)
        if not math.isfinite(t_num) or c.in_window(t_num, T):
            out.append(i)
    return out


def _row_function(c, eps: float, eps_a: float) -> ca.Function:
    """``(r, v, a, geometry..., delta) -> (margin - delta[, t, v])`` of constraint ``c`` as
    one SX Function, called at every point (one graph copy per point instead of rebuilding
    the expression in Python). The cone form (for conic solvers) is tightened by ``delta +
    eps`` like the smoothed NLP form, so that a conic solver's feasibility tolerance does not
    show as a (sub-micrometre) violation."""
    q = {name: ca.SX.sym(name, 3) for name in ("r_ct_lvlh", "v_ct_lvlh", "a_cmd_lvlh")}
    g = {name: ca.SX.sym(name, v.size) for name, v in c.geometry_values().items()}
    delta = ca.SX.sym("tightening")
    outputs = [c.margin(q, g, eps, eps_a) - delta]
    if hasattr(c, "cone"):
        outputs += list(c.cone(q, g, delta + eps))
    name = f"rvd_{c.kind.replace('-', '_')}_row"
    return ca.Function(name, [*q.values(), *g.values(), delta], outputs)


def _add_path_constraints(ocp: ApproachOCP) -> None:
    traj, b = ocp.traj, ocp.builder
    eps_a = 1e-9 * ocp.ctrl.max_accel
    for c in ocp.problem.constraints:
        g = ocp.geometry(c)
        points = constraint_points(ocp, c)
        big = 0.0
        if c.range_gated:
            # Range-gated rows exist at every point of the window, each relaxed by an
            # activation parameter s_j in {0, 1}: m_j + (1 - s_j) * big >= 0 (big bounds |m|,
            # so an inactive row always holds). The solver sets s_j = 1 where the trajectory
            # comes within range and re-solves: no rebuild.
            name = f"constraint[{c.index}].active"
            s_act = b.parameter(name, len(points), value=0.0)
            ocp.gates[c.index] = (name, points)
            big = 4.0 * ocp.ctrl.max_accel
        # enforce = "dense": a tightening delta >= 0 (a parameter, raised by the solver until
        # the check between the nodes on the verified trajectory holds)
        delta = (b.parameter(f"constraint[{c.index}].tightening", value=0.0)
                 if c.enforce == "dense" else 0.0)
        row = _row_function(c, ocp.eps, eps_a)
        g_args = [g[name] for name in c.geometry]
        for j, i in enumerate(points):
            pt = traj.points[i]
            q = ocp.quantities(pt.x, pt.u)
            out = row.call([q["r_ct_lvlh"], q["v_ct_lvlh"], q["a_cmd_lvlh"], *g_args, delta])
            margin = out[0]
            if c.range_gated:
                margin = margin + (1.0 - s_act[j]) * big
            cone = (out[1], out[2]) if len(out) == 3 else None
            if cone is not None:
                # the exact second-order cone for a conic solver; NLP solvers get the margin
                b.second_order_cone(*cone, nlp_form=margin, group=c.label, stage=pt.stage,
                                    time=pt.time, scale=_scale_of(ocp, c))
            else:
                b.constraint(margin, lb=0.0, ub=math.inf, group=c.label, stage=pt.stage,
                             time=pt.time, scale=_scale_of(ocp, c))


def objective_terms(ocp: ApproachOCP) -> dict[str, tuple]:
    """Each objective term as (physical expression, reference size for scaling), by kind."""
    return {term.kind: term.expression(ocp) for term in ocp.problem.objective_terms}


def _add_objective(ocp: ApproachOCP) -> None:
    r"""Minimize :math:`J = \sum_k w_k J_k` in physical units (m/s, m^2/s^3, s), scaled by
    :math:`\sum_k w_k J_k^{ref}` so the solver sees an O(1) objective."""
    parts = [(term.weight, *term.expression(ocp)) for term in ocp.problem.objective_terms]
    total = sum(w * expr for w, expr, _ in parts)
    ref = sum(w * size for w, _, size in parts)
    ocp.objective_value = total
    ocp.builder.minimize(total, scale=ref)
