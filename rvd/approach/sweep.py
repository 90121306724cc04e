"""Parametric sweeps of an approach problem: one NLP build per structure, warm-started solves.

:func:`run_sweep` takes a problem file (or its parsed TOML dict) and one or more keys of that
file, each with a grid ``numpy.linspace(start, stop, count)``, and solves every combination.
Each point is the file with the value(s) set, validated by :func:`rvd.config.parse_problem`
exactly as ``rvd solve`` validates a file (an :class:`~rvd.errors.InputError` at a point makes
that point ``"invalid"``, it does not stop the sweep), then solved by an
:class:`~rvd.approach.solve.ApproachSolver`: one build per
:func:`~rvd.approach.ocp.structure_key`, so that a parameter (``horizon.duration_s``,
``thrust.max_accel_m_s2``, ``initial.position_m[0]`` ...) reuses one build and a structural
key (``horizon.intervals``) builds once per value.

Points are solved in a serpentine (boustrophedon) order over the grid, so that consecutive
points are grid neighbours; each point warm-starts (IPOPT: primal-dual) from the nearest
already-solved optimal point of the same structure, nearest in the normalized coordinates
``(value - start) / (stop - start)`` of each key.

Keys are dotted keys of the problem *file*, with an optional index: ``horizon.duration_s``,
``initial.position_m[0]``, ``constraint[1].half_angle_deg`` (an ``[[constraint]]`` table, then
its key). A key missing from the file is created (``horizon.degree``); one that
:func:`~rvd.config.parse_problem` does not know (a typo, a table that does not exist) is an
input error, as are non-numeric keys, indices out of range, repeated keys and grids of more
than :data:`MAX_POINTS` points: all raised before any solve.
"""

from __future__ import annotations

import copy
import itertools
import math
import re
import textwrap
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rvd.errors import InputError

#: The largest grid :func:`run_sweep` accepts (a size limit: every point is one solve).
MAX_POINTS = 10_000

#: Keys that :func:`rvd.config.parse_problem` reads as integers (``_Table.integer``): their
#: grid values are rounded, and a grid whose values are not whole numbers is refused.
INTEGER_KEYS = frozenset({"horizon.intervals", "horizon.degree", "horizon.substeps",
                          "target.gravity_degree", "solver.max_iter", "solver.print_level"})

_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)(?:\[(\d+)\])?")

#: progress(done, total, point): called after each point is processed
Progress = Callable[[int, int, "SweepPoint"], None]


# --------------------------------------------------------------------------------------------
# Keys and grids
# --------------------------------------------------------------------------------------------


def _parse_key(key: str) -> tuple[str | int, ...]:
    """``"constraint[1].half_angle_deg"`` -> ``("constraint", 1, "half_angle_deg")``."""
    path: list[str | int] = []
    for segment in key.split("."):
        m = _SEGMENT.fullmatch(segment)
        if m is None:
            raise InputError(f"--vary key {key!r} is malformed: expected dotted names with an "
                             "optional [index], e.g. initial.position_m[0] or "
                             "constraint[1].half_angle_deg")
        path.append(m.group(1))
        if m.group(2) is not None:
            path.append(int(m.group(2)))
    return tuple(path)


def _format_key(path: Sequence[str | int]) -> str:
    out = ""
    for tok in path:
        out += f"[{tok}]" if isinstance(tok, int) else (f".{tok}" if out else tok)
    return out


def parse_vary(text: str) -> tuple[str, float, float, int]:
    """``"KEY=START:STOP:COUNT"`` -> ``(key, start, stop, count)``; :class:`InputError` names
    what is malformed (not three numbers, COUNT not an integer or < 1, a malformed key)."""
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError(f"--vary {text!r}: expected KEY=START:STOP:COUNT, e.g. "
                         "horizon.duration_s=1800:3600:10")
    key = _format_key(_parse_key(key))
    parts = [s.strip() for s in spec.split(":")]
    if len(parts) != 3:
        raise InputError(f"--vary {key}: expected START:STOP:COUNT (three numbers separated "
                         f"by ':'), got {spec!r}")
    bounds = []
    for label, s in zip(("START", "STOP"), parts[:2], strict=True):
        try:
            value = float(s)
        except ValueError:
            raise InputError(f"--vary {key}: {label} must be a number, got {s!r}") from None
        if not math.isfinite(value):
            raise InputError(f"--vary {key}: {label} must be finite, got {s!r}")
        bounds.append(value)
    try:
        count = int(parts[2])
    except ValueError:
        raise InputError(f"--vary {key}: COUNT must be an integer, got {parts[2]!r}") from None
    if count < 1:
        raise InputError(f"--vary {key}: COUNT must be >= 1, got {count}")
    return key, bounds[0], bounds[1], count


@dataclass(frozen=True)
class SweepKey:
    """One varied key of the problem file and its grid."""

    key: str                      # canonical spelling, e.g. "constraint[1].half_angle_deg"
    path: tuple[str | int, ...]   # ("constraint", 1, "half_angle_deg")
    start: float
    stop: float
    count: int
    integer: bool                 # read by parse_problem as an integer (INTEGER_KEYS)
    values: tuple[float | int, ...]
    created: bool                 # not in the file: added at each point

    def normalized(self, i: int) -> float:
        """Grid coordinate of value ``i``: (value - start) / (stop - start) (0 if equal)."""
        span = self.stop - self.start
        return 0.0 if span == 0 else (float(self.values[i]) - self.start) / span


def _lookup(data: dict, sk_key: str, path: tuple[str | int, ...], source: str
            ) -> tuple[bool, Any]:
    """(exists, value) of ``path`` in the raw TOML dict; :class:`InputError` when the path
    cannot exist (an index out of range or into something that is not an array, a name into
    an array of tables without an index)."""
    node: Any = data
    for i, tok in enumerate(path):
        where = _format_key(path[:i])
        if isinstance(tok, int):
            if not isinstance(node, list):
                raise InputError(f"--vary {sk_key}: {where} is not an array in {source}; it "
                                 "cannot be indexed")
            if tok >= len(node):
                raise InputError(f"--vary {sk_key}: index {tok} is out of range ({where} has "
                                 f"{len(node)} element(s) in {source})")
            node = node[tok]
            continue
        if isinstance(node, list):
            raise InputError(f"--vary {sk_key}: {where} is an array (of {len(node)} "
                             f"element(s)) in {source}: give an index, e.g. {where}[0]."
                             f"{_format_key(path[i:])}")
        if not isinstance(node, dict):
            raise InputError(f"--vary {sk_key}: {where} = {node!r} in {source} is not a "
                             "table; it has no keys")
        if tok not in node:
            ints = [j for j in range(i, len(path)) if isinstance(path[j], int)]
            if ints:
                raise InputError(f"--vary {sk_key}: {_format_key(path[:ints[0] + 1])} does "
                                 f"not exist in {source} (array elements cannot be created)")
            return False, None
        node = node[tok]
    return True, node


def _assign(data: dict, path: tuple[str | int, ...], value: Any) -> None:
    """Set ``path`` in the raw TOML dict, creating missing tables on the way."""
    node: Any = data
    for tok in path[:-1]:
        if isinstance(tok, str) and tok not in node:
            node[tok] = {}
        node = node[tok]
    node[path[-1]] = value


def _grid_values(key: str, start: float, stop: float, count: int, integer: bool
                 ) -> tuple[float | int, ...]:
    values = np.linspace(start, stop, count)
    if not integer:
        return tuple(float(v) for v in values)
    rounded = np.round(values)
    bad = [float(v) for v, r in zip(values, rounded, strict=True)
           if abs(v - r) > 1e-9 * max(1.0, abs(v))]
    if bad:
        raise InputError(f"--vary {key}: {key} is an integer key, but the grid "
                         f"{start:g}:{stop:g}:{count} has non-integer values (e.g. {bad[0]:g}); "
                         "choose START, STOP and COUNT so that every value is a whole number")
    return tuple(int(r) for r in rounded)


def _unknown_key_error(exc: InputError, path: tuple[str | int, ...], existing_depth: int
                       ) -> bool:
    """Is ``exc`` parse_problem's unknown-key error about the created part of ``path``?"""
    msg = str(exc)
    if "unknown key" not in msg:
        return False
    return any(repr(_format_key(path[:i])) in msg for i in range(existing_depth + 1,
                                                                  len(path) + 1))


def _sweep_keys(data: dict, vary: Sequence[tuple[str, float, float, int]], source: str,
                parse_problem) -> list[SweepKey]:
    if not vary:
        raise InputError("nothing to sweep: give at least one --vary KEY=START:STOP:COUNT")
    keys: list[SweepKey] = []
    seen: set[str] = set()
    for entry in vary:
        try:
            raw_key, start, stop, count = entry
        except (TypeError, ValueError):
            raise InputError(f"a sweep entry must be (key, start, stop, count), got "
                             f"{entry!r}") from None
        path = _parse_key(str(raw_key).strip())
        key = _format_key(path)
        for label, v in (("START", start), ("STOP", stop)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(f"--vary {key}: {label} must be a finite number, got {v!r}")
        if isinstance(count, bool) or not isinstance(count, int | np.integer):
            raise InputError(f"--vary {key}: COUNT must be an integer, got {count!r}")
        if count < 1:
            raise InputError(f"--vary {key}: COUNT must be >= 1, got {count}")
        if key in seen:
            raise InputError(f"--vary {key} is given twice: vary each key once")
        seen.add(key)
        exists, current = _lookup(data, key, path, source)
        if exists and (isinstance(current, bool) or not isinstance(current, int | float)):
            if isinstance(current, list):
                raise InputError(f"--vary {key}: {key} is an array in {source}: sweep one "
                                 f"element, e.g. {key}[0] (only numeric keys can be swept)")
            kind = {str: "string", dict: "table", bool: "boolean"}.get(type(current),
                                                                     type(current).__name__)
            raise InputError(f"--vary {key}: {key} is a {kind} ({current!r}) in {source}; only "
                             "numeric keys can be swept")
        if count > MAX_POINTS:
            raise InputError(f"--vary {key}: COUNT = {count} is more than {MAX_POINTS} points "
                             "(the sweep's size limit)")
        integer = _format_key([t for t in path if isinstance(t, str)]) in INTEGER_KEYS
        values = _grid_values(key, float(start), float(stop), int(count), integer)
        if not exists:
            # created: parse_problem must know it (its unknown-key check catches typos and
            # tables that do not exist); a value error only says this value is invalid
            depth = next(i for i in range(len(path), -1, -1)
                         if _lookup(data, key, path[:i], source)[0])
            probe = copy.deepcopy(data)
            _assign(probe, path, values[0])
            try:
                parse_problem(probe, source)
            except InputError as exc:
                if _unknown_key_error(exc, path, depth):
                    raise InputError(f"--vary {key}: no such key in {source}: {exc}") from None
                kind = next((kind for kind in ("string", "array", "table")
                             if f"{key} must be a{'n' if kind == 'array' else ''} {kind}"
                             in str(exc)), None)
                if kind is not None:  # parse_problem's type check: not a number
                    raise InputError(f"--vary {key}: {key} is a {kind} key ({exc}); only "
                                     "numeric keys can be swept") from None
        keys.append(SweepKey(key=key, path=path, start=float(start), stop=float(stop),
                             count=int(count), integer=integer, values=values,
                             created=not exists))
    total = math.prod(k.count for k in keys)
    if total > MAX_POINTS:
        sizes = " x ".join(f"{k.count} {k.key}" for k in keys)
        raise InputError(f"the sweep has {total} points ({sizes}), more than {MAX_POINTS} "
                         "points (the size limit): use smaller COUNTs")
    return keys


def serpentine(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Every index of a grid of ``shape``, consecutive ones one step apart in one axis
    (boustrophedon: the last axis runs fastest, reversing each time an earlier one steps)."""
    if not shape:
        return [()]
    head, rest = shape[0], serpentine(shape[1:])
    out = []
    for i in range(head):
        out.extend((i, *r) for r in (rest if i % 2 == 0 else reversed(rest)))
    return out


# --------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------


@dataclass
class SweepPoint:
    """One grid point: its values, how it went, and (optimal or not) its solver result."""

    index: int                         # position in the grid (itertools.product order)
    grid_index: tuple[int, ...]
    values: dict[str, float | int]
    status: str = "invalid"  # "optimal" | "unverified" | "infeasible" | "failed" | "invalid"
    delta_v_m_s: float | None = None
    solve_time_s: float = 0.0
    iterations: int = 0
    message: str = ""
    verified: bool | None = None       # the CVODES re-integration is within tolerance
    warm_started_from: int | None = None
    order: int = -1                    # when it was solved (0 = first)
    build: int | None = None           # which build solved it (0 = first)
    wall_time_s: float = 0.0           # update + solve + verification
    result: Any = None                 # the ApproachResult (None for an invalid point)

    def to_json(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "values": dict(self.values),
            "status": self.status,
            "delta_v_m_s": _finite(self.delta_v_m_s),
            "solve_time_s": float(self.solve_time_s),
            "iterations": int(self.iterations),
            "message": self.message,
            "verified": self.verified,
            "warm_started_from": self.warm_started_from,
            "order": self.order,
            "build": self.build,
            "wall_time_s": float(self.wall_time_s),
        }


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


@dataclass
class SweepResult:
    """All points of a sweep (grid order) and what it cost; :meth:`to_json` is pinned."""

    file: str
    keys: list[SweepKey]
    points: list[SweepPoint]
    builds: int = 0
    build_time_s: float = 0.0
    wall_time_s: float = 0.0
    name: str = ""
    structures: list[tuple] = field(default_factory=list)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(k.count for k in self.keys)

    @property
    def solve_time_s(self) -> float:
        return float(sum(p.solve_time_s for p in self.points))

    @property
    def iterations(self) -> int:
        return int(sum(p.iterations for p in self.points))

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in ("optimal", "unverified", "infeasible", "failed", "invalid")}
        for p in self.points:
            out[p.status] = out.get(p.status, 0) + 1
        return out

    def delta_v_grid(self) -> np.ndarray:
        """delta-v [m/s] as an array of :attr:`shape`, NaN where not optimal."""
        grid = np.full(self.shape, np.nan)
        for p in self.points:
            if p.status == "optimal" and p.delta_v_m_s is not None:
                grid[p.grid_index] = p.delta_v_m_s
        return grid

    def to_json(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "name": self.name,
            "keys": [k.key for k in self.keys],
            "grid": {k.key: {"start": k.start, "stop": k.stop, "count": k.count,
                             "values": list(k.values)} for k in self.keys},
            "builds": int(self.builds),
            "build_time_s": float(self.build_time_s),
            "solve_time_s": self.solve_time_s,
            "iterations": self.iterations,
            "wall_time_s": float(self.wall_time_s),
            "counts": self.counts(),
            "points": [p.to_json() for p in self.points],
        }


# --------------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------------


def _read_file(path: Path) -> dict:
    """The raw TOML dict of a problem file (the file checks of :func:`rvd.config.load_problem`:
    UTF-8 text, BOM, NUL bytes, size, malformed TOML)."""
    from rvd.config import read_problem_data

    return read_problem_data(path)


class _Build:
    """One :class:`ApproachSolver` of the sweep and the optimal points it has solved (their
    grid coordinates and results, for warm starts)."""

    def __init__(self, solver, index: int, n_keys: int):
        self.solver, self.index = solver, index
        self._constructed_s = solver.built.build_time_s
        self.coords = np.zeros((0, n_keys))
        self.indices: list[int] = []
        self.results: list[Any] = []

    @property
    def build_time_s(self) -> float:
        """Transcription and construction, plus the instances the solver builds on first use
        (IPOPT's warm-start instance, HiGHS' interior-point fallback)."""
        return self.solver.build_time_s + self.solver.built.build_time_s - self._constructed_s

    def add(self, coord: np.ndarray, index: int, result) -> None:
        self.coords = np.vstack([self.coords, coord])
        self.indices.append(index)
        self.results.append(result)

    def nearest(self, coord: np.ndarray) -> tuple[int | None, Any]:
        """The nearest solved point (ties: the most recently solved)."""
        if not self.indices:
            return None, None
        d = np.linalg.norm(self.coords - coord, axis=1)
        j = len(d) - 1 - int(np.argmin(d[::-1]))
        return self.indices[j], self.results[j]


def run_sweep(path_or_dict: str | Path | dict, vary: Sequence[tuple[str, float, float, int]],
              progress: Progress | None = None, *, warm: bool = True,
              verify: bool = True, force: bool = False) -> SweepResult:
    """Solve the problem file at every point of the grid of ``vary``.

    Args:
        path_or_dict: an ``ocp/*.toml`` path, or its parsed TOML dict (not modified).
        vary: ``(key, start, stop, count)`` per key (:func:`parse_vary` of
            ``KEY=START:STOP:COUNT``); the grid is every combination of
            ``numpy.linspace(start, stop, count)``.
        progress: called as ``progress(done, total, point)`` after each point.
        force: lift the size limits of :mod:`rvd.approach.limits` (``rvd sweep --force``).
        warm: warm-start each point from its nearest solved neighbour (False: every point
            cold, from the problem's own initial guess; for comparisons).
        verify: re-integrate each optimal point on the truth model (``rvd solve`` does).

    Raises :class:`InputError` for a bad file or bad keys/grids, before any solve; never for
    a point (an invalid, infeasible or failed point is recorded with its status)."""
    from rvd.approach import ocp as ocp_mod
    from rvd.approach.solve import ApproachSolver
    from rvd.config import parse_problem

    t_wall = time.perf_counter()
    if isinstance(path_or_dict, dict):
        source, raw = "<dict>", copy.deepcopy(path_or_dict)
    else:
        source = str(path_or_dict)
        raw = _read_file(Path(path_or_dict))
    try:
        base = parse_problem(copy.deepcopy(raw), source=source)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None
    keys = _sweep_keys(raw, vary, source, parse_problem)

    shape = tuple(k.count for k in keys)
    grid = list(itertools.product(*(range(n) for n in shape)))
    position = {g: i for i, g in enumerate(grid)}
    points = [SweepPoint(index=i, grid_index=g,
                         values={k.key: k.values[j] for k, j in zip(keys, g, strict=True)})
              for i, g in enumerate(grid)]
    result = SweepResult(file=source, keys=keys, points=points, name=base.name)

    builds: list[_Build] = []
    by_key: dict[tuple, _Build] = {}  # structure_key of the problem as parsed -> its build
    for order, g in enumerate(serpentine(shape)):
        point = points[position[g]]
        point.order = order
        coord = np.array([k.normalized(j) for k, j in zip(keys, g, strict=True)])
        data = copy.deepcopy(raw)
        for k in keys:
            _assign(data, k.path, point.values[k.key])
        t0 = time.perf_counter()
        try:
            problem = parse_problem(data, source=source)
            skey = ocp_mod.structure_key(problem)
            build = by_key.get(skey)
            if build is None or not build.solver.accepts(problem):
                # ("auto" method/solver resolve per problem: another key may share a build)
                build = next((b for b in builds if b.solver.accepts(problem)), None)
            if build is None:
                build = _Build(ApproachSolver(problem, force=force), len(builds), len(keys))
                builds.append(build)
            else:
                # a reused build skips build_ocp's boundary-state check: do it here
                range_scale = ocp_mod.scales(problem, 0.0)[0]
                ocp_mod.check_boundary_states(problem, 1e-6 * range_scale)
            by_key[skey] = build
            neighbour, warm_start = build.nearest(coord) if warm else (None, None)
            res = build.solver.solve(problem, warm_start=warm_start, verify_solution=verify)
        except InputError as exc:
            point.status, point.message = "invalid", str(exc)
        except RuntimeError as exc:  # a CasADi evaluation error: this point failed
            point.status, point.message = "failed", f"solver error: {exc}"
        else:
            point.status, point.message = res.status, res.message
            point.delta_v_m_s = res.delta_v_m_s if res.status == "optimal" else None
            point.solve_time_s, point.iterations = float(res.solve_time_s), int(res.iterations)
            point.warm_started_from = neighbour
            point.build = build.index
            point.result = res
            if res.verification:
                point.verified = bool(res.verification["within_tolerance"])
            if res.status == "optimal":
                build.add(coord, point.index, res)
        point.wall_time_s = time.perf_counter() - t0
        if progress is not None:
            progress(order + 1, len(points), point)

    result.builds = len(builds)
    result.build_time_s = float(sum(b.build_time_s for b in builds))
    result.structures = [b.solver.structure for b in builds]
    result.wall_time_s = time.perf_counter() - t_wall
    return result


# --------------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------------


def sweep_json_text(result: SweepResult) -> str:
    """The pinned sweep JSON as text."""
    import json

    return json.dumps(result.to_json(), indent=1, allow_nan=False) + "\n"


def write_sweep_json(result: SweepResult, path) -> None:
    """The pinned sweep JSON, written atomically (:func:`rvd.outputs.atomic_write`)."""
    from rvd.outputs import atomic_write

    text = sweep_json_text(result)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


_NOT_SOLVED = {"infeasible": ("tab:red", "infeasible"), "failed": ("tab:orange", "failed"),
               "unverified": ("tab:purple", "unverified"),
               "invalid": ("tab:gray", "invalid input")}


def _mark_unsolved(ax, x: Sequence[float], statuses: Sequence[str]) -> None:
    """An x on the bottom axis at each point that did not solve, coloured by status."""
    for status, (colour, label) in _NOT_SOLVED.items():
        xs = [xi for xi, s in zip(x, statuses, strict=True) if s == status]
        if xs:
            ax.plot(xs, np.zeros(len(xs)), "x", color=colour, ms=8, mew=2, clip_on=False,
                    transform=ax.get_xaxis_transform(), label=label, zorder=5)


def _edges(values: Sequence[float]) -> np.ndarray:
    """Cell edges around grid values (a single value gets a cell of +-5 %, or +-0.5)."""
    v = np.asarray(values, float)
    if v.size == 1:
        half = 0.05 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.r_[2 * v[0] - mid[0], mid, 2 * v[-1] - mid[-1]]


def plot_sweep(result: SweepResult, path, *, fmt: str | None = None) -> None:
    """The trade curve (one key), a delta-v map (two keys: pcolormesh, unsolved cells masked
    and crossed) or one curve per combination of the other keys against the first (three or
    more); written atomically to ``path`` as ``fmt`` (png, pdf, svg; default: from the
    extension of ``path``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rvd.outputs import atomic_write, figure_format

    fmt = fmt or figure_format(path, "figure")

    keys, dv = result.keys, result.delta_v_grid()
    status = np.empty(result.shape, dtype=object)
    for p in result.points:
        status[p.grid_index] = p.status
    counts = result.counts()
    summary = ", ".join(f"{n} {s}" for s, n in counts.items() if n)
    fig, ax = plt.subplots(figsize=(8.5, 6))
    x = np.asarray(keys[0].values, float)
    if len(keys) == 1:
        ax.plot(x, dv, "o-", color="tab:blue", ms=4, label="optimal")
        _mark_unsolved(ax, x, list(status))
        ax.set_ylabel("delta-v [m/s]")
        ax.set_title(f"{result.name}: delta-v against {keys[0].key}\n({summary})")
    elif len(keys) == 2:
        y = np.asarray(keys[1].values, float)
        mesh = ax.pcolormesh(_edges(x), _edges(y), np.ma.masked_invalid(dv).T,
                             cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label="delta-v [m/s]")
        for s, (colour, label) in _NOT_SOLVED.items():
            ii, jj = np.nonzero(status == s)
            if ii.size:
                ax.plot(x[ii], y[jj], "x", color=colour, ms=8, mew=2, ls="none", label=label)
        ax.set_ylabel(keys[1].key)
        ax.set_title(f"{result.name}: delta-v over {keys[0].key} and {keys[1].key}\n"
                     f"({summary}; unsolved cells masked)")
    else:
        others = keys[1:]
        combos = list(itertools.product(*(range(k.count) for k in others)))
        for c in combos:
            label = ", ".join(f"{k.key}={k.values[j]:g}" for k, j in zip(others, c,
                                                                           strict=True))
            ax.plot(x, dv[(slice(None), *c)], "o-", ms=3, lw=1, label=label)
        flat = [status[(i, *c)] for c in combos for i in range(len(x))]
        _mark_unsolved(ax, [xi for _ in combos for xi in x], flat)
        ax.set_ylabel("delta-v [m/s]")
        title = (f"{result.name}: delta-v against {keys[0].key}, one curve per combination "
                 f"of {', '.join(k.key for k in others)}")
        ax.set_title(textwrap.fill(title, 80) + f"\n({len(combos)} curves; {summary})",
                     fontsize=10)
    ax.set_xlabel(keys[0].key)
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    if 0 < len(handles) <= 16:
        ax.legend(fontsize=7)
    fig.tight_layout()

    def write(tmp):
        fig.savefig(tmp, dpi=110, format=fmt)

    try:
        atomic_write(path, write)
    finally:
        plt.close(fig)
