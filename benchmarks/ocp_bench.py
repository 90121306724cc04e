"""Model-build time, solve time and delta-v of the shipped approach problems, rvd against peers.

For every shipped problem (``ocp/*.toml``) at N = 50, 100, 200, 400 intervals, in one run:

* **rvd**, every transcription of :data:`rvd.transcription.METHODS` with every solver of
  :data:`rvd.approach.SOLVERS` (both tuples are read at run time, so methods and solvers added
  later are picked up), through the public :func:`rvd.approach.solve_problem` with
  ``verify_solution=False``; ``build`` is its ``build_time_s`` (OCP transcription + solver
  construction), ``solve`` its ``solve_time_s`` (the solver call alone). A combination that
  rvd refuses (:class:`rvd.errors.InputError`, e.g. HiGHS on a problem that is not an LP/QP)
  prints ``n/a``. The row marked ``*`` is the problem **as shipped** (the file's own method
  and solver): the row the performance goal refers to.
* **peers**, for the convex CW cases (``model = "cw"``, no path constraints, no waypoints,
  fixed duration): ``vbar_approach``, and ``out_of_plane_correction`` with its model switched
  from ``linear`` to ``cw`` (its own table, labelled ``[model -> cw]``, with the rvd rows
  re-run on the CW model so that both sides solve the same problem). All peers discretize the
  CW dynamics exactly for a zero-order-hold control (Van Loan), except rockit (RK4):

  - ``scipy-highs LP``: :func:`tests.oracles.convex.solve_scipy_highs`, the sparse LP in
    ``scipy.optimize.linprog`` (HiGHS); fuel-l1 / per-axis only;
  - ``cvxpy-clarabel``: :func:`tests.oracles.convex.solve_cvxpy` (LP or SOCP; solve time is
    Clarabel's own reported time, cvxpy's compilation counts as build);
  - ``casadi nlpsol fatrop``: the exact-ZOH problem written here as a plain ``casadi.nlpsol``
    (SX, stage-ordered variables ``[x_k, u_k]``, gap-closing rows first in each stage,
    ``structure_detection="auto"``, ``expand=True``; see :func:`fatrop_peer`);
  - ``rockit ipopt``: the same problem in rockit (``rockit-meco``), ``MultipleShooting`` with
    one RK4 step per interval, piecewise-constant controls, L1 through slack controls
    ``u+, u- >= 0``, IPOPT with ``print_level 0, bound_relax_factor 0`` (see
    :func:`rockit_peer`); solve time is the IPOPT call (casadi's ``t_wall_total``), build
    the rest of the first ``ocp.solve()`` (transcription, solver construction) plus the
    ``Ocp`` set-up;
  - context, not counted as a peer: ``casadi conic highs``,
    :func:`tests.oracles.convex.solve_casadi_conic` (the same LP through ``casadi.conic``).

  Each peer's delta-v is printed as its relative difference to rvd's as-shipped row at the
  same N, so that equal work is compared (exact-ZOH rows agree to solver tolerance; other
  transcriptions differ by their discretization error).

Timing: ``time.perf_counter``, the garbage collector off during a call; the machine is shared
(2 cores), so every figure is the **min** over calls (``xK`` in the solve table): 5 calls when
a solve takes < 100 ms, 3 below 1 s, else 1. Every call of ``solve_problem`` rebuilds the OCP,
so, to keep the full run near 10 minutes, an rvd row stops repeating once its calls have used
``--budget`` seconds (1 s; twice that for an as-shipped row), except the
figures of the goal (``vbar_approach`` as shipped at every N, and every row at N = 100) and
the peers, which always get every call. Skipped, to keep the run bounded: a combination whose
first call took more than ``--max-seconds`` (30 s) is not run at larger N, nor one whose own
growth between its last two N (exponent clamped to [1, 2]) predicts more than that
(``skipped: slow``), nor one that failed or was infeasible at the two previous N
(``skipped: fails``). The problems are run N by N (the goal first, then the cheapest so far);
past ``--time-limit`` (600 s) only the goal problem and every problem's as-shipped row are
run (``skipped: time``): the whole matrix takes about 17 minutes on 2 shared cores
(``--time-limit 0``).

Then, for ``vbar_approach`` at N = 100, the ratio of every entry's solve time to the fastest
peer, and the growth exponent p of rvd's as-shipped solve time, t ~ N^p (least-squares fit of
log t against log N over the N run); the solve table gives p for every row. The performance
goal: at N = 100 rvd as shipped solves no slower than the fastest peer, and p <= 1 from N = 50
to 400. This is a measurement, never a timed assertion.

    python benchmarks/ocp_bench.py [--quick] [--problems a,b] [--N 50,100]

``--quick``: N = 50, 100 and vbar_approach only (under a minute). Peers:
``pip install -r benchmarks/requirements.txt``; a missing peer package prints ``missing``.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import importlib.metadata
import math
import os
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from rvd.approach import SOLVERS, build_model, solve_problem
from rvd.config import Problem, load_problem
from rvd.dynamics.relative_motion import cw_matrices
from rvd.errors import InputError
from rvd.transcription import METHODS

# The convex twins are a test oracle (tests/oracles/convex.py, not part of the rvd package):
# the repository root goes on sys.path so that `python benchmarks/ocp_bench.py` finds them.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.oracles import convex  # noqa: E402

OCP_DIR = Path(__file__).resolve().parents[1] / "ocp"
N_FULL = (50, 100, 200, 400)
N_QUICK = (50, 100)
GOAL_PROBLEM = "vbar_approach"
GOAL_N = 100
#: Peers counted for "fastest peer" (the convex CW cases); context rows are shown but not counted.
PEERS = ("scipy-highs LP", "cvxpy-clarabel", "casadi nlpsol fatrop", "rockit ipopt")
CONTEXT = ("casadi conic highs",)
#: Repeat counts by solve time (see the module docstring).
FAST_S, MEDIUM_S = 0.1, 1.0
REPEATS_FAST, REPEATS_MEDIUM = 5, 3
#: The as-shipped row of a problem other than the goal's gets this many times the budget.
SHIPPED_BUDGET = 2.0
#: Relative delta-v difference above which a peer is flagged as not doing the same work.
AGREE = 1e-4
#: Largest growth exponent of a call's wall time in N used to predict that it will be slow.
GROWTH_CAP = 2.0


# --------------------------------------------------------------------------------------------
# Measurements
# --------------------------------------------------------------------------------------------


@dataclass
class Cell:
    """One (row, N) measurement: min build/solve over ``reps`` calls, or a status to print."""

    status: str  # optimal, failed, infeasible, n/a, error, missing; skipped: slow, fails, time
    build_s: float = math.nan
    solve_s: float = math.nan
    dv: float = math.nan
    iters: int | None = None
    reps: int = 0
    wall_s: float = 0.0  # wall time of the first call (for the slow rule)
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "optimal" and math.isfinite(self.solve_s)


def _timed(fn: Callable[[], object]) -> tuple[object, float]:
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn()
        return out, time.perf_counter() - t0
    finally:
        gc.enable()


def _target_repeats(solve_s: float, max_repeats: int) -> int:
    if solve_s < FAST_S:
        n = REPEATS_FAST
    elif solve_s < MEDIUM_S:
        n = REPEATS_MEDIUM
    else:
        n = 1
    return max(1, min(n, max_repeats))


def measure(call: Callable[[], tuple], *, max_repeats: int, budget_s: float | None) -> Cell:
    """Call ``call`` (-> status, build_s, solve_s, delta-v, iterations, message) up to the
    repeat count its first solve time asks for; min of build and solve over the optimal
    calls."""
    try:
        (status, build, solve, dv, iters, message), wall = _timed(call)
    except InputError as exc:
        return Cell("n/a", note=str(exc).splitlines()[0])
    except Exception as exc:  # noqa: BLE001 - a benchmark reports, never stops
        return Cell("error", note=f"{type(exc).__name__}: {str(exc).splitlines()[0][:160]}")
    cell = Cell(status, build, solve, dv, iters, 1, wall)
    if status != "optimal":
        cell.note = f"{message} ({wall:.1f} s)"
        return cell
    spent = wall
    for _ in range(_target_repeats(solve, max_repeats) - 1):
        if budget_s is not None and spent + wall > budget_s:
            break
        try:
            (status, build, solve, _, _, _), w = _timed(call)
        except Exception:  # noqa: BLE001 - keep what was measured
            break
        spent += w
        if status != "optimal":
            break
        cell.build_s = min(cell.build_s, build)
        cell.solve_s = min(cell.solve_s, solve)
        cell.reps += 1
    return cell


# --------------------------------------------------------------------------------------------
# Problems
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """A problem as benchmarked: the shipped file, or a variant of it (``label`` says which)."""

    name: str
    label: str
    problem: Problem
    peers: bool


def with_horizon(problem: Problem, N: int, method: str | None = None) -> Problem:
    hz = dataclasses.replace(problem.horizon, intervals=N,
                             method=method if method is not None else problem.horizon.method)
    return dataclasses.replace(problem, horizon=hz)


def convex_cw(problem: Problem) -> bool:
    """Fixed-time CW problem with a single fuel/energy objective and no path constraints: the
    peers' convex twin applies."""
    return (problem.model == "cw" and not problem.constraints and not problem.waypoints
            and problem.horizon.duration_s is not None
            and len(problem.objective_weights) == 1
            and problem.objective_kind in convex.OBJECTIVES)


def cases(selected: list[str] | None) -> tuple[list[Case], list[str]]:
    """The shipped problems (or ``selected`` stems / paths), plus a ``[model -> cw]`` variant
    for a linear-model problem on a circular orbit that would otherwise be a convex CW case."""
    if selected:
        paths = []
        for name in selected:
            path = Path(name)
            if path.suffix != ".toml":
                path = OCP_DIR / f"{name}.toml"
            paths.append(path)
    else:
        paths = sorted(OCP_DIR.glob("*.toml"))
    out, errors = [], []
    for path in paths:
        try:
            problem = load_problem(path)
        except Exception as exc:  # noqa: BLE001 - report and go on with the others
            errors.append(f"{path.name}: {type(exc).__name__}: {exc}")
            continue
        stem = path.stem
        out.append(Case(stem, stem, problem, convex_cw(problem)))
        if problem.model == "linear" and problem.target.eccentricity == 0.0:
            cw = dataclasses.replace(problem, model="cw")
            if convex_cw(cw):
                out.append(Case(f"{stem}@cw", f"{stem} [model -> cw for the peer comparison]",
                                cw, True))
    return out, errors


# --------------------------------------------------------------------------------------------
# rvd
# --------------------------------------------------------------------------------------------


def rvd_call(problem: Problem, N: int, method: str, solver: str):
    q = with_horizon(problem, N, method)

    def call():
        r = solve_problem(q, solver=solver, verify_solution=False)
        iters = r.iterations if r.iterations >= 0 else None
        message = f"{solver}: {r.return_status}, {r.iterations} iterations"
        return r.status, r.build_time_s, r.solve_time_s, r.delta_v_m_s, iters, message

    return call


# --------------------------------------------------------------------------------------------
# Peers
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CW:
    """The convex CW problem in plain numbers, shared by the peers written here."""

    n: float
    T: float
    N: int
    x0: np.ndarray
    xf: np.ndarray
    umax: float
    limit: str
    objective: str

    @classmethod
    def of(cls, problem: Problem, N: int) -> CW:
        return cls(build_model(problem).mean_motion, float(problem.horizon.duration_s), N,
                   np.r_[problem.initial_position_m, problem.initial_velocity_m_s],
                   np.r_[problem.final_position_m, problem.final_velocity_m_s],
                   float(problem.max_accel_m_s2), problem.thrust_limit, problem.objective_kind)

    def convex(self) -> convex.ConvexProblem:
        return convex.ConvexProblem.cw(self.n, self.T, self.N, self.x0, self.xf, self.umax,
                                       self.limit, self.objective)

    def scales(self) -> tuple[float, float]:
        """Range and velocity scales [m], [m/s] (as a careful user would pick them)."""
        rs = max(10.0, float(np.linalg.norm(self.x0[:3])), float(np.linalg.norm(self.xf[:3])))
        vs = max(rs * self.n, rs / self.T, float(np.linalg.norm(self.x0[3:])),
                 float(np.linalg.norm(self.xf[3:])), 1e-3)
        return rs, vs

    def control(self) -> str:
        """``"l1"`` (u = a+ - a-, slacks) for fuel-l1 / per-axis, ``"l2"`` (u = (a, sigma),
        sigma^2 >= a.a) for fuel-l2 / norm; otherwise the peers written here do not apply."""
        if self.objective == "fuel-l1" and self.limit == "per-axis":
            return "l1"
        if self.objective == "fuel-l2" and self.limit == "norm":
            return "l2"
        raise InputError(f"peer written for fuel-l1/per-axis and fuel-l2/norm only; got "
                         f"{self.objective}/{self.limit}")

    def guess(self, t: float) -> np.ndarray:
        """rvd's default guess: the straight line at constant velocity."""
        s = t / self.T
        return np.r_[self.x0[:3] + (self.xf[:3] - self.x0[:3]) * s,
                     (self.xf[:3] - self.x0[:3]) / self.T]


def convex_call(fn: Callable, cw: CW):
    def call():
        try:
            sol = fn(cw.convex())
        except ValueError as exc:  # objective / limit the solver does not take
            raise InputError(str(exc)) from None
        return (sol.status, sol.build_time_s, sol.solve_time_s, sol.delta_v_m_s, None,
                sol.message)

    return call


def fatrop_peer(cw: CW):
    """A plain ``casadi.nlpsol`` with fatrop on the exact-ZOH problem, written from scratch.

    Scaled variables ``xs = x / s_x``, ``w = u / u_max``; stage k holds ``[xs_k, w_k]``
    (``xs_N`` alone in the last stage) and the rows ``xs_{k+1} - (Phi xs_k + Gamma w_k)``
    (coefficient exactly 1 on ``xs_{k+1}``), then, for L2, ``sigma_k^2 - a_k.a_k >= 0``.
    Endpoints are equal variable bounds. Returns ``build() -> (solve, build_s)``."""
    kind = cw.control()

    def build():
        t0 = time.perf_counter()
        N, h = cw.N, cw.T / cw.N
        rs, vs = cw.scales()
        sx = np.r_[[rs] * 3, [vs] * 3]
        A, B = cw_matrices(cw.n)
        phi, gam = convex.zoh_discretization(A, B, h)
        phi_s = ca.DM(phi * (1.0 / sx)[:, None] * sx[None, :])
        gam_s = gam * (cw.umax / sx)[:, None]
        nu = 6 if kind == "l1" else 4
        g_u = ca.DM(np.hstack([gam_s, -gam_s]) if kind == "l1"
                    else np.hstack([gam_s, np.zeros((6, 1))]))
        xs = [ca.SX.sym(f"x{k}", 6) for k in range(N + 1)]
        us = [ca.SX.sym(f"u{k}", nu) for k in range(N)]
        w, g, eq, lbx, ubx, init = [], [], [], [], [], []
        lbu = np.zeros(6) if kind == "l1" else np.r_[-np.ones(3), 0.0]
        ubu = np.ones(nu)
        u_init = np.full(nu, 1e-3) if kind == "l1" else np.r_[np.zeros(3), 1e-3]
        fuel = 0
        for k in range(N):
            w += [xs[k], us[k]]
            fixed = cw.x0 / sx if k == 0 else None
            lbx += [fixed if fixed is not None else np.full(6, -np.inf), lbu]
            ubx += [fixed if fixed is not None else np.full(6, np.inf), ubu]
            init += [cw.guess(k * h) / sx, u_init]
            g.append(xs[k + 1] - (phi_s @ xs[k] + g_u @ us[k]))
            eq += [True] * 6
            if kind == "l1":
                fuel += ca.sum1(us[k])
            else:
                g.append(us[k][3] ** 2 - ca.sumsqr(us[k][0:3]))
                eq.append(False)
                fuel += us[k][3]
        w.append(xs[N])
        lbx.append(cw.xf / sx)
        ubx.append(cw.xf / sx)
        init.append(cw.xf / sx)
        nlp = {"x": ca.vertcat(*w), "f": fuel * (h * cw.umax / vs), "g": ca.vertcat(*g)}
        opts = {"structure_detection": "auto", "expand": True, "equality": eq,
                "print_time": False, "error_on_fail": False,
                "fatrop": {"print_level": 0, "tol": 1e-8, "max_iter": 3000}}
        solver = ca.nlpsol("peer_fatrop", "fatrop", nlp, opts)
        lbg = np.zeros(len(eq))
        ubg = np.where(eq, 0.0, np.inf)
        args = {"lbx": np.concatenate(lbx), "ubx": np.concatenate(ubx), "lbg": lbg,
                "ubg": ubg, "x0": np.concatenate(init)}
        build_s = time.perf_counter() - t0

        def solve():
            t1 = time.perf_counter()
            res = solver(**args)
            solve_s = time.perf_counter() - t1
            stats = solver.stats()
            z = np.asarray(res["x"]).ravel()
            u = np.array([z[(6 + nu) * k + 6:(6 + nu) * (k + 1)] for k in range(N)])
            dv = _delta_v(kind, u, h, cw.umax)
            status = "optimal" if stats.get("success", False) else "failed"
            iters = int(stats.get("iter_count", 0))
            return status, solve_s, dv, iters, f"fatrop: {stats.get('return_status')}, {iters} it"

        return solve, build_s

    return build


def rockit_peer(cw: CW):
    """The problem in rockit: continuous CW, ``MultipleShooting(N=N)`` (one RK4 step per
    interval), piecewise-constant controls, IPOPT. Returns ``build() -> (solve, build_s)``;
    the build includes the first ``ocp.solve()`` minus its IPOPT time."""
    import rockit

    kind = cw.control()

    def build():
        t0 = time.perf_counter()
        A, B = cw_matrices(cw.n)
        rs, vs = cw.scales()
        N, h = cw.N, cw.T / cw.N
        ocp = rockit.Ocp(T=cw.T)
        x = ocp.state(6, scale=ca.DM(np.r_[[rs] * 3, [vs] * 3]))
        if kind == "l1":
            up = ocp.control(3, scale=cw.umax)
            um = ocp.control(3, scale=cw.umax)
            a = up - um
            ocp.subject_to(0 <= (up <= cw.umax))
            ocp.subject_to(0 <= (um <= cw.umax))
            ocp.set_initial(up, 1e-3 * cw.umax)
            ocp.set_initial(um, 1e-3 * cw.umax)
            rate = ca.sum1(up + um)
        else:
            a = ocp.control(3, scale=cw.umax)
            sigma = ocp.control(1, scale=cw.umax)
            ocp.subject_to(-cw.umax <= (a <= cw.umax))
            ocp.subject_to(0 <= (sigma <= cw.umax))
            ocp.subject_to(sigma**2 - ca.sumsqr(a) >= 0)
            ocp.set_initial(sigma, 1e-3 * cw.umax)
            rate = sigma
        ocp.set_der(x, ca.DM(A) @ x + ca.DM(B) @ a)
        ocp.subject_to(ocp.at_t0(x) == cw.x0)
        ocp.subject_to(ocp.at_tf(x) == cw.xf)
        dr = (cw.xf[:3] - cw.x0[:3]) / cw.T
        ocp.set_initial(x, ca.vertcat(ca.DM(cw.x0[:3]) + ca.DM(dr) * ocp.t, ca.DM(dr)))
        ocp.add_objective(ocp.integral(rate, grid="control") / vs)
        ocp.solver("ipopt", {"print_time": False, "record_time": True,
                             "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-8,
                                       "bound_relax_factor": 0.0, "max_iter": 3000}})
        ocp.method(rockit.MultipleShooting(N=N, M=1, intg="rk"))
        setup = time.perf_counter() - t0

        def solve():
            try:
                sol, wall = _timed(ocp.solve)
            except RuntimeError as exc:  # Opti raises when IPOPT does not succeed
                return "failed", math.nan, math.nan, None, str(exc).splitlines()[-1][:120], 0.0
            stats = sol.stats
            ipopt_s = float(stats.get("t_wall_total", wall))
            _, u = sol.sample(a, grid="control")
            dv = _delta_v(kind, np.asarray(u)[:N], h, 1.0)
            return "optimal", ipopt_s, dv, int(stats.get("iter_count", 0)), "", wall

        first = solve()
        build_s = setup + first[5] - (first[1] if math.isfinite(first[1]) else 0.0)
        state = {"first": first}

        def solve_once():
            out = state.pop("first", None) or solve()
            return out[:5]

        return solve_once, build_s

    return build


def _delta_v(kind: str, u: np.ndarray, h: float, u_scale: float) -> float:
    u = np.asarray(u, float) * u_scale
    if kind == "l1":
        a = u[:, 0:3] - u[:, 3:6] if u.shape[1] == 6 else u
        return float(h * np.abs(a).sum())
    return float(h * np.linalg.norm(u[:, 0:3], axis=1).sum())


def built_peer_call(builder: Callable):
    """``call`` for a peer whose ``builder() -> (solve, build_s)`` is built once and solved
    repeatedly: the build is timed on the first call only."""
    state: dict = {}

    def call():
        if "solve" not in state:
            state["solve"], state["build_s"] = builder()()
        status, solve_s, dv, iters, message = state["solve"]()
        return status, state["build_s"], solve_s, dv, iters, message

    return call


def peer_calls(cw: CW) -> dict[str, Callable]:
    return {
        "scipy-highs LP": convex_call(convex.solve_scipy_highs, cw),
        "cvxpy-clarabel": convex_call(convex.solve_cvxpy, cw),
        "casadi nlpsol fatrop": built_peer_call(lambda: fatrop_peer(cw)),
        "rockit ipopt": built_peer_call(lambda: rockit_peer(cw)),
        "casadi conic highs": convex_call(convex.solve_casadi_conic, cw),
    }


PEER_MODULES = {"cvxpy-clarabel": ("cvxpy", "clarabel"), "rockit ipopt": ("rockit",)}


def missing_modules(peer: str) -> list[str]:
    out = []
    for mod in PEER_MODULES.get(peer, ()):
        try:
            __import__(mod)
        except ImportError:
            out.append(mod)
    return out


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


@dataclass
class Row:
    label: str
    kind: str  # "rvd" | "peer" | "context"
    shipped: bool = False


class CaseRun:
    """The rows of one case and their cells, measured one N at a time (:meth:`run`)."""

    def __init__(self, case: Case, Ns: tuple[int, ...], args, log):
        self.case, self.Ns, self.args, self.log = case, Ns, args, log
        p = case.problem
        shipped = (p.horizon.method, p.solver)
        combos = [(m, s) for m in METHODS for s in SOLVERS]
        if shipped in combos:
            combos.remove(shipped)
        combos.insert(0, shipped)
        self.combos = combos
        self.rows = [Row(f"{m}/{s}", "rvd", (m, s) == shipped) for m, s in combos]
        self.peers: list[str] = []
        if case.peers:
            self.peers = list(PEERS) + list(CONTEXT)
            self.rows += [Row(name, "peer" if name in PEERS else "context")
                          for name in self.peers]
        self.cells: dict = {}
        self.sticky: dict[str, Cell] = {}  # label -> cell repeated at larger N
        self.walls: dict[str, list[tuple[int, float]]] = {}  # label -> [(N, first-call wall)]
        self.failures: dict[str, list[int]] = {}  # label -> N where the solve did not succeed
        self.seconds = 0.0

    def skip(self, label: str, N: int) -> Cell | None:
        if label in self.sticky:
            return self.sticky[label]
        bad = self.failures.get(label, [])
        if len(bad) >= 2 and bad[-2:] == [n for n in self.Ns if n < N][-2:]:
            status = self.cells[(label, bad[-1])].status
            self.sticky[label] = Cell("fails", note=f"{status} at N={bad[-2]} and N={bad[-1]}")
            return self.sticky[label]
        hist = self.walls.get(label)
        if not hist:
            return None
        n_prev, wall = hist[-1]
        if wall > self.args.max_seconds:
            note = f"N={n_prev} took {wall:.1f} s"
        else:
            # predicted wall at N: the row's own growth between its last two N, in [1, 2]
            p = 1.0
            if len(hist) >= 2 and hist[-2][1] > 0 and wall > 0:
                (n0, w0), (n1, w1) = hist[-2], hist[-1]
                p = min(max(math.log(w1 / w0) / math.log(n1 / n0), 1.0), GROWTH_CAP)
            guess = wall * (N / n_prev) ** p
            if guess <= self.args.max_seconds:
                return None
            note = f"N={n_prev} took {wall:.1f} s, at N^{p:.1f} N={N} would take {guess:.0f} s"
        self.sticky[label] = Cell("slow", note=note)
        return self.sticky[label]

    def record(self, label: str, N: int, cell: Cell) -> None:
        self.cells[(label, N)] = cell
        if cell.status in ("n/a", "missing"):
            self.sticky[label] = cell
        elif cell.wall_s > 0:
            self.walls.setdefault(label, []).append((N, cell.wall_s))
        if cell.status in ("failed", "infeasible") and cell.wall_s > 0:
            self.failures.setdefault(label, []).append(N)
        self.log(f"  {self.case.name:<26} N={N:<4d} {label:<30} {_short(cell)}")

    def run(self, N: int, deadline: float) -> None:
        """Every row at ``N``; past ``deadline`` (perf_counter) only the as-shipped rows and
        the goal problem's run, the others are ``skipped: time``."""
        t0 = time.perf_counter()
        case, args, p = self.case, self.args, self.case.problem
        is_goal = case.name == GOAL_PROBLEM

        def late(row: Row) -> Cell | None:
            if is_goal or row.shipped or time.perf_counter() <= deadline:
                return None
            return Cell("time", note=f"the run passed --time-limit {args.time_limit:g} s")

        for (m, s), row in zip(self.combos, self.rows, strict=False):
            cell = self.skip(row.label, N) or late(row)
            if cell is None:
                if is_goal and (row.shipped or N == GOAL_N):
                    budget = None  # the goal's figures: every repeat
                else:  # the headline row of the other problems gets more time
                    budget = args.budget * (SHIPPED_BUDGET if row.shipped else 1.0)
                cell = measure(rvd_call(p, N, m, s), max_repeats=args.repeats, budget_s=budget)
            self.record(row.label, N, cell)
        if self.peers:
            calls = peer_calls(CW.of(p, N))
            for name, row in zip(self.peers, self.rows[len(self.combos):], strict=True):
                cell = self.skip(name, N) or late(row)
                if cell is None:
                    miss = missing_modules(name)
                    if miss:
                        cell = Cell("missing", note="pip install " + " ".join(miss))
                    else:
                        cell = measure(calls[name], max_repeats=args.repeats, budget_s=None)
                self.record(name, N, cell)
        self.seconds += time.perf_counter() - t0


def _short(cell: Cell) -> str:
    if not cell.ok:
        return f"{cell.status} {cell.note}".strip()
    return (f"build {cell.build_s * 1e3:9.1f} ms  solve {cell.solve_s * 1e3:9.2f} ms  "
            f"dv {cell.dv:.7f}  x{cell.reps}")


# --------------------------------------------------------------------------------------------
# Reporting
# --------------------------------------------------------------------------------------------


def growth_exponent(Ns, times) -> float:
    pts = [(n, t) for n, t in zip(Ns, times, strict=True) if math.isfinite(t) and t > 0]
    if len(pts) < 2:
        return math.nan
    x = np.log([n for n, _ in pts])
    y = np.log([t for _, t in pts])
    return float(np.polyfit(x, y, 1)[0])


def _status_text(cell: Cell | None) -> str:
    if cell is None:
        return ""
    if cell.status == "slow":
        return "skipped: slow"
    if cell.status == "fails":
        return "skipped: fails"
    if cell.status == "time":
        return "skipped: time"
    return cell.status


def print_case(case: Case, rows: list[Row], cells: dict, Ns, out) -> None:
    p = case.problem
    wl, cw = 29, 17
    head = "".join(f"{'N=' + str(n):>{cw}}" for n in Ns)
    out(f"\n=== {case.label} ===")
    out(f"    {p.model}, {p.objective_kind}, {p.thrust_limit} limit, T = "
        f"{p.horizon.duration_s} s; * = as shipped ({p.horizon.method}/{p.solver})")

    def label(row: Row) -> str:
        mark = "*" if row.shipped else (" " if row.kind == "rvd" else "")
        text = mark + (row.label if row.kind == "rvd" else
                       f" {row.label}" + (" (ctx)" if row.kind == "context" else ""))
        return f"  {text:<{wl}}"

    def table(title: str, fmt: Callable[[Cell], str], exponent: bool = False) -> None:
        out(f"  {title:<{wl}}{head}" + ("     N^p" if exponent else ""))
        for row in rows:
            line = label(row)
            for n in Ns:
                cell = cells.get((row.label, n))
                text = fmt(cell) if cell is not None and cell.ok else _status_text(cell)
                line += f"{text:>{cw}}"
            if exponent:
                k = growth_exponent(Ns, [_solve(cells, row.label, n) for n in Ns])
                line += f"{k:8.2f}" if math.isfinite(k) else f"{'':8}"
            out(line)

    ref = {n: cells.get((rows[0].label, n)) for n in Ns}

    def dv_cell(cell: Cell, n: int) -> str:
        r = ref[n]
        if r is None or not r.ok or not math.isfinite(cell.dv):
            return f"{cell.dv:.6f}"
        rel = (cell.dv - r.dv) / abs(r.dv)
        return f"{cell.dv:.6f} {rel:+.0e}" if rel != 0.0 else f"{cell.dv:.6f}      0"

    table("solve [ms] (min) [iter] xcalls",
          lambda c: _ms(c.solve_s) + (f" [{c.iters}]" if c.iters is not None else "")
          + f" x{c.reps}", exponent=True)
    table("build [ms] (min)", lambda c: _ms(c.build_s))
    out(f"  {'delta-v [m/s], rel. diff vs *':<{wl}}{head}")
    for row in rows:
        line = label(row)
        for n in Ns:
            cell = cells.get((row.label, n))
            text = dv_cell(cell, n) if cell is not None and cell.ok else _status_text(cell)
            line += f"{text:>{cw}}"
        out(line)
    # why a cell holds no figures, grouped by reason: "row (N=a,b), row (N=c):\n  reason"
    reasons: dict[str, dict[str, list[int]]] = {}
    for row in rows:
        for n in Ns:
            c = cells.get((row.label, n))
            if c is None or c.ok or not c.note:
                continue
            if c.status in ("n/a", "time", "missing"):
                reason = f"{_status_text(c)}: {c.note}"
            elif c.status in ("slow", "fails"):
                reason = f"{_status_text(c)} ({c.note})"
            else:  # failed / infeasible / error: the solver's words, without the wall time
                reason = f"{c.status}: {c.note.rsplit(' (', 1)[0]}"
            reasons.setdefault(reason, {}).setdefault(row.label, []).append(n)
    for reason, where in reasons.items():
        rows_text = ", ".join(f"{lbl} (N={','.join(map(str, ns))})" for lbl, ns in where.items())
        out(f"    {rows_text}:\n      {reason[:160]}")


def _ms(seconds: float) -> str:
    ms = seconds * 1e3
    return f"{ms:.2f}" if ms < 10 else f"{ms:.1f}" if ms < 1000 else f"{ms:.0f}"


def _solve(cells: dict, label: str, n: int) -> float:
    cell = cells.get((label, n))
    return cell.solve_s if cell is not None and cell.ok else math.nan


def print_goal(results: dict, Ns, out) -> list[str]:
    """Ratios to the fastest peer for the goal problem at N = 100, and the growth exponent."""
    summary: list[str] = []
    if GOAL_PROBLEM not in results:
        out(f"\n(goal: {GOAL_PROBLEM} not in this run)")
        return summary
    case, rows, cells = results[GOAL_PROBLEM]
    shipped = rows[0]
    out(f"\n=== Performance goal: {GOAL_PROBLEM} as shipped "
        f"({shipped.label}) ===")
    if GOAL_N in Ns:
        peers = [(r.label, _solve(cells, r.label, GOAL_N)) for r in rows if r.kind == "peer"]
        peers = [(lbl, t) for lbl, t in peers if math.isfinite(t)]
        if peers:
            best_label, best = min(peers, key=lambda x: x[1])
            out(f"  N = {GOAL_N}: solve time / fastest peer ({best_label}, "
                f"{best * 1e3:.2f} ms); (ctx) rows are not counted as peers")
            entries = [(r, _solve(cells, r.label, GOAL_N)) for r in rows]
            entries = sorted([e for e in entries if math.isfinite(e[1])], key=lambda e: e[1])
            for r, t in entries:
                tag = "*" if r.shipped else ("rvd" if r.kind == "rvd" else r.kind)
                out(f"    {tag:>7} {r.label:<30} {t * 1e3:10.2f} ms  {t / best:8.2f}x")
            mine = _solve(cells, shipped.label, GOAL_N)
            if math.isfinite(mine):
                verdict = "met" if mine <= best else "NOT met"
                line = (f"rvd as shipped ({shipped.label}) at N={GOAL_N}: "
                        f"{mine * 1e3:.2f} ms = {mine / best:.2f}x the fastest peer "
                        f"({best_label}, {best * 1e3:.2f} ms): {verdict}")
            else:
                status = _status_text(cells.get((shipped.label, GOAL_N)))
                line = f"rvd as shipped at N={GOAL_N}: {status}"
            out("  " + line)
            summary.append(line)
            others = sorted((t / best, lbl) for lbl, t in peers if lbl != best_label)
            if others:
                summary.append("other peers / fastest peer at N=100: " + ", ".join(
                    f"{lbl} {ratio:.2f}x" for ratio, lbl in others))
        else:
            out(f"  N = {GOAL_N}: no peer solved")
    else:
        out(f"  N = {GOAL_N} not in this run: no ratios")
    times = [_solve(cells, shipped.label, n) for n in Ns]
    k = growth_exponent(Ns, times)
    span = f"N = {Ns[0]}..{Ns[-1]}"
    pts = sum(math.isfinite(t) for t in times)
    if math.isfinite(k):
        verdict = "met (<= 1)" if k <= 1.0 else "NOT met (> 1)"
        full = "" if (min(Ns) <= 50 and max(Ns) >= 400) else " (goal is over N = 50..400)"
        line = (f"growth of rvd as shipped solve time, {span} ({pts} points): t ~ N^{k:.2f}: "
                f"{verdict}{full}")
    else:
        line = f"growth of rvd as shipped solve time: fewer than 2 points in {span}"
    out("  " + line)
    summary.append(line)
    steps = [f"{n}: {t * 1e3:.2f} ms" for n, t in zip(Ns, times, strict=True) if math.isfinite(t)]
    out("    (" + ", ".join(steps) + ")")
    peers_k = []
    for r in rows:
        if r.kind == "peer":
            kp = growth_exponent(Ns, [_solve(cells, r.label, n) for n in Ns])
            if math.isfinite(kp):
                peers_k.append(f"{r.label} N^{kp:.2f}")
    if peers_k:
        line = "peer growth: " + ", ".join(peers_k)
        out("  " + line)
        summary.append(line)
    return summary


def agreement(results: dict, Ns) -> list[str]:
    """Max |relative delta-v difference| of every peer to rvd as shipped, per case."""
    lines = []
    for case, rows, cells in results.values():
        if not case.peers:
            continue
        worst: dict[str, tuple[float, int]] = {}
        for r in rows:
            if r.kind == "rvd":
                continue
            for n in Ns:
                c, ref = cells.get((r.label, n)), cells.get((rows[0].label, n))
                if c is not None and c.ok and ref is not None and ref.ok:
                    rel = abs(c.dv - ref.dv) / ref.dv
                    if rel >= worst.get(r.label, (-1.0, 0))[0]:
                        worst[r.label] = (rel, n)
        if worst:
            lines.append(f"{case.name}: peer delta-v vs rvd as shipped, max |rel. diff| (at N): "
                         + ", ".join(f"{k} {v:.1e} ({n})" + (" DIFFERS" if v > AGREE else "")
                                     for k, (v, n) in worst.items()))
    return lines


def versions() -> str:
    names = ("rvd", "casadi", "numpy", "scipy", "cvxpy", "clarabel", "rockit-meco")
    parts = []
    for name in names:
        try:
            parts.append(f"{name} {importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            parts.append(f"{name} (not installed)")
    return ", ".join(parts)


def warm_up(log) -> None:
    """Load the solver plugins and peer modules once, so no first build pays for it."""
    t0 = time.perf_counter()
    try:
        p = load_problem(OCP_DIR / f"{GOAL_PROBLEM}.toml")
    except Exception:  # noqa: BLE001 - the goal file may be edited: warm up on nothing
        return
    for s in SOLVERS:
        for m in METHODS:
            try:
                solve_problem(with_horizon(p, 8, m), solver=s, verify_solution=False)
                break
            except Exception:  # noqa: BLE001 - any method that this solver takes will do
                continue
    cw = CW.of(p, 8) if convex_cw(p) else None
    if cw is not None:
        for name, call in peer_calls(cw).items():
            if not missing_modules(name):
                with_errors_ignored(call)
    log(f"(warm-up {time.perf_counter() - t0:.1f} s)")


def with_errors_ignored(fn: Callable) -> None:
    try:
        fn()
    except Exception:  # noqa: BLE001 - warm-up only
        pass


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help=f"N = {', '.join(map(str, N_QUICK))}, {GOAL_PROBLEM} only (< 60 s)")
    ap.add_argument("--problems", help="comma-separated problem names (ocp/NAME.toml) or paths")
    ap.add_argument("--N", help="comma-separated interval counts (default 50,100,200,400)")
    ap.add_argument("--repeats", type=int, default=REPEATS_FAST,
                    help="most calls per measurement (default 5)")
    ap.add_argument("--max-seconds", type=float, default=30.0,
                    help="skip a combination at larger N once a call took longer (default 30)")
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds of calls per rvd matrix cell before repeats stop (default 1)")
    ap.add_argument("--time-limit", type=float, default=600.0,
                    help="past this many seconds, run only the goal problem and the "
                         "as-shipped rows (default 600; 0: no limit)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    args = ap.parse_args(argv)
    if args.budget is None:
        args.budget = 1.0
    Ns = tuple(int(n) for n in args.N.split(",")) if args.N else (
        N_QUICK if args.quick else N_FULL)
    Ns = tuple(sorted(set(Ns)))
    selected = [s.strip() for s in args.problems.split(",")] if args.problems else (
        [GOAL_PROBLEM] if args.quick else None)

    def out(line: str = "") -> None:
        print(line, flush=True)

    def log(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    t_start = time.perf_counter()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    out(f"ocp_bench: {platform.python_implementation()} {platform.python_version()}, "
        f"{platform.machine()}, {os.cpu_count()} cores, load average {load[0]:.2f}")
    out(f"  {versions()}")
    out(f"  methods {METHODS}, solvers {SOLVERS}, N {Ns}")
    out("  times: min over calls (xK), shared machine; solve = the solver call alone: rvd "
        "solve_time_s, scipy linprog call,\n  cvxpy Clarabel's reported solve time, fatrop "
        "nlpsol call, rockit IPOPT t_wall_total; build = everything before it")
    items, errors = cases(selected)
    items.sort(key=lambda c: (c.name != GOAL_PROBLEM, not c.peers, c.name))
    for e in errors:
        out(f"  cannot load {e}")
    warm_up(log)
    deadline = t_start + args.time_limit if args.time_limit > 0 else math.inf
    runs = [CaseRun(case, Ns, args, log) for case in items]
    # N by N over all problems, so that a --time-limit cuts the largest N, not whole problems
    for N in Ns:
        # the goal first, then the cheapest problems so far: a time limit cuts the dearest
        for run in sorted(runs, key=lambda r: (r.case.name != GOAL_PROBLEM, r.seconds)):
            run.run(N, deadline)
    results: dict = {}
    for run in runs:
        results[run.case.name] = (run.case, run.rows, run.cells)
        print_case(run.case, run.rows, run.cells, Ns, out)
        out(f"    ({run.seconds:.0f} s)")
    summary = print_goal(results, Ns, out)
    lines = agreement(results, Ns)
    if lines:
        out("\n=== delta-v agreement ===")
        for line in lines:
            out("  " + line)
    out("\n=== summary ===")
    for line in summary + lines:
        out("  " + line)
    out(f"  total {time.perf_counter() - t_start:.0f} s, load average now "
        f"{(os.getloadavg() if hasattr(os, 'getloadavg') else (math.nan,))[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
