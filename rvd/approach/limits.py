r"""Size limits of an approach problem, checked before anything is built.

Building the NLP is the expensive part of a solve, and its cost grows with the number of
decision variables and rows; a problem file with ``intervals = 10000000`` (or ``substeps =
100000``, or thousands of constraints) would otherwise run for hours and exhaust the memory
before any error. :func:`estimate_size` counts, from the problem alone (no CasADi), what the
transcription will create:

.. math::

    n_w \approx N\,\big(n_x (1 + e) + n_u c\big) + n_x + n_u (c - 1), \qquad
    n_g \approx N\,\big(n_x (1 + e) + q + n_u (c - 1) + n_c p\big) + q (c - 1) + n_a
          + 6\,n_{wp}

with :math:`N` intervals, :math:`n_x` states (6, or 13 for a free final time on the
linear/nonlinear models), :math:`n_u` decision controls (6 for L1 fuel, 4 for L2, else 3),
:math:`c = 2` for linear controls (1 for ZOH), :math:`e` extra state variables per interval
(trapezoidal 1, Hermite-Simpson 2, Radau its degree, shooting and exact ZOH 0), :math:`p`
path-constraint points per interval (trapezoidal and exact ZOH 1, Hermite-Simpson 2, Radau
its degree, multiple shooting its substeps), :math:`n_c` path constraints, :math:`q = 1`
with a thrust-norm row per control point (L2 fuel or a norm limit), :math:`n_a` the path
constraints on the thrust (plume impingement: also at the initial node) and :math:`n_{wp}`
the waypoints (a window of a path constraint makes the count an upper bound). These are the
counts of :class:`~rvd.transcription.nlp.NLPBuilder` on the shipped problems (exact for the
stagewise layouts; the condensed exact-ZOH LP is smaller, the estimate an upper bound).

The memory and build time follow measurements of ``ApproachSolver`` on this code (casadi
3.8, one core): ~3.6 kB and ~0.1 ms per variable or row, plus, for multiple shooting, ~90 kB
and ~1.7 ms per integrator step (intervals x substeps) and ~1.5 kB x substeps for every path
row at a substep (those rows are expressions of the whole chain of steps before them). They
are order-of-magnitude estimates (a factor of 2 either way); the solve itself usually takes
one to ten times the build.

The horizon is bounded too: at most ``orbits`` target orbital periods, and at most
``orbits_per_interval`` per interval, beyond which the CVODES re-integration that verifies a
plan (and the target-orbit propagation of the time-varying models) gives up.

:data:`LIMITS` are the documented limits; :func:`check_size` raises :class:`InputError`
(exit 2) naming each exceeded limit and the estimate, unless ``force`` (``rvd solve
--force``, ``rvd sweep --force``; :func:`rvd.approach.solve.solve_problem` and
:class:`~rvd.approach.solve.ApproachSolver` take ``force=True``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from rvd.approach.problem import Problem
from rvd.errors import InputError

__all__ = ["LIMITS", "SizeEstimate", "check_size", "estimate_size", "size_issues"]

#: what :func:`check_size` allows without ``force``: at the variable limit the build takes
#: ~40 s and ~1.5 GB; memory_bytes keeps any combination of the others on a laptop
LIMITS: dict[str, float] = {
    "intervals": 20_000,
    "substeps": 1_000,
    "decision_variables": 200_000,
    "constraint_rows": 400_000,
    "path_constraints": 200,
    "waypoints": 1_000,
    "memory_bytes": 4e9,
    # the truth-model verification (CVODES, rtol 1e-10, at most 1e5 steps per interval) and
    # the target-orbit propagation give up on intervals of many orbits (CV_TOO_MUCH_WORK)
    "orbits": 1_000,
    "orbits_per_interval": 20,
}

_BYTES_PER_ENTRY = 3.6e3        # per decision variable or row
_SECONDS_PER_ENTRY = 1.0e-4
_BYTES_PER_STEP = 9.0e4         # per multiple-shooting integrator step
_SECONDS_PER_STEP = 1.7e-3
_BYTES_PER_ROW_STEP = 1.5e3     # per path row at a substep, per substep of depth
_SECONDS_PER_ROW_STEP = 1.3e-5
_BASE_BYTES = 1.5e8             # the interpreter, CasADi and the model


@dataclass(frozen=True)
class SizeEstimate:
    """What the transcription of a problem will create, and what building it costs."""

    intervals: int
    substeps: int
    method: str
    decision_variables: int
    constraint_rows: int
    points_per_interval: int
    path_constraints: int
    waypoints: int
    shooting_steps: int
    memory_bytes: float
    build_time_s: float
    orbits: float = 0.0

    def describe(self) -> str:
        """One line: variables, rows, memory and build time."""
        return (f"{self.method}, {self.intervals} intervals: ~{_count(self.decision_variables)} "
                f"decision variables, ~{_count(self.constraint_rows)} constraint rows, "
                f"~{_bytes(self.memory_bytes)} memory and ~{_duration(self.build_time_s)} to "
                "build")


def _count(n: float) -> str:
    return f"{n:.3g}" if n >= 1e6 else f"{int(n)}"


def _integer(n: float) -> str:
    return f"{int(n)}"


def _orbits(n: float) -> str:
    return f"{n:.3g}"


def _bytes(b: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b / 1e3:.3g} kB"


def _duration(s: float) -> str:
    if s >= 86400:
        return f"{s / 86400:.3g} days"
    if s >= 3600:
        return f"{s / 3600:.3g} h"
    if s >= 60:
        return f"{s / 60:.3g} min"
    return f"{s:.2g} s"


#: (extra state variables per interval, path-constraint points per interval) by method;
#: "degree" / "substeps": the horizon's own
_PER_INTERVAL = {
    "trapezoidal": (1, 1),
    "hermite-simpson": (2, 2),
    "radau": ("degree", "degree"),
    "multiple-shooting": (0, "substeps"),
    "exact-zoh": (0, 1),
}


def estimate_size(problem: Problem) -> SizeEstimate:
    """Counts and costs of ``problem``'s NLP (method ``"auto"`` resolved first), without
    building anything."""
    if problem.horizon.method == "auto" or problem.solver == "auto":
        from rvd.approach.auto import resolve

        problem = resolve(problem)[0]
    hz = problem.horizon
    N, method = int(hz.intervals), hz.method
    extra, points = _PER_INTERVAL.get(method, ("degree", "degree"))
    own = {"degree": int(hz.degree), "substeps": int(hz.substeps)}
    extra = own.get(extra, extra) if isinstance(extra, str) else extra
    points = own.get(points, points) if isinstance(points, str) else points
    nx = 13 if hz.free and problem.model != "cw" else 6
    weights = problem.objective_weights
    nu = 6 if "fuel-l1" in weights else 4 if "fuel-l2" in weights else 3
    c = 2 if hz.control == "linear" else 1
    cone_row = 1 if ("fuel-l2" in weights or problem.thrust_limit == "norm") else 0
    n_c, n_wp = len(problem.constraints), len(problem.waypoints)
    variables = N * (nx * (1 + extra) + nu * c) + nx + nu * (c - 1) + (1 if hz.free else 0)
    # a constraint on the thrust (not the state alone) is also enforced at the initial node
    thrust_rows = sum(1 for con in problem.constraints if not con.state_only)
    rows = (N * (nx * (1 + extra) + cone_row + nu * (c - 1) + n_c * points) + cone_row * (c - 1)
            + thrust_rows + 6 * n_wp)
    entries = variables + rows
    memory = _BASE_BYTES + _BYTES_PER_ENTRY * entries
    seconds = _SECONDS_PER_ENTRY * entries
    steps = 0
    if method == "multiple-shooting":
        steps = N * int(hz.substeps)
        deep_rows = N * n_c * points  # path rows at substeps, each ~substeps/2 steps deep
        memory += _BYTES_PER_STEP * steps + _BYTES_PER_ROW_STEP * deep_rows * hz.substeps
        seconds += _SECONDS_PER_STEP * steps + _SECONDS_PER_ROW_STEP * deep_rows * hz.substeps
    T = hz.duration_s if hz.duration_s is not None else hz.max_duration_s
    orbits = T / _period(problem)
    return SizeEstimate(intervals=N, substeps=int(hz.substeps), method=method,
                        decision_variables=int(variables), constraint_rows=int(rows),
                        points_per_interval=int(points), path_constraints=n_c, waypoints=n_wp,
                        shooting_steps=int(steps), memory_bytes=float(memory),
                        build_time_s=float(seconds), orbits=float(orbits))


@functools.lru_cache(maxsize=1)
def _gm() -> float:
    """The shipped fields' GM [m^3/s^2], read once per process (parsing the field's file
    took ~7 ms of every build)."""
    from rvd.gravity import load_field

    return float(load_field("point_mass").mu)


def _period(problem: Problem) -> float:
    """The target's orbital period [s] (the field's GM: every shipped field shares EGM96's)."""
    return 2.0 * math.pi * math.sqrt(problem.target.semi_major_axis_m**3 / _gm())


def size_issues(problem: Problem, estimate: SizeEstimate | None = None) -> list[str]:
    """Every :data:`LIMITS` entry ``problem`` exceeds, one phrase each (empty: within)."""
    e = estimate or estimate_size(problem)
    checks = [
        ("intervals", e.intervals, "horizon.intervals", _integer),
        ("substeps", e.substeps if e.method == "multiple-shooting" else 0,
         "horizon.substeps", _integer),
        ("path_constraints", e.path_constraints, "[[constraint]] tables", _integer),
        ("waypoints", e.waypoints, "[[waypoint]] tables", _integer),
        ("decision_variables", e.decision_variables, "decision variables (estimate)", _count),
        ("constraint_rows", e.constraint_rows, "constraint rows (estimate)", _count),
        ("memory_bytes", e.memory_bytes, "memory to build (estimate)", _bytes),
        ("orbits", e.orbits, "the horizon's target orbits", _orbits),
        ("orbits_per_interval", e.orbits / max(e.intervals, 1),
         "target orbits per interval", _orbits),
    ]
    out = []
    for key, value, what, fmt in checks:
        limit = LIMITS[key]
        if math.isfinite(value) and value > limit:
            out.append(f"{what} {fmt(value)} is above the limit {fmt(limit)}")
    return out


def check_size(problem: Problem, *, force: bool = False) -> SizeEstimate:
    """The size estimate of ``problem``; :class:`InputError` naming each exceeded limit and
    the estimate unless ``force`` (then the limits are not applied)."""
    estimate = estimate_size(problem)
    if force:
        return estimate
    issues = size_issues(problem, estimate)
    if issues:
        raise InputError("problem too large: " + "; ".join(issues) + f" ({estimate.describe()}"
                         "); reduce it, or use --force (force=True) to lift the size limits")
    return estimate
