"""The OCP core's performance goals (issue 6), measured side by side in one run.

Five sections, each a table with its goal and PASS/FAIL (a measurement, never a timed
assertion; a FAIL is reported, not hidden, and does not change the exit status):

1. **Default path**, ``ocp/vbar_approach.toml`` at N = 100 with no method or solver key (the
   shipped file has none: ``"auto"`` resolves to exact-ZOH + HiGHS, the condensed LP). rvd:
   ``ApproachSolver(problem).build_time_s``; ``solve_time_s`` and the wall time of
   ``ApproachSolver.solve(verify_solution=False)`` on a built solver, plus ``solve(problem)``
   (the same with a parameter update) and, as context, a second build re-solved for a new
   horizon at every call (what a sweep point costs). Peers on the same LP
   (:class:`tests.oracles.convex.ConvexProblem`, exact-ZOH CW as in
   ``tests/test_approach_convex.py``): ``solve_scipy_highs`` (sparse LP in
   ``scipy.optimize.linprog``, HiGHS; solve = the linprog call) and ``solve_cvxpy`` (cvxpy +
   Clarabel; solve = Clarabel's reported solve time, cvxpy's compilation counts as build).
   Each peer call assembles and solves from scratch. The solves run in interleaved rounds
   (one call of every row per round, rotating order), so that all rows see the same machine
   state. The three optima must agree (delta-v to 1e-6 relative); ratios rvd / each peer.
   Goal: rvd's solve no slower than either peer (verdict on the min; the median's beside).
2. **Build of every shipped problem** (``ocp/*.toml`` at its own N; files of another kind,
   a ``[rocket]`` ascent, are named and skipped):
   ``ApproachSolver(load_problem(f)).build_time_s`` (min over builds in this process; also the
   first build of that problem in this process and the build in a fresh interpreter, which
   pays for loading the solver plugin), split into transcription
   (:func:`rvd.approach.ocp.build_ocp`) and solver construction (``builder.solver(spec)``);
   then build + solve (``solve_time_s``, verification off) and, as context, the wall time of
   one ``solve_problem(problem)`` with verification (what ``rvd solve`` does, without I/O).
   Goals: V-bar build < 50 ms; every build < 0.3 s; build + solve < 1 s.
3. **Parametric sweeps**: ``horizon.duration_s`` 1800:3600:50 on ``vbar_approach`` (default
   path) and +-10 % of the file's duration in 10 points on ``rbar_cone_approach`` with
   ``[solver] name = "ipopt"`` (its file leaves the solver to ``"auto"``, which may pick
   another one; the resolved method/solver is printed), by :func:`rvd.approach.sweep.run_sweep`
   with verification on and off (and, as context, every point cold: ``warm=False``): builds,
   ``build_time_s``, the sum of the points' solve times; against one point's solve time: the
   mean ``solve_time_s`` of cold solves on fresh builds (one ``ApproachSolver`` per sampled
   value, 5 values of the grid, build excluded) with the same verification setting, one such
   solve after every sweep point (``run_sweep``'s progress callback), so that the reference
   sees the same machine state as the sweep. Each fresh build is called once before
   (an ``enforce = "dense"`` re-solve builds IPOPT's warm-start instance on first use, inside
   that call's ``solve_time_s``). Every sweep is repeated (3 times; once with ``--quick``).
   Goal: ``sweep solve total <= points x 1.2 x one point's solve time``, on the median ratio.
4. **Warm starts** on ``final_approach_closing_speed``, ``rbar_cone_approach``,
   ``flyaround_keepout``, ``elliptic_nonlinear`` as shipped (plus a ``[solver -> ipopt]`` row
   for a problem whose ``"auto"`` solver is not IPOPT: Clarabel ignores starting points): the
   shipped problem solved cold (``solver.solve(p)``) and warm-started
   (``solver.solve(p, warm_start=r_neighbour)``) from the solution at +2 % horizon on the same
   build; iterations, solve time, ratios warm / cold (verification off). If the warm solve
   fails, :class:`~rvd.transcription.solvers.BuiltSolver` retries cold and the iterations and
   time of both count.
5. **Growth in N** of the solve time for ``vbar_approach`` (default path) and
   ``rbar_cone_approach`` (Radau + IPOPT), N = 25, 50, 100, 200, 400: the exponent p of
   t ~ N^p (least squares on log t against log N; iterations, time per iteration and build
   time beside it as context). Goal: p <= 1 (linear or better).

Timing: ``time.perf_counter`` with the garbage collector off during a call; the solver
plugins and peer modules are loaded before the first measurement. The machine is shared
(2 cores; a neighbour's load slows a call by up to ~3x for seconds at a time), so every
figure is the **min** over calls unless said otherwise (medians are printed beside it in
sections 1-3 and are in the JSON; ``xK`` = calls). Section 1 runs 41 interleaved rounds
(11 with ``--quick``); elsewhere a solve is repeated 21 times when it takes < 20 ms, 9 below
0.1 s, 3 below 1 s, else once (at most 5 with ``--quick``; at most 5 in section 4); a build
5 times (3 for builds over 0.5 s; 2 / 1 with ``--quick``). numpy/scipy's OpenBLAS starts
worker threads whose busy-waiting, on 2 shared cores, slows every call that follows (rvd's
derived parameters are a scipy ``expm`` per new horizon): ``--blas-threads 1`` restarts the
script with ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = 1`` (the header
prints what was in effect).

    .venv/bin/python benchmarks/core_bench.py [--quick] [--json OUT] [--sections 1,2,...]
        [--blas-threads N]

``--quick``: fewer repeats, N = 25, 50, 100 in section 5, no fresh-interpreter builds and no
end-to-end ``solve_problem`` in section 2 (about a minute). Peers:
``pip install -r benchmarks/requirements.txt`` (cvxpy, clarabel; scipy is a dependency of
rvd's tests). Exit status 0 when every figure was measured (whatever the goals say); 1 when a
section or a problem's row raised (printed as ERROR, traceback on stderr) or the optima of
section 1 disagree (the figures cannot be compared).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import gc
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib
import traceback
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The convex twins are a test oracle (tests/oracles/convex.py, not in the rvd package): the
# repository root goes on sys.path so that `python benchmarks/core_bench.py` finds them.
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from _common import git_state, versions, write_json  # noqa: E402

from rvd.approach import build_model  # noqa: E402
from rvd.approach.auto import resolve  # noqa: E402
from rvd.approach.ocp import build_ocp  # noqa: E402
from rvd.approach.solve import ApproachSolver, solve_problem, solver_for  # noqa: E402
from rvd.approach.sweep import run_sweep  # noqa: E402
from rvd.config import Problem, load_problem  # noqa: E402
from tests.oracles import convex  # noqa: E402

OCP_DIR = ROOT / "ocp"
VBAR = "vbar_approach"
RBAR = "rbar_cone_approach"
DEFAULT_N = 100
#: Section 1: relative delta-v agreement of the three optima.
AGREE_REL = 1e-6
#: Section 2 goals [s].
VBAR_BUILD_GOAL_S = 0.05
BUILD_GOAL_S = 0.3
BUILD_SOLVE_GOAL_S = 1.0
#: Section 3: the vbar grid, the rbar span (fraction of the file's duration), the rbar count.
VBAR_SWEEP = ("horizon.duration_s", 1800.0, 3600.0, 50)
RBAR_SPAN, RBAR_POINTS = 0.10, 10
SWEEP_SAMPLES = 5
SWEEP_FACTOR = 1.2
#: Sections 3 and 5 run rbar_cone_approach with this solver (its file leaves the solver to
#: "auto"); section 4 adds a row with it for a problem whose "auto" solver is another one.
IPOPT_SOLVER = "ipopt"
#: Section 4.
WARM_PROBLEMS = ("final_approach_closing_speed", "rbar_cone_approach", "flyaround_keepout",
                 "elliptic_nonlinear")
NEIGHBOUR = 1.02
#: Thread-count variables of the BLAS/OpenMP libraries (numpy/scipy ship OpenBLAS): printed in
#: the header, set by --blas-threads.
BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: Section 5.
N_FULL = (25, 50, 100, 200, 400)
N_QUICK = (25, 50, 100)
GROWTH_GOAL = 1.0


# --------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------


def timed(fn: Callable[..., object], *args, **kwargs) -> tuple[object, float]:
    """``(fn(*args, **kwargs), wall seconds)`` with the garbage collector off during the
    call."""
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn(*args, **kwargs)
        return out, time.perf_counter() - t0
    finally:
        gc.enable()


def stat(values) -> dict:
    """min, median and count of a list of seconds (NaN-free)."""
    v = [float(x) for x in values if x is not None and math.isfinite(x)]
    if not v:
        return {"min": math.nan, "median": math.nan, "n": 0}
    return {"min": min(v), "median": statistics.median(v), "n": len(v)}


class Repeats:
    """How many calls a measurement gets, from the first call's time."""

    def __init__(self, quick: bool):
        self.quick = quick
        #: section 1: interleaved rounds of solver calls
        self.rounds = 11 if quick else 41
        #: section 3: repetitions of each sweep with its single-point reference
        self.sweeps = 1 if quick else 3

    def solve(self, seconds: float) -> int:
        if seconds < 0.02:
            n = 21
        elif seconds < 0.1:
            n = 9
        elif seconds < 1.0:
            n = 3
        else:
            n = 1
        return max(1, min(n, 5)) if self.quick else n

    def build(self, seconds: float) -> int:
        if self.quick:
            return 2 if seconds < 0.5 else 1
        return 5 if seconds < 0.5 else 3


def ms(seconds: float | None, width: int = 0) -> str:
    if seconds is None or not math.isfinite(seconds):
        return f"{'-':>{width}}"
    x = seconds * 1e3
    text = f"{x:.2f}" if x < 10 else f"{x:.1f}" if x < 1000 else f"{x:.0f}"
    return f"{text:>{width}}"


def ratio(a: float, b: float) -> float:
    return a / b if (math.isfinite(a) and math.isfinite(b) and b > 0) else math.nan


def rtext(x: float, width: int = 0) -> str:
    return f"{'-':>{width}}" if not math.isfinite(x) else f"{x:{width}.2f}x"


def verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("PASS" if ok else "FAIL")


# --------------------------------------------------------------------------------------------
# Problems
# --------------------------------------------------------------------------------------------


def approach_files(other: bool = False) -> list[Path]:
    """The shipped approach problems ``ocp/*.toml`` (``other``: the files of other kinds,
    e.g. a ``[rocket]`` ascent, which ``load_problem`` does not read)."""
    out = []
    for path in sorted(OCP_DIR.glob("*.toml")):
        with open(path, "rb") as fh:
            kind_other = "rocket" in tomllib.load(fh)
        if kind_other == other:
            out.append(path)
    return out


def shipped(name: str) -> Problem:
    return load_problem(OCP_DIR / f"{name}.toml")


def with_horizon(problem: Problem, **changes) -> Problem:
    return dataclasses.replace(problem, horizon=dataclasses.replace(problem.horizon, **changes))


def with_solver(problem: Problem, solver: str | None) -> Problem:
    return problem if solver is None else dataclasses.replace(problem, solver=solver)


def problem_file_dict(name: str, solver: str | None) -> dict:
    """The raw TOML dict of ``ocp/NAME.toml``, with ``[solver] name`` set if ``solver``."""
    with open(OCP_DIR / f"{name}.toml", "rb") as fh:
        raw = tomllib.load(fh)
    if solver is not None:
        raw.setdefault("solver", {})["name"] = solver
    return raw


def convex_twin(problem: Problem, N: int) -> convex.ConvexProblem:
    """The exact-ZOH CW LP of ``problem`` on N intervals (as ``tests/test_approach_convex.py``
    sets it up)."""
    n = build_model(problem).mean_motion
    return convex.ConvexProblem.cw(n, float(problem.horizon.duration_s), N,
                                   np.r_[problem.initial_position_m, problem.initial_velocity_m_s],
                                   np.r_[problem.final_position_m, problem.final_velocity_m_s],
                                   float(problem.max_accel_m_s2), problem.thrust_limit,
                                   problem.objective_kind)


def resolved_label(problem: Problem) -> str:
    p, _ = resolve(problem)
    return f"{p.horizon.method}/{p.solver}"


def build_split(problem: Problem) -> dict:
    """``ApproachSolver.__init__``'s steps timed one by one: resolve + solver object,
    transcription (``build_ocp``), solver construction (``builder.solver``)."""
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        p, _ = resolve(problem)
        spec = solver_for(p)
        t1 = time.perf_counter()
        ocp = build_ocp(p, solver=spec.name)
        t2 = time.perf_counter()
        ocp.builder.solver(spec)
        t3 = time.perf_counter()
    finally:
        gc.enable()
    return {"resolve_s": t1 - t0, "transcription_s": t2 - t1, "solver_construction_s": t3 - t2}


def solve_repeated(solver: ApproachSolver, rep: Repeats, problem: Problem | None = None) -> dict:
    """Solve on a built solver (verification off) as often as :class:`Repeats` says:
    ``solve_time_s`` and wall time, min and median; the first call's figures apart."""
    def call():
        return solver.solve(problem, verify_solution=False)

    r, wall = timed(call)
    solves, walls, iters = [r.solve_time_s], [wall], [r.iterations]
    first = {"solve_time_s": r.solve_time_s, "wall_s": wall, "iterations": r.iterations,
             "status": r.status, "delta_v_m_s": r.delta_v_m_s}
    for _ in range(rep.solve(r.solve_time_s) - 1):
        r2, w = timed(call)
        if r2.status != r.status:
            raise RuntimeError(f"repeated solve changed status: {r.status} -> {r2.status}")
        solves.append(r2.solve_time_s)
        walls.append(w)
        iters.append(r2.iterations)
    return {"status": r.status, "delta_v_m_s": r.delta_v_m_s, "iterations": iters,
            "solve_time_s": stat(solves), "wall_s": stat(walls), "first": first,
            "message": r.message.splitlines()[0] if r.message else ""}


# --------------------------------------------------------------------------------------------
# Section 1: default path against the peers
# --------------------------------------------------------------------------------------------


def section_default(rep: Repeats, out) -> dict:
    p = with_horizon(shipped(VBAR), intervals=DEFAULT_N)
    q, reason = resolve(p)
    out(f"\n=== 1. Default path: {VBAR} at N = {DEFAULT_N}, as shipped "
        f"(method {p.horizon.method!r}, solver {p.solver!r} -> {q.horizon.method}/{q.solver}) ===")
    out(f"  auto: {reason}")
    res: dict = {"problem": VBAR, "N": DEFAULT_N, "file_method": p.horizon.method,
                 "file_solver": p.solver, "resolved": f"{q.horizon.method}/{q.solver}",
                 "reason": reason}

    # rvd: builds, then solves on the last build
    builds, constructions = [], []
    solver, _ = timed(ApproachSolver, p)
    builds.append(solver.build_time_s)
    constructions.append(solver.built.build_time_s)
    for _ in range(rep.build(solver.build_time_s) - 1):
        solver, _ = timed(ApproachSolver, p)
        builds.append(solver.build_time_s)
        constructions.append(solver.built.build_time_s)
    # solves: the first on the new build apart, then interleaved rounds (each round calls
    # every series once, in a rotating order) so that all series see the same machine state
    first, first_wall = timed(solver.solve, verify_solution=False)
    twin = convex_twin(p, DEFAULT_N)
    # context: a second build re-solved for a new horizon at every call (T (1 + k 1e-4)), the
    # path of a sweep point: the update recomputes the derived parameters (exact-ZOH matrices)
    other = ApproachSolver(p)
    turn = [0]

    def solve_alternating():
        turn[0] += 1
        q = with_horizon(p, duration_s=float(p.horizon.duration_s) * (1 + 1e-4 * turn[0]))
        return other.solve(q, verify_solution=False)

    series: dict[str, Callable[[], object]] = {
        "rvd solve()": lambda: solver.solve(verify_solution=False),
        "rvd solve(problem)": lambda: solver.solve(p, verify_solution=False),
        "rvd solve(new T)": solve_alternating,
        "scipy-highs": lambda: convex.solve_scipy_highs(twin),
        "cvxpy-clarabel": lambda: convex.solve_cvxpy(twin),
    }
    names = list(series)
    calls: dict[str, list] = {k: [] for k in names}
    for i in range(rep.rounds):
        for name in names[i % len(names):] + names[:i % len(names)]:
            calls[name].append(timed(series[name]))

    def rvd_series(name: str) -> dict:
        rs = calls[name]
        statuses = {r.status for r, _ in rs}
        return {"status": "/".join(sorted(statuses)), "delta_v_m_s": rs[0][0].delta_v_m_s,
                "iterations": sorted({r.iterations for r, _ in rs}),
                "solve_time_s": stat([r.solve_time_s for r, _ in rs]),
                "wall_s": stat([w for _, w in rs])}

    plain, update = rvd_series("rvd solve()"), rvd_series("rvd solve(problem)")
    alternating = rvd_series("rvd solve(new T)")
    plain["first"] = {"solve_time_s": first.solve_time_s, "wall_s": first_wall,
                      "iterations": first.iterations, "status": first.status}
    rvd = {"build_time_s": stat(builds), "solver_construction_s": stat(constructions),
           "solve": plain, "solve_with_update": update,
           "solve_alternating_horizon": alternating, "rounds": rep.rounds}
    res["rvd"] = rvd

    # peers: each call assembles and solves the LP from scratch
    peers: dict = {}
    for label in ("scipy-highs", "cvxpy-clarabel"):
        sols = calls[label]
        statuses = {sol.status for sol, _ in sols}
        peers[label] = {"status": "/".join(sorted(statuses)),
                        "delta_v_m_s": sols[0][0].delta_v_m_s, "message": sols[0][0].message,
                        "build_time_s": stat([sol.build_time_s for sol, _ in sols]),
                        "solve_time_s": stat([sol.solve_time_s for sol, _ in sols]),
                        "wall_s": stat([w for _, w in sols])}
    res["peers"] = peers

    # agreement
    dv = plain["delta_v_m_s"]
    agree = {}
    for label, pr in peers.items():
        rel = (abs(pr["delta_v_m_s"] - dv) / abs(dv) if math.isfinite(pr["delta_v_m_s"])
               else math.nan)
        agree[label] = {"rel_diff": rel, "agree": bool(rel <= AGREE_REL)}
    res["agreement"] = agree
    res["optima_agree"] = bool(plain["status"] == "optimal"
                               and all(a["agree"] for a in agree.values())
                               and all(pr["status"] == "optimal" for pr in peers.values()))

    # table
    w = 34
    out(f"  {'[ms], min (median) xcalls':<{w}}{'build':>22}{'solve':>22}{'solve wall':>22}"
        f"{'delta-v [m/s]':>17}  rel. diff")

    def cell(s: dict) -> str:
        return f"{ms(s['min'])} ({ms(s['median'])}) x{s['n']}"

    out(f"  {'rvd ApproachSolver.solve()':<{w}}{cell(rvd['build_time_s']):>22}"
        f"{cell(plain['solve_time_s']):>22}{cell(plain['wall_s']):>22}{dv:17.10f}  "
        f"[{plain['status']}, {'/'.join(map(str, plain['iterations']))} it]")
    out(f"  {'rvd .solve(problem) (update)':<{w}}{'':>22}{cell(update['solve_time_s']):>22}"
        f"{cell(update['wall_s']):>22}{update['delta_v_m_s']:17.10f}")
    out(f"  {'rvd .solve(new T each call) (ctx)':<{w}}{'':>22}"
        f"{cell(alternating['solve_time_s']):>22}{cell(alternating['wall_s']):>22}")
    out(f"  {'rvd first solve on a new build':<{w}}{'':>22}"
        f"{ms(plain['first']['solve_time_s']):>22}{ms(plain['first']['wall_s']):>22}")
    for label, pr in peers.items():
        out(f"  {label:<{w}}{cell(pr['build_time_s']):>22}{cell(pr['solve_time_s']):>22}"
            f"{cell(pr['wall_s']):>22}{pr['delta_v_m_s']:17.10f}  "
            f"{agree[label]['rel_diff']:.1e} {'agree' if agree[label]['agree'] else 'DIFFER'}")
    out(f"  (solves: {rep.rounds} interleaved rounds, one call of each row per round; peer "
        "solve = the solver call: linprog /\n   Clarabel's solve time; peer wall = one whole "
        "call, assembly + solve; build: separate builds; (ctx): another build re-solved for\n"
        "   a new horizon at each call (T (1 + k 1e-4)), as a sweep point is: not counted for "
        "the goal)")

    # ratios and goal
    t_rvd = plain["solve_time_s"]["min"]
    t_rvd_wall = plain["wall_s"]["min"]
    t_rvd_med = plain["solve_time_s"]["median"]
    b_rvd = rvd["build_time_s"]["min"]
    ratios = {}
    out(f"  {'ratio rvd / peer (min; median)':<{w}}{'build':>12}{'solve_time_s':>16}"
        f"{'solve() wall':>16}{'build+solve':>14}")
    for label, pr in peers.items():
        r = {"build": ratio(b_rvd, pr["build_time_s"]["min"]),
             "solve": ratio(t_rvd, pr["solve_time_s"]["min"]),
             "solve_median": ratio(t_rvd_med, pr["solve_time_s"]["median"]),
             "solve_wall": ratio(t_rvd_wall, pr["solve_time_s"]["min"]),
             "build_plus_solve": ratio(b_rvd + t_rvd, pr["build_time_s"]["min"]
                                       + pr["solve_time_s"]["min"])}
        ratios[label] = r
        out(f"  {'  / ' + label:<{w}}{rtext(r['build'], 11)}"
            f"{rtext(r['solve'], 8)} ;{rtext(r['solve_median'], 6)}{rtext(r['solve_wall'], 15)}"
            f"{rtext(r['build_plus_solve'], 13)}")
    res["ratios"] = ratios
    best = min(pr["solve_time_s"]["min"] for pr in peers.values())
    best_med = min(pr["solve_time_s"]["median"] for pr in peers.values())
    ok = bool(t_rvd <= best) if math.isfinite(t_rvd) else False
    ok_med = bool(t_rvd_med <= best_med) if math.isfinite(t_rvd_med) else False
    ok_wall = bool(t_rvd_wall <= best) if math.isfinite(t_rvd_wall) else False
    res["goal"] = {"text": "rvd solve_time_s <= each peer's solve time (min; median beside)",
                   "pass": ok, "median_pass": ok_med, "wall_pass": ok_wall}
    out(f"  GOAL rvd solve no slower than either peer (verdict on min): solve_time_s "
        f"{ms(t_rvd)} ms vs fastest peer {ms(best)} ms: {verdict(ok)} (medians {ms(t_rvd_med)} "
        f"vs {ms(best_med)} ms: {verdict(ok_med)}); solve() wall {ms(t_rvd_wall)} ms: "
        f"{verdict(ok_wall)}")
    if not res["optima_agree"]:
        out("  WARNING: the optima do not agree to 1e-6: the times are not of equal work")
    return res


# --------------------------------------------------------------------------------------------
# Section 2: build of every shipped problem, build + solve
# --------------------------------------------------------------------------------------------

_FRESH = """
import json, sys, time
sys.path.insert(0, {root!r})
from rvd.approach.solve import ApproachSolver
from rvd.config import load_problem
s = ApproachSolver(load_problem({path!r}))
r = s.solve(verify_solution=False)
print(json.dumps({{"build_time_s": s.build_time_s, "solve_time_s": r.solve_time_s}}))
"""


def fresh_process_build(path: Path) -> dict:
    """Build and solve once in a new interpreter (as ``rvd solve`` starts: plugins not yet
    loaded); import time excluded."""
    proc = subprocess.run([sys.executable, "-c", _FRESH.format(root=str(ROOT), path=str(path))],
                          capture_output=True, text=True, timeout=600, cwd=str(ROOT))
    if proc.returncode != 0:
        raise RuntimeError(f"fresh interpreter failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def section_builds(rep: Repeats, out, quick: bool, log) -> dict:
    out("\n=== 2. Build of every shipped problem (ocp/*.toml at its own N), build + solve ===")
    rows: dict = {}
    others = [p.name for p in approach_files(other=True)]
    if others:
        out(f"  (not approach problems, not measured here: {', '.join(others)})")
    for path in approach_files():
        name = path.stem
        log(f"  [2] {name}")
        try:
            p = load_problem(path)
            row: dict = {"N": p.horizon.intervals, "resolved": resolved_label(p)}
            solver, _ = timed(ApproachSolver, p)
            builds = [solver.build_time_s]
            splits = [build_split(p)]
            for _ in range(rep.build(solver.build_time_s) - 1):
                solver, _ = timed(ApproachSolver, p)
                builds.append(solver.build_time_s)
                splits.append(build_split(p))
            row["build_time_s"] = stat(builds)
            row["first_build_in_process_s"] = builds[0]
            for key in ("resolve_s", "transcription_s", "solver_construction_s"):
                row[key] = stat([s[key] for s in splits])
            row["solve"] = solve_repeated(solver, rep)
            row["fresh_process"] = None
            if not quick:
                try:
                    row["fresh_process"] = fresh_process_build(path)
                except (RuntimeError, OSError, ValueError, subprocess.SubprocessError) as exc:
                    # keep the in-process figures; the run still counts it as an error
                    row["fresh_process_error"] = f"{type(exc).__name__}: {exc}"
            if not quick:
                r, wall = timed(solve_problem, p)
                row["solve_problem_verified"] = {"wall_s": wall, "status": r.status,
                                                 "solve_time_s": r.solve_time_s,
                                                 "build_time_s": r.build_time_s}
            else:
                row["solve_problem_verified"] = None
            b, s = row["build_time_s"]["min"], row["solve"]["solve_time_s"]["min"]
            goal = VBAR_BUILD_GOAL_S if name == VBAR else BUILD_GOAL_S
            row["build_goal_s"] = goal
            row["build_pass"] = bool(b < goal)
            row["build_plus_solve_s"] = b + s
            row["build_plus_solve_pass"] = bool(row["solve"]["status"] == "optimal"
                                                and b + s < BUILD_SOLVE_GOAL_S)
            if row["fresh_process"] is not None:
                fb = row["fresh_process"]["build_time_s"]
                row["fresh_build_pass"] = bool(fb < goal)
        except Exception as exc:  # noqa: BLE001 - one problem's failure is its row's
            row = {"error": f"{type(exc).__name__}: {exc}"}
            traceback.print_exc(file=sys.stderr)
        rows[name] = row

    w = 29
    out(f"  {'build [ms]':<{w}}{'method/solver':>24}{'N':>5}{'min':>9}{'median':>9}{'first':>9}"
        f"{'fresh-py':>10}{'transcr.':>10}{'solver':>9}   goal      verdict")
    for name, row in rows.items():
        if "error" in row:
            out(f"  {name:<{w}}ERROR {row['error'][:120]}")
            continue
        fp = row["fresh_process"]
        missing = "ERROR" if "fresh_process_error" in row else "-"
        fresh = ms(fp["build_time_s"], 10) if fp else f"{missing:>10}"
        fv = "" if fp is None else f" (fresh-py {verdict(row['fresh_build_pass'])})"
        out(f"  {name:<{w}}{row['resolved']:>24}{row['N']:>5}{ms(row['build_time_s']['min'], 9)}"
            f"{ms(row['build_time_s']['median'], 9)}{ms(row['first_build_in_process_s'], 9)}"
            f"{fresh}{ms(row['transcription_s']['min'], 10)}"
            f"{ms(row['solver_construction_s']['min'], 9)}   "
            f"< {row['build_goal_s'] * 1e3:3.0f} ms  {verdict(row['build_pass'])}{fv}")
    out("  (min/median over builds in this process, x" + "/".join(sorted(
        {str(r['build_time_s']['n']) for r in rows.values() if 'error' not in r}))
        + "; first = this problem's first build in the process; fresh-py = one build in a new "
        "interpreter;\n   transcr. = build_ocp, solver = builder.solver(spec), min over the "
        "same number of separate builds; verdict on min)")
    out(f"  {'build + solve [ms]':<{w}}{'build':>9}{'solve':>9}{'iter':>6}{'sum':>9}"
        f"{'fresh-py':>10}   goal      verdict   solve_problem() with verification, wall")
    for name, row in rows.items():
        if "error" in row:
            continue
        s = row["solve"]
        fp = row["fresh_process"]
        fresh = (ms(fp["build_time_s"] + fp["solve_time_s"], 10) if fp else
                 f"{'ERROR' if 'fresh_process_error' in row else '-':>10}")
        sp = row["solve_problem_verified"]
        e2e = f"{ms(sp['wall_s'])} ms ({sp['status']})" if sp else "-"
        status = "" if s["status"] == "optimal" else f" [{s['status']}]"
        out(f"  {name:<{w}}{ms(row['build_time_s']['min'], 9)}{ms(s['solve_time_s']['min'], 9)}"
            f"{s['iterations'][0]:>6}{ms(row['build_plus_solve_s'], 9)}{fresh}   < 1000 ms  "
            f"{verdict(row['build_plus_solve_pass'])}{status:<7}  {e2e}")
    ok_rows = [r for r in rows.values() if "error" not in r]
    summary = {
        "vbar_build_pass": rows.get(VBAR, {}).get("build_pass"),
        "all_builds_pass": bool(ok_rows) and all(r["build_time_s"]["min"] < BUILD_GOAL_S
                                                 for r in ok_rows) and len(ok_rows) == len(rows),
        "all_build_plus_solve_pass": bool(ok_rows) and all(r["build_plus_solve_pass"]
                                                           for r in ok_rows)
        and len(ok_rows) == len(rows),
    }
    n_b = sum(r["build_time_s"]["min"] < BUILD_GOAL_S for r in ok_rows)
    n_s = sum(r["build_plus_solve_pass"] for r in ok_rows)
    vb = rows.get(VBAR, {})
    out(f"  GOAL V-bar build < 50 ms: {ms(vb.get('build_time_s', {}).get('min'))} ms: "
        f"{verdict(summary['vbar_build_pass'])}; every build < 0.3 s: {n_b}/{len(rows)}: "
        f"{verdict(summary['all_builds_pass'])}; build + solve < 1 s: {n_s}/{len(rows)}: "
        f"{verdict(summary['all_build_plus_solve_pass'])}")
    return {"rows": rows, "summary": summary}


# --------------------------------------------------------------------------------------------
# Section 3: sweeps
# --------------------------------------------------------------------------------------------


class ReferenceSolves:
    """``run_sweep``'s progress callback: after each sweep point, one cold solve on the next of
    the fresh builds ``[(ApproachSolver, problem), ...]`` (round robin)."""

    def __init__(self, fresh: list, verify: bool):
        self.fresh, self.verify = fresh, verify
        self.results: list = []
        self.wall_s = 0.0

    def __call__(self, done: int, total: int, point) -> None:
        t0 = time.perf_counter()
        solver, q = self.fresh[(done - 1) % len(self.fresh)]
        r, _ = timed(solver.solve, q, verify_solution=self.verify)
        self.results.append(r)
        self.wall_s += time.perf_counter() - t0  # the whole callback, gc.collect included


SWEEP_CONFIGS = (("warm, verify on", True, True), ("warm, verify off", True, False),
                 ("cold, verify off", False, False))


def section_sweeps(rep: Repeats, out, log) -> dict:
    out("\n=== 3. Parametric sweeps: one build, warm-started points, against a fresh solve per "
        "point ===")
    T0 = float(shipped(RBAR).horizon.duration_s)
    specs = [(VBAR, None, VBAR_SWEEP),
             (RBAR, IPOPT_SOLVER, ("horizon.duration_s", T0 * (1 - RBAR_SPAN),
                                  T0 * (1 + RBAR_SPAN), RBAR_POINTS))]
    res: dict = {}
    for name, solver_name, (key, start, stop, count) in specs:
        source = problem_file_dict(name, solver_name)  # run_sweep takes the parsed file too
        base = with_solver(shipped(name), solver_name)
        entry: dict = {"key": key, "start": start, "stop": stop, "count": count,
                       "solver_override": solver_name, "resolved": resolved_label(base),
                       "repetitions": rep.sweeps}
        # the reference: a fresh build at each sampled value; every call is its cold solve
        # (update resets guesses, gates and tightenings), the first one on the new build
        idx = np.unique(np.round(np.linspace(0, count - 1, SWEEP_SAMPLES)).astype(int))
        values = [float(v) for v in np.linspace(start, stop, count)[idx]]
        log(f"  [3] {name}: {len(values)} fresh builds for the single-point reference")
        fresh = [(ApproachSolver(q), q) for q in
                 (with_horizon(base, duration_s=v) for v in values)]
        entry["sampled_values"] = values
        # one call each first: a tightening (enforce = "dense") re-solve builds IPOPT's
        # warm-start instance on first use, and solve_time_s of that call includes its
        # construction (also counted in build_time_s); the reference is the steady state
        first_calls = [timed(solver.solve, q, verify_solution=True)[0] for solver, q in fresh]
        entry["first_call_verify_on_solve_time_s"] = [r.solve_time_s for r in first_calls]
        runs = {label: {"warm": warm, "verify": verify, "solve_time_s": [], "one_point_s": [],
                        "ratio": [], "build_time_s": [], "wall_time_s": [], "builds": [],
                        "iterations": [], "optimal": [], "points": count, "reference": []}
                for label, warm, verify in SWEEP_CONFIGS}
        for r_i in range(rep.sweeps):
            for label, warm, verify in SWEEP_CONFIGS:
                log(f"  [3] {name} sweep {label} ({r_i + 1}/{rep.sweeps})")
                # the reference interleaved with the sweep: after each sweep point, one cold
                # solve on the next fresh build (round robin), so both see the same machine
                reference = ReferenceSolves(fresh, verify)
                sw, _ = timed(run_sweep, source, [(key, start, stop, count)], reference,
                              warm=warm, verify=verify)
                ref, ref_wall = reference.results, reference.wall_s
                one = float(np.mean([r.solve_time_s for r in ref]))
                rec = runs[label]
                rec["solve_time_s"].append(sw.solve_time_s)
                rec["one_point_s"].append(one)
                rec["ratio"].append(ratio(sw.solve_time_s, count * one))
                rec["build_time_s"].append(sw.build_time_s)
                rec["wall_time_s"].append(sw.wall_time_s - ref_wall)
                rec["builds"].append(sw.builds)
                rec["iterations"].append(sw.iterations)
                rec["optimal"].append(sw.counts()["optimal"])
                rec["reference"].append({"solve_time_s": [r.solve_time_s for r in ref],
                                         "iterations": [r.iterations for r in ref],
                                         "statuses": [r.status for r in ref]})
        for rec in runs.values():
            rec["ratio_median"] = float(np.median(rec["ratio"]))
            rec["pass"] = bool(rec["ratio_median"] <= SWEEP_FACTOR
                               and all(n == count for n in rec["optimal"]))
        entry["runs"] = runs
        res[name] = entry

    w = 24
    out(f"  {'sweep [ms]':<{w}}{'builds':>7}{'build':>8}{'optimal':>9}{'iter':>6}"
        f"{'solves min':>12}{'median':>9}{'wall':>8}{'1 point':>9}{'solves/(n x 1pt)':>26}"
        "   goal <= 1.2x (median)")
    for name, entry in res.items():
        over = "" if entry["solver_override"] is None else \
            f", [solver] name = {entry['solver_override']!r}"
        out(f"  {name} {entry['key']} {entry['start']:g}:{entry['stop']:g}:{entry['count']} "
            f"({entry['resolved']}{over}), x{entry['repetitions']}")
        for label, rec in entry["runs"].items():
            goal = verdict(rec["pass"]) if rec["warm"] else "(context: every point cold)"
            rs = rec["ratio"]
            spread = (f"{np.median(rs):.2f}x ({min(rs):.2f}-{max(rs):.2f})" if len(rs) > 1
                      else f"{rs[0]:.2f}x")
            out(f"  {'  ' + label:<{w}}{max(rec['builds']):>7}{ms(min(rec['build_time_s']), 8)}"
                f"{min(rec['optimal']):>5}/{rec['points']:<3}{rec['iterations'][0]:>6}"
                f"{ms(min(rec['solve_time_s']), 12)}{ms(statistics.median(rec['solve_time_s']), 9)}"
                f"{min(rec['wall_time_s']):7.2f}s{ms(statistics.median(rec['one_point_s']), 9)}"
                f"{spread:>26}   {goal}")
        k = len(entry["sampled_values"])
        ref = entry["runs"]["warm, verify off"]["reference"][0]["iterations"][:k]
        ref_on = entry["runs"]["warm, verify on"]["reference"][0]["iterations"][:k]
        at = ", ".join(f"{v:g}" for v in entry["sampled_values"])
        first = entry["first_call_verify_on_solve_time_s"]
        out(f"    1 point at {entry['key']} = {at}: iterations {ref} (verify on: {ref_on}); "
            f"first call on each fresh build, verify on: mean {ms(float(np.mean(first)))} ms "
            "(not used)")
    out("  (solves = sum of the points' solve_time_s of one run_sweep call; 1 point = mean "
        "solve_time_s of cold solves on fresh builds at the\n   sampled values, same verify, "
        "one after each sweep point (run_sweep's progress callback, round robin over the "
        "values;\n   each build called once before: see above); ratio: median (range) over "
        "the repetitions; build = SweepResult.build_time_s;\n   wall = run_sweep's wall time "
        "less the reference solves)")
    res["summary"] = {"pass": all(rec["pass"] for e in res.values() if "runs" in e
                                  for rec in e["runs"].values() if rec["warm"])}
    return res


# --------------------------------------------------------------------------------------------
# Section 4: warm starts
# --------------------------------------------------------------------------------------------


def section_warm(rep: Repeats, out, log) -> dict:
    out(f"\n=== 4. Warm starts: the shipped problem cold vs warm-started from the solution at "
        f"{(NEIGHBOUR - 1) * 100:+.0f} % horizon (same build, verification off) ===")
    rows: dict = {}
    cases = []
    for name in WARM_PROBLEMS:
        cases.append((name, name, None))
        try:
            auto_solver = resolve(shipped(name))[0].solver
        except Exception:  # noqa: BLE001 - the row itself reports the error
            continue
        if auto_solver != IPOPT_SOLVER:
            # e.g. Clarabel ignores starting points: the IPOPT row shows what a warm start does
            cases.append((f"{name} [solver -> {IPOPT_SOLVER}]", name, IPOPT_SOLVER))
    for label, name, solver_name in cases:
        log(f"  [4] {label}")
        try:
            p = with_solver(shipped(name), solver_name)
            T = float(p.horizon.duration_s)
            p_nb = with_horizon(p, duration_s=T * NEIGHBOUR)
            solver = ApproachSolver(p)
            if not solver.accepts(p_nb):
                raise RuntimeError("the +2 % neighbour needs another build")
            nb = solver.solve(p_nb, verify_solution=False)
            cold, warm = [], []
            r_cold, _ = timed(solver.solve, p, verify_solution=False)
            r_warm, _ = timed(solver.solve, p, warm_start=nb, verify_solution=False)
            cold.append(r_cold)
            warm.append(r_warm)
            n = rep.solve(r_cold.solve_time_s)
            for _ in range(min(n, 5) - 1):
                cold.append(timed(solver.solve, p, verify_solution=False)[0])
                warm.append(timed(solver.solve, p, warm_start=nb, verify_solution=False)[0])
            row = {"problem": name, "solver_override": solver_name,
                   "resolved": resolved_label(p), "N": p.horizon.intervals,
                   "neighbour": {"duration_s": T * NEIGHBOUR, "status": nb.status,
                                 "iterations": nb.iterations, "delta_v_m_s": nb.delta_v_m_s}}
            for kind, rs in (("cold", cold), ("warm", warm)):
                row[kind] = {"status": rs[0].status, "iterations": rs[0].iterations,
                             "delta_v_m_s": rs[0].delta_v_m_s,
                             "solve_time_s": stat([r.solve_time_s for r in rs])}
            row["iteration_ratio"] = ratio(row["warm"]["iterations"], row["cold"]["iterations"])
            row["time_ratio"] = ratio(row["warm"]["solve_time_s"]["min"],
                                      row["cold"]["solve_time_s"]["min"])
            dv_c, dv_w = row["cold"]["delta_v_m_s"], row["warm"]["delta_v_m_s"]
            row["delta_v_rel_diff"] = abs(dv_w - dv_c) / abs(dv_c)
        except Exception as exc:  # noqa: BLE001 - one problem's failure is its row's
            row = {"error": f"{type(exc).__name__}: {exc}"}
            traceback.print_exc(file=sys.stderr)
        rows[label] = row
    w = 42
    out(f"  {'problem':<{w}}{'method/solver':>24}{'N':>5}{'cold it':>9}{'warm it':>9}"
        f"{'it ratio':>10}{'cold [ms]':>11}{'warm [ms]':>11}{'t ratio':>9}  delta-v cold / "
        "warm (rel. diff)")
    for name, row in rows.items():
        if "error" in row:
            out(f"  {name:<{w}}ERROR {row['error'][:120]}")
            continue
        c, wm = row["cold"], row["warm"]
        st = "" if c["status"] == wm["status"] == "optimal" else \
            f"  [{c['status']} / {wm['status']}]"
        out(f"  {name:<{w}}{row['resolved']:>24}{row['N']:>5}{c['iterations']:>9}"
            f"{wm['iterations']:>9}{rtext(row['iteration_ratio'], 9)}"
            f"{ms(c['solve_time_s']['min'], 11)}{ms(wm['solve_time_s']['min'], 11)}"
            f"{rtext(row['time_ratio'], 8)}  {c['delta_v_m_s']:.6f} / {wm['delta_v_m_s']:.6f} "
            f"({row['delta_v_rel_diff']:.1e}){st}")
    out("  (times: min of solve_time_s over x" + "/".join(sorted({
        str(r['cold']['solve_time_s']['n']) for r in rows.values() if 'error' not in r}))
        + " calls each; iterations of the first call; ratio = warm / cold)")
    return {"rows": rows}


# --------------------------------------------------------------------------------------------
# Section 5: growth in N
# --------------------------------------------------------------------------------------------


def growth_exponent(Ns, times) -> float:
    pts = [(n, t) for n, t in zip(Ns, times, strict=True) if math.isfinite(t) and t > 0]
    if len(pts) < 2:
        return math.nan
    return float(np.polyfit(np.log([n for n, _ in pts]), np.log([t for _, t in pts]), 1)[0])


def section_growth(rep: Repeats, Ns, out, log) -> dict:
    out(f"\n=== 5. Growth of the solve time in N (N = {', '.join(map(str, Ns))}; t ~ N^p, "
        "least squares on log-log) ===")
    res: dict = {}
    for name, solver_name in ((VBAR, None), (RBAR, IPOPT_SOLVER)):
        p = with_solver(shipped(name), solver_name)
        rows = []
        for N in Ns:
            log(f"  [5] {name} N={N}")
            q = with_horizon(p, intervals=N)
            solver = ApproachSolver(q)
            s = solve_repeated(solver, rep)
            rows.append({"N": N, "build_time_s": solver.build_time_s, "status": s["status"],
                         "iterations": s["iterations"][0], "solve_time_s": s["solve_time_s"],
                         "delta_v_m_s": s["delta_v_m_s"]})
        t = [r["solve_time_s"]["min"] if r["status"] == "optimal" else math.nan for r in rows]
        per_it = [ti / r["iterations"] if r["iterations"] > 0 else math.nan
                  for ti, r in zip(t, rows, strict=True)]
        k = growth_exponent(Ns, t)
        entry = {"resolved": resolved_label(p), "solver_override": solver_name,
                 "rows": rows, "exponent": k,
                 "build_exponent": growth_exponent(Ns, [r["build_time_s"] for r in rows]),
                 "per_iteration_exponent": growth_exponent(Ns, per_it),
                 "pass": bool(math.isfinite(k) and k <= GROWTH_GOAL)}
        res[name] = entry
    w = 24
    out(f"  {'problem':<{w}}{'':>24}" + "".join(f"{'N=' + str(n):>10}" for n in Ns)
        + "       p   goal p <= 1")
    for name, e in res.items():
        rows = e["rows"]
        out(f"  {name:<{w}}{e['resolved'] + ' solve [ms]':>24}"
            + "".join(ms(r["solve_time_s"]["min"], 10) if r["status"] == "optimal"
                      else f"{r['status']:>10}" for r in rows)
            + f"{e['exponent']:8.2f}   {verdict(e['pass'])}")
        out(f"  {'':<{w}}{'iterations':>24}" + "".join(f"{r['iterations']:>10}" for r in rows)
            + f"{'':8}")
        out(f"  {'':<{w}}{'solve / iteration [ms]':>24}"
            + "".join(ms(r["solve_time_s"]["min"] / max(r["iterations"], 1), 10) for r in rows)
            + f"{e['per_iteration_exponent']:8.2f}   (context)")
        out(f"  {'':<{w}}{'build [ms]':>24}" + "".join(ms(r["build_time_s"], 10) for r in rows)
            + f"{e['build_exponent']:8.2f}   (context)")
        out(f"  {'':<{w}}{'delta-v [m/s]':>24}"
            + "".join(f"{r['delta_v_m_s']:10.5f}" for r in rows))
    out("  (solve: min of solve_time_s over calls on one build per N, verification off)")
    return res


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


def warm_up(log) -> None:
    """Load the solver plugins (HiGHS, IPOPT, CVODES) and the peer modules once."""
    t0 = time.perf_counter()
    vbar = shipped(VBAR)
    solve_problem(with_horizon(vbar, intervals=8))
    solve_problem(with_horizon(shipped(RBAR), intervals=8))
    twin = convex_twin(vbar, 8)
    convex.solve_scipy_highs(twin)
    convex.solve_cvxpy(twin)
    log(f"(warm-up {time.perf_counter() - t0:.1f} s)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="fewer repeats, N up to 100, no fresh-interpreter builds (~1 min)")
    ap.add_argument("--json", type=Path, help="write every figure to this JSON file")
    ap.add_argument("--sections", default="1,2,3,4,5", help="comma-separated, default all")
    ap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    ap.add_argument("--blas-threads", type=int, default=None, metavar="N",
                    help="run with OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = N "
                         "(the script restarts itself with them set); default: as the "
                         "environment has them")
    args = ap.parse_args(argv)
    if args.blas_threads is not None and argv is None:
        want = str(args.blas_threads)
        if any(os.environ.get(k) != want for k in BLAS_ENV):
            env = dict(os.environ, **{k: want for k in BLAS_ENV})
            sys.stdout.flush()
            os.execve(sys.executable, [sys.executable, *sys.argv], env)
    sections = {int(s) for s in args.sections.split(",") if s.strip()}
    rep = Repeats(args.quick)
    Ns = N_QUICK if args.quick else N_FULL

    def out(line: str = "") -> None:
        print(line, flush=True)

    def log(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    t_start = time.perf_counter()
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    vers = versions(("rvd", "casadi", "numpy", "scipy", "cvxpy", "clarabel"))
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    head = {"date": date, "python": platform.python_version(), "machine": platform.machine(),
            "cores": os.cpu_count(), "load_average_start": load[0], "versions": vers,
            "git": git_state(), "quick": args.quick,
            "blas_threads_env": {k: os.environ.get(k) for k in BLAS_ENV}}
    quick = "; --quick" if args.quick else ""
    out(f"core_bench {date}: Python {head['python']}, {head['machine']}, {head['cores']} cores "
        f"(shared), load average {load[0]:.2f}; git {head['git']}{quick}")
    out("  " + ", ".join(f"{k} {v}" for k, v in vers.items()) + "; BLAS threads: "
        + ", ".join(f"{k}={os.environ.get(k, 'unset')}" for k in BLAS_ENV))
    out("  times: min over calls (median where shown), time.perf_counter, gc off per call; "
        "solve = the solver call (rvd solve_time_s)")
    warm_up(log)

    report: dict = {"environment": head}
    errors: list[str] = []
    table = [(1, "default_path", lambda: section_default(rep, out)),
             (2, "builds", lambda: section_builds(rep, out, args.quick, log)),
             (3, "sweeps", lambda: section_sweeps(rep, out, log)),
             (4, "warm_starts", lambda: section_warm(rep, out, log)),
             (5, "growth", lambda: section_growth(rep, Ns, out, log))]
    for number, key, run in table:
        if number not in sections:
            continue
        t0 = time.perf_counter()
        try:
            report[key] = run()
        except Exception as exc:  # noqa: BLE001 - report, go on with the next section
            traceback.print_exc(file=sys.stderr)
            report[key] = {"error": f"{type(exc).__name__}: {exc}"}
            errors.append(f"section {number} ({key}): {type(exc).__name__}: {exc}")
            out(f"\n  ERROR in section {number}: {type(exc).__name__}: {exc}")
        report[key]["seconds"] = time.perf_counter() - t0
        log(f"  section {number}: {report[key]['seconds']:.0f} s")

    # a row that could not be measured makes the run incomplete
    for number, key in ((2, "builds"), (4, "warm_starts")):
        for row_name, row in report.get(key, {}).get("rows", {}).items():
            if "error" in row:
                errors.append(f"section {number} ({key}), {row_name}: {row['error']}")
            if "fresh_process_error" in row:
                errors.append(f"section {number} ({key}), {row_name}, fresh interpreter: "
                              f"{row['fresh_process_error']}")

    # summary of the goals
    out("\n=== summary of the goals ===")
    lines = []
    s1 = report.get("default_path", {})
    if "goal" in s1:
        r = s1["ratios"]
        lines.append(f"1. vbar N=100 rvd solve <= each peer: {verdict(s1['goal']['pass'])} "
                     f"(rvd / scipy-highs {rtext(r['scipy-highs']['solve'])}, rvd / "
                     f"cvxpy-clarabel {rtext(r['cvxpy-clarabel']['solve'])}; optima "
                     f"{'agree' if s1['optima_agree'] else 'DISAGREE'} to 1e-6)")
        if not s1["optima_agree"]:
            errors.append("section 1: the optima disagree")
    s2 = report.get("builds", {}).get("summary")
    if s2:
        lines.append(f"2. V-bar build < 50 ms: {verdict(s2['vbar_build_pass'])}; every build "
                     f"< 0.3 s: {verdict(s2['all_builds_pass'])}; build + solve < 1 s: "
                     f"{verdict(s2['all_build_plus_solve_pass'])}")
    s3 = report.get("sweeps", {})
    if "summary" in s3:
        parts = [f"{name} {label}: {rtext(rec['ratio_median'])} {verdict(rec['pass'])}"
                 for name, e in s3.items() if isinstance(e, dict) and "runs" in e
                 for label, rec in e["runs"].items() if rec["warm"]]
        lines.append("3. sweep solve total / (points x one point) <= 1.2: " + "; ".join(parts))
    s4 = report.get("warm_starts", {}).get("rows")
    if s4:
        lines.append("4. warm / cold iterations (time): " + ", ".join(
            f"{n} {rtext(r['iteration_ratio'])} ({rtext(r['time_ratio'])})" if "error" not in r
            else f"{n} ERROR" for n, r in s4.items()))
    s5 = report.get("growth", {})
    if VBAR in s5:
        lines.append("5. solve-time growth p <= 1: " + ", ".join(
            f"{n} N^{e['exponent']:.2f} {verdict(e['pass'])}" for n, e in s5.items()
            if isinstance(e, dict) and "exponent" in e)
            + f" (N = {Ns[0]}..{Ns[-1]})")
    for line in lines:
        out("  " + line)
    for e in errors:
        out("  ERROR " + e)
    total = time.perf_counter() - t_start
    load_end = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    report["summary"] = {"lines": lines, "errors": errors, "seconds": total,
                         "load_average_end": load_end}
    out(f"  total {total:.0f} s, load average now {load_end:.2f}")
    if args.json:
        write_json(args.json, report)
        out(f"  figures written to {args.json}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
