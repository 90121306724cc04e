r"""``[horizon] method = "auto"`` and ``[solver] name = "auto"``: the transcription and the
solver picked by problem class.

* **LP / QP**: linear dynamics (Clohessy-Wiltshire (2.20), or (2.15) on a fixed horizon, whose
  reference-orbit quantities are known functions of time), per-axis thrusters with the L1 fuel
  or the energy objective, no corridor constraint: every row is linear and the objective
  linear or quadratic in the decision variables. CW with held (ZOH) thrust is time
  invariant, so its exact zero-order-hold discretization (Van Loan) has no discretization
  error and, with the states eliminated, is the smallest LP; the time-varying linear model
  takes Radau collocation. Both go to HiGHS.
* **SOCP**: the same linear dynamics with norm thrust limits or the L2 fuel objective
  (:math:`\sigma \ge \|a\|`) and approach cones (:math:`\|r-a\| \le (r-a)\cdot\hat e /
  \cos\alpha`) as the only corridor rows: second-order cones, solved exactly by Clarabel
  (exact ZOH for CW without corridor rows, else Radau, whose optimum then equals Radau + IPOPT
  on the same NLP).
* **Everything else** (keep-out zones, closing-speed and plume rows are non-convex, the
  nonlinear model, a free final time): Radau collocation (the file's ``degree``, default 3)
  with IPOPT.

An explicit method or solver is kept as given; only ``"auto"`` is resolved.
:func:`resolve` returns the problem with both filled in and a one-line reason that the
summary and the JSON report.
"""

from __future__ import annotations

import dataclasses

from rvd.approach.problem import Problem

__all__ = ["AUTO", "resolve"]

AUTO = "auto"


def _is_lp_or_qp(problem: Problem, method: str) -> bool:
    linear = problem.model == "cw" or (problem.model == "linear" and not problem.horizon.free)
    return (linear and not problem.horizon.free and not problem.constraints
            and problem.thrust_limit == "per-axis"
            and set(problem.objective_weights) <= {"fuel-l1", "energy"}
            and (method != "exact-zoh" or problem.horizon.control == "zoh"))


#: constraint kinds that are second-order cones in the state (convex)
CONIC_CONSTRAINTS = ("approach-cone",)


def _is_socp(problem: Problem) -> bool:
    """Linear dynamics, fixed horizon, convex (conic) rows only, a conic objective."""
    linear = problem.model == "cw" or problem.model == "linear"
    return (linear and not problem.horizon.free
            and all(c.kind in CONIC_CONSTRAINTS for c in problem.constraints)
            and set(problem.objective_weights) <= {"fuel-l1", "fuel-l2", "energy"})


def resolve(problem: Problem) -> tuple[Problem, str]:
    """``problem`` with ``method`` and ``solver`` resolved, and why they were chosen."""
    hz = problem.horizon
    method, solver = hz.method, problem.solver
    if method != AUTO and solver != AUTO:
        return problem, "method and solver as given"
    reasons = []
    if method == AUTO:
        if (problem.model == "cw" and hz.control == "zoh" and not problem.constraints
                and (_is_lp_or_qp(problem, "exact-zoh") or _is_socp(problem))):
            method = "exact-zoh"
            reasons.append("CW with held thrust is linear time-invariant: exact ZOH (no "
                           "discretization error)")
        else:
            method = "radau"
            reasons.append(f"Radau collocation (degree {hz.degree})")
    if solver == AUTO:
        if _is_lp_or_qp(problem, method):
            solver = "highs"
            kind = "QP" if "energy" in problem.objective_weights else "LP"
            reasons.append(f"linear rows and a {'quadratic' if kind == 'QP' else 'linear'} "
                           f"objective: an {kind} for HiGHS")
        elif _is_socp(problem):
            solver = "clarabel"
            cones = ["thrust norm"] if (problem.thrust_limit == "norm"
                                        or "fuel-l2" in problem.objective_weights) else []
            cones += sorted({c.kind for c in problem.constraints})
            reasons.append(f"linear dynamics with second-order cones ({', '.join(cones)}): an "
                           "SOCP for Clarabel")
        else:
            solver = "ipopt"
            why = _nonlinear_reason(problem)
            reasons.append(f"{why}: IPOPT")
    resolved = dataclasses.replace(problem, horizon=dataclasses.replace(hz, method=method),
                                   solver=solver)
    return resolved, "; ".join(reasons)


def _nonlinear_reason(problem: Problem) -> str:
    if problem.model == "nonlinear":
        return "nonlinear dynamics (2.9)"
    if problem.horizon.free:
        return "free final time"
    if problem.constraints:
        kinds = sorted({c.kind for c in problem.constraints})
        return "nonlinear corridor rows (" + ", ".join(kinds) + ")"
    if problem.thrust_limit == "norm" or "fuel-l2" in problem.objective_weights:
        return "thrust-norm cone rows"
    return "non-quadratic objective"
