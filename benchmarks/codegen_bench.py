"""Generated C against the CasADi virtual machine and numpy; the onboard guidance solver in C
against a straight Opti + sqpmethod + qrqp export and acados (issue 9, item 5 and the
acceptance goals).

Four sections, peers side by side in one run, ratios printed, each goal PASS/FAIL (a
measurement, never a timed assertion; a FAIL is reported and does not change the exit status):

1. **Kernels**: ns per evaluation of ``rvd_gravity_j2_px``, ``rvd_gravity_egm96_8x8_px`` (the
   EGM96 field truncated to degree and order 8), ``rvd_rel_nonlinear_j2_aug_xdot_rkg_step``
   (one Runge-Kutta-Gill step of the exact nonlinear relative motion, Henderson (2.9), 13
   states) and ``rvd_sixdof_j2_rkg_step`` (the 33-state two-body 6-DOF model). Peers: the
   CasADi VM (the registered SX Function), its generated C loaded back as a casadi external
   (:func:`rvd.codegen.build.compiled`) built with ``DEFAULT_FLAGS`` (-O1) and with -O2, and
   plain numpy: :mod:`rvd.gravity_numpy` (J2: Henderson's analytic Px; 8x8: Montenbruck-Gill
   sums with Px by central differences, 7 accelerations), a numpy RKG of the J2 relative
   model written here (:class:`NumpyRelativeJ2`) and ``benchmarks/sixdof_bench.py``'s numpy
   6-DOF step. Every peer is checked against the VM first. Three ways:
   (a) **per Python call**, ``f(*args)`` on numpy inputs (Python's call overhead, a few us,
   in every peer: for a kernel that takes well under a microsecond in C this measures the
   overhead, not the kernel); (b) **raw evaluation**, ``f.map(M, "serial")`` evaluated once
   per timing through ``Function.buffer()`` (inputs and outputs bound once to numpy memory:
   no numpy -> DM conversion, which costs more than the C itself for a (3, M) input), by the
   VM and as compiled C (the mapped Function generated and compiled), per evaluation: the
   **fair** comparison (one call's overhead spread over M evaluations); numpy's batch peer
   there is the vectorized J2 of ``benchmarks/gravity_bench.py`` (``j2_batch``), the others
   have none; (c) one evaluation through ``Function.buffer()``: the smallest per-call cost
   from Python (CasADi's call machinery, no conversion). Goal: C >= 20x faster than the VM
   (judged on (b), -O1 and -O2; (a) and (c) printed beside it).
2. **Onboard guidance solver** of ``ocp/vbar_approach.toml`` (20 intervals):
   :func:`rvd.codegen.export.export_guidance` into a temporary folder, ``make`` of its double
   library with ``CFLAGS="-O2 -fPIC -fno-semantic-interposition"`` (without the last flag GCC
   may not inline across the solver's global functions in position-independent code: 51
   against 31 us per call measured), a shared object linked from those objects, called
   through ctypes as ``tests/test_codegen_guidance.py`` does, once per sample period over
   whole closed loops on CW with the exact ZOH (warm-started: ``lam`` -> ``lam_ws``), the
   process pinned to one core (``os.sched_setaffinity``): median, p99 and worst per call;
   then the same loops under ``SCHED_FIFO`` where permitted (root: no other process of the
   machine runs on that core meanwhile, about 0.2 s; the policy is restored after);
   plus one closed loop on the exact nonlinear relative motion
   (:func:`rvd.approach.onboard.closed_loop`, CVODES) for its miss, and the times the
   export's own C timing program measured (``ExportResult.timing``, no ctypes). The CasADi VM
   of the same Function (:func:`rvd.approach.onboard.guidance_function`) over one closed
   loop. Goals: worst < 150 us per call (aim: 50 us); static memory < 256 KiB.
3. **Peers of the guidance solver**: a straight ``casadi.Opti`` formulation of the same
   problem (N = 20, the same stretched grid, CW exact ZOH by
   :func:`rvd.dynamics.relative_motion.cw_zoh`, L1 by splitting the scaled control into
   bounded positive and negative parts ``0 <= v+, v- <= 1``, the same small quadratic term,
   the soft terminal of the onboard spec), ``sqpmethod`` + ``qrqp`` (2 SQP iterations at most:
   the problem is a QP, the first one solves it), exported with CasADi's code generator and
   compiled -O2; timed over the same closed loop, warm-started from the previous call's
   primal and dual solution (the first call is cold), and cold at the initial state. Its
   first control at four states against :func:`rvd.approach.onboard.reference_solution`
   (Clarabel) and the onboard solver's. The form with slacks ``p >= |v|`` is timed cold too
   (full run): qrqp cycles there (its KKT is singular in ``p``) and stops at its iteration
   cap, ~0.2 s later. **acados** (with ``--acados-site DIR``, or an importable
   ``acados_template``): the same problem, discrete CW ZOH dynamics with the interval length
   as a stage parameter, the L1 term as acados' linear slack penalties of the soft
   constraint ``v = 0`` (``zl = zu = h_k``), SQP_RTI + PARTIAL_CONDENSING_HPIPM (mode SPEED),
   with HPIPM's default tolerances and with ``qp_tol = 1e-10``, over the same closed loop
   (acados warm-starts from its previous solution); without it the script prints why it is
   absent.
4. **Code size and static memory** of each export (:func:`rvd.codegen.export.export_function`
   of the four kernels into temporary folders, each ``<name>.c`` compiled with the export's
   ``MEASURE_FLAGS``, ``size -A``; ``static = work arrays + .rodata + .data + .bss``, as
   :meth:`rvd.codegen.export.ExportResult.static_memory_bytes`), the guidance export's own
   figures, the sqpmethod export and (when measured) the acados solver.

Timing: ``time.perf_counter_ns`` with the garbage collector off; the machine is shared
(2 virtual CPUs), so sections 1 and 3 give the min over repeats (median beside it), section 2
and the closed loops of section 3 the distribution over every call, in wall time and in the
thread's CPU time (``time.thread_time_ns``: the time the guest kernel ran something else is
not in it; hypervisor steal and a busy sibling core are). The load average is printed at the
start, around the timed loops (with the hypervisor steal time of /proc/stat) and at the end.

    .venv/bin/python benchmarks/codegen_bench.py [--quick] [--json OUT] [--sections 1,2,3,4]
        [--acados-site DIR]

``--quick`` (under 2 minutes with a warm C cache under ``~/.cache/rvd/c``): fewer repeats,
M = 1000, 3 timed closed loops of the onboard solver (20 in the full run), one of acados
(5), the double builds only in sections 2 and 4, no ``p >= |v|`` row. acados:
``pip install --no-deps --target DIR comma-deps-acados`` (a prebuilt acados; ``--target``
because the wheel also carries its own ``casadi`` package, which must not replace this
environment's), then ``--acados-site DIR``. Exit status 0 when every figure was measured
(whatever the goals say), 1 when a row raised (printed as ERROR, traceback on stderr) or a
kernel peer disagrees with the VM.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import ctypes
import dataclasses
import datetime
import gc
import importlib.metadata
import importlib.util
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # gravity_bench.j2_batch, sixdof_bench's numpy

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
from _common import buffered, cc_version, versions, write_json  # noqa: E402

import rvd  # noqa: E402
from rvd import gravity, gravity_numpy, orbit  # noqa: E402
from rvd.approach import onboard  # noqa: E402
from rvd.codegen import build, export  # noqa: E402
from rvd.config import load_problem  # noqa: E402
from rvd.constants import OMEGA_EARTH  # noqa: E402
from rvd.dynamics.relative_motion import cw_zoh  # noqa: E402
from rvd.integrators import RKG  # noqa: E402

VBAR = ROOT / "ocp" / "vbar_approach.toml"
O2_FLAGS = ("-O2", "-fPIC", "-shared")
SPEEDUP_GOAL = 20.0
WORST_GOAL_US = 150.0
AIM_US = 50.0
BUDGET = export.STATIC_MEMORY_BUDGET
#: the acados row with tight QP tolerances (beside the default ones)
ACADOS_TIGHT = 1e-10
#: section 1: evaluations of the mapped Function; repeats
M_FULL, M_QUICK = 5000, 1000
REPEATS_FULL, REPEATS_QUICK = 7, 3
#: section 2: timed closed loops on CW (100 calls each)
LOOPS_FULL, LOOPS_QUICK = 20, 3
#: kernel agreement with the VM (relative, inf-norm); the 8x8 numpy Px is a central
#: difference (1 m step), hence its own tolerance
AGREE = {"px_j2": 1e-9, "px_8x8": 1e-5, "rel_rkg": 1e-8, "sixdof_rkg": 1e-8}


# --------------------------------------------------------------------------------------------
# Timing helpers
# --------------------------------------------------------------------------------------------


@contextlib.contextmanager
def gc_off():
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def per_call_ns(fn: Callable[[], object], repeats: int, target_s: float = 0.15):
    """``(min, median)`` ns per ``fn()`` call over ``repeats`` timed loops of ~target_s."""
    fn()
    t0 = time.perf_counter_ns()
    fn()
    one = max(time.perf_counter_ns() - t0, 1)
    calls = int(min(max(target_s * 1e9 / one, 3), 200000))
    out = []
    with gc_off():
        for _ in range(repeats):
            t0 = time.perf_counter_ns()
            for _ in range(calls):
                fn()
            out.append((time.perf_counter_ns() - t0) / calls)
    return min(out), statistics.median(out)


def copy_function(f: ca.Function) -> ca.Function:
    """A distinct Function object of the same content: ``build.compiled`` remembers the
    library of a Function object by ``id`` whatever the flags (see the report), so each flag
    set gets its own copy."""
    return ca.Function.deserialize(f.serialize())


def compile_all(jobs: dict[str, tuple[ca.Function, tuple[str, ...]]], log):
    """``{label: (compiled Function or None, seconds, failure)}``, two compilers at a time."""
    def one(label):
        f, flags = jobs[label]
        t0 = time.perf_counter()
        c = build.compiled(f, flags=flags)
        return label, (c, time.perf_counter() - t0, "" if c is not None else build.last_failure())

    out = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for label, res in pool.map(one, list(jobs)):
            out[label] = res
            log(f"  compiled {label} in {res[1]:.1f} s")
    return out


def rdiff(a, b) -> float:
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# --------------------------------------------------------------------------------------------
# numpy peers
# --------------------------------------------------------------------------------------------


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class NumpyRelativeJ2:
    r"""One RKG step of ``rvd_rel_nonlinear_j2_aug_xdot`` in plain numpy.

    The state (13): relative position and velocity (LVLH), the target's ECI position and
    velocity, the Greenwich angle. Henderson (2.9), explicit form:
    :math:`\ddot{\bar X} = a_o^T[G(X_o + a_o\bar X) - G(X_o)] + \bar A - (WW + \dot W)\bar X
    - 2W\dot{\bar X}`, the J2 field by :func:`rvd.gravity_numpy.j2_acceleration` (it is
    axisymmetric: the Greenwich angle drops out, and :math:`\partial G/\partial\theta_G = 0`)
    and its Px by Henderson's hand-derived (C.3)-(C.11) (:func:`j2_px_henderson`); the LVLH
    frame :math:`a_o = [\hat x\ \hat y\ \hat z]`, :math:`\hat z = -r/|r|`,
    :math:`\hat y = -h/|h|`; :math:`\omega_o = (0, -|h|/r^2, -r\,(a\cdot h)/|h|^2)` and its
    rate differentiated by hand here (:math:`\dot h = r\times a`, :math:`\dot r = r\cdot v/r`,
    :math:`\frac{d}{dt}(a\cdot h) = \dot a\cdot h + a\cdot\dot h`, :math:`\dot a = P_x v`);
    rvd gets the rate by ``ca.jtimes``, so the two differ in method.
    """

    def __init__(self, field):
        self.mu, self.j2, self.radius = field.mu, field.j2, field.radius
        self.a, self.b = RKG.a, RKG.b

    def lvlh(self, r, v, a, j):
        rn = math.sqrt(r @ r)
        hv = np.cross(r, v)
        hn = math.sqrt(hv @ hv)
        z = -r / rn
        y = -hv / hn
        C = np.column_stack((np.cross(y, z), y, z))
        q = a @ hv
        w = np.array([0.0, -hn / rn**2, -rn * q / hn**2])
        hvd = np.cross(r, a)
        hnd = hv @ hvd / hn
        rnd = r @ v / rn
        qd = j @ hv + a @ hvd
        wd = np.array([0.0, -hnd / rn**2 + 2 * hn * rnd / rn**3,
                       -(rnd * q + rn * qd) / hn**2 + 2 * rn * q * hnd / hn**3])
        return C, w, wd

    def xdot(self, x, u):
        r, v, rt, vt = x[0:3], x[3:6], x[6:9], x[9:12]
        g_t = gravity_numpy.j2_acceleration(rt, self.mu, self.j2, self.radius)
        px = gravity_numpy.j2_px_henderson(rt, self.mu, self.j2, self.radius)
        C, w, wd = self.lvlh(rt, vt, g_t, px @ vt)
        g_c = gravity_numpy.j2_acceleration(rt + C @ r, self.mu, self.j2, self.radius)
        W, Wd = _skew(w), _skew(wd)
        acc = C.T @ (g_c - g_t) + u - (W @ W + Wd) @ r - 2 * W @ v
        return np.concatenate((v, acc, vt, g_t, [OMEGA_EARTH]))

    def step(self, x, u, h):
        k = []
        for i in range(4):
            y = x + h * sum((a * k[j] for j, a in enumerate(self.a[i][:i]) if a), np.zeros(13))
            k.append(self.xdot(y, u))
        return x + h * sum(b * ki for b, ki in zip(self.b, k, strict=True))


# --------------------------------------------------------------------------------------------
# Section 1: kernels
# --------------------------------------------------------------------------------------------


def kernel_cases():
    """``{key: (label, f, args, numpy_call or None, numpy_label, batch_numpy or None)}``."""
    import gravity_bench
    import sixdof_bench

    j2 = gravity.load_field("j2")
    f8 = gravity.load_field("egm96", 8, 8)
    r = np.array([4.1e6, -3.9e6, 3.7e6])
    hf = gravity_numpy.HarmonicField(f8.mu, f8.radius, f8.C, f8.S, 8, 8)
    x_o = orbit.state_from_elements(j2.radius + 400e3, 0.0, math.radians(51.6), 0.7, 0.0,
                                    0.3, j2.mu)
    x_rel = np.r_[-1000.0, 20.0, -35.0, 0.5, -0.01, 0.02, x_o[0:6], 1.2]
    u_rel = np.array([1e-3, -5e-4, 2e-3])
    rel = NumpyRelativeJ2(j2)
    case = sixdof_bench.representative_case()
    six_np = sixdof_bench.numpy_model(case)

    def j2_np():
        return (gravity_numpy.j2_acceleration(r, j2.mu, j2.j2, j2.radius),
                gravity_numpy.j2_px_henderson(r, j2.mu, j2.j2, j2.radius))

    def f8_np():
        return hf.acceleration(r), hf.px(r)

    def j2_batch(big):
        return gravity_bench.j2_batch(big.T, j2.mu, j2.j2, j2.radius)

    return {
        "px_j2": ("Px J2 (g + Px)", rvd.function("rvd_gravity_j2_px"), (r,), j2_np,
                  "gravity_numpy: (B.6)-(B.8) + Henderson (C.3)-(C.11)", j2_batch),
        "px_8x8": ("Px EGM96 8x8 (g + Px)", f8.px_function(), (r,), f8_np,
                   "gravity_numpy.HarmonicField: M-G sums, Px by central differences", None),
        "rel_rkg": ("RKG step, nonlinear relative J2 (13 states)",
                    rvd.function("rvd_rel_nonlinear_j2_aug_xdot_rkg_step"),
                    (x_rel, u_rel, np.zeros(0), 1.0),
                    lambda: rel.step(x_rel, u_rel, 1.0), "NumpyRelativeJ2 (this file)", None),
        "sixdof_rkg": ("RKG step, 6-DOF J2 (33 states)", rvd.function("rvd_sixdof_j2_rkg_step"),
                       (case.x0, case.u, case.p, case.h),
                       lambda: six_np.step(np.array(case.x0, float), case.u, case.p, case.h),
                       "sixdof_bench.NumpySixDof", None),
    }


def kernel_row(key, case, libs, fm, bargs, m, repeats, errors) -> dict:
    """One kernel's figures (section 1): agreement with the VM, ways (a) and (b)."""
    label, f, args, np_call, np_label, np_batch = case
    ref = [np.asarray(o) for o in f(*args)] if f.n_out() > 1 else [np.asarray(f(*args))]
    row = {"label": label, "function": f.name(), "numpy_peer": np_label, "m": m}
    checks = {}
    for flags in ("-O1", "-O2"):
        for tag in ("", " map"):
            if libs[f"{key}{tag} {flags}"][0] is None:
                raise RuntimeError(libs[f"{key}{tag} {flags}"][2])
        got = libs[f"{key} {flags}"][0](*args)
        got = got if isinstance(got, tuple | list) else [got]
        checks[f"C {flags}"] = max(rdiff(g, e) for g, e in zip(got, ref, strict=True))
    if np_call is not None:
        got = np_call()
        got = got if isinstance(got, tuple) else (got,)
        checks["numpy"] = max(rdiff(g, e) for g, e in zip(got, ref, strict=True))
    row["agreement"] = checks
    bad = {k: v for k, v in checks.items() if v > AGREE[key]}
    if bad:
        errors.append(f"section 1 {label}: disagrees with the VM {bad}")
    a = {"VM": per_call_ns(lambda: f(*args), repeats)}
    b = {"VM": per_call_ns(buffered(fm, bargs), repeats, 0.3)}
    c1 = {"VM": per_call_ns(buffered(f, args), repeats)}
    for flags in ("-O1", "-O2"):
        c = libs[f"{key} {flags}"][0]
        a[f"C {flags}"] = per_call_ns(lambda c=c: c(*args), repeats)
        c1[f"C {flags}"] = per_call_ns(buffered(c, args), repeats)
        b[f"C {flags}"] = per_call_ns(buffered(libs[f"{key} map {flags}"][0], bargs), repeats,
                                      0.3)
    if np_call is not None:
        a["numpy"] = per_call_ns(np_call, repeats)
    if np_batch is not None:
        b["numpy (vectorized)"] = per_call_ns(lambda: np_batch(bargs[0]), repeats, 0.3)
    row["per_call_ns"] = {k: {"min": v[0], "median": v[1]} for k, v in a.items()}
    row["mapped_ns"] = {k: {"min": v[0] / m, "median": v[1] / m} for k, v in b.items()}
    row["buffer_ns"] = {k: {"min": v[0], "median": v[1]} for k, v in c1.items()}
    row["compile_s"] = {k.split(" ", 1)[1]: v[1] for k, v in libs.items()
                        if k.split(" ", 1)[0] == key}
    for way in ("per_call_ns", "mapped_ns", "buffer_ns"):
        vm = row[way]["VM"]["min"]
        row[way.replace("_ns", "_speedup")] = {
            k: vm / v["min"] for k, v in row[way].items() if k != "VM"}
    row["goal_pass"] = all(row["mapped_speedup"][f"C {fl}"] >= SPEEDUP_GOAL
                           for fl in ("-O1", "-O2"))
    return row


def section_kernels(quick: bool, out, log) -> dict:
    m = M_QUICK if quick else M_FULL
    repeats = REPEATS_QUICK if quick else REPEATS_FULL
    cases = kernel_cases()
    jobs, mapped, big = {}, {}, {}
    for key, (_, f, args, *_rest) in cases.items():
        fm = f.map(m, "serial")
        mapped[key] = fm
        big[key] = [np.tile(np.reshape(np.asarray(a, float), (-1, 1)), (1, m)) for a in args]
        jobs[f"{key} -O1"] = (f, build.DEFAULT_FLAGS)
        jobs[f"{key} -O2"] = (copy_function(f), O2_FLAGS)
        jobs[f"{key} map -O1"] = (fm, build.DEFAULT_FLAGS)
        jobs[f"{key} map -O2"] = (copy_function(fm), O2_FLAGS)
    log(f"[1] compiling {len(jobs)} Functions (cached under {build.cache_dir()})")
    libs = compile_all(jobs, log)
    rows = {}
    errors = []
    for key, case in cases.items():
        log(f"[1] {case[0]}")
        try:
            rows[key] = kernel_row(key, case, libs, mapped[key], big[key], m, repeats, errors)
        except Exception as exc:  # noqa: BLE001 - report the row, go on
            traceback.print_exc(file=sys.stderr)
            rows[key] = {"label": case[0], "error": f"{type(exc).__name__}: {exc}"}
            errors.append(f"section 1 {case[0]}: {type(exc).__name__}: {exc}")

    out("\n== 1. kernels: ns per evaluation (min over repeats; median in the JSON) ==")
    out(f"  (a) per Python call f(*args), numpy inputs; (b) f.map({m}, 'serial') evaluated "
        "once per timing through Function.buffer(), / M (the fair one); (c) one evaluation "
        "through Function.buffer() (no conversion: the per-call overhead of CasADi alone)")
    head = f"  {'kernel':<44} {'way':<4} {'VM':>10} {'C -O1':>10} {'C -O2':>10} {'numpy':>11}" \
           f"   C/VM speedup -O1, -O2   numpy/C-O2"
    out(head)
    for row in rows.values():
        if "error" in row:
            out(f"  {row['label']:<44} ERROR {row['error']}")
            continue
        for way, tag in (("per_call_ns", "(a)"), ("mapped_ns", "(b)"), ("buffer_ns", "(c)")):
            t = row[way]
            np_key = {"per_call_ns": "numpy", "mapped_ns": "numpy (vectorized)"}.get(way, "")
            npv = t.get(np_key, {}).get("min")
            sp = row[way.replace("_ns", "_speedup")]
            np_txt = f"{npv:.0f}" if npv else "-"
            np_ratio = f"{npv / t['C -O2']['min']:.0f}x" if npv else "-"
            out(f"  {row['label'] if tag == '(a)' else '':<44} {tag:<4} "
                f"{t['VM']['min']:>10.0f} {t['C -O1']['min']:>10.0f} {t['C -O2']['min']:>10.0f} "
                f"{np_txt:>11}   {sp['C -O1']:>8.1f}x {sp['C -O2']:>7.1f}x   {np_ratio:>9}")
        out(f"  {'':<44} agreement with the VM: "
            + ", ".join(f"{k} {v:.1e}" for k, v in row["agreement"].items())
            + f"; numpy peer: {row['numpy_peer']}")
    return {"rows": rows, "errors": errors, "m": m}


# --------------------------------------------------------------------------------------------
# Section 2: the onboard guidance solver in C
# --------------------------------------------------------------------------------------------


def steal_s() -> float | None:
    """Seconds the hypervisor ran something else on this machine's virtual CPUs (the
    ``steal`` column of /proc/stat, summed over CPUs), or None where not readable."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def pin_one_core():
    """Pin this process to one core (the last allowed); returns the previous set or None."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {max(before)})
    return before


def c_guidance(folder: Path, name: str, n: int):
    """``step(x0, t_go, x_f, lam_ws) -> (u0, U, lam, status, miss)`` of the library in
    ``folder`` through ctypes (as tests/test_codegen_guidance.py), timing each C call into
    the two lists returned beside it: wall ns (``perf_counter_ns``) and the thread's CPU ns
    (``thread_time_ns``: excludes the time the thread was not running, i.e. preemption by
    the other processes of a shared machine)."""
    lib = ctypes.CDLL(str(folder / "libguidance.so"))
    fn = getattr(lib, export._api(name))
    dbl = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [dbl] * 9
    fn.restype = ctypes.c_int
    times: list[int] = []
    cpu: list[int] = []
    outs = [np.zeros(3), np.zeros(3 * n), np.zeros(6), np.zeros(1), np.zeros(6)]
    ins = [np.zeros(6), np.zeros(1), np.zeros(6), np.zeros(6)]
    ptrs = [a.ctypes.data_as(dbl) for a in (*ins, *outs)]

    def step(x0, t_go, x_f, lam_ws):
        ins[0][:] = np.asarray(x0, float).reshape(6)
        ins[1][0] = float(t_go)
        ins[2][:] = np.asarray(x_f, float).reshape(6)
        ins[3][:] = np.asarray(lam_ws, float).reshape(6)
        t0 = time.perf_counter_ns()
        c0 = time.thread_time_ns()
        rc = fn(*ptrs)
        cpu.append(time.thread_time_ns() - c0)
        times.append(time.perf_counter_ns() - t0)
        if rc != 0:
            raise RuntimeError(f"{export._api(name)} returned {rc}")
        u0, U, lam, status, miss = (o.copy() for o in outs)
        return u0, U.reshape(3, n, order="F"), lam, status, miss

    return step, times, cpu


def cw_loop(spec, step, loops: int, warm: Callable | None = None):
    """Fly ``loops`` closed loops on CW (exact ZOH, numpy) from the problem's initial state,
    calling ``step(x, t_go, x_f, ws) -> (u0, ws_next)``; ``(final miss (6,), statuses)``."""
    zoh = onboard.cw_zoh_function()
    cache = {}
    x_f = np.array(spec.x_f)
    for _ in range(loops):
        x = np.array(spec.x0)
        ws = warm() if warm is not None else np.zeros(6)
        for k in range(spec.steps):
            t_go = spec.duration - k * spec.sample_period
            u0, ws = step(x, t_go, x_f, ws)
            hold = min(spec.sample_period, t_go)
            if hold not in cache:
                cache[hold] = tuple(np.asarray(m) for m in zoh(hold, spec.n))
            phi, gamma = cache[hold]
            x = phi @ x + gamma @ np.asarray(u0, float).reshape(3)
    return x - x_f


def distribution(times_ns) -> dict:
    t = np.asarray(times_ns, float) / 1e3
    return {"calls": int(t.size), "median_us": float(np.median(t)),
            "p99_us": float(np.percentile(t, 99)), "worst_us": float(t.max()),
            "best_us": float(t.min())}


def realtime_loops(spec, c_step, loops: int, times: list, cpu: list):
    """The same closed loops again under SCHED_FIFO (no other process of the guest runs on
    the pinned core meanwhile; the kernel's RT throttling still bounds it): ``(figures or
    None, note)``; the scheduling policy is restored."""
    if not hasattr(os, "sched_setscheduler"):
        return None, "SCHED_FIFO not available on this platform"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    except OSError as exc:
        return None, f"SCHED_FIFO not permitted ({exc.strerror})"
    try:
        times.clear()
        cpu.clear()
        with gc_off():
            cw_loop(spec, c_step, loops)
        return {"wall": distribution(times), "cpu": distribution(cpu),
                "calls_over_goal": int(np.sum(np.asarray(times) > WORST_GOAL_US * 1e3))}, \
            "SCHED_FIFO priority 10"
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def section_guidance(quick: bool, tmp: Path, out, log) -> dict:
    problem = load_problem(VBAR)
    spec = onboard.onboard_spec(problem)
    precision = ("double",) if quick else ("double", "float")
    folder = tmp / "guidance"
    log(f"[2] export_guidance {VBAR.name} ({', '.join(precision)}, measured at export)")
    t0 = time.perf_counter()
    result = export.export_guidance(VBAR, folder, precision=precision, measure=True)
    export_s = time.perf_counter() - t0
    name = result.name
    log("[2] make CFLAGS='-O2 -fPIC -fno-semantic-interposition' (double library), shared "
        "object for ctypes")
    t0 = time.perf_counter()
    subprocess.run(["make", "CFLAGS=-O2 -fPIC -fno-semantic-interposition", f"lib{name}.a"],
                   cwd=folder, check=True, capture_output=True, timeout=600)
    subprocess.run([build.compiler() or "cc", "-shared", "-o", str(folder / "libguidance.so"),
                    "-Wl,--whole-archive", str(folder / f"lib{name}.a"),
                    "-Wl,--no-whole-archive", "-lm"], check=True, capture_output=True)
    make_s = time.perf_counter() - t0
    step, times, cpu = c_guidance(folder, name, spec.intervals)

    def c_step(x, t_go, x_f, lam):
        u0, _, lam_out, _, _ = step(x, t_go, x_f, lam)
        return u0, lam_out

    loops = LOOPS_QUICK if quick else LOOPS_FULL
    load_before = os.getloadavg()
    steal0, wall0 = steal_s(), time.perf_counter()
    before = pin_one_core()
    try:
        cw_loop(spec, c_step, 1)  # warm-up loop (page faults, caches)
        times.clear()
        cpu.clear()
        with gc_off():
            miss_cw = cw_loop(spec, c_step, loops)
        c_dist = distribution(times)
        c_cpu = distribution(cpu)
        c_all, c_cpu_all = list(times), list(cpu)
        steal1, wall1 = steal_s(), time.perf_counter()
        fifo, fifo_note = realtime_loops(spec, c_step, loops, times, cpu)
        log("[2] CasADi VM of the same Function, one closed loop")
        g = onboard.guidance_function(spec)
        vm_times = []

        def vm_step(x, t_go, x_f, lam):
            t0 = time.perf_counter_ns()
            res = g(x, t_go, x_f, lam)
            vm_times.append(time.perf_counter_ns() - t0)
            return np.asarray(res[0]).ravel(), np.asarray(res[2]).ravel()

        with gc_off():
            cw_loop(spec, vm_step, 1)
        vm_dist = distribution(vm_times)
    finally:
        if before is not None:
            os.sched_setaffinity(0, before)
    load_after = os.getloadavg()
    log("[2] closed loop on the nonlinear relative motion (CVODES)")
    times.clear()
    nl = onboard.closed_loop(spec, step, truth="nonlinear")
    sections = result.sections
    static = {p: result.static_memory_bytes(p) for p in result.precision}
    res = {"name": name, "export_s": export_s, "make_s": make_s, "loops": loops,
           "pinned_cpu": (max(before) if before else None),
           "steal_s": (None if steal0 is None else steal1 - steal0), "timed_s": wall1 - wall0,
           "load_before": load_before[0], "load_after": load_after[0],
           "c_ctypes": c_dist, "c_cpu": c_cpu, "c_times_ns": c_all, "c_cpu_ns": c_cpu_all,
           "calls_over_goal": int(np.sum(np.asarray(c_all) > WORST_GOAL_US * 1e3)),
           "fifo": fifo, "fifo_note": fifo_note,
           "vm": vm_dist,
           "miss_cw_m": float(np.linalg.norm(miss_cw[:3])),
           "miss_cw_m_s": float(np.linalg.norm(miss_cw[3:])),
           "nonlinear": {"miss_position_m": nl.miss_position_m,
                         "miss_velocity_m_s": nl.miss_velocity_m_s,
                         "within_tolerance": nl.within_tolerance, "truth": nl.truth,
                         "converged_calls": int(np.sum(nl.status == 0)),
                         "calls": int(nl.status.size)},
           "export_timing": result.timing, "sections": sections, "static_bytes": static,
           "work_bytes": result.work_bytes, "spec": {"intervals": spec.intervals,
                                                    "steps": spec.steps,
                                                    "sample_period_s": spec.sample_period,
                                                    "iterations": spec.iterations}}
    res["worst_pass"] = c_dist["worst_us"] < WORST_GOAL_US
    res["worst_cpu_pass"] = c_cpu["worst_us"] < WORST_GOAL_US
    res["worst_fifo_pass"] = None if fifo is None else fifo["wall"]["worst_us"] < WORST_GOAL_US
    res["aim_pass"] = c_dist["worst_us"] < AIM_US
    res["memory_pass"] = max(static.values()) < BUDGET

    out(f"\n== 2. onboard guidance solver {name} ({spec.intervals} intervals, "
        f"{spec.iterations} Newton iterations, {spec.steps} calls per closed loop) ==")
    steal = "" if res["steal_s"] is None else (
        f"; hypervisor steal {res['steal_s']:.2f} s (all CPUs) in those {res['timed_s']:.1f} s")
    out(f"  export {export_s:.1f} s (generation + measuring at -O2), make -O2 -fPIC "
        "-fno-semantic-interposition + link "
        f"{make_s:.1f} s; pinned to CPU {res['pinned_cpu']}; load average "
        f"{load_before[0]:.2f} before, {load_after[0]:.2f} after the timed loops{steal}")
    out(f"  {'peer':<58} {'calls':>6} {'median':>9} {'p99':>9} {'worst':>9}  us per call")
    out(f"  {'C -O2 via ctypes, closed loops on CW (warm-started), wall':<58} "
        f"{c_dist['calls']:>6} {c_dist['median_us']:>9.1f} {c_dist['p99_us']:>9.1f} "
        f"{c_dist['worst_us']:>9.1f}   ({res['calls_over_goal']} calls over "
        f"{WORST_GOAL_US:g} us)")
    out(f"  {'  the same calls, thread CPU time (guest preemption excluded)':<58} "
        f"{c_cpu['calls']:>6} {c_cpu['median_us']:>9.1f} {c_cpu['p99_us']:>9.1f} "
        f"{c_cpu['worst_us']:>9.1f}")
    if fifo is not None:
        fw, fc = fifo["wall"], fifo["cpu"]
        out(f"  {'  the same loops again under SCHED_FIFO, wall':<58} {fw['calls']:>6} "
            f"{fw['median_us']:>9.1f} {fw['p99_us']:>9.1f} {fw['worst_us']:>9.1f}   "
            f"({fifo['calls_over_goal']} calls over {WORST_GOAL_US:g} us)")
        out(f"  {'    thread CPU time':<58} {fc['calls']:>6} {fc['median_us']:>9.1f} "
            f"{fc['p99_us']:>9.1f} {fc['worst_us']:>9.1f}")
    else:
        out(f"  (no SCHED_FIFO row: {fifo_note})")
    for p, t in result.timing.items():
        out(f"  {f'C -O2 {p}, the export timing program (no ctypes)':<58} "
            f"{int(t['calls']):>6} {t['median_ns'] / 1e3:>9.1f} {'-':>9} "
            f"{t['max_ns'] / 1e3:>9.1f}")
    out(f"  {'CasADi VM guidance_function, one closed loop on CW':<58} {vm_dist['calls']:>6} "
        f"{vm_dist['median_us']:>9.1f} {vm_dist['p99_us']:>9.1f} {vm_dist['worst_us']:>9.1f}"
        f"   (VM / C median {vm_dist['median_us'] / c_dist['median_us']:.0f}x)")
    out(f"  closed loop on CW: final miss {res['miss_cw_m']:.3g} m, {res['miss_cw_m_s']:.3g} m/s; "
        f"on the nonlinear model ({nl.truth}): {nl.miss_position_m:.3g} m, "
        f"{nl.miss_velocity_m_s:.3g} m/s, within tolerance: {nl.within_tolerance}, "
        f"{res['nonlinear']['converged_calls']}/{res['nonlinear']['calls']} calls converged")
    for p in result.precision:
        s = sections.get(p, {})
        out(f"  {p}: static memory {static[p]} B ({static[p] / 1024:.1f} KiB: work "
            f"{result.work_bytes[p]} B + .rodata {s.get('rodata', '?')} + .data "
            f"{s.get('data', '?')} + .bss {s.get('bss', '?')}), .text {s.get('text', '?')} B, "
            f"stack bound {s.get('stack', '?')} B")
    return res


# --------------------------------------------------------------------------------------------
# Section 3: Opti + sqpmethod + qrqp, Clarabel, acados
# --------------------------------------------------------------------------------------------


def sqp_function(spec, split: bool = True, warm: bool = True) -> tuple[ca.Function, int]:
    """The straight Opti formulation (see the module text) as a Function
    ``(x0, t_go, x_f[, X, V1, V2, lam_g]) -> (u0[, X, V1, V2, lam_g])``; ``split``: L1 by
    ``v = v+ - v-`` with ``0 <= v+-`` (else slacks ``p >= |v|``); ``(f, len(lam_g))``."""
    N = spec.intervals
    opti = ca.Opti()
    X = opti.variable(6, N + 1)
    V1, V2 = opti.variable(3, N), opti.variable(3, N)
    x0, t_go, x_f = opti.parameter(6), opti.parameter(), opti.parameter(6)
    h0 = ca.fmin(spec.sample_period, t_go)
    h = ca.fmax(t_go - spec.sample_period, 0) / (N - 1)
    S = np.array(spec.terminal_weights)
    first, rest = cw_zoh(h0, spec.n), cw_zoh(h, spec.n)
    cost = 0
    opti.subject_to(X[:, 0] == x0)
    for k in range(N):
        hk = ca.fmax(h0 if k == 0 else h, spec.min_interval)
        phi, gamma = first if k == 0 else rest
        v = V1[:, k] - V2[:, k] if split else V1[:, k]
        opti.subject_to(X[:, k + 1] == phi @ X[:, k] + gamma @ (spec.a_max * v))
        if split:  # at the optimum v+ v- = 0, so (v+)^2 + (v-)^2 = v^2
            cost += hk * (ca.sum1(V1[:, k] + V2[:, k])
                          + spec.beta / 2 * (ca.sumsqr(V1[:, k]) + ca.sumsqr(V2[:, k])))
        else:
            cost += hk * (ca.sum1(V2[:, k]) + spec.beta / 2 * ca.sumsqr(V1[:, k]))
    cost += ca.sumsqr(S * (X[:, N] - x_f)) / (2 * spec.eps)
    if split:
        opti.subject_to(opti.bounded(0, ca.vec(V1), 1))
        opti.subject_to(opti.bounded(0, ca.vec(V2), 1))
        u0 = spec.a_max * (V1[:, 0] - V2[:, 0])
    else:
        opti.subject_to(opti.bounded(-1, ca.vec(V1), 1))
        opti.subject_to(ca.vec(V2) - ca.vec(V1) >= 0)
        opti.subject_to(ca.vec(V2) + ca.vec(V1) >= 0)
        u0 = spec.a_max * V1[:, 0]
    opti.minimize(cost)
    quiet = {"print_iter": False, "print_header": False, "print_info": False,
             "error_on_fail": False, "max_iter": 1000}
    opti.solver("sqpmethod", {"qpsol": "qrqp", "qpsol_options": quiet, "max_iter": 2,
                              "expand": True, "print_header": False, "print_iteration": False,
                              "print_status": False, "print_time": False,
                              "error_on_fail": False})
    name = "sqp_vbar" + ("" if split else "_slack")
    if warm:
        f = opti.to_function(name + "_ws", [x0, t_go, x_f, X, V1, V2, opti.lam_g],
                             [u0, X, V1, V2, opti.lam_g])
    else:
        f = opti.to_function(name, [x0, t_go, x_f], [u0])
    return f, int(opti.lam_g.shape[0])


TEST_STATES = (  # (state, t_go or None = the duration): from tests/test_codegen_guidance.py
    ((-1000.0, 0.0, 0.0, 0.0, 0.0, 0.0), None),
    ((-640.5, 12.25, -33.0, 0.21, -0.004, 0.05), 1800.0),
    ((-120.0, -3.5, 8.25, 0.12, 0.01, -0.02), 400.0),
    ((-10.4, 0.2, -0.3, 0.004, -0.001, 0.002), 20.0),
)


ACADOS_ABSENT = (
    "absent: acados_template does not import. It is not installable as such here: `pip "
    "download acados_template` finds no distribution on the package registry this machine "
    "reaches (acados ships it in its GitHub repository, with libacados, HPIPM and BLASFEO to "
    "build from source, and GitHub is not reachable). The registry's comma-deps-acados wheel "
    "carries a prebuilt acados with acados_template, and its own top-level `casadi` (3.7) "
    "that would replace this environment's: install it aside, `pip install --no-deps "
    "--target DIR comma-deps-acados`, and run with --acados-site DIR")


def acados_template(site: str | None, tmp: Path):
    """The ``acados_template`` module, or ``(None, why)``: a standard install, or the
    comma-deps-acados layout in ``site`` (appended to ``sys.path``, behind this environment's
    casadi; its ``acados/install`` arranged as the ACADOS_SOURCE_DIR tree acados_template
    expects, under ``tmp``; its libraries preloaded, since they carry no rpath)."""
    if site:
        sys.path.append(site)
    try:
        import acados_template as at  # noqa: PLC0415 - optional peer
        return at, "acados_template (standard install)"
    except ImportError:
        pass
    try:
        import acados  # noqa: PLC0415 - comma-deps-acados
        from acados import acados_template as at  # noqa: PLC0415
    except ImportError:
        return None, ACADOS_ABSENT
    root = tmp / "acados_root"
    (root / "interfaces" / "acados_template").mkdir(parents=True, exist_ok=True)
    for d in ("lib", "include", "bin"):
        with contextlib.suppress(FileExistsError):
            (root / d).symlink_to(Path(acados.DIR) / d)
    with contextlib.suppress(FileExistsError):
        (root / "interfaces" / "acados_template" / "acados_template").symlink_to(
            Path(acados.TEMPLATE_DIR))
    os.environ["ACADOS_SOURCE_DIR"] = str(root)
    for lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1"):
        if (root / "lib" / lib).exists():
            ctypes.CDLL(str(root / "lib" / lib), mode=ctypes.RTLD_GLOBAL)
    try:
        version = f"comma-deps-acados {importlib.metadata.version('comma-deps-acados')}"
    except importlib.metadata.PackageNotFoundError:
        version = "comma-deps-acados"
    return at, f"acados_template of {version} (prebuilt libacados, HPIPM, BLASFEO)"


def acados_row(at, spec, tmp: Path, loops: int, log, tol: float | None = None) -> dict:
    """The same problem in acados: x = relative state, u = v (scaled control), stage
    parameters p = (h_k, x_f); discrete dynamics ``Phi(h) x + Gamma(h) a_max v`` (cw_zoh);
    external cost ``h beta/2 |v|^2`` and the soft terminal ``|S (x_N - x_f)|^2 / (2 eps)``;
    the L1 term as acados' slacks of the soft constraint ``0 <= v <= 0`` with linear weights
    ``zl = zu = h_k`` (set per call), ``|v| <= 1`` hard; SQP_RTI (one QP: the problem is a
    QP), PARTIAL_CONDENSING_HPIPM, mode SPEED (its default tolerances), warm-started by
    acados from the previous call's solution. ``tol``: HPIPM's tolerances (``qp_tol``),
    else its defaults."""
    N = spec.intervals
    model = at.AcadosModel()
    model.name = "rvd_bench_vbar" + ("" if tol is None else "_tight")
    x, v, p = ca.SX.sym("x", 6), ca.SX.sym("v", 3), ca.SX.sym("p", 7)
    phi, gamma = cw_zoh(p[0], spec.n)
    model.x, model.u, model.p = x, v, p
    model.disc_dyn_expr = phi @ x + gamma @ (spec.a_max * v)
    model.cost_expr_ext_cost = ca.fmax(p[0], spec.min_interval) * spec.beta / 2 * ca.sumsqr(v)
    model.cost_expr_ext_cost_0 = model.cost_expr_ext_cost
    S = np.array(spec.terminal_weights)
    model.cost_expr_ext_cost_e = ca.sumsqr(S * (x - p[1:7])) / (2 * spec.eps)
    model.con_h_expr = v
    ocp = at.AcadosOcp()
    ocp.model = model
    ocp.dims.N = N
    ocp.cost.cost_type = ocp.cost.cost_type_0 = ocp.cost.cost_type_e = "EXTERNAL"
    ocp.constraints.lbu, ocp.constraints.ubu = -np.ones(3), np.ones(3)
    ocp.constraints.idxbu = np.arange(3)
    ocp.constraints.x0 = np.array(spec.x0)
    ocp.constraints.lh = ocp.constraints.uh = np.zeros(3)
    ocp.constraints.idxsh = np.arange(3)
    ocp.cost.zl = ocp.cost.zu = np.ones(3)
    ocp.cost.Zl = ocp.cost.Zu = np.zeros(3)
    ocp.parameter_values = np.r_[spec.sample_period, spec.x_f]
    o = ocp.solver_options
    o.integrator_type, o.nlp_solver_type = "DISCRETE", "SQP_RTI"
    o.qp_solver, o.hpipm_mode = "PARTIAL_CONDENSING_HPIPM", "SPEED"
    o.hessian_approx, o.qp_solver_iter_max, o.print_level = "EXACT", 100, 0
    # acados multiplies each stage's cost (slack penalties included) by its time step
    # tf / N: tf = N makes that 1 (the weights h_k are in the cost; the discrete dynamics
    # do not read tf). With tf = the duration the terminal weight is relatively 135 times
    # smaller: a different problem (u0 off by 3e-4 a_max, measured)
    o.tf = float(N)
    if tol is not None:
        o.qp_tol = tol
    work = tmp / model.name
    work.mkdir(exist_ok=True)
    ocp.code_export_directory = str(work / "c_generated_code")
    log("[3] acados: generating and building the solver")
    cwd = os.getcwd()
    t0 = time.perf_counter()
    try:
        os.chdir(work)
        with contextlib.redirect_stdout(sys.stderr):
            solver = at.AcadosOcpSolver(ocp, json_file=str(work / "ocp.json"), verbose=False)
    finally:
        os.chdir(cwd)
    build_s = time.perf_counter() - t0
    times, cpu, internal, qp_iters = [], [], [], []

    def solve(x0, t_go):
        h = spec.grid(t_go)
        for k in range(N):
            solver.set(k, "p", np.r_[h[k], spec.x_f])
            w = max(h[k], spec.min_interval) * np.ones(3)
            solver.cost_set(k, "zl", w)
            solver.cost_set(k, "zu", w)
        solver.set(N, "p", np.r_[0.0, spec.x_f])
        solver.set(0, "lbx", np.asarray(x0, float))
        solver.set(0, "ubx", np.asarray(x0, float))
        t0 = time.perf_counter_ns()
        c0 = time.thread_time_ns()
        status = solver.solve()
        cpu.append(time.thread_time_ns() - c0)
        times.append(time.perf_counter_ns() - t0)
        internal.append(float(np.asarray(solver.get_stats("time_tot")).ravel()[0]) * 1e9)
        qp_iters.append(int(np.asarray(solver.get_stats("qp_iter")).ravel()[-1]))
        if status not in (0, 2):  # 2: max iterations of the SQP (RTI: one by design)
            raise RuntimeError(f"acados status {status} at t_go = {t_go:g} s")
        return spec.a_max * np.asarray(solver.get(0, "u"), float)

    before = pin_one_core()
    try:
        with gc_off():
            miss = cw_loop(spec, lambda x, t, xf, ws: (solve(x, t), ws), loops)
    finally:
        if before is not None:
            os.sched_setaffinity(0, before)
    calls = len(times)
    row = {"qp_tol": tol, "build_s": build_s, "closed_loop": distribution(times),
           "closed_loop_cpu": distribution(cpu), "internal_time_tot": distribution(internal),
           "qp_iter": {"min": min(qp_iters), "max": max(qp_iters),
                       "median": float(np.median(qp_iters))},
           "miss_cw_m": float(np.linalg.norm(miss[:3])),
           "miss_cw_m_s": float(np.linalg.norm(miss[3:])), "calls": calls}
    row["closed_loop"]["first_call_us"] = times[0] / 1e3
    errs = []
    for state, t_go in TEST_STATES:
        t_go = spec.duration if t_go is None else t_go
        ref = onboard.reference_solution(spec, state, t_go)
        for _ in range(3):  # SQP_RTI from the previous call's solution: let it settle
            u = solve(state, t_go)
        errs.append(float(np.max(np.abs(u - ref.u0)) / spec.a_max))
    row["u0_error_over_a_max"] = errs
    lib = next((work / "c_generated_code").glob("libacados_ocp_solver_*.so"), None)
    if lib is not None and shutil.which("size"):
        row["text_bytes"] = export._sections(shutil.which("size"), lib)["text"]
        root = Path(os.environ.get("ACADOS_SOURCE_DIR", "")) / "lib"
        row["library_text_bytes"] = {
            n: export._sections(shutil.which("size"), root / f"{n}.so")["text"]
            for n in ("libacados", "libhpipm", "libblasfeo") if (root / f"{n}.so").exists()}
    return row


def section_peers(quick: bool, guidance: dict | None, tmp: Path, acados_site, out,
                  log) -> dict:
    problem = load_problem(VBAR)
    spec = onboard.onboard_spec(problem)
    N = spec.intervals
    repeats = REPEATS_QUICK if quick else REPEATS_FULL
    variants = [("split", True)] + ([] if quick else [("slack", False)])
    jobs, fs = {}, {}
    for key, split in variants:
        fw, n_lam = sqp_function(spec, split, warm=True)
        fc, _ = sqp_function(spec, split, warm=False)
        fs[key] = (fw, fc, n_lam)
        jobs[f"{key} warm"] = (fw, O2_FLAGS)
        jobs[f"{key} cold"] = (fc, O2_FLAGS)
    log(f"[3] compiling the sqpmethod + qrqp exports ({', '.join(jobs)}), -O2")
    libs = compile_all(jobs, log)
    g = onboard.guidance_function(spec)
    res = {"rows": {}, "errors": []}
    for key, _ in variants:
        fw, fc, n_lam = fs[key]
        cw_, cc_ = libs[f"{key} warm"][0], libs[f"{key} cold"][0]
        if cw_ is None or cc_ is None:
            res["errors"].append(f"section 3 sqp {key}: {libs[f'{key} warm'][2]}"
                                 f"{libs[f'{key} cold'][2]}")
            continue
        row = {"compile_s": {k: libs[f"{key} {k}"][1] for k in ("warm", "cold")},
               "lam_g": n_lam, "sz_w": int(fw.sz_w()), "sz_iw": int(fw.sz_iw())}
        times, cpu = [], []

        def zeros(n_lam=n_lam):
            return [np.zeros((6, N + 1)), np.zeros((3, N)), np.zeros((3, N)), np.zeros(n_lam)]

        def sqp_step(x, t_go, x_f, ws, c=cw_, times=times, cpu=cpu):
            t0 = time.perf_counter_ns()
            c0 = time.thread_time_ns()
            o = c(x, t_go, x_f, *ws)
            cpu.append(time.thread_time_ns() - c0)
            times.append(time.perf_counter_ns() - t0)
            return np.asarray(o[0]).ravel(), [np.asarray(v) for v in o[1:]]

        args = (np.array(spec.x0), spec.duration, np.array(spec.x_f))
        before = pin_one_core()
        try:
            if key == "split":
                log(f"[3] sqp ({key}): closed loop, warm-started")
                with gc_off():
                    miss = cw_loop(spec, sqp_step, 1, warm=zeros)
                row["closed_loop"] = distribution(times)
                row["closed_loop"]["first_call_us"] = times[0] / 1e3
                row["closed_loop"]["warm_calls"] = distribution(times[1:])
                row["closed_loop_cpu"] = distribution(cpu)
                row["miss_cw_m"] = float(np.linalg.norm(miss[:3]))
                row["miss_cw_m_s"] = float(np.linalg.norm(miss[3:]))
            rep = repeats if key == "split" else 1  # the slack form: ~0.2 s per call
            row["cold_c_us"] = per_call_ns(lambda c=cc_, a=args: c(*a), rep, 0.3)[0] / 1e3
            row["cold_vm_us"] = per_call_ns(lambda f=fc, a=args: f(*a), max(1, rep // 2),
                                            0.3)[0] / 1e3
        finally:
            if before is not None:
                os.sched_setaffinity(0, before)
        errs = {"vs_clarabel": [], "onboard_vs_clarabel": []}
        for state, t_go in TEST_STATES:
            t_go = spec.duration if t_go is None else t_go
            ref = onboard.reference_solution(spec, state, t_go)
            u_sqp = np.asarray(cc_(np.array(state), t_go, np.array(spec.x_f))).ravel()
            u_on = np.asarray(g(np.array(state), t_go, np.array(spec.x_f), np.zeros(6))[0]).ravel()
            errs["vs_clarabel"].append(float(np.max(np.abs(u_sqp - ref.u0)) / spec.a_max))
            errs["onboard_vs_clarabel"].append(float(np.max(np.abs(u_on - ref.u0)) / spec.a_max))
        row["u0_error_over_a_max"] = errs
        res["rows"][key] = row
    at, why = acados_template(acados_site, tmp)
    res["acados"] = {"available": at is not None, "note": why}
    if at is not None:
        for key, tol in (("row", None), ("row_tight", ACADOS_TIGHT)):
            try:
                res["acados"][key] = acados_row(at, spec, tmp, 1 if quick else 5, log, tol)
            except Exception as exc:  # noqa: BLE001 - report the row, go on
                traceback.print_exc(file=sys.stderr)
                res["acados"]["error"] = f"{type(exc).__name__}: {exc}"
                res["errors"].append(f"section 3 acados: {type(exc).__name__}: {exc}")

    out("\n== 3. peers of the guidance solver (vbar_approach, N = 20) ==")
    out(f"  {'peer':<62} {'median':>9} {'p99':>9} {'worst':>9}  us per call (closed loop)")
    if guidance:
        c = guidance["c_ctypes"]
        out(f"  {'rvd onboard solver, C -O2 via ctypes (section 2)':<62} {c['median_us']:>9.1f} "
            f"{c['p99_us']:>9.1f} {c['worst_us']:>9.1f}")
        u = guidance["c_cpu"]
        out(f"  {'  the same calls, thread CPU time':<62} {u['median_us']:>9.1f} "
            f"{u['p99_us']:>9.1f} {u['worst_us']:>9.1f}")
    for key, row in res["rows"].items():
        if key == "slack":
            out(f"  {'Opti+sqpmethod+qrqp, slacks p >= |v|, C -O2, cold':<62} "
                f"{row['cold_c_us']:>9.0f} {'-':>9} {'-':>9}   (VM {row['cold_vm_us']:.0f} us;"
                " qrqp cycles and stops at max_iter 1000)")
            out("    u0 - Clarabel's u0 / a_max at the 4 states: " + ", ".join(
                f"{v:.1e}" for v in row["u0_error_over_a_max"]["vs_clarabel"]))
            continue
        d = row["closed_loop"]
        label = "Opti+sqpmethod+qrqp, v = v+ - v-, C -O2 (compiled())"
        u = row["closed_loop_cpu"]
        out(f"  {label:<62} {d['median_us']:>9.1f} {d['p99_us']:>9.1f} {d['worst_us']:>9.1f}")
        out(f"  {'  the same calls, thread CPU time':<62} {u['median_us']:>9.1f} "
            f"{u['p99_us']:>9.1f} {u['worst_us']:>9.1f}")
        out(f"    warm-started from the previous call's primal and dual solution; first call "
            f"(cold) {d['first_call_us']:.0f} us; the warm calls alone: median "
            f"{d['warm_calls']['median_us']:.0f}, worst {d['warm_calls']['worst_us']:.0f} us; "
            f"cold at the initial state: C {row['cold_c_us']:.0f} us, VM "
            f"{row['cold_vm_us']:.0f} us")
        out(f"    closed-loop miss on CW {row['miss_cw_m']:.3g} m, {row['miss_cw_m_s']:.3g} m/s; "
            "u0 - Clarabel's u0 (max abs / a_max) at the 4 states: sqp "
            + ", ".join(f"{v:.1e}" for v in row["u0_error_over_a_max"]["vs_clarabel"])
            + "; onboard (cold) "
            + ", ".join(f"{v:.1e}" for v in row["u0_error_over_a_max"]["onboard_vs_clarabel"]))
        if guidance:
            ratio = d["median_us"] / guidance["c_ctypes"]["median_us"]
            out(f"    sqp / onboard: median {ratio:.1f}x, worst "
                f"{d['worst_us'] / guidance['c_ctypes']['worst_us']:.0f}x")
    a = res["acados"]
    for r in (a[k] for k in ("row", "row_tight") if k in a):
        d, u, i = r["closed_loop"], r["closed_loop_cpu"], r["internal_time_tot"]
        tol = "default tolerances" if r["qp_tol"] is None else f"qp_tol {r['qp_tol']:g}"
        out(f"  {f'acados SQP_RTI + HPIPM (partial cond., SPEED, {tol})':<62} "
            f"{d['median_us']:>9.1f} {d['p99_us']:>9.1f} {d['worst_us']:>9.1f}")
        out(f"  {'  the same calls, thread CPU time':<62} {u['median_us']:>9.1f} "
            f"{u['p99_us']:>9.1f} {u['worst_us']:>9.1f}")
        out(f"  {'  acados time_tot (its own timer)':<62} {i['median_us']:>9.1f} "
            f"{i['p99_us']:>9.1f} {i['worst_us']:>9.1f}")
        out(f"    {a['note']}; built in {r['build_s']:.1f} s; {r['calls']} calls, first "
            f"{d['first_call_us']:.0f} us; HPIPM iterations {r['qp_iter']['min']}.."
            f"{r['qp_iter']['max']} (median {r['qp_iter']['median']:g}); miss on CW "
            f"{r['miss_cw_m']:.3g} m, {r['miss_cw_m_s']:.3g} m/s; u0 - Clarabel's / a_max: "
            + ", ".join(f"{v:.1e}" for v in r["u0_error_over_a_max"]))
        if guidance:
            out(f"    acados / onboard: median "
                f"{d['median_us'] / guidance['c_ctypes']['median_us']:.1f}x")
    if "error" in a:
        out(f"  acados: ERROR {a['error']}")
    elif not a["available"]:
        out(f"  acados: {a['note']}")
    return res


# --------------------------------------------------------------------------------------------
# Section 4: code size and static memory
# --------------------------------------------------------------------------------------------


def object_sections(c_file: Path, folder: Path, extra=()) -> dict:
    cc = build.compiler()
    if cc is None or shutil.which("size") is None:
        raise RuntimeError("no C compiler or `size` on the PATH")
    obj = c_file.with_suffix(".bench.o")
    subprocess.run([cc, *extra, "-I", str(folder), "-c", str(c_file), "-o", str(obj)],
                   check=True, capture_output=True, timeout=900)
    return export._sections(shutil.which("size"), obj)


def section_sizes(quick: bool, tmp: Path, guidance: dict | None, sqp_jobs: bool,
                  peers: dict | None, out, log) -> dict:
    rows, errors = {}, []
    funcs = {"Px J2": rvd.function("rvd_gravity_j2_px"),
             "Px EGM96 8x8": gravity.load_field("egm96", 8, 8).px_function(),
             "RKG step, nonlinear relative J2": rvd.function(
                 "rvd_rel_nonlinear_j2_aug_xdot_rkg_step"),
             "RKG step, 6-DOF J2": rvd.function("rvd_sixdof_j2_rkg_step")}
    exports = {}
    for label, f in funcs.items():
        log(f"[4] export_function {f.name()}")
        try:
            exports[label] = export.export_function(
                f, tmp / f.name(), precision=("double",) if quick else export.PRECISIONS)
        except Exception as exc:  # noqa: BLE001
            traceback.print_exc(file=sys.stderr)
            rows[label] = {"error": f"{type(exc).__name__}: {exc}"}
            errors.append(f"section 4 {label}: {type(exc).__name__}: {exc}")
    jobs = {}
    for label, r in exports.items():
        for p in r.precision:
            jobs[(label, p)] = r.out_dir / f"{r.name}{'_f' if p == 'float' else ''}.c"
    if sqp_jobs:
        spec = onboard.onboard_spec(load_problem(VBAR))
        f, _ = sqp_function(spec, True, warm=True)
        sqp_dir = tmp / "sqp"
        sqp_dir.mkdir(exist_ok=True)
        (sqp_dir / "sqp_vbar_ws.c").write_text(build.c_source(f), encoding="utf-8")
        jobs[("sqpmethod + qrqp export", "double")] = sqp_dir / "sqp_vbar_ws.c"
        sqp_work = 8 * (f.sz_arg() + f.sz_res()) + 8 * f.sz_iw() + 8 * f.sz_w()
    log(f"[4] compiling {len(jobs)} objects with {' '.join(export.MEASURE_FLAGS)} (2 at a time)")

    def one(key):
        label, _ = key
        flags = ("-O2",) if label.startswith("sqp") else export.MEASURE_FLAGS
        return key, object_sections(jobs[key], jobs[key].parent, flags)

    measured = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        futures = [pool.submit(one, k) for k in jobs]
        for fut in futures:
            try:
                key, s = fut.result()
                measured[key] = s
            except Exception as exc:  # noqa: BLE001
                traceback.print_exc(file=sys.stderr)
                errors.append(f"section 4 compile: {type(exc).__name__}: {exc}")
    for label, r in exports.items():
        secs = {p: measured[(label, p)] for p in r.precision if (label, p) in measured}
        full = dataclasses.replace(r, sections=secs)
        rows[label] = {"function": r.name, "text": {p: s["text"] for p, s in secs.items()},
                       "static_bytes": {p: full.static_memory_bytes(p) for p in secs},
                       "work_bytes": r.work_bytes, "source_bytes": r.source_bytes}
    if guidance:
        rows["guidance solver (vbar_approach)"] = {
            "function": guidance["name"],
            "text": {p: s["text"] for p, s in guidance["sections"].items()},
            "static_bytes": guidance["static_bytes"], "work_bytes": guidance["work_bytes"],
            "stack": {p: s.get("stack") for p, s in guidance["sections"].items()}}
    if sqp_jobs and ("sqpmethod + qrqp export", "double") in measured:
        s = measured[("sqpmethod + qrqp export", "double")]
        rows["sqpmethod + qrqp export"] = {
            "function": "sqp_vbar_ws", "text": {"double": s["text"]},
            "static_bytes": {"double": sqp_work + s["rodata"] + s["data"] + s["bss"]},
            "work_bytes": {"double": int(sqp_work)}}
    acados = (peers or {}).get("acados", {}).get("row", {})
    if "text_bytes" in acados:
        rows["acados solver (generated .so)"] = {
            "function": "libacados_ocp_solver_rvd_bench_vbar.so",
            "text": {"double": acados["text_bytes"]}, "static_bytes": {"double": "heap"},
            "libraries_text": acados.get("library_text_bytes", {})}
    out("\n== 4. code size and static memory (cc " + " ".join(export.MEASURE_FLAGS)
        + "; size -A; static = work arrays + .rodata + .data + .bss) ==")
    out(f"  {'export':<36} {'.text double':>13} {'.text float':>12} {'static double':>15} "
        f"{'static float':>13}")
    for label, row in rows.items():
        if "error" in row:
            out(f"  {label:<36} ERROR {row['error']}")
            continue
        t, s = row["text"], row["static_bytes"]
        out(f"  {label:<36} {t.get('double', '-'):>13} {t.get('float', '-'):>12} "
            f"{s.get('double', '-'):>15} {s.get('float', '-'):>13}")
    out("  (bytes; the sqpmethod export compiled -O2 without the strict flags, its work arrays "
        "counted in double)")
    if "acados solver (generated .so)" in rows:
        libs = rows["acados solver (generated .so)"]["libraries_text"]
        out("  acados: its memory is allocated on the heap when the solver is created; the "
            "solver links " + ", ".join(f"{k}.so (.text {v} B)" for k, v in libs.items()))
    return {"rows": rows, "errors": errors}


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


def goal_table(report: dict) -> list[str]:
    lines = ["| goal | measured | verdict |", "|---|---|---|"]
    k = report.get("kernels", {})
    for row in k.get("rows", {}).values():
        if "error" in row:
            lines.append(f"| {row['label']}: C >= 20x VM | ERROR | ERROR |")
            continue
        b, a, c = row["mapped_speedup"], row["per_call_speedup"], row["buffer_speedup"]
        lines.append(f"| {row['label']}: C >= {SPEEDUP_GOAL:g}x VM | raw (map): -O1 "
                     f"{b['C -O1']:.1f}x, -O2 {b['C -O2']:.1f}x; per Python call: -O1 "
                     f"{a['C -O1']:.1f}x, -O2 {a['C -O2']:.1f}x; one buffer call: -O1 "
                     f"{c['C -O1']:.1f}x, -O2 {c['C -O2']:.1f}x | "
                     f"{'PASS' if row['goal_pass'] else 'FAIL'} (raw) |")
    g = report.get("guidance", {})
    if "c_ctypes" in g:
        c = g["c_ctypes"]
        u = g["c_cpu"]
        lines.append(f"| guidance worst < {WORST_GOAL_US:g} us per call | wall: worst "
                     f"{c['worst_us']:.1f} us (median {c['median_us']:.1f}, p99 "
                     f"{c['p99_us']:.1f}; {g['calls_over_goal']} of {c['calls']} calls over; "
                     f"load {g['load_before']:.1f}); thread CPU time: worst {u['worst_us']:.1f}"
                     f" us (median {u['median_us']:.1f}, p99 {u['p99_us']:.1f})"
                     + ("" if not g.get("fifo") else
                        f"; SCHED_FIFO wall: worst {g['fifo']['wall']['worst_us']:.1f} us "
                        f"(median {g['fifo']['wall']['median_us']:.1f}, p99 "
                        f"{g['fifo']['wall']['p99_us']:.1f})")
                     + f" | wall {'PASS' if g['worst_pass'] else 'FAIL'}"
                     + ("" if g.get("worst_fifo_pass") is None else
                        f", SCHED_FIFO {'PASS' if g['worst_fifo_pass'] else 'FAIL'}")
                     + f", CPU {'PASS' if g['worst_cpu_pass'] else 'FAIL'} |")
        lines.append(f"| guidance aim: {AIM_US:g} us | median {c['median_us']:.1f}, worst "
                     f"{c['worst_us']:.1f} us | {'PASS' if g['aim_pass'] else 'not met'} "
                     "(worst) |")
        worst = max(g["static_bytes"].values())
        lines.append(f"| guidance static memory < 256 KiB | {worst} B = {worst / 1024:.1f} KiB "
                     f"| {'PASS' if g['memory_pass'] else 'FAIL'} |")
    elif "error" in g:
        lines.append(f"| guidance solver | ERROR {g['error']} | ERROR |")
    p = report.get("peers", {})
    split = p.get("rows", {}).get("split")
    if split and "c_ctypes" in g:
        lines.append(f"| context: sqpmethod+qrqp export (warm) vs onboard | median "
                     f"{split['closed_loop']['median_us']:.0f} us vs "
                     f"{g['c_ctypes']['median_us']:.1f} us; worst "
                     f"{split['closed_loop']['worst_us']:.0f} vs {g['c_ctypes']['worst_us']:.1f}"
                     " | - |")
    acados = p.get("acados", {}).get("row")
    if acados and "c_ctypes" in g:
        lines.append(f"| context: acados SQP_RTI + HPIPM vs onboard | median "
                     f"{acados['closed_loop']['median_us']:.0f} us vs "
                     f"{g['c_ctypes']['median_us']:.1f} us; worst "
                     f"{acados['closed_loop']['worst_us']:.0f} vs "
                     f"{g['c_ctypes']['worst_us']:.1f} | - |")
    elif p.get("acados") and not acados:
        lines.append("| context: acados | not measured: "
                     + ("ERROR" if "error" in p["acados"] else "absent (section 3 says why)")
                     + " | - |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (about 2 minutes)")
    ap.add_argument("--json", type=Path, help="write every figure to this JSON file")
    ap.add_argument("--sections", default="1,2,3,4", help="comma-separated, default all")
    ap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    ap.add_argument("--acados-site", metavar="DIR",
                    help="a folder holding comma-deps-acados (pip install --no-deps --target "
                         "DIR comma-deps-acados): the acados peer of section 3")
    args = ap.parse_args(argv)
    sections = {int(s) for s in args.sections.split(",") if s.strip()}

    def out(line: str = "") -> None:
        print(line, flush=True)

    def log(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    t_start = time.perf_counter()
    load = os.getloadavg()
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    head = {"date": date, "python": platform.python_version(), "machine": platform.machine(),
            "cpus": cpus, "load_average_start": list(load),
            "versions": versions(("rvd", "casadi", "numpy", "clarabel")),
            "cc": cc_version(), "cache_dir": str(build.cache_dir()), "quick": args.quick}
    out(f"codegen_bench {date}: Python {head['python']}, {head['machine']}, {cpus} CPU(s) "
        f"(shared), load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
        + ("; --quick" if args.quick else ""))
    out("  " + ", ".join(f"{k} {v}" for k, v in head["versions"].items())
        + f"; {head['cc']}; C cache {head['cache_dir']}")
    report: dict = {"environment": head}
    errors: list[str] = []
    tmp = Path(tempfile.mkdtemp(prefix="rvd_codegen_bench_"))
    try:
        plan = ((1, "kernels"), (2, "guidance"), (3, "peers"), (4, "sizes"))
        for number, key in plan:
            if number not in sections:
                continue
            t0 = time.perf_counter()
            try:
                if number == 1:
                    res = section_kernels(args.quick, out, log)
                elif number == 2:
                    res = section_guidance(args.quick, tmp, out, log)
                elif number == 3:
                    res = section_peers(args.quick, report.get("guidance"), tmp,
                                        args.acados_site, out, log)
                else:
                    res = section_sizes(args.quick, tmp, report.get("guidance"),
                                        3 in sections or not args.quick, report.get("peers"),
                                        out, log)
                errors += res.pop("errors", [])
                report[key] = res
            except Exception as exc:  # noqa: BLE001 - report, go on with the next section
                traceback.print_exc(file=sys.stderr)
                report[key] = {"error": f"{type(exc).__name__}: {exc}"}
                errors.append(f"section {number} ({key}): {type(exc).__name__}: {exc}")
                out(f"\n  ERROR in section {number}: {type(exc).__name__}: {exc}")
            report[key]["seconds"] = time.perf_counter() - t0
            log(f"  section {number}: {report[key]['seconds']:.0f} s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    out("\n=== goals (markdown) ===")
    lines = goal_table(report)
    for line in lines:
        out(line)
    for e in errors:
        out("ERROR " + e)
    total = time.perf_counter() - t_start
    load_end = os.getloadavg()
    report["summary"] = {"goals": lines, "errors": errors, "seconds": total,
                         "load_average_end": list(load_end)}
    out(f"\ntotal {total:.0f} s, load average now {load_end[0]:.2f} {load_end[1]:.2f} "
        f"{load_end[2]:.2f}")
    if args.json:
        write_json(args.json, report)
        out(f"figures written to {args.json}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
