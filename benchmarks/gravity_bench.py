"""Time per evaluation of gravity acceleration + Px: CasADi Function against plain numpy.

For each field (J2 and EGM96 8x8; 4x4 and 12x12 as context) one evaluation is the acceleration
``g_ecef`` and its Jacobian ``px_ecef`` at one position. Peers, all in the same run:

* ``rvd.gravity`` ``px_function()`` (SX Function, one call gives both outputs): called from
  Python on a numpy (3,) array, Python call overhead included (outputs left as DM); batched with
  ``f.map(N, "serial")`` and ``f.map(N, "thread", 2)`` on N points, reported per point;
* the same Function generated to C (``f.generate()``, ``gcc -O2 -shared``, ``ca.external``),
  single call and mapped -- only when gcc is on PATH; built in a temporary directory;
* the checked numpy-facing wrappers ``field.acceleration(r)`` + ``field.px_ecef(r)`` (context:
  two Function calls plus input validation, so g is computed twice);
* plain numpy, :mod:`rvd.gravity_numpy`: J2 analytic (``j2_acceleration`` +
  ``j2_px_henderson``); harmonic fields by Montenbruck-Gill explicit sums with Px by central
  differences (1 + 6 acceleration calls);
* J2 only: a vectorized numpy J2 over the N points, written in this file (:func:`j2_batch`).

Every peer is first checked against the CasADi SX result (max relative difference, inf-norm
per point) so that the rows compare equal work. Times are per evaluation, min and median over
repeats, with ``time.perf_counter`` and the garbage collector off during a repeat (as timeit
does). The machine is shared, so the min is the figure to read; ratios are min / fastest min.
This is a measurement, never a timed assertion.

    python benchmarks/gravity_bench.py [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from rvd import gravity, gravity_numpy

#: (label, load_field arguments)
FIELDS = (
    ("J2", ("j2",)),
    ("EGM96 4x4", ("egm96", 4, 4)),
    ("EGM96 8x8", ("egm96", 8, 8)),
    ("EGM96 12x12", ("egm96", 12, 12)),
)
N_BATCH = 1000
THREADS = 2
#: --quick generates C only up to this degree (gcc -O2 takes several seconds on 12x12).
QUICK_C_MAX_DEGREE = 8


# --------------------------------------------------------------------------------------------
# Vectorized numpy peer (J2)
# --------------------------------------------------------------------------------------------


def j2_batch(r: np.ndarray, mu: float, j2: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Vectorized point-mass + J2 acceleration and Px over ``r`` of shape (N, 3).

    Gradient and Hessian of :math:`U = \mu/R + k(R^{-3} - 3z^2R^{-5})`, :math:`k = \mu J_2
    R_E^2/2` (the field of Henderson (B.6)-(B.8)), derived by hand here:

    .. math::
        G = s\,r - 6kzR^{-5}e_z,\quad s = -\mu R^{-3} - 3kR^{-5} + 15kz^2R^{-7},

        P_x = sI + q\,rr^T + 30kzR^{-7}(re_z^T + e_zr^T) - 6kR^{-5}e_ze_z^T,\quad
        q = 3\mu R^{-5} + 15kR^{-7} - 105kz^2R^{-9}.

    Returns ``g`` (N, 3) and ``px`` (N, 3, 3).
    """
    z = r[:, 2]
    inv_r2 = 1.0 / np.einsum("ni,ni->n", r, r)
    inv_r3 = inv_r2 * np.sqrt(inv_r2)
    inv_r5 = inv_r3 * inv_r2
    inv_r7 = inv_r5 * inv_r2
    k = 0.5 * mu * j2 * radius**2
    kz2 = k * z * z
    s = -mu * inv_r3 - 3.0 * k * inv_r5 + 15.0 * kz2 * inv_r7
    q = 3.0 * mu * inv_r5 + 15.0 * k * inv_r7 - 105.0 * kz2 * inv_r7 * inv_r2
    g = s[:, None] * r
    g[:, 2] -= 6.0 * k * z * inv_r5
    px = q[:, None, None] * r[:, :, None] * r[:, None, :]
    idx = np.arange(3)
    px[:, idx, idx] += s[:, None]
    t = (30.0 * k * z * inv_r7)[:, None] * r
    px[:, :, 2] += t
    px[:, 2, :] += t
    px[:, 2, 2] -= 6.0 * k * inv_r5
    return g, px


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------


@dataclass
class Peer:
    label: str
    run: Callable[[], object]  # the timed call
    evals: int  # evaluations (points) per call
    check: Callable[[], tuple[np.ndarray, np.ndarray]]  # -> g (K, 3), px (K, 3, 3)
    note: str = ""
    min_us: float = float("nan")
    median_us: float = float("nan")
    diff_g: float = float("nan")
    diff_px: float = float("nan")
    n_checked: int = 0


def calibrate(fn: Callable[[], object], target_s: float) -> int:
    """Calls of ``fn`` per repeat so that one repeat lasts about ``target_s`` (after warm-up)."""
    fn()  # warm-up
    single = []
    for _ in range(3):
        t0 = time.perf_counter()
        fn()
        single.append(time.perf_counter() - t0)
    return max(1, int(target_s / max(min(single), 1e-9)))


def one_repeat(fn: Callable[[], object], number: int) -> float:
    """Seconds for ``number`` calls of ``fn``, garbage collector off (as timeit does)."""
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        return time.perf_counter() - t0
    finally:
        if gc_was_enabled:
            gc.enable()


def time_peers(peers: list[Peer], repeats: int, target_s: float) -> None:
    """Fill ``min_us``/``median_us``; repeats are interleaved across the peers (round robin, in
    a shuffled order each round) so that a slow spell of the shared machine, or a neighbour's
    after-effect, hits every peer rather than one."""
    numbers = [calibrate(p.run, target_s) for p in peers]
    per_eval: list[list[float]] = [[] for _ in peers]
    rng = np.random.default_rng(0)
    for _ in range(repeats):
        for i in rng.permutation(len(peers)):
            per_eval[i].append(one_repeat(peers[i].run, numbers[i]) / numbers[i] / peers[i].evals)
    for p, out in zip(peers, per_eval, strict=True):
        p.min_us, p.median_us = min(out) * 1e6, statistics.median(out) * 1e6


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    """max over points of max|a - b| / max|b| (a, b of shape (K, ...), b the reference)."""
    a = a.reshape(a.shape[0], -1)
    b = b.reshape(b.shape[0], -1)
    return float(np.max(np.max(np.abs(a - b), axis=1) / np.max(np.abs(b), axis=1)))


def stack_points(fn: Callable, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-point evaluation ``fn(r) -> (g, px)`` over ``points`` (K, 3), stacked."""
    gs, pxs = [], []
    for r in points:
        g, px = fn(r)
        gs.append(np.asarray(g, dtype=float).reshape(3))
        pxs.append(np.asarray(px, dtype=float).reshape(3, 3))
    return np.array(gs), np.array(pxs)


def from_map(out, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Outputs of a mapped px Function (g 3xN, px 3x3N) as g (N, 3), px (N, 3, 3)."""
    g = np.asarray(out[0]).T
    px = np.asarray(out[1]).reshape(3, n, 3).transpose(1, 0, 2)
    return g, px


def sample_points(n: int, seed: int = 20240611) -> np.ndarray:
    """(n, 3) ECEF positions, altitudes 200-1000 km, directions uniform; row 0 is fixed."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    pts = u * rng.uniform(6578e3, 7378e3, size=(n, 1))
    lat, lon = np.radians(40.0), np.radians(30.0)  # 500 km above 40 N, 30 E
    pts[0] = 6878e3 * np.array([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon),
                                np.sin(lat)])
    return pts


def build_time(args: tuple, repeats: int) -> tuple[float, float]:
    """(min, median) seconds of the first ``px_function()`` call on a freshly loaded field."""
    times = []
    for _ in range(repeats):
        field = gravity.load_field(*args)
        t0 = time.perf_counter()
        field.px_function()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def compile_c(f: ca.Function, workdir: Path) -> tuple[ca.Function, float, float]:
    """``f.generate()`` + ``gcc -O2 -shared`` in ``workdir``; (external, t_generate, t_gcc)."""
    name = f.name()
    with contextlib.chdir(workdir):
        t0 = time.perf_counter()
        f.generate(f"{name}.c")
        t1 = time.perf_counter()
        subprocess.run(["gcc", "-O2", "-shared", "-fPIC", "-o", f"{name}.so", f"{name}.c",
                        "-lm"], check=True, capture_output=True)
        t2 = time.perf_counter()
    return ca.external(name, str(workdir / f"{name}.so")), t1 - t0, t2 - t1


def gcc_version() -> str:
    out = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=False)
    return out.stdout.splitlines()[0] if out.stdout else "gcc (version unknown)"


# --------------------------------------------------------------------------------------------
# One field
# --------------------------------------------------------------------------------------------


def bench_field(label: str, args: tuple, *, points: np.ndarray, n_check: int, repeats: int,
                target_s: float, build_repeats: int, workdir: Path, c_skip: str) -> dict:
    n = points.shape[0]
    r0 = points[0].copy()
    batch_cm = np.ascontiguousarray(points.T)  # (3, N) for CasADi
    batch_rm = np.ascontiguousarray(points)  # (N, 3) for numpy

    b_min, b_med = build_time(args, build_repeats)
    field = gravity.load_field(*args)
    f = field.px_function()
    print(f"\n== {label}: field {field.name!r}, degree {field.degree}, order {field.order} ==")
    print(f"CasADi px_function() build (first call, fresh field): min {b_min * 1e3:.1f} ms, "
          f"median {b_med * 1e3:.1f} ms over {build_repeats}; SX n_instructions "
          f"{f.n_instructions()}")

    # Reference: the SX Function mapped over all points.
    f_serial = f.map(n, "serial")
    g_ref, px_ref = from_map(f_serial(batch_cm), n)
    pts_k = points[:n_check]

    def per_point_check(fn):
        return lambda: stack_points(fn, pts_k)

    peers = [
        Peer("casadi SX f(r), Python call", lambda: f(r0), 1, per_point_check(f)),
        Peer(f"casadi SX map serial, N={n}", lambda: f_serial(batch_cm), n,
             lambda: from_map(f_serial(batch_cm), n)),
    ]
    f_thread = f.map(n, "thread", THREADS)
    peers.append(Peer(f"casadi SX map thread({THREADS}), N={n}", lambda: f_thread(batch_cm), n,
                      lambda: from_map(f_thread(batch_cm), n)))

    c_note = c_skip
    if not c_skip:
        ext, t_gen, t_gcc = compile_c(f, workdir)
        c_note = f"C: f.generate() {t_gen * 1e3:.0f} ms, gcc -O2 -shared {t_gcc:.2f} s"
        e_serial = ext.map(n, "serial")
        e_thread = ext.map(n, "thread", THREADS)
        peers += [
            Peer("C (gcc -O2) external f(r), Python call", lambda: ext(r0), 1,
                 per_point_check(ext)),
            Peer(f"C (gcc -O2) map serial, N={n}", lambda: e_serial(batch_cm), n,
                 lambda: from_map(e_serial(batch_cm), n)),
            Peer(f"C (gcc -O2) map thread({THREADS}), N={n}", lambda: e_thread(batch_cm), n,
                 lambda: from_map(e_thread(batch_cm), n)),
        ]
    print(c_note)

    peers.append(Peer("checked wrappers acceleration()+px_ecef()",
                      lambda: (field.acceleration(r0), field.px_ecef(r0)), 1,
                      per_point_check(lambda r: (field.acceleration(r), field.px_ecef(r))),
                      note="context: 2 calls + validation"))

    if field.kind == "j2":
        mu, j2, re = field.mu, field.j2, field.radius

        def np_j2(r):
            return (gravity_numpy.j2_acceleration(r, mu, j2, re),
                    gravity_numpy.j2_px_henderson(r, mu, j2, re))

        peers.append(Peer("numpy J2 analytic (Henderson C.3-C.11)", lambda: np_j2(r0), 1,
                          per_point_check(np_j2)))
        peers.append(Peer(f"numpy vectorized J2, N={n} (this file)",
                          lambda: j2_batch(batch_rm, mu, j2, re), n,
                          lambda: j2_batch(batch_rm, mu, j2, re)))
    else:
        hf = gravity_numpy.HarmonicField(field.mu, field.radius, field.C, field.S, field.degree,
                                         field.order)

        def np_mg(r):
            return hf.acceleration(r), hf.px(r)

        peers.append(Peer("numpy M-G sums + central-diff Px", lambda: np_mg(r0), 1,
                          per_point_check(np_mg), note="1 + 6 acceleration calls"))

    for p in peers:
        g, px = p.check()
        k = g.shape[0]
        p.diff_g, p.diff_px, p.n_checked = rel_diff(g, g_ref[:k]), rel_diff(px, px_ref[:k]), k
    time_peers(peers, repeats, target_s)

    fastest = min(p.min_us for p in peers)
    width = max(len(p.label) for p in peers)
    print(f"{'method':<{width}}  {'min us':>9}  {'median us':>9}  {'x fastest':>9}  "
          f"{'rdiff g':>8}  {'rdiff Px':>8}  {'pts':>5}  note")
    for p in peers:
        print(f"{p.label:<{width}}  {p.min_us:9.3f}  {p.median_us:9.3f}  "
              f"{p.min_us / fastest:9.1f}  {p.diff_g:8.1e}  {p.diff_px:8.1e}  {p.n_checked:5d}  "
              f"{p.note}")
    return {"label": label, "peers": {p.label.split(",")[0]: p.min_us for p in peers}}


# --------------------------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="fewer and shorter repeats (finishes in well under 15 s)")
    opts = parser.parse_args(argv)
    repeats, target_s, build_repeats, n_check = (3, 0.01, 2, 10) if opts.quick else \
        (25, 0.04, 5, 50)

    t_start = time.perf_counter()
    have_gcc = shutil.which("gcc") is not None
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print("rvd gravity benchmark: acceleration + Px per evaluation (one evaluation = g and "
          "dG/dX at one point)")
    print(f"python {platform.python_version()}, casadi {ca.__version__}, numpy {np.__version__}, "
          f"{gcc_version() if have_gcc else 'no gcc'}; {platform.machine()}, {cpus} CPU(s) "
          f"usable, load average {os.getloadavg()[0]:.2f}")
    mode = "quick" if opts.quick else "full"
    print(f"mode: {mode}; {repeats} repeats of ~{target_s * 1e3:.0f} ms per method, interleaved "
          "across the methods of a field, gc off while timing.")
    print("Shared machine (another process may run): 'min us' = min over repeats is the "
          "figure to read, 'median us' shows the spread;")
    print("'x fastest' = min / fastest min in the table. rdiff = max relative difference "
          "(inf-norm per point) against the CasADi SX")
    print(f"map result over 'pts' points (single-call peers: the first {n_check}). CasADi "
          "outputs are left as DM (no numpy conversion).")

    points = sample_points(N_BATCH)
    results = []
    with tempfile.TemporaryDirectory(prefix="rvd_gravity_bench_") as tmp:
        for label, args in FIELDS:
            degree = args[1] if len(args) > 1 else 2
            if not have_gcc:
                c_skip = "gcc not on PATH: C rows skipped"
            elif opts.quick and degree > QUICK_C_MAX_DEGREE:
                c_skip = (f"--quick: C rows skipped above degree {QUICK_C_MAX_DEGREE} "
                          "(gcc -O2 takes several seconds here)")
            else:
                c_skip = ""
            results.append(bench_field(label, args, points=points, n_check=n_check,
                                       repeats=repeats, target_s=target_s,
                                       build_repeats=build_repeats, workdir=Path(tmp),
                                       c_skip=c_skip))

    print("\n== summary: min us per evaluation ==")
    cols = [("casadi SX f(r)", "SX f(r)"), ("casadi SX map serial", "SX map"),
            ("C (gcc -O2) map serial", "C map"), ("numpy", "numpy 1pt")]
    print(f"{'field':<12} " + " ".join(f"{c:>9}" for _, c in cols)
          + f"  {'numpy/SX f(r)':>13}  {'numpy/SX map':>12}  {'numpy/C map':>11}")
    for res in results:
        peers = res["peers"]
        numpy_1pt = next(v for k, v in peers.items() if k.startswith("numpy") and
                         "vectorized" not in k)
        vals = [peers.get(k, float("nan")) if k != "numpy" else numpy_1pt for k, _ in cols]
        sx_call, sx_map, c_map = vals[0], vals[1], vals[2]
        print(f"{res['label']:<12} " + " ".join(f"{v:9.3f}" for v in vals)
              + f"  {numpy_1pt / sx_call:13.1f}  {numpy_1pt / sx_map:12.1f}  "
                f"{numpy_1pt / c_map:11.1f}")
    print(f"\ntotal run time {time.perf_counter() - t_start:.1f} s; load average at end "
          f"{os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
