"""Solve an approach problem, explain failures, verify the answer against the truth model.

:func:`solve_problem` is the one entry point (the ``rvd solve`` command calls it): build the
OCP, run the solver (IPOPT by default, fatrop with the stage structure, or HiGHS for problems
that transcribe to an LP/QP), map the solver's status to ``"optimal" | "infeasible" |
"failed"`` with a diagnosis (which constraint group, at what time, by how much), then
re-integrate the returned controls with CVODES on the exact nonlinear model (2.9) and report
the terminal miss and the constraint margins in physical units.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from rvd.approach import ocp as ocp_mod
from rvd.approach.auto import resolve
from rvd.approach.dense import dense_margins, fly_dense
from rvd.approach.problem import Problem
from rvd.errors import InputError
from rvd.transcription.solvers import SOLVER_TYPES, iterations

SOLVERS = tuple(SOLVER_TYPES)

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
            "peak_accel_m_s2": self.peak_accel_m_s2,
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


#: points per interval of the dense check between nodes on the verified trajectory
DENSE_POINTS = 50


def verify(model: ocp_mod.ApproachModel, t: np.ndarray, accel: np.ndarray,
           interpolation: str, *, points_per_interval: int = DENSE_POINTS) -> dict[str, Any]:
    """Re-integrate the controls with CVODES on the exact nonlinear model (2.9), at
    ``points_per_interval`` points inside every interval as well as the nodes; the terminal
    miss, and (key ``"dense"``) the trajectory for the dense constraint check."""
    prob = model.problem
    traj = fly_dense(model.truth, model.truth_x0(), np.asarray(t, float), accel, interpolation,
                     points_per_interval=points_per_interval, rtol=1e-10, atol=1e-9)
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
    constraint's ``satisfied`` holds only if it holds at the nodes *and* between them."""
    traj = result.verification.pop("dense", None)
    if traj is None:
        return
    dense = dense_margins(result.problem.constraints, traj, horizon_s)
    for label, d in dense.items():
        m = result.margins.setdefault(label, {"min_margin": math.inf, "unit": d["unit"],
                                              "at_time_s": math.nan, "satisfied": True})
        m["dense_min_margin"] = d["min_margin"]
        m["dense_at_time_s"] = d["at_time_s"]
        m["node_satisfied"] = m["satisfied"]
        m["satisfied"] = bool(m["satisfied"] and d["satisfied"])


def constraint_margins(ocp: ocp_mod.ApproachOCP, w: np.ndarray) -> dict[str, dict[str, Any]]:
    """Smallest margin of each constraint over its points, in physical units (< 0: violated).

    Margins are evaluated with the exact (unsmoothed) norms; range-gated constraints only at
    the points inside their range."""
    traj, b = ocp.traj, ocp.builder
    out: dict[str, dict[str, Any]] = {}
    for c in ocp.problem.constraints:
        g = ocp.geometry(c)
        exprs, times = [], []
        for i in ocp_mod.constraint_points(ocp, c):
            pt = traj.points[i]
            m = c.margin(ocp.quantities(pt.x, pt.u), g, 0.0, 0.0)
            if c.range_gated:
                d = ocp.quantities(pt.x, None)["r_ct_lvlh"] - g["point_m"]
                m = ca.if_else(ca.norm_2(d) <= c.range_m, m, math.inf)
            exprs.append(m)
            times.append(pt.time)
        if not exprs:
            continue
        pair = ocp.expr(("margins", c.label), lambda e=exprs, t=times: [ca.vertcat(*e),
                                                                         ca.vertcat(*t)])
        values, t_vals = (np.atleast_1d(np.asarray(v, float)).ravel() for v in b.value(pair, w))
        k = int(np.argmin(values))
        out[c.label] = {"min_margin": float(values[k]), "unit": c.unit,
                        "at_time_s": float(t_vals[k]), "satisfied": bool(values[k] >= -1e-6)}
    return out


# --------------------------------------------------------------------------------------------
# Solving
# --------------------------------------------------------------------------------------------


def solver_for(problem: Problem, name: str | None = None):
    """The solver object of ``problem`` (``[solver]`` name and options, or ``name``)."""
    name = name or problem.solver
    if name not in SOLVER_TYPES:
        raise InputError(f"solver {name!r} is not one of {list(SOLVER_TYPES)}")
    return SOLVER_TYPES[name](**dict(problem.solver_options))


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


def _describe_failure(status: str, name: str, ret: str, worst: list[dict], stats: dict,
                      problem: Problem) -> str:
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
    if not worst:
        return head
    lines = [head + "; worst violated constraints, by group:"]
    for v in worst[:6]:
        lines.append(f"  {v['group']}: violated by {v['violation']:.4g} (physical units) at "
                     f"t = {v['time_s']:.1f} s")
    if any(v["group"] in ("dynamics", "final-state") for v in worst[:3]):
        lines.append(f"  (the dynamics cannot join the initial and final states: is "
                     f"thrust.max_accel_m_s2 = {problem.max_accel_m_s2:g} m/s^2 too small for "
                     "the duration, or a corridor too tight?)")
    return "\n".join(lines)


def _worst_by_group(ocp: ocp_mod.ApproachOCP, w: np.ndarray) -> list[dict]:
    worst = ocp.builder.worst_by_group(w)
    items = sorted(worst.values(), key=lambda v: -v.violation)
    out = []
    for v in items:
        if v.violation <= 0:
            continue
        t = v.time
        try:
            t_val = float(ocp.builder.value(t, w)) if not isinstance(t, float | int) else float(t)
        except Exception:  # noqa: BLE001 - a missing time is only cosmetic here
            t_val = math.nan
        out.append({"group": v.group, "stage": int(v.stage), "time_s": t_val,
                    "violation": float(v.violation)})
    return out


class ApproachSolver:
    """One approach-problem structure built once, solved many times.

    ``ApproachSolver(problem)`` transcribes ``problem`` into a parametric NLP and constructs
    its solver; :meth:`solve` solves it for ``problem`` or for any other problem of the same
    structure (:func:`rvd.approach.ocp.structure_key`: same model, method, grid, objective
    and constraint kinds) with new boundary states, horizon length, thrust limit, target
    orbit, corridor geometry or waypoint states, without rebuilding. A previous
    :class:`ApproachResult` of the same structure warm-starts IPOPT from its primal-dual point.

    Attributes:
        build_time_s: transcription and solver construction [s].
        builds: 1 (the number of NLP structures this object built).
    """

    def __init__(self, problem: Problem, *, solver: str | None = None, guess: str | None = None,
                 warm=None):
        t0 = time.perf_counter()
        if solver is not None:
            problem = dataclasses.replace(problem, solver=solver)
        self.solver_override = solver
        problem, self.method_reason = resolve(problem)
        self.spec = solver_for(problem)
        self.guess = guess
        self.ocp = ocp_mod.build_ocp(problem, warm=_warm_dict(warm), guess=guess,
                                     solver=self.spec.name)
        self.built = self.ocp.builder.solver(self.spec)
        self.build_time_s = time.perf_counter() - t0
        self.builds = 1
        self._fresh = True  # the builder holds the build problem's guesses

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
        :class:`ApproachResult` of this structure: primal-dual warm start; a JSON dict or a
        result of another structure: its trajectory as the initial guess)."""
        ocp = self.ocp
        t_start = time.perf_counter()
        if problem is not None and problem is not ocp.problem:
            problem = self.resolve(problem)
        if problem is not None and (problem is not ocp.problem or not self._fresh):
            ocp.update(problem, warm=_warm_dict(warm_start), guess=self.guess)
        elif warm_start is not None and not _same_structure(warm_start, ocp):
            ocp.update(ocp.problem, warm=_warm_dict(warm_start), guess=self.guess)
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
            solve_time += time.perf_counter() - t_b
            iters += iterations(sol.stats)
            plume_rounds += 1
        result = _result(ocp, self.spec.name, sol, iters, solve_time,
                         self.build_time_s if self.builds and not hasattr(self, "_reported")
                         else 0.0, plume_rounds)
        self._reported = True
        result.method_reason = self.method_reason
        if verify_solution and result.status == "optimal":
            result.verification = verify(ocp.model, result.t_s, result.accel_m_s2,
                                         ocp.traj.control)
            add_dense_margins(result, result.duration_s)
            result = self._tighten(result, sol)
        return result

    def _tighten(self, result: ApproachResult, sol) -> ApproachResult:
        """``enforce = "dense"``: while a constraint fails its dense check on the verified
        trajectory, tighten its rows by the shortfall (x 1.2, plus 1e-6 of the range scale)
        and re-solve from the last point (at most 6 rounds)."""
        ocp = self.ocp
        dense = [c for c in ocp.problem.constraints if c.enforce == "dense"]
        rounds, extra_iters, extra_time = 0, 0, 0.0
        while dense and rounds < 6 and result.status == "optimal":
            short = {c: -result.margins[c.label].get("dense_min_margin", 0.0) for c in dense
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
            extra_time += time.perf_counter() - t0
            extra_iters += iterations(sol.stats)
            rounds += 1
            new = _result(ocp, self.spec.name, sol, result.iterations + extra_iters,
                          result.solve_time_s + extra_time, result.build_time_s, 0)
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


def _warm_dict(warm):
    if isinstance(warm, ApproachResult):
        return {"t_s": warm.t_s, "position_m": warm.position_m,
                "velocity_m_s": warm.velocity_m_s}
    return warm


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
            plume_rounds: int) -> ApproachResult:
    problem, b, traj, ctrl = ocp.problem, ocp.builder, ocp.traj, ocp.ctrl
    w = sol.w
    violations = b.violations(w)
    max_violation = max((v.violation for v in violations), default=0.0)
    tol_violation = 1e-6 * max(1.0, ocp.range_scale) if name != "highs" else 1e-5 * ocp.range_scale
    status, ret = _status(name, sol.stats, max_violation, tol_violation)
    worst = _worst_by_group(ocp, w) if status != "optimal" else []
    message = ("solved" if status == "optimal"
               else _describe_failure(status, name, ret, worst, sol.stats, problem))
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
    thresh = 1e-3 * ctrl.max_accel
    a_inf = np.max(np.abs(A), axis=1)
    burning = a_inf > thresh if traj.control == "zoh" else np.maximum(a_inf[:-1], a_inf[1:]) > \
        thresh
    burn_time = float(np.sum(h[burning]))
    peak = float(np.max(np.linalg.norm(A, axis=1)) if problem.thrust_limit == "norm"
                 else np.max(a_inf))
    objective = float(J_v)
    result = ApproachResult(
        problem=problem, status=status, message=message, solver=name, return_status=ret,
        t_s=t, position_m=X[desc.slice("r_ct_lvlh")].T.copy(),
        velocity_m_s=X[desc.slice("v_ct_lvlh")].T.copy(), accel_m_s2=A,
        control_interpolation=traj.control, delta_v_m_s=dv, objective=objective,
        iterations=iters, solve_time_s=solve_time, build_time_s=build_time,
        max_constraint_violation=float(max_violation), burn_time_s=burn_time,
        peak_accel_m_s2=peak, worst_violations=worst, w=w, lam_x=sol.lam_x, lam_g=sol.lam_g,
        structure=ocp.structure, method=problem.horizon.method,
    )
    result.margins = constraint_margins(ocp, w)
    return result


def solve_problem(problem: Problem, *, warm_start: ApproachResult | dict | None = None,
                  solver: str | None = None, guess: str | None = None,
                  verify_solution: bool = True) -> ApproachResult:
    """Build, solve and verify ``problem``; never raises on an infeasible or failed solve
    (the result's ``status`` says so), raises :class:`InputError` on bad input."""
    approach = ApproachSolver(problem, solver=solver, guess=guess, warm=warm_start)
    return approach.solve(warm_start=warm_start, verify_solution=verify_solution)
