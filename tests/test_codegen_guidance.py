"""The onboard guidance solver as flight C (``rvd codegen FILE.toml``,
:func:`rvd.codegen.export.export_guidance`): its demo prints what ``rvd guidance`` prints,
its library flies the approach in a closed loop on the exact nonlinear relative motion, and
it compiles strictly, with the sanitizers, without heap and within 256 KiB of static memory.

The reference for the numbers is the Python (CasADi) version of the same solver, through
``rvd guidance FILE.toml --state ...`` run in-process: the export claims to *be* that
solver in C. Tolerance, 1e-9 relative (to the largest component of u0): the C performs
CasADi's operations in the same order in IEEE double with the same libm (GCC does not
contract to fused multiply-adds under ``-std=c99``), so the two differ by a few roundings at
most, and the demo's ``%.12e`` rounds to 13 significant digits (5e-13); the solver's fixed
Newton iterations can amplify a rounding by the conditioning of its 6 x 6 systems, which
1e-9 leaves room for, while a wrong operation, argument order or constant gives an O(1)
difference (shown below on a state changed by 1e-6 relative). The status is an integer
decision: identical.

One export, built once (module fixture) and in parallel: the export itself compiles the
package with the strict flags at -O2 (to measure it: a warning fails it); the tests build the
double and float libraries and demos with ``make`` (the strict flags, at -O0 for compile
time; -fPIC for the double build, so that the ctypes library links from the same objects)
and the sanitizer build (``-fsanitize=address,undefined``, -O0: its compile time grows steeply with
optimisation). No timed assertions (benchmarks/ measures speed); the closed loop prints the
time per call it saw (``pytest -s``).
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import statistics
import subprocess
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rvd import cli
from rvd.approach import onboard
from rvd.codegen import export
from rvd.config import load_problem

ROOT = Path(__file__).resolve().parent.parent
VBAR = ROOT / "ocp" / "vbar_approach.toml"
CONE = ROOT / "ocp" / "rbar_cone_approach.toml"  # an approach cone: not representable onboard
NAME = "rvd_guidance_vbar_approach"
API = "rvd_guidance_vbar_approach_eval"

CC = shutil.which("cc")
MAKE = shutil.which("make")
SIZE = shutil.which("size")
NM = shutil.which("nm")
SANITIZE = "-fsanitize=address,undefined"
RTOL = 1e-9  # same operations, same order, same libm; %.12e printing (see the module text)
HEAP = {"malloc", "calloc", "realloc", "free"}

pytestmark = pytest.mark.skipif(
    None in (CC, MAKE, SIZE, NM),
    reason="the C export tests need cc, make, size and nm (the CI image has them)")

PROBLEM = load_problem(VBAR)
SPEC = onboard.onboard_spec(PROBLEM)

#: (state, time to go or None for the default): the problem's start, states along and off
#: the approach, the last seconds (t_go below the sample period), a state x_f cannot be
#: reached from in time (the thrust bound active), a time to go the solver refuses
STATES = [
    ((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), None),
    ((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), 1350.0),
    ((-640.5, 12.25, -33.0, 0.21, -0.004, 0.05), 1800.0),
    ((-120.0, -3.5, 8.25, 0.12, 0.01, -0.02), 400.0),
    ((-10.4, 0.2, -0.3, 0.004, -0.001, 0.002), 20.0),
    ((-5000.0, 200.0, 1500.0, 2.0, 0.1, -1.0), 300.0),
    ((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0),
    ((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), -5.0),
]


# --------------------------------------------------------------------------------------------
# The export, built once
# --------------------------------------------------------------------------------------------


def _run_parallel(jobs, logs: Path):
    """Run ``{label: (argv, cwd, env)}`` side by side; ``{label: (returncode, log)}``."""
    logs.mkdir(exist_ok=True)
    running = {}
    for label, (argv, cwd, env) in jobs.items():
        log = open(logs / f"{label}.log", "w+")  # noqa: SIM115
        running[label] = (subprocess.Popen(argv, cwd=cwd, env=env, stdout=log,
                                           stderr=subprocess.STDOUT), log)
    done = {}
    for label, (proc, log) in running.items():
        proc.wait(timeout=600)
        log.seek(0)
        done[label] = (proc.returncode, log.read())
        log.close()
    return done


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``(folder, sanitized copy, cli stdout)``: ``rvd codegen ocp/vbar_approach.toml``, made
    with the strict flags (double and float) and with the sanitizers, plus a shared library
    of the same objects for ctypes."""
    root = tmp_path_factory.mktemp("guidance")
    folder = root / "out"
    with pytest.MonkeyPatch.context() as mp:
        captured = []
        mp.setattr("builtins.print", lambda *a, **k: captured.append(" ".join(map(str, a))))
        code = cli.main(["codegen", str(VBAR), "--out", str(folder)])
    assert code == 0, captured
    sanitized = root / "sanitized"
    shutil.copytree(folder, sanitized)
    env = dict(os.environ)
    results = _run_parallel({
        # the export compiled the package with the strict flags at -O2 already (its
        # measurement, which fails on a warning); these builds are for running, at -O0
        # (compile time: 3 s, -O2 takes 13 s), -fPIC for the double build: the ctypes
        # library below links from these very objects
        "double": ([MAKE, "CFLAGS=-O0 -fPIC", f"lib{NAME}.a", "rvd_demo"], folder, env),
        "float": ([MAKE, "CFLAGS=-O0", f"lib{NAME}_f.a", "rvd_demo_f"], folder, env),
        "sanitized": ([MAKE, f"CFLAGS=-O0 -g {SANITIZE} -fno-sanitize-recover=all "
                       "-fno-omit-frame-pointer", f"LDFLAGS={SANITIZE}", "rvd_demo"],
                      sanitized, env),
    }, root / "logs")
    failed = {label: log[-3000:] for label, (rc, log) in results.items() if rc != 0}
    assert not failed, f"make failed: {failed}"
    subprocess.run([CC, "-shared", "-o", str(folder / "libguidance.so"), "-Wl,--whole-archive",
                    str(folder / f"lib{NAME}.a"), "-Wl,--no-whole-archive", "-lm"],
                   check=True, capture_output=True)
    return folder, sanitized, "\n".join(captured)


def _numbers(state, t_go):
    return [f"{v:.17g}" for v in state] + ([] if t_go is None else [f"{t_go:.17g}"])


def _demo(folder: Path, program: str, state, t_go, env=None):
    return subprocess.run([str(folder / program), *_numbers(state, t_go)],
                          capture_output=True, text=True, env=env, timeout=60)


_LINE1 = re.compile(r"(-?\d\.\d{12}e[+-]\d\d) (-?\d\.\d{12}e[+-]\d\d) (-?\d\.\d{12}e[+-]\d\d)")
_LINE2 = re.compile(r"status: (\d) (converged|max_iter|bad_time)")


def _parse(stdout: str):
    """``(u0 (3,), status code, status word)`` of the two pinned lines."""
    lines = stdout.split("\n")
    assert len(lines) == 3 and lines[2] == "", f"not two lines: {stdout!r}"
    m1, m2 = _LINE1.fullmatch(lines[0]), _LINE2.fullmatch(lines[1])
    assert m1 and m2, f"not the pinned format: {stdout!r}"
    code, word = int(m2.group(1)), m2.group(2)
    assert onboard.STATUS_WORDS[code] == word
    return np.array([float(g) for g in m1.groups()]), code, word


def _python(state, t_go, capsys):
    """What the Python version prints: ``rvd guidance FILE.toml --state ...`` in-process."""
    argv = ["guidance", str(VBAR), "--state", *_numbers(state, None)]
    if t_go is not None:
        argv += ["--time-to-go", f"{t_go:.17g}"]
    capsys.readouterr()
    code = cli.main(argv)
    out = capsys.readouterr()
    assert code == 0 and out.err == "", out.err
    return out.out


def _relative(c, py):
    scale = max(np.max(np.abs(py)), np.max(np.abs(c)))
    return 0.0 if scale == 0 else float(np.max(np.abs(c - py)) / scale)


# --------------------------------------------------------------------------------------------
# The demo against rvd guidance
# --------------------------------------------------------------------------------------------


def test_cli_reports_the_export_and_the_marker_names_the_problem(built):
    folder, _, stdout = built
    assert stdout.startswith(f"{NAME}: wrote {folder}")
    assert "static memory" in stdout and "closed loop here (double): median" in stdout
    marker = json.loads((folder / export.MARKER).read_text())
    assert marker["function"] == NAME and marker["kind"] == "guidance"
    assert marker["problem"] == "vbar_approach"


@pytest.mark.parametrize("state, t_go", STATES)
def test_demo_prints_what_rvd_guidance_prints(built, capsys, state, t_go):
    folder, _, _ = built
    proc = _demo(folder, "rvd_demo", state, t_go)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    u_c, code_c, _ = _parse(proc.stdout)
    u_py, code_py, _ = _parse(_python(state, t_go, capsys))
    assert code_c == code_py
    assert _relative(u_c, u_py) <= RTOL, (u_c, u_py)
    if t_go is not None and t_go <= 0:
        assert code_c == 2 and np.all(u_c == 0)  # bad_time: no plan, no control
    else:
        assert code_c in (0, 1) and np.max(np.abs(u_c)) <= SPEC.a_max * (1 + 1e-12)


def test_the_comparison_catches_a_slightly_different_state(built, capsys):
    """Discriminate: the Python lines of the state changed by 1e-6 relative differ from the
    C lines of the state by more than the tolerance."""
    folder, _, _ = built
    state, t_go = STATES[2]
    u_c, _, _ = _parse(_demo(folder, "rvd_demo", state, t_go).stdout)
    moved = tuple(v * (1 + 1e-6) for v in state)
    u_py, _, _ = _parse(_python(moved, t_go, capsys))
    assert _relative(u_c, u_py) > RTOL


def test_float_demo_prints_the_pinned_lines_close_to_double(built):
    """The float build: the same two lines; u0 within 1e-5 of the thrust bound of the double
    build's (single-precision intermediates, epsilon 6e-8, through the fixed Newton
    iterations), the same status (its tolerance is set for single precision,
    OnboardSpec.float_kkt_rel), at every state of STATES, the cold start from (-640.5, 0, ...)
    that once gave a non-finite miss (a normal matrix formed in float) among them."""
    folder, _, _ = built
    for state, t_go in [((-640.5, 0, 0, 0, 0, 0), 1800.0), *STATES]:
        u_d, code_d, _ = _parse(_demo(folder, "rvd_demo", state, t_go).stdout)
        proc = _demo(folder, "rvd_demo_f", state, t_go)
        assert proc.returncode == 0, proc.stderr
        u_f, code_f, _ = _parse(proc.stdout)
        assert code_f == code_d, (state, t_go, code_f, code_d)
        assert np.max(np.abs(u_f - u_d)) <= 1e-5 * SPEC.a_max, (state, u_f, u_d)


def test_sanitized_demo_runs_clean_and_prints_the_same(built):
    folder, sanitized, _ = built
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:detect_stack_use_after_return=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    for state, t_go in (STATES[0], STATES[4], STATES[5], STATES[6]):
        proc = _demo(sanitized, "rvd_demo", state, t_go, env=env)
        assert proc.returncode == 0 and "runtime error" not in proc.stderr, proc.stderr
        assert proc.stdout == _demo(folder, "rvd_demo", state, t_go).stdout


def test_demo_refuses_a_bad_command_line_with_usage_and_exit_2(built):
    folder, _, _ = built
    demo = str(folder / "rvd_demo")
    help_ = subprocess.run([demo, "--help"], capture_output=True, text=True)
    assert help_.returncode == 0 and help_.stdout.startswith(f"usage: {demo} X Y Z VX VY VZ "
                                                             "[T_GO]")
    for argv, message in ((["1", "2", "3"], "expected 6 numbers (the state) or 7 (and the "
                                            "time to go), got 3"),
                          ([], "got 0"),
                          (["0"] * 8, "got 8"),
                          (["0", "0", "zero", "0", "0", "0"], "argument 3 (zero) is not a "
                                                              "finite number"),
                          (["0"] * 5 + ["1e3x"], "argument 6 (1e3x) is not a finite number"),
                          (["0"] * 6 + ["inf"], "argument 7 (inf) is not a finite number"),
                          (["nan"] + ["0"] * 5, "argument 1 (nan) is not a finite number")):
        proc = subprocess.run([demo, *argv], capture_output=True, text=True)
        assert proc.returncode == 2, (argv, proc)
        assert proc.stdout == "" and message in proc.stderr and "usage:" in proc.stderr


# --------------------------------------------------------------------------------------------
# The library: closed loop, heap, memory
# --------------------------------------------------------------------------------------------


def _c_step(folder: Path, times: list[int]):
    """The C solver as ``step_function(x0, t_go, x_f, lam_ws) -> (u0, U, lam, status,
    miss)`` (what :func:`rvd.approach.onboard.closed_loop` calls), through ctypes; appends
    the time of each call [ns] to ``times``."""
    lib = ctypes.CDLL(str(folder / "libguidance.so"))
    fn = getattr(lib, API)
    dbl = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dbl] * 9
    fn.restype = ctypes.c_int
    n = SPEC.intervals

    def ptr(a):
        return a.ctypes.data_as(dbl)

    def step(x0, t_go, x_f, lam_ws):
        ins = [np.ascontiguousarray(x0, float).reshape(6), np.array([float(t_go)]),
               np.ascontiguousarray(x_f, float).reshape(6),
               np.ascontiguousarray(lam_ws, float).reshape(6)]
        outs = [np.zeros(3), np.zeros(3 * n), np.zeros(6), np.zeros(1), np.zeros(6)]
        start = time.perf_counter_ns()
        rc = fn(*(ptr(a) for a in (*ins, *outs)))
        times.append(time.perf_counter_ns() - start)
        assert rc == 0
        u0, U, lam, status, miss = outs
        return u0, U.reshape(3, n, order="F"), lam, status, miss

    return step


def test_c_library_in_a_closed_loop_on_the_nonlinear_model_reaches_the_final_state(built):
    """The acceptance run: the generated solver, called through ctypes once per sample
    period, warm-started, flies ocp/vbar_approach.toml on the exact nonlinear relative motion
    (Henderson (2.9) about the problem's target orbit, CVODES) and arrives within the
    problem's verification tolerance ([verification]: 2 m, 2 mm/s)."""
    folder, _, _ = built
    times: list[int] = []
    result = onboard.closed_loop(SPEC, _c_step(folder, times), truth="nonlinear")
    assert (SPEC.position_tolerance_m, SPEC.velocity_tolerance_m_s) == (
        PROBLEM.position_tolerance_m, PROBLEM.velocity_tolerance_m_s) == (2.0, 2e-3)
    assert result.truth.startswith("nonlinear")
    assert len(times) == SPEC.steps and result.t[-1] == pytest.approx(SPEC.duration)
    assert result.miss_position_m <= PROBLEM.position_tolerance_m, result.miss
    assert result.miss_velocity_m_s <= PROBLEM.velocity_tolerance_m_s, result.miss
    assert result.within_tolerance
    assert np.all(np.abs(result.u) <= SPEC.a_max * (1 + 1e-12))
    # discriminate: the chaser did travel (990 m along V-bar), the loop did not start there
    assert np.linalg.norm(result.x[0, :3] - np.array(SPEC.x_f[:3])) > 900
    print(f"\n{API} (-O0 test build) through ctypes, closed loop of {len(times)} calls: median "
          f"{statistics.median(times) / 1e3:.1f} us, worst {max(times) / 1e3:.1f} us; miss "
          f"{result.miss_position_m:.3g} m, {result.miss_velocity_m_s:.3g} m/s; delta-v "
          f"{result.delta_v_m_s:.4g} m/s")


def _nm(path: Path):
    """``(defined, undefined)`` symbol names of an object, library or shared object."""
    text = subprocess.run([NM, *(["-D"] if path.suffix == ".so" else []), str(path)],
                          capture_output=True, text=True, check=True).stdout
    defined, undefined = set(), set()
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] in "Uw":
            undefined.add(parts[1].split("@")[0])
        elif len(parts) == 3:
            defined.add(parts[2])
    return defined, undefined


def test_libraries_call_no_heap_function(built):
    folder, _, _ = built
    for lib, own in ((f"lib{NAME}.a", API), (f"lib{NAME}_f.a", f"{API}_f"),
                     ("libguidance.so", API)):
        defined, undefined = _nm(folder / lib)
        assert own in defined
        assert not (undefined - defined) & HEAP, (lib, (undefined - defined) & HEAP)

def test_nm_does_report_a_heap_call(tmp_path):
    """Discriminate: the check above sees a heap call when there is one."""
    src = tmp_path / "heap.c"
    src.write_text("#include <stdlib.h>\nvoid *grab(void) { return malloc(8); }\n")
    subprocess.run([CC, "-c", str(src), "-o", str(tmp_path / "heap.o")], check=True)
    assert "malloc" in _nm(tmp_path / "heap.o")[1]


def _sections(obj: Path) -> dict[str, int]:
    text = subprocess.run([SIZE, "-A", str(obj)], capture_output=True, text=True,
                          check=True).stdout
    out = dict.fromkeys(("text", "rodata", "data", "bss"), 0)
    for line in text.splitlines():
        parts = line.split()
        for kind in out:
            if len(parts) >= 2 and parts[1].isdigit() and (
                    parts[0] == f".{kind}" or parts[0].startswith(f".{kind}.")):
                out[kind] += int(parts[1])
    return out


def test_static_memory_is_under_256_kib_and_the_readme_reports_it(built):
    """Static memory: the work arrays (the generated work sizes, as a flight program would
    make them static) plus the object's read-only and writable data (``size -A``)."""
    folder, _, _ = built
    sizes = {k: int(v) for k, v in re.findall(rf"#define {NAME}_SZ_(\w+) (\d+)",
                                              (folder / f"{NAME}.h").read_text())}
    readme = (folder / "README.md").read_text()
    for precision, obj, real in (("double", f"{NAME}.o", 8), ("float", f"{NAME}_f.o", 4)):
        s = _sections(folder / obj)
        work = 8 * (sizes["ARG"] + sizes["RES"] + sizes["IW"]) + real * sizes["W"]
        total = work + s["rodata"] + s["data"] + s["bss"]
        assert s["data"] + s["bss"] == 0, s  # no writable static data: reentrant
        assert total < export.STATIC_MEMORY_BUDGET, (precision, work, s)
    assert f"sz_w = {sizes['W']} (elements)" in " ".join(readme.split())
    m = re.search(r"at most (\d+) B = [\d.]+ KiB \(within the 256\.0 KiB budget\)",
                  " ".join(readme.split()))
    assert m and int(m.group(1)) < export.STATIC_MEMORY_BUDGET
    assert re.search(r"measured code size \(`\.text` of the object\) \| \d+ B \| \d+ B \|",
                     readme)


# --------------------------------------------------------------------------------------------
# Documentation
# --------------------------------------------------------------------------------------------

_IO_LINE = re.compile(r"^ \*   (in|out) +(\d+)  (\w+) +(\d+) x (\d+)  unit: (.*)$", re.MULTILINE)


def test_header_documents_every_input_and_output_with_size_and_unit(built):
    folder, _, _ = built
    info = onboard.guidance_info(SPEC)
    header = (folder / f"{API}.h").read_text()
    documented = [(k, n, (int(r), int(c)), u) for k, _, n, r, c, u in _IO_LINE.findall(header)]
    assert documented == ([("in", n, s, u) for n, s, u in info.inputs]
                          + [("out", n, s, u) for n, s, u in info.outputs])
    assert [n for _, n, _, _ in documented] == ["x0", "t_go", "x_f", "lam_ws", "u0", "U",
                                                 "lam", "status", "miss"]
    assert dict((n, s) for _, n, s, _ in documented)["U"] == (3, 20)  # N = 20 intervals
    comment = " ".join(header.split("*/")[0].split())
    for _, _, _, what in (*onboard.GUIDANCE_INPUTS, *onboard.GUIDANCE_OUTPUTS):
        assert " ".join(export._ascii(what).split()) in comment.replace(" * ", " ")
    proto = re.search(rf"int {API}\(([^)]*)\);", header).group(1)
    assert [p.strip() for p in proto.split(",")] == [
        "const casadi_real *x0", "const casadi_real *t_go", "const casadi_real *x_f",
        "const casadi_real *lam_ws", "casadi_real *u0", "casadi_real *U", "casadi_real *lam",
        "casadi_real *status", "casadi_real *miss"]


def test_readme_documents_the_solver_its_call_sequence_timing_and_memory(built):
    folder, _, _ = built
    readme = (folder / "README.md").read_text()
    flat = " ".join(readme.split())
    for title in ("The guidance solver", "Inputs", "Outputs", "Call sequence", "Memory",
                  "Timing and a closed loop at export", "Demo", "How the numbers were verified"):
        assert f"\n## {title}\n" in readme, title
    assert "20 control intervals" in flat and f"T_s = {SPEC.sample_period:g} s" in flat
    assert "Shrinking horizon" in flat
    assert "memcpy(lam_ws, lam, sizeof lam);" in readme  # the warm start lam -> lam_ws
    assert f"{SPEC.steps} calls for the whole approach" in flat
    for n, (r, c), u, _ in (*onboard.GUIDANCE_INPUTS, *onboard.GUIDANCE_OUTPUTS):
        assert f"| `{n}` | {r} x {c or SPEC.intervals} | {u} |" in readme, n
    assert "status: CODE WORD" in readme and "`%.12e`" in readme
    assert all(len(line) <= 100 for line in readme.splitlines()
               if not line.startswith(("|", "make ", "  if (")))


def test_readme_verdicts_match_the_builds(built, capsys):
    """The README's closed loop at export: a verdict per build that follows from its own
    figures; the double build passes (as the nonlinear closed loop above confirms); and
    where this test sees the float build give a wrong u0, the README says FAILED and warns
    not to fly it (it never says "passed" against the evidence)."""
    folder, _, _ = built
    readme = (folder / "README.md").read_text()
    rows = {m[0]: m[1:] for m in re.findall(
        r"^\| (double|float) \| [\d.]+ us \| [\d.]+ us \| ([\d.e+-]+) m, ([\d.e+-]+) m/s \| "
        r"\d+ of \d+ \| (\d+) of \d+, (\d+) of \d+ \| (passed|\*\*FAILED\*\*) \|$",
        readme, re.MULTILINE)}
    assert set(rows) == {"double", "float"}
    for miss_r, miss_v, loop_bad, grid_bad, verdict in rows.values():
        ok = (float(miss_r) <= SPEC.position_tolerance_m
              and float(miss_v) <= SPEC.velocity_tolerance_m_s
              and int(loop_bad) == int(grid_bad) == 0)
        assert verdict == ("passed" if ok else "**FAILED**")
    assert rows["double"][-1] == "passed"
    state, t_go = (-640.5, 0.0, 0.0, 0.0, 0.0, 0.0), 1800.0
    u_f, _, _ = _parse(_demo(folder, "rvd_demo_f", state, t_go).stdout)
    u_d, _, _ = _parse(_python(state, t_go, capsys))
    if np.max(np.abs(u_f - u_d)) > 1e-4 * SPEC.a_max:
        assert rows["float"][-1] == "**FAILED**"
        assert "Do not fly the float build" in readme
    assert ("Do not fly the float build" in readme) == (rows["float"][-1] == "**FAILED**")


def test_export_function_documents_the_units_description_and_source_it_is_given(tmp_path):
    """export_function's documentation arguments (what export_guidance passes for a Function
    the registry does not know): every unit in the header and the README, the description
    and the source in both."""
    r = ca.SX.sym("r_ct_lvlh", 3)
    h = ca.SX.sym("h")
    f = ca.Function("rvd_test_scaled", [r, h], [r * h], ["r_ct_lvlh", "h"], ["r_h"])
    result = export.export_function(f, tmp_path / "e", units={"r_ct_lvlh": "m", "h": "s",
                                                                "r_h": "m s"},
                                    description="a position times a time",
                                    source="test_codegen_guidance")
    header = (result.out_dir / "rvd_test_scaled_eval.h").read_text()
    assert [(n, u) for _, _, n, _, _, u in _IO_LINE.findall(header)] == [
        ("r_ct_lvlh", "m"), ("h", "s"), ("r_h", "m s")]
    readme = (result.out_dir / "README.md").read_text()
    for text in ("a position times a time", "Source: test_codegen_guidance",
                 "| `h` | 1 x 1 | s |", "| `r_h` | 3 x 1 | m s |"):
        assert text in header or text in readme, text
    assert "a position times a time" in header and "test_codegen_guidance" in header
    with pytest.raises(export.InputError, match="units must map"):
        export.export_function(f, tmp_path / "bad", units={"h": 1.0})
    assert not (tmp_path / "bad").exists()


# --------------------------------------------------------------------------------------------
# The command: bad input
# --------------------------------------------------------------------------------------------


def test_cli_refuses_a_problem_the_solver_cannot_represent_and_writes_nothing(tmp_path,
                                                                            capsys):
    out = tmp_path / "cone"
    assert cli.main(["codegen", str(CONE), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "approach-cone" in err and "onboard" in err
    assert list(tmp_path.iterdir()) == []


def test_cli_takes_exactly_one_of_a_problem_file_and_a_function(tmp_path, capsys):
    out = tmp_path / "x"
    for argv, message in (
            ([str(VBAR), "--function", "rvd_cw_xdot"], "not allowed with argument"),
            ([], "one of the arguments FILE.toml --function is required")):
        with pytest.raises(SystemExit) as exc:
            cli.main(["codegen", *argv, "--out", str(out)])
        assert exc.value.code == 2
        assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_cli_missing_problem_file_is_exit_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "x"
    assert cli.main(["codegen", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "missing.toml" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
