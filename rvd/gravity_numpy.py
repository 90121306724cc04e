"""Plain-numpy gravity: an independent second implementation.

Not the library's path (that is :mod:`rvd.gravity`, CasADi, with automatic derivatives); this
module exists to check it and to be measured against it (``benchmarks/gravity_bench.py``). It
uses different algorithms on purpose:

* spherical harmonics: Montenbruck & Gill, *Satellite Orbits* (2000) §3.2.5, Eq. (3.33), the
  explicit acceleration sums over the *unnormalized* Cunningham functions V_nm, W_nm to degree
  N + 1 (no potential, no differentiation);
* J2 partials: Henderson's hand-derived general term of (C.3)-(C.11)
  (../shared/equations/henderson.md §10.2), evaluated with :math:`a_o = I`;
* Px of a harmonic field: central differences of the acceleration.
"""

from __future__ import annotations

import math

import numpy as np


def _normalization(n: int, m: int) -> float:
    """N_nm with Cbar = C / N_nm, N_nm = sqrt((2 - delta_m0)(2n+1)(n-m)!/(n+m)!)."""
    log_ratio = math.lgamma(n - m + 1) - math.lgamma(n + m + 1)
    return math.sqrt((2.0 - (m == 0)) * (2 * n + 1) * math.exp(log_ratio))


class HarmonicField:
    """Numpy spherical-harmonic acceleration from normalized coefficients ``C[n, m], S[n, m]``."""

    def __init__(self, mu: float, radius: float, C: np.ndarray, S: np.ndarray, degree: int,
                 order: int):
        self.mu, self.radius, self.degree, self.order = float(mu), float(radius), degree, order
        self.C = np.zeros((degree + 1, degree + 1))
        self.S = np.zeros((degree + 1, degree + 1))
        for n in range(degree + 1):
            for m in range(min(n, order) + 1):
                self.C[n, m] = C[n, m] * _normalization(n, m)
                self.S[n, m] = S[n, m] * _normalization(n, m)
        self.C[0, 0] = 1.0

    def _vw(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        size = self.degree + 2
        V = np.zeros((size + 1, size + 1))
        W = np.zeros((size + 1, size + 1))
        x, y, z = r
        rr = x * x + y * y + z * z
        rho = self.radius / rr
        x0, y0, z0, rho2 = x * rho, y * rho, z * rho, self.radius * rho
        V[0, 0] = self.radius / math.sqrt(rr)
        for m in range(size):
            if m > 0:
                V[m, m] = (2 * m - 1) * (x0 * V[m - 1, m - 1] - y0 * W[m - 1, m - 1])
                W[m, m] = (2 * m - 1) * (x0 * W[m - 1, m - 1] + y0 * V[m - 1, m - 1])
            for n in range(m + 1, size):
                V[n, m] = (2 * n - 1) / (n - m) * z0 * V[n - 1, m]
                W[n, m] = (2 * n - 1) / (n - m) * z0 * W[n - 1, m]
                if n - 2 >= m:
                    V[n, m] -= (n + m - 1) / (n - m) * rho2 * V[n - 2, m]
                    W[n, m] -= (n + m - 1) / (n - m) * rho2 * W[n - 2, m]
        return V, W

    def acceleration(self, r) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        V, W = self._vw(r)
        ax = ay = az = 0.0
        for n in range(self.degree + 1):
            for m in range(min(n, self.order) + 1):
                c, s = self.C[n, m], self.S[n, m]
                if m == 0:
                    ax -= c * V[n + 1, 1]
                    ay -= c * W[n + 1, 1]
                else:
                    fac = math.factorial(n - m + 2) / math.factorial(n - m)
                    ax += 0.5 * ((-c * V[n + 1, m + 1] - s * W[n + 1, m + 1])
                                 + fac * (c * V[n + 1, m - 1] + s * W[n + 1, m - 1]))
                    ay += 0.5 * ((-c * W[n + 1, m + 1] + s * V[n + 1, m + 1])
                                 + fac * (-c * W[n + 1, m - 1] + s * V[n + 1, m - 1]))
                az += (n - m + 1) * (-c * V[n + 1, m] - s * W[n + 1, m])
        return self.mu / self.radius**2 * np.array([ax, ay, az])

    def px(self, r, step: float = 1.0) -> np.ndarray:
        """dG/dX by central differences with a ``step`` in metres (error ~ step^2 * d3G)."""
        r = np.asarray(r, dtype=float)
        out = np.empty((3, 3))
        for k in range(3):
            dr = np.zeros(3)
            dr[k] = step
            out[:, k] = (self.acceleration(r + dr) - self.acceleration(r - dr)) / (2 * step)
        return out


def j2_acceleration(r, mu: float, j2: float, radius: float) -> np.ndarray:
    """Henderson (B.6)-(B.8) in numpy."""
    r = np.asarray(r, dtype=float)
    rr = r @ r
    c = 1.5 * j2 * radius**2 / rr
    zz = r[2] ** 2 / rr
    phi = c * np.array([1 - 5 * zz, 1 - 5 * zz, 3 - 5 * zz])
    return -mu / rr**1.5 * (1 + phi) * r


def j2_px_henderson(r, mu: float, j2: float, radius: float, a_o=None, r_o=None) -> np.ndarray:
    r"""Henderson's (C.3)-(C.11) general term for the J2 field.

    .. math::
        \frac{\partial\bar G_i}{\partial\bar x_k}=-\mu R^{-3}\Big[\delta_{ik}+\bar\Phi_{ik}
        +\sum_j\Big(\frac{\partial\bar\Phi_{ij}}{\partial\bar x_k}
        -\frac{3\bar r_k}{R^2}(\delta_{ij}+\bar\Phi_{ij})\Big)\bar r_j\Big],\quad
        \frac{\partial\bar\Phi}{\partial\bar x_k}=-\frac{2c\bar r_k}{R^2}M
        -\frac{10cz}{R^2}\Big[(a_o)_{3k}-\frac{z\bar r_k}{R^2}\Big]I

    With ``a_o=None`` the frame is inertial and ``r`` the field point; otherwise ``r`` is the
    LVLH offset :math:`\bar x` from a reference point at inertial ``r_o`` with LVLH->inertial
    matrix ``a_o``, and the result is :math:`\bar P_x` in LVLH.
    """
    r = np.asarray(r, dtype=float)
    if a_o is None:
        a_o, r_bar, z = np.eye(3), r, r[2]
    else:
        a_o = np.asarray(a_o, dtype=float)
        r_o = np.asarray(r_o, dtype=float)
        r_bar = r + a_o.T @ r_o  # (xbar, ybar, zbar - R_o)
        z = (a_o @ r + r_o)[2]
    rr = r_bar @ r_bar
    c = 1.5 * j2 * radius**2 / rr
    M = a_o.T @ np.diag([1.0, 1.0, 3.0]) @ a_o - 5 * z**2 / rr * np.eye(3)
    phi = c * M
    eye = np.eye(3)
    out = np.empty((3, 3))
    for k in range(3):
        dphi = -2 * c * r_bar[k] / rr * M - 10 * c * z / rr * (a_o[2, k] - z * r_bar[k] / rr) * eye
        inner = dphi - 3 * r_bar[k] / rr * (eye + phi)
        out[:, k] = eye[:, k] + phi[:, k] + inner @ r_bar
    return -mu / rr**1.5 * out
