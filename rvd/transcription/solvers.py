r"""Solvers as objects with their own options, and the one place that constructs them.

A solver object (:class:`Ipopt`, :class:`Fatrop`, :class:`Highs`, :class:`Clarabel`) says
*how* to solve; a
:class:`BuiltSolver` is one such solver constructed once for one
:class:`~rvd.transcription.nlp.NLPBuilder` structure and then called many times with new
parameter values, bounds and initial points (rockit's ``to_function``, acados'
``AcadosOcpSolver`` play this role).

Warm starts (:meth:`BuiltSolver.solve` with ``lam_x0``/``lam_g0``): IPOPT is started from the
previous primal-dual point with a small barrier parameter (``warm_start_init_point``,
``mu_init`` :math:`10^{-6}` by default, bound pushes :math:`10^{-4}`), so that a neighbouring
solution costs a fraction of a cold start's iterations; a warm start that does not converge is
retried cold (both counted). IPOPT reads its options when it is
constructed, so the warm-start instance is a second solver built on first use; it is handed
the first instance's derivative Functions (:meth:`Ipopt.construct`), so it costs tens of
milliseconds, not a second construction. HiGHS (an
LP/QP solver) and fatrop take the primal point only; Clarabel (a conic interior-point method
for second-order cone programs, :mod:`rvd.transcription.conic`) takes no starting point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from rvd.errors import InputError

__all__ = ["SOLVER_TYPES", "BuiltSolver", "Clarabel", "Fatrop", "Highs", "Ipopt", "SolverSpec",
           "solver_spec"]


@dataclass(frozen=True)
class SolverSpec:
    """Options common to every solver; ``casadi_options`` are passed on unchanged."""

    max_iter: int = 3000
    tol: float = 1e-8
    print_level: int = 0
    casadi_options: Mapping[str, Any] = field(default_factory=dict)
    #: False: pass ``casadi_options`` alone (plus what the structure needs, e.g. fatrop's
    #: structure detection), without rvd's tuned defaults
    defaults: bool = True

    name: ClassVar[str] = ""
    #: solves only problems with linear constraints and a quadratic objective
    needs_qp: ClassVar[bool] = False
    #: a conic back-end: ``construct`` returns an object whose ``solve()`` gives the
    #: NLPSolution (no casadi solver call, no starting point)
    conic: ClassVar[bool] = False

    def with_casadi_options(self, opts: Mapping[str, Any]) -> SolverSpec:
        return replace(self, casadi_options={**self.casadi_options, **dict(opts)})

    def options(self, builder, warm: bool) -> dict[str, Any]:  # pragma: no cover - abstract
        raise NotImplementedError

    def construct(self, builder, opts: dict[str, Any]):
        return ca.nlpsol(f"rvd_{self.name}", self.name, builder.nlp(), opts)

    def _merge(self, opts: dict[str, Any], required: Mapping[str, Any] | None = None
               ) -> dict[str, Any]:
        if not self.defaults:
            opts = dict(required or {})
        for key, value in self.casadi_options.items():
            if "." in key:  # "ipopt.print_level" style
                head, tail = key.split(".", 1)
                opts.setdefault(head, {})[tail] = value
            else:
                opts[key] = value
        return opts


@dataclass(frozen=True)
class Ipopt(SolverSpec):
    """IPOPT (interior point), the default for non-convex and nonlinear problems.

    ``bound_relax_factor = 0``: the default 1e-8 relaxation lets bounded slacks undercut the
    true fuel. ``mu_strategy = "monotone"``: steadier on these problems than adaptive.
    """

    bound_relax_factor: float = 0.0
    mu_strategy: str = "monotone"
    #: IPOPT's default 0.1 leaves the degenerate L2 cone rows (sigma^2 >= a.a) reported
    #: infeasible (out_of_plane_correction, Radau N = 200: Infeasible_Problem_Detected, N =
    #: 300: Restoration_Failed) and stops ~1e-6 (relative) above the optimum on the L1
    #: problems; 1e-3 solves all shipped problems (casadi 3.8.2, measured)
    mu_init: float = 1e-3
    #: measured on the shipped problems warm-started from the solution at a 2 % longer
    #: horizon (iterations warm / cold, IPOPT, casadi 3.8.2): with mu_init 1e-6 and pushes
    #: 1e-4: elliptic 6/17, fly-around 6/25, R-bar cone 30/44, final approach 63/121, V-bar
    #: 4/11; with the former 1e-4 / 1e-6: 69/17 (the elliptic warm start was 4x worse than
    #: cold), 11/25, 36/44, 52/121, 8/11. Only the L2 problem's degenerate cone rows
    #: (sigma^2 >= a.a, out-of-plane) are better with the former (108/121 against 160/121):
    #: :func:`rvd.approach.solve.solver_for` picks those for fuel-l2.
    #: mu_init 1e-6 with pushes 1e-9 was worse on the L1/L2 problems (70/39, 374/92)
    warm_mu_init: float = 1e-6
    warm_bound_push: float = 1e-4

    name: ClassVar[str] = "ipopt"

    def options(self, builder, warm: bool) -> dict[str, Any]:
        ipopt = {"print_level": self.print_level, "sb": "yes", "max_iter": self.max_iter,
                 "tol": self.tol, "bound_relax_factor": self.bound_relax_factor,
                 "mu_strategy": self.mu_strategy, "mu_init": self.mu_init}
        if warm:
            push = self.warm_bound_push
            ipopt.update({"warm_start_init_point": "yes", "mu_init": self.warm_mu_init,
                          "warm_start_bound_push": push, "warm_start_bound_frac": push,
                          "warm_start_slack_bound_push": push,
                          "warm_start_slack_bound_frac": push,
                          "warm_start_mult_bound_push": push})
        # show_eval_warnings False: a NaN met during the iterations is IPOPT's to handle (it
        # backtracks, or stops with Invalid_Number_Detected); CasADi's own warning lines would
        # reach the user's terminal raw
        return self._merge({"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                            "show_eval_warnings": False})

    def construct(self, builder, opts: dict[str, Any]):
        """``casadi.nlpsol`` with IPOPT, sharing the derivative Functions of the builder.

        CasADi builds the gradient, constraint Jacobian and Lagrangian Hessian of the NLP
        (SX, symbolically) for every solver it constructs, and that is most of the build
        time. The first IPOPT instance of a builder structure builds them; every later one
        (the warm-start instance, the polish of a Clarabel solve, the retries of a doubtful
        claim) is handed the same Functions through nlpsol's ``grad_f``, ``jac_g`` and
        ``hess_lag`` options (:meth:`NLPBuilder.shared_functions`): the same numbers, none
        of the construction. Unless the options ask for them, ``lam_p`` (the parameters'
        multipliers, which rvd does not use) is not computed, so nlpsol does not build its
        ``nlp_grad`` Function (the Lagrangian's gradient in x and p, the largest of all).
        """
        opts = dict(opts)
        asked = ("calc_lam_p", "calc_lam_x", "calc_f", "calc_g", "calc_multipliers",
                 "no_nlp_grad")
        if not any(key in opts for key in asked):
            opts.update(calc_lam_p=False, no_nlp_grad=True)
        own = ("grad_f", "jac_g", "hess_lag")
        # the Hessian exists only with the exact one; the key keeps the two kinds apart
        hessian = str(opts.get("ipopt", {}).get("hessian_approximation", "exact"))
        shared = builder.shared_functions(("ipopt", hessian))
        if any(key in opts for key in own):  # the caller's own Functions: not shared
            return ca.nlpsol(f"rvd_{self.name}", self.name, builder.nlp(), opts)
        solver = ca.nlpsol(f"rvd_{self.name}", self.name, builder.nlp(), {**opts, **shared})
        if not shared:
            names = {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"}
            shared.update({key: solver.get_function(name) for key, name in names.items()
                           if solver.has_function(name)})
        return solver


@dataclass(frozen=True)
class Fatrop(SolverSpec):
    """fatrop: an interior-point method exploiting the stage structure (the builder emits
    variables and rows in stage order; see :mod:`rvd.transcription.nlp`)."""

    name: ClassVar[str] = "fatrop"

    def options(self, builder, warm: bool) -> dict[str, Any]:
        fatrop = {"print_level": self.print_level, "max_iter": self.max_iter, "tol": self.tol}
        required = {"structure_detection": "auto", "equality": builder.equality(),
                    "expand": True}
        return self._merge({"fatrop": fatrop, "print_time": False, "error_on_fail": False,
                            "show_eval_warnings": False,
                            **required}, required)


@dataclass(frozen=True)
class Highs(SolverSpec):
    """HiGHS for problems that transcribe to an LP or QP (``casadi.qpsol``)."""

    name: ClassVar[str] = "highs"
    needs_qp: ClassVar[bool] = True
    algorithm: str | None = None  # None: HiGHS' choice; "ipm", "simplex"
    #: HiGHS' presolve: ``None`` = off for an LP/QP of at most :data:`SMALL_ROWS` rows (the
    #: condensed exact-ZOH LP: 6 terminal rows, 6N variables, where presolve finds nothing
    #: to remove and takes half of the solve: 0.82 against 1.68 ms at N = 100, the same
    #: optimum and 6 simplex iterations, measured), HiGHS' default otherwise; or "on"/"off"
    presolve: str | None = None

    SMALL_ROWS: ClassVar[int] = 64

    def options(self, builder, warm: bool) -> dict[str, Any]:
        highs: dict[str, Any] = {"output_flag": bool(self.print_level)}
        if self.algorithm:
            highs["solver"] = self.algorithm
        presolve = self.presolve
        if presolve is None and self.defaults and builder.n_g <= self.SMALL_ROWS:
            presolve = "off"
        if presolve is not None:
            highs["presolve"] = presolve
        return self._merge({"print_time": False, "error_on_fail": False, "highs": highs})

    def construct(self, builder, opts: dict[str, Any]):
        return ca.qpsol("rvd_qp", "highs", builder.nlp(), opts)


@dataclass(frozen=True)
class Clarabel(SolverSpec):
    r"""Clarabel (conic interior point) for NLPs that are second-order cone programs in the
    scaled variables: convex quadratic objective, affine rows, and the cones of
    :meth:`~rvd.transcription.nlp.NLPBuilder.second_order_cone` (e.g. L2 fuel
    :math:`\sigma \ge \|a\|` on linear dynamics), solved exactly rather than in their smooth
    NLP form (:mod:`rvd.transcription.conic`).

    Clarabel stops on the duality gap and the feasibility residuals (``tol_gap_abs``,
    ``tol_gap_rel``, ``tol_feas``; 1e-9 here, Clarabel's defaults are 1e-8), not on ``tol``,
    which it does not use. ``max_iter`` and ``verbose`` (``print_level > 0``) always apply;
    ``settings`` are further ``clarabel.DefaultSettings`` fields, and so are the keys of
    ``casadi_options`` (the generic channel of :meth:`NLPBuilder.solve`; a ``"clarabel."``
    prefix is dropped).
    With ``defaults = False`` the three tolerances are Clarabel's own.
    """

    tol_gap_abs: float = 1e-9
    tol_gap_rel: float = 1e-9
    tol_feas: float = 1e-9
    #: finish with IPOPT on the NLP form when Clarabel stops short of its tolerances
    polish: bool = True
    settings: Mapping[str, Any] = field(default_factory=dict)

    name: ClassVar[str] = "clarabel"
    conic: ClassVar[bool] = True

    def options(self, builder, warm: bool) -> dict[str, Any]:
        opts: dict[str, Any] = {"max_iter": int(self.max_iter),
                                "verbose": bool(self.print_level)}
        if self.defaults:
            opts.update(tol_gap_abs=self.tol_gap_abs, tol_gap_rel=self.tol_gap_rel,
                        tol_feas=self.tol_feas)
        opts.update(self.settings)
        for key, value in self.casadi_options.items():
            opts[key.split(".", 1)[1] if key.startswith("clarabel.") else key] = value
        return opts

    def construct(self, builder, opts: dict[str, Any]):
        from rvd.transcription.conic import ConicSolver

        return ConicSolver(builder.conic_form(), opts)


#: name -> solver class: the one enumeration of solvers
SOLVER_TYPES: dict[str, type[SolverSpec]] = {cls.name: cls for cls in (Ipopt, Fatrop, Highs,
                                                                      Clarabel)}


def solver_spec(spec=None) -> SolverSpec:
    """A solver object from an object, a name or ``None`` (IPOPT)."""
    if spec is None:
        return Ipopt()
    if isinstance(spec, SolverSpec):
        return spec
    if isinstance(spec, str) and spec in SOLVER_TYPES:
        return SOLVER_TYPES[spec]()
    raise InputError(f"solver {spec!r} is not one of {list(SOLVER_TYPES)}")


def is_qp(builder) -> bool:
    """Linear constraints and a quadratic objective in the decision variables."""
    nlp = builder.nlp()
    x = nlp["x"]
    return bool(ca.is_linear(nlp["g"], x) and ca.is_quadratic(nlp["f"], x))


def iterations(stats: dict) -> int:
    """Solver iterations: IPOPT/fatrop ``iter_count``; HiGHS simplex + IPM iterations."""
    if stats.get("iter_count", -1) >= 0:
        return int(stats["iter_count"])
    return int(stats.get("simplex_iteration_count", 0)) + int(stats.get("ipm_iteration_count", 0))


class BuiltSolver:
    """One solver constructed for one builder structure; call :meth:`solve` many times.

    ``build_time_s`` is the construction time so far (the warm-start instance and a HiGHS
    fallback count when they are built).
    """

    def __init__(self, builder, spec: SolverSpec):
        self.builder = builder
        self.spec = spec
        self._version = builder._version
        self.build_time_s = 0.0
        if spec.needs_qp and not is_qp(builder):
            raise InputError(f"solver.name = {spec.name!r} needs a problem that transcribes to "
                             "an LP or QP (linear dynamics 'cw', fuel-l1 or energy objective, no "
                             "corridor constraints); use 'ipopt'")
        self._instances: dict[str, Any] = {}
        self._get("cold")
        t0 = time.perf_counter()
        builder.parameter_values()  # derived parameters (e.g. exact-ZOH matrices) once now
        self.build_time_s += time.perf_counter() - t0

    def _get(self, kind: str):
        if kind not in self._instances:
            t0 = time.perf_counter()
            spec = self.spec
            if kind == "ipm":
                spec = replace(spec, algorithm="ipm")
            self._instances[kind] = spec.construct(self.builder,
                                                   spec.options(self.builder, kind == "warm"))
            self.build_time_s += time.perf_counter() - t0
        return self._instances[kind]

    def _polish(self, conic_sol):
        """Clarabel stopped short (``AlmostSolved``, an iteration limit: it happens on the
        degenerate L1 slack problems at tolerances near 1e-9): finish with IPOPT on the NLP
        form of the same rows, started from Clarabel's point; both counts are reported."""
        from rvd.transcription.nlp import NLPSolution

        if "polish" not in self._instances:
            t0 = time.perf_counter()
            spec = Ipopt(max_iter=self.spec.max_iter, tol=self.spec.tol)
            self._instances["polish"] = spec.construct(self.builder,
                                                       spec.options(self.builder, False))
            self.build_time_s += time.perf_counter() - t0
        b = self.builder
        args = b.bounds()._asdict()
        args["p"] = b.parameter_values()
        args["x0"] = conic_sol.w
        solver = self._instances["polish"]
        res = solver(**args)
        stats = dict(solver.stats())
        first = conic_sol.stats.get("iter_count", 0)
        stats["iter_count"] = first + iterations(stats)
        stats["polished_from"] = conic_sol.return_status
        status = (f"{conic_sol.return_status} (clarabel), then "
                  f"{stats.get('return_status', '')} (ipopt)")
        stats["return_status"] = status
        return NLPSolution(
            w=np.asarray(res["x"], float).ravel(), f=float(res["f"]),
            success=bool(stats.get("success", False)), return_status=status, stats=stats,
            lam_x=np.asarray(res["lam_x"], float).ravel(),
            lam_g=np.asarray(res["lam_g"], float).ravel(),
            p=np.array(args["p"], float).ravel())

    def solve(self, *, x0=None, lam_x0=None, lam_g0=None):
        """Solve with the builder's current bounds and parameter values.

        ``x0``: scaled initial point (default the builder's guess); ``lam_x0``, ``lam_g0``:
        multipliers of a neighbouring solution (IPOPT then warm-starts; Clarabel ignores all
        three). Returns an
        :class:`~rvd.transcription.nlp.NLPSolution` (never raises on a failed solve).
        """
        from rvd.transcription.nlp import NLPSolution

        b = self.builder
        if b._version != self._version:
            raise InputError("the NLP changed after its solver was built; build a new solver")
        if self.spec.conic:  # Clarabel: no starting point (x0, lam_x0, lam_g0 are ignored)
            sol = self._get("cold").solve()
            if (sol.success or sol.stats.get("infeasible") or not self.spec.polish
                    or not np.all(np.isfinite(sol.w))):
                return sol
            return self._polish(sol)
        args = b.bounds()._asdict()
        args["p"] = b.parameter_values()
        if x0 is not None:
            args["x0"] = np.asarray(x0, float).ravel()
        warm = (lam_x0 is not None and lam_g0 is not None and self.spec.name == "ipopt")
        if warm:
            args["lam_x0"] = np.asarray(lam_x0, float).ravel()
            args["lam_g0"] = np.asarray(lam_g0, float).ravel()
        solver = self._get("warm" if warm else "cold")
        res = solver(**args)
        stats = dict(solver.stats())
        if warm and not stats.get("success", False):
            first = iterations(stats)
            for key in ("lam_x0", "lam_g0"):
                args.pop(key)
            solver = self._get("cold")
            res = solver(**args)
            stats = dict(solver.stats())
            stats["iter_count"] = first + iterations(stats)
        if (self.spec.name == "highs" and not stats.get("success", False)
                and "infeasible" not in str(stats.get("return_status", "")).lower()):
            # HiGHS' simplex sometimes stops with status "Not Set" on these LPs; its
            # interior-point method solves them: retry once (the time counts)
            first = iterations(stats)
            solver = self._get("ipm")
            res = solver(**args)
            stats = dict(solver.stats())
            stats["iter_count"] = first + iterations(stats)
        return NLPSolution(
            w=np.asarray(res["x"], float).ravel(),
            f=float(res["f"]) if np.asarray(res["f"]).size else math.nan,
            success=bool(stats.get("success", False)),
            return_status=str(stats.get("return_status", stats.get("unified_return_status",
                                                                   ""))),
            stats=stats,
            lam_x=np.asarray(res["lam_x"], float).ravel(),
            lam_g=np.asarray(res["lam_g"], float).ravel(),
            p=np.array(args["p"], float).ravel(),
        )
