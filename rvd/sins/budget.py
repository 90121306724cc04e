r"""Strapdown INS error budget over a steady flight segment: how the gyro (28) and
accelerometer (67) error coefficients and white sensor noise propagate into the velocity
(ΔV, Δβ, Δα) and attitude (φ) errors of the flat-Earth mechanization; a linear covariance
propagation and a Monte Carlo of the nonlinear mechanization to check it.

The INS integrates the mechanization :func:`rvd.sins.equations.navigation_xdot` with the
*measured* specific force and body rate, :math:`\tilde f^b = f^b + \varepsilon_a + w_a`,
:math:`\tilde\omega^b = \omega^b + \varepsilon_g + w_g`; the truth integrates it with the true
ones (those of the trim). The error state is
:math:`e = [\Delta V, \Delta\beta, \Delta\alpha, \phi^b]` (digest §3.1; the paper's (41),
(89) read as strapdown error analysis, reading (b) of the digest §3.1) augmented with the 48
error coefficients (random constants, :math:`\dot K = 0`):

.. math::
    \dot e = A_n e + E_g (R(f^b) K_g + w_g) + E_a (R(f^b) K_a + w_a),

:math:`A_n, E_g, E_a` the CasADi Jacobians of the mechanization (Euler angles mapped to φ by
:math:`T = \mathrm{blkdiag}(I_3, H)`), :math:`R(f^b)` the regressor of (28)/(67)
(:func:`rvd.sins.equations.instrument_regressors`). Discrete propagation:
:math:`P_{k+1} = \Phi P_k\Phi^T + Q_d`, :math:`\Phi = e^{A\,\Delta t}`, and
:math:`Q_d = \Gamma (S/\Delta t)\Gamma^T`, :math:`\Gamma = \int_0^{\Delta t} e^{A\tau}d\tau\,G`
for noise held over each step (what the Monte Carlo draws: the two agree exactly for a
linear system).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import expm

from rvd.sins import equations as eq
from rvd.sins.linearize import Trim

__all__ = ["ERROR_NAMES", "SensorSpec", "covariance", "error_budget", "error_model",
           "monte_carlo"]

ERROR_NAMES = ("dV", "dbeta", "dalpha", "phi_x", "phi_y", "phi_z")
ERROR_UNITS = ("m/s", "rad", "rad", "rad", "rad", "rad")
_DEG_H = math.pi / 180 / 3600  # 1 deg/h in rad/s


@dataclass(frozen=True)
class SensorSpec:
    """1-sigma dispersions of the error coefficients (each the same for the three instruments)
    and white-noise densities. Defaults: an illustrative tactical-grade IMU (not from the
    paper): gyro g-sensitivity 1 deg/h/g, g^2-sensitivity 0.1 deg/h/g^2; accelerometer scale
    factor and cross-axis 100 ppm, compliance 20 micro-g/g^2; angle random walk 0.1 deg/sqrt(h),
    velocity random walk 0.05 m/s/sqrt(h)."""

    gyro_unbalance: float = 1.0 * _DEG_H / 9.80665  # K_i, K_o, K_s [(rad/s)/(m/s^2)]
    gyro_compliance: float = 0.1 * _DEG_H / 9.80665**2  # K_ii.. [(rad/s)/(m/s^2)^2]
    accel_unbalance: float = 100e-6  # K_i, K_o, K_p [1]
    accel_compliance: float = 20e-6 / 9.80665  # K_ii.. [1/(m/s^2)]
    arw: float = 0.1 * math.pi / 180 / 60  # [rad/sqrt(s)]
    vrw: float = 0.05 / 60  # [m/s/sqrt(s)]

    def sigmas(self) -> np.ndarray:
        """(48,) the 1-sigma of K_g (3 x 8, row-major) then K_a (3 x 8)."""
        g = [self.gyro_unbalance] * 3 + [self.gyro_compliance] * 5
        a = [self.accel_unbalance] * 3 + [self.accel_compliance] * 5
        return np.array(g * 3 + a * 3)

    def coefficient_names(self) -> list[str]:
        out = []
        for kind, terms in (("gyro", eq.GYRO_TERMS), ("accel", eq.ACCEL_TERMS)):
            for axis in "xyz":
                out += [f"{kind}_{axis}_{t}" for t in terms]
        return out


@functools.cache
def _nav_jacobians() -> ca.Function:
    x = ca.SX.sym("x", 9)
    f, w, g = ca.SX.sym("f", 3), ca.SX.sym("w", 3), ca.SX.sym("g")
    xdot = eq.navigation_xdot(x, f, w, g)[0:6]
    T = ca.SX.eye(6)
    T[3:6, 3:6] = eq.euler_rate_matrix(x[3:6])
    A = T @ ca.jacobian(xdot, x[0:6]) @ ca.inv(T)
    return ca.Function("nav_jac", [x, f, w, g],
                       [A, T @ ca.jacobian(xdot, w), T @ ca.jacobian(xdot, f),
                        eq.instrument_regressors(f)])


def _reference(tr: Trim):
    terms = eq.terms_function()(tr.x, tr.u, tr.p)
    f_body = np.asarray(terms[7]).ravel()
    x_nav = np.r_[tr.x[0:3], tr.x[6:12]]
    return x_nav, f_body, tr.x[3:6].copy(), float(eq.params(tr.p)["g"])


def error_model(tr: Trim) -> tuple[np.ndarray, np.ndarray]:
    """``(A, G)``: the augmented error dynamics (6 + 48 states: :data:`ERROR_NAMES`, then the
    coefficients of :meth:`SensorSpec.coefficient_names`) and the white-noise input matrix
    (54 x 6: gyro noise x, y, z, accelerometer noise x, y, z) at trim ``tr``."""
    x_nav, f, w, g = _reference(tr)
    An, Eg, Ea, R = (np.asarray(m) for m in _nav_jacobians()(x_nav, f, w, g))
    Rg = np.zeros((3, 24))
    for k in range(3):
        Rg[k, 8 * k:8 * k + 8] = R[k]
    A = np.zeros((54, 54))
    A[:6, :6] = An
    A[:6, 6:30] = Eg @ Rg
    A[:6, 30:54] = Ea @ Rg
    G = np.zeros((54, 6))
    G[:6, :3], G[:6, 3:] = Eg, Ea
    return A, G


def _discrete(A, G, S, dt):
    n, m = A.shape[0], G.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * dt, G * dt
    E = expm(M)
    Phi, Gam = E[:n, :n], E[:n, n:]
    return Phi, Gam @ np.diag(S / dt) @ Gam.T


def covariance(tr: Trim, spec: SensorSpec = SensorSpec(), duration: float = 60.0,
               dt: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """``(times, P)``: the 54 x 54 covariance at every step (P[k]), from P0 = diag(0, K
    sigmas^2), by :math:`P_{k+1}=\\Phi P_k\\Phi^T+Q_d`."""
    A, G = error_model(tr)
    S = np.r_[[spec.arw**2] * 3, [spec.vrw**2] * 3]
    Phi, Qd = _discrete(A, G, S, dt)
    n = int(round(duration / dt))
    P = np.zeros((n + 1, 54, 54))
    P[0, 6:, 6:] = np.diag(spec.sigmas() ** 2)
    for k in range(n):
        P[k + 1] = Phi @ P[k] @ Phi.T + Qd
    return np.arange(n + 1) * dt, P


def error_budget(tr: Trim, spec: SensorSpec = SensorSpec(), duration: float = 60.0
                 ) -> list[dict]:
    """The 1-sigma contribution of each error coefficient (and of each noise) to each error of
    :data:`ERROR_NAMES` after ``duration`` [s] (exact for the linear model: column j of
    :math:`\\Phi(t)` times :math:`\\sigma_j`; the noise by its own covariance)."""
    A, G = error_model(tr)
    Phi = expm(A * duration)
    sig = spec.sigmas()
    rows = []
    for j, name in enumerate(spec.coefficient_names()):
        contrib = Phi[:6, 6 + j] * sig[j]
        if np.any(contrib != 0):
            rows.append({"source": name, "sigma": float(sig[j]),
                         **{e: float(abs(c)) for e, c in zip(ERROR_NAMES, contrib, strict=True)}})
    for label, cols, dens in (("gyro_noise", slice(0, 3), spec.arw),
                              ("accel_noise", slice(3, 6), spec.vrw)):
        Gs = np.zeros_like(G)
        Gs[:, cols] = G[:, cols]
        _, P = _noise_only(A, Gs, dens, duration)
        rows.append({"source": label, "sigma": float(dens),
                     **{e: float(math.sqrt(max(P[i, i], 0.0))) for i, e in
                        enumerate(ERROR_NAMES)}})
    return rows


def _noise_only(A, G, density, duration, dt=0.1):
    Phi, Qd = _discrete(A, G, np.full(G.shape[1], density**2), dt)
    P = np.zeros_like(A)
    n = int(round(duration / dt))
    for _ in range(n):
        P = Phi @ P @ Phi.T + Qd
    return n * dt, P


@functools.cache
def _rk4_map(n: int) -> ca.Function:
    x = ca.SX.sym("x", 9)
    f, w, g, h = ca.SX.sym("f", 3), ca.SX.sym("w", 3), ca.SX.sym("g"), ca.SX.sym("h")

    def rhs(y):
        return eq.navigation_xdot(y, f, w, g)

    k1 = rhs(x)
    k2 = rhs(x + h / 2 * k1)
    k3 = rhs(x + h / 2 * k2)
    k4 = rhs(x + h * k3)
    step = ca.Function("nav_rk4", [x, f, w, g, h], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return step.map(n)


def attitude_error(euler_true: np.ndarray, euler_ins: np.ndarray) -> np.ndarray:
    r""":math:`\phi^b` with :math:`C_i^{b'} = (I - [\phi\times])C_i^b` (Table I): the
    rotation vector of :math:`C_i^b (C_i^{b'})^T` (exact, by the matrix logarithm's axis-angle
    form), for (n, 3) arrays of Euler angles."""
    from scipy.spatial.transform import Rotation

    def dcm(e):
        # C_body_from_ned = R1(roll) R2(pitch) R3(yaw): the passive 3-2-1 sequence
        return Rotation.from_euler("ZYX", e[:, ::-1]).as_matrix().transpose(0, 2, 1)

    Ct, Ci = dcm(euler_true), dcm(euler_ins)
    E = Ct @ Ci.transpose(0, 2, 1)  # = exp([phi x]) for C_ins = exp(-[phi x]) C_true
    return Rotation.from_matrix(E).as_rotvec()


def monte_carlo(tr: Trim, spec: SensorSpec = SensorSpec(), duration: float = 60.0,
                dt: float = 0.1, runs: int = 300, seed: int = 1) -> np.ndarray:
    """(runs, 6): the errors :data:`ERROR_NAMES` of the nonlinear mechanization after
    ``duration``, each run with its own draw of the 48 coefficients and of the noise (held
    over each RK4 step ``dt``), against the truth integrated the same way."""
    rng = np.random.default_rng(seed)
    x_nav, f, w, g = _reference(tr)
    K = rng.standard_normal((runs, 48)) * spec.sigmas()
    R = np.asarray(eq.instrument_regressors(ca.DM(f)))
    eps_g = np.einsum("kj,nkj->nk", R, K[:, :24].reshape(runs, 3, 8))
    eps_a = np.einsum("kj,nkj->nk", R, K[:, 24:].reshape(runs, 3, 8))
    step = _rk4_map(runs)
    step1 = _rk4_map(1)
    X = np.tile(x_nav[:, None], (1, runs))
    x_true = x_nav.copy()
    n = int(round(duration / dt))
    sg, sa = spec.arw / math.sqrt(dt), spec.vrw / math.sqrt(dt)
    for _ in range(n):
        wg = rng.standard_normal((runs, 3)) * sg
        wa = rng.standard_normal((runs, 3)) * sa
        fm = (f + eps_a + wa).T
        wm = (w + eps_g + wg).T
        X = np.asarray(step(X, fm, wm, g, dt))
        x_true = np.asarray(step1(x_true, f, w, g, dt)).ravel()
    err = np.zeros((runs, 6))
    err[:, 0:3] = (X[0:3] - x_true[0:3, None]).T
    err[:, 3:6] = attitude_error(np.tile(x_true[3:6], (runs, 1)), X[3:6].T)
    return err
