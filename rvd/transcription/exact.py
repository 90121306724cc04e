r"""Exact zero-order-hold discretization of linear time-invariant dynamics.

For :math:`\dot x = A x + B u + c` with constant :math:`A, B, c` (Clohessy-Wiltshire, Henderson
(2.20), is one) and a control held over each interval, the transition over a step :math:`h` is
exact:

.. math::

    x_{k+1} = \Phi x_k + \Gamma u_k + \Psi c,\qquad
    \Phi = e^{Ah},\quad \Gamma = \int_0^h e^{As}\,ds\,B,\quad \Psi = \int_0^h e^{As}\,ds,

all three from one matrix exponential of the augmented matrix
:math:`\begin{pmatrix}A & B & c\\ 0 & 0 & 0\end{pmatrix} h` (Van Loan 1978). No
discretization error at all, and the smallest NLP (one state per node): with an L1 fuel
objective the problem is an LP, with energy a QP. The matrices come from the Jacobians of the
same ``casadi.Function`` the other schemes use, evaluated once.

Path constraints hold at the nodes (the only points of this scheme); the running cost of a
control-only integrand is exact, :math:`\int_{t_k}^{t_{k+1}} l(u_k)\,dt = h\,l(u_k)`.

Source: not in the seeds; C. F. Van Loan, *Computing integrals involving the matrix
exponential*, IEEE TAC 23(3), 1978.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rvd.errors import InputError
from rvd.transcription.collocation import Interval
from rvd.transcription.grid import TranscriptionGrid
from rvd.transcription.trajectory import QuadratureNode

__all__ = ["exact_zoh_interval", "lti_matrices", "zoh_transition"]


def lti_matrices(f: ca.Function, p) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, c)`` of ``f(x, u, p) = A x + B u + c`` at parameter value ``p``; InputError if
    ``f`` is not affine in (x, u)."""
    nx, nu = f.size1_in(0), f.size1_in(1)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    xdot = f(x, u, ca.DM(p))
    jac_x, jac_u = ca.jacobian(xdot, x), ca.jacobian(xdot, u)
    z = ca.vertcat(x, u)
    if ca.depends_on(jac_x, z) or (nu and ca.depends_on(jac_u, z)):
        raise InputError(f"method 'exact-zoh' needs dynamics linear in the state and control; "
                         f"{f.name()!r} is not")
    fun = ca.Function("lti", [x, u], [jac_x, jac_u, xdot])
    A, B, c = (np.asarray(v, float) for v in fun(np.zeros(nx), np.zeros(nu)))
    return A, B.reshape(nx, nu), c.reshape(nx)


def zoh_transition(A: np.ndarray, B: np.ndarray, c: np.ndarray, h: float):
    """``(Phi, Gamma, Psi c)`` of one exact ZOH step of length ``h``."""
    from scipy.linalg import expm

    nx, nu = B.shape
    M = np.zeros((nx + nu + 1, nx + nu + 1))
    M[:nx, :nx], M[:nx, nx:nx + nu], M[:nx, -1] = A, B, c
    E = expm(M * h)
    return E[:nx, :nx], E[:nx, nx:nx + nu], E[:nx, -1]


def exact_zoh_interval(grid: TranscriptionGrid, k: int) -> Interval:
    r"""Interval ``k`` by the exact ZOH transition; its end state is tied to :math:`x_{k+1}`."""
    if grid.control_kind != "zoh":
        raise InputError("method 'exact-zoh' needs control = 'zoh'")
    if callable(grid.p):
        raise InputError("method 'exact-zoh' needs time-invariant dynamics (constant "
                         "parameters); this model's parameters vary with time")
    h = grid.h(k)
    if not isinstance(h, float | int):
        raise InputError("method 'exact-zoh' needs a fixed final time")
    cache = grid.__dict__.setdefault("_exact_zoh_cache", {})
    if "lti" not in cache:
        cache["lti"] = lti_matrices(grid.f, grid.p)
    key = round(float(h), 12)
    if key not in cache:
        cache[key] = tuple(ca.DM(m) for m in zoh_transition(*cache["lti"], float(h)))
    Phi, Gamma, offset = cache[key]
    x0, u0 = grid.X[k], grid.control(k, 0.0)
    x_end = Phi @ x0 + (Gamma @ u0 if grid.nu else 0) + offset
    quad = [QuadratureNode(k, grid.time(k, 0.0), h, x0, u0)]
    return Interval(x_end, x_end, [], quad)
