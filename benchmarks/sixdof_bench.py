"""RKG steps per second of the two-vehicle 6-DOF model, and the wall time of a docking run.

The model is :func:`rvd.dynamics.sixdof.sixdof_rkg_step_function` with J2 gravity
(``load_field("j2")``) and the shipped exponential atmosphere (``default_table()``): one
Runge-Kutta-Gill step of the 33 states (Henderson's 26 two-vehicle states, the geodesic
point's 6 inertial states, the Greenwich angle), both quaternions renormalized after the step.
The representative case: chaser and target 30 m apart near the LVLH origin, random unit
quaternions, rates of ~0.5 deg/s, non-zero forces and torques, the geodesic point on a 400 km
circular orbit (51.6 deg), Greenwich angle 1.2 rad, the shipped vehicles' mass, inertia,
C_D S and centre of pressure (drag on), h = 0.02 s (50 Hz).

Section 1, **agreement**. A plain numpy implementation of the same equations, written in this
file (:class:`NumpySixDof`: J2 in ECEF with the Greenwich rotation and its gradient; the LVLH
frame of the geodesic point with omega_o and its analytic rate, the jerk P_x v + omega_E dG/dtheta
included; the exact difference form of the relative motion; drag in the co-rotating atmosphere
with the exponential table; gravity-gradient and aerodynamic torques; Euler's equations;
quaternion kinematics with the norm-keeping term; Gill's tableau; renormalization) is checked
against the CasADi step over 100 steps (max over steps and state blocks of the block's
inf-norm difference over the block's largest magnitude; tolerance :data:`AGREE_REL`), and
its xdot against ``sixdof_function``. The timings are compared only when it agrees (else the
run exits 1). The sensitivity lines show what dropping one term changes on the same measure:
the check sees every term.

Section 2, **steps per second**, peers side by side (repeats interleaved round robin in a
shuffled order, garbage collector off while timing; min and median per step over repeats):

* CasADi Function (virtual machine), one step per Python call: DM in/out; numpy in/out
  (``f(x, u, p, h).full()``); the ``Function.buffer()`` API (no conversion, no allocation);
* ``step.mapaccum(N)``: one call for N steps, trajectory 33 x N back as numpy;
* generated C, :func:`rvd.codegen.build.compiled` (``cc -O1``, cached on disk under
  ``$RVD_CACHE_DIR`` or ``~/.cache/rvd/c``): the single step called one at a time (DM,
  numpy, buffer), the compiled ``mapaccum(N)`` Function (one C loop), and as context the
  CasADi ``mapaccum`` of the compiled step (the VM loops, each step in C);
* the numpy step of section 1, one step per call.

Each CasADi/C peer's trajectory is compared with the CasADi one-step trajectory (rdiff column).
Compile times are reported separately (the first time a Function is compiled; later runs load
the cached library in milliseconds: the table says which). CasADi's ``integrator`` is not a
peer: its fixed-step ``rk`` plugin is RK4 without renormalization (other equations) and
CVODES is variable-step.

Section 3, **a whole docking run**: ``rvd.docking.simulate.simulate`` on
``models/scenarios/lvlh_hold.toml`` with ``time_limit_s = 1000`` and the chaser's port started
at [150, 0.5, 0.5] m (the gates hold it to 0.1 m/s: it cannot dock before 1000 s; checked:
status "timeout", the record ending at 1000 s), with ``engine="casadi"`` then ``engine="c"``.
10 Hz control, 50 Hz RKG: 10,000 periods, 50,000 steps. First call in this process (builds the
SX graph of the period Function, and for C generates, compiles or loads the library) against
later calls (the Functions are cached per structure); a later call is split into its
per-call setup (each piece timed alone), the chunk calls (``mapaccum`` of 50 periods, as
``simulate`` makes them; timed alone) and the rest (the Python checks per period and the
result: a residual). As context, the period Function alone (``Function.buffer``, no
conversion) and the same chunk calls with the inputs as DM (``p`` and ``p_loop`` converted and
repeated to the chunk's 50 columns once): what the flying could cost. The two engines' final
states are compared. Goal: 1000 s of flight in < 0.5 s of wall time, a later call, build
shown apart.

This is a measurement, never a timed assertion.

    .venv/bin/python benchmarks/sixdof_bench.py [--quick] [--json OUT] [--blas-threads N]
        [--cold-cache] [--sections 1,2,3]

``--quick``: N = 1000 instead of 5000, fewer and shorter repeats, one later docking call per
engine. ``--cold-cache``: compile into a fresh temporary ``RVD_CACHE_DIR`` (every compile
time measured; the first docking call with C then compiles the period Function, ~10-20 s).
``--blas-threads N`` restarts the script with ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS =
MKL_NUM_THREADS = N``. Exit status 0 when every figure was measured; 1 when a section raised,
the numpy step disagrees with CasADi, or the docking run did not fly the full 1000 s.
"""

from __future__ import annotations

import argparse
import bisect
import dataclasses
import datetime
import gc
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from decimal import Decimal, localcontext
from pathlib import Path

import casadi as ca
import numpy as np
from _common import buffered, cc_version, git_state, versions, write_json

from rvd import gravity, orbit
from rvd.codegen import build
from rvd.constants import OMEGA_EARTH
from rvd.docking import guidance, vehicles
from rvd.docking import scenario as scenario_mod
from rvd.docking import simulate as dsim
from rvd.dynamics import atmosphere, sixdof

ROOT = Path(__file__).resolve().parents[1]

BLAS_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: integration step [s] (50 Hz)
H_STEP = 0.02
#: steps of the numpy agreement check and its tolerance (relative, per state block)
N_AGREE = 100
AGREE_REL = 1e-9
#: mapaccum length
N_FULL, N_QUICK = 5000, 1000
#: docking run
SCENARIO = ROOT / "models" / "scenarios" / "lvlh_hold.toml"
FLIGHT_S = 1000.0
START_PORT_POSITION_M = (150.0, 0.5, 0.5)
GOAL_WALL_S = 0.5
#: steps in one 1000 s flight at 50 Hz (the integration part of the goal)
FLIGHT_STEPS = 50_000


# --------------------------------------------------------------------------------------------
# Plain numpy implementation of the same equations
# --------------------------------------------------------------------------------------------


def gill_tableau() -> tuple[tuple[tuple[float, ...], ...], tuple[float, ...]]:
    """Gill's (1951) coefficients ``(a rows, b)``, each the double nearest its exact value
    (40-digit decimal arithmetic, rounded once)."""
    with localcontext() as ctx:
        ctx.prec = 40
        s2 = Decimal(2).sqrt()
        a31, a32 = float((s2 - 1) / 2), float((2 - s2) / 2)
        a42, a43 = float(-s2 / 2), float((2 + s2) / 2)
        b2, b3 = float((2 - s2) / 6), float((2 + s2) / 6)
    return ((), (0.5,), (a31, a32), (0.0, a42, a43)), (1.0 / 6.0, b2, b3, 1.0 / 6.0)


def _cross(a, b):
    return np.array((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]))


def _norm(v) -> float:
    return math.sqrt(v @ v)


def _dcm(q):
    """Body -> ECI matrix of a unit Hamilton quaternion (scalar first)."""
    q0, q1, q2, q3 = q
    return np.array((
        (1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)),
        (2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)),
        (2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2))))


class NumpySixDof:
    r"""The two-vehicle 6-DOF set and its RKG step in plain numpy (independent of rvd's code).

    State, control and parameter layout as :mod:`rvd.dynamics.sixdof`. Per evaluation:

    * Greenwich rotation :math:`R = R_3(\theta)`, J2 gravity in ECEF
      :math:`G = -\mu R^{-3}((1+\phi_{xy})x, (1+\phi_{xy})y, (1+\phi_z)z)`, in ECI
      :math:`R^TG(Rr)`; at the geodesic point also :math:`P_x = R^TP_{ecef}R` (gradient of
      :math:`U = \mu/r + k(r^{-3} - 3z^2r^{-5})`, :math:`k = \mu J_2R_E^2/2`) and
      :math:`\partial G/\partial\theta = R'^TG + R^TP_{ecef}R'r`;
    * LVLH of the geodesic point: :math:`\hat z = -r/|r|`, :math:`\hat y = -h/|h|`,
      :math:`\hat x = \hat y\times\hat z`; :math:`\omega_o = (0, -|h|/r^2, -r\sigma/|h|^2)`,
      :math:`\sigma = G\cdot h`; :math:`\dot\omega_o` by differentiating along
      :math:`(\dot r, \dot v, \dot G) = (v, G, P_xv + \omega_E\,\partial G/\partial\theta)`;
    * each vehicle: :math:`X_n = X_o + a_o\bar X`, :math:`V_n = V_o + a_o(\dot{\bar X} +
      \omega_o\times\bar X)`; drag :math:`-\tfrac12\rho C_DS|V_{rel}|V_{rel}`,
      :math:`V_{rel} = V_n - \omega_E\hat z\times X_n`, :math:`\rho` of the exponential table
      at :math:`|X_n| - R_E`; :math:`\ddot{\bar X} = a_o^T(G_n - G_o) + (b_n f + a_o^TF_D)/m -
      \omega_o\times(\omega_o\times\bar X) - \dot\omega_o\times\bar X - 2\omega_o\times
      \dot{\bar X}`; torque :math:`n + 3\mu R^{-5}r_b\times Ir_b + r_{cp}\times a_n^TF_D`,
      :math:`r_b = a_n^TX_n`, :math:`a_n = R(q/|q|)`; :math:`\dot\omega = I^{-1}(N -
      \omega\times I\omega)`; :math:`\dot q = \tfrac12 q\otimes(0,\omega) + k_q(1 - q\cdot q)q`;
    * Gill's tableau, then :math:`q_n \leftarrow q_n/|q_n|`.

    The keyword switches drop one term each (for the sensitivity lines of the check only).
    """

    def __init__(self, mu, j2, radius, omega_earth, quat_gain, table, reference_radius=None,
                 *, drag=True, j2_term=True, gravity_gradient=True, jerk=True):
        self.mu = float(mu)
        self.c_j2 = 1.5 * float(j2) * float(radius) ** 2 if j2_term else 0.0
        self.k_j2 = 0.5 * float(mu) * float(j2) * float(radius) ** 2 if j2_term else 0.0
        self.omega_earth = float(omega_earth)
        self.quat_gain = float(quat_gain)
        self.ref_radius = float(radius if reference_radius is None else reference_radius)
        self.h0 = [float(v) for v in table.base_altitude_m]
        self.log_rho0 = [math.log(float(v)) for v in table.density_kg_m3]
        self.scale = [float(v) for v in table.scale_height_m]
        self.drag = drag
        self.gg = gravity_gradient
        self.jerk = jerk
        (_, self.a2, self.a3, self.a4), self.b = gill_tableau()

    # --- pieces ---------------------------------------------------------------------------
    def density(self, altitude: float) -> float:
        i = max(bisect.bisect_right(self.h0, altitude) - 1, 0)
        return math.exp(self.log_rho0[i] - (altitude - self.h0[i]) / self.scale[i])

    def g_ecef(self, r):
        x, y, z = r
        rr = r @ r
        big_r = math.sqrt(rr)
        c = self.c_j2 / rr
        zz = z * z / rr
        pxy = c * (1 - 5 * zz)
        pz = c * (3 - 5 * zz)
        return (-self.mu / big_r**3) * np.array(((1 + pxy) * x, (1 + pxy) * y, (1 + pz) * z))

    def px_ecef(self, r):
        z = r[2]
        inv_r2 = 1.0 / (r @ r)
        inv_r3 = inv_r2 * math.sqrt(inv_r2)
        inv_r5 = inv_r3 * inv_r2
        inv_r7 = inv_r5 * inv_r2
        k, mu = self.k_j2, self.mu
        kz2 = k * z * z
        s = -mu * inv_r3 - 3.0 * k * inv_r5 + 15.0 * kz2 * inv_r7
        q = 3.0 * mu * inv_r5 + 15.0 * k * inv_r7 - 105.0 * kz2 * inv_r7 * inv_r2
        P = q * np.outer(r, r)
        P[0, 0] += s
        P[1, 1] += s
        P[2, 2] += s - 6.0 * k * inv_r5
        t = (30.0 * k * z * inv_r7) * r
        P[:, 2] += t
        P[2, :] += t
        return P

    # --- the model ------------------------------------------------------------------------
    def xdot(self, x, u, prm):
        """prm: :meth:`unpack` of the parameter vector."""
        mu, w_e = self.mu, self.omega_earth
        theta = x[32]
        r_o, v_o = x[26:29], x[29:32]
        c, s = math.cos(theta), math.sin(theta)
        R = np.array(((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0)))
        dR = np.array(((-s, c, 0.0), (-c, -s, 0.0), (0.0, 0.0, 0.0)))
        r_oe = R @ r_o
        g_oe = self.g_ecef(r_oe)
        g_o = R.T @ g_oe
        # LVLH of the geodesic point
        rn = _norm(r_o)
        hv = _cross(r_o, v_o)
        hn = _norm(hv)
        z_hat = -r_o / rn
        y_hat = -hv / hn
        C = np.column_stack((_cross(y_hat, z_hat), y_hat, z_hat))
        CT = C.T
        sigma = g_o @ hv
        w = np.array((0.0, -hn / rn**2, -rn * sigma / hn**2))
        rdot = (r_o @ v_o) / rn
        hvdot = _cross(r_o, g_o)
        hdot = (hv @ hvdot) / hn
        if self.jerk:
            P_e = self.px_ecef(r_oe)
            P = R.T @ P_e @ R
            dg_dtheta = dR.T @ g_oe + R.T @ (P_e @ (dR @ r_o))
            jerk = P @ v_o + w_e * dg_dtheta
        else:
            jerk = np.zeros(3)
        sigma_dot = jerk @ hv + g_o @ hvdot
        wd = np.array((0.0, -hdot / rn**2 + 2.0 * hn * rdot / rn**3,
                       -(rdot * sigma / hn**2 + rn * sigma_dot / hn**2
                         - 2.0 * rn * sigma * hdot / hn**3)))
        out = np.empty(33)
        for o, uo, (mass, inertia, inertia_inv, cd_area, r_cp) in ((0, 0, prm[0]),
                                                                  (13, 6, prm[1])):
            r_on, v_on = x[o:o + 3], x[o + 3:o + 6]
            q, wb = x[o + 6:o + 10], x[o + 10:o + 13]
            f_b, n_b = u[uo:uo + 3], u[uo + 3:uo + 6]
            w_x_r = _cross(w, r_on)
            r_n = r_o + C @ r_on
            v_n = v_o + C @ (v_on + w_x_r)
            g_n = R.T @ self.g_ecef(R @ r_n)
            A = _dcm(q / _norm(q))
            if self.drag:
                rho = self.density(_norm(r_n) - self.ref_radius)
                v_air = v_n - w_e * np.array((-r_n[1], r_n[0], 0.0))
                f_d = (-0.5 * rho * cd_area * _norm(v_air)) * v_air
            else:
                f_d = np.zeros(3)
            accel = (CT @ (A @ f_b) + CT @ f_d) / mass
            out[o:o + 3] = v_on
            out[o + 3:o + 6] = (CT @ (g_n - g_o) + accel - _cross(w, w_x_r) - _cross(wd, r_on)
                                - 2.0 * _cross(w, v_on))
            f_db = A.T @ f_d
            torque = n_b + _cross(r_cp, f_db)
            if self.gg:
                r_b = A.T @ r_n
                torque = torque + (3.0 * mu / _norm(r_b) ** 5) * _cross(r_b, inertia @ r_b)
            q0 = q[0]
            qv = q[1:4]
            out[o + 6] = -0.5 * (qv @ wb)
            out[o + 7:o + 10] = 0.5 * (q0 * wb + _cross(qv, wb))
            out[o + 6:o + 10] += self.quat_gain * (1.0 - q @ q) * q
            out[o + 10:o + 13] = inertia_inv @ (torque - _cross(wb, inertia @ wb))
        out[26:29] = v_o
        out[29:32] = g_o
        out[32] = w_e
        return out

    @staticmethod
    def unpack(p):
        """Per vehicle (mass, inertia 3x3, its inverse, C_D S, r_cp) from the 28 parameters."""
        out = []
        for o in (0, 14):
            inertia = np.asarray(p[o + 1:o + 10], float).reshape(3, 3, order="F")
            out.append((float(p[o]), inertia, np.linalg.inv(inertia), float(p[o + 10]),
                        np.asarray(p[o + 11:o + 14], float)))
        return out

    def step(self, x, u, p, h):
        """One RKG step from ``x`` (33,), quaternions renormalized."""
        prm = self.unpack(p)
        f = self.xdot
        k1 = f(x, u, prm)
        k2 = f(x + h * (self.a2[0] * k1), u, prm)
        k3 = f(x + h * (self.a3[0] * k1 + self.a3[1] * k2), u, prm)
        k4 = f(x + h * (self.a4[1] * k2 + self.a4[2] * k3), u, prm)
        b = self.b
        xf = x + h * (b[0] * k1 + b[1] * k2 + b[2] * k3 + b[3] * k4)
        for o in (6, 19):
            xf[o:o + 4] /= _norm(xf[o:o + 4])
        return xf


# --------------------------------------------------------------------------------------------
# The representative case
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Case:
    field: object
    table: object
    x0: np.ndarray
    u: np.ndarray
    p: np.ndarray
    h: float
    step: ca.Function


def representative_case() -> Case:
    field = gravity.load_field("j2")
    table = atmosphere.default_table()
    rng = np.random.default_rng(20261215)
    x_o = orbit.state_from_elements(field.radius + 400e3, 0.0, math.radians(51.6), 0.7, 0.0,
                                    0.3, field.mu)

    def unit_quaternion():
        q = rng.normal(size=4)
        return q / np.linalg.norm(q)

    x0 = sixdof.initial_state({
        "r_o1_lvlh": [25.0, 0.8, -0.6], "v_o1_lvlh": [-0.05, 0.002, 0.001],
        "q_eci_from_body1": unit_quaternion(), "omega_body1": rng.normal(scale=0.01, size=3),
        "r_o2_lvlh": [-5.0, 0.2, 0.1], "v_o2_lvlh": [0.001, 0.0, -0.0005],
        "q_eci_from_body2": unit_quaternion(), "omega_body2": rng.normal(scale=0.005, size=3),
        "r_o_eci": x_o[0:3], "v_o_eci": x_o[3:6], "greenwich_angle": 1.2})
    chaser, target = vehicles.load_vehicle("chaser"), vehicles.load_vehicle("target")
    values = {}
    for n, v in ((1, chaser), (2, target)):
        values.update({f"mass_{n}": v.mass_kg, f"inertia_{n}": v.inertia_kg_m2,
                       f"cd_area_{n}": v.cd_area_m2, f"r_cp_{n}": v.center_of_pressure_m})
    p = sixdof.parameter_vector(values)
    u = sixdof.control_vector({"f_body1": [10.0, -4.0, 3.0], "n_body1": [2.0, -1.0, 0.5],
                               "f_body2": [0.0, 0.0, 0.0], "n_body2": [0.5, 0.2, -0.3]})
    return Case(field, table, x0, u, p, H_STEP,
                sixdof.sixdof_rkg_step_function(field, table))


def numpy_model(case: Case, **switches) -> NumpySixDof:
    return NumpySixDof(case.field.mu, case.field.j2, case.field.radius, OMEGA_EARTH,
                       sixdof.DEFAULT_QUAT_NORM_GAIN, case.table, **switches)


def casadi_trajectory(case: Case, n: int) -> np.ndarray:
    """(n, 33): the CasADi step (VM, DM in/out) n times from x0; the reference."""
    out = np.empty((n, sixdof.NX))
    x = ca.DM(case.x0)
    u, p, h = ca.DM(case.u), ca.DM(case.p), ca.DM(case.h)
    for k in range(n):
        x = case.step(x, u, p, h)
        out[k] = np.asarray(x).ravel()
    return out


def numpy_trajectory(model: NumpySixDof, case: Case, n: int) -> np.ndarray:
    out = np.empty((n, sixdof.NX))
    x = case.x0.copy()
    for k in range(n):
        x = model.step(x, case.u, case.p, case.h)
        out[k] = x
    return out


def block_rdiff(traj: np.ndarray, ref: np.ndarray) -> tuple[float, str, dict]:
    """max over steps and blocks of |traj - ref|_inf(block) / max |ref block| (over the
    trajectory); (max, worst block, per block)."""
    traj = np.atleast_2d(traj)
    ref = np.atleast_2d(ref)
    per = {}
    for name, sl in sixdof.STATE_SLICES.items():
        scale = float(np.max(np.abs(ref[:, sl])))
        diff = float(np.max(np.abs(traj[:, sl] - ref[:, sl])))
        per[name] = diff / scale if scale > 0 else diff
    worst = max(per, key=per.get)
    return per[worst], worst, per


# --------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Peer:
    label: str
    key: str
    run: Callable[[], object]  # one unit of work
    steps: int  # RKG steps per unit
    trajectory: Callable[[], np.ndarray] | None = None  # (n, 33) from x0, for the check
    note: str = ""
    per_step: list = dataclasses.field(default_factory=list)
    rdiff: float = math.nan
    rdiff_steps: int = 0

    @property
    def min_us(self) -> float:
        return min(self.per_step) * 1e6 if self.per_step else math.nan

    @property
    def median_us(self) -> float:
        return statistics.median(self.per_step) * 1e6 if self.per_step else math.nan


def one_repeat(fn: Callable[[], object], number: int) -> float:
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        return time.perf_counter() - t0
    finally:
        gc.enable()


def calibrate(fn: Callable[[], object], target_s: float) -> int:
    fn()
    best = min(one_repeat(fn, 1) for _ in range(2))
    return max(1, int(round(target_s / max(best, 1e-9))))


def time_peers(peers: list[Peer], repeats: int, target_s: float, log) -> None:
    numbers = []
    for p in peers:
        numbers.append(calibrate(p.run, target_s))
        log(f"  [2] calibrated {p.label}: {numbers[-1]} x {p.steps} steps per repeat")
    rng = np.random.default_rng(0)
    for _ in range(repeats):
        for i in rng.permutation(len(peers)):
            p = peers[i]
            p.per_step.append(one_repeat(p.run, numbers[i]) / (numbers[i] * p.steps))


# --------------------------------------------------------------------------------------------
# Section 1: agreement of the numpy step
# --------------------------------------------------------------------------------------------


def section_agreement(case: Case, n_long: int, out, log) -> dict:
    out(f"\n=== 1. numpy step against CasADi {case.step.name()} (h = {case.h} s) ===")
    model = numpy_model(case)
    f = sixdof.sixdof_function(case.field, case.table)
    xd_ca = np.asarray(f(case.x0, case.u, case.p)).ravel()
    xd_np = model.xdot(case.x0, case.u, model.unpack(case.p))
    xdot_rdiff, xdot_worst, _ = block_rdiff(xd_np, xd_ca)
    ref = casadi_trajectory(case, max(N_AGREE, n_long))
    traj = numpy_trajectory(model, case, N_AGREE)
    rd, worst, per = block_rdiff(traj, ref[:N_AGREE])
    ok = rd <= AGREE_REL
    log(f"  [1] numpy over {n_long} steps")
    traj_long = numpy_trajectory(model, case, n_long)
    rd_long, worst_long, _ = block_rdiff(traj_long, ref[:n_long])
    out(f"  xdot at x0 (sixdof_function): max block rdiff {xdot_rdiff:.1e} ({xdot_worst})")
    out(f"  {N_AGREE} steps: max block rdiff {rd:.1e} ({worst}); tolerance {AGREE_REL:.0e}: "
        f"{'AGREE' if ok else 'DISAGREE'}")
    out("    per block: " + ", ".join(f"{k} {v:.1e}" for k, v in per.items()))
    out(f"  {n_long} steps ({n_long * case.h:g} s of flight): max block rdiff {rd_long:.1e} "
        f"({worst_long}) (rounding, context)")
    sens = {}
    for label, sw in (("no drag", {"drag": False}), ("no J2", {"j2_term": False}),
                      ("no gravity-gradient torque", {"gravity_gradient": False}),
                      ("omegadot without the jerk term", {"jerk": False})):
        t = numpy_trajectory(numpy_model(case, **sw), case, N_AGREE)
        sens[label] = block_rdiff(t, ref[:N_AGREE])[:2]
    out(f"  sensitivity ({N_AGREE} steps, same measure; each must be far above the agreement): "
        + "; ".join(f"{k} {v[0]:.1e} ({v[1]})" for k, v in sens.items()))
    return {"xdot_rdiff": xdot_rdiff, "xdot_worst_block": xdot_worst, "steps": N_AGREE,
            "rdiff": rd, "worst_block": worst, "per_block": per, "tolerance": AGREE_REL,
            "agree": ok, "long_steps": n_long, "long_rdiff": rd_long,
            "long_worst_block": worst_long,
            "sensitivity": {k: {"rdiff": v[0], "block": v[1]} for k, v in sens.items()},
            "reference": ref}


# --------------------------------------------------------------------------------------------
# Section 2: steps per second
# --------------------------------------------------------------------------------------------


def cache_files() -> set[str]:
    folder = build.cache_dir()
    return {p.name for p in folder.glob("*.so")} if folder.is_dir() else set()


def compile_timed(f: ca.Function) -> dict:
    """compiled(f), timed: codegen (c_source) alone, then the compiled() call (codegen again,
    hash, compile or load); whether the library was new in the cache."""
    t0 = time.perf_counter()
    build.c_source(f)
    t_gen = time.perf_counter() - t0
    before = cache_files()
    t0 = time.perf_counter()
    fc = build.compiled(f)
    t_all = time.perf_counter() - t0
    new = sorted(cache_files() - before)
    return {"function": fc, "name": f.name(), "codegen_s": t_gen, "compiled_call_s": t_all,
            "compiled_now": bool(new), "library": new[0] if new else None,
            "failure": build.last_failure() if fc is None else ""}


def single_step_peers(prefix: str, key: str, f: ca.Function, case: Case, k: int,
                      note: str = "") -> list[Peer]:
    """DM in/out, numpy in/out and buffer, each k steps from x0 per unit."""
    x_dm, u_dm, p_dm, h_dm = ca.DM(case.x0), ca.DM(case.u), ca.DM(case.p), ca.DM(case.h)
    x_np, u_np, p_np, h = case.x0, case.u, case.p, case.h

    def run_dm():
        x = x_dm
        for _ in range(k):
            x = f(x, u_dm, p_dm, h_dm)
        return x

    def run_np():
        x = x_np
        for _ in range(k):
            x = f(x, u_np, p_np, h).full().ravel()
        return x

    buf, trigger = f.buffer()
    b_x, b_u, b_p = x_np.copy(), u_np.copy(), p_np.copy()
    b_h, b_out = np.array([h]), np.zeros(sixdof.NX)
    for i, arr in enumerate((b_x, b_u, b_p, b_h)):
        buf.set_arg(i, memoryview(arr))
    buf.set_res(0, memoryview(b_out))

    keep = (buf, b_x, b_u, b_p, b_h, b_out)  # the buffer reads/writes these; keep them alive

    def run_buf():
        assert keep
        b_x[:] = x_np
        for _ in range(k):
            trigger()
            b_x[:] = b_out
        return b_out

    def traj(fn_one):
        def t(n=k):
            rows = np.empty((n, sixdof.NX))
            x = x_np
            for i in range(n):
                x = fn_one(x)
                rows[i] = x
            return rows
        return t

    def one_dm(x):
        return np.asarray(f(ca.DM(x), u_dm, p_dm, h_dm)).ravel()

    def one_np(x):
        return f(x, u_np, p_np, h).full().ravel()

    def one_buf(x):
        assert keep
        b_x[:] = x
        trigger()
        return b_out.copy()

    return [
        Peer(f"{prefix}, one step per call, DM in/out", f"{key}_dm", run_dm, k, traj(one_dm),
             note),
        Peer(f"{prefix}, one step per call, numpy in/out", f"{key}_numpy", run_np, k,
             traj(one_np), note),
        Peer(f"{prefix}, one step per call, Function.buffer", f"{key}_buffer", run_buf, k,
             traj(one_buf), note),
    ]


def mapaccum_peer(label: str, key: str, fm: ca.Function, case: Case, n: int,
                  note: str = "", dm: bool = False) -> Peer:
    """One call of ``fm`` (a mapaccum over n steps): numpy in, the 33 x n trajectory back
    as numpy; with ``dm``, DM in and out (no conversion)."""
    U = np.tile(case.u[:, None], (1, n))
    if dm:
        args = (ca.DM(case.x0), ca.DM(U), ca.DM(case.p), ca.DM(case.h))

        def run():
            return fm(*args)

        return Peer(label, key, run, n, lambda: np.asarray(run()).T, note)

    def run():
        return np.asarray(fm(case.x0, U, case.p, case.h))

    return Peer(label, key, run, n, lambda: run().T, note)


def conversion_cost(n: int, repeats: int) -> float:
    """Seconds per step of converting a 33 x n DM trajectory to numpy (np.asarray)."""
    X = ca.DM.rand(sixdof.NX, n)
    return min(one_repeat(lambda: np.asarray(X), 1) for _ in range(repeats)) / n


def section_steps(case: Case, ref: np.ndarray | None, n_map: int, quick: bool, out,
                  log) -> dict:
    out(f"\n=== 2. RKG steps of {case.step.name()} (33 states, {case.step.n_instructions()} "
        f"SX instructions per step), h = {case.h} s ===")
    k_single = 50
    step = case.step
    peers = single_step_peers("casadi VM", "vm", step, case, k_single)
    t0 = time.perf_counter()
    vm_map = step.mapaccum(f"{step.name()}_mapaccum_{n_map}", n_map)
    t_map = time.perf_counter() - t0
    peers.append(mapaccum_peer(f"casadi VM, mapaccum({n_map}), one call, numpy in/out",
                               "vm_mapaccum", vm_map, case, n_map))
    compiles = []
    c_skip = ""
    if build.compiler() is None:
        c_skip = "no C compiler: C rows skipped"
    else:
        log("  [2] compiling the step (or loading it from the cache)")
        c_step = compile_timed(step)
        log("  [2] compiling the mapaccum (or loading it from the cache)")
        c_map = compile_timed(vm_map)
        compiles = [c_step, c_map]
        if c_step["function"] is None or c_map["function"] is None:
            c_skip = "compiling failed: " + (c_step["failure"] or c_map["failure"])
        else:
            fc = c_step["function"]
            peers += single_step_peers("C", "c", fc, case, 4 * k_single)
            peers.append(mapaccum_peer(f"C, compiled mapaccum({n_map}), one call, numpy in/out",
                                       "c_mapaccum", c_map["function"], case, n_map))
            peers.append(mapaccum_peer(f"C, compiled mapaccum({n_map}), one call, DM in/out",
                                       "c_mapaccum_dm", c_map["function"], case, n_map,
                                       dm=True))
            peers.append(mapaccum_peer(f"casadi VM mapaccum({n_map}) of the C step, numpy",
                                       "vm_mapaccum_of_c",
                                       fc.mapaccum(f"{fc.name()}_ext_mapaccum", n_map), case,
                                       n_map, "context"))
    np_model = numpy_model(case)

    def run_numpy(k=10):
        x = case.x0
        for _ in range(k):
            x = np_model.step(x, case.u, case.p, case.h)
        return x

    peers.append(Peer("numpy (this file), one step per call", "numpy", run_numpy, 10,
                      lambda: numpy_trajectory(np_model, case, N_AGREE)))

    # trajectories against the CasADi one-step reference
    if ref is None:
        ref = casadi_trajectory(case, n_map)
    for p in peers:
        if p.trajectory is None:
            continue
        traj = p.trajectory()
        n = min(traj.shape[0], ref.shape[0])
        p.rdiff = block_rdiff(traj[:n], ref[:n])[0]
        p.rdiff_steps = n

    repeats, target = (5, 0.03) if quick else (15, 0.1)
    time_peers(peers, repeats, target, log)

    by_key = {p.key: p for p in peers}
    ref_np = by_key["numpy"].min_us
    ref_vm = by_key["vm_dm"].min_us
    w = max(len(p.label) for p in peers)
    out(f"  {'peer':<{w}}  {'us/step':>8}  {'median':>8}  {'steps/s':>9}  {'x numpy':>8}  "
        f"{'x VM 1-step':>11}  {'50k steps':>9}  {'rdiff':>7}  {'over':>5}")
    rows = {}
    for p in peers:
        sps = 1e6 / p.min_us
        row = {"label": p.label, "us_per_step_min": p.min_us, "us_per_step_median": p.median_us,
               "steps_per_s": sps, "speedup_vs_numpy": ref_np / p.min_us,
               "speedup_vs_vm_one_step": ref_vm / p.min_us,
               "flight_50k_steps_s": p.min_us * 1e-6 * FLIGHT_STEPS, "rdiff": p.rdiff,
               "rdiff_steps": p.rdiff_steps, "repeats": len(p.per_step), "note": p.note}
        rows[p.key] = row
        out(f"  {p.label:<{w}}  {p.min_us:8.2f}  {p.median_us:8.2f}  {sps:9.0f}  "
            f"{row['speedup_vs_numpy']:7.1f}x  {row['speedup_vs_vm_one_step']:10.2f}x  "
            f"{row['flight_50k_steps_s']:8.3f}s  {p.rdiff:7.1e}  {p.rdiff_steps:5d}"
            + (f"  {p.note}" if p.note else ""))
    out(f"  (min over {repeats} interleaved repeats of ~{target * 1e3:.0f} ms; x numpy = numpy's "
        "time / the row's; x VM 1-step = the DM one-step row's time / the row's; 50k steps = "
        "the integration of 1000 s at 50 Hz at that rate; rdiff = max block difference from "
        "the VM one-step trajectory over 'over' steps)")
    conv = conversion_cost(n_map, repeats)
    out(f"  mapaccum({n_map}) construction {t_map * 1e3:.1f} ms; np.asarray of the 33 x {n_map} "
        f"DM trajectory alone: {conv * 1e6:.2f} us per step (in every 'numpy in/out' mapaccum "
        "row)")
    if c_skip:
        out(f"  {c_skip}")
    for c in compiles:
        how = (f"compiled now ({c['library']})" if c["compiled_now"]
               else "loaded from the cache (compiled in an earlier run)")
        out(f"  C {c['name']}: codegen {c['codegen_s'] * 1e3:.0f} ms; compiled() call "
            f"{c['compiled_call_s']:.2f} s, {how}; cache {build.cache_dir()}")
    return {"n_mapaccum": n_map, "n_instructions": step.n_instructions(), "rows": rows,
            "mapaccum_construction_s": t_map, "dm_to_numpy_us_per_step": conv * 1e6,
            "c_skip": c_skip,
            "compiles": [{k: v for k, v in c.items() if k != "function"} for c in compiles]}


# --------------------------------------------------------------------------------------------
# Section 3: a whole docking run
# --------------------------------------------------------------------------------------------


def docking_scenario():
    sc = scenario_mod.load_scenario(SCENARIO)
    chaser = dataclasses.replace(sc.chaser,
                                 port_position_m=np.array(START_PORT_POSITION_M, float))
    return dataclasses.replace(sc, time_limit_s=FLIGHT_S, chaser=chaser)


def run_simulate(sc, engine: str) -> tuple[object, float]:
    gc.collect()
    t0 = time.perf_counter()
    r = dsim.simulate(sc, engine=engine)
    return r, time.perf_counter() - t0


def setup_parts(sc, engine: str) -> tuple[dict, object, tuple]:
    """Each per-call setup step of simulate() timed alone (all Functions already cached)."""
    parts = {}

    def t(label, fn, *a):
        t0 = time.perf_counter()
        v = fn(*a)
        parts[label] = time.perf_counter() - t0
        return v

    field = dsim._field(sc.orbit.gravity)
    table = atmosphere.default_table()
    model = t("sixdof_model (rebuilt per call)", sixdof.sixdof_model, field, table)
    x0 = t("initial_state", dsim.initial_state, sc, field, model)
    p = t("model_parameters", dsim.model_parameters, sc, model)
    p_loop = t("loop_parameters (allocation table)", dsim.loop_parameters, sc, x0, model)
    g = sc.guidance
    K, G, n_sub = len(sc.chaser.vehicle.thrusters), len(g.gates), dsim._n_sub(g)
    period = t("period_function (cached)", guidance.period_function, field, table, K, G, n_sub)
    pf, used = t("period_engine (C: codegen for the cache key)", dsim.period_engine, period,
                 engine)
    chunk = t("mapaccum of 50 periods", pf.mapaccum, "rvd_docking_chunk", dsim.CHUNK_PERIODS, 2)
    return parts, chunk, (x0, p, p_loop, K, used, pf)


def fly_chunks(sc, chunk, args) -> float:
    """The chunk calls of a whole run alone (as simulate makes them, outputs to numpy)."""
    x0, p, p_loop, K = args[:4]
    dt = 1.0 / sc.guidance.control_rate_hz
    n_periods = int(math.ceil(sc.time_limit_s / dt - 1e-9))
    calls = int(math.ceil(n_periods / dsim.CHUNK_PERIODS))
    x, carry = x0, np.zeros(K)
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(calls):
            X, C, D, A, O = (np.asarray(v) for v in chunk(x, carry, p, p_loop))
            x, carry = X[:, -1], C[:, -1]
        return time.perf_counter() - t0
    finally:
        gc.enable()


def fly_chunks_dm(sc, chunk, args) -> float:
    """The same chunk calls with the inputs as DM (p and p_loop converted and repeated to the
    chunk's columns once, the state and carry passed on as DM), the outputs simulate reads
    (carry, diagnostics, axial separations, on-times) converted to numpy: what the chunk calls
    could cost."""
    x0, p, p_loop, K = args[:4]
    dt = 1.0 / sc.guidance.control_rate_hz
    n_periods = int(math.ceil(sc.time_limit_s / dt - 1e-9))
    calls = int(math.ceil(n_periods / dsim.CHUNK_PERIODS))
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        P = ca.repmat(ca.DM(p), 1, dsim.CHUNK_PERIODS)
        PL = ca.repmat(ca.DM(p_loop), 1, dsim.CHUNK_PERIODS)
        x, carry = ca.DM(x0), ca.DM.zeros(K)
        for _ in range(calls):
            X, C, D, A, O = chunk(x, carry, P, PL)
            x, carry = X[:, -1], C[:, -1]
            C, D, A, O = (np.asarray(v) for v in (C, D, A, O))
        return time.perf_counter() - t0
    finally:
        gc.enable()


def kernel_us(pf: ca.Function, args, n: int, repeats: int) -> float:
    """Microseconds per evaluation of the period Function alone (Function.buffer: no
    conversion, no allocation), min over repeats of n calls."""
    x0, p, p_loop, K = args[:4]
    run = buffered(pf, [x0, np.zeros(K), p, p_loop])
    return min(one_repeat(run, n) for _ in range(repeats)) / n * 1e6


def section_docking(quick: bool, out, log) -> dict:
    sc = docking_scenario()
    g = sc.guidance
    n_sub = dsim._n_sub(g)
    periods = int(math.ceil(FLIGHT_S * g.control_rate_hz - 1e-9))
    out(f"\n=== 3. Docking run: {SCENARIO.name}, time_limit_s = {FLIGHT_S:g}, chaser port at "
        f"{list(START_PORT_POSITION_M)} m; {g.control_rate_hz:g} Hz control x {n_sub} RKG "
        f"steps = {g.integration_rate_hz:g} Hz: {periods} periods, {periods * n_sub} steps ===")
    engines = ["casadi"] + (["c"] if build.compiler() is not None else [])
    res: dict = {"scenario": str(SCENARIO.relative_to(ROOT)), "flight_s": FLIGHT_S,
                 "periods": periods, "steps": periods * n_sub, "engines": {}}
    final_pos = {}
    errors = []
    for engine in engines:
        log(f"  [3] simulate engine={engine}: first call")
        before = cache_files()
        r1, w1 = run_simulate(sc, engine)
        compiled_now = sorted(cache_files() - before)
        rounds = 1 if quick else 3
        walls, internal, flys, fly_dms, setups = [], [], [], [], []
        for i in range(rounds):  # a later call and the chunk calls alone, interleaved
            log(f"  [3] simulate engine={engine}: later call {i + 1}/{rounds}")
            r, w = run_simulate(sc, engine)
            walls.append(w)
            internal.append(r.wall_time_s)
            if r.status != r1.status or not np.array_equal(r.port_position_m[-1],
                                                           r1.port_position_m[-1]):
                errors.append(f"engine {engine}: a later call flew differently")
            parts, chunk, args = setup_parts(sc, engine)
            setups.append(parts)
            log(f"  [3] engine={engine}: chunk calls alone {i + 1}/{rounds}")
            flys.append(fly_chunks(sc, chunk, args))
            fly_dms.append(fly_chunks_dm(sc, chunk, args))
        parts = {k: min(sp[k] for sp in setups) for k in setups[0]}
        fly = min(flys)
        log(f"  [3] engine={engine}: the period Function alone")
        kernel = kernel_us(args[5], args, 2000 if engine == "c" else 300, 3 if quick else 5)
        w2 = min(walls)
        setup = sum(parts.values())
        flown = float(r1.t_s[-1])  # a timed-out record ends at the time limit itself
        full = r1.status == "timeout" and abs(flown - FLIGHT_S) < 1e-6
        if not full:
            errors.append(f"engine {engine}: status {r1.status}, record ends at "
                          f"{r1.t_s[-1]:.2f} s: not a full {FLIGHT_S:g} s flight")
        final_pos[engine] = np.asarray(r1.port_position_m[-1])
        e = {"engine_used": r1.extras.get("engine"), "status": r1.status, "reason": r1.reason,
             "last_period_start_s": float(r1.t_s[-2]), "flown_s": flown,
             "first_call_s": w1, "first_call_wall_time_s": r1.wall_time_s,
             "later_calls_s": walls, "later_calls_wall_time_s": internal, "later_min_s": w2,
             "build_s": w1 - w2, "compiled_now": compiled_now, "setup_parts_s": parts,
             "setup_s": setup, "chunk_calls_s": fly, "chunk_calls_all_s": flys,
             "rest_s": w2 - setup - fly, "chunk_calls_dm_s": min(fly_dms),
             "kernel_us_per_period": kernel, "kernel_run_s": kernel * 1e-6 * periods,
             "sim_s_per_wall_s": FLIGHT_S / w2, "us_per_period": w2 / periods * 1e6,
             "chunk_us_per_period": fly / periods * 1e6,
             "goal_pass": bool(w2 < GOAL_WALL_S), "chunk_goal_pass": bool(fly < GOAL_WALL_S)}
        res["engines"][engine] = e
    if "c" in final_pos and "casadi" in final_pos:
        res["engines_final_port_position_diff_m"] = float(
            np.max(np.abs(final_pos["c"] - final_pos["casadi"])))

    for engine, e in res["engines"].items():
        out(f"  engine={engine} (ran: {e['engine_used']}): {e['status']}, last period at "
            f"{e['last_period_start_s']:.1f} s (flown {e['flown_s']:g} s); {e['reason']}")
        cnow = (f"; compiled now: {', '.join(e['compiled_now'])}" if e["compiled_now"]
                else ("; C library loaded from the cache" if engine == "c" else ""))
        out(f"    first call {e['first_call_s']:.3f} s (SimulationResult.wall_time_s "
            f"{e['first_call_wall_time_s']:.3f}); later calls "
            + ", ".join(f"{w:.3f}" for w in e["later_calls_s"])
            + f" s -> build (first - later min) {e['build_s']:.3f} s{cnow}")
        out(f"    later call {e['later_min_s']:.3f} s = setup {e['setup_s']:.3f} + chunk calls "
            f"{e['chunk_calls_s']:.3f} + rest {e['rest_s']:.3f} s (residual: Python checks per "
            "period, result; "
            f"min of {len(e['later_calls_s'])} each); {e['sim_s_per_wall_s']:.0f} simulated s per "
            "wall s, "
            f"{e['us_per_period']:.0f} us per period ({e['chunk_us_per_period']:.0f} in the "
            "chunk calls)")
        out("      setup: " + ", ".join(f"{k} {v * 1e3:.1f} ms"
                                        for k, v in e["setup_parts_s"].items()))
        out(f"      context: the period Function alone (Function.buffer) "
            f"{e['kernel_us_per_period']:.1f} us per period = {e['kernel_run_s']:.3f} s per run; "
            f"the chunk calls with DM inputs (p, p_loop converted and repeated once) "
            f"{e['chunk_calls_dm_s']:.3f} s against {e['chunk_calls_s']:.3f} s with numpy inputs")
    eng = res["engines"]
    if "casadi" in eng and "c" in eng:
        graph, c_build = eng["casadi"]["build_s"], eng["c"]["build_s"]
        res["fresh_process_c_estimate_s"] = graph + c_build + eng["c"]["later_min_s"]
        out(f"  build split: the SX graph of the period Function (the first engine's first call) "
            f"{graph:.3f} s; C codegen + {'compile' if eng['c']['compiled_now'] else 'cache load'}"
            f" (C's first call) {c_build:.3f} s; a fresh process with engine c: about "
            f"{graph:.3f} + {c_build:.3f} + {eng['c']['later_min_s']:.3f} = "
            f"{res['fresh_process_c_estimate_s']:.3f} s (imports apart)")
    if "engines_final_port_position_diff_m" in res:
        out(f"  C and CasADi engines: final port positions differ by "
            f"{res['engines_final_port_position_diff_m']:.1e} m")
    out(f"  goal: {FLIGHT_S:g} s of flight in < {GOAL_WALL_S} s wall (a later call; build apart):")
    for engine, e in res["engines"].items():
        out(f"    {engine:>6}: {e['later_min_s']:.3f} s {'PASS' if e['goal_pass'] else 'FAIL'}"
            f" (chunk calls alone {e['chunk_calls_s']:.3f} s "
            f"{'PASS' if e['chunk_goal_pass'] else 'FAIL'}); build {e['build_s']:.3f} s apart")
    res["errors"] = errors
    return res


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


def markdown_summary(report: dict) -> list[str]:
    lines = []
    s1 = report.get("agreement")
    if s1 and "rdiff" in s1:
        lines.append(f"numpy vs CasADi step: max block rdiff {s1['rdiff']:.1e} over "
                     f"{s1['steps']} steps (tolerance {s1['tolerance']:.0e}: "
                     f"{'agree' if s1['agree'] else 'DISAGREE'}); {s1['long_rdiff']:.1e} over "
                     f"{s1['long_steps']} steps")
        lines.append("")
    s2 = report.get("steps")
    if s2 and "rows" in s2:
        lines += ["| peer | us/step (min) | median | steps/s | x numpy | x VM 1-step | "
                  "50k steps |", "|---|---:|---:|---:|---:|---:|---:|"]
        for r in s2["rows"].values():
            lines.append(f"| {r['label']} | {r['us_per_step_min']:.2f} | "
                         f"{r['us_per_step_median']:.2f} | {r['steps_per_s']:,.0f} | "
                         f"{r['speedup_vs_numpy']:.1f}x | {r['speedup_vs_vm_one_step']:.2f}x | "
                         f"{r['flight_50k_steps_s']:.3f} s |")
        lines.append("")
        for c in s2.get("compiles", []):
            lines.append(f"- C `{c['name']}`: "
                         + (f"compiled in {c['compiled_call_s']:.2f} s" if c["compiled_now"]
                            else f"loaded from the cache in {c['compiled_call_s']:.2f} s")
                         + f" (codegen {c['codegen_s'] * 1e3:.0f} ms)")
        lines.append("")
    s3 = report.get("docking")
    if s3 and "engines" in s3:
        lines += [f"Docking, {s3['flight_s']:g} s of flight ({s3['periods']} periods, "
                  f"{s3['steps']} RKG steps):", "",
                  "| engine | first call | build | later call | setup | chunk calls | rest | "
                  "sim s / wall s | goal < 0.5 s |", "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
        for name, e in s3["engines"].items():
            build_note = " (compiled)" if e["compiled_now"] else ""
            lines.append(f"| {name} | {e['first_call_s']:.3f} s | {e['build_s']:.3f} s"
                         f"{build_note} | {e['later_min_s']:.3f} s | {e['setup_s']:.3f} s | "
                         f"{e['chunk_calls_s']:.3f} s | {e['rest_s']:.3f} s | "
                         f"{e['sim_s_per_wall_s']:.0f} | "
                         f"{'PASS' if e['goal_pass'] else 'FAIL'} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help=f"N = {N_QUICK}, fewer/shorter repeats, one later docking call")
    ap.add_argument("--json", type=Path, help="write every figure to this JSON file")
    ap.add_argument("--sections", default="1,2,3", help="comma-separated, default all")
    ap.add_argument("--cold-cache", action="store_true",
                    help="compile into a fresh temporary RVD_CACHE_DIR (compile times measured)")
    ap.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    ap.add_argument("--blas-threads", type=int, default=None, metavar="N",
                    help="run with OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = N "
                         "(the script restarts itself with them set)")
    args = ap.parse_args(argv)
    if args.blas_threads is not None and argv is None:
        want = str(args.blas_threads)
        if any(os.environ.get(k) != want for k in BLAS_ENV):
            env = dict(os.environ, **{k: want for k in BLAS_ENV})
            sys.stdout.flush()
            os.execve(sys.executable, [sys.executable, *sys.argv], env)
    sections = {int(s) for s in args.sections.split(",") if s.strip()}
    n_map = N_QUICK if args.quick else N_FULL

    def out(line: str = "") -> None:
        print(line, flush=True)

    def log(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    cold_dir = None
    if args.cold_cache:
        cold_dir = tempfile.mkdtemp(prefix="rvd_sixdof_bench_cache_")
        os.environ["RVD_CACHE_DIR"] = cold_dir

    t_start = time.perf_counter()
    load = os.getloadavg()
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    vers = versions(("rvd", "casadi", "numpy"))
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    head = {"date": date, "python": platform.python_version(), "machine": platform.machine(),
            "cpus": cpus, "load_average_start": load[0], "versions": vers, "git": git_state(),
            "cc": cc_version(), "cache_dir": str(build.cache_dir()), "cold_cache": args.cold_cache,
            "quick": args.quick, "blas_threads_env": {k: os.environ.get(k) for k in BLAS_ENV}}
    out(f"sixdof_bench {date}: Python {head['python']}, {head['machine']}, {cpus} CPU(s) "
        f"(shared), load average {load[0]:.2f}; git {head['git']}"
        + ("; --quick" if args.quick else ""))
    out("  " + ", ".join(f"{k} {v}" for k, v in vers.items()) + f"; {head['cc']}; C cache "
        f"{head['cache_dir']}{' (fresh, --cold-cache)' if cold_dir else ''}; BLAS threads: "
        + ", ".join(f"{k}={os.environ.get(k, 'unset')}" for k in BLAS_ENV))
    out("  times: time.perf_counter, gc off while timing; min over repeats (median beside it)")

    report: dict = {"environment": head}
    errors: list[str] = []
    case = representative_case()
    ref = None
    for number, key in ((1, "agreement"), (2, "steps"), (3, "docking")):
        if number not in sections:
            continue
        t0 = time.perf_counter()
        try:
            if number == 1:
                res = section_agreement(case, n_map, out, log)
                ref = res.pop("reference")
                if not res["agree"]:
                    errors.append(f"section 1: the numpy step disagrees with CasADi "
                                  f"(rdiff {res['rdiff']:.1e} > {AGREE_REL:.0e})")
            elif number == 2:
                res = section_steps(case, ref, n_map, args.quick, out, log)
            else:
                res = section_docking(args.quick, out, log)
                errors += res["errors"]
            report[key] = res
        except Exception as exc:  # noqa: BLE001 - report, go on with the next section
            traceback.print_exc(file=sys.stderr)
            report[key] = {"error": f"{type(exc).__name__}: {exc}"}
            errors.append(f"section {number} ({key}): {type(exc).__name__}: {exc}")
            out(f"\n  ERROR in section {number}: {type(exc).__name__}: {exc}")
        report[key]["seconds"] = time.perf_counter() - t0
        log(f"  section {number}: {report[key]['seconds']:.0f} s")

    out("\n=== summary (markdown) ===")
    lines = markdown_summary(report)
    for line in lines:
        out(line)
    for e in errors:
        out("ERROR " + e)
    total = time.perf_counter() - t_start
    load_end = os.getloadavg()[0]
    report["summary"] = {"markdown": lines, "errors": errors, "seconds": total,
                         "load_average_end": load_end}
    out(f"\ntotal {total:.0f} s, load average now {load_end:.2f}")
    if args.json:
        write_json(args.json, report)
        out(f"figures written to {args.json}")
    if cold_dir:
        shutil.rmtree(cold_dir, ignore_errors=True)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
