"""Issue 7 item 8: a property-based test (hypothesis) of ``rvd solve``'s error boundary.

Strategies (:func:`cases`) start from a shipped problem file (``ocp/vbar_approach.toml``, which
solves in milliseconds, is the main seed; the five others are drawn less often) and mutate

- its data, 0 to 3 times: drop a key, a table or an array element; retype a value (number ->
  string, array -> number, table -> array, bool, 1e308, -0.0, nan, inf, a datetime, control
  and format characters in a string ...); perturb a number (scaled by a random factor, sign
  flipped, shifted, int -> float); set a number to an extreme (+-1e300, 1e103, 5e-324, -0.0,
  nan, inf, 2**63 - 1 ...); add a misspelt or unknown key; add a valid table or key the seeds
  do not use (``[solver]`` with options, ``[[waypoint]]``, other constraint kinds, other
  objectives, models and methods); repeat an array element (many ``[[constraint]]`` tables);
  the result is written back by a small TOML writer (:func:`dumps`);
- then, sometimes, its text and bytes: a key line or table header duplicated (a TOML error), a
  truncation at a random byte, CRLF line ends, a UTF-8 BOM, UTF-16 / UTF-32, Latin-1 with
  non-ASCII in a string, a NUL byte, a raw control character or a random byte, a 2 MB file;
- and the command line: ``--intervals`` (mostly 2..12 so that every solve stays short; also 0,
  -1, huge, not a number, given twice), ``--method`` / ``--solver`` (every valid choice and
  random strings), ``--json`` / ``--plot`` (none, new, an existing file, the input itself by
  three spellings, each other, a folder, a folder that does not exist, odd or missing
  extensions, ``-``, ``""``, ``/dev/null``, a name that is not UTF-8, a name too long),
  ``--warm-start`` (missing, a folder, the problem file, junk, a valid previous result,
  a result with NaN, reversed or empty arrays), ``--quiet``, ``--force``, an unknown option,
  a missing option value, the problem path (missing, a folder, a symlink), the option order.

Every example runs in a fresh folder that also holds ``existing.json`` and ``existing.png``
(sentinel content), a folder ``afolder`` and a symlink ``link-to-problem.json``, and asserts
(:func:`check`) on what a terminal would show (Python streams, C-level output of IPOPT and
CasADi, Python warnings as the interpreter's default filters show them):

- exit code in {0, 2, 3} (4 is an internal error: a bug); no ``Traceback``;
- for exit 2 one line ``rvd solve: error: ...`` (argparse: the usage, then one line);
- no leaked warning (a Python ``...Warning:`` line or CasADi's ``WARNING(...)``);
- for any failure a message on stderr, nothing on stdout and the folder byte-identical (no
  partial output, no temporary, every pre-existing file unchanged);
- for exit 0 only the requested outputs changed, each complete (JSON with status "optimal",
  a figure in the format of its extension; with ``--json -`` stdout is that JSON alone);
- a bounded run time (:data:`BOUND_S` per example in-process, :data:`SUBPROCESS_TIMEOUT_S` for
  a subprocess).

Budget (derandomized, ``database=None``: the same examples on every run): 500 examples
in-process through :func:`rvd.cli.main`, plus 5 runs of ``python -m rvd`` as subprocesses with
a timeout (2 fixed solves that write outputs, 3 drawn: a hang is caught there), plus the saved
cases. Problems that solve slowly get ``--intervals`` 2..12 or fail fast; ``--force`` (which
lifts the size limits) is only drawn when no number of the file was changed, and never with a
bad ``--intervals``. Measured on 2 cores, with the failures found so far skipped (they end
an example early): 500 in-process examples 19-23 s, the 5 subprocesses 3 s, the saved cases
3 s: ~30 s wall for ``python -m pytest tests/test_cli_fuzz.py -q`` once the library passes
(11 s today, as the fuzz test stops at its first failure and the saved failures end early).
``RVD_FUZZ_EXAMPLES=N`` makes an exploratory run of N random (not derandomized) examples.

Cases found are kept under ``tests/fuzz_cases/``: ``<name>.toml`` (the problem file's exact
bytes), ``<name>.args`` (the arguments after ``rvd``, one per line; ``{problem}`` is the
problem file's path, ``{dir}`` the folder holding it and the files above; a line ``# exit: N``
also asserts that exit code, other ``#`` lines are comments) and optionally
``<name>.warm.json`` (copied to ``{dir}/warm.json``). :func:`test_saved_case` runs each with
the same assertions. To save a new failure: run with ``RVD_FUZZ_SAVE=/some/folder``; every
failing example is written there as ``last.toml`` / ``last.args`` (/ ``last.warm.json``), and
hypothesis replays the minimal one last.
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import io
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from rvd.cli import main
from rvd.config import GUESSES, METHODS, SOLVERS

ROOT = Path(__file__).resolve().parent.parent
OCP = ROOT / "ocp"
CASES = Path(__file__).resolve().parent / "fuzz_cases"

#: seconds one in-process example may take (the slowest of ~15000 explored: ~1 s, a solve and
#: a figure; an egm96 field ~3 s; the bound is wide for a loaded 2-core CI machine, and finite)
BOUND_S = 30.0
#: seconds a subprocess example may take before it counts as a hang (interpreter start and
#: imports ~1.5 s of it)
SUBPROCESS_TIMEOUT_S = 60.0

SENTINEL = b"precious: must survive every failed run\n"
PNG, PDF, SVG = b"\x89PNG\r\n\x1a\n", b"%PDF-", b"<?xml"

#: seed problem -> weight (vbar solves in milliseconds: it is the main seed)
SEEDS = {
    "vbar_approach": 8,
    "flyaround_keepout": 1,
    "out_of_plane_correction": 1,
    "rbar_cone_approach": 1,
    "final_approach_closing_speed": 1,
    "elliptic_nonlinear": 1,
}
SEED_DATA = {name: tomllib.loads((OCP / f"{name}.toml").read_text(encoding="utf-8"))
             for name in SEEDS}


# --------------------------------------------------------------------------------------------
# A small TOML writer (tomllib reads only)
# --------------------------------------------------------------------------------------------

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
            "\r": "\\r"}


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")  # TOML strings cannot hold them raw
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _string(k)


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, datetime.date | datetime.time):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML for {type(v).__name__}")


def _is_array_of_tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _emit(table: dict, path: list[str], lines: list[str]) -> None:
    for k, v in table.items():
        if not isinstance(v, dict) and not _is_array_of_tables(v):
            lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in table.items():
        dotted = ".".join(_key(p) for p in [*path, k])
        if isinstance(v, dict):
            lines += ["", f"[{dotted}]"]
            _emit(v, [*path, k], lines)
        elif _is_array_of_tables(v):
            for item in v:
                lines += ["", f"[[{dotted}]]"]
                _emit(item, [*path, k], lines)


def dumps(data: dict) -> str:
    """TOML text of a document (what :func:`tomllib.loads` gives back, nan aside)."""
    lines: list[str] = []
    _emit(data, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


# --------------------------------------------------------------------------------------------
# Strategies
# --------------------------------------------------------------------------------------------


def _entries(node, path=()):
    """(path, value) of every table entry and array element below ``node``."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        yield (*path, k), v
        if isinstance(v, dict | list):
            yield from _entries(v, (*path, k))


def _parent(data, path):
    for k in path[:-1]:
        data = data[k]
    return data


def _label(path) -> str:
    return ".".join(f"[{p}]" if isinstance(p, int) else p for p in path).replace(".[", "[")


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


NAN, INF = float("nan"), float("inf")
SPECIAL_VALUES = [1e308, -1e308, -0.0, 0.0, NAN, INF, -INF, 5e-324, 1e-300, 0, -1, 10**7,
                  2**63 - 1, True, False, "", "nan", "1e3", "inf", [], {}, [NAN, 0.0, 0.0],
                  [1e308, 1e308, 1e308], datetime.datetime(1979, 5, 27, 7, 32,
                                                           tzinfo=datetime.UTC),
                  datetime.date(2024, 2, 29)]
NASTY_CHARS = st.characters(categories=["Cc", "Cf", "Zl", "Zp"])
EXTREME_FLOATS = [1e300, -1e300, 1e308, -1e308, 1e200, 1e103, 1e30, -1e30, 5e-324, -5e-324,
                  1e-300, 0.0, -0.0, NAN, INF, -INF]
EXTREME_INTS = [0, -1, 2**31, 2**63 - 1, -(2**63), 10**100]
FACTORS = [-1.0, 0.0, 1e-9, 1e-3, 0.5, 0.99, 1.01, 2.0, 10.0, 1e3, 1e6, 1e12, 1e300]
KNOWN_KEYS = ["name", "description", "duration_s", "intervals", "method", "degree",
              "integrator", "substeps", "solver", "print_level", "tol", "max_iter",
              "gravity", "gravity_degree", "eccentricity", "kind", "enforce", "limit",
              "guess", "min_duration_s", "max_duration_s", "weights", "time_s", "model"]


def _solver_table(name, options):
    return {"name": name, **options}


#: (path, value) of valid additions: a [solver] table with options (print_level makes IPOPT
#: print on stdout), waypoints, other constraint kinds, weighted objectives, other models
EXTENSIONS = st.one_of(
    st.builds(lambda name, options: (("solver",), _solver_table(name, options)),
              st.sampled_from(SOLVERS),
              st.fixed_dictionaries({}, optional={
                  "print_level": st.sampled_from([0, 1, 5, 12]),
                  "max_iter": st.sampled_from([1, 3, 50]),
                  "tol": st.sampled_from([1e-14, 1e-6, 1e-2]),
                  "initial_guess": st.sampled_from(GUESSES)})),
    st.builds(lambda f, pos: (("waypoint",), [{"time_s": f, "position_m": pos}]),
              st.sampled_from([0.5, 1350.0, 1e9]),
              st.sampled_from([[-500.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e6, 0.0, 0.0]])),
    st.sampled_from([
        (("constraint",), [{"kind": "keep-out-ellipsoid", "center_m": [0.0, 0.0, 0.0],
                            "semi_axes_m": [5.0, 5.0, 5.0], "enforce": "dense"}]),
        (("constraint",), [{"kind": "keep-out-sphere", "center_m": [-500.0, 0.0, 0.0],
                            "radius_m": 50.0, "from_time_s": 100.0, "to_time_s": INF}]),
        (("constraint",), [{"kind": "closing-speed", "slope_1_s": 0.0, "offset_m_s": 0.0}]),
        (("constraint",), [{"kind": "plume-impingement", "range_m": 1e6,
                            "half_angle_deg": 89.0}]),
        (("constraint",), [{"kind": "approach-cone", "apex_m": [0.0, 0.0, 0.0],
                            "axis": [-1.0, 0.0, 0.0], "half_angle_deg": 1e-6}]),
        (("objective",), {"kind": "weighted", "weights": {"fuel-l1": 1.0, "energy": 1e-3}}),
        (("objective",), {"kind": "time"}),
        (("objective",), {"kind": "energy"}),
        (("horizon", "control"), "linear"),
        (("horizon", "method"), "multiple-shooting"),
        (("horizon", "integrator"), "rkg"),
        (("horizon", "degree"), 9),
        (("dynamics", "model"), "nonlinear"),
        (("dynamics", "model"), "linear"),
        (("target", "gravity"), "j2"),
        (("target", "gravity_degree"), 4),
        (("thrust", "limit"), "norm"),
        (("verification", "position_tolerance_m"), 1e-9),
    ]),
)


def retyped(value) -> st.SearchStrategy:
    options = [st.sampled_from(SPECIAL_VALUES), st.text(max_size=10), st.floats(),
               st.integers(-(2**63), 2**63 - 1)]
    if _is_number(value):
        options += [st.just(str(value)), st.just([value]), st.just(-value),
                    st.just({"value": value})]
    elif isinstance(value, list):
        options += [st.just(value[:-1]), st.just(value + value[:1]),
                    st.just([str(x) for x in value]), st.just([[x] for x in value]),
                    st.just(value * 1000)]
        if value:
            options.append(st.just(value[0]))
    elif isinstance(value, str):
        options += [st.just(value.upper()), st.just(value + " "), st.just(" " + value),
                    st.just(1.0), st.just(value * 1000),
                    st.text(NASTY_CHARS, min_size=1, max_size=3).map(lambda s: value + s),
                    st.text(max_size=3).map(lambda s: value + "\u00e9\u202e" + s)]
    elif isinstance(value, dict):
        options += [st.just([value]), st.just(list(value.values())), st.just("table")]
    return st.one_of(options)


def perturbed(value) -> st.SearchStrategy:
    if isinstance(value, int):
        return st.one_of(st.sampled_from([-1, 0, 2, 10, 1000, 10**6]).map(lambda f: value * f),
                         st.sampled_from([-1, 1]).map(lambda d: value + d),
                         st.just(float(value)), st.just(value + 0.5))
    return st.one_of(st.sampled_from(FACTORS).map(lambda f: value * f),
                     st.floats(-10.0, 10.0).map(lambda f: value * f),
                     st.just(-value), st.floats(-1e4, 1e4).map(lambda d: value + d))


@st.composite
def mutated_data(draw, data: dict) -> tuple[dict, list[str], bool]:
    """The document with 0..3 mutations, their description, and whether a number changed."""
    data = copy.deepcopy(data)
    steps: list[str] = []
    numbers_changed = False
    for _ in range(draw(st.integers(0, 3))):
        entries = list(_entries(data))
        kind = draw(st.sampled_from(["drop", "retype", "perturb", "perturb", "extreme",
                                     "extreme", "add", "extend", "repeat"]))
        if kind == "drop" and entries:
            path, _ = draw(st.sampled_from(entries))
            del _parent(data, path)[path[-1]]
            steps.append(f"drop {_label(path)}")
        elif kind == "retype" and entries:
            path, value = draw(st.sampled_from(entries))
            new = copy.deepcopy(draw(retyped(value)))  # constants stay constant
            _parent(data, path)[path[-1]] = new
            steps.append(f"retype {_label(path)} = {new!r}"[:200])
            numbers_changed = True
        elif kind == "perturb":
            numbers = [(p, v) for p, v in entries if _is_number(v)]
            if numbers:
                path, value = draw(st.sampled_from(numbers))
                new = draw(perturbed(value))
                _parent(data, path)[path[-1]] = new
                steps.append(f"perturb {_label(path)}: {value!r} -> {new!r}")
                numbers_changed = True
        elif kind == "extreme":
            numbers = [(p, v) for p, v in entries if _is_number(v)]
            if numbers:
                path, value = draw(st.sampled_from(numbers))
                new = draw(st.sampled_from(EXTREME_INTS if isinstance(value, int)
                                           else EXTREME_FLOATS))
                _parent(data, path)[path[-1]] = new
                steps.append(f"extreme {_label(path)}: {value!r} -> {new!r}")
                numbers_changed = True
        elif kind == "add":
            tables = [()] + [p for p, v in entries if isinstance(v, dict)]
            path = draw(st.sampled_from(tables))
            key = draw(st.one_of(st.sampled_from(KNOWN_KEYS),
                                 st.sampled_from(KNOWN_KEYS).map(lambda k: k + "x"),
                                 st.from_regex(r"[a-z_]{1,12}", fullmatch=True)))
            value = copy.deepcopy(draw(st.one_of(
                st.sampled_from(SPECIAL_VALUES),
                st.sampled_from(["radau", "ipopt", "egm96", "dense"]), st.integers(-3, 12))))
            table = data
            for p in path:
                table = table[p]
            table[key] = value
            steps.append(f"add {_label((*path, key))} = {value!r}")
            numbers_changed = True
        elif kind == "extend":  # a valid table or key the seeds do not use
            path, value = copy.deepcopy(draw(EXTENSIONS))
            table = data
            for p in path[:-1]:
                table = table.setdefault(p, {}) if isinstance(table, dict) else table
            if isinstance(table, dict):
                if path[-1] in ("constraint", "waypoint") and isinstance(table.get(path[-1]),
                                                                         list):
                    table[path[-1]] = [*table[path[-1]], *value]
                else:
                    table[path[-1]] = value
                steps.append(f"extend {_label(path)} = {value!r}")
                numbers_changed = True
        elif kind == "repeat":
            arrays = [(p, v) for p, v in entries if isinstance(v, list) and v]
            if arrays:
                path, value = draw(st.sampled_from(arrays))
                n = draw(st.sampled_from([1, 2, 40]))
                value.extend(copy.deepcopy(value[-1]) for _ in range(n))
                steps.append(f"repeat the last element of {_label(path)} {n} times")
                numbers_changed = True
    return data, steps, numbers_changed


@st.composite
def encoded(draw, text: str) -> tuple[bytes, str | None]:
    """The file's bytes, sometimes with a text-level or encoding mutation."""
    kind = draw(st.sampled_from(["none"] * 10 + [
        "duplicate-line", "truncate", "crlf", "bom", "utf16", "latin1", "nul", "control",
        "byte", "huge"]))
    raw = text.encode("utf-8")
    if kind == "duplicate-line":
        lines = text.split("\n")
        candidates = [i for i, line in enumerate(lines)
                      if "=" in line or (line.startswith("[") and not line.startswith("[["))]
        if not candidates:
            return raw, None
        i = draw(st.sampled_from(candidates))
        if draw(st.booleans()):
            lines.insert(i + 1, lines[i])
        else:
            lines.append(lines[i])
        return "\n".join(lines).encode("utf-8"), f"duplicate line {lines[i]!r}"
    if kind == "truncate":
        n = draw(st.integers(0, max(len(raw) - 1, 0)))
        return raw[:n], f"truncate at byte {n}"
    if kind == "crlf":
        return text.replace("\n", "\r\n").encode("utf-8"), "CRLF line ends"
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw, "UTF-8 BOM"
    if kind == "utf16":
        codec = draw(st.sampled_from(["utf-16", "utf-16-le", "utf-16-be", "utf-32"]))
        return text.encode(codec), f"encoded as {codec}"
    if kind == "latin1":
        if 'description = "' in text:
            text = text.replace('description = "', 'description = "caf\u00e9 \u00fc ', 1)
        else:
            text = "# caf\u00e9\n" + text
        return text.encode("latin-1", errors="replace"), "Latin-1 with non-ASCII"
    if kind == "huge":
        return raw + b"# " + b"x" * 2_000_000 + b"\n", "padded to 2 MB"
    i = draw(st.integers(0, len(raw)))
    if kind == "nul":
        return raw[:i] + b"\x00" + raw[i:], f"NUL byte at {i}"
    if kind == "control":
        ch = draw(st.sampled_from(["\x01", "\x07", "\x08", "\x0b", "\x0c", "\r", "\x1b",
                                   "\x7f", "\x85", "\u2028", "\u202e", "\ufeff"]))
        return raw[:i] + ch.encode("utf-8") + raw[i:], f"raw {ch!r} at byte {i}"
    if kind == "byte" and raw:
        i = min(i, len(raw) - 1)
        b = draw(st.integers(0, 255))
        return raw[:i] + bytes([b]) + raw[i + 1:], f"byte {i} set to {b:#04x}"
    return raw, None


_NOT_NUMBERS = ["0", "-1", "10000000", "999999999999999999999", "1e3", "1.5", "", "abc",
                "0x10", "nan", "--quiet"]


def _bad_interval(v: str) -> bool:
    """Refused fast: not an int for argparse, or outside [1, 10**6] (the size limit)."""
    try:
        return not 1 <= int(v) <= 10**6
    except ValueError:
        return True


ARG_DIMENSIONS = ["intervals", "method", "solver", "json", "plot", "warm", "extra", "problem",
                  "missing-value"]
ORDINARY_JSON = [None, None, "{dir}/out.json", "{dir}/existing.json", "-"]
ORDINARY_PLOT = [None, None, None, "{dir}/out.png", "{dir}/existing.png", "{dir}/out.pdf",
                 "{dir}/out.svg"]


def _outputs(ext: str) -> st.SearchStrategy:
    return st.sampled_from([
        "{problem}", "{dir}/./problem.toml",
        "{dir}/link-to-problem.json", "SAME", "{dir}/afolder", "{dir}/afolder/", "{dir}",
        f"{{dir}}/missing/out{ext}", "{dir}/out.jpg", "{dir}/out.txt", "{dir}/out",
        "{dir}/OUT.PNG", "{dir}/out.pdf", "{dir}/out.svg", "{dir}/out.png.bak",
        "{dir}/out.json", "-", "", "/dev/null", f"{{dir}}/out-\udcff{ext}",
        "{dir}/" + "x" * 300 + ext, "{dir}/existing.json",
    ])


WARM_JUNK = [b"null", b"{", b"[]", b"\xff\xfe{}", b'"a string"', b"{}",
             b'{"t_s": [], "position_m": [], "velocity_m_s": []}']


@st.composite
def warm_starts(draw) -> tuple[str, bytes | None, str]:
    """(--warm-start value, content of {dir}/warm.json, description)."""
    kind = draw(st.sampled_from(["missing", "folder", "problem", "junk", "previous",
                                 "previous-mutated"]))
    if kind == "missing":
        return "{dir}/no-such.json", None, "missing warm start"
    if kind == "folder":
        return "{dir}/afolder", None, "warm start is a folder"
    if kind == "problem":
        return "{problem}", None, "warm start is the problem file"
    if kind == "junk":
        content = draw(st.sampled_from(WARM_JUNK))
        return "{dir}/warm.json", content, f"warm start {content!r}"
    previous = json.loads(previous_result())
    if kind == "previous-mutated":
        key = draw(st.sampled_from(["t_s", "position_m", "velocity_m_s"]))
        how = draw(st.sampled_from(["nan", "1e30", "reverse", "empty", "string", "drop"]))
        if how == "nan":
            previous[key][1] = [NAN] * 3 if key != "t_s" else NAN
        elif how == "1e30":
            previous[key][-1] = [1e30] * 3 if key != "t_s" else 1e30
        elif how == "reverse":
            previous[key].reverse()
        elif how == "empty":
            previous[key] = []
        elif how == "string":
            previous[key] = "x"
        else:
            del previous[key]
        return "{dir}/warm.json", json.dumps(previous).encode(), f"previous result, {key} {how}"
    return "{dir}/warm.json", json.dumps(previous).encode(), "previous result (vbar, N = 100)"


@dataclass(frozen=True)
class Case:
    """One example: the problem file's bytes, the arguments after ``rvd`` (with ``{problem}``
    and ``{dir}`` placeholders), an optional warm-start file, and how it was made."""

    problem: bytes
    argv: tuple[str, ...]
    warm: bytes | None = None
    steps: tuple[str, ...] = ()

    def __repr__(self) -> str:
        text = self.problem.decode("utf-8", errors="backslashreplace")
        if len(text) > 3000:
            text = text[:3000] + f"... ({len(self.problem)} bytes)"
        return (f"Case(steps={list(self.steps)!r},\n  argv={list(self.argv)!r},\n"
                f"  warm={self.warm!r},\n  problem=<<<\n{text}\n>>>)")


@st.composite
def cases(draw) -> Case:
    seed = draw(st.sampled_from([n for n, w in SEEDS.items() for _ in range(w)]))
    data, steps, numbers_changed = draw(mutated_data(SEED_DATA[seed]))
    raw, text_step = draw(encoded(dumps(data)))
    steps = [f"seed {seed}", *steps] + ([text_step] if text_step else [])

    horizon = data.get("horizon")
    intervals = horizon.get("intervals") if isinstance(horizon, dict) else None
    may_omit = (seed == "vbar_approach" and isinstance(intervals, int)
                and not isinstance(intervals, bool) and intervals <= 200)
    substeps = horizon.get("substeps", 1) if isinstance(horizon, dict) else 1
    # at most two argument dimensions get odd values; the others are ordinary, so that
    # about half of the examples get as far as a solve
    bad = draw(st.sets(st.sampled_from(ARG_DIMENSIONS), max_size=2))
    groups: list[list[str]] = []
    mode = draw(st.sampled_from(["small"] * 5 + ["omit"]))
    if "intervals" in bad:
        mode = draw(st.sampled_from(["bad", "twice"]))
    elif mode == "omit" and not may_omit:
        mode = "small"
    if mode == "small":
        groups.append(["--intervals", str(draw(st.integers(2, 12)))])
    elif mode == "bad":
        value = draw(st.one_of(st.sampled_from(_NOT_NUMBERS),
                               st.text(max_size=8).filter(_bad_interval)))
        groups.append(["--intervals", value])
    elif mode == "twice":
        groups.append(["--intervals", str(draw(st.integers(2, 12))), "--intervals",
                       draw(st.sampled_from(["3", "0", "x"]))])
    for option, choices in (("--method", METHODS), ("--solver", SOLVERS)):
        if option[2:] in bad:
            groups.append([option, draw(st.one_of(
                st.text(max_size=12), st.sampled_from([c.upper() for c in choices]),
                st.sampled_from([c + " " for c in choices])))])
        elif draw(st.booleans()):
            groups.append([option, draw(st.sampled_from(choices))])
    paths = {}
    for option, ext, fine in (("--json", ".json", ORDINARY_JSON),
                              ("--plot", ".png", ORDINARY_PLOT)):
        paths[option] = draw(_outputs(ext) if option[2:] in bad else st.sampled_from(fine))
    for option, other in (("--json", "--plot"), ("--plot", "--json")):
        if paths[option] == "SAME":
            paths[option] = paths[other] if paths[other] not in (None, "SAME") else \
                f"{{dir}}/same{'.json' if option == '--json' else '.png'}"
    groups += [[option, path] for option, path in paths.items() if path is not None]
    if "warm" in bad:
        warm_arg, warm, warm_step = draw(warm_starts())
        groups.append(["--warm-start", warm_arg])
        steps.append(warm_step)
    else:
        warm = None
    if draw(st.booleans()):
        groups.append(["--quiet"])
    safe_size = (mode in ("small", "omit") and not numbers_changed
                 and (not isinstance(substeps, int) or substeps <= 20))
    if safe_size and draw(st.integers(0, 4)) == 0:
        groups.append(["--force"])
    if "extra" in bad:
        groups.append(draw(st.sampled_from([["--bogus"], ["extra.toml"], ["-x"], ["--"]])))
    problem = "{problem}"
    if "problem" in bad:
        problem = draw(st.sampled_from(["{dir}/no-such.toml", "{dir}/afolder",
                                        "{dir}/link-to-problem.json", "", "-"]))
    groups = list(draw(st.permutations(groups)))
    at = draw(st.integers(0, len(groups)))
    groups.insert(at, [problem])
    if "missing-value" in bad:  # an option without its value, at the end
        groups.append([draw(st.sampled_from(["--json", "--plot", "--intervals", "--method",
                                             "--warm-start"]))])
    argv = ["solve", *(a for g in groups for a in g)]
    return Case(problem=raw, argv=tuple(argv), warm=warm, steps=tuple(steps))


_PREVIOUS: list[str] = []


def previous_result() -> str:
    """The --json of a solved vbar_approach (N = 100), made once: a warm start to fuzz with."""
    if not _PREVIOUS:
        with tempfile.TemporaryDirectory(prefix="rvd-fuzz-") as d:
            out = Path(d) / "vbar.json"
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                code = main(["solve", str(OCP / "vbar_approach.toml"), "--quiet", "--json",
                             str(out)])
            assert code == 0
            _PREVIOUS.append(out.read_text(encoding="utf-8"))
    return _PREVIOUS[0]


# --------------------------------------------------------------------------------------------
# Running one case and checking it
# --------------------------------------------------------------------------------------------


def _layout(folder: Path, case: Case) -> Path:
    problem = folder / "problem.toml"
    problem.write_bytes(case.problem)
    (folder / "existing.json").write_bytes(SENTINEL)
    (folder / "existing.png").write_bytes(SENTINEL)
    (folder / "afolder").mkdir()
    (folder / "link-to-problem.json").symlink_to(problem)
    if case.warm is not None:
        (folder / "warm.json").write_bytes(case.warm)
    return problem


def _snapshot(folder: Path) -> dict[str, tuple]:
    """Every entry below ``folder``: a symlink's target, a folder, a file's bytes and mode."""
    seen = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, folder)
            if os.path.islink(path):
                seen[rel] = ("link", os.readlink(path))
            elif os.path.isdir(path):
                seen[rel] = ("dir",)
            else:
                with open(path, "rb") as fh:
                    seen[rel] = ("file", fh.read(), os.stat(path).st_mode)
    return seen


def _option_values(argv: list[str]) -> dict[str, str]:
    """The last value argparse takes for --json and --plot."""
    values = {}
    for i, a in enumerate(argv[:-1]):
        if a in ("--json", "--plot"):
            values[a] = argv[i + 1]
    return values


def _save(case: Case) -> None:
    folder = os.environ.get("RVD_FUZZ_SAVE")
    if not folder:
        return
    os.makedirs(folder, exist_ok=True)
    Path(folder, "last.toml").write_bytes(case.problem)
    Path(folder, "last.args").write_text("\n".join(case.argv) + "\n", encoding="utf-8",
                                         errors="surrogateescape")
    if case.warm is not None:
        Path(folder, "last.warm.json").write_bytes(case.warm)


def assert_fail_safe(code, out: str, err: str, after: dict, elapsed: float,
                     report: str) -> None:
    """What every command's run must show, whatever it was asked: exit code in {0, 2, 3}, no
    traceback, a bounded time, no leaked warning, no temporary left behind."""
    assert code in (0, 2, 3), "exit code not in {0, 2, 3}" + report
    assert "Traceback" not in err and "Traceback" not in out, "a traceback" + report
    assert elapsed < BOUND_S, f"took {elapsed:.1f} s (bound {BOUND_S} s)" + report
    leaked = [line for line in (err + out).splitlines()
              if re.search(r"\b[A-Z]\w*Warning: |WARNING\(", line)]
    assert not leaked, f"warnings leaked to the terminal: {leaked[:3]}" + report
    leftovers = [p for p in after if ".rvd-tmp" in p]
    assert not leftovers, f"temporaries left: {leftovers}" + report


def check(case: Case, argv: list[str], folder: Path, code, out: str, err: str,
          before: dict, after: dict, elapsed: float) -> None:
    """The properties every example must have (see the module docstring)."""
    report = (f"\nexit code {code} after {elapsed:.2f} s\nargv: {argv!r}\n"
              f"stderr:\n{err}\nstdout (first 500 chars):\n{out[:500]}\n{case!r}")
    try:
        assert_fail_safe(code, out, err, after, elapsed, report)
        if code != 0:
            assert err.strip(), "a failure without a message" + report
            assert out == "", "a failure printed on stdout" + report
            changed = sorted(set(before) ^ set(after)
                             | {p for p in before if p in after and before[p] != after[p]})
            assert not changed, f"files changed by a failed run: {changed}" + report
        if code == 2:
            lines = err.rstrip("\n").splitlines()
            if lines[0].startswith("usage:"):  # argparse: the usage, then one line (an
                # unrecognized argument is reported by the top-level parser: "rvd: error:")
                assert len(lines) <= 8 and re.match(r"rvd( solve)?: error: ", lines[-1]), \
                    "an argparse error of more than the usage and one line" + report
            else:
                assert len(lines) == 1 and lines[0].startswith("rvd solve: error: "), \
                    "bad input not reported in one line" + report
        if code == 0:
            outputs = _option_values(argv)
            targets = {}
            for option, path in outputs.items():
                if path != "-":
                    targets[os.path.relpath(os.path.realpath(path), folder)] = option
            for rel in set(before) | set(after):
                if rel not in targets:
                    assert before.get(rel) == after.get(rel), \
                        f"{rel} changed, though not an output" + report
            for rel, option in targets.items():
                assert rel in after and after[rel][0] == "file", \
                    f"{option} not written" + report
                data = after[rel][1]
                if option == "--json":
                    assert json.loads(data)["status"] == "optimal", report
                else:
                    magic = {".png": PNG, ".pdf": PDF, ".svg": SVG}[Path(rel).suffix.lower()]
                    assert data.startswith(magic), f"{option}: not {magic!r}" + report
            if outputs.get("--json") == "-":
                try:
                    status = json.loads(out)["status"]
                except ValueError as exc:
                    raise AssertionError(f"--json -: stdout is not the JSON ({exc})"
                                         + report) from None
                assert status == "optimal", report
    except AssertionError:
        _save(case)
        raise


#: what Python shows by default (the interpreter's filters, before pytest changes them)
_DEFAULT_FILTERS = [("default", DeprecationWarning, "__main__"),
                    ("ignore", DeprecationWarning, ""), ("ignore", PendingDeprecationWarning, ""),
                    ("ignore", ImportWarning, ""), ("ignore", ResourceWarning, "")]


def _flush_c_stdio() -> None:
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _fd_capture(fd: int):
    """Everything written to file descriptor ``fd`` (by C code: IPOPT, CasADi) meanwhile."""
    sink = tempfile.TemporaryFile()
    text: list[str] = []
    _flush_c_stdio()
    saved = os.dup(fd)
    os.dup2(sink.fileno(), fd)
    try:
        yield text
    finally:
        _flush_c_stdio()
        os.dup2(saved, fd)
        os.close(saved)
        sink.seek(0)
        text.append(sink.read().decode("utf-8", errors="backslashreplace"))
        sink.close()


def _run_in_process(argv: list[str], state: str) -> tuple[int, str, str]:
    """``rvd ARGV`` through :func:`rvd.cli.main`: its exit code, and what a terminal would
    show on stdout and stderr (Python streams, C-level output, Python warnings as the
    interpreter's default filters show them)."""
    out_buf, err_buf = io.StringIO(), io.StringIO()
    saved = os.environ.get("XDG_STATE_HOME")
    os.environ["XDG_STATE_HOME"] = state
    try:
        with warnings.catch_warnings(record=True) as caught, _fd_capture(1) as c_out, \
                _fd_capture(2) as c_err, contextlib.redirect_stdout(out_buf), \
                contextlib.redirect_stderr(err_buf):
            warnings.resetwarnings()
            for action, category, module in reversed(_DEFAULT_FILTERS):
                warnings.filterwarnings(action, category=category, module=module)
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse's usage errors: how `rvd` exits
                code = 0 if exc.code is None else exc.code
    finally:
        if saved is None:
            del os.environ["XDG_STATE_HOME"]
        else:
            os.environ["XDG_STATE_HOME"] = saved
    shown = "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno, w.line)
                    for w in caught)
    return code, c_out[0] + out_buf.getvalue(), c_err[0] + shown + err_buf.getvalue()


def run_case(case: Case, *, subprocess_run: bool = False, layout=None, save=None,
             checker=None, prefix: str = "rvd-fuzz-") -> int:
    """Run ``rvd`` on one case in a fresh folder, :func:`check` it, return the exit code.
    ``layout``, ``save`` and ``checker`` replace :func:`_layout`, :func:`_save` and
    :func:`check` for another command's cases (tests/test_simulate_fuzz.py)."""
    layout, save, checker = layout or _layout, save or _save, checker or check
    with tempfile.TemporaryDirectory(prefix=prefix) as d:
        folder = Path(d) / "work"
        folder.mkdir()
        problem = layout(folder, case)
        argv = [a.replace("{problem}", str(problem)).replace("{dir}", str(folder))
                for a in case.argv]
        state = str(Path(d) / "state")  # internal-error reports: never in ~/.local/state
        before = _snapshot(folder)
        t0 = time.perf_counter()
        if subprocess_run:
            env = dict(os.environ, XDG_STATE_HOME=state, PYTHONWARNINGS="")
            try:
                proc = subprocess.run([sys.executable, "-m", "rvd", *argv], cwd=folder,
                                      env=env, stdin=subprocess.DEVNULL, capture_output=True,
                                      timeout=SUBPROCESS_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                save(case)
                pytest.fail(f"no exit after {SUBPROCESS_TIMEOUT_S} s (a hang)\nargv: {argv!r}"
                            f"\n{case!r}")
            code = proc.returncode
            out = proc.stdout.decode("utf-8", errors="backslashreplace")
            err = proc.stderr.decode("utf-8", errors="backslashreplace")
        else:
            code, out, err = _run_in_process(argv, state)
        elapsed = time.perf_counter() - t0
        with contextlib.suppress(Exception):  # outside a hypothesis test: no statistics
            event(f"exit {code}")
        checker(case, argv, folder, code, out, err, before, _snapshot(folder), elapsed)
        return code


# --------------------------------------------------------------------------------------------
# The tests
# --------------------------------------------------------------------------------------------

#: ``RVD_FUZZ_EXAMPLES=N``: an exploratory run of N random (not derandomized) examples
EXPLORE = bool(os.environ.get("RVD_FUZZ_EXAMPLES"))
FUZZ = settings(max_examples=int(os.environ.get("RVD_FUZZ_EXAMPLES") or 500), deadline=None,
                derandomize=not EXPLORE, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much],
                print_blob=False)


def test_the_toml_writer_round_trips_every_shipped_problem():
    """The strategies write mutated documents with :func:`dumps`: unmutated, it must give
    back what tomllib read (else the fuzz test would test the writer)."""
    for name, data in SEED_DATA.items():
        assert tomllib.loads(dumps(data)) == data, name
    odd = {"a b": "x\x1b\"\\\n", "t": {"n": [1, 2.5, -0.0, 1e308], "d": {}}, "c": [{"k": 1}],
           "when": datetime.datetime(1979, 5, 27, 7, 32, tzinfo=datetime.UTC)}
    assert tomllib.loads(dumps(odd)) == odd
    assert math.isnan(tomllib.loads(dumps({"x": NAN}))["x"])


@FUZZ
@given(case=cases())
def test_mutated_problems_and_arguments_fail_safely(case):
    run_case(case)


_VBAR_BYTES = (OCP / "vbar_approach.toml").read_bytes()


@settings(FUZZ, max_examples=3)
@example(case=Case(_VBAR_BYTES, ("solve", "{problem}", "--intervals", "6", "--json",
                                 "{dir}/existing.json", "--plot", "{dir}/out.png")))
@example(case=Case(_VBAR_BYTES, ("solve", "{problem}", "--intervals", "6", "--json", "-")))
@given(case=cases())
def test_mutated_cases_as_a_subprocess_end_in_time(case):
    """The same properties through ``python -m rvd`` (a real process: a hang is caught by
    the timeout, and anything printed by C code or at interpreter exit is seen)."""
    if any("\x00" in a for a in case.argv):  # not representable in a process's argv
        case = Case(case.problem, tuple(a.replace("\x00", "?") for a in case.argv),
                    case.warm, case.steps)
    run_case(case, subprocess_run=True)


def _saved_cases() -> list[str]:
    return sorted(p.stem for p in CASES.glob("*.toml"))


def test_there_are_saved_cases():
    assert len(_saved_cases()) >= 5


@pytest.mark.parametrize("name", _saved_cases())
def test_saved_case(name):
    """Every case kept under tests/fuzz_cases/ (found by the fuzz test, or picked by hand)
    has the same properties."""
    lines = (CASES / f"{name}.args").read_text(encoding="utf-8",
                                               errors="surrogateescape").rstrip("\n").split("\n")
    expected = [int(line.split(":", 1)[1]) for line in lines if line.startswith("# exit:")]
    warm = CASES / f"{name}.warm.json"
    case = Case(problem=(CASES / f"{name}.toml").read_bytes(),
                argv=tuple(line for line in lines if not line.startswith("#")),
                warm=warm.read_bytes() if warm.exists() else None, steps=(f"saved {name}",))
    code = run_case(case)
    if expected:  # a hand-picked case may also name its one right exit code
        assert code == expected[0], f"exit {code}, expected {expected[0]}"
