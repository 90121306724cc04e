"""Generated C of rvd's model Functions (``rvd codegen``, :mod:`rvd.codegen.export`) gives the
Python Function's numbers, compiles with the strict flags, uses no heap and documents every
input and output.

The reference is the Python CasADi Function itself, evaluated on random inputs in each
function's physical range: the export claims to *be* that function in C, so any difference
beyond rounding is a bug of the export (a wrong argument order, a dropped output, a float
build that silently reads doubles ...). The numbers go in and come out through the demo
program of each export (``rvd_demo``, ``rvd_demo_f``), so the demo and the convenience entry
point are checked on the way.

Tolerances (relative to the largest magnitude of each output: a component that cancels to
near zero carries the rounding of the large terms it came from):

* double, 1e-12: the C performs CasADi's operations in the same order in IEEE double, with
  the same libm (GCC does not contract to fused multiply-adds under ``-std=c99``), so the
  results differ by a few roundings at most (0 is what is seen); 1e-12 is ~4500 ulps, and a
  wrong operation gives an O(1) error.
* float, 1e-5: every intermediate is stored in single precision (epsilon 6e-8) and an output
  depends on up to a few hundred chained operations: 1e-5 is ~170 ulps. The reference is the
  double Function at the float-rounded inputs, so the rounding of the inputs is not counted.

Compiles are the cost (the EGM96 Px alone is 0.3 MB of C): every export is built once, all
builds run in parallel, at -O1. The sanitizer build (``-fsanitize=address,undefined``) leaves
out the EGM96 Px: UBSan instruments each of its 13 000 operations and the compile takes ~50 s
(the same straight-line pattern ``w[i] = f(w[j])`` is checked on the other six);
``RVD_TEST_SANITIZE_ALL=1`` includes it.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
import zlib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rvd import cli, registry
from rvd.codegen import export
from rvd.gravity import load_field

CC = shutil.which("cc")
MAKE = shutil.which("make")
VALGRIND = shutil.which("valgrind")

DOUBLE_RTOL = 1e-12  # same operations, same order, same libm: a few roundings at most
FLOAT_RTOL = 1e-5  # single-precision intermediates: ~170 ulps over a few hundred operations

FUNCTIONS = ("rvd_cw_xdot", "rvd_gravity_j2_px", "rvd_gravity_egm96_px",
             "rvd_rel_nonlinear_j2_aug_xdot_rkg_step", "rvd_sixdof_j2_rkg_step",
             "rvd_docking_port_acceleration", "rvd_docking_attitude_control")
#: a Function that is not registered, with a sparse output: the export makes it dense
SPARSE = "rvd_test_sparse_output"
SANITIZED = tuple(n for n in FUNCTIONS if n != "rvd_gravity_egm96_px"
                  or os.environ.get("RVD_TEST_SANITIZE_ALL") == "1")
SANITIZE = "-fsanitize=address,undefined"
SAMPLES = 4  # random input sets per Function and build

#: undefined symbols a library may have: C99 <math.h> (and GCC's sincos for a sin/cos pair,
#: libm's too), the libc memory copies a compiler may emit, the stack protector's hook
_MATH = ("acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 "
         "log log10 log1p log2 pow sqrt cbrt hypot fabs fmin fmax fmod floor ceil round trunc "
         "copysign erf erfc tgamma lgamma sincos").split()
ALLOWED_UNDEFINED = frozenset([*_MATH, *(f + "f" for f in _MATH), "memcpy", "memset",
                               "memmove", "__stack_chk_fail"])
HEAP = {"malloc", "calloc", "realloc", "free"}
WRITABLE_DATA_TYPES = set("DdBbCGgSs")  # nm: initialized/uninitialized/common/small data

pytestmark = pytest.mark.skipif(
    CC is None or MAKE is None,
    reason="the C export tests need cc and make (the CI image has both)")


# --------------------------------------------------------------------------------------------
# Random inputs in each Function's physical range
# --------------------------------------------------------------------------------------------


def _orbit(rng):
    """An ECI position and velocity of a near-circular orbit, 300-36 000 km altitude."""
    r = rng.uniform(6.7e6, 4.2e7)
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    t = np.cross(d, rng.standard_normal(3))
    t /= np.linalg.norm(t)
    return r * d, np.sqrt(load_field("j2").mu / r) * t * rng.uniform(0.95, 1.05)


def _quaternion(rng):
    q = Rotation.random(random_state=rng).as_quat()  # scalar last
    return np.array([q[3], q[0], q[1], q[2]])


def _rotation(rng):
    return Rotation.random(random_state=rng).as_matrix()


def _inputs(name, rng):
    """One random input set of Function ``name`` (arrays of its input shapes)."""
    if name == "rvd_cw_xdot":
        return [np.r_[rng.normal(0, 100, 3), rng.normal(0, 0.1, 3)], rng.normal(0, 1e-3, 3),
                np.array([rng.uniform(5e-5, 1.2e-3)])]
    if name in ("rvd_gravity_j2_px", "rvd_gravity_egm96_px"):
        return [_orbit(rng)[0]]
    if name == "rvd_rel_nonlinear_j2_aug_xdot_rkg_step":
        m = registry.model("rel_nonlinear_j2_aug")
        r, v = _orbit(rng)
        x = m.pack("x", {"r_ct_lvlh": rng.normal(0, 100, 3), "v_ct_lvlh": rng.normal(0, 0.1, 3),
                         "r_tgt_eci": r, "v_tgt_eci": v,
                         "greenwich_angle": rng.uniform(0, 2 * np.pi)})
        return [x, rng.normal(0, 1e-3, 3), np.zeros(0), np.array([rng.uniform(0.1, 10.0)])]
    if name == "rvd_sixdof_j2_rkg_step":
        m = registry.model("sixdof_j2")
        r, v = _orbit(rng)
        x = m.pack("x", {
            "r_o1_lvlh": rng.normal(0, 10, 3), "v_o1_lvlh": rng.normal(0, 0.1, 3),
            "q_eci_from_body1": _quaternion(rng), "omega_body1": rng.normal(0, 0.01, 3),
            "r_o2_lvlh": rng.normal(0, 10, 3), "v_o2_lvlh": rng.normal(0, 0.1, 3),
            "q_eci_from_body2": _quaternion(rng), "omega_body2": rng.normal(0, 0.01, 3),
            "r_o_eci": r, "v_o_eci": v, "greenwich_angle": rng.uniform(0, 2 * np.pi)})
        u = m.pack("u", {"f_body1": rng.normal(0, 10, 3), "n_body1": rng.normal(0, 1, 3),
                         "f_body2": rng.normal(0, 10, 3), "n_body2": rng.normal(0, 1, 3)})

        def inertia():
            c = _rotation(rng)
            return c @ np.diag(rng.uniform(2e3, 2e4, 3)) @ c.T

        p = m.pack("p", {"mass_1": rng.uniform(1e3, 2e4), "inertia_1": inertia(),
                         "cd_area_1": rng.uniform(0, 20), "r_cp_1": rng.normal(0, 1, 3),
                         "mass_2": rng.uniform(1e3, 2e4), "inertia_2": inertia(),
                         "cd_area_2": rng.uniform(0, 20), "r_cp_2": rng.normal(0, 1, 3)})
        return [x, u, p, np.array([rng.uniform(0.02, 1.0)])]
    if name == SPARSE:
        return [rng.standard_normal(3)]
    # the docking-port Functions: by the unit of each input
    f = registry.function(name)
    scale = {"m": 10.0, "m/s": 0.1, "m/s^2": 1e-3, "rad/s": 1e-2, "rad/s^2": 1e-3}
    values = []
    for io_name, shape, unit in registry.function_info(name).inputs:
        if shape == (3, 3):
            values.append(_rotation(rng))
        elif io_name == "eps":
            values.append(np.array([1e-9]))
        else:
            values.append(rng.normal(0, scale[unit], shape))
    assert len(values) == f.n_in()
    return values


def _sparse_function() -> ca.Function:
    x = ca.SX.sym("r_in", 3)
    return ca.Function(SPARSE, [x], [ca.diag(x * x), ca.sin(x)], ["r_in"],
                       ["diag_out", "sin_out"])


def _function(name):
    return _sparse_function() if name == SPARSE else registry.function(name)


def _reference(f, inputs):
    out = f.call([ca.DM(np.asarray(x, float).reshape(f.size_in(i), order="F"))
                  for i, x in enumerate(inputs)])
    return [np.asarray(ca.densify(o)).ravel(order="F") for o in out]


# --------------------------------------------------------------------------------------------
# Building every export once (module fixture), in parallel
# --------------------------------------------------------------------------------------------


def _run_parallel(jobs, logs: Path, parallel=None):
    """Run ``[(label, argv, cwd, env)]`` with at most ``parallel`` at a time, output into
    files in ``logs``; return ``{label: (returncode, log text)}``."""
    parallel = parallel or max(2, os.cpu_count() or 2)
    logs.mkdir(exist_ok=True)
    pending, running, done = list(jobs), [], {}
    while pending or running:
        while pending and len(running) < parallel:
            label, argv, cwd, env = pending.pop(0)
            log = open(logs / f"{label.replace('/', '_')}.log", "w+")  # noqa: SIM115
            proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=log,
                                    stderr=subprocess.STDOUT)
            running.append((label, proc, log))
        for item in list(running):
            label, proc, log = item
            if proc.poll() is not None:
                log.seek(0)
                done[label] = (proc.returncode, log.read())
                log.close()
                running.remove(item)
        time.sleep(0.02)
    return done


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``{name: (export folder, sanitized copy or None)}``, every one built."""
    root = tmp_path_factory.mktemp("codegen")
    folders = {}
    for name in (*FUNCTIONS, SPARSE):
        f = _sparse_function() if name == SPARSE else name
        folders[name] = export.export_function(f, root / name).out_dir
    jobs = []
    env = dict(os.environ)
    sanitized = {}
    for name, folder in folders.items():
        if name in SANITIZED:
            copy = root / "sanitized" / name
            shutil.copytree(folder, copy)
            sanitized[name] = copy
            goals = ["rvd_demo"] if name == "rvd_sixdof_j2_rkg_step" else ["rvd_demo",
                                                                           "rvd_demo_f"]
            # -O0: the sanitizers' compile time grows steeply with optimisation
            jobs.append((f"{name}/sanitized", [MAKE, f"CFLAGS=-O0 -g {SANITIZE} "
                         "-fno-sanitize-recover=all -fno-omit-frame-pointer",
                         f"LDFLAGS={SANITIZE}", *goals], copy, env))
        jobs.append((name, [MAKE, "CFLAGS=-O1", "all"], folder, env))
    # the big compiles first, so that the small ones fill the gaps
    jobs.sort(key=lambda j: -(Path(j[2]) / f"{Path(j[2]).name}.c").stat().st_size)
    results = _run_parallel(jobs, root / "logs")
    failed = {label: log[-2000:] for label, (code, log) in results.items() if code != 0}
    assert not failed, f"make failed: {failed}"
    return {name: (folder, sanitized.get(name)) for name, folder in folders.items()}


def _demo(folder: Path, program: str, inputs, env=None, wrapper=()):
    numbers = [f"{v:.17g}" for x in inputs for v in np.asarray(x, float).ravel(order="F")]
    proc = subprocess.run([*wrapper, str(folder / program), *numbers], capture_output=True,
                          text=True, env=env, timeout=120)
    return proc


def _parse(stdout: str):
    """``[(name, unit, numbers)]`` of the demo's lines ``NAME [UNIT] = numbers``."""
    out = []
    for line in stdout.splitlines():
        m = re.fullmatch(r"(\w+) \[(.*)\] =((?: \S+)*)", line)
        assert m, f"not a demo output line: {line!r}"
        out.append((m.group(1), m.group(2), np.array(m.group(3).split(), float)))
    return out


def _relative_errors(lines, refs):
    errs = []
    for (_, _, c), r in zip(lines, refs, strict=True):
        assert c.shape == r.shape
        assert np.all(np.isfinite(r)), "a reference input outside the Function's domain"
        errs.append(float(np.max(np.abs(c - r), initial=0.0)
                          / max(np.max(np.abs(r), initial=0.0), 1e-300)))
    return errs


def _float_rounded(inputs):
    return [np.asarray(x, float).astype(np.float32).astype(float) for x in inputs]


# --------------------------------------------------------------------------------------------
# Numbers
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", (*FUNCTIONS, SPARSE))
def test_generated_c_gives_the_python_functions_numbers_in_double_and_float(built, name):
    folder, _ = built[name]
    f = _function(name)
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    worst = {"double": 0.0, "float": 0.0}
    for _ in range(SAMPLES):
        inputs = _inputs(name, rng)
        for precision, program, rtol in (("double", "rvd_demo", DOUBLE_RTOL),
                                         ("float", "rvd_demo_f", FLOAT_RTOL)):
            proc = _demo(folder, program, inputs)
            assert proc.returncode == 0, proc.stderr
            lines = _parse(proc.stdout)
            assert [n for n, _, _ in lines] == f.name_out()
            used = inputs if precision == "double" else _float_rounded(inputs)
            errs = _relative_errors(lines, _reference(f, used))
            worst[precision] = max(worst[precision], *errs)
            assert max(errs) <= rtol, (precision, dict(zip(f.name_out(), errs, strict=True)))
    # discriminate: the float build is really single precision (else it would match double)
    assert worst["float"] > 1e-12, worst


def test_the_comparison_catches_a_wrong_output(built):
    """The check above fails on a deliberately wrong variant: the CW output of another n."""
    folder, _ = built["rvd_cw_xdot"]
    f = registry.function("rvd_cw_xdot")
    inputs = _inputs("rvd_cw_xdot", np.random.default_rng(5))
    lines = _parse(_demo(folder, "rvd_demo", inputs).stdout)
    wrong = [inputs[0], inputs[1], inputs[2] * (1 + 1e-9)]
    assert max(_relative_errors(lines, _reference(f, inputs))) <= DOUBLE_RTOL
    assert max(_relative_errors(lines, _reference(f, wrong))) > DOUBLE_RTOL


def test_demo_prints_every_output_with_its_name_and_unit_and_zeros_without_numbers(built):
    folder, _ = built["rvd_cw_xdot"]
    info = registry.function_info("rvd_cw_xdot")
    proc = subprocess.run([str(folder / "rvd_demo")], capture_output=True, text=True)
    assert proc.returncode == 0
    lines = _parse(proc.stdout)
    assert [(n, u) for n, u, _ in lines] == [(n, u) for n, _, u in info.outputs]
    assert np.array_equal(lines[0][2], np.zeros(6))  # CW at the zero state and no thrust
    usage = subprocess.run([str(folder / "rvd_demo"), "--help"], capture_output=True,
                           text=True)
    assert usage.returncode == 0 and "with no numbers every input is zero" in usage.stdout
    for n, shape, unit in info.inputs:
        assert re.search(rf"^  {n} +{shape[0]} x {shape[1]}  \[{re.escape(unit)}\]$",
                         usage.stdout, re.MULTILINE)
    bad = subprocess.run([str(folder / "rvd_demo"), "1", "2"], capture_output=True, text=True)
    assert bad.returncode == 2 and "expected 10 numbers or none, got 2" in bad.stderr
    nan = subprocess.run([str(folder / "rvd_demo"), *["1"] * 9, "one"], capture_output=True,
                         text=True)
    assert nan.returncode == 2 and "argument 10 (one) is not a number" in nan.stderr


@pytest.mark.parametrize("name", SANITIZED)
def test_sanitized_build_runs_clean_and_gives_the_same_numbers(built, name):
    _, copy = built[name]
    f = _function(name)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:detect_stack_use_after_return=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    rng = np.random.default_rng(7)
    programs = [("rvd_demo", DOUBLE_RTOL, False)]
    if (copy / "rvd_demo_f").exists():
        programs.append(("rvd_demo_f", FLOAT_RTOL, True))
    for _ in range(2):
        inputs = _inputs(name, rng)
        for program, rtol, rounded in programs:
            proc = _demo(copy, program, inputs, env=env)
            assert proc.returncode == 0 and "runtime error" not in proc.stderr, proc.stderr
            refs = _reference(f, _float_rounded(inputs) if rounded else inputs)
            assert max(_relative_errors(_parse(proc.stdout), refs)) <= rtol


@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
def test_one_export_under_valgrind_memcheck_has_zero_errors(built):
    folder, _ = built["rvd_sixdof_j2_rkg_step"]
    inputs = _inputs("rvd_sixdof_j2_rkg_step", np.random.default_rng(3))
    proc = _demo(folder, "rvd_demo", inputs,
                 wrapper=(VALGRIND, "--tool=memcheck", "--error-exitcode=99",
                          "--leak-check=full", "--errors-for-leak-kinds=all",
                          "--track-origins=yes"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr


# --------------------------------------------------------------------------------------------
# Compile hygiene
# --------------------------------------------------------------------------------------------


def _nm(library: Path):
    """``(defined, undefined, writable)`` symbol names of a static library."""
    text = subprocess.run(["nm", str(library)], capture_output=True, text=True,
                          check=True).stdout
    defined, undefined, writable = set(), set(), set()
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == "U":
            undefined.add(parts[1])
        elif len(parts) == 3:
            defined.add(parts[2])
            if parts[1] in WRITABLE_DATA_TYPES:
                writable.add(parts[2])
    return defined, undefined, writable


@pytest.mark.parametrize("name", FUNCTIONS)
def test_libraries_use_no_heap_no_writable_data_and_only_libm(built, name):
    folder, _ = built[name]
    for lib, own, other in ((f"lib{name}.a", name, f"{name}_f"),
                            (f"lib{name}_f.a", f"{name}_f", name)):
        defined, undefined, writable = _nm(folder / lib)
        external = undefined - defined
        assert not external & HEAP, external & HEAP
        assert external <= ALLOWED_UNDEFINED, external - ALLOWED_UNDEFINED
        assert not writable, writable  # no static mutable state: reentrant
        assert own in defined and other not in defined  # the float build's names end in _f
        assert export._api(name) + ("_f" if lib.endswith("_f.a") else "") in defined
    source = (folder / f"{name}.c").read_text()
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", source)


def test_casadis_own_text_needs_the_one_change_to_pass_the_strict_flags(tmp_path):
    """Discriminate: CasADi's code fails -Wextra -Werror (unused parameters); after
    silence_unused_parameters it compiles, in double and in float."""
    f = registry.function("rvd_cw_xdot")
    cg = ca.CodeGenerator("rvd_cw_xdot.c", export.CODEGEN_OPTIONS)
    cg.add(f)
    cg.generate(str(tmp_path) + os.sep)
    raw = tmp_path / "rvd_cw_xdot.c"
    strict = [CC, *export.STRICT_FLAGS, "-fsyntax-only"]
    proc = subprocess.run([*strict, str(raw)], capture_output=True, text=True)
    assert proc.returncode != 0 and "unused parameter" in proc.stderr
    fixed, count = export.silence_unused_parameters(raw.read_text())
    assert count == 3  # iw and mem of the function, mem of _release
    raw.write_text(fixed)
    for extra in ([], ["-Dcasadi_real=float"]):
        proc = subprocess.run([*strict, *extra, str(raw)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr


def test_a_header_and_library_of_different_precision_do_not_link(built, tmp_path):
    folder, _ = built["rvd_cw_xdot"]
    main = tmp_path / "main.c"
    main.write_text('#include "rvd_cw_xdot_eval.h"\n'
                    "int main(void) {\n"
                    "  casadi_real x[6] = {0}, a[3] = {0}, n[1] = {0}, xdot[6];\n"
                    "  return rvd_cw_xdot_eval(x, a, n, xdot);\n}\n")

    def build(*flags, lib):
        return subprocess.run([CC, *export.STRICT_FLAGS, *flags, f"-I{folder}", str(main),
                               str(folder / lib), "-lm", "-o", str(tmp_path / "main")],
                              capture_output=True, text=True)

    assert build(lib="librvd_cw_xdot.a").returncode == 0
    assert build("-DRVD_FLOAT", lib="librvd_cw_xdot_f.a").returncode == 0
    wrong = build(lib="librvd_cw_xdot_f.a")
    assert wrong.returncode != 0 and "rvd_cw_xdot_eval" in wrong.stderr
    wrong = build("-DRVD_FLOAT", lib="librvd_cw_xdot.a")
    assert wrong.returncode != 0 and "rvd_cw_xdot_eval_f" in wrong.stderr
    mixed = build("-Dcasadi_real=float", lib="librvd_cw_xdot.a")  # float without RVD_FLOAT
    assert mixed.returncode != 0 and "real_is_double" in mixed.stderr


# --------------------------------------------------------------------------------------------
# Documentation
# --------------------------------------------------------------------------------------------

_IO_LINE = re.compile(r"^ \*   (in|out) +(\d+)  (\w+) +(\d+) x (\d+)  unit: (.*)$", re.MULTILINE)
_BLOCK_LINE = re.compile(r"^ \*          \[(\d+)(?::(\d+))?\] +(.+?)  \((.*?)\)  ", re.MULTILINE)


@pytest.mark.parametrize("name", FUNCTIONS)
def test_the_header_documents_every_input_and_output_with_name_size_and_unit(built, name):
    folder, _ = built[name]
    info = registry.function_info(name)
    header = (folder / f"{export._api(name)}.h").read_text()
    documented = [(k, int(i), n, (int(r), int(c)), u) for k, i, n, r, c, u
                  in _IO_LINE.findall(header)]
    expected = [("in", i, n, s, u) for i, (n, s, u) in enumerate(info.inputs)]
    expected += [("out", i, n, s, u) for i, (n, s, u) in enumerate(info.outputs)]
    assert documented == expected
    comment = header.split("*/")[0]
    assert f"Source: {export._ascii(info.source)}" in " ".join(
        line.removeprefix(" * ") for line in comment.splitlines())
    sizes = dict(re.findall(rf"#define {name}_SZ_(\w+) (\d+)",
                            (folder / f"{name}.h").read_text()))
    assert (f"arg[{sizes['ARG']}] (const casadi_real *), res[{sizes['RES']}] (casadi_real *), "
            f"iw[{sizes['IW']}] (casadi_int), w[{sizes['W']}] (casadi_real)") in header
    # the prototype: inputs (const) then outputs, named after them
    proto = re.search(rf"int {export._api(name)}\(([^)]*)\);", header).group(1)
    params = [p.strip() for p in proto.split(",")]
    assert params == ([f"const casadi_real *{n}" for n, _, _ in info.inputs]
                      + [f"casadi_real *{n}" for n, _, _ in info.outputs])
    readme = (folder / "README.md").read_text()
    for n, s, u in (*info.inputs, *info.outputs):
        assert f"| `{n}` | {s[0]} x {s[1]} | {u} |" in readme


@pytest.mark.parametrize("name, model_name", [
    ("rvd_rel_nonlinear_j2_aug_xdot_rkg_step", "rel_nonlinear_j2_aug"),
    ("rvd_sixdof_j2_rkg_step", "sixdof_j2")])
def test_model_vectors_are_documented_block_by_block(built, name, model_name):
    folder, _ = built[name]
    model = registry.model(model_name)
    header = (folder / f"{export._api(name)}.h").read_text()
    blocks = [(int(a), int(b) if b else int(a) + 1, n, u)
              for a, b, n, u in _BLOCK_LINE.findall(header)]
    expected = []
    f = registry.function(name)
    for io_name in (*f.name_in(), *f.name_out()):
        kind = {"x0": "x", "xf": "x", "u": "u", "p": "p"}.get(io_name)
        if kind is None:
            continue
        start = 0
        for b in model.blocks(kind):
            expected.append((start, start + b.size, b.name, b.unit))
            start += b.size
    assert blocks == expected


def test_the_work_sizes_are_casadis_and_the_sizes_are_reported(built):
    folder, _ = built["rvd_sixdof_j2_rkg_step"]
    f = registry.function("rvd_sixdof_j2_rkg_step")
    header = (folder / "rvd_sixdof_j2_rkg_step.h").read_text()
    sizes = dict(re.findall(r"#define rvd_sixdof_j2_rkg_step_SZ_(\w+) (\d+)", header))
    assert int(sizes["ARG"]) == f.sz_arg() and int(sizes["RES"]) == f.sz_res()
    assert int(sizes["IW"]) == f.sz_iw()
    marker = json.loads((folder / export.MARKER).read_text())
    assert marker["function"] == "rvd_sixdof_j2_rkg_step"
    assert set(marker["files"]) == {p.name for p in folder.iterdir()} - set(
        marker["build_products"])


def test_precision_chooses_the_default_builds_and_is_checked(tmp_path):
    result = export.export_function("rvd_cw_xdot", tmp_path / "d", precision=("double",))
    makefile = (result.out_dir / "Makefile").read_text()
    assert "all: librvd_cw_xdot.a rvd_demo\n" in makefile
    assert "\nlibrvd_cw_xdot_f.a:" not in makefile and "\nrvd_demo_f:" not in makefile
    assert not (result.out_dir / "rvd_cw_xdot_f.c").exists()
    with pytest.raises(export.InputError, match="precision"):
        export.export_function("rvd_cw_xdot", tmp_path / "q", precision=("quad",))
    assert not (tmp_path / "q").exists()


# --------------------------------------------------------------------------------------------
# The command: bad input, atomic output
# --------------------------------------------------------------------------------------------


def _listing(folder: Path):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_cli_writes_an_export_and_replaces_an_earlier_one_with_its_build_products(
        tmp_path, capsys):
    out = tmp_path / "cw"
    assert cli.main(["codegen", "--function", "rvd_cw_xdot", "--out", str(out)]) == 0
    assert "rvd_cw_xdot: wrote" in capsys.readouterr().out
    for product in json.loads((out / export.MARKER).read_text())["build_products"]:
        (out / product).write_text("built")
    assert cli.main(["codegen", "--function", "rvd_gravity_j2_px", "--out", str(out)]) == 0
    assert (out / "rvd_gravity_j2_px.c").exists() and not (out / "rvd_cw_xdot.c").exists()
    assert not (out / "rvd_demo").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cw"]  # no temporaries left


def test_cli_unknown_function_is_exit_2_with_the_closest_names(tmp_path, capsys):
    out = tmp_path / "x"
    assert cli.main(["codegen", "--function", "rvd_gravty_j2_px", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "unknown Function 'rvd_gravty_j2_px'; did you mean 'rvd_gravity_j2_px'" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_cli_out_that_is_a_file_or_a_foreign_folder_is_exit_2_and_untouched(tmp_path, capsys):
    file = tmp_path / "out.txt"
    file.write_text("keep me")
    stamp = file.stat().st_mtime_ns
    assert cli.main(["codegen", "--function", "rvd_cw_xdot", "--out", str(file)]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert file.read_text() == "keep me" and file.stat().st_mtime_ns == stamp
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    assert cli.main(["codegen", "--function", "rvd_cw_xdot", "--out", str(foreign)]) == 2
    assert "not written by rvd codegen" in capsys.readouterr().err
    assert _listing(foreign) == {Path("notes.txt"): b"mine"}
    earlier = tmp_path / "earlier"
    export.export_function("rvd_cw_xdot", earlier)
    (earlier / "notes.txt").write_text("added later")
    before = _listing(earlier)
    assert cli.main(["codegen", "--function", "rvd_cw_xdot", "--out", str(earlier)]) == 2
    assert "holds other files too ('notes.txt')" in capsys.readouterr().err
    assert _listing(earlier) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["earlier", "mine", "out.txt"]


@pytest.mark.parametrize("failure, code", [(RuntimeError("disk on fire"), 4),
                                           (KeyboardInterrupt(), 130)])
def test_a_failure_in_the_middle_leaves_nothing_half_written(tmp_path, monkeypatch, capsys,
                                                             failure, code):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))  # the crash report
    earlier = tmp_path / "earlier"
    export.export_function("rvd_cw_xdot", earlier)
    before = _listing(earlier)
    written = []
    real_write = Path.write_text

    def failing_write(self, text, *args, **kwargs):
        written.append(self.name)
        if self.name == "Makefile":  # after the C, the headers and the demo are in place
            raise failure
        return real_write(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", failing_write)
    for out in (tmp_path / "new", earlier):
        assert cli.main(["codegen", "--function", "rvd_gravity_j2_px", "--out", str(out)]) == code
    monkeypatch.undo()
    assert "rvd_demo.c" in written  # the failure came after files were written
    assert not (tmp_path / "new").exists()
    assert _listing(earlier) == before  # the earlier export is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["earlier"] + (
        ["state"] if code == 4 else [])


def test_a_failed_rename_puts_the_earlier_export_back(tmp_path, monkeypatch):
    earlier = tmp_path / "earlier"
    export.export_function("rvd_cw_xdot", earlier)
    before = _listing(earlier)
    real_rename = os.rename
    calls = []

    def rename(src, dst):
        calls.append((Path(src).name, Path(dst).name))
        if Path(dst).name == "earlier" and len(calls) == 2:  # the new folder into place
            raise OSError(28, "No space left on device")
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", rename)
    with pytest.raises(export.InputError, match="No space left on device"):
        export.export_function("rvd_gravity_j2_px", earlier)
    monkeypatch.undo()
    assert len(calls) == 3  # aside, (failed) into place, back
    assert _listing(earlier) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["earlier"]
